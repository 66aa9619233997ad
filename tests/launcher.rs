//! The launcher on a shared host (issue 8): `celgl snap` never writes through a symlink at
//! its output names, leaves no process behind however it is stopped, and `celgl run`/`snap`
//! refuse, in one line, what would make the preload fail silently or a setting be ignored.
//!
//! What is checked is independent of celgl: file contents and link targets read back from
//! the file system, processes read from /proc, exit statuses and the lines on stderr.
//! Needs `cargo build --release` (target/release/celgl, libcelgl_shim.so and
//! libcelgl_sameseed.so), Xvfb, glxgears (mesa-utils) and a C compiler.

use std::os::unix::fs::symlink;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

fn release(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/release").join(name);
    assert!(p.exists(), "{} not found: run `cargo build --release` first", p.display());
    p
}

fn celgl() -> PathBuf {
    release("celgl")
}

fn shim() -> PathBuf {
    release("libcelgl_shim.so")
}

/// A fresh, empty folder for one test.
fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("celgl-launcher").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The launcher with a clean environment: no display (snap starts its own Xvfb), no
/// inherited preload or settings, the shim from this build.
fn launcher(exe: &Path) -> Command {
    let mut cmd = Command::new(exe);
    cmd.env_remove("DISPLAY")
        .env_remove("LD_PRELOAD")
        .env_remove("CELGL_CONFIG")
        .env_remove("CELGL_CONFIG_FILE")
        .env("CELGL_SHIM", shim());
    cmd
}

/// Asserts a refusal: a non-zero exit with exactly one line on stderr, which starts
/// "celgl: " once and contains every one of `words`; the program must not have run.
fn assert_refused(o: &Output, words: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!o.status.success(), "expected a refusal, got {}; stderr: {err}", o.status);
    assert_eq!(err.lines().count(), 1, "one line expected: {err:?}");
    assert!(err.starts_with("celgl: ") && !err.starts_with("celgl: celgl:"), "{err:?}");
    for w in words {
        assert!(err.contains(w), "{w:?} missing from {err:?}");
    }
    assert!(!out.contains("PROGRAM RAN"), "the program ran: {out:?}");
}

// ---------------------------------------------------------------------------------------
// Item 13: output names that are symlinks.

const PRECIOUS: &str = "precious, must not be overwritten\n";

/// A symlink already at any of the three output names is refused before anything runs, and
/// the file it points at is left as it was.
#[test]
fn snap_refuses_an_output_name_that_is_a_symlink() {
    for name in ["shot.png", "shot.stock.png", "shot.cel.png"] {
        let dir = scratch(&format!("symlink-{name}"));
        let victim = dir.join("victim.txt");
        std::fs::write(&victim, PRECIOUS).unwrap();
        symlink(&victim, dir.join(name)).unwrap();
        let o = launcher(&celgl())
            .args(["snap", "--frame", "2", "--timeout", "60", "--out"])
            .arg(dir.join("shot.png"))
            .args(["--", "sh", "-c", "echo PROGRAM RAN; exec glxgears -geometry 64x64"])
            .output()
            .unwrap();
        assert_refused(&o, &[name, "symbolic link"]);
        assert!(std::fs::read(&victim).unwrap() == PRECIOUS.as_bytes(), "{name}: the link's target was written");
        assert!(std::fs::symlink_metadata(dir.join(name)).unwrap().file_type().is_symlink());
    }
}

