//! Ramps of any resolution (issue 11, "Highlights and tone, from the seed"): `style=dark-comic`,
//! `style=double-source`, `bands=N`, `thresholds=`, and the diffuse highlight band
//! (`highlight=K`, `highlight-threshold=`), checked on the analytic sphere against this
//! independent f64 model (no celgl code): each light's band weight w(t) from the ramp the
//! settings describe, as the README documents it, and per light
//!     C = a_m (a_scene + sum_i a_i) + d_m sum_i w(t_i) d_i, clamped
//! (one light: C_s + w (C_i - C_s), clamped). The scene is `lights` of tests/scenes/scene.c,
//! drawn in immediate mode, from a display list and from arrays, in every mode.
//!
//! Where the tessellation lets a correct implementation differ from the analytic value, a
//! pixel is skipped when some light's t may fall on either side of any band boundary: the
//! range of t at the pixel comes from rasterising the scene's own tessellation (vertex values
//! interpolated, per-pixel values from the interpolated normal, renormalised or not), as
//! tests/lights.rs does, widened by EPS. At least 99.5% of the remaining pixels must match, as
//! the other toon checks require, and every band of the ramp must show.
//!
//! Needs gcc, libosmesa6-dev, libglu1-mesa-dev, and `cargo build --release`.

mod common;

use common::*;

const N: usize = 256;
/// Slack in L.n units: tests/lights.rs's 0.005 on top of the tessellation's bounds, plus half
/// a texel of a fine ramp (4 / 1024 in t per texel: NEAREST sampling moves a boundary that
/// falls inside a texel by at most half of one).
const EPS: f64 = 0.005 + 2.0 / 1024.0;

/// The model's ramp: band starts (the first band from -infinity) and weights.
#[derive(Clone, Debug)]
struct RampModel {
    starts: Vec<f64>,
    weights: Vec<f64>,
    /// `tints=`: each band's tint, scaling its weight per channel (None: white).
    tints: Option<Vec<V3>>,
}

impl RampModel {
    fn new(starts: &[f64], weights: &[f64]) -> RampModel {
        assert_eq!(starts.len() + 1, weights.len());
        RampModel { starts: starts.to_vec(), weights: weights.to_vec(), tints: None }
    }

    /// With each band's tint, RRGGBB bytes.
    fn tinted(mut self, tints: &[[u8; 3]]) -> RampModel {
        assert_eq!(tints.len(), self.weights.len());
        self.tints = Some(tints.iter().map(|t| t.map(|x| x as f64 / 255.0)).collect());
        self
    }

    /// The tint at t.
    fn tint(&self, t: f64) -> V3 {
        self.tints.as_ref().map_or([1.0; 3], |v| v[self.band(t)])
    }

    /// The band index at t.
    fn band(&self, t: f64) -> usize {
        self.starts.iter().filter(|&&s| t >= s).count()
    }

    fn weight(&self, t: f64) -> f64 {
        self.weights[self.band(t)]
    }

    /// 1, 2 or 4: weights above 1 are stored divided by the next of these in 8 bits.
    fn scale(&self) -> f64 {
        let top = self.weights.iter().cloned().fold(0.0, f64::max);
        [1.0, 2.0, 4.0].into_iter().find(|&s| top <= s).unwrap_or(4.0)
    }

    /// Colour tolerance per channel in bytes: the driver's rounding (1, as tests/lights.rs),
    /// plus the weight texture's: a weight is stored as a byte of weight / scale, off by at
    /// most half a byte times the scale, and |d_m d_i| <= 1 scales that into the colour.
    fn tol(&self) -> f64 {
        1.0 + 0.5 * self.scale()
    }
}

#[derive(Clone, Copy, Debug)]
struct Light {
    dir: V3,
    ambient: V3,
    diffuse: V3,
}

/// The scene's specular colours (scene.c's SCENE_SPEC) and the highlight's settings.
#[derive(Clone, Debug)]
struct Spec {
    /// Each light's specular colour.
    light: Vec<V3>,
    material: V3,
    shininess: f64,
    local_viewer: bool,
    /// Where the highlight starts in (N.H)^shininess.
    threshold: f64,
}

/// The scene's lights and material (scene.c's comment on `lights`).
#[derive(Clone)]
struct Setup {
    scene_ambient: V3,
    lights: Vec<Light>,
    m_ambient: V3,
    m_diffuse: V3,
    /// The back material (ambient, diffuse) of SCENE_TWO_SIDED.
    back: (V3, V3),
    spec: Option<Spec>,
    /// The tone map of the settings (`shadow=`, `style=gooch`), as the README documents it.
    tone: Option<ToneModel>,
    /// `rim=W` and `rim-color` (None: the lit colour brightened halfway to white): where
    /// N.V < W, with V = (0, 0, 1) under the scene's glOrtho, the rim colour.
    rim: Option<(f64, Option<V3>)>,
    /// SCENE_SPEC_SWITCH: the specular colour and shininess below the equator (y < 0).
    lower: Option<Spec>,
}

/// The README's tone maps of the band colours, in f64: with C_s the colour where every weight
/// is 0 and C_i where every weight is 1 (both clamped, no specular), a colour C becomes
/// C_s' + W (C_i' - C_s'), W = (C - C_s) / (C_i - C_s) per channel (0 where C_i = C_s), with
/// - gooch (Gooch et al. 1998, b = y = 0.4, alpha = 0.2, beta = 0.6, D = C_i - C_s):
///   C_s' = (0, 0, b) + alpha D, C_i' = (y, y, 0) + beta D, each clamped;
/// - then darker:F: where every channel of C_i is 1 and C_s is not black, C_i' = C_s / max(C_s);
///   then C_s' = max(C_s, F C_i').
#[derive(Clone, Copy, Debug, Default)]
struct ToneModel {
    darker: Option<f64>,
    gooch: bool,
}

impl ToneModel {
    fn pair(&self, cs: V3, ci: V3) -> (V3, V3) {
        let (mut cs, mut ci) = (cs, ci);
        if self.gooch {
            let d = [0, 1, 2].map(|k| ci[k] - cs[k]);
            let cool = [0.0, 0.0, 0.4];
            let warm = [0.4, 0.4, 0.0];
            cs = [0, 1, 2].map(|k| (cool[k] + 0.2 * d[k]).clamp(0.0, 1.0));
            ci = [0, 1, 2].map(|k| (warm[k] + 0.6 * d[k]).clamp(0.0, 1.0));
        }
        if let Some(f) = self.darker {
            let m = cs[0].max(cs[1]).max(cs[2]);
            if ci.iter().all(|&c| c >= 1.0) && m > 0.0 {
                ci = cs.map(|c| c / m);
            }
            cs = [0, 1, 2].map(|k| cs[k].max(f * ci[k]));
        }
        (cs, ci)
    }
}

fn setup(which: &str) -> Setup {
    let lights = match which {
        "dir" => vec![Light { dir: [1.0, 0.5, 0.5], ambient: [0.1; 3], diffuse: [0.5, 0.4, 0.3] }],
        "dirleft" => vec![Light { dir: [-1.0, 0.5, 0.5], ambient: [0.1; 3], diffuse: [0.5, 0.4, 0.3] }],
        "rgb" => vec![
            Light { dir: [1.0, 0.0, 1.0], ambient: [0.1, 0.0, 0.0], diffuse: [0.7, 0.0, 0.0] },
            Light { dir: [0.0, 1.0, 1.0], ambient: [0.0, 0.0, 0.1], diffuse: [0.0, 0.0, 0.7] },
        ],
        _ => unreachable!(),
    };
    Setup {
        scene_ambient: [0.1; 3],
        lights,
        m_ambient: [0.5; 3],
        m_diffuse: [1.0; 3],
        back: ([0.3; 3], [0.5, 1.0, 0.5]),
        spec: None,
        tone: None,
        rim: None,
        lower: None,
    }
}

/// The setup of scene.c's SCENE_TONE: `black` (every ambient 0) or `white` (light 0's
/// diffuse 3, the material's ambient (0.5, 0.25, 0.25)).
fn with_tone(mut s: Setup, scene: &str, tone: ToneModel) -> Setup {
    match scene {
        "black" => {
            s.scene_ambient = [0.0; 3];
            for l in &mut s.lights {
                l.ambient = [0.0; 3];
            }
        }
        "white" => {
            s.lights[0].diffuse = [3.0; 3];
            s.m_ambient = [0.5, 0.25, 0.25];
        }
        _ => unreachable!(),
    }
    s.tone = Some(tone);
    s
}

