//! The `extern "C"` functions of `coupling-lib/include/erodem.h`; see there and
//! `docs/coupling.md` for the contract. Each one runs inside [`ffi_boundary!`].

use std::ffi::{c_char, CStr, OsStr};
use std::os::unix::ffi::OsStrExt;
use std::path::Path;
use std::sync::Mutex;
use std::time::Instant;

use crate::coupled::parallel::{engine_for_rank, Exchange};
use crate::coupled::{select_engine, CoupledEngine, CouplingFields, FluidState};
use super::error::FfiError;
use super::fields::{check, finite, input, write_output};
use super::guard::{ffi_boundary, record_thread, set_thread_error, thread_error};
use super::sys::{erodem_coupling_out, erodem_engine, erodem_fluid_in, erodem_info, erodem_parallel, erodem_result};

/// `ERODEM_ABI_VERSION` of the header this library was built from.
pub const ABI_VERSION: u32 = super::sys::ERODEM_ABI_VERSION;

/// What an `erodem_engine *` points to.
struct Handle {
    engine: Box<dyn CoupledEngine>,
    /// Outputs of the engine, copied to the caller only on success.
    scratch: CouplingFields,
    /// Message of the last failed call on this engine.
    last_error: Mutex<String>,
    /// Set by a panic inside the engine: its state may be half-updated, so later steps refuse.
    poisoned: Option<String>,
    n_steps: u64,
    dem_seconds: f64,
    exchange_seconds: f64,
}

/// Wraps an engine into a C handle, as `erodem_engine_new` does after selecting one from the
/// case. For embedding an engine built in Rust (and for tests); release with `erodem_engine_free`.
pub fn into_handle(engine: Box<dyn CoupledEngine>) -> *mut erodem_engine {
    let scratch = CouplingFields::new(engine.n_cells());
    let handle = Handle {
        engine,
        scratch,
        last_error: Mutex::new(String::new()),
        poisoned: None,
        n_steps: 0,
        dem_seconds: 0.0,
        exchange_seconds: 0.0,
    };
    Box::into_raw(Box::new(handle)).cast()
}

/// Records a failed call on `engine` (when there is one) and on this thread.
fn record_engine(engine: *const erodem_engine, e: &FfiError) {
    let message = e.to_string();
    set_thread_error(&message);
    // SAFETY: a non-NULL handle comes from `into_handle` (the caller's contract); the body's
    // borrows of it ended when the boundary caught the outcome.
    if let Some(handle) = unsafe { engine.cast::<Handle>().as_ref() } {
        if let Ok(mut slot) = handle.last_error.lock() {
            slot.clone_from(&message);
        }
    }
}

/// Like [`record_engine`], and poisons the engine after a panic.
fn record_step(engine: *mut erodem_engine, e: &FfiError) {
    record_engine(engine, e);
    if let FfiError::Panic(message) = e {
        // SAFETY: as in `record_engine`; no other borrow of the handle is alive here.
        if let Some(handle) = unsafe { engine.cast::<Handle>().as_mut() } {
            handle.poisoned.get_or_insert_with(|| message.clone());
        }
    }
}

/// A C string argument as a path (any bytes: paths need not be UTF-8).
///
/// # Safety
/// `ptr` must be NULL or a NUL-terminated string.
unsafe fn path_arg<'a>(what: &'static str, ptr: *const c_char) -> Result<&'a Path, FfiError> {
    if ptr.is_null() {
        return Err(FfiError::Null(what));
    }
    // SAFETY: NUL-terminated by the caller's contract.
    let bytes = unsafe { CStr::from_ptr(ptr) }.to_bytes();
    Ok(Path::new(OsStr::from_bytes(bytes)))
}

/// `ERODEM_ABI_VERSION` of this library (the C++ side compares it with its header's).
#[no_mangle]
pub extern "C" fn erodem_abi_version() -> u32 {
    ABI_VERSION
}

/// Static name of a result code.
#[no_mangle]
pub extern "C" fn erodem_result_name(result: erodem_result) -> *const c_char {
    let name: &'static CStr = match result {
        erodem_result::ERODEM_OK => c"ERODEM_OK",
        erodem_result::ERODEM_ERR_NULL_ARGUMENT => c"ERODEM_ERR_NULL_ARGUMENT",
        erodem_result::ERODEM_ERR_LENGTH => c"ERODEM_ERR_LENGTH",
        erodem_result::ERODEM_ERR_CASE => c"ERODEM_ERR_CASE",
        erodem_result::ERODEM_ERR_NON_FINITE => c"ERODEM_ERR_NON_FINITE",
        erodem_result::ERODEM_ERR_PARTICLE => c"ERODEM_ERR_PARTICLE",
        erodem_result::ERODEM_ERR_IO => c"ERODEM_ERR_IO",
        erodem_result::ERODEM_ERR_PANIC => c"ERODEM_ERR_PANIC",
        erodem_result::ERODEM_ERR_INVALID_ARGUMENT => c"ERODEM_ERR_INVALID_ARGUMENT",
        _ => c"ERODEM_UNKNOWN_RESULT",
    };
    name.as_ptr()
}

