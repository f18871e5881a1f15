//! Without isolation, an FMU that crashes takes the master with it. What can still be done is
//! to say where: each call into an FMU notes its instance, function and time in a thread-local
//! record, and a handler of the fatal signals prints one line from it before the process dies
//! as it would have (the signal's default action: the exit status still tells); an `exit()` inside
//! a call is said the same way. A fault outside every FMU call goes to the handler that was
//! there before (Rust's stack-overflow report).

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Clone, Copy)]
struct Site {
    name: *const u8,
    name_len: usize,
    function: &'static str,
    time: f64,
}

thread_local! {
    static CURRENT: Cell<Option<Site>> = const { Cell::new(None) };
}

/// `call`, an FMI function of instance `name` at `time` (NaN: none), noted for the handler.
#[inline(always)]
pub(super) fn during<R>(
    name: &str,
    function: &'static str,
    time: f64,
    call: impl FnOnce() -> R,
) -> R {
    let site = Site {
        name: name.as_ptr(),
        name_len: name.len(),
        function,
        time,
    };
    let outer = CURRENT.replace(Some(site));
    let result = call();
    CURRENT.set(outer);
    result
}

const SIGNALS: [i32; 5] = [
    libc::SIGSEGV,
    libc::SIGBUS,
    libc::SIGFPE,
    libc::SIGILL,
    libc::SIGABRT,
];

static INSTALLED: AtomicBool = AtomicBool::new(false);
/// The handlers before ours, one per signal of `SIGNALS`; written once, before ours is in place.
static mut PREVIOUS: [Option<libc::sigaction>; 5] = [None; 5];

/// Report fatal signals inside FMU calls (once per process; later calls do nothing).
pub fn install() {
    if INSTALLED.swap(true, Ordering::SeqCst) {
        return;
    }
    // SAFETY: registers a plain function; atexit has no other requirement.
    unsafe {
        libc::atexit(at_exit);
    }
    for (k, &signal) in SIGNALS.iter().enumerate() {
        // SAFETY: a zeroed sigaction is valid; PREVIOUS[k] is written before the handler that
        // reads it is installed, and never again.
        unsafe {
            let mut previous: libc::sigaction = std::mem::zeroed();
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = handler as *const () as usize;
            action.sa_flags = libc::SA_SIGINFO | libc::SA_ONSTACK;
            libc::sigemptyset(&mut action.sa_mask);
            if libc::sigaction(signal, std::ptr::null(), &mut previous) != 0 {
                continue;
            }
            (*std::ptr::addr_of_mut!(PREVIOUS))[k] = Some(previous);
            libc::sigaction(signal, &action, std::ptr::null_mut());
        }
    }
}

extern "C" fn handler(signal: i32, info: *mut libc::siginfo_t, context: *mut libc::c_void) {
    let site = CURRENT.try_with(Cell::get).ok().flatten();
    let Some(site) = site else {
        return chain(signal, info, context);
    };
    let what = signal_name(signal).unwrap_or("a fatal signal");
    say(&site, b" crashed in ", what.as_bytes());
    // SAFETY: sigaction(2) and raise(3) are async-signal-safe.
    unsafe { die(signal) }
}

/// An FMU that calls `exit()` inside a call ends the process as it asks; it is said first.
extern "C" fn at_exit() {
    if let Some(site) = CURRENT.try_with(Cell::get).ok().flatten() {
        say(
            &site,
            b" called exit() in ",
            b"the process exits with the status it gave",
        );
    }
}

/// The one line: instance, function, time, what happened, and that isolation survives it.
fn say(site: &Site, verb: &[u8], what: &[u8]) {
    let mut line = Line::default();
    line.push(b"cosim: ");
    // SAFETY: the name outlives the call it was noted for, and the call is still running.
    line.push(unsafe { std::slice::from_raw_parts(site.name, site.name_len) });
    line.push(verb);
    line.push(site.function.as_bytes());
    if !site.time.is_nan() {
        line.push(b" at t = ");
        let mut number = zmij::Buffer::new();
        let text = number.format(site.time);
        // As the other messages write a time: 1, not 1.0.
        line.push(text.strip_suffix(".0").unwrap_or(text).as_bytes());
    }
    line.push(b": ");
    line.push(what);
    line.push(b". The run ends here and its CSV is incomplete; with --isolate the FMU runs in a process of its own, and a crash ends the run with every row kept\n");
    // SAFETY: write(2) is async-signal-safe; the line is on this stack.
    unsafe {
        libc::write(2, line.bytes.as_ptr().cast(), line.len);
    }
}

