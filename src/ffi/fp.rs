//! Floating-point traps off while Rust runs.
//!
//! OpenFOAM switches on trapping of invalid operations, division by zero and overflow
//! (`FOAM_SIGFPE`, on by default), which turns every NaN or infinity into a SIGFPE that kills
//! the run. Rust code, and the libraries it uses, assume IEEE 754's default of quiet results
//! (and test for them: the FFI layer reports non-finite values as errors with their cell), so
//! each entry point runs under [`TrapsOff`], which masks the traps and restores the caller's
//! setting, with the flags raised in between cleared, when it is dropped. Rayon's worker threads
//! inherit the environment of the thread that starts them, which `erodem_engine_new` does
//! inside the guard, so they run with the traps masked too.

use std::ffi::c_int;

#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod imp {
    use std::ffi::c_int;

    extern "C" {
        // glibc extensions of <fenv.h>
        fn fegetexcept() -> c_int;
        fn fedisableexcept(excepts: c_int) -> c_int;
        fn feenableexcept(excepts: c_int) -> c_int;
        fn feclearexcept(excepts: c_int) -> c_int;
    }

    /// FE_ALL_EXCEPT of glibc's <bits/fenv.h>.
    #[cfg(target_arch = "x86_64")]
    const ALL: c_int = 0x3d;
    #[cfg(target_arch = "aarch64")]
    const ALL: c_int = 0x1f;
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    const ALL: c_int = 0;

    pub fn mask() -> c_int {
        // SAFETY: plain calls into glibc's floating-point environment of this thread.
        unsafe {
            let enabled = fegetexcept();
            if enabled > 0 {
                fedisableexcept(ALL);
            }
            enabled.max(0)
        }
    }

    pub fn restore(enabled: c_int) {
        if enabled > 0 {
            // SAFETY: as above; the flags raised while masked must not fire once unmasked.
            unsafe {
                feclearexcept(ALL);
                feenableexcept(enabled);
            }
        }
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
mod imp {
    pub fn mask() -> std::ffi::c_int {
        0
    }
    pub fn restore(_: std::ffi::c_int) {}
}

/// Masks the floating-point traps of this thread until dropped (module doc).
pub(crate) struct TrapsOff {
    enabled: c_int,
}

impl TrapsOff {
    pub(crate) fn new() -> Self {
        Self { enabled: imp::mask() }
    }
}

impl Drop for TrapsOff {
    fn drop(&mut self) {
        imp::restore(self.enabled);
    }
}