/// A symlink planted at the output names while the program runs (here by the program
/// itself) is replaced by the new file, not followed: each output is written to a
/// temporary file in the same folder and renamed over the final name.
#[test]
fn snap_replaces_a_symlink_planted_while_it_runs_instead_of_following_it() {
    let dir = scratch("symlink-planted");
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, PRECIOUS).unwrap();
    let plant = format!(
        "ln -s {v} {d}/shot.png 2>/dev/null; ln -s {v} {d}/shot.cel.png 2>/dev/null; exec glxgears -geometry 64x64",
        v = victim.display(),
        d = dir.display()
    );
    let o = launcher(&celgl())
        .args(["snap", "--frame", "2", "--timeout", "60", "--out"])
        .arg(dir.join("shot.png"))
        .args(["--", "sh", "-c", &plant])
        .output()
        .unwrap();
    assert!(o.status.success(), "snap failed: {}", String::from_utf8_lossy(&o.stderr));
    assert!(std::fs::read(&victim).unwrap() == PRECIOUS.as_bytes(), "a planted link was followed");
    for name in ["shot.png", "shot.stock.png", "shot.cel.png"] {
        let m = std::fs::symlink_metadata(dir.join(name)).unwrap();
        assert!(m.file_type().is_file(), "{name} should be a regular file now");
        let bytes = std::fs::read(dir.join(name)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "{name} is not a PNG");
    }
    // Nothing else is left in the folder: no temporary files, no reports.
    let mut left: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    left.sort();
    assert_eq!(left, ["shot.cel.png", "shot.png", "shot.stock.png", "victim.txt"]);
}

// ---------------------------------------------------------------------------------------
// Item 14: nothing survives the launcher.

/// (parent pid, start time in clock ticks, command name) of a live process; None when it is
/// gone or a zombie (a zombie has ended; only its entry waits to be reaped).
fn proc_stat(pid: u32) -> Option<(u32, u64, String)> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    let (open, close) = (s.find('(')?, s.rfind(')')?);
    let comm = s[open + 1..close].to_string();
    let f: Vec<&str> = s[close + 2..].split_whitespace().collect();
    // After the command: state, ppid, ..., starttime is field 22 of the whole line.
    if f[0] == "Z" || f[0] == "X" {
        return None;
    }
    Some((f[1].parse().ok()?, f[19].parse().ok()?, comm))
}

/// Every live descendant of `root`: (pid, start time, name).
fn descendants(root: u32) -> Vec<(u32, u64, String)> {
    let all: Vec<(u32, (u32, u64, String))> = std::fs::read_dir("/proc")
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter_map(|pid| Some((pid, proc_stat(pid)?)))
        .collect();
    let mut found = vec![root];
    let mut out = Vec::new();
    let mut i = 0;
    while i < found.len() {
        for (pid, (ppid, start, comm)) in &all {
            if *ppid == found[i] && !found.contains(pid) {
                found.push(*pid);
                out.push((*pid, *start, comm.clone()));
            }
        }
        i += 1;
    }
    out
}

/// Those of `procs` still alive (same pid and start time, so a reused pid does not count).
fn survivors(procs: &[(u32, u64, String)]) -> Vec<(u32, u64, String)> {
    procs.iter().filter(|(pid, start, _)| proc_stat(*pid).is_some_and(|s| s.1 == *start)).cloned().collect()
}

/// Those of `procs` still alive after up to `limit` (polled); any left are killed (the test
/// started them; cleaning up after a failure) and returned.
fn survivors_after(procs: &[(u32, u64, String)], limit: Duration) -> Vec<(u32, u64, String)> {
    let t0 = Instant::now();
    let mut left = survivors(procs);
    while !left.is_empty() && t0.elapsed() < limit {
        std::thread::sleep(Duration::from_millis(50));
        left = survivors(procs);
    }
    for (pid, _, _) in &left {
        // SAFETY: kill(2) on a process this test started (through the launcher), identified
        // by pid and start time just above.
        unsafe { libc::kill(*pid as i32, libc::SIGKILL) };
    }
    left
}