/// Copies the last error message of `engine` (or of this thread, for NULL) into `buf`.
///
/// # Safety
/// `engine` is NULL or a live handle; `buf` is NULL or points to `len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn erodem_last_error(engine: *const erodem_engine, buf: *mut c_char, len: usize) -> usize {
    let outcome = std::panic::catch_unwind(|| {
        // SAFETY: by the function's contract.
        let message = match unsafe { engine.cast::<Handle>().as_ref() } {
            None => thread_error(),
            Some(handle) => handle.last_error.lock().map(|m| m.clone()).unwrap_or_default(),
        };
        if !buf.is_null() && len > 0 {
            // Truncate on a character boundary so that C gets valid UTF-8.
            let mut n = message.len().min(len - 1);
            while !message.is_char_boundary(n) {
                n -= 1;
            }
            // SAFETY: `buf` holds `len > n` bytes by the contract.
            unsafe {
                std::ptr::copy_nonoverlapping(message.as_ptr(), buf.cast::<u8>(), n);
                *buf.add(n) = 0;
            }
        }
        message.len()
    });
    outcome.unwrap_or(0)
}

/// Creates the engine that `case_dir/constant/demProperties` selects.
///
/// # Safety
/// `case_dir` is NULL or NUL-terminated; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn erodem_engine_new(case_dir: *const c_char, out: *mut *mut erodem_engine) -> erodem_result {
    ffi_boundary!(record = record_thread, {
        if out.is_null() {
            return Err(FfiError::Null("out"));
        }
        // SAFETY: by the function's contract.
        let case = unsafe { path_arg("case_dir", case_dir) }?;
        // Start rayon's worker threads here, with the floating-point traps masked (they inherit
        // this thread's environment; see `fp`).
        let _ = rayon::current_num_threads();
        let engine = select_engine(case)?;
        // SAFETY: `out` is non-NULL and writable by the contract.
        unsafe { *out = into_handle(engine) };
        Ok(())
    })
}

/// The caller's exchange callback as an [`Exchange`].
struct CallbackExchange {
    exchange: unsafe extern "C" fn(*mut std::ffi::c_void, *const *const u8, *const usize, *mut *const u8, *mut usize) -> i32,
    ctx: *mut std::ffi::c_void,
    n_ranks: usize,
}

// SAFETY: the handle is used by one thread at a time (erodem.h), and the callback with its ctx
// is the caller's, called only from the thread that calls the engine.
unsafe impl Send for CallbackExchange {}

impl Exchange for CallbackExchange {
    fn all_to_all(&mut self, send: &[&[u8]]) -> Result<Vec<Vec<u8>>, String> {
        if send.len() != self.n_ranks {
            return Err(format!("{} send buffers for {} ranks", send.len(), self.n_ranks));
        }
        let ptrs: Vec<*const u8> = send.iter().map(|b| b.as_ptr()).collect();
        let lens: Vec<usize> = send.iter().map(|b| b.len()).collect();
        let mut recv = vec![std::ptr::null::<u8>(); self.n_ranks];
        let mut recv_len = vec![0usize; self.n_ranks];
        // SAFETY: the arrays hold n_ranks entries each, as the callback's contract (erodem.h)
        // says; the callback fills recv / recv_len.
        let code = unsafe { (self.exchange)(self.ctx, ptrs.as_ptr(), lens.as_ptr(), recv.as_mut_ptr(), recv_len.as_mut_ptr()) };
        if code != 0 {
            return Err(format!("the exchange callback returned {code}"));
        }
        recv.iter()
            .zip(&recv_len)
            .enumerate()
            .map(|(r, (&ptr, &len))| match (ptr.is_null(), len) {
                (_, 0) => Ok(Vec::new()),
                (true, _) => Err(format!("the exchange callback returned NULL for the {len} bytes of rank {r}")),
                // SAFETY: the callback's contract: recv[r] holds recv_len[r] bytes until the
                // next call; they are copied out here.
                (false, _) => Ok(unsafe { std::slice::from_raw_parts(ptr, len) }.to_vec()),
            })
            .collect()
    }
}

