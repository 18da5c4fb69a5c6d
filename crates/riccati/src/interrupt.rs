//! Cooperative cancellation of long solves.
//!
//! A host (the Python binding, a GUI, a supervisor thread) installs a hook with [`with_hook`]
//! for the duration of a call; every iteration of the crate's loops (doubling steps, Stein
//! squarings, level searches, alternations) calls [`check`], which asks the hook at most once
//! every [`POLL_INTERVAL`] and turns a `true` into [`Error::Interrupted`]. Without a hook,
//! [`check`] costs one thread-local read.
//!
//! The hook is per thread. Work spread over other threads (the `parallel` batch API) is
//! stopped through a [`StopToken`] instead: the caller installs one with [`with_token`], the
//! batch entry points hand it to every worker, and [`check`] on any of them fails as soon as
//! some thread (a poller watching for Ctrl-C, a supervisor) calls [`StopToken::stop`].

use crate::error::{Error, Result};
use std::cell::{Cell, RefCell};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::RecvTimeoutError;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Least time between two calls of the hook: short enough for a prompt Ctrl-C, long enough
/// that polling costs nothing measurable.
pub const POLL_INTERVAL: Duration = Duration::from_millis(50);

/// A cancellation request: `true` stops the running solve.
pub type Hook = Box<dyn Fn() -> bool>;

/// A stop request shared between threads: cloning shares the flag, [`StopToken::stop`] from
/// any thread makes [`check`] fail on every thread that runs with this token installed.
#[derive(Debug, Clone, Default)]
pub struct StopToken(Arc<AtomicBool>);

impl StopToken {
    /// A token that has not been stopped.
    pub fn new() -> Self {
        Self::default()
    }

