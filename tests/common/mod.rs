//! Test helpers for celgl's offscreen tests.
//!
//! * builds `tests/scenes/scene.c` (a plain legacy GL 1.x OSMesa program that
//!   knows nothing about celgl) once per test process;
//! * runs a scene in a child process, with or without the shim preloaded;
//! * an independent model of celgl's documented toon shading (no celgl code is
//!   used), including a small software rasteriser of the scene's own
//!   tessellation that tells, per pixel, how far the interpolated `L·n` can be
//!   from the analytic one, so that pixels near the band boundary are skipped
//!   by a margin derived from the tessellation rather than guessed.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

pub type V3 = [f64; 3];

// ---------------------------------------------------------------------------
// Building and running the scene program
// ---------------------------------------------------------------------------

fn manifest_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The compiled scene program (built once per test process).
pub fn scene_binary() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let src = manifest_dir().join("tests/scenes/scene.c");
        assert!(src.exists(), "missing {}", src.display());
        if !Path::new("/usr/include/GL/osmesa.h").exists() {
            panic!(
                "OSMesa headers missing: /usr/include/GL/osmesa.h \
                 (apt-get install libosmesa6-dev libglu1-mesa-dev)"
            );
        }
        // compile_c builds under a per-process name and renames it into place, so parallel
        // test processes never run a half-written binary.
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("celgl-scene");
        std::fs::create_dir_all(&dir).expect("create scene build dir");
        let bin = dir.join("scene");
        celgl_launcher::cc::compile_c(&src, &bin, &["-O1"], &["OSMesa", "GLU", "m", "pthread"])
            .unwrap_or_else(|e| panic!("{e}"));
        bin
    })
}

/// `tests/programs/NAME.c` compiled with `-O1` against `libs`, once per test process and name
/// (compile_c writes a per-process name and renames it into place).
pub fn test_program(name: &str, libs: &[&str]) -> PathBuf {
    static BUILT: std::sync::Mutex<Vec<(String, PathBuf)>> = std::sync::Mutex::new(Vec::new());
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, bin)) = built.iter().find(|(n, _)| n == name) {
        return bin.clone();
    }
    let src = manifest_dir().join(format!("tests/programs/{name}.c"));
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("celgl-{name}"));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("create {}: {e}", dir.display()));
    let bin = dir.join(name);
    celgl_launcher::cc::compile_c(&src, &bin, &["-O1"], libs).unwrap_or_else(|e| panic!("{e}"));
    built.push((name.to_string(), bin.clone()));
    bin
}

/// Runs `cmd` (a tests/programs binary, its arguments given) with the shim preloaded under
/// `config`, no settings file, and returns the first four numbers it prints (an RGBA pixel);
/// `what` names the case in the failure message.
pub fn preloaded_rgba(mut cmd: Command, config: &str, what: &str) -> [u8; 4] {
    let out = cmd
        .env("LD_PRELOAD", shim_path())
        .env("CELGL_CONFIG", config)
        .env("XDG_CONFIG_HOME", env!("CARGO_TARGET_TMPDIR"))
        .env_remove("CELGL_CONFIG_FILE")
        .output()
        .unwrap();
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{what} {config}: {:?} {s} {}", out.status, String::from_utf8_lossy(&out.stderr));
    let v: Vec<u8> = s.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    [v[0], v[1], v[2], v[3]]
}

/// The preload library (`CELGL_TEST_SHIM` overrides the default path).
pub fn shim_path() -> PathBuf {
    let p = match std::env::var_os("CELGL_TEST_SHIM") {
        Some(p) => PathBuf::from(p),
        None => manifest_dir().join("target/release/libcelgl_shim.so"),
    };
    if !p.exists() {
        panic!("shim not found at {}: run `cargo build --release` first", p.display());
    }
    p
}

/// An RGBA8 image, row 0 at the bottom (as glReadPixels / OSMesa give it).
#[derive(Clone, PartialEq, Eq)]
pub struct Image {
    pub w: usize,
    pub h: usize,
    pub data: Vec<u8>,
}

impl std::fmt::Debug for Image {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Image({}x{})", self.w, self.h)
    }
}

impl Image {
    /// Pixel at (x, y), y = 0 at the bottom.
    pub fn px(&self, x: usize, y: usize) -> [u8; 4] {
        let i = (y * self.w + x) * 4;
        [self.data[i], self.data[i + 1], self.data[i + 2], self.data[i + 3]]
    }

    pub fn distinct_colours(&self) -> usize {
        let mut v: Vec<[u8; 4]> = self.data.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect();
        v.sort_unstable();
        v.dedup();
        v.len()
    }

    /// Write a PNG (top row first) for looking at failures; best effort.
    pub fn save_png(&self, path: &Path) {
        let Ok(file) = std::fs::File::create(path) else {
            return;
        };
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), self.w as u32, self.h as u32);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let Ok(mut wr) = enc.write_header() else {
            return;
        };
        let mut flipped = Vec::with_capacity(self.data.len());
        for y in (0..self.h).rev() {
            flipped.extend_from_slice(&self.data[y * self.w * 4..(y + 1) * self.w * 4]);
        }
        let _ = wr.write_image_data(&flipped);
    }

    /// Number of pixels that differ.
    pub fn diff_count(&self, other: &Image) -> usize {
        assert_eq!((self.w, self.h), (other.w, other.h));
        self.data.chunks(4).zip(other.data.chunks(4)).filter(|(a, b)| a != b).count()
    }
}

pub struct Render {
    pub image: Image,
    pub stdout: String,
    pub stderr: String,
}

/// Where failure images go.
pub fn artifact_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("celgl-offscreen");
    let _ = std::fs::create_dir_all(&d);
    d
}