fn wait_with_timeout(child: &mut Child, limit: Duration) -> Option<std::process::ExitStatus> {
    let t0 = Instant::now();
    while t0.elapsed() < limit {
        if let Ok(Some(st)) = child.try_wait() {
            return Some(st);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    None
}

/// Starts `celgl snap` on a wrapper program that forks (a shell with two background
/// sleeps, never drawing), waits until Xvfb and the sleeps run, stops the launcher with
/// `signal`, and checks that no process it started (Xvfb, the shell, its children) is
/// left, by pid and start time, and no temporary file.
fn nothing_survives(signal: i32) {
    let dir = scratch(&format!("signal-{signal}"));
    let mut cmd = launcher(&celgl());
    // As from a terminal: the signal's default disposition. A background job of a
    // non-interactive shell (nohup, `cmd &` in a script) inherits SIGINT ignored, and the
    // launcher keeps an ignored disposition (test `an_ignored_sigint_stays_ignored`).
    // SAFETY: between fork and exec the closure only calls signal(2), which is
    // async-signal-safe, and allocates nothing.
    unsafe {
        cmd.pre_exec(move || {
            libc::signal(signal, libc::SIG_DFL);
            Ok(())
        })
    };
    let mut child = cmd
        .args(["snap", "--timeout", "300", "--out"])
        .arg(dir.join("shot.png"))
        .args(["--", "sh", "-c", "sleep 300 & sleep 301 & wait"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let procs = loop {
        let d = descendants(child.id());
        let sleeps = d.iter().filter(|p| p.2 == "sleep").count();
        if sleeps == 2 && d.iter().any(|p| p.2 == "Xvfb") {
            break d;
        }
        assert!(t0.elapsed() < Duration::from_secs(30), "the program did not start: {d:?}");
        std::thread::sleep(Duration::from_millis(50));
    };
    // SAFETY: kill(2) on our own child, which we have not yet reaped, so its pid is still ours.
    assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
    let status = wait_with_timeout(&mut child, Duration::from_secs(10));
    if status.is_none() {
        let _ = child.kill();
        let _ = child.wait();
    }
    let t1 = Instant::now();
    let left = survivors_after(&procs, Duration::from_secs(5));
    let status = status.unwrap_or_else(|| panic!("the launcher did not stop on signal {signal}"));
    assert!(!status.success(), "signal {signal}: {status}");
    assert!(left.is_empty(), "signal {signal}: left running {left:?} (of {procs:?})");
    // Nor its temporary folder beside the output.
    let mut files = Vec::new();
    while t1.elapsed() < Duration::from_secs(5) {
        files = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect::<Vec<_>>();
        if files.is_empty() {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(files.is_empty(), "signal {signal}: left {files:?}");
}

#[test]
fn nothing_survives_sigterm() {
    nothing_survives(libc::SIGTERM);
}

#[test]
fn nothing_survives_sigint() {
    nothing_survives(libc::SIGINT);
}

/// The launcher installs its stop handlers only over the default disposition: started with
/// SIGINT ignored (nohup, a script's background job), SIGINT does not stop it, as it would
/// not stop the program run without it; SIGTERM still does, and ends what it started.
#[test]
fn an_ignored_sigint_stays_ignored() {
    let dir = scratch("sigint-ignored");
    let mut cmd = launcher(&celgl());
    // SAFETY: between fork and exec the closure only calls signal(2), which is
    // async-signal-safe, and allocates nothing.
    unsafe {
        cmd.pre_exec(|| {
            libc::signal(libc::SIGINT, libc::SIG_IGN);
            Ok(())
        })
    };
    let mut child = cmd
        .args(["snap", "--timeout", "300", "--out"])
        .arg(dir.join("shot.png"))
        .args(["--", "sh", "-c", "sleep 300 & wait"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !descendants(child.id()).iter().any(|p| p.2 == "sleep") {
        assert!(t0.elapsed() < Duration::from_secs(30), "the program did not start");
        std::thread::sleep(Duration::from_millis(50));
    }
    let procs = descendants(child.id());
    // SAFETY: kill(2) on our own child, which we have not yet reaped, so its pid is still ours.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    // The launcher ends on a stop signal within milliseconds (its groups get SIGTERM, then
    // SIGKILL after 3 s): 5 s without exiting is not stopping.
    let after_int = wait_with_timeout(&mut child, Duration::from_secs(5));
    // SAFETY: as above; the child has not been reaped unless try_wait returned its status.
    if after_int.is_none() {
        assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGTERM) }, 0);
    }
    let status = wait_with_timeout(&mut child, Duration::from_secs(10));
    if status.is_none() {
        let _ = child.kill();
        let _ = child.wait();
    }
    let left = survivors_after(&procs, Duration::from_secs(5));
    assert!(after_int.is_none(), "an ignored SIGINT stopped the launcher: {after_int:?}");
    assert!(status.is_some(), "SIGTERM did not stop the launcher");
    assert!(left.is_empty(), "left running {left:?}");
}

#[test]
fn nothing_survives_sigkill() {
    nothing_survives(libc::SIGKILL);
}

// ---------------------------------------------------------------------------------------
// Item 15: what would be silently ignored.

/// Hard-links (or copies) `from` to `to`.
fn place(from: &Path, to: &Path) {
    if std::fs::hard_link(from, to).is_err() {
        std::fs::copy(from, to).unwrap();
    }
}

/// LD_PRELOAD splits on spaces and colons: a shim installed under such a path would not be
/// preloaded, and the program would run unshaded without a word. `run` and `snap` refuse,
/// whether the path comes from where the launcher is installed or from CELGL_SHIM.
#[test]
fn a_shim_path_with_a_space_or_colon_is_refused() {
    for (i, folder) in ["with space", "with:colon"].into_iter().enumerate() {
        let dir = scratch(&format!("path-{i}")).join(folder);
        std::fs::create_dir_all(&dir).unwrap();
        place(&celgl(), &dir.join("celgl"));
        place(&shim(), &dir.join("libcelgl_shim.so"));
        let prog = ["--", "sh", "-c", "echo PROGRAM RAN"];
        // Installed there: the shim next to the launcher.
        let o = launcher(&dir.join("celgl")).env_remove("CELGL_SHIM").arg("run").args(prog).output().unwrap();
        assert_refused(&o, &[folder, "LD_PRELOAD"]);
        let o = launcher(&dir.join("celgl")).env_remove("CELGL_SHIM").arg("snap").args(prog).output().unwrap();
        assert_refused(&o, &[folder, "LD_PRELOAD"]);
        // Named by CELGL_SHIM.
        let o =
            launcher(&celgl()).env("CELGL_SHIM", dir.join("libcelgl_shim.so")).arg("run").args(prog).output().unwrap();
        assert_refused(&o, &[folder, "LD_PRELOAD"]);
    }
    // The same check passes an ordinary path: the program runs.
    let o = launcher(&celgl()).args(["run", "--", "sh", "-c", "echo PROGRAM RAN"]).output().unwrap();
    assert!(o.status.success() && String::from_utf8_lossy(&o.stdout).contains("PROGRAM RAN"), "{o:?}");
}

/// `--set=KEY=VALUE` is checked as `--set KEY=VALUE` is, with the same one-line message,
/// before the program starts.
#[test]
fn set_with_an_equals_sign_is_checked_like_set_with_a_space() {
    let prog = ["--", "sh", "-c", "echo PROGRAM RAN"];
    let spaced = launcher(&celgl()).args(["run", "--set", "mode=bogus"]).args(prog).output().unwrap();
    let joined = launcher(&celgl()).args(["run", "--set=mode=bogus"]).args(prog).output().unwrap();
    assert_refused(&spaced, &["mode", "bogus"]);
    assert_refused(&joined, &["mode", "bogus"]);
    assert_eq!(spaced.stderr, joined.stderr);
    let snap = launcher(&celgl()).args(["snap", "--set=threshold=2"]).args(prog).output().unwrap();
    assert_refused(&snap, &["threshold"]);
}

// ---------------------------------------------------------------------------------------
// Issue 9, item 12: snap's same seed (libcelgl_sameseed.so).

/// A program that reads the wall clock three ways and its pid, itself and through a shared
/// library, then reads the clock again after the still period.
const SEEDED_C: &str = r#"
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <sys/syscall.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>
int lib_getpid(void);
static double wall(void) { struct timeval tv; gettimeofday(&tv, 0); return tv.tv_sec + tv.tv_usec * 1e-6; }
int main(void) {
  struct timeval tv; gettimeofday(&tv, 0);
  struct timespec ts; clock_gettime(CLOCK_REALTIME, &ts);
  printf("wall %ld.%06ld %ld.%09ld %ld\n", (long)tv.tv_sec, (long)tv.tv_usec, (long)ts.tv_sec, ts.tv_nsec, (long)time(0));
  printf("pid %d lib %d real %ld\n", getpid(), lib_getpid(), (long)syscall(SYS_getpid));
  printf("kill-esrch %d\n", kill(getpid(), 0) == -1 && errno == ESRCH);
  fflush(stdout);
  for (int i = 0; i < 100; i++) wall();
  usleep(2200000);
  double a = wall(); usleep(300000); double b = wall();
  printf("runs %.0f\n", (b - a) * 1000);
  return 0;
}
"#;

/// Under libcelgl_sameseed.so two runs read the same wall clock (the fixed epoch, to the
/// microsecond) and the same pid from the program itself, where the real ones differ; a
/// library's getpid is the real pid (libglvnd and Mesa use theirs), the program's cannot
/// reach another process, and after the still period the clock runs at the real rate.
#[test]
fn sameseed_fixes_the_clock_and_the_programs_pid_at_start() {
    use celgl_launcher::cc::compile_c;
    let d = scratch("sameseed");
    std::fs::write(d.join("lib.c"), "#include <unistd.h>\nint lib_getpid(void) { return getpid(); }\n").unwrap();
    std::fs::write(d.join("seeded.c"), SEEDED_C).unwrap();
    compile_c(&d.join("lib.c"), &d.join("libpidof.so"), &["-shared", "-fPIC"], &[]).unwrap_or_else(|e| panic!("{e}"));
    let (l, rpath) = (format!("-L{}", d.display()), format!("-Wl,-rpath,{}", d.display()));
    compile_c(&d.join("seeded.c"), &d.join("seeded"), &[&l, &rpath], &["pidof"]).unwrap_or_else(|e| panic!("{e}"));
    let run = |preload: bool| {
        let mut cmd = Command::new(d.join("seeded"));
        cmd.env_remove("LD_PRELOAD");
        if preload {
            cmd.env("LD_PRELOAD", release("libcelgl_sameseed.so"));
        }
        let o = cmd.output().unwrap();
        assert!(o.status.success(), "{o:?}");
        String::from_utf8(o.stdout).unwrap()
    };
    let field = |out: &str, key: &str| -> Vec<String> {
        let line = out.lines().find(|l| l.starts_with(key)).unwrap_or_else(|| panic!("{key} in {out}"));
        line.split_whitespace().skip(1).map(String::from).collect()
    };
    let (a, b) = (run(true), run(true));
    assert_eq!(field(&a, "wall"), ["1700000000.000000", "1700000000.000000000", "1700000000"], "{a}");
    assert_eq!(field(&a, "wall"), field(&b, "wall"));
    for out in [&a, &b] {
        let pid = field(out, "pid");
        assert_eq!(pid[0], "4198400", "the program's own pid: {out}");
        assert_eq!(pid[2], pid[4], "a library's getpid must be the real pid: {out}");
        assert_eq!(field(out, "kill-esrch"), ["1"], "{out}");
        let ms: f64 = field(out, "runs")[0].parse().unwrap();
        assert!((250.0..2000.0).contains(&ms), "after the still period 300 ms should pass, not {ms}: {out}");
    }
    // Without it: the real clock and pid, different in two runs (the test can fail).
    let (x, y) = (run(false), run(false));
    assert_ne!(field(&x, "wall"), field(&a, "wall"), "{x}");
    assert_ne!(field(&x, "pid")[0], field(&y, "pid")[0], "{x}{y}");
    assert_eq!(field(&x, "pid")[0], field(&x, "pid")[4], "{x}");
}

/// snap preloads the same-seed library by default: where it is missing, snap refuses in one
/// line naming it and --no-same-seed, before the program runs; `--help` documents the option.
#[test]
fn snap_without_the_sameseed_library_is_refused_unless_told() {
    let dir = scratch("no-sameseed");
    place(&celgl(), &dir.join("celgl"));
    place(&shim(), &dir.join("libcelgl_shim.so"));
    let o = launcher(&dir.join("celgl"))
        .env("CELGL_SHIM", dir.join("libcelgl_shim.so"))
        .args(["snap", "--out"])
        .arg(dir.join("shot.png"))
        .args(["--", "sh", "-c", "echo PROGRAM RAN"])
        .output()
        .unwrap();
    assert_refused(&o, &["libcelgl_sameseed.so", "--no-same-seed"]);
    let help = launcher(&celgl()).arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(help.contains("--no-same-seed") && help.contains("same clock and pid"), "{help}");
}