/// The setup with scene.c's SCENE_SPEC colours.
fn with_spec(mut s: Setup, shininess: f64, local_viewer: bool, threshold: f64) -> Setup {
    let light = [[0.5; 3], [0.3; 3]][..s.lights.len()].to_vec();
    s.spec = Some(Spec { light, material: [0.8, 0.6, 0.4], shininess, local_viewer, threshold });
    s
}

impl Setup {
    /// The setup below the equator (SCENE_SPEC_SWITCH), if it differs.
    fn lower_setup(&self) -> Option<Setup> {
        self.lower.clone().map(|sp| Setup { spec: Some(sp), lower: None, ..self.clone() })
    }

    /// t_i = L_i.n of every light at point p (directional: independent of the point).
    fn terms(&self, _p: V3, n: V3) -> Vec<f64> {
        self.lights.iter().map(|l| dot(norm(l.dir), n)).collect()
    }

    /// GL's specular term of every light at point p with normal n: (max(n.h, 0))^shininess
    /// with h = normalize(L + V), V = (0, 0, 1) or, local viewer, from p to the eye at the
    /// origin; where n.L <= 0, -1 (GL adds no specular there). Empty without specular.
    fn spec_terms(&self, p: V3, n: V3) -> Vec<f64> {
        let Some(sp) = &self.spec else { return Vec::new() };
        let v = if sp.local_viewer { norm([-p[0], -p[1], -p[2]]) } else { [0.0, 0.0, 1.0] };
        self.lights
            .iter()
            .map(|l| {
                let ld = norm(l.dir);
                if dot(ld, n) <= 0.0 {
                    return -1.0;
                }
                let h = norm([ld[0] + v[0], ld[1] + v[1], ld[2] + v[2]]);
                dot(n, h).max(0.0).powf(sp.shininess)
            })
            .collect()
    }

    /// The colour for band weights `w` and specular terms `s` (one per light each).
    fn colour(&self, w: &[f64], s: &[f64]) -> V3 {
        self.colour_of(w, s, 0)
    }

    /// [`Setup::colour`] of the material of `group` (1: the back material), under the tone map.
    fn colour_of(&self, w: &[f64], s: &[f64], group: usize) -> V3 {
        let Some(tone) = self.tone else { return self.colour_untoned(w, s, group) };
        let n = self.lights.len();
        let c = self.colour_untoned(w, &[], group);
        let cs = self.colour_untoned(&vec![0.0; n], &[], group);
        let ci = self.colour_untoned(&vec![1.0; n], &[], group);
        let (s2, i2) = tone.pair(cs, ci);
        let spec = self.colour_untoned(&vec![0.0; n], s, group);
        [0, 1, 2].map(|k| {
            let d = ci[k] - cs[k];
            let wk = if d > 0.0 { (c[k] - cs[k]) / d } else { 0.0 };
            // The specular highlight adds after the map (its part of the colour alone).
            (s2[k] + wk * (i2[k] - s2[k]) + (spec[k] - cs[k])).clamp(0.0, 1.0)
        })
    }

    /// The colour without the tone map.
    fn colour_untoned(&self, w: &[f64], s: &[f64], group: usize) -> V3 {
        self.colour_tinted(w, &vec![[1.0; 3]; w.len()], s, group)
    }

    /// The colour for band weights `w` with each light's band tint `tint`, no tone map.
    fn colour_tinted(&self, w: &[f64], tint: &[V3], s: &[f64], group: usize) -> V3 {
        let (ma, md) = if group == 1 { self.back } else { (self.m_ambient, self.m_diffuse) };
        [0, 1, 2].map(|c| {
            let mut amb = self.scene_ambient[c];
            let mut dif = 0.0;
            let mut spec = 0.0;
            for (k, l) in self.lights.iter().enumerate() {
                amb += l.ambient[c];
                dif += w[k] * tint[k][c] * l.diffuse[c];
                if let Some(sp) = &self.spec {
                    if s[k] >= sp.threshold {
                        spec += sp.light[k][c] * sp.material[c];
                    }
                }
            }
            (ma[c] * amb + md[c] * dif + spec).clamp(0.0, 1.0)
        })
    }
}

fn widen(r: &mut (f64, f64), x: f64) {
    r.0 = r.0.min(x);
    r.1 = r.1.max(x);
}

