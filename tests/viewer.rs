//! `celgl view` (issue 12): the built-in model under a private Xvfb, its frame captured from
//! inside the shim, and bad models refused with no display at all.
//!
//! What is checked is independent of celgl: the band colours expected for the model's MTL
//! materials come from the seed's equations (C_s = emission + ambient terms, C_i = C_s + the
//! diffuse term, evaluated here from the MTL's numbers and the viewer's documented light), and
//! the stock frame (mode=off) must not have them. Bad inputs: exit codes and the one line on
//! stderr. Needs `cargo build --release`, Xvfb, and the X client libraries winit opens.

use std::collections::HashMap;
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

fn release(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/release").join(name);
    assert!(p.exists(), "{} not found: run `cargo build --release` first", p.display());
    p
}

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("celgl-viewer").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `celgl` with a clean environment: no display, preload or settings; the shim of this build.
fn celgl() -> Command {
    let mut cmd = Command::new(release("celgl"));
    cmd.env_remove("DISPLAY")
        .env_remove("LD_PRELOAD")
        .env_remove("CELGL_CONFIG")
        .env_remove("CELGL_CONFIG_FILE")
        .env("CELGL_SHIM", release("libcelgl_shim.so"));
    cmd
}

/// A private X server, ended on drop.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Xvfb {
        let mut child = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "640x480x24", "-nolisten", "tcp", "-noreset"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("Xvfb (apt-get install xvfb)");
        let mut line = String::new();
        std::io::BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
        let n: u32 = line.trim().parse().unwrap_or_else(|_| panic!("no display number from Xvfb: {line:?}"));
        let x = Xvfb { child, display: format!(":{n}") };
        celgl_launcher::x11::wait_ready(&x.display, std::time::Duration::from_secs(10))
            .unwrap_or_else(|e| panic!("{e}"));
        x
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        // SIGTERM (not kill()'s SIGKILL) lets Xvfb remove its lock and socket files.
        // SAFETY: signalling our own child process by its pid.
        unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        let _ = self.child.wait();
    }
}

/// RGB pixels of a PNG, and its size.
fn read_png(path: &Path) -> (Vec<[u8; 3]>, usize, usize) {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let px = buf[..info.buffer_size()].chunks(ch).map(|p| [p[0], p[1], p[2]]).collect();
    (px, info.width as usize, info.height as usize)
}

/// Runs the viewer on the built-in model for `frames` frames and captures frame `at`.
fn view_capture(x: &Xvfb, dir: &Path, name: &str, at: u32, frames: u32, extra: &[&str]) -> Vec<[u8; 3]> {
    let png = dir.join(format!("{name}.png"));
    let o = celgl()
        .env("DISPLAY", &x.display)
        .args(["view", "--no-legend", "--size", "320x240", "--frames", &frames.to_string()])
        .args(["--set", &format!("capture={}", png.display()), "--set", &format!("capture_frame={at}")])
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "celgl view failed ({}): {err}", o.status);
    let (px, w, h) = read_png(&png);
    assert_eq!((w, h), (320, 240), "{err}");
    px
}

/// The viewer's clear colour (0.94, 0.94, 0.9) as bytes.
const BACKGROUND: [u8; 3] = [240, 240, 230];

