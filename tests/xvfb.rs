//! Real programs under the shim, the way a user runs them: `celgl snap` starts a private
//! Xvfb, runs the program stock and cel-shaded, and captures a frame from inside the shim.
//! glxgears (GLX, display lists), the xscreensaver hacks `gears` (EGL, lists) and
//! `superquadrics` (EGL, immediate mode), and a freeglut program (vertex arrays) must run
//! without a crash, and their lit objects must turn into a few flat bands.
//!
//! The measure, independent of celgl: the number of distinct colours that cover 90% of the
//! non-background pixels. Smooth stock lighting needs many; a cel-shaded frame needs about
//! two per object.
//!
//! snap runs both with the same clock and pid at start (libcelgl_sameseed.so), so the
//! xscreensaver hacks, which seed their random scene from them, draw the same scene twice:
//! the two frames are compared on the same gears.

use celgl_launcher::cc::compile_c;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn have(path: &str) -> bool {
    Path::new(path).exists()
}

fn out_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("celgl-xvfb");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// RGB pixels of a PNG.
fn read_png(path: &Path) -> Vec<[u8; 3]> {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    buf[..info.buffer_size()].chunks(ch).map(|p| [p[0], p[1], p[2]]).collect()
}

/// Distinct colours that cover at least 3 pixels each (single stray pixels at edges aside).
fn distinct(px: &[[u8; 3]]) -> usize {
    let mut counts: HashMap<[u8; 3], usize> = HashMap::new();
    for p in px {
        *counts.entry(*p).or_default() += 1;
    }
    counts.values().filter(|&&n| n >= 3).count()
}

/// (distinct colours covering 90% of the foreground, foreground pixels). The background is
/// the most common colour.
fn colour_spread(px: &[[u8; 3]]) -> (usize, usize) {
    let mut counts: HashMap<[u8; 3], usize> = HashMap::new();
    for p in px {
        *counts.entry(*p).or_default() += 1;
    }
    let mut v: Vec<usize> = counts.into_values().collect();
    v.sort_unstable_by(|a, b| b.cmp(a));
    let fg: usize = v[1..].iter().sum();
    let mut acc = 0;
    for (i, n) in v[1..].iter().enumerate() {
        acc += n;
        if acc * 10 >= fg * 9 {
            return (i + 1, fg);
        }
    }
    (v.len() - 1, fg)
}

struct Snap {
    /// The pixels of the stock and cel frames.
    px: (Vec<[u8; 3]>, Vec<[u8; 3]>),
    stock: (usize, usize),
    cel: (usize, usize),
    /// Distinct colours of (stock, cel) frames.
    distinct: (usize, usize),
    report: String,
}

fn snap(name: &str, frame: u32, sets: &[&str], prog: &str, args: &[&str]) -> Snap {
    snap_with(name, frame, &[], sets, prog, args)
}

/// `snap` with further snap options (`opts`, such as `--no-same-seed`).
fn snap_with(name: &str, frame: u32, opts: &[&str], sets: &[&str], prog: &str, args: &[&str]) -> Snap {
    let out = out_dir().join(format!("{name}.png"));
    let mut cmd = Command::new(concat!(env!("CARGO_MANIFEST_DIR"), "/target/release/celgl"));
    cmd.arg("snap").arg("--frame").arg(frame.to_string()).arg("--out").arg(&out).args(["--timeout", "90"]);
    cmd.args(opts);
    for s in sets {
        cmd.args(["--set", s]);
    }
    cmd.arg("--").arg(prog).args(args);
    cmd.env_remove("DISPLAY").env_remove("LD_PRELOAD").env_remove("CELGL_CONFIG");
    cmd.env(
        "CELGL_SHIM",
        std::env::var("CELGL_TEST_SHIM")
            .unwrap_or_else(|_| concat!(env!("CARGO_MANIFEST_DIR"), "/target/release/libcelgl_shim.so").into()),
    );
    let o = cmd.output().expect("run celgl snap");
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "celgl snap {prog} failed: {}\n{text}", String::from_utf8_lossy(&o.stderr));
    let (sp, cp) = (read_png(&out.with_extension("stock.png")), read_png(&out.with_extension("cel.png")));
    let (stock, cel) = (colour_spread(&sp), colour_spread(&cp));
    let d = (distinct(&sp), distinct(&cp));
    eprintln!("{name}: stock {stock:?}, cel {cel:?} (colours covering 90%, foreground pixels), distinct {d:?}\n{text}");
    Snap { px: (sp, cp), stock, cel, distinct: d, report: text }
}

