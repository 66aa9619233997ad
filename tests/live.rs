//! Changing celgl in a running program: SIGUSR1 and the toggle key switch between stock and
//! cel-shaded, a settings file is read again when it changes, and settings files are found
//! per program in the user's config folder.
//!
//! The program (tests/programs/live.c, toggle_key.c) draws one lit quad with L.n = 0.8 and
//! prints its centre pixel each frame. The expectations are independent of celgl: GL's own
//! lighting for stock (diffuse factor 0.8), and the seed's colours for cel-shaded (lit:
//! C_i = a_g a_m + d_l d_m; shadow: C_s = a_g a_m), from GL's default ambient terms.

mod common;

use common::{shim_path, test_program, Xvfb};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh folder (also the config home, so no user's settings files apply).
fn scratch(test: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "celgl-live-{test}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const LIT: [f64; 3] = [0.04 + 0.8, 0.04 + 0.4, 0.04 + 0.2];
const SHADOW: [f64; 3] = [0.04; 3];
const STOCK: [f64; 3] = [0.04 + 0.8 * 0.8, 0.04 + 0.8 * 0.4, 0.04 + 0.8 * 0.2];

/// Runs a program with the shim and `env`; the frames' centre pixels, and stderr.
fn run(bin: &Path, args: &[&str], env: &[(&str, &str)], home: &Path) -> (Vec<[u8; 3]>, String) {
    let mut cmd = Command::new(bin);
    cmd.args(args)
        .env("LD_PRELOAD", shim_path())
        .env("XDG_CONFIG_HOME", home)
        .env_remove("CELGL_CONFIG")
        .env_remove("CELGL_CONFIG_FILE")
        .stdin(Stdio::null());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{} {args:?} failed: {:?}\n{stdout}{stderr}", bin.display(), out.status);
    let frames = stdout
        .lines()
        .filter_map(|l| {
            let v: Vec<u8> = l.strip_prefix("frame ")?.split(' ').skip(1).filter_map(|x| x.parse().ok()).collect();
            (v.len() == 3).then(|| [v[0], v[1], v[2]])
        })
        .collect();
    (frames, stderr)
}

/// Whether a pixel is the colour `c` (0..1), to within GL's conversion (1/255, either way it
/// rounds).
fn is(px: [u8; 3], c: [f64; 3]) -> bool {
    px.iter().zip(c).all(|(&p, c)| (p as f64 - c * 255.0).abs() <= 1.0)
}

#[track_caller]
fn expect(frames: &[[u8; 3]], want: &[(&str, [f64; 3])], stderr: &str) {
    assert_eq!(frames.len(), want.len(), "frames {frames:?}\n{stderr}");
    for (i, (px, (name, c))) in frames.iter().zip(want).enumerate() {
        assert!(is(*px, *c), "frame {}: {px:?} is not {name} {c:?} (frames {frames:?})\n{stderr}", i + 1);
    }
}

#[test]
fn sigusr1_toggles_between_stock_and_cel_shaded() {
    let home = scratch("signal");
    let bin = test_program("live", &["OSMesa"]);
    let (f, err) = run(&bin, &["signal"], &[], &home);
    expect(&f, &[("lit", LIT), ("stock", STOCK), ("lit", LIT)], &err);
    assert!(err.is_empty(), "celgl must stay silent: {err}");
}

#[test]
fn a_changed_settings_file_is_read_again() {
    let home = scratch("reload");
    let bin = test_program("live", &["OSMesa"]);
    let file = home.join("settings.conf");
    std::fs::write(&file, "threshold=0.5\n").unwrap();
    let f = file.to_str().unwrap();
    // L.n = 0.8: lit under threshold 0.5, shadow under 0.9.
    let (frames, err) = run(&bin, &["file", f, "threshold=0.9\n"], &[("CELGL_CONFIG_FILE", f)], &home);
    expect(&frames, &[("lit", LIT), ("shadow", SHADOW)], &err);
    // A live mode=off draws as stock (the model keeps following, so it could come back).
    std::fs::write(&file, "threshold=0.5\n").unwrap();
    let (frames, err) = run(&bin, &["file", f, "mode=off\n"], &[("CELGL_CONFIG_FILE", f)], &home);
    expect(&frames, &[("lit", LIT), ("stock", STOCK)], &err);
    // reload=off: the change is not seen.
    std::fs::write(&file, "reload=off\n").unwrap();
    let (frames, err) = run(&bin, &["file", f, "threshold=0.9\n"], &[("CELGL_CONFIG_FILE", f)], &home);
    expect(&frames, &[("lit", LIT), ("lit", LIT)], &err);
    // Bad text in the new file: one line naming the setting, the rest applies.
    std::fs::write(&file, "threshold=0.5\n").unwrap();
    let (frames, err) = run(&bin, &["file", f, "threshold=0.9\nstyle=bogus\n"], &[("CELGL_CONFIG_FILE", f)], &home);
    expect(&frames, &[("lit", LIT), ("shadow", SHADOW)], &err);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("style") && err.contains("two-tone"), "{err}");
}

#[test]
fn mode_off_at_start_stays_off() {
    // Under mode=off from the start the state calls were never followed: shading cannot be
    // turned on correctly later, so it is not (at a window-system swap celgl says so; this
    // program has none, and under mode=off its glFinish goes straight to the driver).
    let home = scratch("started-off");
    let bin = test_program("live", &["OSMesa"]);
    let file = home.join("settings.conf");
    std::fs::write(&file, "mode=off\n").unwrap();
    let f = file.to_str().unwrap();
    let (frames, err) = run(&bin, &["file", f, "mode=vertex\n"], &[("CELGL_CONFIG_FILE", f)], &home);
    expect(&frames, &[("stock", STOCK), ("stock", STOCK)], &err);
}

#[test]
fn settings_files_per_program_in_the_config_folder() {
    let home = scratch("xdg");
    let bin = test_program("live", &["OSMesa"]);
    let dir = home.join("celgl");
    std::fs::create_dir_all(&dir).unwrap();
    // The general file alone.
    std::fs::write(dir.join("celgl.conf"), "threshold=0.9\n").unwrap();
    let (f, err) = run(&bin, &["once"], &[], &home);
    expect(&f, &[("shadow", SHADOW)], &err);
    // The program's own file (named after argv[0]) over the general one.
    std::fs::write(dir.join("live.conf"), "# for live\nthreshold=0.5\n").unwrap();
    let (f, err) = run(&bin, &["once"], &[], &home);
    expect(&f, &[("lit", LIT)], &err);
    // CELGL_CONFIG over both; another program's file does not apply.
    let (f, err) = run(&bin, &["once"], &[("CELGL_CONFIG", "threshold=0.9")], &home);
    expect(&f, &[("shadow", SHADOW)], &err);
    std::fs::remove_file(dir.join("live.conf")).unwrap();
    std::fs::write(dir.join("other.conf"), "threshold=0.5\n").unwrap();
    let (f, err) = run(&bin, &["once"], &[], &home);
    expect(&f, &[("shadow", SHADOW)], &err);
    // A bad line names the file and the line.
    std::fs::write(dir.join("live.conf"), "threshold=0.5\nbands=x=y\n").unwrap();
    let (f, err) = run(&bin, &["once"], &[], &home);
    expect(&f, &[("lit", LIT)], &err);
    assert!(err.contains("live.conf:2"), "{err}");
}

#[test]
fn the_toggle_key_switches_a_glx_program() {
    let home = scratch("key");
    let bin = test_program("toggle_key", &["GL", "X11", "dl"]);
    let x = Xvfb::start().expect("Xvfb (apt-get install xvfb)");
    let (f, err) = run(&bin, &[], &[("DISPLAY", &x.1)], &home);
    expect(&f, &[("lit", LIT), ("stock", STOCK), ("lit", LIT)], &err);
    // toggle-key=off: the same presses change nothing.
    let (f, err) = run(&bin, &[], &[("DISPLAY", &x.1), ("CELGL_CONFIG", "toggle-key=off")], &home);
    expect(&f, &[("lit", LIT), ("lit", LIT), ("lit", LIT)], &err);
    // Another combination: Shift+F12 is then not it.
    let (f, err) = run(&bin, &[], &[("DISPLAY", &x.1), ("CELGL_CONFIG", "toggle-key=ctrl+F11")], &home);
    expect(&f, &[("lit", LIT), ("lit", LIT), ("lit", LIT)], &err);
}

/// `report=`: written at the first swap (and then once a second), with what the program drew.
/// toggle_key.c draws one lit glBegin/glEnd quad before its first swap, with one light.
#[test]
fn the_report_counts_what_the_program_drew() {
    let home = scratch("report");
    let bin = test_program("toggle_key", &["GL", "X11", "dl"]);
    let x = Xvfb::start().expect("Xvfb (apt-get install xvfb)");
    let report = home.join("report.txt");
    let config = format!("report={},toggle-key=off", report.display());
    run(&bin, &[], &[("DISPLAY", &x.1), ("CELGL_CONFIG", &config)], &home);
    let r = std::fs::read_to_string(&report).unwrap();
    for line in [
        "frames: 1\n",
        "contexts: 1\n",
        "threads: 1\n",
        "draws_immediate: 1 (1 lit)\n",
        "draws_lists: 0 (0 lit)\n",
        "lights_max: 1\n",
        "immediate_split: 1\n",
    ] {
        assert!(r.contains(line), "{line:?} missing in\n{r}");
    }
    assert!(!r.contains("passed:"), "{r}");
    // With 1000 small quads after it, each its own glBegin/glEnd: auto draws most of them on
    // the toon program through the glBegin lane, which counts them without the drawing side
    // (`Draw::lane_fold` takes them in before the swap writes the report), in every mode.
    for mode in ["mode=auto", "mode=vertex", "mode=pixel"] {
        let _ = std::fs::remove_file(&report);
        let config = format!("report={},toggle-key=off,{mode}", report.display());
        run(&bin, &[], &[("DISPLAY", &x.1), ("CELGL_CONFIG", &config), ("TK_QUADS", "1000")], &home);
        let r = std::fs::read_to_string(&report).unwrap();
        assert!(r.contains("draws_immediate: 1001 (1001 lit)\n"), "{mode}:\n{r}");
    }
}

/// A glGetError after every small primitive (as programs that check each call do) changes
/// nothing about how celgl draws them: the toon program stays bound across it, so the report
/// counts as many fresh program binds as without it (before this was fixed, each glGetError
/// unbound the program and every quad bound it again: some 1000 binds against a handful).
#[test]
fn gl_get_error_between_primitives_keeps_the_program_bound() {
    let home = scratch("geterror");
    let bin = test_program("toggle_key", &["GL", "X11", "dl"]);
    let x = Xvfb::start().expect("Xvfb (apt-get install xvfb)");
    let report = home.join("report.txt");
    let binds = |extra: &[(&str, &str)], mode: &str| {
        let _ = std::fs::remove_file(&report);
        let config = format!("report={},toggle-key=off,{mode}", report.display());
        let mut env = vec![("DISPLAY", x.1.as_str()), ("CELGL_CONFIG", &config), ("TK_QUADS", "1000")];
        env.extend_from_slice(extra);
        run(&bin, &[], &env, &home);
        let r = std::fs::read_to_string(&report).unwrap();
        assert!(r.contains("draws_immediate: 1001 (1001 lit)\n"), "{mode} {extra:?}:\n{r}");
        let n = r.lines().find_map(|l| l.strip_prefix("program_binds: ")).map(|n| n.parse::<u64>().unwrap());
        n.unwrap_or_else(|| panic!("no program_binds in\n{r}"))
    };
    for mode in ["mode=auto", "mode=pixel"] {
        let plain = binds(&[], mode);
        let checked = binds(&[("TK_GETERROR", "1")], mode);
        assert!(plain > 0, "{mode}: the toon program drew the quads");
        assert_eq!(checked, plain, "{mode}: program binds with a glGetError after each quad");
    }
}

/// `celgl doctor` on glxgears (its gears are display lists, flat-shaded, one light: see its
/// source), on a private display.
#[test]
fn doctor_tells_what_glxgears_uses() {
    if !Path::new("/usr/bin/glxgears").exists() {
        panic!("glxgears missing (apt-get install mesa-utils)");
    }
    let x = Xvfb::start().expect("Xvfb (apt-get install xvfb)");
    let home = scratch("doctor");
    let celgl = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/release/celgl");
    let out = Command::new(celgl)
        .args(["doctor", "--seconds", "1.5", "--", "glxgears"])
        .env("DISPLAY", &x.1)
        .env("XDG_CONFIG_HOME", &home)
        .env_remove("CELGL_CONFIG")
        .output()
        .unwrap();
    let t = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{t}{}", String::from_utf8_lossy(&out.stderr));
    let lists = t.lines().find(|l| l.contains("glCallList(s) runs")).unwrap_or_else(|| panic!("{t}"));
    let n: Vec<u64> = lists.split(|c: char| !c.is_ascii_digit()).filter_map(|x| x.parse().ok()).collect();
    assert!(n.len() >= 2 && n[0] > 0 && n[0] == n[1], "every list call lit: {lists}\n{t}");
    assert!(t.contains("flat shading") && t.contains("up to 1"), "{t}");
    assert!(t.contains("passed through as stock: none"), "{t}");
    assert!(t.contains("Frame time, median of the swaps: stock"), "{t}");
}

/// `celgl run --dry-run` says which files apply to a program and the values they give, as the
/// shim finds them (the same folder and names), and runs nothing.
#[test]
fn dry_run_shows_the_files_and_values_that_apply() {
    let home = scratch("dry-run");
    let bin = test_program("live", &["OSMesa"]);
    let dir = home.join("celgl");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("live.conf"), "threshold=0.25\nstyle=bogus\n").unwrap();
    let celgl = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/release/celgl");
    let out = Command::new(celgl)
        .args(["run", "--dry-run", "--set", "mode=pixel", "--"])
        .arg(&bin)
        .arg("once")
        .env("XDG_CONFIG_HOME", &home)
        .env_remove("CELGL_CONFIG")
        .env_remove("CELGL_CONFIG_FILE")
        .output()
        .unwrap();
    let t = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{t}{}", String::from_utf8_lossy(&out.stderr));
    assert!(!t.contains("frame 1"), "ran the program: {t}");
    let general = dir.join("celgl.conf");
    assert!(t.contains(&format!("settings file {}: absent", general.display())), "{t}");
    assert!(t.contains(&format!("program settings file {}: 2 lines", dir.join("live.conf").display())), "{t}");
    assert!(t.contains("live.conf:2") && t.contains("'bogus'"), "{t}");
    assert!(t.contains("  threshold: 0.25\n") && t.contains("  mode: Pixel\n"), "{t}");
    assert!(t.contains("CELGL_CONFIG=mode=pixel"), "{t}");
}
