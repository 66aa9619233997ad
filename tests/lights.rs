//! Several lights, attenuation and spot lights (issue 9 item 3, issue 9 item 14's spot lights):
//! each light gets its own band, and a light's factor f (attenuation times spot factor, GL's)
//! scales its ambient and diffuse:
//!     C = a_m (a_scene + sum_i f_i a_i) + d_m sum_i w(t_i) f_i d_i, clamped,
//! with t_i = L_i.n and w the two-tone ramp (0 below the threshold 0.5, 1 at or above).
//!
//! The scene is `lights` of tests/scenes/scene.c: the unit sphere under glOrtho, drawn in
//! immediate mode, from a display list and from arrays, in every mode. Each pixel is compared
//! with the formula evaluated from the analytic point and normal at that pixel, with this
//! independent model (no celgl code). Where the tessellation lets a correct implementation
//! differ from the analytic value, the pixel's allowance comes from rasterising the scene's
//! own tessellation (as tests/common's `t_bounds`): a pixel whose t_i may fall on either side
//! of the threshold (vertex-interpolated, per-pixel interpolated or analytic) is skipped, and
//! where f_i varies over a triangle the colour may lie anywhere between its values at the
//! triangle's vertices, the pixel's interpolated position and the analytic point (the colour
//! is monotone in each f_i, so the bounds are the colours at the extremes). At least 99.5% of
//! the remaining pixels must match, as the existing toon checks require.
//!
//! Needs gcc, libosmesa6-dev, libglu1-mesa-dev, and `cargo build --release`.

mod common;

use common::*;

const N: usize = 256;
const THRESHOLD: f64 = 0.5;
/// Slack in L.n units on top of the tessellation's bounds (as tests/common's expectations).
const EPS: f64 = 0.005;
/// Colour tolerance per channel (bytes): rounding of the driver's 8-bit colour.
const TOL: f64 = 1.0;

#[derive(Clone, Copy, Debug)]
struct Light {
    pos: [f64; 4],
    ambient: V3,
    diffuse: V3,
    /// (direction, cutoff in degrees, exponent).
    spot: Option<(V3, f64, f64)>,
    attenuation: [f64; 3],
}

/// The scene's lights and material (scene.c's comment on `lights`).
struct Setup {
    scene_ambient: V3,
    lights: Vec<Light>,
    m_ambient: V3,
    m_diffuse: V3,
    /// The back material (ambient, diffuse) of the two-sided form (group 1).
    back: (V3, V3),
}

fn dir_light(pos: [f64; 4], ambient: V3, diffuse: V3) -> Light {
    Light { pos, ambient, diffuse, spot: None, attenuation: [1.0, 0.0, 0.0] }
}

fn setup(which: &str) -> Setup {
    let lights = match which {
        "rgb" => vec![
            dir_light([1.0, 0.0, 1.0, 0.0], [0.1, 0.0, 0.0], [0.7, 0.0, 0.0]),
            dir_light([0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 0.1], [0.0, 0.0, 0.7]),
        ],
        "spot" => vec![Light {
            spot: Some(([0.0, 0.0, -1.0], 15.0, 0.0)),
            ..dir_light([0.0, 0.0, 3.0, 1.0], [0.6; 3], [0.8; 3])
        }],
        "dirspot" => vec![Light {
            spot: Some(([0.0, -(3f64.sqrt()), -1.0], 70.0, 1.0)),
            ..dir_light([0.0, 0.0, 1.0, 0.0], [0.4; 3], [0.8; 3])
        }],
        "atten" => vec![
            Light { attenuation: [0.5, 0.4, 0.3], ..dir_light([1.0, 1.0, 1.5, 1.0], [0.6, 0.3, 0.3], [0.9, 0.9, 0.6]) },
            dir_light([-1.0, 0.0, 0.0, 0.0], [0.0; 3], [0.0, 0.5, 0.0]),
        ],
        // scene.c's two_lights, material and light model as sphere_dir.
        "two_lights" => {
            return Setup {
                scene_ambient: [0.2; 3],
                lights: vec![
                    dir_light([1.0, 0.0, 0.3, 0.0], [0.1; 3], [0.8; 3]),
                    dir_light([-1.0, 0.0, 0.3, 0.0], [0.05; 3], [0.3, 0.4, 0.5]),
                ],
                m_ambient: [0.3, 0.2, 0.1],
                m_diffuse: [0.9, 0.5, 0.2],
                back: ([0.0; 3], [0.0; 3]),
            }
        }
        _ => unreachable!(),
    };
    Setup {
        scene_ambient: [0.1; 3],
        lights,
        m_ambient: [0.5; 3],
        m_diffuse: [1.0; 3],
        back: ([0.3; 3], [0.5, 1.0, 0.5]),
    }
}