fn report_count(report: &str, key: &str) -> u64 {
    report.lines().find_map(|l| l.strip_prefix(&format!("{key}: "))).and_then(|v| v.trim().parse().ok()).unwrap_or(0)
}

/// A cel-like frame: a few colours per object where stock needs many, and the objects still
/// there (foreground of comparable size).
fn assert_cel_like(s: &Snap, objects: usize) {
    assert!(s.stock.0 >= 4 * objects, "stock should be smooth: {:?}", s.stock);
    assert!(s.cel.0 <= 3 * objects, "cel frame should have ~2 colours per object, got {:?}", s.cel);
    assert!(s.stock.0 >= 3 * s.cel.0, "stock {:?} vs cel {:?}", s.stock, s.cel);
    assert!(s.cel.1 * 4 >= s.stock.1 && s.cel.1 <= s.stock.1 * 4, "objects missing? {:?} {:?}", s.stock, s.cel);
}

#[test]
fn glxgears_is_cel_shaded_through_its_display_lists() {
    assert!(have("/usr/bin/glxgears"), "glxgears missing: apt-get install mesa-utils");
    let s = snap("glxgears", 30, &[], "glxgears", &["-geometry", "300x300"]);
    assert!(report_count(&s.report, "lists") > 0, "{}", s.report);
    assert_cel_like(&s, 3);
    // The same measure on a frame celgl did not shade fails: the test can fail.
    let off = snap("glxgears-lists-off", 30, &["lists=off"], "glxgears", &["-geometry", "300x300"]);
    assert!(off.cel.0 > 3 * 3, "with lists=off glxgears stays smooth: {:?}", off.cel);
}

#[test]
fn glxgears_in_pixel_mode() {
    let s = snap("glxgears-pixel", 30, &["mode=pixel"], "glxgears", &["-geometry", "300x300"]);
    assert_cel_like(&s, 3);
}

/// Intersection over union of the foreground (not the most common colour) of two frames of
/// the same size: 1 when the same pixels are covered. Over the foreground rather than the
/// whole frame, where the background (94% of a gears frame) would hide a different scene.
fn foreground_iou(a: &[[u8; 3]], b: &[[u8; 3]]) -> f64 {
    assert_eq!(a.len(), b.len(), "frames of different sizes");
    let background = |px: &[[u8; 3]]| {
        let mut counts: HashMap<[u8; 3], usize> = HashMap::new();
        for p in px {
            *counts.entry(*p).or_default() += 1;
        }
        counts.into_iter().max_by_key(|&(_, n)| n).map(|(c, _)| c).unwrap()
    };
    let (ba, bb) = (background(a), background(b));
    let (mut both, mut either) = (0usize, 0usize);
    for (p, q) in a.iter().zip(b) {
        let (fa, fb) = (*p != ba, *q != bb);
        both += (fa && fb) as usize;
        either += (fa || fb) as usize;
    }
    both as f64 / either.max(1) as f64
}

const GEARS: &str = "/usr/libexec/xscreensaver/gears";
const GEARS_ARGS: [&str; 3] = ["-window", "-geometry", "640x480+0+0"];

#[test]
fn xscreensaver_gears_is_cel_shaded() {
    assert!(have(GEARS), "{GEARS} missing: apt-get install xscreensaver-gl");
    let s = snap("xs-gears", 30, &[], GEARS, &GEARS_ARGS);
    assert!(report_count(&s.report, "lists") > 0, "{}", s.report);
    // A random number of gears (up to about eight) in random colours, but the same scene in
    // both frames (snap's same seed, checked here): few colours cover the cel frame, and
    // smooth stock shading of the same gears has many more in all.
    let iou = foreground_iou(&s.px.0, &s.px.1);
    assert!(iou >= 0.97, "stock and cel frames show different scenes (foreground IoU {iou:.4})");
    assert!(s.cel.0 <= 24 && s.distinct.1 <= 80, "cel {:?} distinct {:?}", s.cel, s.distinct);
    assert!(s.distinct.0 >= 3 * s.distinct.1, "stock {:?} cel {:?} distinct {:?}", s.stock, s.cel, s.distinct);
}