/// The signal's default action, at once for a raised signal and on return for a fault.
unsafe fn die(signal: i32) {
    // SAFETY: async-signal-safe calls only.
    unsafe {
        let mut default: libc::sigaction = std::mem::zeroed();
        default.sa_sigaction = libc::SIG_DFL;
        libc::sigaction(signal, &default, std::ptr::null_mut());
        libc::raise(signal);
    }
}

/// A fault outside the FMU calls: whoever handled it before us.
fn chain(signal: i32, info: *mut libc::siginfo_t, context: *mut libc::c_void) {
    let k = SIGNALS.iter().position(|&s| s == signal);
    // SAFETY: PREVIOUS is only read once installed.
    let previous = k.and_then(|k| unsafe { (*std::ptr::addr_of!(PREVIOUS))[k] });
    match previous {
        Some(p) if p.sa_sigaction == libc::SIG_IGN => {}
        Some(p) if p.sa_sigaction != libc::SIG_DFL && p.sa_flags & libc::SA_SIGINFO != 0 => {
            // SAFETY: the handler the process had, called as the kernel would have.
            let f: extern "C" fn(i32, *mut libc::siginfo_t, *mut libc::c_void) =
                unsafe { std::mem::transmute(p.sa_sigaction) };
            f(signal, info, context);
        }
        Some(p) if p.sa_sigaction != libc::SIG_DFL => {
            // SAFETY: as above, a handler of one argument.
            let f: extern "C" fn(i32) = unsafe { std::mem::transmute(p.sa_sigaction) };
            f(signal);
        }
        // SAFETY: async-signal-safe.
        _ => unsafe { die(signal) },
    }
}

/// A line built without allocating (in a signal handler).
struct Line {
    bytes: [u8; 768],
    len: usize,
}

impl Default for Line {
    fn default() -> Self {
        Line {
            bytes: [0; 768],
            len: 0,
        }
    }
}

impl Line {
    fn push(&mut self, text: &[u8]) {
        let n = text.len().min(self.bytes.len() - self.len);
        self.bytes[self.len..self.len + n].copy_from_slice(&text[..n]);
        self.len += n;
    }
}

/// A fatal signal's name and what it usually means.
pub fn signal_name(signal: i32) -> Option<&'static str> {
    Some(match signal {
        libc::SIGSEGV => "SIGSEGV (segmentation fault: an invalid memory access)",
        libc::SIGABRT => "SIGABRT (abort)",
        libc::SIGBUS => "SIGBUS (bus error)",
        libc::SIGFPE => "SIGFPE (arithmetic exception)",
        libc::SIGILL => "SIGILL (illegal instruction)",
        libc::SIGKILL => "SIGKILL (killed)",
        libc::SIGTERM => "SIGTERM (terminated)",
        libc::SIGINT => "SIGINT (interrupted)",
        libc::SIGPIPE => "SIGPIPE (broken pipe)",
        libc::SIGTRAP => "SIGTRAP (trap)",
        libc::SIGSYS => "SIGSYS (bad system call)",
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_call_is_noted_while_it_runs_and_forgotten_after() {
        let seen = during("plant", "fmi2DoStep", 1.5, || CURRENT.get());
        let site = seen.expect("noted");
        assert_eq!(site.function, "fmi2DoStep");
        assert_eq!(site.time, 1.5);
        assert!(CURRENT.get().is_none());
        // Nested: the outer call is noted again once the inner one returns.
        during("a", "outer", 0.0, || {
            during("b", "inner", 0.0, || ());
            assert_eq!(CURRENT.get().map(|s| s.function), Some("outer"));
        });
    }

    #[test]
    fn the_line_is_cut_not_overrun() {
        let mut line = Line::default();
        for _ in 0..100 {
            line.push(b"0123456789");
        }
        assert_eq!(line.len, 768);
    }
}