impl Setup {
    /// (t_i, f_i) of every light at eye-space point p with normal n (not necessarily unit:
    /// t is then as a shader without renormalisation computes it).
    fn terms(&self, p: V3, n: V3) -> Vec<(f64, f64)> {
        self.lights
            .iter()
            .map(|l| {
                if l.pos[3] == 0.0 {
                    // Never attenuated; a cone applies with L the light's direction.
                    let ld = norm([l.pos[0], l.pos[1], l.pos[2]]);
                    let f = match l.spot {
                        None => 1.0,
                        Some((axis, cutoff, e)) => {
                            let c = -dot(ld, norm(axis));
                            if c < cutoff.to_radians().cos() {
                                0.0
                            } else {
                                c.max(0.0).powf(e)
                            }
                        }
                    };
                    return (dot(ld, n), f);
                }
                let v = sub([l.pos[0] / l.pos[3], l.pos[1] / l.pos[3], l.pos[2] / l.pos[3]], p);
                let d = dot(v, v).sqrt();
                let ld = norm(v);
                let [k0, k1, k2] = l.attenuation;
                let mut f = 1.0 / (k0 + k1 * d + k2 * d * d);
                if let Some((axis, cutoff, e)) = l.spot {
                    let c = -dot(ld, norm(axis));
                    f *= if c < cutoff.to_radians().cos() { 0.0 } else { c.max(0.0).powf(e) };
                }
                (dot(ld, n), f)
            })
            .collect()
    }

    /// The colour (0-1) for bands `lit` and factors `f` of the material of `group` (1: back).
    fn colour(&self, lit: &[bool], f: &[f64], group: usize) -> V3 {
        let (ma, md) = if group == 1 { self.back } else { (self.m_ambient, self.m_diffuse) };
        [0, 1, 2].map(|c| {
            let mut amb = self.scene_ambient[c];
            let mut dif = 0.0;
            for (k, l) in self.lights.iter().enumerate() {
                amb += f[k] * l.ambient[c];
                if lit[k] {
                    dif += f[k] * l.diffuse[c];
                }
            }
            (ma[c] * amb + md[c] * dif).clamp(0.0, 1.0)
        })
    }
}

/// What the tessellation allows at one pixel: per light the range of t and of f.
#[derive(Clone, Debug)]
struct Allow {
    t: Vec<(f64, f64)>,
    f: Vec<(f64, f64)>,
}

fn widen(r: &mut (f64, f64), x: f64) {
    r.0 = r.0.min(x);
    r.1 = r.1.max(x);
}