/// snap's same seed (issue 9, item 12): gears seeds its scene from gettimeofday and getpid
/// (yarandom.c), and animates per frame, so with the same clock and pid at start two snaps
/// give the same stock frame 30, pixel for pixel (the same calls on the same software
/// rasteriser: nothing is left to differ, so no tolerance), and each snap's stock and cel
/// frames cover the same pixels: cel bands recolour surfaces and never move a silhouette, so
/// only a pixel whose band colour equals the background could leave the mask (measured:
/// none, IoU 1.0); 0.97 leaves room for that. Without the same seed, two runs' stock frames
/// are different scenes (measured foreground IoU 0.11-0.42 over 7 pairs), so the test can fail.
#[test]
fn xscreensaver_gears_same_seed_same_scene() {
    assert!(have(GEARS), "{GEARS} missing: apt-get install xscreensaver-gl");
    let a = snap("xs-gears-seed-a", 30, &[], GEARS, &GEARS_ARGS);
    let b = snap("xs-gears-seed-b", 30, &[], GEARS, &GEARS_ARGS);
    let differing = a.px.0.iter().zip(&b.px.0).filter(|(p, q)| p != q).count();
    assert_eq!(differing, 0, "two snaps with the same seed: {differing} stock pixels differ");
    for s in [&a, &b] {
        let iou = foreground_iou(&s.px.0, &s.px.1);
        assert!(iou >= 0.97, "stock and cel silhouettes differ: foreground IoU {iou:.4}");
    }
    let x = snap_with("xs-gears-noseed-a", 30, &["--no-same-seed"], &[], GEARS, &GEARS_ARGS);
    let y = snap_with("xs-gears-noseed-b", 30, &["--no-same-seed"], &[], GEARS, &GEARS_ARGS);
    let iou = foreground_iou(&x.px.0, &y.px.0);
    assert!(x.px.0 != y.px.0, "without the same seed two runs drew the same scene (IoU {iou:.4})");
    eprintln!("without the same seed: stock frames of two runs, foreground IoU {iou:.4}");
}

#[test]
fn xscreensaver_superquadrics_is_cel_shaded() {
    let hack = "/usr/libexec/xscreensaver/superquadrics";
    assert!(have(hack), "{hack} missing: apt-get install xscreensaver-gl");
    let s = snap("xs-superquadrics", 30, &[], hack, &["-window", "-geometry", "640x480+0+0"]);
    let immediate = report_count(&s.report, "immediate_cpu") + report_count(&s.report, "immediate_split");
    assert!(immediate > 0, "{}", s.report);
    assert!(s.cel.0 <= 8 && s.stock.0 >= 5 * s.cel.0, "stock {:?} cel {:?}", s.stock, s.cel);
}

#[test]
fn freeglut_solid_shapes_from_vertex_arrays() {
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/programs/glut_shapes.c");
    let bin = out_dir().join("glut_shapes");
    compile_c(Path::new(src), &bin, &[], &["glut", "GLU", "GL", "m"]).unwrap_or_else(|e| panic!("{e}"));
    let prog = bin.to_str().unwrap();
    let s = snap("glut-shapes", 5, &[], prog, &[]);
    assert!(report_count(&s.report, "arrays") > 0, "{}", s.report);
    assert_cel_like(&s, 3);
    let off = snap("glut-shapes-arrays-off", 5, &["arrays=off"], prog, &[]);
    assert!(off.cel.0 > 9, "with arrays=off the shapes stay smooth: {:?}", off.cel);
}

/// A program that fetches glXSwapBuffers and glXMakeCurrent through glXGetProcAddress (as
/// SDL2 does) still has its swaps and context seen: the capture is taken at frame 5 (before,
/// snap said the program exited before frame 5) and the batched lit geometry is in it.
#[test]
fn swaps_fetched_through_get_proc_address_are_seen() {
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/programs/getproc_swap.c");
    let bin = out_dir().join("getproc_swap");
    compile_c(Path::new(src), &bin, &[], &["GL", "GLU", "X11", "m"]).unwrap_or_else(|e| panic!("{e}"));
    let s = snap("getproc-swap", 5, &[], bin.to_str().unwrap(), &[]);
    assert!(report_count(&s.report, "immediate_split") > 0, "{}", s.report);
    assert_cel_like(&s, 1);
}
