//! Run a core solve with the GIL released and Ctrl-C honoured.
//!
//! The solve runs on this (the calling) thread with the GIL released; the core polls
//! [`riccati::interrupt::check`] in every loop, and the hook installed here re-acquires the
//! GIL for a moment to run Python's signal handlers. A `KeyboardInterrupt` raised by them is
//! kept and re-raised once the core has unwound, so Ctrl-C takes effect within about one
//! poll interval (50 ms) plus the current iteration, in any call.
//!
//! Batches run on rayon's workers, where the hook cannot run (Python's signal handlers run on
//! the main thread only). [`detached_parallel`] therefore runs the batch on a helper thread
//! under a [`StopToken`] and keeps the calling thread as the poller: it checks signals every
//! poll interval and stops the token, which every worker sees at its next iteration.

use crate::errors::to_pyerr;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use riccati::interrupt::{StopToken, POLL_INTERVAL};
use std::cell::RefCell;
use std::rc::Rc;
use std::sync::mpsc::{self, RecvTimeoutError};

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
    finish(py, out, signal)
}

/// `f()` on a helper thread under a [`StopToken`], the GIL released, while this thread polls
/// for signals: a Ctrl-C stops every rayon worker `f` spreads over within one poll interval
/// plus their current iteration.
pub fn detached_parallel<T: Send>(py: Python<'_>, f: impl FnOnce() -> riccati::Result<T> + Send) -> PyResult<T> {
    let token = StopToken::new();
    let (out, signal) = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = mpsc::channel();
            let worker_token = token.clone();
            scope.spawn(move || {
                // The receiver outlives the sender in this scope, so the send cannot fail.
                let _ = tx.send(riccati::interrupt::with_token(worker_token, f));
            });
            let mut signal = None;
            loop {
                match rx.recv_timeout(POLL_INTERVAL) {
                    Ok(out) => return (out, signal),
                    Err(RecvTimeoutError::Timeout) if signal.is_none() => {
                        if let Err(e) = Python::attach(|py| py.check_signals()) {
                            signal = Some(e);
                            token.stop();
                        }
                    }
                    Err(RecvTimeoutError::Timeout) => {}
                    // The helper died without sending: it panicked, and the scope re-raises that.
                    Err(RecvTimeoutError::Disconnected) => return (Err(riccati::Error::Interrupted), signal),
                }
            }
        })
    });
    finish(py, out, signal)
}

/// The call's outcome as Python sees it: a signal whose handler raised wins (it consumed the
/// signal, so it is re-raised even if the solve finished), then the core's own result.
fn finish<T>(py: Python<'_>, out: riccati::Result<T>, signal: Option<PyErr>) -> PyResult<T> {
    if let Some(e) = signal {
        return Err(e);
    }
    match out {
        Ok(v) => Ok(v),
        Err(riccati::Error::Interrupted) => Err(PyKeyboardInterrupt::new_err("interrupted")),
        Err(e) => Err(to_pyerr(py, e)),
    }
}
