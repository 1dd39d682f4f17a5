//! SIGINT and SIGTERM as a stop request: the handler only stores the
//! signal number in an atomic (async-signal-safe); the real-time loop reads
//! it every tick and stops the robot the same way as for any other reason.
use std::sync::atomic::{AtomicI32, Ordering};

/// The last stop signal received (0: none).
pub static STOP_SIGNAL: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(sig: libc::c_int) {
    STOP_SIGNAL.store(sig, Ordering::SeqCst);
}

/// Installs the handler for SIGINT and SIGTERM (a second signal of either
/// kind while stopping is ignored: the stop completes and the log is
/// flushed). Clears a signal left from an earlier run and returns the flag.
pub fn install() -> std::io::Result<&'static AtomicI32> {
    STOP_SIGNAL.store(0, Ordering::SeqCst);
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: a zeroed sigaction is valid; the handler is an
        // async-signal-safe `extern "C"` function storing to an atomic.
        unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as *const () as libc::sighandler_t;
            sa.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut sa.sa_mask);
            if libc::sigaction(sig, &sa, std::ptr::null_mut()) != 0 {
                return Err(std::io::Error::last_os_error());
            }
        }
    }
    Ok(&STOP_SIGNAL)
}

/// The name of a signal number.
pub fn name(sig: i32) -> &'static str {
    match sig {
        libc::SIGINT => "SIGINT",
        libc::SIGTERM => "SIGTERM",
        libc::SIGHUP => "SIGHUP",
        _ => "signal",
    }
}