/// Per pixel and light, the range of t a correct implementation may use there (front-most
/// triangles of the scene's tessellation, each quad with both diagonals), then the range of
/// each light's specular term likewise.
fn allowances(s: &Setup, mesh: &[Tri]) -> Vec<Option<Vec<(f64, f64)>>> {
    let to_px = |p: V3| ((p[0] + 1.2) / 2.4 * N as f64, (p[1] + 1.2) / 2.4 * N as f64);
    let nl = s.lights.len() * if s.spec.is_some() { 2 } else { 1 } + usize::from(s.rim.is_some());
    let (upper, lower) = (s, s.lower_setup());
    let all = |s: &Setup, p: V3, n: V3| {
        let mut v = s.terms(p, n);
        v.extend(s.spec_terms(p, n));
        if s.rim.is_some() {
            v.push(n[2] / dot(n, n).sqrt());
        }
        v
    };
    let mut zbuf = vec![f64::NEG_INFINITY; N * N];
    let mut out: Vec<Option<Vec<(f64, f64)>>> = vec![None; N * N];
    for pass in 0..2 {
        for tri in mesh {
            // SCENE_SPEC_SWITCH: the triangles below the equator have the lower material.
            let s = match &lower {
                Some(l) if tri.p.iter().map(|p| p[1]).sum::<f64>() < 0.0 => l,
                _ => upper,
            };
            let all = |p: V3, n: V3| all(s, p, n);
            let q = tri.p.map(to_px);
            let area = (q[1].0 - q[0].0) * (q[2].1 - q[0].1) - (q[2].0 - q[0].0) * (q[1].1 - q[0].1);
            if area.abs() <= 1e-12 {
                continue;
            }
            // Back-facing (screen clockwise): lit with -n, as two-sided lighting does (a
            // one-sided sphere's back faces are hidden behind its front anyway).
            let flip = if area < 0.0 { -1.0 } else { 1.0 };
            let nrm = tri.n.map(|n| n.map(|c| c * flip));
            let tv: Vec<Vec<f64>> = (0..3).map(|k| all(tri.p[k], nrm[k])).collect();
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
                    let (pp, pu) = (all(ip, norm(inn)), all(ip, inn));
                    let a = out[idx].get_or_insert_with(|| vec![(f64::INFINITY, f64::NEG_INFINITY); nl]);
                    for j in 0..nl {
                        let ti: f64 = (0..3).map(|k| l[k] * tv[k][j]).sum();
                        for t in [ti, pp[j], pu[j]] {
                            widen(&mut a[j], t);
                        }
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
    /// Considered pixels per band of light 0.
    bands: Vec<usize>,
    /// Considered pixels in light 0's specular highlight.
    highlight: usize,
    /// Of those, the pixels that match.
    highlight_matched: usize,
    /// Considered pixels in the rim.
    rim: usize,
    first: Vec<String>,
}

/// The forms of the `lights` scene a check knows.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Form {
    /// The unit sphere.
    Plain,
    /// SCENE_TEX: the sphere under the 8x8 checker, GL_MODULATE.
    Textured,
    /// SCENE_TWO_SIDED: the bowl (the far hemisphere, its inside facing the viewer, back
    /// material, -n) and the near hemisphere's left quarter.
    TwoSided,
}

fn check(img: &Image, s: &Setup, ramp: &RampModel) -> Tally {
    check_form(img, s, ramp, Form::Plain)
}

fn check_form(img: &Image, s: &Setup, ramp: &RampModel, form: Form) -> Tally {
    let mesh = if form == Form::TwoSided {
        let mut m = sphere_mesh(LAT, LON, LON / 2, LON, &|p| p, &|p| p);
        m.extend(sphere_mesh(LAT, LON, LON / 4, LON / 2, &|p| p, &|p| p));
        m
    } else {
        unit_sphere_mesh()
    };
    let allow = allowances(s, &mesh);
    let px_size = 2.4 / N as f64;
    let (upper, lower) = (s, s.lower_setup());
    let tol = ramp.tol();
    let mut r = Tally { bands: vec![0; ramp.weights.len()], ..Default::default() };
    for y in 0..N {
        for x in 0..N {
            let (u, v) = pixel_uv(x, y, N, N);
            let smp = if form == Form::TwoSided { two_sided_sample(u, v) } else { sphere_sample_unit(u, v) };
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
            // SCENE_SPEC_SWITCH: the lower hemisphere's material below the equator, the line
            // v = 0 on screen (its ring has y = 0), pixels within 1.5 of it left out.
            let s = match &lower {
                Some(_) if v.abs() < 1.5 * px_size => continue,
                Some(l) if surf.p[1] < 0.0 => l,
                _ => upper,
            };
            let texel = match (form == Form::Textured).then(|| checker_texel(u, v)) {
                None => [255u8; 4],
                Some(Some(t)) => t,
                Some(None) => {
                    r.margin += 1; // near a texel edge
                    continue;
                }
            };
            let exact = s.terms(surf.p, surf.n);
            let spec = s.spec_terms(surf.p, surf.n);
            let near = exact.iter().zip(a).any(|(&t, &(lo, hi))| {
                let (lo, hi) = (lo.min(t) - EPS, hi.max(t) + EPS);
                ramp.starts.iter().any(|&b| b >= lo && b <= hi)
            });
            // The highlight's edge: no texture, so the slack is tests/lights.rs's alone.
            let near_spec = spec.iter().zip(&a[exact.len()..]).any(|(&x, &(lo, hi))| {
                let th = s.spec.as_ref().expect("specular terms come with it").threshold;
                th >= lo.min(x) - 0.005 && th <= hi.max(x) + 0.005
            });
            // The rim's edge: N.V against its width, the same slack.
            let nv = surf.n[2];
            let near_rim = s.rim.is_some_and(|(width, _)| {
                let (lo, hi) = a[exact.len() + spec.len()];
                width >= lo.min(nv) - 0.005 && width <= hi.max(nv) + 0.005
            });
            if near || near_spec || near_rim {
                r.margin += 1;
                continue;
            }
            let w: Vec<f64> = exact.iter().map(|&t| ramp.weight(t)).collect();
            let mut want = match ramp.tints {
                Some(_) => {
                    let tints: Vec<V3> = exact.iter().map(|&t| ramp.tint(t)).collect();
                    s.colour_tinted(&w, &tints, &spec, surf.group)
                }
                None => s.colour_of(&w, &spec, surf.group),
            };
            if let Some((_, colour)) = s.rim.filter(|&(width, _)| nv < width) {
                let lit = s.colour_of(&vec![1.0; exact.len()], &[], surf.group);
                want = colour.unwrap_or([0, 1, 2].map(|k| (lit[k] + 1.0) / 2.0));
                r.rim += 1;
            }
            let want = [0, 1, 2].map(|k| want[k] * texel[k] as f64 / 255.0);
            let in_highlight = s.spec.as_ref().is_some_and(|sp| spec.first().is_some_and(|&x| x >= sp.threshold));
            r.highlight += usize::from(in_highlight);
            r.considered += 1;
            r.bands[ramp.band(exact[0])] += 1;
            let ok = (0..3).all(|c| (got[c] as f64 - want[c] * 255.0).abs() <= tol + 0.5) && got[3] == 255;
            r.highlight_matched += usize::from(ok && in_highlight);
            if ok {
                r.matched += 1;
            } else if r.first.len() < 8 {
                r.first.push(format!(
                    "({x},{y}) n={:.3?} t={exact:.4?} w={w:?} got {got:?} expected {:?}",
                    surf.n,
                    want.map(|c| c * 255.0)
                ));
            }
        }
    }
    r
}

/// 99.5% of the considered pixels match, the background is untouched, and every band of
/// light 0's ramp covers at least 100 considered pixels (the disc has about 40,000).
fn assert_passes(name: &str, img: &Image, r: &Tally) {
    eprintln!(
        "[{name}] considered {} matched {} margin {} background bad {} bands {:?} highlight {}",
        r.considered, r.matched, r.margin, r.background_bad, r.bands, r.highlight
    );
    for m in &r.first {
        eprintln!("[{name}]   {m}");
    }
    let keep = || {
        let p = artifact_dir().join(format!("tones_{name}.png"));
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
    assert!(r.bands.iter().all(|&b| b >= 100), "[{name}] a band is missing: {:?} (image {})", r.bands, keep());
    // The highlight is a small part of the disc: it must match on its own too.
    assert!(
        r.highlight_matched as f64 >= 0.995 * r.highlight as f64,
        "[{name}] {} of {} highlight pixels match (image {})",
        r.highlight_matched,
        r.highlight,
        keep()
    );
}

const MODES: [(&str, &str); 4] =
    [("auto", ""), ("split", "mode=split"), ("vertex", "mode=vertex"), ("pixel", "mode=pixel")];
const DRAWS: [&str; 3] = ["immediate", "list", "arrays"];

/// Renders the `lights` scene with `which` lights under `style` in every mode and kind of draw
/// and checks each image against the model.
fn check_everywhere(which: &str, style: &str, ramp: &RampModel) {
    check_scene(&setup(which), which, style, ramp, &[]);
}

/// [`check_everywhere`] with a setup and scene variables of its own.
fn check_scene(s: &Setup, which: &str, style: &str, ramp: &RampModel, env: &[(&str, &str)]) -> Vec<Tally> {
    let mut tallies = Vec::new();
    for (mode, config) in MODES {
        for draw in DRAWS {
            let cfg = if config.is_empty() { style.to_string() } else { format!("{style},{config}") };
            let mut vars = vec![("SCENE_LIGHTS", which), ("SCENE_DRAW", draw)];
            vars.extend_from_slice(env);
            let img = render("lights", N, N, Some(&cfg), &vars).image;
            let extra: String = env.iter().map(|(k, v)| format!("_{}{v}", k.trim_start_matches("SCENE_"))).collect();
            let name = format!("{which}_{}{extra}_{mode}_{draw}", style.replace([',', '=', ':'], "_"));
            let r = check(&img, s, ramp);
            assert_passes(&name, &img, &r);
            tallies.push(r);
        }
    }
    tallies
}

/// The seed's four-texel map with three texels of shadow: lit only where L.n >= 0.75.
#[test]
fn dark_comic_is_lit_only_from_three_quarters() {
    check_everywhere("dir", "style=dark-comic", &RampModel::new(&[0.75], &[0.0, 1.0]));
}

/// Both ends lit, shadow in the middle: lit where |L.n| >= the threshold.
#[test]
fn double_source_lights_both_ends() {
    check_everywhere("dir", "style=double-source", &RampModel::new(&[-0.5, 0.5], &[1.0, 0.0, 1.0]));
    check_everywhere("dir", "style=double-source,threshold=0.3", &RampModel::new(&[-0.3, 0.3], &[1.0, 0.0, 1.0]));
}

/// N equal bands between C_s and C_i, at the seed's N-texel map (band k from k / N) or at
/// the thresholds given.
#[test]
fn n_equal_bands_at_their_thresholds() {
    let third = 1.0 / 3.0;
    check_everywhere("dir", "bands=4", &RampModel::new(&[0.25, 0.5, 0.75], &[0.0, third, 2.0 * third, 1.0]));
    check_everywhere("dir", "style=three-tone,thresholds=0.2:0.6", &RampModel::new(&[0.2, 0.6], &[0.0, 0.5, 1.0]));
}

/// A diffuse highlight band, C_s + K (C_i - C_s), from its threshold up.
#[test]
fn diffuse_highlight_band() {
    check_everywhere("dir", "highlight=1.3,highlight-threshold=0.9", &RampModel::new(&[0.5, 0.9], &[0.0, 1.0, 1.3]));
    check_everywhere(
        "dir",
        "bands=3,thresholds=-0.2:0.4,highlight=2.5,highlight-threshold=0.85",
        &RampModel::new(&[-0.2, 0.4, 0.85], &[0.0, 0.5, 1.0, 2.5]),
    );
}

/// Several lights, each its own band, under ramps of more bands, a non-monotonic one and a
/// highlight.
#[test]
fn each_light_takes_the_ramp() {
    check_everywhere("rgb", "style=double-source", &RampModel::new(&[-0.5, 0.5], &[1.0, 0.0, 1.0]));
    check_everywhere(
        "rgb",
        "bands=3,highlight=1.4,highlight-threshold=0.9",
        &RampModel::new(&[1.0 / 3.0, 2.0 / 3.0, 0.9], &[0.0, 0.5, 1.0, 1.4]),
    );
}

/// View-dependent specular highlights: the specular colour (light times material) where GL's
/// specular term (N.H)^shininess reaches the threshold and N.L > 0, hard-edged, in every mode
/// and draw; the disc follows the shininess and the threshold.
#[test]
fn specular_highlight_is_the_disc_where_the_specular_term_passes_the_threshold() {
    let two = RampModel::new(&[0.5], &[0.0, 1.0]);
    let spec = [("SCENE_SPEC", "1")];
    for (shininess, threshold, cfg) in [(20.0, 0.5, "specular=on"), (20.0, 0.8, "specular=on,specular-threshold=0.8")] {
        let s = with_spec(setup("dir"), shininess, false, threshold);
        for r in check_scene(&s, "dir", cfg, &two, &spec) {
            assert!(r.highlight >= 100, "the highlight shows: {}", r.highlight);
        }
    }
    let s = with_spec(setup("dir"), 5.0, false, 0.5);
    for r in check_scene(&s, "dir", "specular=on", &two, &[("SCENE_SPEC", "1"), ("SCENE_SHININESS", "5")]) {
        assert!(r.highlight >= 100, "the highlight shows: {}", r.highlight);
    }
    // Two lights, each its own highlight, over a ramp of more bands.
    let s = with_spec(setup("rgb"), 20.0, false, 0.5);
    check_scene(&s, "rgb", "specular=on,bands=3", &RampModel::new(&[1.0 / 3.0, 2.0 / 3.0], &[0.0, 0.5, 1.0]), &spec);
}

/// A specular colour and shininess change inside a primitive (scene.c's SCENE_SPEC_SWITCH:
/// one GL_QUADS primitive, the lower hemisphere's quads after a glMaterial of specular
/// (0.2, 0.6, 0.9) and shininess 5, the upper's (0.8, 0.6, 0.4) and 20): the split path
/// follows it from the next quad, with GLSL and without (GL 1.5), so the disc through the
/// equator has the upper material's radius and colour above and the lower's below; a
/// shininess change alone is followed by the CPU ramp too.
#[test]
fn a_specular_change_inside_a_primitive_is_followed_on_the_split_path_and_cpu_ramp() {
    let two = RampModel::new(&[0.5], &[0.0, 1.0]);
    let mut s = with_spec(setup("dir"), 20.0, false, 0.5);
    let upper = s.spec.clone().expect("with_spec");
    s.lower = Some(Spec { material: [0.2, 0.6, 0.9], shininess: 5.0, ..upper.clone() });
    // The shininess alone also on the CPU ramp (mode=vertex), its coordinate per vertex.
    let mut shiny = s.clone();
    shiny.lower = Some(Spec { shininess: 5.0, ..upper });
    let cases = [
        ("1", &s, "auto"),
        ("1", &s, "split"),
        ("shininess", &shiny, "auto"),
        ("shininess", &shiny, "split"),
        ("shininess", &shiny, "vertex"),
    ];
    for (switch, s, mode) in cases {
        for gl15 in [false, true] {
            let mut vars = vec![("SCENE_LIGHTS", "dir"), ("SCENE_DRAW", "immediate"), ("SCENE_SPEC", "1")];
            vars.push(("SCENE_SPEC_SWITCH", switch));
            if gl15 {
                vars.push(("MESA_GL_VERSION_OVERRIDE", "1.5"));
            }
            let img = render("lights", N, N, Some(&format!("specular=on,mode={mode}")), &vars).image;
            let name = format!("spec_switch_{switch}_{mode}{}", if gl15 { "_gl15" } else { "" });
            let r = check(&img, s, &two);
            assert_passes(&name, &img, &r);
            assert!(r.highlight >= 100, "[{name}] the highlight shows: {}", r.highlight);
        }
    }
}

/// The split path cuts the highlight itself (one more level set, of the interpolated
/// specular term) and the CPU ramp draws it as the seed does, a second ramp by multitexturing
/// (GL's specular term per vertex, the texel edge at the threshold), so neither needs GLSL: on
/// a GL 1.5 driver (MESA_GL_VERSION_OVERRIDE, no toon program) immediate mode under auto,
/// split and vertex draws the same disc, for one light and, split, for two (each its own
/// highlight), at a local viewer too (none shows: see below).
#[test]
fn specular_highlight_is_drawn_by_the_split_and_cpu_paths_without_glsl() {
    let two = RampModel::new(&[0.5], &[0.0, 1.0]);
    let old_gl = ("MESA_GL_VERSION_OVERRIDE", "1.5");
    type Case = (&'static str, Setup, &'static str, RampModel, Vec<(&'static str, &'static str)>);
    let cases: [Case; 4] = [
        ("dir", with_spec(setup("dir"), 20.0, false, 0.5), "specular=on", two.clone(), vec![]),
        (
            "dir",
            with_spec(setup("dir"), 5.0, false, 0.8),
            "specular=on,specular-threshold=0.8",
            two.clone(),
            vec![("SCENE_SHININESS", "5")],
        ),
        (
            "rgb",
            with_spec(setup("rgb"), 20.0, false, 0.5),
            "specular=on,bands=3",
            RampModel::new(&[1.0 / 3.0, 2.0 / 3.0], &[0.0, 0.5, 1.0]),
            vec![],
        ),
        ("dir", with_spec(setup("dir"), 20.0, true, 0.5), "specular=on", two, vec![("SCENE_LOCAL_VIEWER", "1")]),
    ];
    for (which, s, style, ramp, env) in cases {
        let local = env.iter().any(|(k, _)| *k == "SCENE_LOCAL_VIEWER");
        for (mode, config) in [("auto", ""), ("split", ",mode=split"), ("vertex", ",mode=vertex")] {
            if mode == "vertex" && which == "rgb" {
                continue; // the CPU ramp has one coordinate per ramp: one light's
            }
            let mut vars = vec![("SCENE_LIGHTS", which), ("SCENE_DRAW", "immediate"), ("SCENE_SPEC", "1"), old_gl];
            vars.extend_from_slice(&env);
            let img = render("lights", N, N, Some(&format!("{style}{config}")), &vars).image;
            let name = format!(
                "{which}_{}_gl15_{mode}{}",
                style.replace([',', '=', ':'], "_"),
                if local { "_local" } else { "" }
            );
            let r = check(&img, &s, &ramp);
            assert_passes(&name, &img, &r);
            if !local {
                assert!(r.highlight >= 100, "[{name}] the highlight shows: {}", r.highlight);
            }
        }
    }
}

/// The faces of the `lights` scene's sphere as GL flat-shades them: each face's vertices and
/// its provoking vertex (the last of each triangle; a quad strip's quad, its fourth vertex,
/// spec 2.14.7). Immediate mode and lists draw quad strips between the rings and triangles at
/// the poles (scene.c's sphere_part); arrays split each quad into (b0, a0, a1) and
/// (b0, a1, b1) (sphere_arrays). On the unit sphere a vertex's normal is its position.
fn flat_faces(arrays: bool) -> Vec<(Vec<V3>, V3)> {
    let r = |i: usize, j: usize| ring_point(i, j, LAT, LON);
    let mut faces = Vec::new();
    for i in 0..LAT {
        for j in 0..LON {
            let (a0, a1, b0, b1) = (r(i, j), r(i, j + 1), r(i + 1, j), r(i + 1, j + 1));
            if i == 0 {
                faces.push((vec![b0, a0, b1], b1));
            } else if i == LAT - 1 {
                faces.push((vec![b0, a0, a1], a1));
            } else if arrays {
                faces.push((vec![b0, a0, a1], a1));
                faces.push((vec![b0, a1, b1], b1));
            } else {
                faces.push((vec![b0, a0, a1, b1], a1));
            }
        }
    }
    faces
}

/// Checks a flat-shaded image of the sphere: every pixel centre at least 0.25 pixels inside a
/// front-facing face (so neither a rasterisation rule nor the f32 positions can give it to a
/// neighbour) has the colour of
/// the face's provoking vertex: its band from t = L.n there and its highlight from GL's
/// specular term there (skipped where t lies within half a texel of a fine ramp, 2 / 1024, plus
/// 1e-4 of a band start, or the term within 1e-4 of the threshold: f32 against f64; the
/// program steps at the threshold exactly).
fn check_flat(img: &Image, s: &Setup, ramp: &RampModel, arrays: bool) -> Tally {
    let to_px = |p: V3| ((p[0] + 1.2) / 2.4 * N as f64, (p[1] + 1.2) / 2.4 * N as f64);
    let th = s.spec.as_ref().map_or(2.0, |sp| sp.threshold);
    let tol = ramp.tol();
    let mut r = Tally { bands: vec![0; ramp.weights.len()], ..Default::default() };
    for (poly, pv) in flat_faces(arrays) {
        let q: Vec<(f64, f64)> = poly.iter().map(|&p| to_px(p)).collect();
        let area: f64 = (0..q.len())
            .map(|k| {
                let (a, b) = (q[k], q[(k + 1) % q.len()]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum();
        if area <= 1.0 {
            continue; // back-facing or edge-on
        }
        let t = s.terms(pv, pv);
        let sp = s.spec_terms(pv, pv);
        if t.iter().any(|&x| ramp.starts.iter().any(|&b| (x - b).abs() < 2.0 / 1024.0 + 1e-4))
            || sp.iter().any(|&x| (x - th).abs() < 1e-4)
        {
            continue;
        }
        let w: Vec<f64> = t.iter().map(|&x| ramp.weight(x)).collect();
        let want = s.colour(&w, &sp);
        let lit = sp.first().is_some_and(|&x| x >= th);
        let xs = q.iter().map(|a| a.0);
        let ys = q.iter().map(|a| a.1);
        let x0 = xs.clone().fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
        let x1 = (xs.fold(f64::NEG_INFINITY, f64::max).ceil() as usize).min(N - 1);
        let y0 = ys.clone().fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
        let y1 = (ys.fold(f64::NEG_INFINITY, f64::max).ceil() as usize).min(N - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                // Signed distance to every edge (counter-clockwise: inside is on the left).
                let inside = (0..q.len()).all(|k| {
                    let (a, b) = (q[k], q[(k + 1) % q.len()]);
                    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
                    len == 0.0 || ((b.0 - a.0) * (py - a.1) - (px - a.0) * (b.1 - a.1)) / len >= 0.25
                });
                if !inside {
                    continue;
                }
                let got = img.px(x, y);
                r.considered += 1;
                r.bands[ramp.band(t[0])] += 1;
                r.highlight += usize::from(lit);
                let ok = (0..3).all(|c| (got[c] as f64 - want[c] * 255.0).abs() <= tol + 0.5) && got[3] == 255;
                r.highlight_matched += usize::from(ok && lit);
                if ok {
                    r.matched += 1;
                } else if r.first.len() < 8 {
                    r.first.push(format!(
                        "({x},{y}) provoking {pv:.3?} t={t:.4?} s={sp:.4?} got {got:?} expected {:?}",
                        want.map(|c| c * 255.0)
                    ));
                }
            }
        }
    }
    r
}

/// Flat-shaded draws (glShadeModel(GL_FLAT)) decide the highlight once per face, at the
/// provoking vertex, as GL lights a flat face: every face whose provoking vertex's specular
/// term reaches the threshold is all highlight, band and highlight from that vertex; in every
/// mode and draw, one light and two (each its own highlight, the per-light flat variant).
#[test]
fn flat_faces_take_one_highlight_decision_each() {
    let cases = [
        ("dir", with_spec(setup("dir"), 20.0, false, 0.5), "specular=on", RampModel::new(&[0.5], &[0.0, 1.0])),
        (
            "rgb",
            with_spec(setup("rgb"), 20.0, false, 0.5),
            "specular=on,bands=3",
            RampModel::new(&[1.0 / 3.0, 2.0 / 3.0], &[0.0, 0.5, 1.0]),
        ),
    ];
    for (which, s, style, ramp) in cases {
        for (mode, config) in MODES {
            for draw in DRAWS {
                let cfg = if config.is_empty() { style.to_string() } else { format!("{style},{config}") };
                let vars = [("SCENE_LIGHTS", which), ("SCENE_DRAW", draw), ("SCENE_SPEC", "1"), ("SCENE_FLAT", "1")];
                let img = render("lights", N, N, Some(&cfg), &vars).image;
                let name = format!("{which}_flat_{}_{mode}_{draw}", style.replace([',', '=', ':'], "_"));
                let r = check_flat(&img, &s, &ramp, draw == "arrays");
                assert_passes(&name, &img, &r);
                assert!(r.highlight >= 100, "[{name}] the highlight shows: {}", r.highlight);
            }
        }
    }
}

/// Two-sided lighting: the inside of the bowl (back faces, -n, the back material's
/// shininess and specular) gets its own highlight, in every mode, immediate and list, and on
/// a GL 1.5 driver (split and CPU ramp, each face with its own term). The light comes from
/// the left, so that the highlight falls where the bowl shows.
#[test]
fn specular_highlight_on_back_faces() {
    let s = with_spec(setup("dirleft"), 20.0, false, 0.5);
    let ramp = RampModel::new(&[0.5], &[0.0, 1.0]);
    let mut runs: Vec<(&str, &str, &str)> = Vec::new();
    for (mode, config) in MODES {
        for draw in ["immediate", "list"] {
            runs.push((mode, config, draw));
        }
    }
    runs.extend([
        ("auto gl15", "", "immediate"),
        ("split gl15", "mode=split", "immediate"),
        ("vertex gl15", "mode=vertex", "immediate"),
    ]);
    for (mode, config, draw) in runs {
        let cfg = if config.is_empty() { "specular=on".to_string() } else { format!("specular=on,{config}") };
        let mut env =
            vec![("SCENE_LIGHTS", "dirleft"), ("SCENE_DRAW", draw), ("SCENE_SPEC", "1"), ("SCENE_TWO_SIDED", "1")];
        if mode.ends_with("gl15") {
            env.push(("MESA_GL_VERSION_OVERRIDE", "1.5"));
        }
        let img = render("lights", N, N, Some(&cfg), &env).image;
        let name = format!("spec_two_sided_{}_{draw}", mode.replace(' ', "_"));
        let r = check_form(&img, &s, &ramp, Form::TwoSided);
        assert_passes(&name, &img, &r);
        assert!(r.highlight >= 100, "[{name}] the highlight shows: {}", r.highlight);
    }
}

/// GL_LIGHT_MODEL_LOCAL_VIEWER: the eye direction from each point. The scene's eye (the
/// origin) is at the unit sphere's centre, so V = -n everywhere, N.H <= 0 and GL's term never
/// passes the threshold: no highlight, where the infinite viewer's disc would be.
#[test]
fn specular_highlight_follows_the_local_viewer() {
    let s = with_spec(setup("dir"), 20.0, true, 0.5);
    check_scene(
        &s,
        "dir",
        "specular=on",
        &RampModel::new(&[0.5], &[0.0, 1.0]),
        &[("SCENE_SPEC", "1"), ("SCENE_LOCAL_VIEWER", "1")],
    );
}

/// With specular off (the default) the specular colours change nothing: the seed's bands.
#[test]
fn specular_off_draws_no_highlight() {
    let mut s = with_spec(setup("dir"), 20.0, false, 2.0);
    s.spec.as_mut().expect("set").threshold = 2.0; // never reached
    check_scene(&s, "dir", "", &RampModel::new(&[0.5], &[0.0, 1.0]), &[("SCENE_SPEC", "1")]);
}

/// Smoothed borders (`border=W`): two-tone at 0.5 with each border a linear ramp of the weight
/// from 0 to 1 over W. Per vertex W is in L.n units: the weight at t is
/// clamp((t - 0.5) / W + 0.5, 0, 1), realised by the fine ramp texture (4 / 1024 in t per
/// texel) under linear filtering, so the t a pixel may use is its tessellation range widened
/// by one texel (linear interpolation between texel centres of a piecewise-linear ramp is
/// exact but within a texel of its kinks), and its colour lies between the colours at the
/// ends of that range (the weight is monotone in t). Per pixel W is in screen pixels: the
/// weight is clamp((t - 0.5) / (W fwidth(t)) + 0.5, 0, 1), with fwidth(t) = |dt/dx| + |dt/dy|
/// as the driver's 2x2 quads difference t (fine or coarse: any of the differences between
/// horizontal, and vertical, neighbours within the rows and columns next to the pixel), of
/// the covering triangle's own per-pixel t; the colour lies between the colours at the
/// corners of the (t, fwidth) box (monotone in each).
#[test]
fn smoothed_borders_ramp_over_their_width() {
    let s = setup("dir");
    let (cs, ci) = (s.colour(&[0.0], &[]), s.colour(&[1.0], &[]));
    let texel = 4.0 / 1024.0;
    for (mode, config, width) in
        [("auto", "border=0.2", 0.2), ("vertex", "border=0.1,mode=vertex", 0.1), ("pixel", "border=4,mode=pixel", 4.0)]
    {
        let per_pixel = mode == "pixel";
        let boxes = border_boxes(&s);
        for draw in DRAWS {
            let img = render("lights", N, N, Some(config), &[("SCENE_LIGHTS", "dir"), ("SCENE_DRAW", draw)]).image;
            let name = format!("border_{mode}_{draw}");
            let (mut considered, mut matched, mut inside) = (0usize, 0usize, 0usize);
            let mut first = Vec::new();
            let px_size = 2.4 / N as f64;
            for y in 0..N {
                for x in 0..N {
                    let (u, v) = pixel_uv(x, y, N, N);
                    let smp = sphere_sample_unit(u, v);
                    let got = img.px(x, y);
                    if smp.edge < 1.5 * px_size {
                        continue;
                    }
                    let Some(surf) = smp.surf else { continue };
                    let Some(bx) = &boxes[y * N + x] else { continue };
                    let t = s.terms(surf.p, surf.n)[0];
                    let (lo, hi) = (bx.t.0.min(t) - EPS, bx.t.1.max(t) + EPS);
                    let w = |t: f64, fw: f64| {
                        let scale = if per_pixel { (width * fw).max(1e-6) } else { width };
                        ((t - 0.5) / scale + 0.5).clamp(0.0, 1.0)
                    };
                    let (wl, wh) = if per_pixel {
                        let c = [w(lo, bx.fw.0), w(lo, bx.fw.1), w(hi, bx.fw.0), w(hi, bx.fw.1)];
                        (c.iter().cloned().fold(1.0, f64::min), c.iter().cloned().fold(0.0, f64::max))
                    } else {
                        (w(lo - texel, 0.0), w(hi + texel, 0.0))
                    };
                    considered += 1;
                    if wh > 0.0 && wl < 1.0 {
                        inside += 1;
                    }
                    // Tolerance: the driver's rounding (1) and the weight texture's byte (half
                    // a byte of weight times |C_i - C_s| <= 1).
                    let ok = (0..3).all(|k| {
                        let a = (cs[k] + (ci[k] - cs[k]) * wl) * 255.0;
                        let b = (cs[k] + (ci[k] - cs[k]) * wh) * 255.0;
                        let g = got[k] as f64;
                        g >= a.min(b) - 2.0 && g <= a.max(b) + 2.0
                    });
                    if ok {
                        matched += 1;
                    } else if first.len() < 8 {
                        first.push(format!("({x},{y}) t={t:.4} box={bx:?} w {wl:.3}..{wh:.3} got {got:?}"));
                    }
                }
            }
            eprintln!("[{name}] considered {considered} matched {matched} in the border {inside}");
            for f in &first {
                eprintln!("[{name}]   {f}");
            }
            let keep = || {
                let p = artifact_dir().join(format!("tones_{name}.png"));
                img.save_png(&p);
                p.display().to_string()
            };
            assert!(
                matched as f64 >= 0.995 * considered as f64,
                "[{name}] {matched} of {considered} (image {})",
                keep()
            );
            // The border is as wide as asked: per vertex W / |grad t| pixels; on this sphere
            // well over a thousand pixels for W = 0.1, and per pixel about 4 pixels along the
            // terminator's length of some 250 pixels.
            assert!(inside >= 500, "[{name}] only {inside} pixels in the border (image {})", keep());
        }
    }
}

/// The (t, fwidth) box of a pixel for [`smoothed_borders_ramp_over_their_width`].
#[derive(Clone, Debug)]
struct BorderBox {
    t: (f64, f64),
    fw: (f64, f64),
}

/// Per pixel: the range of light 0's t over the covering front-most triangles (vertex values
/// interpolated, per-pixel values from the interpolated normal, renormalised or not), and the
/// range of fwidth of the per-pixel t of those triangles (their own plane, as the helper
/// pixels of a 2x2 quad evaluate it).
fn border_boxes(s: &Setup) -> Vec<Option<BorderBox>> {
    let to_px = |p: V3| ((p[0] + 1.2) / 2.4 * N as f64, (p[1] + 1.2) / 2.4 * N as f64);
    let mesh = unit_sphere_mesh();
    let mut zbuf = vec![f64::NEG_INFINITY; N * N];
    let mut out: Vec<Option<BorderBox>> = vec![None; N * N];
    for pass in 0..2 {
        for tri in &mesh {
            let q = tri.p.map(to_px);
            let area = (q[1].0 - q[0].0) * (q[2].1 - q[0].1) - (q[2].0 - q[0].0) * (q[1].1 - q[0].1);
            if area <= 1e-12 {
                continue;
            }
            let bary = |px: f64, py: f64| {
                let e = |a: (f64, f64), b: (f64, f64)| (b.0 - a.0) * (py - a.1) - (px - a.0) * (b.1 - a.1);
                [e(q[1], q[2]) / area, e(q[2], q[0]) / area, e(q[0], q[1]) / area]
            };
            let t_at = |px: f64, py: f64| {
                let l = bary(px, py);
                let inn = [0, 1, 2].map(|c| (0..3).map(|k| l[k] * tri.n[k][c]).sum::<f64>());
                s.terms([0.0; 3], norm(inn))[0]
            };
            let xs = q.map(|a| a.0);
            let ys = q.map(|a| a.1);
            let x0 = xs.iter().cloned().fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
            let x1 = (xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max).ceil() as usize).min(N - 1);
            let y0 = ys.iter().cloned().fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
            let y1 = (ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max).ceil() as usize).min(N - 1);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                    let l = bary(px, py);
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
                    let tv: Vec<f64> = (0..3).map(|k| s.terms([0.0; 3], tri.n[k])[0]).collect();
                    let ti: f64 = (0..3).map(|k| l[k] * tv[k]).sum();
                    let inn = [0, 1, 2].map(|c| (0..3).map(|k| l[k] * tri.n[k][c]).sum::<f64>());
                    let ts = [ti, s.terms([0.0; 3], norm(inn))[0], s.terms([0.0; 3], inn)[0]];
                    // Differences within the 2x2 quads the pixel can belong to.
                    let mut dx = (f64::INFINITY, 0.0f64);
                    let mut dy = (f64::INFINITY, 0.0f64);
                    for a in [-1.0, 0.0] {
                        for b in [-1.0, 0.0, 1.0] {
                            let ddx = (t_at(px + a + 1.0, py + b) - t_at(px + a, py + b)).abs();
                            let ddy = (t_at(px + b, py + a + 1.0) - t_at(px + b, py + a)).abs();
                            dx = (dx.0.min(ddx), dx.1.max(ddx));
                            dy = (dy.0.min(ddy), dy.1.max(ddy));
                        }
                    }
                    let fw = (dx.0 + dy.0, dx.1 + dy.1);
                    let b = out[idx].get_or_insert(BorderBox { t: (f64::INFINITY, f64::NEG_INFINITY), fw });
                    for t in ts {
                        widen(&mut b.t, t);
                    }
                    b.fw = (b.fw.0.min(fw.0), b.fw.1.max(fw.1));
                }
            }
        }
    }
    out
}

/// Writes a PNG of one row of grey texels (any height: the first row counts).
fn grey_png(name: &str, row: &[u8], height: u32) -> std::path::PathBuf {
    let path = artifact_dir().join(format!("tones-{}-{name}.png", std::process::id()));
    let file = std::fs::File::create(&path).expect("create the PNG");
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), row.len() as u32, height);
    enc.set_color(png::ColorType::Grayscale);
    let mut w = enc.write_header().expect("PNG header");
    let data: Vec<u8> = (0..height).flat_map(|y| row.iter().map(move |&g| if y == 0 { g } else { 255 - g })).collect();
    w.write_image_data(&data).expect("PNG data");
    path
}

