//! celgl's own input and output never hurt the host (issue 8): whatever the settings name and
//! whatever state the program's standard error is in, the program runs to its normal exit,
//! renders as it would with those settings (bad ones at their defaults), and celgl says what
//! it refused in one line each.
//!
//! * stderr on /dev/full or a pipe whose reader has gone (SIGPIPE ignored): a bad setting's
//!   message cannot be written, and that is not the program's problem.
//!
//! The reference for every image is the same scene rendered with plain settings through the
//! ordinary helper; the programs are `tests/scenes/scene.c` and `tests/programs/stderr_wrap.c`.

mod common;
use common::*;

use std::collections::HashMap;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// A program from tests/programs/, compiled once per test process (to a per-process name,
/// renamed into place, so parallel test processes never run a half-written binary).
fn program(name: &str, libs: &[&str]) -> PathBuf {
    static BUILT: Mutex<Option<HashMap<String, PathBuf>>> = Mutex::new(None);
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(p) = built.get_or_insert_with(HashMap::new).get(name) {
        return p.clone();
    }
    let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("tests/programs/{name}.c"));
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("celgl-programs");
    std::fs::create_dir_all(&dir).unwrap();
    let bin = dir.join(name);
    let tmp = dir.join(format!("{name}.{}.tmp", std::process::id()));
    let out = Command::new("gcc").arg("-O1").arg(&src).arg("-o").arg(&tmp).args(libs).output().expect("run gcc");
    assert!(out.status.success(), "compiling {name}.c failed:\n{}", String::from_utf8_lossy(&out.stderr));
    std::fs::rename(&tmp, &bin).unwrap();
    built.as_mut().unwrap().insert(name.to_string(), bin.clone());
    bin
}

fn stderr_wrap() -> PathBuf {
    program("stderr_wrap", &[])
}

/// A fresh folder for one test's files.
fn scratch(test: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = artifact_dir().join(format!("host-io-{test}-{}-{}", std::process::id(), N.fetch_add(1, Ordering::SeqCst)));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// How a run ended.
struct Run {
    status: ExitStatus,
    stderr: String,
    /// The raw RGBA image the program wrote.
    image: Vec<u8>,
}

/// Generous: the machine running the tests may be loaded; a hang is forever.
const HANG_LIMIT: Duration = Duration::from_secs(30);

/// Runs `argv` (program first, OUT last is `out`) with the shim preloaded and `env`, no other
/// CELGL_ variable, stderr to a file; kills it and fails the test if it runs past HANG_LIMIT.
fn run(argv: &[&OsStr], out: &Path, env: &[(&str, &OsStr)]) -> Run {
    let dir = out.parent().unwrap();
    let err_path = dir.join(format!("{}.stderr", out.file_name().unwrap().to_string_lossy()));
    let mut cmd = Command::new(argv[0]);
    cmd.args(&argv[1..]).arg(out);
    cmd.env_remove("LD_PRELOAD");
    for (k, _) in std::env::vars_os() {
        if k.to_string_lossy().starts_with("CELGL_") {
            cmd.env_remove(&k);
        }
    }
    cmd.env("LD_PRELOAD", shim_path());
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.stdin(Stdio::null()).stdout(Stdio::null()).stderr(std::fs::File::create(&err_path).unwrap());
    let mut child = cmd.spawn().expect("start the program");
    let start = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if start.elapsed() > HANG_LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{argv:?} with {env:?} still running after {HANG_LIMIT:?}: the host hangs");
        }
        std::thread::sleep(Duration::from_millis(20)); // polling for exit, not synchronisation
    };
    let stderr = std::fs::read_to_string(&err_path).unwrap_or_default();
    let image = std::fs::read(out).unwrap_or_default();
    Run { status, stderr, image }
}

const W: usize = 64;
const H: usize = 64;

fn scene_via(wrap: Option<&str>, dir: &Path, env: &[(&str, &OsStr)]) -> Run {
    static N: AtomicUsize = AtomicUsize::new(0);
    let out = dir.join(format!("scene-{}.rgba", N.fetch_add(1, Ordering::SeqCst)));
    let wrapper = stderr_wrap();
    let (w, h) = (W.to_string(), H.to_string());
    let mut argv: Vec<&OsStr> = Vec::new();
    if let Some(mode) = wrap {
        argv.push(wrapper.as_os_str());
        argv.push(OsStr::new(mode));
    }
    argv.extend([scene_binary().as_os_str(), OsStr::new("sphere_dir"), OsStr::new(&w), OsStr::new(&h)]);
    run(&argv, &out, env)
}

/// The reference: `sphere_dir` through the ordinary helper with CELGL_CONFIG=`config`.
fn reference(config: &str) -> Vec<u8> {
    render("sphere_dir", W, H, Some(config), &[]).image.data
}

fn os(s: &str) -> &OsStr {
    OsStr::new(s)
}

fn assert_ok(r: &Run, what: &str) {
    assert!(r.status.success(), "{what}: the program failed ({}); stderr: {:?}", r.status, r.stderr);
    assert_eq!(r.image.len(), W * H * 4, "{what}: no image");
}

// --- 1. stderr that cannot be written ---------------------------------------------------------

#[test]
fn bad_setting_with_unwritable_stderr_does_not_hurt_the_host() {
    let dir = scratch("stderr");
    let want = reference("");
    for mode in ["full", "closed-pipe"] {
        // A bad setting (one message), and logging to that stderr with an internal error.
        for config in ["bogus=1", "bogus=1,style=plaid,log=stderr", "log=stderr,fault=100"] {
            let r = scene_via(Some(mode), &dir, &[("CELGL_CONFIG", os(config))]);
            assert_ok(&r, &format!("stderr {mode}, CELGL_CONFIG={config}"));
            if !config.contains("fault") {
                assert!(r.image == want, "stderr {mode}, {config}: not the default rendering");
            }
        }
    }
}
