//! `celgl bench`: how much celgl costs and how accurate its bands are.
//!
//! Timing: scripts/bench/bench.c (an ordinary OSMesa legacy GL program, compiled here) draws
//! each scene for F frames and prints every frame's time. Each scene runs in four variants:
//! `stock` (no preload), `off` (shim loaded, `mode=off`), `vertex` and `pixel`; within each
//! repetition the variants run one after another (in a rotated order), so slow drifts of the
//! machine hit them alike. Per run: the median frame time after 2 warm-up frames. Per
//! variant: the median over repetitions of those, and the median over repetitions of the
//! ratio to the stock run of the same repetition.
//!
//! Accuracy: the `accuracy` scene (a LAT x LON sphere, 256x256, light (1,1,1), threshold
//! 0.5) is rendered under `vertex` and `pixel` and compared with the exact band of the
//! sphere, computed analytically per pixel centre. The floors each mode can reach with exact
//! arithmetic on the same tessellation are computed here in f64 by a software rasteriser:
//! (a) the signed per-vertex L.n interpolated linearly (what `mode=vertex` computes),
//! (b) the normal interpolated and renormalised per pixel (what `mode=pixel` computes).
//! With an orthographic projection, screen-space barycentric interpolation is exact.
//!
//! Also `glxgears` FPS under a private Xvfb (full run only).

use crate::image::{write_grid, Rgba};
use crate::snap::Xvfb;
use crate::{preload_env, shim_path};
use celgl_launcher::cc::compile_c;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

const BENCH_C: &str = include_str!("../../../scripts/bench/bench.c");

/// The variants, in table order. `None`: stock, no preload.
const VARIANTS: &[(&str, Option<&str>)] = &[
    ("stock", None),
    ("off", Some("mode=off")),
    ("vertex", Some("mode=vertex")),
    ("pixel", Some("mode=pixel")),
    ("split", Some("mode=split")),
    ("auto", Some("mode=auto")),
];

/// The cel-shading variants measured for accuracy, with the floor each should reach: split
/// cuts along the boundary of the interpolated L.n, so its floor is (a); auto is compared
/// with (a) as well (what it picks differs per draw).
const ACC_MODES: &[(&str, bool)] = &[("vertex", false), ("pixel", true), ("split", false), ("auto", false)];

/// glxgears draws display lists, which split does not cut: it is left out there.
const GEARS_SKIP: &[&str] = &["split"];

/// One timed scene.
struct Scene {
    /// Row label.
    label: &'static str,
    /// bench.c scene name.
    scene: &'static str,
    size: usize,
    /// Frames per run (full, quick), warm-up included.
    frames: (usize, usize),
    env: &'static [(&'static str, &'static str)],
    /// The image is the unit sphere with the standard light: check the bands.
    sphere: bool,
    what: &'static str,
}

const SCENES: &[Scene] = &[
    Scene {
        label: "immediate",
        scene: "immediate",
        size: 64,
        frames: (42, 12),
        env: &[],
        sphere: true,
        what: "160k vertices, glBegin/glEnd, 64x64 (vertex-bound)",
    },
    Scene {
        label: "list",
        scene: "list",
        size: 64,
        frames: (42, 12),
        env: &[],
        sphere: true,
        what: "the same in a display list",
    },
    Scene {
        label: "arrays",
        scene: "arrays",
        size: 64,
        frames: (42, 12),
        env: &[],
        sphere: true,
        what: "the same, client arrays + glDrawArrays",
    },
    Scene {
        label: "vbo",
        scene: "vbo",
        size: 64,
        frames: (42, 12),
        env: &[],
        sphere: true,
        what: "the same from a buffer object",
    },
    Scene {
        label: "unlit",
        scene: "unlit",
        size: 64,
        frames: (42, 12),
        env: &[],
        sphere: false,
        what: "immediate with lighting off (pass-through)",
    },
    Scene {
        label: "fill",
        scene: "fill",
        size: 1024,
        frames: (12, 5),
        env: &[],
        sphere: false,
        what: "1024x1024, 8 full-screen lit layers (fill-bound)",
    },
    Scene {
        label: "materials",
        scene: "materials",
        size: 256,
        frames: (22, 6),
        env: &[],
        sphere: false,
        what: "20k quads, a glMaterialfv before each glBegin",
    },
    Scene {
        label: "forward",
        scene: "forward",
        size: 64,
        frames: (9, 4),
        env: &[],
        sphere: false,
        what: "10M glColor4f outside glBegin/glEnd, lighting off",
    },
    Scene {
        label: "accuracy 8x16",
        scene: "accuracy",
        size: 256,
        frames: (102, 22),
        env: &[("BENCH_LAT", "8"), ("BENCH_LON", "16")],
        sphere: true,
        what: "the accuracy sphere, 8x16 bands, 256x256",
    },
    Scene {
        label: "accuracy 32x64",
        scene: "accuracy",
        size: 256,
        frames: (102, 22),
        env: &[("BENCH_LAT", "32"), ("BENCH_LON", "64")],
        sphere: true,
        what: "the accuracy sphere, 32x64 bands, 256x256",
    },
];

const WARMUP: usize = 2;
const THRESHOLD: f64 = 0.5;
const ACC_SIZE: usize = 256;
const TESSELLATIONS: &[(usize, usize)] = &[(8, 16), (32, 64)];
/// The tessellation of the vertex-bound scenes (bench.c `build_sphere(128, 210, 1.0)`).
const IMMEDIATE_TESS: (usize, usize) = (128, 210);