/// Rasterises the scene's tessellation (front-most triangles, each quad with both diagonals)
/// and gathers, per pixel, the values a correct implementation may use there: per-vertex
/// values interpolated, and per-pixel values from the interpolated position and normal
/// (renormalised or not).
fn allowances(s: &Setup, mesh: &[Tri]) -> Vec<Option<Allow>> {
    let to_px = |p: V3| ((p[0] + 1.2) / 2.4 * N as f64, (p[1] + 1.2) / 2.4 * N as f64);
    let nl = s.lights.len();
    let mut zbuf = vec![f64::NEG_INFINITY; N * N];
    let mut out: Vec<Option<Allow>> = vec![None; N * N];
    for pass in 0..2 {
        for tri in mesh {
            let q = tri.p.map(to_px);
            let area = (q[1].0 - q[0].0) * (q[2].1 - q[0].1) - (q[2].0 - q[0].0) * (q[1].1 - q[0].1);
            if area.abs() <= 1e-12 {
                continue;
            }
            // Back-facing (screen clockwise): lit with -n, as two-sided lighting does (a
            // one-sided scene's back faces are hidden behind its front faces anyway).
            let flip = if area < 0.0 { -1.0 } else { 1.0 };
            let nrm = tri.n.map(|n| n.map(|c| c * flip));
            let tv: Vec<Vec<(f64, f64)>> = (0..3).map(|k| s.terms(tri.p[k], nrm[k])).collect();
            let xs = q.map(|a| a.0);
            let ys = q.map(|a| a.1);
            let x0 = xs.iter().cloned().fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
            let x1 = (xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max).ceil() as usize).min(N - 1);
            let y0 = ys.iter().cloned().fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
            let y1 = (ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max).ceil() as usize).min(N - 1);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                    let e = |a: (f64, f64), b: (f64, f64)| (b.0 - a.0) * (py - a.1) - (px - a.0) * (b.1 - a.1);
                    let l = [e(q[1], q[2]) / area, e(q[2], q[0]) / area, e(q[0], q[1]) / area];
                    if l.iter().any(|&v| v < -1e-6) {
                        continue;
                    }
                    let z: f64 = (0..3).map(|k| l[k] * tri.p[k][2]).sum();
                    let idx = y * N + x;
                    if pass == 0 {
                        zbuf[idx] = zbuf[idx].max(z);
                        continue;
                    }
                    if z < zbuf[idx] - 1e-3 {
                        continue;
                    }
                    let ip = [0, 1, 2].map(|c| (0..3).map(|k| l[k] * tri.p[k][c]).sum::<f64>());
                    let inn = [0, 1, 2].map(|c| (0..3).map(|k| l[k] * nrm[k][c]).sum::<f64>());
                    let pp = s.terms(ip, norm(inn));
                    let pu = s.terms(ip, inn);
                    let a = out[idx].get_or_insert_with(|| Allow {
                        t: vec![(f64::INFINITY, f64::NEG_INFINITY); nl],
                        f: vec![(f64::INFINITY, f64::NEG_INFINITY); nl],
                    });
                    for j in 0..nl {
                        let ti: f64 = (0..3).map(|k| l[k] * tv[k][j].0).sum();
                        for t in [ti, pp[j].0, pu[j].0] {
                            widen(&mut a.t[j], t);
                        }
                        for tk in &tv {
                            widen(&mut a.f[j], tk[j].1);
                        }
                        widen(&mut a.f[j], pp[j].1);
                    }
                }
            }
        }
    }
    out
}

#[derive(Debug, Default)]
struct Tally {
    considered: usize,
    matched: usize,
    margin: usize,
    background_bad: usize,
    /// Considered pixels per combination of lit bands (bit k: light k lit).
    tones: [usize; 4],
    first: Vec<String>,
}

/// Compares every pixel with the model; returns the tally.
fn check(img: &Image, s: &Setup) -> Tally {
    check_with(img, s, &sphere_sample_unit, &unit_sphere_mesh())
}

/// [`check`] of the two-sided form (tests/common's two_sided geometry).
fn check_two_sided(img: &Image, s: &Setup) -> Tally {
    let mut mesh = sphere_mesh(LAT, LON, LON / 2, LON, &|p| p, &|p| p);
    mesh.extend(sphere_mesh(LAT, LON, LON / 4, LON / 2, &|p| p, &|p| p));
    check_with(img, s, &two_sided_sample, &mesh)
}

/// [`check`] of the textured form: the expected colours modulated by the checker's texel
/// (tests/common's `checker_texel`; pixels near a texel edge are skipped).
fn check_textured(img: &Image, s: &Setup) -> Tally {
    check_full(img, s, &sphere_sample_unit, &unit_sphere_mesh(), true)
}