/// The band colours (C_s, C_i) of each material of the shipped knot.mtl under the viewer's
/// light: model ambient 0.2, GL_LIGHT0 ambient 0.3 and diffuse 1 (GL's default), no emission.
/// C_s = Ka (0.2 + 0.3), C_i = C_s + Kd, each clamped to [0, 1] and rounded to bytes.
fn expected_bands() -> Vec<[u8; 3]> {
    let mtl =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/launcher/models/knot.mtl")).unwrap();
    let mut mats: Vec<HashMap<String, [f64; 3]>> = Vec::new();
    for l in mtl.lines() {
        let t: Vec<&str> = l.split_whitespace().collect();
        match t.first() {
            Some(&"newmtl") => mats.push(HashMap::new()),
            Some(&k) if k == "Ka" || k == "Kd" => {
                let v = [1, 2, 3].map(|i| t[i].parse::<f64>().unwrap());
                mats.last_mut().unwrap().insert(k.to_string(), v);
            }
            _ => {}
        }
    }
    assert_eq!(mats.len(), 2, "knot.mtl has two materials");
    let byte = |x: f64| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    let mut out = Vec::new();
    for m in &mats {
        let (ka, kd) = (m["Ka"], m["Kd"]);
        let cs = [0, 1, 2].map(|c| ka[c] * (0.2 + 0.3));
        let ci = [0, 1, 2].map(|c| cs[c] + kd[c]);
        out.push(cs.map(byte));
        out.push(ci.map(byte));
    }
    out
}

fn near(a: [u8; 3], b: [u8; 3], tol: i32) -> bool {
    (0..3).all(|k| (a[k] as i32 - b[k] as i32).abs() <= tol)
}

/// Per expected band colour, how many of the model's pixels have it (within 1 per channel,
/// the rounding of a float colour to a byte), and the model's pixel count.
fn band_counts(px: &[[u8; 3]], bands: &[[u8; 3]]) -> (Vec<usize>, usize) {
    let model: Vec<&[u8; 3]> = px.iter().filter(|p| **p != BACKGROUND).collect();
    let counts = bands.iter().map(|b| model.iter().filter(|p| near(***p, *b, 1)).count()).collect();
    (counts, model.len())
}

/// The built-in knot, cel-shaded by the shim through the viewer's display lists: every pixel
/// of the model is one of the four band colours of its two materials (its list draws every
/// fragment with a band colour, and the frame has no multisampling), and each colour is
/// there: two tones per material. The stock frame (mode=off) of the same view is smooth:
/// it differs, and the same measure fails on it (so the test can fail).
#[test]
fn view_shades_the_built_in_model_in_two_tones_per_material() {
    let x = Xvfb::start();
    let dir = scratch("bands");
    let bands = expected_bands();
    let cel = view_capture(&x, &dir, "cel", 10, 12, &[]);
    let stock = view_capture(&x, &dir, "stock", 10, 12, &["--set", "mode=off"]);

    let (counts, model) = band_counts(&cel, &bands);
    // The knot fills a good part of the 320x240 frame.
    assert!(model > 320 * 240 / 10, "the model covers only {model} pixels");
    let banded: usize = counts.iter().sum();
    assert_eq!(banded, model, "cel frame: {counts:?} of {model} model pixels are band colours {bands:?}");
    for (b, n) in bands.iter().zip(&counts) {
        assert!(*n > 0, "band colour {b:?} is missing: {counts:?}");
    }

    // Stock: the same pixels covered, other colours.
    let (s_counts, s_model) = band_counts(&stock, &bands);
    let covered_both = cel.iter().zip(&stock).filter(|(a, b)| **a != BACKGROUND && **b != BACKGROUND).count();
    assert!(covered_both * 100 >= model * 99, "the same geometry: {covered_both} of {model} / {s_model}");
    let differ = cel.iter().zip(&stock).filter(|(a, b)| a != b).count();
    assert!(differ * 2 > model, "only {differ} of {model} pixels differ from stock");
    let s_banded: usize = s_counts.iter().sum();
    assert!(s_banded * 2 < s_model, "stock frame: {s_counts:?} of {s_model} in band colours");
}