fn median(v: &[f64]) -> f64 {
    let mut s: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return f64::NAN;
    }
    s.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    }
}

fn percentile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let i = ((p * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1;
    s[i]
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

/// The compiled benchmark program and where its outputs go.
struct Bench {
    dir: tempfile::TempDir,
    bin: PathBuf,
    shim: PathBuf,
}

/// What one run printed.
struct RunOut {
    /// Frame times in ns, warm-up included.
    frames: Vec<f64>,
    /// `# key value` lines.
    facts: BTreeMap<String, f64>,
}

impl RunOut {
    fn median_ns(&self) -> f64 {
        median(&self.frames[WARMUP.min(self.frames.len().saturating_sub(1))..])
    }
}

impl Bench {
    fn new() -> Result<Bench, String> {
        let shim = shim_path()?;
        let dir = tempfile::tempdir().map_err(|e| format!("cannot make a temporary folder: {e}"))?;
        let src = dir.path().join("bench.c");
        let bin = dir.path().join("bench");
        std::fs::write(&src, BENCH_C).map_err(|e| e.to_string())?;
        compile_c(&src, &bin, &["-O2"], &["OSMesa", "m"])?;
        Ok(Bench { dir, bin, shim })
    }

    /// Runs one scene in one variant; `out`: where the last frame goes.
    fn run(
        &self,
        scene: &str,
        size: usize,
        frames: usize,
        env: &[(&str, &str)],
        variant: Option<&str>,
        out: Option<&Path>,
    ) -> Result<RunOut, String> {
        let mut cmd = Command::new(&self.bin);
        cmd.arg(scene).arg(size.to_string()).arg(size.to_string()).arg(frames.to_string());
        match out {
            Some(p) => cmd.arg(p),
            None => cmd.arg("-"),
        };
        cmd.env_remove("LD_PRELOAD").env_remove("CELGL_CONFIG").env_remove("CELGL_CONFIG_FILE");
        for (k, v) in env {
            cmd.env(k, v);
        }
        if let Some(set) = variant {
            cmd.envs(preload_env(&self.shim, &[set.to_string()]));
        }
        let o = cmd.stderr(Stdio::piped()).output().map_err(|e| format!("cannot run bench: {e}"))?;
        let name = variant.unwrap_or("stock");
        if !o.status.success() {
            return Err(format!(
                "bench {scene} ({name}) failed ({}): {}",
                o.status,
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
        let text = String::from_utf8_lossy(&o.stdout);
        let mut r = RunOut { frames: Vec::new(), facts: BTreeMap::new() };
        for line in text.lines() {
            if let Some(f) = line.strip_prefix('#') {
                let mut it = f.split_whitespace();
                if let (Some(k), Some(v)) = (it.next(), it.next().and_then(|v| v.parse().ok())) {
                    r.facts.insert(k.to_string(), v);
                }
            } else if let Ok(ns) = line.trim().parse::<f64>() {
                r.frames.push(ns);
            }
        }
        if r.frames.len() != frames {
            return Err(format!("bench {scene} ({name}) printed {} frame times, expected {frames}", r.frames.len()));
        }
        Ok(r)
    }
}

// ---------------------------------------------------------------------------------------
// Geometry and the exact reference.

/// The light direction, normalised (eye space; the modelview is the identity).
fn light() -> [f64; 3] {
    let s = 1.0 / 3f64.sqrt();
    [s, s, s]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// bench.c's `ring_point`, evaluated the same way (double), rounded to float as sent to GL.
fn ring_point(lat: usize, lon: usize, i: usize, j: usize) -> [f64; 3] {
    use std::f64::consts::PI;
    if i == 0 {
        return [0.0, 1.0, 0.0];
    }
    if i == lat {
        return [0.0, -1.0, 0.0];
    }
    let th = PI * i as f64 / lat as f64;
    let ph = 2.0 * PI * (j % lon) as f64 / lon as f64;
    let p = [th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()];
    p.map(|c| c as f32 as f64)
}

/// bench.c's `build_sphere` (radius 1): the triangle list.
fn sphere_triangles(lat: usize, lon: usize) -> Vec<[[f64; 3]; 3]> {
    let mut t = Vec::new();
    for i in 0..lat {
        for j in 0..lon {
            let (a, b, c, d) = (
                ring_point(lat, lon, i, j),
                ring_point(lat, lon, i + 1, j),
                ring_point(lat, lon, i + 1, j + 1),
                ring_point(lat, lon, i, j + 1),
            );
            if i != lat - 1 {
                t.push([a, b, c]);
            }
            if i != 0 {
                t.push([a, c, d]);
            }
        }
    }
    t
}

/// The centre of pixel `i` in eye units (glOrtho -1.2..1.2).
fn centre(i: usize, n: usize) -> f64 {
    -1.2 + 2.4 * (i as f64 + 0.5) / n as f64
}

/// Exact band per pixel: None outside the unit disc, Some(lit).
fn exact_bands(n: usize) -> Vec<Option<bool>> {
    let l = light();
    let mut out = vec![None; n * n];
    for y in 0..n {
        for x in 0..n {
            let (u, v) = (centre(x, n), centre(y, n));
            let r2 = u * u + v * v;
            if r2 < 1.0 {
                let nz = (1.0 - r2).sqrt();
                out[y * n + x] = Some(dot([u, v, nz], l) >= THRESHOLD);
            }
        }
    }
    out
}

/// Software rasterisation of the tessellation at pixel centres, nearest surface wins:
/// per pixel (a) the band from linearly interpolated signed L.n, (b) from the interpolated,
/// renormalised normal. None where no triangle covers the pixel centre.
fn floors(tris: &[[[f64; 3]; 3]], n: usize) -> (Vec<Option<bool>>, Vec<Option<bool>>) {
    let l = light();
    let mut depth = vec![f64::NEG_INFINITY; n * n];
    let mut a = vec![None; n * n];
    let mut b = vec![None; n * n];
    let to_px = |c: f64| (c + 1.2) / 2.4 * n as f64;
    for t in tris {
        let s: Vec<[f64; 2]> = t.iter().map(|p| [to_px(p[0]), to_px(p[1])]).collect();
        let area = (s[1][0] - s[0][0]) * (s[2][1] - s[0][1]) - (s[2][0] - s[0][0]) * (s[1][1] - s[0][1]);
        if area == 0.0 {
            continue;
        }
        let lo_x = s.iter().map(|p| p[0]).fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
        let hi_x = (s.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max).ceil() as usize).min(n);
        let lo_y = s.iter().map(|p| p[1]).fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
        let hi_y = (s.iter().map(|p| p[1]).fold(f64::NEG_INFINITY, f64::max).ceil() as usize).min(n);
        let tv: Vec<f64> = t.iter().map(|p| dot(*p, l)).collect();
        for y in lo_y..hi_y {
            for x in lo_x..hi_x {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let e =
                    |i: usize, j: usize| (s[j][0] - s[i][0]) * (py - s[i][1]) - (s[j][1] - s[i][1]) * (px - s[i][0]);
                // w_k: weight of vertex k = edge opposite k over the area.
                let w = [e(1, 2) / area, e(2, 0) / area, e(0, 1) / area];
                if w.iter().any(|&wk| wk < 0.0) {
                    continue;
                }
                let z = w[0] * t[0][2] + w[1] * t[1][2] + w[2] * t[2][2];
                let k = y * n + x;
                if z <= depth[k] {
                    continue;
                }
                depth[k] = z;
                let ti = w[0] * tv[0] + w[1] * tv[1] + w[2] * tv[2];
                a[k] = Some(ti >= THRESHOLD);
                let nn: [f64; 3] = std::array::from_fn(|c| w[0] * t[0][c] + w[1] * t[1][c] + w[2] * t[2][c]);
                let len = dot(nn, nn).sqrt();
                b[k] = Some(len > 0.0 && dot(nn, l) / len >= THRESHOLD);
            }
        }
    }
    (a, b)
}

/// A rendered pixel's class.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Class {
    Background,
    Shadow,
    Lit,
    OffRamp,
}

/// The two band colours of the bench material under the bench light, 8-bit:
/// C_s = (model ambient + light ambient) x material ambient, C_i = C_s + light diffuse x
/// material diffuse.
fn band_colors() -> ([f64; 3], [f64; 3]) {
    let ma = [0.3, 0.2, 0.1];
    let md = [0.9, 0.5, 0.2];
    let cs = ma.map(|m| (0.2 + 0.1) * m);
    let ci: [f64; 3] = std::array::from_fn(|k| cs[k] + 0.8 * md[k]);
    (cs.map(|c| c * 255.0), ci.map(|c| c * 255.0))
}

fn classify(img: &Rgba) -> Vec<Class> {
    let (cs, ci) = band_colors();
    let near = |p: &[u8], c: [f64; 3]| (0..3).all(|k| (p[k] as f64 - c[k]).abs() <= 1.0 + 0.5);
    img.data
        .chunks(4)
        .map(|p| {
            if p[3] == 0 {
                Class::Background
            } else if near(p, ci) {
                Class::Lit
            } else if near(p, cs) {
                Class::Shadow
            } else {
                Class::OffRamp
            }
        })
        .collect()
}

/// Accuracy of a band image against the exact bands.
#[derive(Clone, Debug, Default)]
struct Accuracy {
    surface: usize,
    wrong: usize,
    off_ramp: usize,
    p95: f64,
    max: f64,
}

impl Accuracy {
    fn share(&self) -> f64 {
        if self.surface == 0 {
            f64::NAN
        } else {
            self.wrong as f64 / self.surface as f64
        }
    }
}

/// Compares observed bands (None: no surface; Some(None): off-ramp) with the exact ones.
fn accuracy(observed: &[Option<Option<bool>>], exact: &[Option<bool>], n: usize) -> Accuracy {
    let mut acc = Accuracy::default();
    let mut of_band: [Vec<(f64, f64)>; 2] = [Vec::new(), Vec::new()];
    for (k, e) in exact.iter().enumerate() {
        if let Some(lit) = e {
            of_band[*lit as usize].push(((k % n) as f64, (k / n) as f64));
        }
    }
    let mut dist = Vec::new();
    for (k, (o, e)) in observed.iter().zip(exact).enumerate() {
        let (Some(o), Some(e)) = (o, e) else { continue };
        acc.surface += 1;
        match o {
            None => acc.off_ramp += 1,
            Some(lit) if lit != e => {
                acc.wrong += 1;
                let (x, y) = ((k % n) as f64, (k / n) as f64);
                let d2 = of_band[*lit as usize]
                    .iter()
                    .map(|(a, b)| (a - x).powi(2) + (b - y).powi(2))
                    .fold(f64::INFINITY, f64::min);
                dist.push(d2.sqrt());
            }
            _ => {}
        }
    }
    acc.p95 = percentile(&dist, 0.95);
    acc.max = dist.iter().copied().fold(0.0, f64::max);
    acc
}

fn observed_of(classes: &[Class]) -> Vec<Option<Option<bool>>> {
    classes
        .iter()
        .map(|c| match c {
            Class::Background => None,
            Class::Lit => Some(Some(true)),
            Class::Shadow => Some(Some(false)),
            Class::OffRamp => Some(None),
        })
        .collect()
}

fn floor_observed(f: &[Option<bool>]) -> Vec<Option<Option<bool>>> {
    f.iter().map(|b| b.map(Some)).collect()
}

/// Pixels that are surface in both renders and differ in class.
fn flips(a: &[Class], b: &[Class]) -> usize {
    a.iter().zip(b).filter(|(x, y)| **x != Class::Background && **y != Class::Background && x != y).count()
}

/// An error map: wrong band red, off-ramp blue, the rest as rendered but dimmed.
fn error_map(img: &Rgba, classes: &[Class], exact: &[Option<bool>]) -> Rgba {
    let mut out = Rgba { w: img.w, h: img.h, data: img.data.clone() };
    for (k, px) in out.data.chunks_mut(4).enumerate() {
        let c = classes[k];
        let wrong = matches!((c, exact[k]), (Class::Lit, Some(false)) | (Class::Shadow, Some(true)));
        if wrong {
            px.copy_from_slice(&[255, 0, 0, 255]);
        } else if c == Class::OffRamp {
            px.copy_from_slice(&[0, 80, 255, 255]);
        } else {
            for v in &mut px[..3] {
                *v /= 2;
            }
        }
    }
    out
}

// ---------------------------------------------------------------------------------------
// glxgears.

/// Runs glxgears ~11 s on `display` and returns the FPS of its second report.
fn gears_fps(display: &str, shim: &Path, variant: Option<&str>) -> Result<f64, String> {
    let mut cmd = Command::new("glxgears");
    cmd.env("DISPLAY", display)
        .env("vblank_mode", "0")
        .env_remove("LD_PRELOAD")
        .env_remove("CELGL_CONFIG")
        .env_remove("CELGL_CONFIG_FILE");
    if let Some(set) = variant {
        cmd.envs(preload_env(shim, &[set.to_string()]));
    }
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| format!("cannot run glxgears (apt-get install mesa-utils): {e}"))?;
    let stdout = child.stdout.take().expect("piped");
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let t0 = Instant::now();
    let mut reports = Vec::new();
    let result = loop {
        let left = Duration::from_secs(25).saturating_sub(t0.elapsed());
        match rx.recv_timeout(left) {
            Ok(line) => {
                // "N frames in 5.0 seconds = X FPS"
                if let Some(fps) = line
                    .split('=')
                    .nth(1)
                    .and_then(|r| r.trim().strip_suffix("FPS"))
                    .and_then(|f| f.trim().parse::<f64>().ok())
                {
                    reports.push(fps);
                    if reports.len() == 2 {
                        break Ok(fps);
                    }
                }
            }
            Err(_) => {
                break Err(format!(
                    "glxgears ({}) gave {} FPS reports in 25 s",
                    variant.unwrap_or("stock"),
                    reports.len()
                ))
            }
        }
    };
    let _ = child.kill();
    let _ = child.wait();
    result
}

// ---------------------------------------------------------------------------------------
// The plot.

struct Point {
    mode: &'static str,
    scene: String,
    share: f64,
    ratio: f64,
}

fn svg_plot(points: &[Point]) -> String {
    let (w, h) = (720.0, 480.0);
    let (l, r, t, b) = (80.0, 220.0, 40.0, 60.0);
    let pw = w - l - r;
    let ph = h - t - b;
    let xmax = points.iter().map(|p| p.share * 100.0).filter(|v| v.is_finite()).fold(0.0, f64::max);
    let ymax = points.iter().map(|p| p.ratio).filter(|v| v.is_finite()).fold(1.0, f64::max);
    let nice = |v: f64| {
        let v = v.max(1e-9);
        let e = 10f64.powf(v.log10().floor());
        let m = v / e;
        (if m <= 1.0 {
            1.0
        } else if m <= 2.0 {
            2.0
        } else if m <= 5.0 {
            5.0
        } else {
            10.0
        }) * e
    };
    let xtop = nice(xmax * 1.1);
    let ytop = nice(ymax * 1.1);
    let sx = |v: f64| l + v / xtop * pw;
    let sy = |v: f64| t + ph - v / ytop * ph;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" text-anchor="middle" font-size="14">celgl: run time vs band accuracy</text>"#,
        l + pw / 2.0
    );
    for i in 0..=5 {
        let xv = xtop * i as f64 / 5.0;
        let yv = ytop * i as f64 / 5.0;
        let _ = writeln!(
            s,
            r##"<line x1="{x}" y1="{}" x2="{x}" y2="{}" stroke="#ddd"/><text x="{x}" y="{}" text-anchor="middle">{}</text>"##,
            t,
            t + ph,
            t + ph + 16.0,
            trim_num(xv),
            x = sx(xv)
        );
        let _ = writeln!(
            s,
            r##"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="#ddd"/><text x="{}" y="{}" text-anchor="end">{}</text>"##,
            l,
            l + pw,
            l - 6.0,
            sy(yv) + 4.0,
            trim_num(yv),
            y = sy(yv)
        );
    }
    let _ = writeln!(
        s,
        r##"<line x1="{l}" y1="{}" x2="{}" y2="{}" stroke="black"/><line x1="{l}" y1="{t}" x2="{l}" y2="{}" stroke="black"/>"##,
        t + ph,
        l + pw,
        t + ph,
        t + ph
    );
    // stock = 1
    let _ = writeln!(
        s,
        r##"<line x1="{l}" y1="{y}" x2="{}" y2="{y}" stroke="#888" stroke-dasharray="4 3"/><text x="{}" y="{}" fill="#666">stock</text>"##,
        l + pw,
        l + pw - 36.0,
        sy(1.0) - 4.0,
        y = sy(1.0)
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">surface pixels in the wrong band (%)</text>"#,
        l + pw / 2.0,
        h - 18.0
    );
    let _ = writeln!(
        s,
        r#"<text x="20" y="{}" text-anchor="middle" transform="rotate(-90 20 {})">frame time / stock</text>"#,
        t + ph / 2.0,
        t + ph / 2.0
    );
    let color = |m: &str| match m {
        "vertex" => "#d9480f",
        "pixel" => "#1971c2",
        "split" => "#2f9e44",
        _ => "#9c36b5",
    };
    let mut scenes: Vec<String> = Vec::new();
    for p in points {
        if !scenes.contains(&p.scene) {
            scenes.push(p.scene.clone());
        }
    }
    let marker = |i: usize, x: f64, y: f64, c: &str| match i % 3 {
        0 => format!(r#"<circle cx="{x:.1}" cy="{y:.1}" r="6" fill="{c}"/>"#),
        1 => format!(r#"<rect x="{:.1}" y="{:.1}" width="11" height="11" fill="{c}"/>"#, x - 5.5, y - 5.5),
        _ => format!(
            r#"<path d="M{x:.1},{:.1} L{:.1},{:.1} L{:.1},{:.1} Z" fill="{c}"/>"#,
            y - 7.0,
            x + 6.5,
            y + 5.0,
            x - 6.5,
            y + 5.0
        ),
    };
    for p in points {
        if !(p.share.is_finite() && p.ratio.is_finite()) {
            continue;
        }
        let i = scenes.iter().position(|s| *s == p.scene).unwrap_or(0);
        let _ = writeln!(s, "{}", marker(i, sx(p.share * 100.0), sy(p.ratio), color(p.mode)));
    }
    // legend
    let lx = l + pw + 20.0;
    let mut ly = t + 10.0;
    let _ = writeln!(s, r#"<text x="{lx}" y="{ly}" font-weight="bold">mode (colour)</text>"#);
    for m in ACC_MODES.iter().map(|m| m.0) {
        ly += 20.0;
        let _ = writeln!(
            s,
            r#"<rect x="{lx}" y="{}" width="12" height="12" fill="{}"/><text x="{}" y="{}">{m}</text>"#,
            ly - 10.0,
            color(m),
            lx + 18.0,
            ly
        );
    }
    ly += 30.0;
    let _ = writeln!(s, r#"<text x="{lx}" y="{ly}" font-weight="bold">scene (shape)</text>"#);
    for (i, sc) in scenes.iter().enumerate() {
        ly += 20.0;
        let _ = writeln!(
            s,
            "{}<text x=\"{}\" y=\"{}\">{}</text>",
            marker(i, lx + 6.0, ly - 4.0, "#444"),
            lx + 18.0,
            ly,
            sc
        );
    }
    s.push_str("</svg>\n");
    s
}

fn trim_num(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() {
        "0".into()
    } else {
        s.to_string()
    }
}

// ---------------------------------------------------------------------------------------

/// One row of the accuracy table.
struct AccRow {
    tess: (usize, usize),
    mode: &'static str,
    acc: Accuracy,
    floor: Accuracy,
    floor_name: &'static str,
    flips_static: usize,
    flips_jitter: usize,
}

/// Floors of one tessellation: (bands, floor (a), floor (b)).
type FloorRow = ((usize, usize), Accuracy, Accuracy);

/// The rows, the floors and the error maps of the accuracy measurement.
type AccuracyResults = (Vec<AccRow>, Vec<FloorRow>, Vec<Vec<Rgba>>);

/// Renders the accuracy sphere in every accuracy mode at every tessellation and measures it
/// against the exact bands and the floors. Returns the rows, the floors and the error maps.
fn accuracy_rows(bench: &Bench, n: usize, exact: &[Option<bool>]) -> Result<AccuracyResults, String> {
    let mut acc_rows = Vec::new();
    let mut floor_rows = Vec::new();
    let mut maps = Vec::new();
    for &(lat, lon) in TESSELLATIONS {
        let tris = sphere_triangles(lat, lon);
        let (fa, fb) = floors(&tris, n);
        let floor_a = accuracy(&floor_observed(&fa), exact, n);
        let floor_b = accuracy(&floor_observed(&fb), exact, n);
        floor_rows.push(((lat, lon), floor_a.clone(), floor_b.clone()));
        let (ls, lo) = (lat.to_string(), lon.to_string());
        let mut row_maps = Vec::new();
        for (mode, floor, floor_name) in ACC_MODES.iter().map(|&(m, b)| {
            if b {
                (m, floor_b.clone(), "(b) renormalised normal")
            } else {
                (m, floor_a.clone(), "(a) interpolated L.n")
            }
        }) {
            let set = format!("mode={mode}");
            let render = |tag: &str, jitter: Option<&str>| -> Result<(Rgba, Vec<Class>), String> {
                let p = bench.dir.path().join(format!("acc-{lat}x{lon}-{mode}-{tag}.rgba"));
                let mut env: Vec<(&str, &str)> = vec![("BENCH_LAT", &ls), ("BENCH_LON", &lo)];
                if let Some(j) = jitter {
                    env.push(("BENCH_JITTER", j));
                }
                bench.run("accuracy", n, 3, &env, Some(&set), Some(&p))?;
                let img = Rgba::read_raw(&p, n, n)?;
                let c = classify(&img);
                Ok((img, c))
            };
            let (img_a, ca) = render("a", None)?;
            let (_, cb) = render("b", None)?;
            let (_, cj0) = render("j0", Some("0"))?;
            let (_, cj1) = render("j1", Some("1e-4"))?;
            let acc = accuracy(&observed_of(&ca), exact, n);
            row_maps.push(img_a.clone_rgba());
            row_maps.push(error_map(&img_a, &ca, exact));
            acc_rows.push(AccRow {
                tess: (lat, lon),
                mode,
                acc,
                floor,
                floor_name,
                flips_static: flips(&ca, &cb),
                flips_jitter: flips(&cj0, &cj1),
            });
        }
        maps.push(row_maps);
    }
    Ok((acc_rows, floor_rows, maps))
}

/// `celgl bench --accuracy`: the accuracy table only; with `--check`, exit 1 unless every mode
/// is within 10% of its floor with no off-ramp pixel and identical frames of a static scene.
fn accuracy_only(bench: &Bench, check: bool) -> Result<ExitCode, String> {
    let n = ACC_SIZE;
    let exact = exact_bands(n);
    let (rows, _, _) = accuracy_rows(bench, n, &exact)?;
    let mut ok = true;
    for r in &rows {
        let within = r.acc.wrong as f64 <= r.floor.wrong as f64 * 1.10 + 1e-9;
        let good = within && r.acc.off_ramp == 0 && r.flips_static == 0;
        ok &= good;
        println!(
            "{}x{} {:<6} wrong {:.3}% floor {:.3}% {} off-ramp {} static flips {} jitter flips {} {}",
            r.tess.0,
            r.tess.1,
            r.mode,
            100.0 * r.acc.share(),
            100.0 * r.floor.share(),
            r.floor_name,
            r.acc.off_ramp,
            r.flips_static,
            r.flips_jitter,
            if good { "ok" } else { "MISSED" }
        );
    }
    Ok(if ok || !check { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

pub fn bench(args: Vec<String>) -> Result<ExitCode, String> {
    let mut quick = false;
    let mut accuracy_table_only = false;
    let mut check = false;
    let mut out_dir = PathBuf::from("bench-results");
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--quick" => quick = true,
            "--accuracy" => accuracy_table_only = true,
            "--check" => check = true,
            "--out-dir" => out_dir = PathBuf::from(it.next().ok_or("--out-dir needs a folder")?),
            other => {
                return Err(format!(
                    "unknown bench option '{other}' (valid: --quick, --accuracy, --check, --out-dir DIR)"
                ))
            }
        }
    }
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let started = Instant::now();
    let load_before = loadavg();
    let bench = Bench::new()?;
    if accuracy_table_only {
        return accuracy_only(&bench, check);
    }
    let reps = if quick { 2 } else { 5 };
    eprintln!(
        "celgl bench: {} run, {reps} repetitions, shim {}",
        if quick { "quick" } else { "full" },
        bench.shim.display()
    );

    // ---- timing ----
    // ns[scene][variant][rep]
    let mut ns = vec![vec![vec![f64::NAN; reps]; VARIANTS.len()]; SCENES.len()];
    let mut facts: Vec<BTreeMap<String, f64>> = vec![BTreeMap::new(); SCENES.len()];
    let mut banded = vec![vec![f64::NAN; VARIANTS.len()]; SCENES.len()];
    let mut last_images: BTreeMap<(usize, usize), PathBuf> = BTreeMap::new();
    #[allow(clippy::needless_range_loop)] // rep indexes the innermost level
    for rep in 0..reps {
        eprintln!("  repetition {}/{reps} ({:.0} s)", rep + 1, started.elapsed().as_secs_f64());
        for (si, sc) in SCENES.iter().enumerate() {
            let frames = if quick { sc.frames.1 } else { sc.frames.0 };
            for k in 0..VARIANTS.len() {
                let vi = (k + rep + si) % VARIANTS.len();
                let (_, set) = VARIANTS[vi];
                let img = (rep == reps - 1).then(|| bench.dir.path().join(format!("t{si}-{vi}.rgba")));
                let r = bench.run(sc.scene, sc.size, frames, sc.env, set, img.as_deref())?;
                ns[si][vi][rep] = r.median_ns();
                facts[si] = r.facts;
                if let Some(p) = img {
                    last_images.insert((si, vi), p);
                }
            }
        }
    }
    let med_ms: Vec<Vec<f64>> = ns.iter().map(|s| s.iter().map(|v| median(v) / 1e6).collect()).collect();
    let ratio: Vec<Vec<f64>> = ns
        .iter()
        .map(|s| s.iter().map(|v| median(&v.iter().zip(&s[0]).map(|(a, b)| a / b).collect::<Vec<_>>())).collect())
        .collect();
    // Which share of the sphere's surface pixels show one of the two band colours (a check
    // that the variant really shaded the scene).
    for (si, sc) in SCENES.iter().enumerate() {
        if !sc.sphere {
            continue;
        }
        for (vi, share) in banded[si].iter_mut().enumerate() {
            if let Some(p) = last_images.get(&(si, vi)) {
                let img = Rgba::read_raw(p, sc.size, sc.size)?;
                let c = classify(&img);
                let surf = c.iter().filter(|c| **c != Class::Background).count();
                let band = c.iter().filter(|c| matches!(c, Class::Lit | Class::Shadow)).count();
                *share = band as f64 / surf.max(1) as f64;
            }
        }
    }

    // ---- accuracy ----
    eprintln!("  accuracy ({:.0} s)", started.elapsed().as_secs_f64());
    let n = ACC_SIZE;
    let exact = exact_bands(n);
    let (acc_rows, floor_rows, maps) = accuracy_rows(&bench, n, &exact)?;
    let maps_png = out_dir.join("accuracy.png");
    write_grid(&maps_png, &maps)?;

    // The vertex-bound scene's own accuracy (64x64), for the plot.
    let imm = SCENES.iter().position(|s| s.label == "immediate").expect("scene exists");
    let imm_n = SCENES[imm].size;
    let imm_exact = exact_bands(imm_n);
    let (imm_fa, imm_fb) = floors(&sphere_triangles(IMMEDIATE_TESS.0, IMMEDIATE_TESS.1), imm_n);
    let imm_floor =
        [accuracy(&floor_observed(&imm_fa), &imm_exact, imm_n), accuracy(&floor_observed(&imm_fb), &imm_exact, imm_n)];
    let mut imm_acc = Vec::new();
    for (vi, (name, _)) in VARIANTS.iter().enumerate() {
        if ACC_MODES.iter().any(|m| m.0 == *name) {
            let img = Rgba::read_raw(&last_images[&(imm, vi)], imm_n, imm_n)?;
            imm_acc.push((*name, vi, accuracy(&observed_of(&classify(&img)), &imm_exact, imm_n)));
        }
    }

    // ---- glxgears ----
    let mut gears: Vec<Vec<f64>> = vec![Vec::new(); VARIANTS.len()];
    let mut gears_note = String::new();
    if !quick {
        eprintln!("  glxgears ({:.0} s)", started.elapsed().as_secs_f64());
        match Xvfb::start() {
            Ok(x) => {
                'reps: for rep in 0..3 {
                    for k in 0..VARIANTS.len() {
                        let vi = (k + rep) % VARIANTS.len();
                        if GEARS_SKIP.contains(&VARIANTS[vi].0) {
                            continue;
                        }
                        match gears_fps(&x.display, &bench.shim, VARIANTS[vi].1) {
                            Ok(f) => gears[vi].push(f),
                            Err(e) => {
                                gears_note = e;
                                break 'reps;
                            }
                        }
                    }
                }
            }
            Err(e) => gears_note = e,
        }
    }

    // ---- report ----
    let mut md = String::new();
    let _ = writeln!(md, "# celgl bench ({})\n", if quick { "quick" } else { "full" });
    let _ = writeln!(md, "OSMesa (llvmpipe), {} CPUs, load average before {load_before}, after {}; {reps} repetitions, variants alternating within each; per run the median frame time after {WARMUP} warm-up frames; ms = median over repetitions, ratio = median over repetitions of (variant / stock of the same repetition).\n", std::thread::available_parallelism().map(|n| n.get()).unwrap_or(0), loadavg());
    let _ = write!(md, "| scene |");
    for (v, _) in VARIANTS {
        let _ = write!(md, " {v} |");
    }
    let _ = writeln!(md, " what |");
    let _ = writeln!(md, "|---|{}---|", "---|".repeat(VARIANTS.len()));
    for (si, sc) in SCENES.iter().enumerate() {
        let _ = write!(md, "| {} |", sc.label);
        for vi in 0..VARIANTS.len() {
            let _ = write!(md, " {:.3} ms ({:.2}x) |", med_ms[si][vi], ratio[si][vi]);
        }
        let _ = writeln!(md, " {} |", sc.what);
    }
    let _ = writeln!(md);
    for (si, sc) in SCENES.iter().enumerate() {
        let per =
            facts[si].get("calls").map(|c| ("call", *c)).or_else(|| facts[si].get("vertices").map(|c| ("vertex", *c)));
        if let Some((unit, count)) = per {
            if sc.label == "forward" || sc.label == "immediate" || sc.label == "unlit" {
                let _ = write!(md, "- {}: ns per {unit}:", sc.label);
                for (vi, (v, _)) in VARIANTS.iter().enumerate() {
                    let _ = write!(md, " {v} {:.2}", med_ms[si][vi] * 1e6 / count);
                }
                let _ = writeln!(md);
            }
        }
    }
    let _ = write!(md, "- share of surface pixels in one of the two band colours (last repetition; a check that the scene was shaded):");
    for (si, sc) in SCENES.iter().enumerate() {
        if sc.sphere {
            let _ = write!(md, " {}:", sc.label);
            for (vi, (v, _)) in VARIANTS.iter().enumerate() {
                let _ = write!(md, " {v} {:.0}%", banded[si][vi] * 100.0);
            }
            let _ = write!(md, ";");
        }
    }
    let _ = writeln!(md, "\n");

    let _ = writeln!(md, "## Accuracy\n");
    let _ = writeln!(md, "Sphere LAT x LON bands, {n}x{n}, light (1,1,1), threshold {THRESHOLD}; exact band per pixel centre from n = (u, v, sqrt(1-u^2-v^2)); surface = rendered (alpha > 0) and inside the unit disc; a pixel is lit / shadow when within 1/255 of C_i / C_s, else off-ramp. Displacement: for each wrong pixel, the distance (px) to the nearest pixel whose exact band is the observed one. Floors: exact (f64) software rasterisation of the same tessellation at pixel centres. Flicker: band flips between two identical renders, and between BENCH_JITTER=0 and 1e-4 degrees (camera rotation about y, light rotating with the camera).\n");
    let _ = writeln!(md, "| bands | mode | wrong band | floor | measured / floor | displacement p95 / max (px) | floor p95 / max | off-ramp px | flips static | flips jitter 1e-4 |");
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for r in &acc_rows {
        let _ = writeln!(
            md,
            "| {}x{} | {} | {:.3}% ({} / {}) | {:.3}% {} | {:.2} | {:.2} / {:.2} | {:.2} / {:.2} | {} | {} | {} |",
            r.tess.0,
            r.tess.1,
            r.mode,
            r.acc.share() * 100.0,
            r.acc.wrong,
            r.acc.surface,
            r.floor.share() * 100.0,
            r.floor_name,
            r.acc.share() / r.floor.share(),
            r.acc.p95,
            r.acc.max,
            r.floor.p95,
            r.floor.max,
            r.acc.off_ramp,
            r.flips_static,
            r.flips_jitter
        );
    }
    let _ = writeln!(md);
    for ((lat, lon), fa, fb) in &floor_rows {
        let _ = writeln!(
            md,
            "- floors at {lat}x{lon}: (a) {:.3}% ({} / {} px), (b) {:.3}% ({} / {} px)",
            fa.share() * 100.0,
            fa.wrong,
            fa.surface,
            fb.share() * 100.0,
            fb.wrong,
            fb.surface
        );
    }
    let _ = write!(
        md,
        "- vertex-bound scene ({}x{} sphere at {imm_n}x{imm_n}): floors (a) {:.3}% (b) {:.3}%;",
        IMMEDIATE_TESS.0,
        IMMEDIATE_TESS.1,
        imm_floor[0].share() * 100.0,
        imm_floor[1].share() * 100.0
    );
    for (name, _, a) in &imm_acc {
        let _ =
            write!(md, " {name} {:.3}% ({} / {} px, off-ramp {});", a.share() * 100.0, a.wrong, a.surface, a.off_ramp);
    }
    let _ = writeln!(md, "\n- error maps: {} (per row: bands 8x16, 32x64; columns: each of {} rendered, then its errors; red = wrong band, blue = off-ramp)\n", maps_png.display(), ACC_MODES.iter().map(|m| m.0).collect::<Vec<_>>().join(", "));

    if !quick {
        let _ = writeln!(md, "## glxgears\n");
        let _ = writeln!(md, "glxgears (display lists) on a private Xvfb, the FPS of its second 5-second report, median of 3 alternating runs; ratio = stock FPS / variant FPS (time per frame relative to stock).\n");
        let _ = writeln!(md, "| variant | FPS | frame time ratio |\n|---|---|---|");
        let stock_fps = median(&gears[0]);
        for (vi, (v, _)) in VARIANTS.iter().enumerate() {
            if GEARS_SKIP.contains(v) {
                continue;
            }
            let f = median(&gears[vi]);
            let _ = writeln!(
                md,
                "| {v} | {:.1} ({}) | {:.2}x |",
                f,
                gears[vi].iter().map(|x| format!("{x:.0}")).collect::<Vec<_>>().join(", "),
                stock_fps / f
            );
        }
        if !gears_note.is_empty() {
            let _ = writeln!(md, "\nglxgears incomplete: {gears_note}");
        }
        let _ = writeln!(md);
    }

    // ---- plot ----
    let mut points = Vec::new();
    for r in &acc_rows {
        let label = format!("accuracy {}x{}", r.tess.0, r.tess.1);
        let si = SCENES.iter().position(|s| s.label == label).expect("timed");
        let vi = VARIANTS.iter().position(|(v, _)| *v == r.mode).expect("variant");
        points.push(Point { mode: r.mode, scene: label, share: r.acc.share(), ratio: ratio[si][vi] });
    }
    for (name, vi, a) in &imm_acc {
        points.push(Point {
            mode: name,
            scene: format!("immediate ({imm_n}x{imm_n})"),
            share: a.share(),
            ratio: ratio[imm][*vi],
        });
    }
    let svg = out_dir.join("bench.svg");
    std::fs::write(&svg, svg_plot(&points)).map_err(|e| format!("{}: {e}", svg.display()))?;
    let mdp = out_dir.join("bench.md");
    let _ = writeln!(
        md,
        "Plot: {} (frame time ratio against wrong-band share). Total time {:.0} s.",
        svg.display(),
        started.elapsed().as_secs_f64()
    );
    std::fs::write(&mdp, &md).map_err(|e| format!("{}: {e}", mdp.display()))?;
    print!("{md}");
    println!("wrote {} and {}", mdp.display(), svg.display());
    Ok(ExitCode::SUCCESS)
}

trait CloneRgba {
    fn clone_rgba(&self) -> Rgba;
}

impl CloneRgba for Rgba {
    fn clone_rgba(&self) -> Rgba {
        Rgba { w: self.w, h: self.h, data: self.data.clone() }
    }
}