/// `ramp-image=`: the first row of a PNG is the ramp, texel k of N from L.n = k / N, each
/// texel's grey level the weight: three black texels and a white one are the seed's dark
/// comic map, a four-texel gradient four equal bands (the rows below are the inverse, and
/// ignored).
#[test]
fn a_ramp_image_is_the_seeds_texture_map() {
    let dark = grey_png("dark", &[0, 0, 0, 255], 3);
    check_everywhere("dir", &format!("ramp-image={}", dark.display()), &RampModel::new(&[0.75], &[0.0, 1.0]));
    let ramp = grey_png("gradient", &[0, 85, 170, 255], 1);
    let w = [0.0, 85.0 / 255.0, 170.0 / 255.0, 1.0];
    check_everywhere("dir", &format!("ramp-image={}", ramp.display()), &RampModel::new(&[0.25, 0.5, 0.75], &w));
}

/// A missing or malformed `ramp-image`: one line naming the file, and the default ramp.
#[test]
fn a_bad_ramp_image_is_one_line_and_the_default_ramp() {
    let junk = artifact_dir().join(format!("tones-{}-junk.png", std::process::id()));
    std::fs::write(&junk, b"not a png").expect("write");
    let wide = grey_png("wide", &[128; 300], 1);
    let s = setup("dir");
    for path in [std::path::PathBuf::from("/nonexistent/ramp.png"), junk, wide] {
        let cfg = format!("ramp-image={}", path.display());
        let r = render("lights", N, N, Some(&cfg), &[("SCENE_LIGHTS", "dir")]);
        let lines: Vec<&str> = r.stderr.lines().filter(|l| l.contains("ramp-image")).collect();
        assert_eq!(lines.len(), 1, "{}", r.stderr);
        assert!(lines[0].contains(&path.display().to_string()) && lines[0].contains("kept"), "{}", lines[0]);
        assert_passes(
            &format!("bad_image_{}", lines.len()),
            &r.image,
            &check(&r.image, &s, &RampModel::new(&[0.5], &[0.0, 1.0])),
        );
    }
}

