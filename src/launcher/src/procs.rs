//! Ending what the launcher started, however the launcher ends.
//!
//! * Each program (and Xvfb) runs in its own process group, so that ending the group ends the
//!   children a wrapper (`sh -c ...`) forked too, and so that a terminal's Ctrl-C or
//!   `timeout`'s signal to the launcher's group reaches the launcher alone, which then ends
//!   them in order.
//! * SIGINT, SIGTERM and SIGHUP become a flag that the launcher's waiting loops read: they
//!   return an error, and the guards' `Drop` end the groups on the way out.
//! * Every direct child gets PR_SET_PDEATHSIG, so that it is signalled when the launcher dies
//!   even by SIGKILL; and a watchdog process (this same executable, `celgl __watchdog`) holds
//!   the read end of a pipe from the launcher: when the launcher dies without saying "done",
//!   the pipe reaches end-of-file and the watchdog ends every group it was told about, the
//!   grandchildren included, which PR_SET_PDEATHSIG does not reach.

use std::io::{BufRead, Write};
use std::os::unix::process::CommandExt;
use std::process::{Child, ChildStdin, Command, ExitCode, Stdio};
use std::sync::atomic::{AtomicI32, Ordering};
use std::time::{Duration, Instant};

/// The hidden subcommand that runs the watchdog.
pub const WATCHDOG: &str = "__watchdog";

/// The last stop signal received, 0 for none. Global because a signal handler can reach
/// nothing else; an atomic store is async-signal-safe.
static CAUGHT: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(sig: libc::c_int) {
    CAUGHT.store(sig, Ordering::SeqCst);
}

/// Makes SIGINT, SIGTERM and SIGHUP set the flag `caught` reads, except those the launcher
/// was started with ignored (a background job's SIGINT), which stay ignored.
pub fn catch_stop_signals() {
    for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        // SAFETY: sigaction(2) with fully initialised structs (zeroed, then the mask emptied
        // by sigemptyset); the handler only stores to an atomic, which is async-signal-safe.
        unsafe {
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            libc::sigemptyset(&mut sa.sa_mask);
            sa.sa_flags = libc::SA_RESTART;
            let mut old: libc::sigaction = std::mem::zeroed();
            if libc::sigaction(sig, &sa, &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN {
                libc::sigaction(sig, &old, std::ptr::null_mut());
            }
        }
    }
}

/// The stop signal received since `catch_stop_signals`, if any.
pub fn caught() -> Option<i32> {
    match CAUGHT.load(Ordering::SeqCst) {
        0 => None,
        s => Some(s),
    }
}

/// An error when a stop signal has arrived.
pub fn check_stop() -> Result<(), String> {
    match caught() {
        None => Ok(()),
        Some(s) => Err(format!("stopped by {}; ended what it had started", signal_name(s))),
    }
}

fn signal_name(sig: i32) -> String {
    match sig {
        libc::SIGINT => "SIGINT".into(),
        libc::SIGTERM => "SIGTERM".into(),
        libc::SIGHUP => "SIGHUP".into(),
        s => format!("signal {s}"),
    }
}

/// Sets `cmd` up to run in its own process group and to receive `death_signal` when the
/// launcher dies.
pub fn own_group_dying_with_us(cmd: &mut Command, death_signal: i32) {
    cmd.process_group(0);
    dying_with_us(cmd, death_signal);
}

/// The child gets `death_signal` when the launcher dies (PR_SET_PDEATHSIG), staying in the
/// launcher's process group (so the terminal's Ctrl-C reaches both, as for `celgl view`).
pub fn dying_with_us(cmd: &mut Command, death_signal: i32) {
    // The real pid from the kernel: under libcelgl_sameseed.so (`celgl snap -- celgl view`)
    // getpid answers a fixed number, which the child's getppid would never match.
    // SAFETY: the getpid system call takes no arguments and cannot fail.
    let parent = unsafe { libc::syscall(libc::SYS_getpid) } as libc::pid_t;
    // SAFETY: the closure runs in the child between fork and exec, where only
    // async-signal-safe calls are allowed: prctl(2) and getppid(2) are plain system calls,
    // and io::Error::last_os_error / from_raw_os_error only read errno and build a value
    // without allocating.
    unsafe {
        cmd.pre_exec(move || {
            if libc::prctl(libc::PR_SET_PDEATHSIG, death_signal as libc::c_ulong) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // The launcher may have died before prctl took effect; then nothing would signal
            // this child, so it does not start.
            if libc::getppid() != parent {
                return Err(std::io::Error::from_raw_os_error(libc::ESRCH));
            }
            Ok(())
        });
    }
}

/// Sends `sig` to the process group `pgid`; false when there is no such group.
fn signal_group(pgid: u32, sig: i32) -> bool {
    // SAFETY: kill(2) with a negative pid signals that process group; no memory is involved.
    unsafe { libc::kill(-(pgid as libc::pid_t), sig) == 0 }
}

