//! celgl's own input and output never hurt the host (issue 8): whatever the settings name and
//! whatever state the program's standard error is in, the program runs to its normal exit,
//! renders as it would with those settings (bad ones at their defaults), and celgl says what
//! it refused in one line each.
//!
//! * stderr on /dev/full or a pipe whose reader has gone (SIGPIPE ignored): a bad setting's
//!   message cannot be written, and that is not the program's problem;
//! * CELGL_CONFIG_FILE or log= naming a FIFO, /dev/zero or a huge file: refused, no hang, no
//!   unbounded read;
//! * log= and capture= names that cannot be opened are reported once; a non-UTF-8 item in
//!   CELGL_CONFIG is rejected alone; a UTF-8 byte-order mark in a settings file is skipped;
//! * a symbolic link planted at a log= or capture= name is refused and its target untouched.
//!
//! The reference for every image is the same scene rendered with plain settings through the
//! ordinary helper; the programs are `tests/scenes/scene.c` and two small ones in
//! `tests/programs/`.

mod common;
use common::*;

use std::ffi::OsStr;
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A program from tests/programs/, compiled once per test process (to a per-process name,
/// renamed into place, so parallel test processes never run a half-written binary).
fn program(name: &str, libs: &[&str]) -> PathBuf {
    test_program(name, libs)
}

fn stderr_wrap() -> PathBuf {
    program("stderr_wrap", &[])
}

fn swap_capture() -> PathBuf {
    program("swap_capture", &["OSMesa", "GLU", "m"])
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

/// `scene sphere_dir` with the shim and `env`.
fn scene(dir: &Path, env: &[(&str, &OsStr)]) -> Run {
    scene_via(None, dir, env)
}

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

fn lines(s: &str) -> Vec<&str> {
    s.lines().collect()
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

// --- 2. files that are not regular, or too big -----------------------------------------------

/// Makes a FIFO with mkfifo(1) (no reader or writer ever opens it but celgl).
fn fifo(dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(name);
    let st = Command::new("mkfifo").arg(&p).status().expect("mkfifo");
    assert!(st.success());
    p
}

#[test]
fn fifo_as_settings_file_is_refused_without_hanging() {
    let dir = scratch("fifo-conf");
    let f = fifo(&dir, "celgl.conf");
    let r = scene(&dir, &[("CELGL_CONFIG", os("")), ("CELGL_CONFIG_FILE", f.as_os_str())]);
    assert_ok(&r, "CELGL_CONFIG_FILE=FIFO");
    let l = lines(&r.stderr);
    assert_eq!(l.len(), 1, "one line: {:?}", r.stderr);
    assert!(l[0].contains(f.to_str().unwrap()) && l[0].contains("not a regular file"), "{}", l[0]);
    assert!(r.image == reference(""), "defaults apply");
}

#[test]
fn fifo_as_log_file_is_refused_without_hanging() {
    let dir = scratch("fifo-log");
    let f = fifo(&dir, "celgl.log");
    // mode=auto logs a line at the first split primitive: the log is opened then.
    let config = format!("log={}", f.display());
    let r = scene(&dir, &[("CELGL_CONFIG", os(&config))]);
    assert_ok(&r, "log=FIFO");
    let l = lines(&r.stderr);
    assert_eq!(l.len(), 1, "one line: {:?}", r.stderr);
    assert!(l[0].contains(f.to_str().unwrap()) && l[0].contains("not a regular file"), "{}", l[0]);
    assert!(r.image == reference(""));
}

#[test]
fn dev_zero_as_settings_file_is_refused() {
    let dir = scratch("zero");
    let r = scene(&dir, &[("CELGL_CONFIG", os("")), ("CELGL_CONFIG_FILE", os("/dev/zero"))]);
    assert_ok(&r, "CELGL_CONFIG_FILE=/dev/zero");
    let l = lines(&r.stderr);
    assert_eq!(l.len(), 1, "one line: {:?}", r.stderr);
    assert!(l[0].contains("/dev/zero") && l[0].contains("not a regular file"), "{}", l[0]);
    assert!(r.image == reference(""));
}

#[test]
fn settings_file_over_one_mib_is_refused_whole() {
    let dir = scratch("big");
    let file = dir.join("big.conf");
    // 2 MiB of a valid setting: the file is refused, so threshold stays at its default.
    let line = "threshold=0.3\n";
    std::fs::write(&file, line.repeat(2 * 1024 * 1024 / line.len() + 1)).unwrap();
    let r = scene(&dir, &[("CELGL_CONFIG", os("")), ("CELGL_CONFIG_FILE", file.as_os_str())]);
    assert_ok(&r, "2 MiB settings file");
    let l = lines(&r.stderr);
    assert_eq!(l.len(), 1, "one line: {:?}", r.stderr);
    assert!(l[0].contains(file.to_str().unwrap()) && l[0].contains("1 MiB"), "{}", l[0]);
    assert!(r.image == reference(""), "nothing of the refused file applies");
    assert!(reference("threshold=0.3") != reference(""), "the setting would show");
}

#[test]
fn repeated_problems_are_capped() {
    let dir = scratch("many");
    let file = dir.join("many.conf");
    // 60,000 bad lines of 3 kinds (one of them different on every line) after a good one,
    // under 1 MiB in all.
    let mut text = String::from("threshold=0.3\n");
    for i in 0..20_000 {
        text.push_str(&format!("style=plaid\nnonsense\nbogus{i}=1\n"));
    }
    assert!(text.len() < 1 << 20);
    std::fs::write(&file, &text).unwrap();
    let list: String = (0..5_000).map(|i| format!("x{i}=1,")).collect();
    let r = scene(&dir, &[("CELGL_CONFIG", os(&list)), ("CELGL_CONFIG_FILE", file.as_os_str())]);
    assert_ok(&r, "many bad lines");
    let l = lines(&r.stderr);
    assert!(l.len() <= 12, "at most a dozen lines, got {}: {:?}", l.len(), &l[..l.len().min(20)]);
    assert!(l.iter().any(|s| s.contains("plaid") && s.contains("more")), "{l:?}");
    assert!(l.iter().any(|s| s.contains("more")), "{l:?}");
    assert!(r.image == reference("threshold=0.3"), "the good line applies");
}

// --- 3. unopenable names, non-UTF-8 and BOM --------------------------------------------------

#[test]
fn log_file_that_cannot_be_opened_is_reported_once() {
    let dir = scratch("log-missing");
    let path = dir.join("no-such-folder/celgl.log");
    let config = format!("log={},fault=100", path.display()); // several log lines would follow
    let r = scene(&dir, &[("CELGL_CONFIG", os(&config))]);
    assert_ok(&r, "unopenable log");
    let l = lines(&r.stderr);
    assert_eq!(l.len(), 1, "one line: {:?}", r.stderr);
    assert!(l[0].contains(path.to_str().unwrap()) && l[0].starts_with("celgl: "), "{}", l[0]);
}

/// Runs swap_capture with `config` (capture at the first swap).
fn capture_run(dir: &Path, config: &str) -> Run {
    let out = dir.join("frame.rgba");
    let bin = swap_capture();
    run(&[bin.as_os_str(), os(&W.to_string()), os(&H.to_string())], &out, &[("CELGL_CONFIG", os(config))])
}

/// RGBA rows of a PNG, bottom row first (as the program's buffer).
fn png_bottom_up(path: &Path) -> Vec<u8> {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!((info.width as usize, info.height as usize), (W, H));
    assert_eq!(info.color_type, png::ColorType::Rgba);
    buf[..info.buffer_size()].chunks(W * 4).rev().flatten().copied().collect()
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[test]
fn capture_writes_the_frame_and_leaves_no_temporary_files() {
    let dir = scratch("capture");
    let cap = dir.join("shot");
    std::fs::create_dir(&cap).unwrap();
    let png = cap.join("c.png");
    let r = capture_run(&dir, &format!("capture={},capture_frame=1", png.display()));
    assert_ok(&r, "capture");
    assert!(r.stderr.is_empty(), "silent: {:?}", r.stderr);
    assert_eq!(png_bottom_up(&png), r.image, "the PNG is the frame the program drew");
    let report = std::fs::read_to_string(cap.join("c.png.txt")).unwrap();
    assert!(report.starts_with("frames: 1\nsize: 64x64\n"), "{report}");
    assert_eq!(names_in(&cap), ["c.png", "c.png.txt"], "nothing else left in the folder");
}

#[test]
fn capture_file_that_cannot_be_written_is_reported_once() {
    let dir = scratch("capture-missing");
    let png = dir.join("no-such-folder/c.png");
    let r = capture_run(&dir, &format!("capture={},capture_frame=1", png.display()));
    assert_ok(&r, "unwritable capture");
    let l = lines(&r.stderr);
    assert_eq!(l.len(), 1, "one line: {:?}", r.stderr);
    assert!(l[0].contains(png.to_str().unwrap()) && l[0].starts_with("celgl: "), "{}", l[0]);
}

#[test]
fn non_utf8_item_in_celgl_config_rejects_only_that_item() {
    let dir = scratch("utf8");
    let r = scene(&dir, &[("CELGL_CONFIG", OsStr::from_bytes(b"threshold=0.3,style=\xffplaid,mode=auto"))]);
    assert_ok(&r, "non-UTF-8 CELGL_CONFIG");
    let l = lines(&r.stderr);
    assert_eq!(l.len(), 1, "one line: {:?}", r.stderr);
    assert!(l[0].contains("CELGL_CONFIG") && l[0].contains("UTF-8"), "{}", l[0]);
    assert!(r.image == reference("threshold=0.3"), "the other items apply");
}

#[test]
fn byte_order_mark_in_settings_file_is_skipped() {
    let dir = scratch("bom");
    let file = dir.join("bom.conf");
    std::fs::write(&file, "\u{feff}threshold=0.3\n").unwrap();
    let r = scene(&dir, &[("CELGL_CONFIG", os("")), ("CELGL_CONFIG_FILE", file.as_os_str())]);
    assert_ok(&r, "settings file with a BOM");
    assert!(r.stderr.is_empty(), "no message: {:?}", r.stderr);
    assert!(r.image == reference("threshold=0.3"), "the first line applies");
}

// --- 4. symbolic links at output names --------------------------------------------------------

const PRECIOUS: &str = "precious contents\n";

/// A file with known contents and a symbolic link to it at `link`.
fn planted_link(dir: &Path, link: &Path) -> PathBuf {
    let target = dir.join("target.txt");
    std::fs::write(&target, PRECIOUS).unwrap();
    std::os::unix::fs::symlink(&target, link).unwrap();
    target
}

fn assert_untouched(target: &Path, link: &Path) {
    assert_eq!(std::fs::read_to_string(target).unwrap(), PRECIOUS, "the link's target was written");
    assert!(std::fs::symlink_metadata(link).unwrap().file_type().is_symlink(), "the link was replaced");
}

#[test]
fn symlink_at_log_name_is_refused() {
    let dir = scratch("log-link");
    let log = dir.join("celgl.log");
    let target = planted_link(&dir, &log);
    let r = scene(&dir, &[("CELGL_CONFIG", os(&format!("log={}", log.display())))]);
    assert_ok(&r, "log= symlink");
    assert_untouched(&target, &log);
    let l = lines(&r.stderr);
    assert_eq!(l.len(), 1, "one line: {:?}", r.stderr);
    assert!(l[0].contains(log.to_str().unwrap()) && l[0].contains("symbolic link"), "{}", l[0]);
}

#[test]
fn symlink_at_capture_name_is_refused() {
    let dir = scratch("capture-link");
    let png = dir.join("c.png");
    let target = planted_link(&dir, &png);
    let r = capture_run(&dir, &format!("capture={},capture_frame=1", png.display()));
    assert_ok(&r, "capture= symlink");
    assert_untouched(&target, &png);
    let l = lines(&r.stderr);
    assert_eq!(l.len(), 1, "one line: {:?}", r.stderr);
    assert!(l[0].contains(png.to_str().unwrap()) && l[0].contains("symbolic link"), "{}", l[0]);
    assert!(!dir.join("c.png.txt").exists(), "no report for a frame not written");
}

#[test]
fn symlink_at_capture_report_name_is_refused() {
    let dir = scratch("report-link");
    let png = dir.join("c.png");
    let txt = dir.join("c.png.txt");
    let target = planted_link(&dir, &txt);
    let r = capture_run(&dir, &format!("capture={},capture_frame=1", png.display()));
    assert_ok(&r, "capture report symlink");
    assert_untouched(&target, &txt);
    assert_eq!(png_bottom_up(&png), r.image, "the PNG itself is written");
    let l = lines(&r.stderr);
    assert_eq!(l.len(), 1, "one line: {:?}", r.stderr);
    assert!(l[0].contains(txt.to_str().unwrap()) && l[0].contains("symbolic link"), "{}", l[0]);
}