/// Two-sided lighting (the back face takes -n, so -t, and the back material) and textures
/// (GL_MODULATE) under a non-monotonic ramp and a highlight band.
#[test]
fn ramps_two_sided_and_textured() {
    let s = setup("dir");
    for (style, ramp) in [
        ("style=double-source", RampModel::new(&[-0.5, 0.5], &[1.0, 0.0, 1.0])),
        // Low boundaries: the two-sided form shows little of the sphere facing the light.
        (
            "bands=3,thresholds=-0.6:0.1,highlight=1.3,highlight-threshold=0.4",
            RampModel::new(&[-0.6, 0.1, 0.4], &[0.0, 0.5, 1.0, 1.3]),
        ),
    ] {
        for (mode, config) in MODES {
            for (form, var) in [(Form::TwoSided, "SCENE_TWO_SIDED"), (Form::Textured, "SCENE_TEX")] {
                for draw in ["immediate", "list"] {
                    let cfg = if config.is_empty() { style.to_string() } else { format!("{style},{config}") };
                    let env = [("SCENE_LIGHTS", "dir"), ("SCENE_DRAW", draw), (var, "1")];
                    let img = render("lights", N, N, Some(&cfg), &env).image;
                    let name = format!("{}_{var}_{mode}_{draw}", style.replace([',', '=', ':'], "_"));
                    let r = check_form(&img, &s, &ramp, form);
                    assert_passes(&name, &img, &r);
                }
            }
        }
    }
}

