//! Cooperative cancellation of long solves.
//!
//! A host (the Python binding, a GUI, a supervisor thread) installs a hook with [`with_hook`]
//! for the duration of a call; every iteration of the crate's loops (doubling steps, Stein
//! squarings, level searches, alternations) calls [`check`], which asks the hook at most once
//! every [`POLL_INTERVAL`] and turns a `true` into [`Error::Interrupted`]. Without a hook,
//! [`check`] costs one thread-local read. The hook is per thread: work moved to other threads
//! (the `parallel` batch API) is interrupted between chunks by its caller instead.

use crate::error::{Error, Result};
use std::cell::{Cell, RefCell};
use std::time::{Duration, Instant};

/// Least time between two calls of the hook: short enough for a prompt Ctrl-C, long enough
/// that polling costs nothing measurable.
pub const POLL_INTERVAL: Duration = Duration::from_millis(50);

/// A cancellation request: `true` stops the running solve.
pub type Hook = Box<dyn Fn() -> bool>;

thread_local! {
    static HOOK: RefCell<Option<Hook>> = const { RefCell::new(None) };
    static LAST_POLL: Cell<Option<Instant>> = const { Cell::new(None) };
    /// Sticky: once a stop was requested, every later [`check`] in the call fails at once, so a
    /// loop that treated an interrupted inner solve as a mere failure stops at its next check.
    static STOPPED: Cell<bool> = const { Cell::new(false) };
}

/// Run `f` with `hook` installed on this thread, restoring the previous hook afterwards (also
/// when `f` unwinds).
///
/// ```
/// let r = riccati::interrupt::with_hook(Box::new(|| true), || {
///     std::thread::sleep(riccati::interrupt::POLL_INTERVAL * 2);
///     riccati::interrupt::check()
/// });
/// assert!(matches!(r, Err(riccati::Error::Interrupted)));
/// ```
pub fn with_hook<R>(hook: Hook, f: impl FnOnce() -> R) -> R {
    struct Restore(Option<Hook>);
    impl Drop for Restore {
        fn drop(&mut self) {
            let previous = self.0.take();
            HOOK.with(|h| *h.borrow_mut() = previous);
        }
    }
    let previous = HOOK.with(|h| h.borrow_mut().replace(hook));
    LAST_POLL.with(|t| t.set(Some(Instant::now())));
    let was_stopped = STOPPED.with(|s| s.replace(false));
    let _restore = Restore(previous);
    let out = f();
    STOPPED.with(|s| s.set(was_stopped));
    out
}

/// [`Error::Interrupted`] if the installed hook asks to stop (polled at most every
/// [`POLL_INTERVAL`]); `Ok(())` otherwise or without a hook.
pub fn check() -> Result<()> {
    if STOPPED.with(Cell::get) {
        return Err(Error::Interrupted);
    }
    let stop = HOOK.with(|h| {
        let h = h.try_borrow().ok()?;
        let hook = h.as_ref()?;
        let due = LAST_POLL.with(|t| match t.get() {
            Some(last) if last.elapsed() < POLL_INTERVAL => false,
            _ => {
                t.set(Some(Instant::now()));
                true
            }
        });
        Some(due && hook())
    });
    if stop == Some(true) {
        STOPPED.with(|s| s.set(true));
        Err(Error::Interrupted)
    } else {
        Ok(())
    }
}