/// Creates the engine of one rank of a parallel run (erodem.h).
///
/// # Safety
/// `processor_dir` is NULL or NUL-terminated; `parallel` is NULL or valid, its callback
/// follows erodem.h; `out` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn erodem_engine_new_parallel(
    processor_dir: *const c_char,
    parallel: *const erodem_parallel,
    out: *mut *mut erodem_engine,
) -> erodem_result {
    ffi_boundary!(record = record_thread, {
        if out.is_null() {
            return Err(FfiError::Null("out"));
        }
        // SAFETY: by the function's contract.
        let dir = unsafe { path_arg("processor_dir", processor_dir) }?;
        // SAFETY: as above.
        let par = unsafe { parallel.as_ref() }.ok_or(FfiError::Null("parallel"))?;
        let exchange = par.exchange.ok_or(FfiError::Null("parallel.exchange"))?;
        if par.n_ranks == 0 || par.rank >= par.n_ranks {
            return Err(FfiError::Invalid(format!("parallel.rank = {}, parallel.n_ranks = {}: need rank < n_ranks", par.rank, par.n_ranks)));
        }
        let _ = rayon::current_num_threads();
        let n_ranks = par.n_ranks as usize;
        let comm = CallbackExchange { exchange, ctx: par.ctx, n_ranks };
        let engine = engine_for_rank(dir, par.rank as usize, n_ranks, Box::new(comm))?;
        // SAFETY: `out` is non-NULL and writable by the contract.
        unsafe { *out = into_handle(engine) };
        Ok(())
    })
}

/// Releases an engine; NULL does nothing.
///
/// # Safety
/// `engine` is NULL or a handle not yet freed and not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn erodem_engine_free(engine: *mut erodem_engine) {
    if engine.is_null() {
        return;
    }
    let _traps = super::fp::TrapsOff::new();
    let outcome = std::panic::catch_unwind(|| {
        // SAFETY: created by `into_handle` (Box::into_raw), freed once by the contract.
        drop(unsafe { Box::from_raw(engine.cast::<Handle>()) });
    });
    if let Err(payload) = outcome {
        set_thread_error(&FfiError::Panic(super::guard::panic_message(&*payload)).to_string());
    }
}

/// One coupled step: checks every input, runs the engine, returns its fields.
///
/// # Safety
/// `engine` is NULL or a live handle; `in_` and `out` are NULL or valid, and their arrays hold
/// the lengths they state.
#[no_mangle]
pub unsafe extern "C" fn erodem_engine_step(
    engine: *mut erodem_engine,
    time: f64,
    dt: f64,
    in_: *const erodem_fluid_in,
    out: *mut erodem_coupling_out,
) -> erodem_result {
    ffi_boundary!(record = |e: &FfiError| record_step(engine, e), {
        // SAFETY: by the function's contract (NULL checked by `as_mut` / `as_ref`).
        let handle = unsafe { engine.cast::<Handle>().as_mut() }.ok_or(FfiError::Null("engine"))?;
        if let Some(first) = &handle.poisoned {
            return Err(FfiError::Panic(format!("an earlier step panicked ({first}); the engine state is unusable: stop the run")));
        }
        // SAFETY: as above.
        let fluid_in = unsafe { in_.as_ref() }.ok_or(FfiError::Null("in"))?;
        // SAFETY: as above.
        let out = unsafe { out.as_ref() }.ok_or(FfiError::Null("out"))?;
        scalars(time, dt, fluid_in.rho, fluid_in.nu)?;
        let n = handle.engine.n_cells();
        if fluid_in.n_cells != n {
            return Err(FfiError::CellCount { engine: n, fluid: fluid_in.n_cells });
        }

        let exchange_in = Instant::now();
        check("out.alpha", out.alpha.is_null(), out.alpha_len, 1, n)?;
        check("out.Ksl", out.Ksl.is_null(), out.Ksl_len, 1, n)?;
        check("out.Sexp", out.Sexp.is_null(), out.Sexp_len, 3, n)?;
        // SAFETY: each array holds the length it states (contract), checked against the mesh.
        let fluid = unsafe {
            FluidState {
                time,
                dt,
                n_cells: n,
                u: input("U", fluid_in.U, fluid_in.U_len, 3, n)?,
                p: input("p", fluid_in.p, fluid_in.p_len, 1, n)?,
                grad_p: input("gradP", fluid_in.gradP, fluid_in.gradP_len, 3, n)?,
                curl_u: input("curlU", fluid_in.curlU, fluid_in.curlU_len, 3, n)?,
                dudt: input("DUDt", fluid_in.DUDt, fluid_in.DUDt_len, 3, n)?,
                alpha: input("alpha", fluid_in.alpha, fluid_in.alpha_len, 1, n)?,
                rho: fluid_in.rho,
                nu: fluid_in.nu,
            }
        };
        let mut exchange = exchange_in.elapsed().as_secs_f64();

        let dem = Instant::now();
        handle.engine.step(&fluid, &mut handle.scratch)?;
        let dem_seconds = dem.elapsed().as_secs_f64();

        let exchange_out = Instant::now();
        let s = &handle.scratch;
        finite("alpha (engine output)", &s.alpha, 1)?;
        finite("Ksl (engine output)", &s.ksl, 1)?;
        finite("Sexp (engine output)", &s.sexp, 3)?;
        // SAFETY: checked above; the input borrows (`fluid`) are no longer used.
        unsafe {
            write_output(out.alpha, &s.alpha);
            write_output(out.Ksl, &s.ksl);
            write_output(out.Sexp, &s.sexp);
        }
        exchange += exchange_out.elapsed().as_secs_f64();
        handle.n_steps += 1;
        handle.dem_seconds = dem_seconds;
        handle.exchange_seconds = exchange;
        Ok(())
    })
}