fn check_with(img: &Image, s: &Setup, sample: &dyn Fn(f64, f64) -> Sample, mesh: &[Tri]) -> Tally {
    check_full(img, s, sample, mesh, false)
}

fn check_full(img: &Image, s: &Setup, sample: &dyn Fn(f64, f64) -> Sample, mesh: &[Tri], textured: bool) -> Tally {
    let allow = allowances(s, mesh);
    let px_size = 2.4 / N as f64;
    let mut r = Tally::default();
    for y in 0..N {
        for x in 0..N {
            let (u, v) = pixel_uv(x, y, N, N);
            let smp = sample(u, v);
            let got = img.px(x, y);
            if smp.edge < 1.5 * px_size {
                continue;
            }
            let Some(surf) = smp.surf else {
                if got != [0, 0, 0, 0] {
                    r.background_bad += 1;
                }
                continue;
            };
            let Some(a) = &allow[y * N + x] else { continue };
            let exact = s.terms(surf.p, surf.n);
            let mut t_range = a.t.clone();
            let mut f_range = a.f.clone();
            for (j, &(t, f)) in exact.iter().enumerate() {
                widen(&mut t_range[j], t);
                widen(&mut f_range[j], f);
            }
            if t_range.iter().any(|&(lo, hi)| THRESHOLD >= lo - EPS && THRESHOLD <= hi + EPS) {
                r.margin += 1;
                continue;
            }
            let texel = match textured.then(|| checker_texel(u, v)) {
                None => [255u8; 4],
                Some(Some(t)) => t,
                Some(None) => {
                    r.margin += 1;
                    continue;
                }
            };
            let lit: Vec<bool> = exact.iter().map(|&(t, _)| t >= THRESHOLD).collect();
            let scale = |c: V3| [0, 1, 2].map(|k| c[k] * texel[k] as f64 / 255.0);
            let lo = scale(s.colour(&lit, &f_range.iter().map(|r| r.0).collect::<Vec<_>>(), surf.group));
            let hi = scale(s.colour(&lit, &f_range.iter().map(|r| r.1).collect::<Vec<_>>(), surf.group));
            r.considered += 1;
            let tone = lit.iter().enumerate().filter(|(_, &l)| l).map(|(k, _)| 1 << k).sum::<usize>();
            r.tones[tone.min(3)] += 1;
            let ok = (0..3).all(|c| {
                let g = got[c] as f64;
                g >= lo[c] * 255.0 - TOL - 0.5 && g <= hi[c] * 255.0 + TOL + 0.5
            }) && got[3] == 255;
            if ok {
                r.matched += 1;
            } else if r.first.len() < 8 {
                r.first.push(format!(
                    "({x},{y}) n={:.3?} lit={lit:?} got {got:?} expected {:?}..{:?}",
                    surf.n,
                    lo.map(|c| c * 255.0),
                    hi.map(|c| c * 255.0)
                ));
            }
        }
    }
    r
}

fn render_lights(which: &str, draw: &str, config: Option<&str>, extra: &[(&str, &str)]) -> Image {
    let mut env = vec![("SCENE_LIGHTS", which), ("SCENE_DRAW", draw)];
    env.extend_from_slice(extra);
    render("lights", N, N, config, &env).image
}

/// Asserts the tally passes: 99.5% of the considered pixels match, the background is
/// untouched, and each tone in `tones` (bit k: light k lit) covers at least 5% of the
/// considered pixels.
fn assert_passes(name: &str, img: &Image, r: &Tally, tones: &[usize]) {
    eprintln!(
        "[{name}] considered {} matched {} margin {} background bad {} tones {:?}",
        r.considered, r.matched, r.margin, r.background_bad, r.tones
    );
    for m in &r.first {
        eprintln!("[{name}]   {m}");
    }
    let keep = || {
        let p = artifact_dir().join(format!("lights_{name}.png"));
        img.save_png(&p);
        p.display().to_string()
    };
    assert!(r.considered > 20_000, "[{name}] too few pixels considered ({})", r.considered);
    assert!(
        r.matched as f64 >= 0.995 * r.considered as f64,
        "[{name}] {} of {} pixels match (image {})",
        r.matched,
        r.considered,
        keep()
    );
    assert_eq!(r.background_bad, 0, "[{name}] background changed (image {})", keep());
    for &t in tones {
        assert!(r.tones[t] * 20 >= r.considered, "[{name}] tone {t} covers too little: {:?}", r.tones);
    }
}