/// Keys switch the shim's settings live: four presses of `m` at frame 2 step the mode from
/// auto through vertex, pixel and split to off; the viewer rewrites its settings file and the
/// shim, which looks at it at swaps at most every 200 ms, draws as stock from then on. At 50
/// ms a frame, frame 14 comes 600 ms after the presses: three times that period.
#[test]
fn view_keys_switch_the_mode_live() {
    let x = Xvfb::start();
    let dir = scratch("keys");
    let pace = ["--frame-ms", "50"];
    let stock = view_capture(&x, &dir, "stock", 14, 15, &["--set", "mode=off", pace[0], pace[1]]);
    let cel = view_capture(&x, &dir, "cel", 14, 15, &pace);
    assert!(cel.iter().zip(&stock).any(|(a, b)| a != b), "cel and stock frames should differ");
    let keyed = view_capture(&x, &dir, "keyed", 14, 15, &["--keys", "2:m,2:m,2:m,2:m", pace[0], pace[1]]);
    let differ = keyed.iter().zip(&stock).filter(|(a, b)| a != b).count();
    assert_eq!(differ, 0, "after four presses of m (mode off) frame 14 should be stock");
    // One press of s (three-tone) changes the cel frame: more than two tones per material.
    let bands = expected_bands();
    let styled = view_capture(&x, &dir, "styled", 14, 15, &["--keys", "2:s", pace[0], pace[1]]);
    let (counts, model) = band_counts(&styled, &bands);
    assert!(counts.iter().sum::<usize>() < model, "three-tone: colours beyond the two-tone bands");
    assert!(styled.iter().zip(&cel).any(|(a, b)| a != b), "the s key changed nothing");
}

/// `--split`: a stock window beside the cel-shaded one. The stock side is pinned to mode=off
/// and follows the cel-shaded side's view (here a light change by a key at frame 3, which the
/// stock side does not take itself): its frame 25 is pixel-identical to a plain mode=off run
/// with the same key, and the cel-shaded side's to a plain cel-shaded run. The stock side's
/// capture goes to FILE.stock.png.
#[test]
fn view_split_shows_stock_beside_cel_shaded_following_its_view() {
    let x = Xvfb::start();
    let dir = scratch("split");
    let keys = ["--keys", "3:l", "--frame-ms", "50"];
    let cel = view_capture(&x, &dir, "split", 25, 30, &[&["--split"][..], &keys].concat());
    let stock = read_png(&dir.join("split.stock.png")).0;
    let ref_stock = view_capture(&x, &dir, "ref-stock", 25, 30, &[&keys[..], &["--set", "mode=off"]].concat());
    let ref_cel = view_capture(&x, &dir, "ref-cel", 25, 30, &keys);
    let unmoved = view_capture(&x, &dir, "ref-unmoved", 25, 30, &["--set", "mode=off"]);
    assert!(unmoved != ref_stock, "the l key should move the light");
    assert!(stock == ref_stock, "the stock side should be stock, with the light moved by the other side");
    assert!(cel == ref_cel, "the cel-shaded side should be as a plain run");
}