/// `shadow=darker:F` where every ambient term is 0 (the seed's shadow is black): the shadow is
/// F times the lit colour, in every mode and draw; with two lights each channel keeps its
/// place between the no-light and all-lit colours.
#[test]
fn a_black_shadow_becomes_a_darker_lit_colour() {
    let tone = ToneModel { darker: Some(0.4), gooch: false };
    let two = RampModel::new(&[0.5], &[0.0, 1.0]);
    check_scene(&with_tone(setup("dir"), "black", tone), "dir", "shadow=darker:0.4", &two, &[("SCENE_TONE", "black")]);
    let tone = ToneModel { darker: Some(0.5), gooch: false };
    let three = RampModel::new(&[1.0 / 3.0, 2.0 / 3.0], &[0.0, 0.5, 1.0]);
    let s = with_tone(setup("rgb"), "black", tone);
    check_scene(&s, "rgb", "shadow=darker:0.5,bands=3", &three, &[("SCENE_TONE", "black")]);
}

/// `shadow=darker:F` where the lit colour saturates to white: the lit band takes the shadow's
/// hue at full brightness, and the shadow is at least F times that.
#[test]
fn a_white_lit_colour_takes_the_shadows_hue() {
    let tone = ToneModel { darker: Some(0.5), gooch: false };
    let s = with_tone(setup("dir"), "white", tone);
    check_scene(&s, "dir", "shadow=darker:0.5", &RampModel::new(&[0.5], &[0.0, 1.0]), &[("SCENE_TONE", "white")]);
}