const MODES: [(&str, &str); 4] =
    [("auto", ""), ("split", "mode=split"), ("vertex", "mode=vertex"), ("pixel", "mode=pixel")];
const DRAWS: [&str; 3] = ["immediate", "list", "arrays"];

/// Red from +x+z, blue from +y+z: four tones (neither, red, blue, both), each light's diffuse only
/// where its own t passes the threshold, in every mode and for every kind of draw.
#[test]
fn two_coloured_lights_give_four_tones_in_every_mode() {
    let s = setup("rgb");
    for (mode, config) in MODES {
        for draw in DRAWS {
            let img = render_lights("rgb", draw, Some(config), &[]);
            assert_passes(&format!("rgb_{mode}_{draw}"), &img, &check(&img, &s), &[0, 1, 2, 3]);
        }
    }
}

/// The same lights with the material from glColorMaterial (the program's colour-material
/// form and the split path's per-vertex colours).
#[test]
fn two_coloured_lights_under_colour_material() {
    let s = setup("rgb");
    for (mode, config) in MODES {
        for draw in ["immediate", "arrays"] {
            let img = render_lights("rgb", draw, Some(config), &[("SCENE_CM", "1")]);
            assert_passes(&format!("rgb_cm_{mode}_{draw}"), &img, &check(&img, &s), &[0, 1, 2, 3]);
        }
    }
}

/// Two-sided lighting under the two coloured lights: the inside of the bowl takes the back
/// material and -n, each light its own band on either face.
#[test]
fn two_coloured_lights_two_sided() {
    let s = setup("rgb");
    for (mode, config) in MODES {
        for draw in ["immediate", "list"] {
            let img = render_lights("rgb", draw, Some(config), &[("SCENE_TWO_SIDED", "1")]);
            assert_passes(&format!("rgb_two_sided_{mode}_{draw}"), &img, &check_two_sided(&img, &s), &[0, 2, 3]);
        }
    }
}

/// Textured (GL_MODULATE) under the two coloured lights: each tone times the texel.
#[test]
fn two_coloured_lights_textured() {
    let s = setup("rgb");
    for (mode, config) in MODES {
        for draw in ["immediate", "list"] {
            let img = render_lights("rgb", draw, Some(config), &[("SCENE_TEX", "1")]);
            assert_passes(&format!("rgb_tex_{mode}_{draw}"), &img, &check_textured(&img, &s), &[0, 1, 2, 3]);
        }
    }
}

/// Under glShadeModel(GL_FLAT) (the program's flat variant carries every light's t in the
/// secondary colour, which the driver flat-shades): every surface pixel away from the
/// silhouette is one of the four tones (the band of a face comes from its provoking vertex,
/// so no per-pixel band is checked), and all four appear.
#[test]
fn two_coloured_lights_flat_shaded_give_only_the_four_tones() {
    let s = setup("rgb");
    let tones: Vec<[u8; 4]> = (0..4)
        .map(|k| {
            let c = s.colour(&[k & 1 != 0, k & 2 != 0], &[1.0, 1.0], 0);
            to_bytes([c[0], c[1], c[2], 1.0])
        })
        .collect();
    for (mode, config) in MODES {
        for draw in DRAWS {
            let name = format!("rgb_flat_{mode}_{draw}");
            let img = render_lights("rgb", draw, Some(config), &[("SCENE_FLAT", "1")]);
            let (mut surface, mut seen) = (0, [0usize; 4]);
            for y in 0..N {
                for x in 0..N {
                    let (u, v) = pixel_uv(x, y, N, N);
                    let smp = sphere_sample_unit(u, v);
                    if smp.surf.is_none() || smp.edge < 1.5 * 2.4 / N as f64 {
                        continue;
                    }
                    surface += 1;
                    if let Some(k) = tones.iter().position(|&t| close(img.px(x, y), t, 1)) {
                        seen[k] += 1;
                    }
                }
            }
            eprintln!("[{name}] surface {surface} tones {seen:?}");
            let matched: usize = seen.iter().sum();
            assert!(matched as f64 >= 0.995 * surface as f64, "[{name}] {matched} of {surface} pixels are tones");
            assert!(seen.iter().all(|&n| n * 20 >= surface), "[{name}] a tone is missing: {seen:?}");
        }
    }
}