/// The key legend (the X server's "fixed" font through glXUseXFont, drawn unlit after the
/// model): frames with and without it differ only in the three text lines at the top left
/// (14 pixels each, the font's 13-pixel cells, from 6 pixels in), and every differing pixel
/// there has the legend's grey (0.25), over the background or the model alike.
#[test]
fn view_draws_a_key_legend_in_the_corner() {
    let x = Xvfb::start();
    let dir = scratch("legend");
    let plain = view_capture(&x, &dir, "plain", 10, 12, &[]);
    let png = dir.join("legend.png");
    let o = celgl()
        .env("DISPLAY", &x.display)
        .args(["view", "--size", "320x240", "--frames", "12"])
        .args(["--set", &format!("capture={}", png.display()), "--set", "capture_frame=10"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let legend = read_png(&png).0;
    let grey = [64, 64, 64];
    let mut inside = 0;
    for (i, (a, b)) in legend.iter().zip(&plain).enumerate() {
        if a == b {
            continue;
        }
        let (px, py) = (i % 320, i / 320);
        assert!(py < 3 * 14 + 4, "pixel ({px}, {py}) changed below the legend's lines");
        assert!(near(*a, grey, 1), "pixel ({px}, {py}) is {a:?}, not the legend's grey");
        inside += 1;
    }
    assert!(inside > 200, "only {inside} legend pixels");
}

/// `celgl snap -- celgl view`: the viewer as any program under snap, whose same-seed library
/// answers the program's getpid with a fixed number (the window process's death signal must
/// not depend on it: it failed to start with ESRCH when it did). The cel frame is banded,
/// the stock one is not.
#[test]
fn snap_runs_the_viewer() {
    let dir = scratch("snap");
    let out = dir.join("knot.png");
    let o = celgl()
        .args(["snap", "--frame", "10", "--timeout", "60", "--out"])
        .arg(&out)
        .arg("--")
        .arg(release("celgl"))
        .args(["view", "--no-legend", "--size", "320x240"])
        .output()
        .unwrap();
    assert!(o.status.success(), "snap failed: {}", String::from_utf8_lossy(&o.stderr));
    let bands = expected_bands();
    let (cel, stock) = (read_png(&dir.join("knot.cel.png")).0, read_png(&dir.join("knot.stock.png")).0);
    let (c, model) = band_counts(&cel, &bands);
    assert_eq!(c.iter().sum::<usize>(), model, "cel frame: {c:?} of {model}");
    let (s, s_model) = band_counts(&stock, &bands);
    assert!(s.iter().sum::<usize>() * 2 < s_model, "stock frame: {s:?} of {s_model}");
}

/// Builds tests/programs/xinput.c (a user at the keyboard and mouse, through XTEST).
fn xinput() -> PathBuf {
    let dir = scratch("xinput-bin");
    let bin = dir.join("xinput");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/programs/xinput.c");
    celgl_launcher::cc::compile_c(&src, &bin, &["-O1"], &["X11", "dl"]).unwrap_or_else(|e| panic!("{e}"));
    bin
}

/// Runs the viewer for 60 frames at 50 ms (3 s) and, meanwhile, `actions` typed and dragged
/// into its window by xinput as soon as it is up; returns frame 58.
fn view_with_input(x: &Xvfb, dir: &Path, name: &str, xinput: &Path, actions: &[&str]) -> Vec<[u8; 3]> {
    let png = dir.join(format!("{name}.png"));
    let mut viewer = celgl()
        .env("DISPLAY", &x.display)
        .args(["view", "--no-legend", "--size", "320x240", "--frames", "60", "--frame-ms", "50"])
        .args(["--set", &format!("capture={}", png.display()), "--set", "capture_frame=58"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let o = Command::new(xinput).env("DISPLAY", &x.display).arg("celgl view").args(actions).output().unwrap();
    let st = viewer.wait().unwrap();
    let mut err = String::new();
    std::io::Read::read_to_string(&mut viewer.stderr.take().unwrap(), &mut err).unwrap();
    assert!(o.status.success(), "xinput: {}", String::from_utf8_lossy(&o.stderr));
    assert!(st.success(), "celgl view failed ({st}): {err}");
    read_png(&png).0
}

/// Typed keys and a mouse drag, as X events from XTEST (winit's keyboard and pointer
/// handling, not the --keys script): four presses of m give a frame identical to stock
/// (mode off); a drag with the left button orbits the model (another view, still in the
/// band colours). The shim looks at the settings file at most every 200 ms; the input is over
/// about half a second after the window maps, and frame 58 comes at about 2.9 s.
#[test]
fn view_takes_typed_keys_and_mouse_drags() {
    let x = Xvfb::start();
    let dir = scratch("typed");
    let xinput = xinput();
    let cel = view_with_input(&x, &dir, "cel-untouched", &xinput, &[]);
    let typed = view_with_input(&x, &dir, "typed-m4", &xinput, &["key:m", "key:m", "key:m", "key:m"]);
    let differ = typed.iter().zip(&cel).filter(|(a, b)| a != b).count();
    // The untouched run is cel-shaded; the typed one must match a stock frame instead.
    let stock_off = view_capture(&x, &dir, "stock-off", 58, 60, &["--set", "mode=off", "--frame-ms", "50"]);
    let differ_off = typed.iter().zip(&stock_off).filter(|(a, b)| a != b).count();
    assert!(differ > 0, "typing m four times changed nothing");
    assert_eq!(differ_off, 0, "after typing m four times (mode off) frame 58 should be stock");

    let dragged = view_with_input(&x, &dir, "dragged", &xinput, &["drag:80:0"]);
    // 80 pixels at 0.4 degrees each: 32 degrees of yaw, which moves the knot's points by up
    // to 2 sin 16° = 0.55 of its radius: far more than a tenth of its pixels change.
    let moved = dragged.iter().zip(&cel).filter(|(a, b)| a != b).count();
    let (counts, model) = band_counts(&dragged, &expected_bands());
    assert!(moved * 10 > model, "a drag of 80 pixels should orbit the view: {moved} of {model} pixels changed");
    assert_eq!(counts.iter().sum::<usize>(), model, "the orbited view is cel-shaded too: {counts:?} of {model}");
}

/// Asserts a refusal of a model: exit code 1, one line on stderr starting "celgl: " and
/// holding each of `words` (the file, the line, what is wrong).
fn assert_refused(o: &Output, words: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "exit code 1 expected, got {}; stderr: {err}", o.status);
    assert_eq!(err.lines().count(), 1, "one line expected: {err:?}");
    assert!(err.starts_with("celgl: "), "{err:?}");
    for w in words {
        assert!(err.contains(w), "{w:?} missing from {err:?}");
    }
}

/// Writes `files` into a fresh folder and runs `celgl view` on the first, with no display:
/// the model is read before any window opens, so a bad one is refused the same way.
fn view_bad(name: &str, files: &[(&str, &[u8])]) -> (Output, PathBuf) {
    let dir = scratch(name);
    for (n, t) in files {
        std::fs::write(dir.join(n), t).unwrap();
    }
    let obj = dir.join(files[0].0);
    (celgl().arg("view").arg(&obj).output().unwrap(), obj)
}

const TRI: &[u8] = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

#[test]
fn view_refuses_bad_models_in_one_line_with_exit_code_1() {
    let dir = scratch("missing");
    let missing = dir.join("nothing-here.obj");
    let o = celgl().arg("view").arg(&missing).output().unwrap();
    assert_refused(&o, &[missing.to_str().unwrap(), "no such file"]);

    let (o, f) = view_bad("empty", &[("empty.obj", b"")]);
    assert_refused(&o, &[f.to_str().unwrap(), "empty"]);

    let (o, f) = view_bad("truncated", &[("cut.obj", b"v 0 0 0\nv 1 0 0\nv 0 1")]);
    assert_refused(&o, &[&format!("{}:3:", f.display()), "3 numbers"]);

    let (o, f) = view_bad("nan", &[("nan.obj", b"v 0 0 0\nv 1 0 zero\nv 0 1 0\nf 1 2 3\n")]);
    assert_refused(&o, &[&format!("{}:2:", f.display()), "'zero'"]);

    let (o, f) = view_bad("range", &[("range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 7\n")]);
    assert_refused(&o, &[&format!("{}:5:", f.display()), "index 7", "out of range"]);

    let obj = [b"mtllib gone.mtl\n".as_slice(), TRI].concat();
    let (o, f) = view_bad("nomtl", &[("m.obj", &obj)]);
    assert_refused(&o, &[&format!("{}:1:", f.display()), "gone.mtl"]);

    let obj = [b"mtllib bad.mtl\nusemtl a\n".as_slice(), TRI].concat();
    let (o, f) = view_bad("badmtl", &[("m.obj", &obj), ("bad.mtl", b"newmtl a\n# colour\nKd 1 0.5\n")]);
    assert_refused(&o, &[&format!("{}:3:", f.with_file_name("bad.mtl").display()), "Kd needs 3 numbers"]);

    // A good model with no display: read, then the window cannot open (the launcher's code 2).
    let (o, _) = view_bad("good", &[("good.obj", TRI)]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("read: 1 triangle,") && err.contains("window"), "{err}");
}