/// As `render`, for scenes that write more than one image: OUT, then one
/// image per suffix (OUT + suffix, e.g. ".b" for two_contexts / two_threads).
pub fn render_multi(
    scene: &str,
    w: usize,
    h: usize,
    config: Option<&str>,
    extra_env: &[(&str, &str)],
    suffixes: &[&str],
) -> (Render, Vec<Image>) {
    static N: AtomicUsize = AtomicUsize::new(0);
    let bin = scene_binary();
    let out =
        artifact_dir().join(format!("{}-{}-m{}.rgba", scene, std::process::id(), N.fetch_add(1, Ordering::SeqCst)));
    let mut cmd = Command::new(bin);
    cmd.arg(scene).arg(w.to_string()).arg(h.to_string()).arg(&out);
    cmd.env_remove("LD_PRELOAD");
    for (k, _) in std::env::vars_os() {
        if k.to_string_lossy().starts_with("CELGL_") {
            cmd.env_remove(&k);
        }
    }
    if let Some(c) = config {
        cmd.env("LD_PRELOAD", shim_path());
        cmd.env("CELGL_CONFIG", c);
    }
    for (k, v) in extra_env {
        cmd.env(k, v);
    }
    let res = cmd.output().expect("run scene program");
    let stdout = String::from_utf8_lossy(&res.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&res.stderr).into_owned();
    if !res.status.success() {
        panic!("scene {scene} (config {config:?}) failed: {}\nstdout:\n{stdout}\nstderr:\n{stderr}", res.status);
    }
    let read = |p: &Path| {
        let data = std::fs::read(p).unwrap_or_else(|e| panic!("read {}: {e}", p.display()));
        let _ = std::fs::remove_file(p);
        assert_eq!(data.len(), w * h * 4, "scene {scene}: wrong output size");
        Image { w, h, data }
    };
    let first = read(&out);
    let extra = suffixes
        .iter()
        .map(|suf| {
            let mut p = out.clone().into_os_string();
            p.push(suf);
            read(Path::new(&p))
        })
        .collect();
    (Render { image: first, stdout, stderr }, extra)
}

/// Run `scene NAME W H OUT` in a child process.  `config: Some(c)` preloads the
/// shim with `CELGL_CONFIG=c`; `None` runs stock (no preload).  Inherited
/// `LD_PRELOAD` and `CELGL_*` variables are removed first.
pub fn render(scene: &str, w: usize, h: usize, config: Option<&str>, extra_env: &[(&str, &str)]) -> Render {
    render_multi(scene, w, h, config, extra_env, &[]).0
}

// ---------------------------------------------------------------------------
// Independent model of celgl's documented shading
// ---------------------------------------------------------------------------

pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn norm(a: V3) -> V3 {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

#[derive(Clone, Copy, Debug)]
pub struct Light {
    /// Eye-space position (the scenes use an identity modelview for lights).
    pub pos: [f64; 4],
    pub ambient: [f64; 4],
    pub diffuse: [f64; 4],
}

#[derive(Clone, Copy, Debug)]
pub struct Material {
    pub ambient: [f64; 4],
    pub diffuse: [f64; 4],
    pub emission: [f64; 4],
}

#[derive(Clone, Debug)]
pub struct Lighting {
    pub model_ambient: [f64; 4],
    pub lights: Vec<Light>,
}

fn clamp01(x: f64) -> f64 {
    x.clamp(0.0, 1.0)
}

impl Lighting {
    /// Unit vector from the surface point `p` to light `k`.
    pub fn l_dir(&self, k: usize, p: V3) -> V3 {
        let l = &self.lights[k];
        if l.pos[3] == 0.0 {
            norm([l.pos[0], l.pos[1], l.pos[2]])
        } else {
            norm(sub([l.pos[0] / l.pos[3], l.pos[1] / l.pos[3], l.pos[2] / l.pos[3]], p))
        }
    }

    /// L_k·n for each light (`n` unit).
    pub fn dots(&self, p: V3, n: V3) -> Vec<f64> {
        (0..self.lights.len()).map(|k| dot(self.l_dir(k, p), n)).collect()
    }

    /// t = max over lights of L_k·n.
    pub fn t(&self, p: V3, n: V3) -> f64 {
        self.dots(p, n).into_iter().fold(f64::NEG_INFINITY, f64::max)
    }

    /// (C_s, C_i) as floats, clamped to [0,1]; alpha = material diffuse alpha.
    pub fn bands_f(&self, m: &Material) -> ([f64; 4], [f64; 4]) {
        let mut cs = [0.0; 4];
        let mut ci = [0.0; 4];
        for c in 0..3 {
            let mut s = m.emission[c] + self.model_ambient[c] * m.ambient[c];
            for l in &self.lights {
                s += l.ambient[c] * m.ambient[c];
            }
            let mut i = s;
            for l in &self.lights {
                i += l.diffuse[c] * m.diffuse[c];
            }
            cs[c] = clamp01(s);
            ci[c] = clamp01(i);
        }
        cs[3] = clamp01(m.diffuse[3]);
        ci[3] = clamp01(m.diffuse[3]);
        (cs, ci)
    }

    /// (C_s, C_i) as bytes.
    pub fn bands(&self, m: &Material) -> ([u8; 4], [u8; 4]) {
        let (s, i) = self.bands_f(m);
        (to_bytes(s), to_bytes(i))
    }
}

pub fn to_bytes(c: [f64; 4]) -> [u8; 4] {
    [0, 1, 2, 3].map(|k| (clamp01(c[k]) * 255.0).round() as u8)
}

/// GL_MODULATE of a texel with a float colour, as bytes.
pub fn modulate(texel: [u8; 4], c: [f64; 4]) -> [u8; 4] {
    [0, 1, 2, 3].map(|k| (texel[k] as f64 * clamp01(c[k])).round() as u8)
}

pub fn close(a: [u8; 4], b: [u8; 4], tol: i32) -> bool {
    (0..4).all(|k| (a[k] as i32 - b[k] as i32).abs() <= tol)
}

/// The scene values shared with scene.c (keep in sync with its comments).
pub mod values {
    use super::*;

    pub const STD_MATERIAL: Material =
        Material { ambient: [0.3, 0.2, 0.1, 1.0], diffuse: [0.9, 0.5, 0.2, 1.0], emission: [0.0, 0.0, 0.0, 1.0] };
    pub const BACK_MATERIAL: Material =
        Material { ambient: [0.1, 0.2, 0.3, 1.0], diffuse: [0.2, 0.6, 0.9, 1.0], emission: [0.0, 0.0, 0.0, 1.0] };

    pub fn std_light(pos: [f64; 4]) -> Light {
        Light { pos, ambient: [0.1, 0.1, 0.1, 1.0], diffuse: [0.8, 0.8, 0.8, 1.0] }
    }

    pub fn std_lighting(pos: [f64; 4]) -> Lighting {
        Lighting { model_ambient: [0.2, 0.2, 0.2, 1.0], lights: vec![std_light(pos)] }
    }

    pub fn two_lights() -> Lighting {
        Lighting {
            model_ambient: [0.2, 0.2, 0.2, 1.0],
            lights: vec![
                std_light([1.0, 0.0, 0.3, 0.0]),
                Light { pos: [-1.0, 0.0, 0.3, 0.0], ambient: [0.05, 0.05, 0.05, 1.0], diffuse: [0.3, 0.4, 0.5, 1.0] },
            ],
        }
    }

    pub fn variants_lighting() -> Lighting {
        Lighting {
            model_ambient: [0.2, 0.2, 0.2, 1.0],
            lights: vec![Light {
                pos: [1.0, 1.0, 1.0, 0.0],
                ambient: [0.1, 0.05, 0.0, 1.0],
                diffuse: [0.6, 0.4, 0.2, 1.0],
            }],
        }
    }

    pub const WHITE_MATERIAL: Material =
        Material { ambient: [1.0; 4], diffuse: [1.0; 4], emission: [0.0, 0.0, 0.0, 1.0] };

    /// colormat: (centre, material) of the four spheres of radius 0.55.
    pub fn colormat_objects() -> Vec<([f64; 2], Material)> {
        let ad = |c: [f64; 4]| Material { ambient: c, diffuse: c, emission: [0.0, 0.0, 0.0, 1.0] };
        vec![
            ([-0.6, -0.6], ad([1.0, 0.2, 0.2, 1.0])),
            ([0.6, -0.6], ad([0.2, 1.0, 0.3, 1.0])),
            ([-0.6, 0.6], ad([0.3, 0.4, 1.0, 1.0])),
            (
                [0.6, 0.6],
                Material {
                    ambient: [0.3, 0.2, 0.1, 1.0],
                    diffuse: [1.0, 1.0, 0.0, 0.6],
                    emission: [0.0, 0.0, 0.0, 1.0],
                },
            ),
        ]
    }

    pub const TEX_A: [u8; 4] = [255, 255, 255, 255];
    pub const TEX_B: [u8; 4] = [64, 128, 192, 255];
}

// ---------------------------------------------------------------------------
// Geometry: analytic surfaces and the scene's own tessellation
// ---------------------------------------------------------------------------

/// Ortho coordinates of pixel centre (x, y) for glOrtho(-1.2,1.2,-1.2,1.2).
pub fn pixel_uv(x: usize, y: usize, w: usize, h: usize) -> (f64, f64) {
    (-1.2 + 2.4 * (x as f64 + 0.5) / w as f64, -1.2 + 2.4 * (y as f64 + 0.5) / h as f64)
}

/// What the analytic model says is at a pixel centre.
#[derive(Clone, Copy, Debug)]
pub struct Surf {
    pub p: V3,
    /// Unit normal used for lighting (already flipped for back faces).
    pub n: V3,
    /// Index into the scene's groups (object / material).
    pub group: usize,
}

#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub surf: Option<Surf>,
    /// Distance (ortho units) to the nearest silhouette or part boundary.
    pub edge: f64,
}

/// Sphere of radius r centred at (cx, cy, 0), seen from +z.
pub fn sphere_sample(u: f64, v: f64, c: [f64; 2], r: f64, group: usize) -> Sample {
    let (du, dv) = ((u - c[0]) / r, (v - c[1]) / r);
    let d2 = du * du + dv * dv;
    let edge = (d2.sqrt() - 1.0).abs() * r;
    if d2 >= 1.0 {
        return Sample { surf: None, edge };
    }
    let w = (1.0 - d2).sqrt();
    Sample { surf: Some(Surf { p: [u, v, w * r], n: [du, dv, w], group }), edge }
}

/// Unit sphere scaled by s (x²/sx² + y²/sy² + z²/sz² = 1), seen from +z.
pub fn ellipsoid_sample(u: f64, v: f64, s: V3, group: usize) -> Sample {
    let g = (u * u / (s[0] * s[0]) + v * v / (s[1] * s[1])).sqrt();
    let grad = ((u / (s[0] * s[0] * g.max(1e-9))).powi(2) + (v / (s[1] * s[1] * g.max(1e-9))).powi(2)).sqrt();
    let edge = (g - 1.0).abs() / grad.max(1e-9);
    if g >= 1.0 {
        return Sample { surf: None, edge };
    }
    let z = s[2] * (1.0 - g * g).sqrt();
    let n = norm([u / (s[0] * s[0]), v / (s[1] * s[1]), z / (s[2] * s[2])]);
    Sample { surf: Some(Surf { p: [u, v, z], n, group }), edge }
}