/// A spot light: outside its cone neither its diffuse nor its ambient counts (GL cones a
/// light's ambient too: piglit gl-1.0-spot-light), so the surface there is the light model's
/// ambient alone; inside, its two bands.
#[test]
fn spot_light_ambient_is_zero_outside_the_cone() {
    let s = setup("spot");
    for (mode, config) in MODES {
        for draw in DRAWS {
            let img = render_lights("spot", draw, Some(config), &[]);
            let r = check(&img, &s);
            assert_passes(&format!("spot_{mode}_{draw}"), &img, &r, &[0, 1]);
            // Far outside the cone (the sphere's rim at x = +-0.9, 19.4 degrees off the axis): exactly a_m a_scene = 0.05.
            for x in [0.9f64, -0.9] {
                let px = ((x + 1.2) / 2.4 * N as f64) as usize;
                let got = img.px(px, N / 2);
                assert!(close(got, to_bytes([0.05, 0.05, 0.05, 1.0]), 1), "[spot_{mode}_{draw}] outside: {got:?}");
            }
        }
    }
}

/// A directional light with a cone: GL applies the spot factor from its direction (piglit
/// infinite-spot-light), here 0.5 on ambient and diffuse alike.
#[test]
fn directional_light_with_a_cone_is_scaled_by_its_spot_factor() {
    let s = setup("dirspot");
    for (mode, config) in MODES {
        for draw in DRAWS {
            let img = render_lights("dirspot", draw, Some(config), &[]);
            assert_passes(&format!("dirspot_{mode}_{draw}"), &img, &check(&img, &s), &[0, 1]);
        }
    }
}

/// A positional light with attenuation next to a directional one: the attenuated light's
/// ambient and diffuse fall off with distance, its band still at its own threshold.
#[test]
fn attenuated_light_with_a_directional_one() {
    let s = setup("atten");
    for (mode, config) in MODES {
        for draw in DRAWS {
            let img = render_lights("atten", draw, Some(config), &[]);
            assert_passes(&format!("atten_{mode}_{draw}"), &img, &check(&img, &s), &[0, 1, 2]);
        }
    }
}

/// scene.c's `two_lights` (lights from either side, white and blue-grey): three tones, each
/// light's diffuse only on its own side. (tests/offscreen.rs and tests/modes.rs checked this
/// scene against the former rule, the best-lit light's band with every light's diffuse.)
#[test]
fn two_lights_scene_in_every_mode() {
    let s = setup("two_lights");
    for (mode, config) in MODES {
        let img = render("two_lights", N, N, Some(config), &[]).image;
        assert_passes(&format!("two_lights_{mode}"), &img, &check(&img, &s), &[0, 1, 2]);
    }
}

/// The check rejects what it must: the stock (Gouraud) image of the same scene.
#[test]
fn the_check_rejects_stock_lighting() {
    let s = setup("rgb");
    let img = render_lights("rgb", "immediate", None, &[]);
    let r = check(&img, &s);
    eprintln!("[stock] considered {} matched {}", r.considered, r.matched);
    assert!((r.matched as f64) < 0.5 * r.considered as f64, "the check accepted stock lighting");
}
