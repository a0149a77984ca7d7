//! The panic boundary every entry point runs inside, and where error messages are kept.
//!
//! Since Rust 1.81 a panic that reaches an `extern "C"` frame aborts the process, which would
//! kill the OpenFOAM run without a word. [`ffi_boundary!`] catches it, turns it into
//! `ERODEM_ERR_PANIC` and keeps its message for `erodem_last_error`.

use std::any::Any;
use std::cell::RefCell;

use super::error::FfiError;

thread_local! {
    /// Message of the last failed call on this thread (any engine, or none: errors of `_new`).
    static LAST_ERROR: RefCell<String> = const { RefCell::new(String::new()) };
}

/// Stores the message of a failed call on this thread.
pub(crate) fn set_thread_error(message: &str) {
    LAST_ERROR.with(|e| message.clone_into(&mut e.borrow_mut()));
}

/// The message of the last failed call on this thread.
pub(crate) fn thread_error() -> String {
    LAST_ERROR.with(|e| e.borrow().clone())
}

/// The text of a panic payload (`panic!("...")` gives a `&str` or a `String`).
pub(crate) fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic with a non-text payload".to_string()
    }
}

/// Runs `body` (returning `Result<(), FfiError>`) inside `catch_unwind`; returns the result code.
/// On failure, `record` (a `FnOnce(&FfiError)`) stores the message where `erodem_last_error`
/// finds it. Used by every fallible entry point of `api.rs`.
macro_rules! ffi_boundary {
    (record = $record:expr, $body:block) => {{
        // OpenFOAM traps NaN and infinities (SIGFPE); Rust runs with IEEE defaults.
        let _traps = $crate::ffi::fp::TrapsOff::new();
        let outcome = ::std::panic::catch_unwind(::std::panic::AssertUnwindSafe(|| -> Result<(), $crate::ffi::FfiError> { $body }));
        let error = match outcome {
            Ok(Ok(())) => None,
            Ok(Err(e)) => Some(e),
            Err(payload) => Some($crate::ffi::FfiError::Panic($crate::ffi::guard::panic_message(&*payload))),
        };
        match error {
            None => $crate::ffi::sys::erodem_result::ERODEM_OK,
            Some(e) => {
                let code = e.code();
                // Recording must not panic across the boundary either.
                let recorded = ::std::panic::catch_unwind(::std::panic::AssertUnwindSafe(|| ($record)(&e)));
                if recorded.is_err() {
                    $crate::ffi::guard::set_thread_error(&e.to_string());
                }
                code
            }
        }
    }};
}
pub(crate) use ffi_boundary;

/// The default `record` of [`ffi_boundary!`]: the thread-local message only.
pub(crate) fn record_thread(e: &FfiError) {
    set_thread_error(&e.to_string());
}