/// two_sided: x < 0 front cap (group 0, normal n), x > 0 inside of the bowl
/// (group 1, normal (-u, -v, w)).
pub fn two_sided_sample(u: f64, v: f64) -> Sample {
    let s = sphere_sample(u, v, [0.0, 0.0], 1.0, 0);
    let edge = s.edge.min(u.abs());
    match s.surf {
        None => Sample { surf: None, edge },
        Some(mut f) => {
            if u > 0.0 {
                f.group = 1;
                f.p = [u, v, -f.p[2]];
                f.n = [-f.n[0], -f.n[1], f.n[2]];
            }
            Sample { surf: Some(f), edge }
        }
    }
}

pub fn colormat_sample(u: f64, v: f64) -> Sample {
    let mut best = Sample { surf: None, edge: f64::INFINITY };
    for (k, (c, _)) in values::colormat_objects().iter().enumerate() {
        let s = sphere_sample(u, v, *c, 0.55, k);
        if s.surf.is_some() {
            best.surf = s.surf;
        }
        best.edge = best.edge.min(s.edge);
    }
    best
}

/// One triangle of the tessellation, eye space; normals unit (before facing).
#[derive(Clone, Copy, Debug)]
pub struct Tri {
    pub p: [V3; 3],
    pub n: [V3; 3],
}

pub fn ring_point(i: usize, j: usize, lat: usize, lon: usize) -> V3 {
    if i == 0 {
        return [0.0, 1.0, 0.0];
    }
    if i == lat {
        return [0.0, -1.0, 0.0];
    }
    let th = std::f64::consts::PI * i as f64 / lat as f64;
    let ph = 2.0 * std::f64::consts::PI * (j % lon) as f64 / lon as f64;
    [th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()]
}

/// The unit-sphere tessellation of scene.c (rings [0, lat), longitudes
/// [j0, j1)), each quad given with both diagonal splits, mapped by
/// `pos` / `nrm` (object -> eye).
pub fn sphere_mesh(
    lat: usize,
    lon: usize,
    j0: usize,
    j1: usize,
    pos: &dyn Fn(V3) -> V3,
    nrm: &dyn Fn(V3) -> V3,
) -> Vec<Tri> {
    let mut out = Vec::new();
    let mk = |a: V3, b: V3, c: V3| Tri { p: [pos(a), pos(b), pos(c)], n: [norm(nrm(a)), norm(nrm(b)), norm(nrm(c))] };
    for i in 0..lat {
        for j in j0..j1 {
            let a0 = ring_point(i, j, lat, lon);
            let a1 = ring_point(i, j + 1, lat, lon);
            let b0 = ring_point(i + 1, j, lat, lon);
            let b1 = ring_point(i + 1, j + 1, lat, lon);
            if i == 0 {
                out.push(mk(b0, a0, b1));
            } else if i == lat - 1 {
                out.push(mk(b0, a0, a1));
            } else {
                out.push(mk(b0, a0, a1));
                out.push(mk(b0, a1, b1));
                out.push(mk(b0, a0, b1));
                out.push(mk(a0, a1, b1));
            }
        }
    }
    out
}

/// Per pixel: the range of `L·n` values a correct implementation may produce
/// there, from rasterising the tessellation: vertex `t` interpolated (max of
/// interpolated per-light dots, and interpolated max), and per-pixel normal /
/// position interpolation.  `None` where no front-most triangle covers the
/// pixel centre.  Back-facing triangles (screen clockwise) use -n, as GL's
/// two-sided lighting; for one-sided scenes only front-facing triangles are
/// visible anyway.
pub fn t_bounds(mesh: &[Tri], lighting: &Lighting, w: usize, h: usize) -> Vec<Option<(f64, f64)>> {
    let to_px = |p: V3| ((p[0] + 1.2) / 2.4 * w as f64, (p[1] + 1.2) / 2.4 * h as f64);
    let mut zbuf = vec![f64::NEG_INFINITY; w * h];
    let mut bounds: Vec<Option<(f64, f64)>> = vec![None; w * h];
    // Pass 0: depth; pass 1: accumulate values of the front-most triangles.
    for pass in 0..2 {
        for tri in mesh {
            let s = tri.p.map(to_px);
            let area = (s[1].0 - s[0].0) * (s[2].1 - s[0].1) - (s[2].0 - s[0].0) * (s[1].1 - s[0].1);
            if area.abs() < 1e-12 {
                continue;
            }
            let flip = if area < 0.0 { -1.0 } else { 1.0 };
            let n = tri.n.map(|n| [n[0] * flip, n[1] * flip, n[2] * flip]);
            let tv: Vec<Vec<f64>> = (0..3).map(|k| lighting.dots(tri.p[k], n[k])).collect();
            let xmin = s.iter().map(|q| q.0).fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
            let xmax = (s.iter().map(|q| q.0).fold(f64::NEG_INFINITY, f64::max).ceil() as isize).min(w as isize - 1);
            let ymin = s.iter().map(|q| q.1).fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
            let ymax = (s.iter().map(|q| q.1).fold(f64::NEG_INFINITY, f64::max).ceil() as isize).min(h as isize - 1);
            if xmax < 0 || ymax < 0 {
                continue;
            }
            for y in ymin..=ymax as usize {
                for x in xmin..=xmax as usize {
                    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                    let e = |a: (f64, f64), b: (f64, f64)| (b.0 - a.0) * (py - a.1) - (px - a.0) * (b.1 - a.1);
                    let l0 = e(s[1], s[2]) / area;
                    let l1 = e(s[2], s[0]) / area;
                    let l2 = e(s[0], s[1]) / area;
                    let tol = -1e-6;
                    if l0 < tol || l1 < tol || l2 < tol {
                        continue;
                    }
                    let l = [l0, l1, l2];
                    let z = (0..3).map(|k| l[k] * tri.p[k][2]).sum::<f64>();
                    let idx = y * w + x;
                    if pass == 0 {
                        if z > zbuf[idx] {
                            zbuf[idx] = z;
                        }
                        continue;
                    }
                    if z < zbuf[idx] - 1e-3 {
                        continue;
                    }
                    let mut vals = Vec::with_capacity(4);
                    // interpolated max of per-vertex t
                    vals.push((0..3).map(|k| l[k] * tv[k].iter().cloned().fold(f64::NEG_INFINITY, f64::max)).sum());
                    // max over lights of interpolated per-light dots
                    vals.push(
                        (0..lighting.lights.len())
                            .map(|j| (0..3).map(|k| l[k] * tv[k][j]).sum::<f64>())
                            .fold(f64::NEG_INFINITY, f64::max),
                    );
                    // per-pixel: interpolated position and normal
                    let ip = [0, 1, 2].map(|c| (0..3).map(|k| l[k] * tri.p[k][c]).sum::<f64>());
                    let inn = [0, 1, 2].map(|c| (0..3).map(|k| l[k] * n[k][c]).sum::<f64>());
                    vals.push(lighting.t(ip, norm(inn)));
                    // per-pixel without renormalising the interpolated normal
                    vals.push(lighting.dots(ip, inn).into_iter().fold(f64::NEG_INFINITY, f64::max));
                    let lo = vals.iter().cloned().fold(f64::INFINITY, f64::min);
                    let hi = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                    bounds[idx] = Some(match bounds[idx] {
                        None => (lo, hi),
                        Some((a, b)) => (a.min(lo), b.max(hi)),
                    });
                }
            }
        }
    }
    bounds
}