/// Time, time step and fluid properties must be finite; dt, rho and nu positive.
fn scalars(time: f64, dt: f64, rho: f64, nu: f64) -> Result<(), FfiError> {
    let bad = |what: &str, v: f64, need: &str| Err(FfiError::Invalid(format!("{what} = {v}: must be {need}")));
    if !time.is_finite() {
        return bad("time", time, "finite");
    }
    for (what, v) in [("dt", dt), ("rho", rho), ("nu", nu)] {
        if !(v.is_finite() && v > 0.0) {
            return bad(what, v, "finite and > 0");
        }
    }
    Ok(())
}

/// Writes the engine's output for time directory `time_name`.
///
/// # Safety
/// `engine` is NULL or a live handle; `time_name` is NULL or NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn erodem_engine_write(engine: *mut erodem_engine, time_name: *const c_char) -> erodem_result {
    ffi_boundary!(record = |e: &FfiError| record_step(engine, e), {
        // SAFETY: by the function's contract.
        let handle = unsafe { engine.cast::<Handle>().as_mut() }.ok_or(FfiError::Null("engine"))?;
        if time_name.is_null() {
            return Err(FfiError::Null("time_name"));
        }
        // SAFETY: NUL-terminated by the contract.
        let name = unsafe { CStr::from_ptr(time_name) }
            .to_str()
            .map_err(|_| FfiError::Invalid("time_name is not UTF-8".into()))?;
        handle.engine.write(name)?;
        Ok(())
    })
}

/// Restores the state written at time directory `time_name`, or starts fresh.
///
/// # Safety
/// `engine` is NULL or a live handle; `time_name` is NULL or NUL-terminated.
#[no_mangle]
pub unsafe extern "C" fn erodem_engine_restart(engine: *mut erodem_engine, time_name: *const c_char) -> erodem_result {
    ffi_boundary!(record = |e: &FfiError| record_step(engine, e), {
        // SAFETY: by the function's contract.
        let handle = unsafe { engine.cast::<Handle>().as_mut() }.ok_or(FfiError::Null("engine"))?;
        if let Some(first) = &handle.poisoned {
            return Err(FfiError::Panic(format!("an earlier call panicked ({first}); the engine state is unusable: stop the run")));
        }
        // SAFETY: by the function's contract.
        let name = unsafe { str_arg("time_name", time_name) }?;
        handle.engine.restart(name)?;
        Ok(())
    })
}

/// A C string argument that must be UTF-8 (a time name).
///
/// # Safety
/// `ptr` must be NULL or a NUL-terminated string.
unsafe fn str_arg<'a>(what: &'static str, ptr: *const c_char) -> Result<&'a str, FfiError> {
    if ptr.is_null() {
        return Err(FfiError::Null(what));
    }
    // SAFETY: NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(ptr) }.to_str().map_err(|_| FfiError::Invalid(format!("{what} is not UTF-8")))
}

/// Figures for the log.
///
/// # Safety
/// `engine` is NULL or a live handle; `info` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn erodem_engine_info(engine: *const erodem_engine, info: *mut erodem_info) -> erodem_result {
    ffi_boundary!(record = |e: &FfiError| record_engine(engine, e), {
        // SAFETY: by the function's contract.
        let handle = unsafe { engine.cast::<Handle>().as_ref() }.ok_or(FfiError::Null("engine"))?;
        if info.is_null() {
            return Err(FfiError::Null("info"));
        }
        let figures = erodem_info {
            n_cells: handle.engine.n_cells(),
            n_particles: handle.engine.n_particles(),
            n_steps: handle.n_steps,
            time: handle.engine.time(),
            dem_seconds: handle.dem_seconds,
            exchange_seconds: handle.exchange_seconds,
            alpha_pressure: handle.engine.alpha_pressure().into(),
            comm_seconds: handle.engine.comm_seconds(),
            rank: handle.engine.ranks().0 as u32,
            n_ranks: handle.engine.ranks().1 as u32,
        };
        // SAFETY: non-NULL and writable by the contract.
        unsafe { info.write(figures) };
        Ok(())
    })
}
