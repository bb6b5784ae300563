//! SIGINT and SIGTERM during `vdm solve`: the first one sets a flag that
//! the solver checks once per iteration (`Settings::stop`, ending the solve
//! with status `interrupted` and its last iterate) and that the chain checks
//! between steps; `vdm solve` then writes what it has and exits with 128 +
//! the signal's number (130 for SIGINT, 143 for SIGTERM). A second signal
//! ends the process at once with that code, except while the result files
//! are being written (a few milliseconds; see [`Writing`]), so that nothing
//! is left half-written. Elsewhere than on unix nothing is installed.

use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};
use std::sync::{Arc, OnceLock};

/// The flag the solver reads.
static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
/// The first signal that arrived (0: none).
static SIGNAL: AtomicI32 = AtomicI32::new(0);
/// True while the result files are written.
static WRITING: AtomicBool = AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_signal(sig: libc::c_int) {
    // Only atomics and _exit: what a signal handler may do.
    let _ = SIGNAL.compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst);
    if let Some(flag) = FLAG.get() {
        if flag.swap(true, Ordering::SeqCst) && !WRITING.load(Ordering::SeqCst) {
            // SAFETY: _exit is async-signal-safe.
            unsafe { libc::_exit(128 + sig) };
        }
    }
}

/// Installs the handlers (once) and returns the flag they set.
pub fn install() -> Arc<AtomicBool> {
    let flag = FLAG
        .get_or_init(|| Arc::new(AtomicBool::new(false)))
        .clone();
    #[cfg(unix)]
    {
        static INSTALLED: std::sync::Once = std::sync::Once::new();
        INSTALLED.call_once(|| {
            for sig in [libc::SIGINT, libc::SIGTERM] {
                // SAFETY: a zeroed sigaction is a valid value; the handler
                // only touches atomics and calls _exit.
                unsafe {
                    let mut act: libc::sigaction = std::mem::zeroed();
                    act.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as usize;
                    act.sa_flags = libc::SA_RESTART;
                    libc::sigemptyset(&mut act.sa_mask);
                    libc::sigaction(sig, &act, std::ptr::null_mut());
                }
            }
        });
    }
    flag
}

/// The signal that asked to stop, if one did.
pub fn requested() -> Option<i32> {
    let interrupted = FLAG.get().is_some_and(|f| f.load(Ordering::SeqCst));
    match SIGNAL.load(Ordering::SeqCst) {
        0 if interrupted => Some(2),
        0 => None,
        s => Some(s),
    }
}

/// The name of a signal number, for messages.
pub fn name(sig: i32) -> String {
    match sig {
        2 => "SIGINT".into(),
        15 => "SIGTERM".into(),
        s => format!("signal {s}"),
    }
}

/// While alive, a second signal does not end the process (the result files
/// are being written; it ends when they are).
pub struct Writing(());

impl Writing {
    /// Marks the start of writing.
    pub fn start() -> Writing {
        WRITING.store(true, Ordering::SeqCst);
        Writing(())
    }
}

impl Drop for Writing {
    fn drop(&mut self) {
        WRITING.store(false, Ordering::SeqCst);
    }
}