// ---------------------------------------------------------------------------
// Checking a cel image against the model
// ---------------------------------------------------------------------------

pub struct Expectation<'a> {
    pub lighting: Lighting,
    /// Material per group.
    pub materials: Vec<Material>,
    pub sample: &'a dyn Fn(f64, f64) -> Sample,
    pub mesh: Vec<Tri>,
    pub threshold: f64,
    /// Extra slack in L·n units on top of the tessellation bounds.
    pub eps: f64,
    /// Skip pixels within this many pixels of a silhouette / part boundary.
    pub edge_px: f64,
    /// Texel at (u, v) for textured scenes; None = skip this pixel.
    pub texture: Option<&'a dyn Fn(f64, f64) -> Option<[u8; 4]>>,
    /// Colour tolerance per channel.
    pub tol: i32,
}

#[derive(Debug, Default, Clone)]
pub struct GroupStats {
    pub surface: usize,
    pub considered: usize,
    pub matched: usize,
    /// Considered pixels whose colour equals the lit (C_i) band.
    pub lit: usize,
    /// Considered pixels whose colour equals the shadow (C_s) band.
    pub shadow: usize,
    /// Considered pixels matching neither band.
    pub other: usize,
}

#[derive(Debug, Default)]
pub struct Report {
    pub groups: Vec<GroupStats>,
    pub background_bad: usize,
    pub background: usize,
    pub skipped_margin: usize,
    pub skipped_edge: usize,
    pub first_mismatches: Vec<String>,
}

impl Report {
    pub fn considered(&self) -> usize {
        self.groups.iter().map(|g| g.considered).sum()
    }
    pub fn matched(&self) -> usize {
        self.groups.iter().map(|g| g.matched).sum()
    }
    pub fn fraction(&self) -> f64 {
        self.matched() as f64 / self.considered().max(1) as f64
    }

    pub fn print(&self, name: &str) {
        eprintln!(
            "[{name}] considered {} matched {} ({:.4}%), skipped: margin {} edge {}, background bad {}/{}",
            self.considered(),
            self.matched(),
            100.0 * self.fraction(),
            self.skipped_margin,
            self.skipped_edge,
            self.background_bad,
            self.background
        );
        for (k, g) in self.groups.iter().enumerate() {
            eprintln!(
                "[{name}]   group {k}: surface {} considered {} matched {} lit {} shadow {} other {}",
                g.surface, g.considered, g.matched, g.lit, g.shadow, g.other
            );
        }
        for m in &self.first_mismatches {
            eprintln!("[{name}]   {m}");
        }
    }

    /// The standard assertions: >= 99.5% of considered pixels match (±tol),
    /// both bands present in every group (each >= 10% of the group's surface),
    /// no third colour among considered pixels, background untouched.
    pub fn assert_toon(&self, name: &str, img: &Image) {
        self.print(name);
        let bad = || {
            let p = artifact_dir().join(format!("{name}.png"));
            img.save_png(&p);
            format!("(image saved to {})", p.display())
        };
        assert!(self.considered() > 0, "[{name}] no pixels considered {}", bad());
        assert!(
            self.fraction() >= 0.995,
            "[{name}] only {:.3}% of considered pixels match the toon expectation {}",
            100.0 * self.fraction(),
            bad()
        );
        for (k, g) in self.groups.iter().enumerate() {
            assert!(
                g.lit * 10 >= g.surface && g.shadow * 10 >= g.surface,
                "[{name}] group {k}: bands lit {} shadow {} of {} surface pixels (each must be >= 10%) {}",
                g.lit,
                g.shadow,
                g.surface,
                bad()
            );
            assert_eq!(g.other, 0, "[{name}] group {k}: {} pixels of neither band colour {}", g.other, bad());
        }
        assert_eq!(self.background_bad, 0, "[{name}] background pixels changed {}", bad());
    }
}

