//! Accuracy: the accuracy sphere rendered in each cel mode, against the exact band of the
//! sphere per pixel centre and the floors its tessellation allows (module docs of `bench`).

use super::percentile;
use super::program::Bench;
use crate::image::Rgba;
use std::process::ExitCode;

/// The cel-shading variants measured for accuracy, with the floor each is compared with
/// (true: (b), else (a)): split cuts along the boundary of the interpolated L.n, so its floor
/// is (a); auto is compared with (a) as well (what it picks differs per draw); smooth, which
/// follows the smooth surface rather than the mesh, with the per-pixel floor (b) it must beat
/// ([`allowed`]).
pub(super) const ACC_MODES: &[(&str, bool)] =
    &[("vertex", false), ("pixel", true), ("split", false), ("auto", false), ("smooth", true)];

/// The most wrong-band pixels `--check` allows a mode, as a multiple of its floor: the
/// interpolating modes within 10% of theirs; smooth at most half of the per-pixel floor on the
/// 8x16 sphere and no more than it on finer ones (issue 10's targets).
pub(super) fn allowed(mode: &str, tess: (usize, usize)) -> f64 {
    match (mode, tess) {
        ("smooth", (8, 16)) => 0.5,
        ("smooth", _) => 1.0,
        _ => 1.10,
    }
}

pub(super) const THRESHOLD: f64 = 0.5;
pub(super) const ACC_SIZE: usize = 256;
pub(super) const TESSELLATIONS: &[(usize, usize)] = &[(8, 16), (32, 64)];
/// The tessellation of the vertex-bound scenes (bench.c `build_sphere(128, 210, 1.0)`).
pub(super) const IMMEDIATE_TESS: (usize, usize) = (128, 210);

/// The light direction, normalised (eye space; the modelview is the identity).
pub(super) fn light() -> [f64; 3] {
    let s = 1.0 / 3f64.sqrt();
    [s, s, s]
}

pub(super) fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// bench.c's `ring_point`, evaluated the same way (double), rounded to float as sent to GL.
pub(super) fn ring_point(lat: usize, lon: usize, i: usize, j: usize) -> [f64; 3] {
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
pub(super) fn sphere_triangles(lat: usize, lon: usize) -> Vec<[[f64; 3]; 3]> {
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
pub(super) fn centre(i: usize, n: usize) -> f64 {
    -1.2 + 2.4 * (i as f64 + 0.5) / n as f64
}

/// Exact band per pixel: None outside the unit disc, Some(lit).
pub(super) fn exact_bands(n: usize) -> Vec<Option<bool>> {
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
pub(super) fn floors(tris: &[[[f64; 3]; 3]], n: usize) -> (Vec<Option<bool>>, Vec<Option<bool>>) {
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
pub(super) enum Class {
    Background,
    Shadow,
    Lit,
    OffRamp,
}

/// The two band colours of the bench material under the bench light, 8-bit:
/// C_s = (model ambient + light ambient) x material ambient, C_i = C_s + light diffuse x
/// material diffuse.
pub(super) fn band_colors() -> ([f64; 3], [f64; 3]) {
    let ma = [0.3, 0.2, 0.1];
    let md = [0.9, 0.5, 0.2];
    let cs = ma.map(|m| (0.2 + 0.1) * m);
    let ci: [f64; 3] = std::array::from_fn(|k| cs[k] + 0.8 * md[k]);
    (cs.map(|c| c * 255.0), ci.map(|c| c * 255.0))
}

pub(super) fn classify(img: &Rgba) -> Vec<Class> {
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
pub(super) struct Accuracy {
    pub(super) surface: usize,
    pub(super) wrong: usize,
    pub(super) off_ramp: usize,
    pub(super) p95: f64,
    pub(super) max: f64,
}

impl Accuracy {
    pub(super) fn share(&self) -> f64 {
        if self.surface == 0 {
            f64::NAN
        } else {
            self.wrong as f64 / self.surface as f64
        }
    }
}

/// Compares observed bands (None: no surface; Some(None): off-ramp) with the exact ones.
pub(super) fn accuracy(observed: &[Option<Option<bool>>], exact: &[Option<bool>], n: usize) -> Accuracy {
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

pub(super) fn observed_of(classes: &[Class]) -> Vec<Option<Option<bool>>> {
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

pub(super) fn floor_observed(f: &[Option<bool>]) -> Vec<Option<Option<bool>>> {
    f.iter().map(|b| b.map(Some)).collect()
}

/// Pixels that are surface in both renders and differ in class.
pub(super) fn flips(a: &[Class], b: &[Class]) -> usize {
    a.iter().zip(b).filter(|(x, y)| **x != Class::Background && **y != Class::Background && x != y).count()
}

/// An error map: wrong band red, off-ramp blue, the rest as rendered but dimmed.
pub(super) fn error_map(img: &Rgba, classes: &[Class], exact: &[Option<bool>]) -> Rgba {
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

/// One row of the accuracy table.
pub(super) struct AccRow {
    pub(super) tess: (usize, usize),
    pub(super) mode: &'static str,
    pub(super) acc: Accuracy,
    pub(super) floor: Accuracy,
    pub(super) floor_name: &'static str,
    pub(super) flips_static: usize,
    pub(super) flips_jitter: usize,
}

/// Floors of one tessellation: (bands, floor (a), floor (b)).
pub(super) type FloorRow = ((usize, usize), Accuracy, Accuracy);

/// The rows, the floors and the error maps of the accuracy measurement.
pub(super) type AccuracyResults = (Vec<AccRow>, Vec<FloorRow>, Vec<Vec<Rgba>>);

/// Renders the accuracy sphere in every accuracy mode at every tessellation and measures it
/// against the exact bands and the floors. Returns the rows, the floors and the error maps.
pub(super) fn accuracy_rows(bench: &Bench, n: usize, exact: &[Option<bool>]) -> Result<AccuracyResults, String> {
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
/// is within what [`allowed`] allows of its floor, with no off-ramp pixel and identical frames
/// of a static scene.
pub(super) fn accuracy_only(bench: &Bench, check: bool) -> Result<ExitCode, String> {
    let n = ACC_SIZE;
    let exact = exact_bands(n);
    let (rows, _, _) = accuracy_rows(bench, n, &exact)?;
    let mut ok = true;
    for r in &rows {
        let within = r.acc.wrong as f64 <= r.floor.wrong as f64 * allowed(r.mode, r.tess) + 1e-9;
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

pub(super) trait CloneRgba {
    fn clone_rgba(&self) -> Rgba;
}

impl CloneRgba for Rgba {
    fn clone_rgba(&self) -> Rgba {
        Rgba { w: self.w, h: self.h, data: self.data.clone() }
    }
}
