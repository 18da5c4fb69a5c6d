//! Run a core solve with the GIL released and Ctrl-C honoured.
//!
//! The solve runs on this (the calling) thread with the GIL released; the core polls
//! [`riccati::interrupt::check`] in every loop, and the hook installed here re-acquires the
//! GIL for a moment to run Python's signal handlers. A `KeyboardInterrupt` raised by them is
//! kept and re-raised once the core has unwound, so Ctrl-C takes effect within about one
//! poll interval (50 ms) plus the current iteration, in any call.

use crate::errors::to_pyerr;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use std::cell::RefCell;
use std::rc::Rc;

/// `f()` detached from the GIL, interruptible by Ctrl-C; core errors become `advrob.errors`
/// exceptions.
pub fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> riccati::Result<T> + Send) -> PyResult<T> {
    let (out, signal) = py.detach(|| {
        let stash: Rc<RefCell<Option<PyErr>>> = Rc::default();
        let seen = Rc::clone(&stash);
        let hook = Box::new(move || {
            if seen.borrow().is_some() {
                return true;
            }
            match Python::attach(|py| py.check_signals()) {
                Ok(()) => false,
                Err(e) => {
                    *seen.borrow_mut() = Some(e);
                    true
                }
            }
        });
        let out = riccati::interrupt::with_hook(hook, f);
        let signal = stash.borrow_mut().take();
        (out, signal)
    });
    // A handler that raised has consumed the signal: re-raise it even if the solve finished.
    if let Some(e) = signal {
        return Err(e);
    }
    match out {
        Ok(v) => Ok(v),
        Err(riccati::Error::Interrupted) => Err(PyKeyboardInterrupt::new_err("interrupted")),
        Err(e) => Err(to_pyerr(py, e)),
    }
}
