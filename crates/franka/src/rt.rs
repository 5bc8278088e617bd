//! Real-time priority and locked memory for the server loop, where the
//! system permits them (root, or `CAP_SYS_NICE` / `CAP_IPC_LOCK`, or the
//! limits of `/etc/security/limits.conf`).
#![allow(unsafe_code)]

/// Priority asked for under `SCHED_FIFO` (of 1-99).
pub const FIFO_PRIORITY: i32 = 80;

/// Locks the process's current and future pages in memory (`mlockall`).
///
/// # Errors
/// The system's refusal, in words.
pub fn lock_memory() -> Result<(), String> {
    // SAFETY: mlockall takes flags only and touches no memory of ours.
    let r = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if r == 0 {
        Ok(())
    } else {
        Err(format!("mlockall: {}", std::io::Error::last_os_error()))
    }
}

/// Puts the calling thread under `SCHED_FIFO` at `priority`.
///
/// # Errors
/// The system's refusal, in words.
pub fn fifo_priority(priority: i32) -> Result<(), String> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param on the stack for the duration
    // of the call; pid 0 is the calling thread.
    let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if r == 0 {
        Ok(())
    } else {
        Err(format!(
            "sched_setscheduler(SCHED_FIFO, {priority}): {}",
            std::io::Error::last_os_error()
        ))
    }
}

static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

extern "C" fn on_interrupt(_signal: libc::c_int) {
    // Async-signal-safe: one atomic store.
    INTERRUPTED.store(true, std::sync::atomic::Ordering::SeqCst);
}

/// Catches SIGINT (Ctrl-C) and SIGTERM: from then on they set the flag that
/// [`interrupted`] reads instead of ending the process, so that a control
/// loop can stop the arm smoothly.
///
/// # Errors
/// The system's refusal, in words.
pub fn catch_interrupts() -> Result<(), String> {
    let handler = on_interrupt as extern "C" fn(libc::c_int) as libc::sighandler_t;
    for sig in [libc::SIGINT, libc::SIGTERM] {
        // SAFETY: `on_interrupt` is an `extern "C"` function that only
        // stores to an atomic, which is async-signal-safe.
        let r = unsafe { libc::signal(sig, handler) };
        if r == libc::SIG_ERR {
            return Err(format!(
                "signal({sig}): {}",
                std::io::Error::last_os_error()
            ));
        }
    }
    Ok(())
}

/// Whether SIGINT or SIGTERM arrived since [`catch_interrupts`].
pub fn interrupted() -> bool {
    INTERRUPTED.load(std::sync::atomic::Ordering::SeqCst)
}

/// Waits until `fd` is readable or `timeout` has passed (`ppoll`, whose
/// timeout is a high-resolution timer: a socket's `SO_RCVTIMEO` rounds up
/// to the kernel's tick, several ms). Returns whether it is readable; an
/// error counts as readable, so that the caller's read reports it.
pub fn wait_readable(fd: std::os::fd::RawFd, timeout: std::time::Duration) -> bool {
    let mut pfd = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    let ts = libc::timespec {
        tv_sec: timeout.as_secs().min(i64::MAX as u64) as libc::time_t,
        tv_nsec: libc::c_long::from(timeout.subsec_nanos() as i32),
    };
    // SAFETY: `pfd` and `ts` live on the stack for the duration of the
    // call; one descriptor; no signal mask.
    let r = unsafe { libc::ppoll(&mut pfd, 1, &ts, std::ptr::null()) };
    r != 0
}