    /// Request a stop; every later [`check`] under this token returns [`Error::Interrupted`].
    pub fn stop(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Whether [`StopToken::stop`] was called.
    pub fn is_stopped(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

thread_local! {
    static TOKEN: RefCell<Option<StopToken>> = const { RefCell::new(None) };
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

/// Run `f` with `token` installed on this thread (restoring the previous one afterwards, also
/// when `f` unwinds), so that [`check`] fails once the token is stopped.
///
/// ```
/// let token = riccati::interrupt::StopToken::new();
/// token.stop();
/// let r = riccati::interrupt::with_token(token, riccati::interrupt::check);
/// assert!(matches!(r, Err(riccati::Error::Interrupted)));
/// ```
pub fn with_token<R>(token: StopToken, f: impl FnOnce() -> R) -> R {
    let _installed = TokenGuard::install(token);
    f()
}

/// A [`StopToken`] installed on this thread until the guard drops, which restores the previous
/// one (also when unwinding): [`with_token`] over a scope longer than one call, such as a batch
/// worker's share of problems (installed once per share, not once per problem: per problem, the
/// token's reference count was two atomic updates contended between the workers).
///
/// Not `Send`: it must drop on the thread it was installed on.
///
/// ```
/// let token = riccati::interrupt::StopToken::new();
/// token.stop();
/// {
///     let _installed = riccati::interrupt::TokenGuard::install(token);
///     assert!(riccati::interrupt::check().is_err());
/// }
/// assert!(riccati::interrupt::check().is_ok());
/// ```
pub struct TokenGuard {
    previous: Option<StopToken>,
    _not_send: core::marker::PhantomData<*const ()>,
}

impl TokenGuard {
    /// Install `token` on this thread.
    pub fn install(token: StopToken) -> Self {
        Self {
            previous: TOKEN.with(|t| t.borrow_mut().replace(token)),
            _not_send: core::marker::PhantomData,
        }
    }
}

impl Drop for TokenGuard {
    fn drop(&mut self) {
        let previous = self.previous.take();
        TOKEN.with(|t| *t.borrow_mut() = previous);
    }
}

/// The token installed on this thread, if any: batch entry points pass it on to their workers.
pub fn current_token() -> Option<StopToken> {
    TOKEN.with(|t| t.borrow().clone())
}

/// [`Error::Interrupted`] if this thread's [`StopToken`] was stopped or the installed hook asks
/// to stop (polled at most every [`POLL_INTERVAL`]); `Ok(())` otherwise.
pub fn check() -> Result<()> {
    let token_stopped = TOKEN.with(|t| t.try_borrow().ok().and_then(|t| t.as_ref().map(StopToken::is_stopped)));
    if STOPPED.with(Cell::get) || token_stopped == Some(true) {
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

/// Whether a stop could be requested on this thread: a hook or a token is installed.
fn stoppable() -> bool {
    HOOK.with(|h| h.try_borrow().map_or(true, |h| h.is_some())) || current_token().is_some()
}

/// Matrices from this order on run their checkpoint-free library calls (QZ, QR iteration,
/// symmetric eigensolver) through [`abandonable`]: from here on such a call takes tens of
/// milliseconds and more (seconds at n = 700), so the helper thread costs nothing in
/// comparison, while below it the call ends well within one [`POLL_INTERVAL`].
pub(crate) const ABANDONABLE_DIM: usize = 128;

/// [`abandonable`] for a computation on a matrix of order `dim`: inline below
/// [`ABANDONABLE_DIM`], where it is too short to need a way out.
pub(crate) fn abandonable_for<T: Send + 'static>(dim: usize, work: impl FnOnce() -> T + Send + 'static) -> Result<T> {
    if dim < ABANDONABLE_DIM {
        return Ok(work());
    }
    abandonable(work)
}

/// Run `work`, one long computation without checkpoints of its own (a library's QZ
/// iteration), so that a stop request still takes effect within one [`POLL_INTERVAL`].
///
/// With a hook or a token installed on this thread, `work` runs on a helper thread while this
/// one waits, calling [`check`] every poll interval. On a stop the call returns
/// [`Error::Interrupted`] at once and the helper is abandoned: it runs to its end in the
/// background (it owns its data) and its result is dropped. A caller that cannot be stopped
/// (no hook, no token) runs `work` inline, at no cost. A panic in `work` is re-raised here.
///
/// ```
/// use std::time::{Duration, Instant};
/// let started = Instant::now();
/// let r = riccati::interrupt::with_hook(Box::new(|| true), || {
///     riccati::interrupt::abandonable(|| std::thread::sleep(Duration::from_secs(5)))
/// });
/// assert!(matches!(r, Err(riccati::Error::Interrupted)));
/// assert!(started.elapsed() < Duration::from_secs(2));
/// ```
pub fn abandonable<T: Send + 'static>(work: impl FnOnce() -> T + Send + 'static) -> Result<T> {
    check()?;
    if !stoppable() {
        return Ok(work());
    }
    // Shared so that `work` can still run inline if the thread cannot be spawned.
    let slot = Arc::new(std::sync::Mutex::new(Some(work)));
    let theirs = Arc::clone(&slot);
    let (tx, rx) = std::sync::mpsc::channel();
    let spawned = std::thread::Builder::new()
        .name("riccati-abandonable".into())
        .spawn(move || {
            let work = theirs.lock().ok().and_then(|mut w| w.take());
            // The receiver is gone only if the caller was stopped; the result is then dropped.
            let _ = tx.send(work.map(|w| w()));
        });
    let Ok(handle) = spawned else {
        let work = slot.lock().ok().and_then(|mut w| w.take());
        return Ok(work.expect("no thread took the work")());
    };
    loop {
        match rx.recv_timeout(POLL_INTERVAL) {
            Ok(Some(out)) => return Ok(out),
            Ok(None) => unreachable!("only the helper takes the work once spawned"),
            Err(RecvTimeoutError::Timeout) => check()?,
            Err(RecvTimeoutError::Disconnected) => match handle.join() {
                Err(payload) => std::panic::resume_unwind(payload),
                Ok(()) => unreachable!("the helper sends before it ends"),
            },
        }
    }
}