/// `style=gooch`: from cool to warm by (1 + L.n) / 2 in equal bands (four by default, band k
/// from L.n = -1 + 2k / N), the colours of Gooch et al. 1998.
#[test]
fn gooch_goes_from_cool_to_warm_in_equal_bands() {
    let mut s = setup("dir");
    s.tone = Some(ToneModel { darker: None, gooch: true });
    let third = 1.0 / 3.0;
    check_scene(&s, "dir", "style=gooch", &RampModel::new(&[-0.5, 0.0, 0.5], &[0.0, third, 2.0 * third, 1.0]), &[]);
    check_scene(&s, "dir", "style=gooch,bands=3", &RampModel::new(&[-third, third], &[0.0, 0.5, 1.0]), &[]);
}

/// `rim=W`: where N.V < W (V = (0, 0, 1) under the scene's glOrtho) the rim colour, the lit
/// colour brightened halfway to white or `rim-color`, over the bands; in every mode and draw
/// (immediate mode takes the toon program), with one light and two.
#[test]
fn rim_light_is_the_band_where_n_dot_v_is_small() {
    let two = RampModel::new(&[0.5], &[0.0, 1.0]);
    let mut s = setup("dir");
    s.rim = Some((0.3, None));
    for r in check_scene(&s, "dir", "rim=0.3", &two, &[]) {
        assert!(r.rim >= 500, "the rim shows: {}", r.rim);
    }
    let mut s = setup("rgb");
    s.rim = Some((0.25, Some([1.0, 128.0 / 255.0, 0.0])));
    for r in check_scene(&s, "rgb", "rim=0.25,rim-color=ff8000", &two, &[]) {
        assert!(r.rim >= 500, "the rim shows: {}", r.rim);
    }
}

/// The rim light without GLSL (GL 1.5 through MESA_GL_VERSION_OVERRIDE): immediate mode under
/// auto, split and vertex takes the CPU ramp with a second unit, a cube map of N.V looked up
/// by the eye-space normal (GL_NORMAL_MAP coordinates) under GL_DECAL: the same band where
/// N.V < W, in the lit colour brightened halfway to white or `rim-color`.
#[test]
fn rim_light_without_glsl_is_drawn_by_the_cpu_ramp() {
    let two = RampModel::new(&[0.5], &[0.0, 1.0]);
    let old_gl = ("MESA_GL_VERSION_OVERRIDE", "1.5");
    for (w, colour, cfg) in
        [(0.3, None, "rim=0.3"), (0.25, Some([1.0, 128.0 / 255.0, 0.0]), "rim=0.25,rim-color=ff8000")]
    {
        let mut s = setup("dir");
        s.rim = Some((w, colour));
        for mode in ["auto", "split", "vertex"] {
            let vars = [("SCENE_LIGHTS", "dir"), ("SCENE_DRAW", "immediate"), old_gl];
            let img = render("lights", N, N, Some(&format!("{cfg},mode={mode}")), &vars).image;
            let name = format!("rim_gl15_{}_{mode}", cfg.replace([',', '=', ':'], "_"));
            let r = check(&img, &s, &two);
            assert_passes(&name, &img, &r);
            assert!(r.rim >= 500, "[{name}] the rim shows: {}", r.rim);
        }
    }
}

/// `tints=`: each band's weight scaled per channel by its tint, C_s + w_k tint_k (C_i - C_s),
/// in every mode and draw (immediate mode leaves the split path for the per-vertex ramp, whose
/// weight texture holds the tinted weight per channel); with two lights each light's band is
/// tinted.
#[test]
fn tinted_bands_scale_their_weight_per_channel() {
    let three = RampModel::new(&[1.0 / 3.0, 2.0 / 3.0], &[0.0, 0.5, 1.0]);
    let tints = [[255, 255, 255], [128, 255, 128], [255, 192, 128]];
    check_everywhere("dir", "bands=3,tints=ffffff:80ff80:ffc080", &three.tinted(&tints));
    let double = RampModel::new(&[-0.5, 0.5], &[1.0, 0.0, 1.0]);
    let tints = [[255, 128, 128], [255, 255, 255], [128, 128, 255]];
    check_everywhere("rgb", "style=double-source,tints=ff8080:ffffff:8080ff", &double.tinted(&tints));
}