pub fn check_toon(img: &Image, e: &Expectation) -> Report {
    let (w, h) = (img.w, img.h);
    let bounds = t_bounds(&e.mesh, &e.lighting, w, h);
    let bands: Vec<([f64; 4], [f64; 4])> = e.materials.iter().map(|m| e.lighting.bands_f(m)).collect();
    let mut r = Report { groups: vec![GroupStats::default(); e.materials.len()], ..Default::default() };
    let px_size = 2.4 / w.min(h) as f64;
    for y in 0..h {
        for x in 0..w {
            let (u, v) = pixel_uv(x, y, w, h);
            let s = (e.sample)(u, v);
            let got = img.px(x, y);
            let near_edge = s.edge < e.edge_px * px_size;
            let Some(surf) = s.surf else {
                if !near_edge {
                    r.background += 1;
                    if got != [0, 0, 0, 0] {
                        r.background_bad += 1;
                    }
                }
                continue;
            };
            let g = &mut r.groups[surf.group];
            g.surface += 1;
            if near_edge {
                r.skipped_edge += 1;
                continue;
            }
            let t = e.lighting.t(surf.p, surf.n);
            let (mut lo, mut hi) = (t, t);
            match bounds[y * w + x] {
                Some((a, b)) => {
                    lo = lo.min(a);
                    hi = hi.max(b);
                }
                None => {
                    r.skipped_edge += 1;
                    continue;
                }
            }
            if e.threshold >= lo - e.eps && e.threshold <= hi + e.eps {
                r.skipped_margin += 1;
                continue;
            }
            let (cs, ci) = bands[surf.group];
            let (exp_s, exp_i) = match e.texture {
                None => (to_bytes(cs), to_bytes(ci)),
                Some(tf) => match tf(u, v) {
                    None => {
                        r.skipped_margin += 1;
                        continue;
                    }
                    Some(texel) => (modulate(texel, cs), modulate(texel, ci)),
                },
            };
            let lit = t >= e.threshold;
            let expected = if lit { exp_i } else { exp_s };
            g.considered += 1;
            let is_i = close(got, exp_i, e.tol);
            let is_s = close(got, exp_s, e.tol);
            if is_i {
                g.lit += 1;
            }
            if is_s {
                g.shadow += 1;
            }
            if !is_i && !is_s {
                g.other += 1;
            }
            if close(got, expected, e.tol) {
                g.matched += 1;
            } else if r.first_mismatches.len() < 8 {
                r.first_mismatches.push(format!(
                    "mismatch at ({x},{y}) uv=({u:.3},{v:.3}) t={t:.4} bounds=({lo:.4},{hi:.4}) got {got:?} expected {expected:?} (C_s {exp_s:?}, C_i {exp_i:?})"
                ));
            }
        }
    }
    r
}

// ---------------------------------------------------------------------------
// Ready-made expectations for the scenes
// ---------------------------------------------------------------------------

pub const LAT: usize = 32;
pub const LON: usize = 64;

pub fn unit_sphere_mesh() -> Vec<Tri> {
    sphere_mesh(LAT, LON, 0, LON, &|p| p, &|p| p)
}

pub fn sphere_sample_unit(u: f64, v: f64) -> Sample {
    sphere_sample(u, v, [0.0, 0.0], 1.0, 0)
}

fn base<'a>(
    lighting: Lighting,
    materials: Vec<Material>,
    sample: &'a dyn Fn(f64, f64) -> Sample,
    mesh: Vec<Tri>,
) -> Expectation<'a> {
    Expectation { lighting, materials, sample, mesh, threshold: 0.5, eps: 0.005, edge_px: 1.5, texture: None, tol: 1 }
}

pub fn expect_sphere(light_pos: [f64; 4]) -> Expectation<'static> {
    expect_sphere_tess(light_pos, LAT, LON)
}

/// As `expect_sphere` for a scene run with SCENE_LAT=lat, SCENE_LON=lon.
pub fn expect_sphere_tess(light_pos: [f64; 4], lat: usize, lon: usize) -> Expectation<'static> {
    base(
        values::std_lighting(light_pos),
        vec![values::STD_MATERIAL],
        &sphere_sample_unit,
        sphere_mesh(lat, lon, 0, lon, &|p| p, &|p| p),
    )
}

pub fn ellipsoid_sample_std(u: f64, v: f64) -> Sample {
    ellipsoid_sample(u, v, [1.0, 0.5, 0.8], 0)
}

pub fn expect_ellipsoid() -> Expectation<'static> {
    let s = [1.0, 0.5, 0.8];
    let mesh = sphere_mesh(LAT, LON, 0, LON, &move |p| [p[0] * s[0], p[1] * s[1], p[2] * s[2]], &move |n| {
        [n[0] / s[0], n[1] / s[1], n[2] / s[2]]
    });
    base(values::std_lighting([1.0, 1.0, 1.0, 0.0]), vec![values::STD_MATERIAL], &ellipsoid_sample_std, mesh)
}

pub fn expect_colormat() -> Expectation<'static> {
    let objs = values::colormat_objects();
    let mut mesh = Vec::new();
    for (c, _) in &objs {
        let c = *c;
        mesh.extend(sphere_mesh(
            LAT,
            LON,
            0,
            LON,
            &move |p| [p[0] * 0.55 + c[0], p[1] * 0.55 + c[1], p[2] * 0.55],
            &|n| n,
        ));
    }
    base(values::std_lighting([1.0, 1.0, 1.0, 0.0]), objs.iter().map(|o| o.1).collect(), &colormat_sample, mesh)
}