/// Ends the process group led by `child`: SIGTERM to the group, up to `grace` for the leader
/// to exit, then SIGKILL to whatever of the group is left; reaps the leader.
pub fn end_group(child: &mut Child, grace: Duration) {
    let pgid = child.id();
    if let Ok(None) = child.try_wait() {
        signal_group(pgid, libc::SIGTERM);
        let t0 = Instant::now();
        while t0.elapsed() < grace {
            if let Ok(Some(_)) = child.try_wait() {
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    // The leader may be gone while a child it forked still holds the group; SIGKILL reaches
    // those stragglers. (A group id is not reused while a member lives; with none left the
    // kill finds no group, short of the id being reused in the moment since the leader was
    // reaped.)
    signal_group(pgid, libc::SIGKILL);
    let _ = child.wait();
}

/// A process group that is ended when this is dropped (and by the watchdog if the launcher
/// dies first).
pub struct Group<'w> {
    pub child: Child,
    watchdog: &'w Watchdog,
    grace: Duration,
}

impl<'w> Group<'w> {
    /// Spawns `cmd` (set up by `own_group_dying_with_us`) and tells the watchdog about it.
    pub fn spawn(cmd: &mut Command, watchdog: &'w Watchdog, grace: Duration) -> std::io::Result<Group<'w>> {
        let child = cmd.spawn()?;
        watchdog.watch(child.id());
        Ok(Group { child, watchdog, grace })
    }
}

impl Drop for Group<'_> {
    fn drop(&mut self) {
        end_group(&mut self.child, self.grace);
        self.watchdog.unwatch(self.child.id());
    }
}

/// The watchdog: a process of its own that ends the groups it was told about when the
/// launcher dies without saying "done" (see the module documentation).
pub struct Watchdog {
    child: Child,
    /// The write end of the pipe; None once "done" was sent.
    pipe: Option<ChildStdin>,
}

impl Watchdog {
    pub fn start() -> Result<Watchdog, String> {
        // /proc/self/exe works even when the executable was replaced since it started.
        let mut cmd = Command::new("/proc/self/exe");
        cmd.arg(WATCHDOG).stdin(Stdio::piped()).stdout(Stdio::null()).stderr(Stdio::null());
        // Its own group: the signals meant for the launcher's group do not reach it.
        cmd.process_group(0);
        let mut child = cmd.spawn().map_err(|e| format!("cannot start the watchdog process: {e}"))?;
        let pipe = child.stdin.take();
        Ok(Watchdog { child, pipe })
    }

    fn send(&self, line: &str) {
        if let Some(mut p) = self.pipe.as_ref() {
            // A failed write means the watchdog is gone; there is nothing better to do then.
            let _ = writeln!(p, "{line}");
        }
    }

    /// The watchdog ends group `pgid` if the launcher dies.
    pub fn watch(&self, pgid: u32) {
        self.send(&format!("+{pgid}"));
    }

    /// The watchdog removes the folder `dir` (the launcher's temporary files) if the
    /// launcher dies.
    pub fn remove_on_death(&self, dir: &std::path::Path) {
        self.send(&format!("rm {}", dir.display()));
    }

    /// Group `pgid` was ended by the launcher itself.
    pub fn unwatch(&self, pgid: u32) {
        self.send(&format!("-{pgid}"));
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        // Everything was ended on the way here: the watchdog leaves without touching anything.
        self.send("done");
        self.pipe = None;
        let _ = self.child.wait();
    }
}

/// `celgl __watchdog`: reads `+PGID`, `-PGID`, `rm DIR` and `done` lines; at end-of-file
/// without `done` (the launcher died), ends every group still listed and removes the folders.
pub fn run_watchdog() -> ExitCode {
    let mut groups: Vec<u32> = Vec::new();
    let mut dirs: Vec<std::path::PathBuf> = Vec::new();
    for line in std::io::stdin().lock().lines() {
        let Ok(line) = line else { break };
        let line = line.trim();
        if line == "done" {
            return ExitCode::SUCCESS;
        }
        if let Some(Ok(g)) = line.strip_prefix('+').map(str::parse) {
            groups.push(g);
        } else if let Some(Ok(g)) = line.strip_prefix('-').map(str::parse::<u32>) {
            groups.retain(|&x| x != g);
        } else if let Some(d) = line.strip_prefix("rm ") {
            dirs.push(d.into());
        }
    }
    for &g in &groups {
        signal_group(g, libc::SIGTERM);
    }
    let t0 = Instant::now();
    while t0.elapsed() < Duration::from_secs(2) && groups.iter().any(|&g| signal_group(g, 0)) {
        std::thread::sleep(Duration::from_millis(20));
    }
    for &g in &groups {
        signal_group(g, libc::SIGKILL);
    }
    for d in &dirs {
        // remove_dir_all does not follow a symlink put in the folder's place.
        let _ = std::fs::remove_dir_all(d);
    }
    ExitCode::SUCCESS
}