/// Pencil-sketch hatching (`hatch=on`, after Lake et al. 2000), as the README documents it:
/// the band weight w picks k = floor(4 (1 - w) + 0.5) of four stroke directions, each a set
/// of parallel strokes 0.3 of a period wide, ink 0.3 times the lit colour over the lit colour
/// as paper. In window pixels (period 6, directions (1,1)/sqrt 2, (1,-1)/sqrt 2, (1,0),
/// (0,1)) every pixel centre's ink is predicted here exactly (pixels within 1e-3 of a stroke
/// edge or near a band boundary skipped); in object space (period 0.06 object units) only ink
/// or paper can be predicted, the strokes following the tessellated surface. Both: ink covers
/// more of each darker band (monotone in L.n), none of the lit band; unlit geometry is as
/// stock. With two lights the best-lit light's weight picks the strokes, over the colour with
/// every light's weight 1.
#[test]
fn hatching_puts_more_ink_in_darker_bands() {
    let third = 1.0 / 3.0;
    let ramp = RampModel::new(&[0.25, 0.5, 0.75], &[0.0, third, 2.0 * third, 1.0]);
    let strokes = |w: f64| ((1.0 - w) * 4.0 + 0.5).floor() as usize;
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let dirs = [[h, h], [h, -h], [1.0, 0.0], [0.0, 1.0]];
    for (which, space, cfg) in [
        ("dir", "screen", "hatch=on,bands=4"),
        ("dir", "object", "hatch=on,bands=4,hatch-space=object"),
        ("rgb", "screen", "hatch=on,bands=4"),
    ] {
        let s = setup(which);
        let allow = allowances(&s, &unit_sphere_mesh());
        let lit = s.colour(&vec![1.0; s.lights.len()], &[]);
        let ink_c = lit.map(|c| c * 0.3);
        for (mode, mc) in MODES {
            for draw in DRAWS {
                let config = if mc.is_empty() { cfg.to_string() } else { format!("{cfg},{mc}") };
                let img = render("lights", N, N, Some(&config), &[("SCENE_LIGHTS", which), ("SCENE_DRAW", draw)]).image;
                let name = format!("hatch_{which}_{space}_{mode}_{draw}");
                let (mut considered, mut matched) = (0usize, 0usize);
                let mut per_band = [(0usize, 0usize); 4]; // (ink, pixels)
                let mut first = Vec::new();
                for y in 0..N {
                    for x in 0..N {
                        let (u, v) = pixel_uv(x, y, N, N);
                        let smp = sphere_sample_unit(u, v);
                        let got = img.px(x, y);
                        if smp.edge < 1.5 * 2.4 / N as f64 {
                            continue;
                        }
                        let Some(surf) = smp.surf else {
                            assert_eq!(got, [0, 0, 0, 0], "[{name}] background at ({x},{y})");
                            continue;
                        };
                        let Some(a) = &allow[y * N + x] else { continue };
                        // The best-lit light's band (the weights grow with t).
                        let ts = s.terms(surf.p, surf.n);
                        let near = ts.iter().zip(a).any(|(&t, &(lo, hi))| {
                            let (lo, hi) = (lo.min(t) - EPS, hi.max(t) + EPS);
                            ramp.starts.iter().any(|&b| b >= lo && b <= hi)
                        });
                        if near {
                            continue;
                        }
                        let t = ts.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                        let band = ramp.band(t);
                        let k = strokes(ramp.weights[band]);
                        let near = |c: V3| (0..3).all(|i| (got[i] as f64 - c[i] * 255.0).abs() <= 1.5);
                        let is_ink = near(ink_c);
                        let is_paper = near(lit);
                        let want_ink = if space == "screen" {
                            let p = [(x as f64 + 0.5) / 6.0, (y as f64 + 0.5) / 6.0];
                            let f: Vec<f64> =
                                dirs[..k].iter().map(|d| (p[0] * d[0] + p[1] * d[1]).rem_euclid(1.0)).collect();
                            if f.iter().any(|&f| !(1e-3..=1.0 - 1e-3).contains(&f) || (f - 0.3).abs() < 1e-3) {
                                continue;
                            }
                            Some(f.iter().any(|&f| f < 0.3))
                        } else {
                            None
                        };
                        considered += 1;
                        let ok = match want_ink {
                            Some(true) => is_ink,
                            Some(false) => is_paper,
                            None => is_ink || is_paper,
                        };
                        if ok {
                            matched += 1;
                        } else if first.len() < 8 {
                            first.push(format!("({x},{y}) t={t:.3} band {band} want ink {want_ink:?} got {got:?}"));
                        }
                        per_band[band].0 += usize::from(is_ink);
                        per_band[band].1 += 1;
                    }
                }
                let cover: Vec<f64> = per_band.iter().map(|&(i, n)| i as f64 / n.max(1) as f64).collect();
                eprintln!("[{name}] considered {considered} matched {matched} ink cover per band {cover:.3?}");
                for f in &first {
                    eprintln!("[{name}]   {f}");
                }
                let keep = || {
                    let p = artifact_dir().join(format!("tones_{name}.png"));
                    img.save_png(&p);
                    p.display().to_string()
                };
                assert!(considered > 15_000, "[{name}] {considered} pixels considered");
                assert!(
                    matched as f64 >= 0.995 * considered as f64,
                    "[{name}] {matched} of {considered} (image {})",
                    keep()
                );
                assert!(per_band.iter().all(|b| b.1 >= 100), "[{name}] a band is missing: {per_band:?}");
                assert!(
                    cover.windows(2).all(|c| c[0] > c[1]),
                    "[{name}] ink not monotone: {cover:?} (image {})",
                    keep()
                );
                assert_eq!(per_band[3].0, 0, "[{name}] ink in the lit band");
            }
        }
    }
    // Unlit geometry: as stock.
    let stock = render("unlit", 64, 64, None, &[]).image;
    let hatched = render("unlit", 64, 64, Some("hatch=on"), &[]).image;
    assert_eq!(stock.data, hatched.data, "unlit geometry changed");
}

/// The tone maps and tints on the two-sided bowl (the back face's own material and -n) and
/// under the checker texture (GL_MODULATE after the band colour), in every mode.
#[test]
fn tone_maps_and_tints_two_sided_and_textured() {
    let mut gooch = setup("dir");
    gooch.tone = Some(ToneModel { darker: None, gooch: true });
    let third = 1.0 / 3.0;
    let shadow = with_tone(setup("dir"), "black", ToneModel { darker: Some(0.4), gooch: false });
    let tints = [[255, 255, 255], [128, 255, 128], [255, 192, 128]];
    for (s, style, ramp, tone) in [
        (&gooch, "style=gooch", RampModel::new(&[-0.5, 0.0, 0.5], &[0.0, third, 2.0 * third, 1.0]), None),
        (&shadow, "shadow=darker:0.4,threshold=0.1", RampModel::new(&[0.1], &[0.0, 1.0]), Some("black")),
        (
            &setup("dir"),
            "bands=3,thresholds=-0.6:0.1,tints=ffffff:80ff80:ffc080",
            RampModel::new(&[-0.6, 0.1], &[0.0, 0.5, 1.0]).tinted(&tints),
            None,
        ),
    ] {
        for (mode, config) in MODES {
            for (form, var) in [(Form::TwoSided, "SCENE_TWO_SIDED"), (Form::Textured, "SCENE_TEX")] {
                for draw in ["immediate", "list"] {
                    let cfg = if config.is_empty() { style.to_string() } else { format!("{style},{config}") };
                    let mut env = vec![("SCENE_LIGHTS", "dir"), ("SCENE_DRAW", draw), (var, "1")];
                    if let Some(t) = tone {
                        env.push(("SCENE_TONE", t));
                    }
                    let img = render("lights", N, N, Some(&cfg), &env).image;
                    let name = format!("{}_{var}_{mode}_{draw}", style.replace([',', '=', ':'], "_"));
                    assert_passes(&name, &img, &check_form(&img, s, &ramp, form));
                }
            }
        }
    }
}