/// Texel of the textured scene at (u, v): s = (u+1)/2, t = (v+1)/2 on an 8x8
/// checkerboard; None within 0.05 texel of a texel edge.
pub fn checker_texel(u: f64, v: f64) -> Option<[u8; 4]> {
    let s = (u + 1.0) / 2.0 * 8.0;
    let t = (v + 1.0) / 2.0 * 8.0;
    let near = |a: f64| {
        let f = a - a.floor();
        !(0.05..=0.95).contains(&f)
    };
    if near(s) || near(t) {
        return None;
    }
    let (i, j) = (s.floor() as i64, t.floor() as i64);
    Some(if (i + j).rem_euclid(2) == 0 { values::TEX_A } else { values::TEX_B })
}

pub fn expect_textured() -> Expectation<'static> {
    let mut e = expect_sphere([1.0, 1.0, 1.0, 0.0]);
    e.texture = Some(&checker_texel);
    e
}

pub fn expect_two_lights() -> Expectation<'static> {
    base(values::two_lights(), vec![values::STD_MATERIAL], &sphere_sample_unit, unit_sphere_mesh())
}

pub fn expect_two_sided() -> Expectation<'static> {
    let mut mesh = sphere_mesh(LAT, LON, LON / 2, LON, &|p| p, &|p| p);
    mesh.extend(sphere_mesh(LAT, LON, LON / 4, LON / 2, &|p| p, &|p| p));
    base(
        values::std_lighting([0.0, 1.0, 1.0, 0.0]),
        vec![values::STD_MATERIAL, values::BACK_MATERIAL],
        &two_sided_sample,
        mesh,
    )
}

pub fn expect_variants() -> Expectation<'static> {
    let mut e =
        base(values::variants_lighting(), vec![values::WHITE_MATERIAL], &sphere_sample_unit, unit_sphere_mesh());
    // byte normals: quantisation (1/254) and the (2c+1)/255 mapping move the
    // normal direction by up to ~0.01.
    e.eps = 0.015;
    e
}

// ---------------------------------------------------------------------------
// Stock GL (Gouraud) model, to check the harness's geometry against GL itself
// ---------------------------------------------------------------------------

impl Lighting {
    /// GL's fixed-function colour without specular:
    /// clamp(E + a_g a_m + sum_k (a_lk a_m + max(L_k·n, 0) d_lk d_m)).
    pub fn gouraud(&self, m: &Material, p: V3, n: V3) -> [f64; 4] {
        let (cs, _) = self.bands_f(m);
        let mut c = cs;
        let d = self.dots(p, n);
        for (k, ck) in c.iter_mut().enumerate().take(3) {
            let mut x = m.emission[k] + self.model_ambient[k] * m.ambient[k];
            for (j, l) in self.lights.iter().enumerate() {
                x += l.ambient[k] * m.ambient[k] + d[j].max(0.0) * l.diffuse[k] * m.diffuse[k];
            }
            *ck = clamp01(x);
        }
        c
    }
}

/// Fraction of the expectation's surface pixels (away from edges) whose stock
/// colour is within `tol` of GL's Gouraud colour at the analytic point.
pub fn gouraud_match(img: &Image, e: &Expectation, tol: i32) -> (usize, usize) {
    let (w, h) = (img.w, img.h);
    let px_size = 2.4 / w.min(h) as f64;
    let (mut ok, mut total) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let (u, v) = pixel_uv(x, y, w, h);
            let s = (e.sample)(u, v);
            let Some(surf) = s.surf else { continue };
            if s.edge < e.edge_px * px_size {
                continue;
            }
            let c = e.lighting.gouraud(&e.materials[surf.group], surf.p, surf.n);
            let exp = match e.texture {
                None => to_bytes(c),
                Some(tf) => match tf(u, v) {
                    None => continue,
                    Some(texel) => modulate(texel, c),
                },
            };
            total += 1;
            if close(img.px(x, y), exp, tol) {
                ok += 1;
            }
        }
    }
    (ok, total)
}

// ---------------------------------------------------------------------------
// Display lists, arrays, contexts: expectations and shared checks
// ---------------------------------------------------------------------------

/// Light of the second image of two_contexts / two_threads.
pub const LIGHT_B: [f64; 4] = [-1.0, 0.5, 1.0, 0.0];

/// Checks `img` against `e` and asserts the standard toon assertions.
pub fn check_expect(name: &str, img: &Image, e: &Expectation) -> Report {
    let r = check_toon(img, e);
    r.assert_toon(name, img);
    r
}

/// Whether a report passes every assertion of `Report::assert_toon`.
pub fn toon_passes(r: &Report) -> bool {
    r.considered() > 0
        && r.fraction() >= 0.995
        && r.background_bad == 0
        && r.groups.iter().all(|g| g.lit * 10 >= g.surface && g.shadow * 10 >= g.surface && g.other == 0)
}

/// The negative control: the same check must fail clearly on `img` (e.g. a
/// render with lists=off / arrays=off, where the draw is stock Gouraud):
/// well below 99.5% matching, or many pixels of neither band colour.
pub fn assert_check_fails(name: &str, img: &Image, e: &Expectation) -> Report {
    let r = check_toon(img, e);
    r.print(name);
    let other: usize = r.groups.iter().map(|g| g.other).sum();
    let colours = img.distinct_colours();
    eprintln!("[{name}] negative control: fraction {:.4} other {} distinct colours {}", r.fraction(), other, colours);
    assert!(!toon_passes(&r), "[{name}] the check passed on an image it must reject");
    assert!(
        r.fraction() < 0.95 || other * 20 > r.considered(),
        "[{name}] the check fails only marginally (fraction {:.4}, other {other}): not a strong control",
        r.fraction()
    );
    r
}

/// list_rotated / list_rotated_cae: the ellipsoid of ellipsoid_normalize
/// rotated by 90 degrees about z, i.e. semi-axes (0.5, 1, 0.8).
pub fn ellipsoid_rotated_sample(u: f64, v: f64) -> Sample {
    ellipsoid_sample(u, v, [0.5, 1.0, 0.8], 0)
}

pub fn expect_ellipsoid_rotated() -> Expectation<'static> {
    let s = [1.0, 0.5, 0.8];
    // rotation by +90 degrees about z: (x, y, z) -> (-y, x, z)
    let rot = |p: V3| [-p[1], p[0], p[2]];
    let mesh = sphere_mesh(LAT, LON, 0, LON, &move |p| rot([p[0] * s[0], p[1] * s[1], p[2] * s[2]]), &move |n| {
        rot([n[0] / s[0], n[1] / s[1], n[2] / s[2]])
    });
    base(values::std_lighting([1.0, 1.0, 1.0, 0.0]), vec![values::STD_MATERIAL], &ellipsoid_rotated_sample, mesh)
}

/// list_material: x < 0 standard material (group 0), x > 0 the "back"
/// material values used as front material (group 1).
pub fn halves_sample(u: f64, v: f64) -> Sample {
    let mut s = sphere_sample(u, v, [0.0, 0.0], 1.0, 0);
    s.edge = s.edge.min(u.abs());
    if let Some(f) = s.surf.as_mut() {
        if u > 0.0 {
            f.group = 1;
        }
    }
    s
}

pub fn expect_list_material() -> Expectation<'static> {
    base(
        values::std_lighting([1.0, 1.0, 1.0, 0.0]),
        vec![values::STD_MATERIAL, values::BACK_MATERIAL],
        &halves_sample,
        unit_sphere_mesh(),
    )
}

/// How many distinct colours the bands of an expectation's materials have (shadow and lit of
/// each).
pub fn distinct_band_colours(e: &Expectation) -> usize {
    let mut cols: Vec<[u8; 4]> = e
        .materials
        .iter()
        .flat_map(|m| {
            let (s, i) = e.lighting.bands(m);
            [s, i]
        })
        .collect();
    cols.sort();
    cols.dedup();
    cols.len()
}

/// The `flat_mesh` scene's grid (scene.c FLAT_LAT x FLAT_LON): vertex (i, j) of the unit
/// sphere, which is also its normal, in f64.
pub fn flat_vertex(i: usize, j: usize) -> V3 {
    const LAT: f64 = 6.0;
    const LON: f64 = 12.0;
    let (th, ph) = (std::f64::consts::PI * i as f64 / LAT, 2.0 * std::f64::consts::PI * j as f64 / LON);
    [th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]
}

/// The grid indices (i, j) of each `flat_mesh` triangle's provoking vertex (the third of each
/// GL_TRIANGLES triple), in the scene's order: triangle k is drawn with id colour k + 1.
pub fn flat_provoking() -> Vec<(usize, usize)> {
    let mut p = Vec::new();
    for i in 0..6 {
        for j in 0..12 {
            p.push((i + 1, j + 1));
            p.push((i, j + 1));
        }
    }
    p
}

/// Compares each pixel of `cel` that `ids` (the `flat_mesh` drawn with SCENE_IDS: triangle k in
/// colour k + 1) gives to a triangle with `want(k)` (None: not checked), to 2 per channel.
/// Returns (pixels checked, pixels wrong).
pub fn check_faces(ids: &Image, cel: &Image, want: impl Fn(usize) -> Option<[u8; 4]>) -> (usize, usize) {
    let (mut checked, mut wrong) = (0, 0);
    for y in 0..ids.h {
        for x in 0..ids.w {
            let id = ids.px(x, y);
            let k = (id[0] as usize | (id[1] as usize) << 8).wrapping_sub(1);
            if let Some(c) = want(k) {
                checked += 1;
                wrong += !close(cel.px(x, y), c, 2) as usize;
            }
        }
    }
    (checked, wrong)
}

/// A private Xvfb (display number from -displayfd, a 320x240 screen), ended on drop: `.1` is
/// the display name. Returned once it has accepted a client (celgl_launcher::x11); a server
/// that does not in 5 s is ended and another started (3 in all). None, with the reason on
/// stderr, when none does.
pub struct Xvfb(pub std::process::Child, pub String);

impl Xvfb {
    pub fn start() -> Option<Xvfb> {
        for _ in 0..3 {
            let x = Self::spawn()?;
            match celgl_launcher::x11::wait_ready(&x.1, std::time::Duration::from_secs(5)) {
                Ok(()) => return Some(x),
                Err(e) => eprintln!("Xvfb not ready: {e}"),
            }
        }
        None
    }

    fn spawn() -> Option<Xvfb> {
        use std::io::BufRead;
        let mut c = std::process::Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "320x240x24", "-nolisten", "tcp", "-noreset"])
            .stdin(std::process::Stdio::null())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::null())
            .spawn()
            .ok()?;
        let mut line = String::new();
        std::io::BufReader::new(c.stdout.take()?).read_line(&mut line).ok()?;
        let n: u32 = line.trim().parse().ok()?;
        Some(Xvfb(c, format!(":{n}")))
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        // SAFETY: signalling our own child process by its pid.
        unsafe { libc::kill(self.0.id() as i32, libc::SIGTERM) };
        let _ = self.0.wait();
    }
}
