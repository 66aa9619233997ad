//! The timed scenes and variants, and the timing loop.

use super::accuracy::{classify, Class};
use super::median;
use super::program::{Bench, WARMUP};
use crate::image::Rgba;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// The variants, in table order. `None`: stock, no preload.
pub(super) const VARIANTS: &[(&str, Option<&str>)] = &[
    ("stock", None),
    ("off", Some("mode=off")),
    ("vertex", Some("mode=vertex")),
    ("pixel", Some("mode=pixel")),
    ("split", Some("mode=split")),
    ("auto", Some("mode=auto")),
    ("smooth", Some("mode=smooth")),
];

/// One timed scene.
pub(super) struct Scene {
    /// Row label.
    pub(super) label: &'static str,
    /// bench.c scene name.
    pub(super) scene: &'static str,
    pub(super) size: usize,
    /// Frames per run (full, quick), warm-up included.
    pub(super) frames: (usize, usize),
    pub(super) env: &'static [(&'static str, &'static str)],
    /// The image is the unit sphere with the standard light: check the bands.
    pub(super) sphere: bool,
    pub(super) what: &'static str,
}

pub(super) const SCENES: &[Scene] = &[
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
        label: "per triangle",
        scene: "pertri",
        size: 256,
        frames: (42, 12),
        env: &[],
        sphere: true,
        what: "5040 triangles, one glBegin/glEnd each (as splodesic), 256x256",
    },
    Scene {
        label: "colour material",
        scene: "colormat",
        size: 256,
        frames: (42, 12),
        env: &[],
        sphere: false,
        what: "the same under GL_COLOR_MATERIAL, a glColor before each triangle",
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
    Scene {
        label: "long primitive",
        scene: "longprim",
        size: 64,
        frames: (7, 4),
        env: &[("BENCH_N", "1000000"), ("BENCH_MODE", "triangles")],
        sphere: false,
        what: "one glBegin(GL_TRIANGLES)/glEnd of 10^6 vertices",
    },
    Scene {
        label: "long strip",
        scene: "longprim",
        size: 64,
        frames: (7, 4),
        env: &[("BENCH_N", "300000"), ("BENCH_MODE", "strip")],
        sphere: false,
        what: "one glBegin(GL_TRIANGLE_STRIP)/glEnd of 3x10^5 vertices",
    },
    Scene {
        label: "glCallLists",
        scene: "calllists",
        size: 64,
        frames: (7, 4),
        env: &[("BENCH_N", "30000"), ("BENCH_LIST", "small")],
        sphere: false,
        what: "one glCallLists of 3x10^4 names of a one-triangle lit list",
    },
    Scene {
        label: "glCallLists empty",
        scene: "calllists",
        size: 64,
        frames: (7, 4),
        env: &[("BENCH_N", "1000000"), ("BENCH_LIST", "empty")],
        sphere: false,
        what: "one glCallLists of 10^6 names of an empty list",
    },
];

/// What the timing runs measured, per scene and variant (indices into SCENES, VARIANTS).
pub(super) struct Timing {
    /// The median over repetitions of each run's median frame time, ms.
    pub(super) med_ms: Vec<Vec<f64>>,
    /// The median over repetitions of the variant's time over stock's in the same repetition.
    pub(super) ratio: Vec<Vec<f64>>,
    /// The same ratio for each run's fastest frame after the warm-up.
    pub(super) fastest_ratio: Vec<Vec<f64>>,
    /// The same ratio for each run's median CPU time of a frame (all the process's threads).
    pub(super) cpu_ratio: Vec<Vec<f64>>,
    /// The `# key value` facts of each scene's last run.
    pub(super) facts: Vec<BTreeMap<String, f64>>,
    /// The share of the sphere's surface pixels in one of the two band colours (sphere
    /// scenes, last repetition; NaN otherwise).
    pub(super) banded: Vec<Vec<f64>>,
    /// The largest peak resident memory (MB) of each scene and variant's runs (`# maxrss_kb`).
    pub(super) peak_mb: Vec<Vec<f64>>,
    /// The last frame of the last repetition.
    pub(super) last_images: BTreeMap<(usize, usize), PathBuf>,
}

/// Runs every scene in every variant `reps` times, the variants in a rotated order within
/// each repetition.
pub(super) fn time_scenes(bench: &Bench, reps: usize, quick: bool, started: Instant) -> Result<Timing, String> {
    // ns[scene][variant][rep]; the same for the fastest frame and the CPU time.
    let mut ns = vec![vec![vec![f64::NAN; reps]; VARIANTS.len()]; SCENES.len()];
    let (mut fastest, mut cpu) = (ns.clone(), ns.clone());
    let mut facts: Vec<BTreeMap<String, f64>> = vec![BTreeMap::new(); SCENES.len()];
    let mut banded = vec![vec![f64::NAN; VARIANTS.len()]; SCENES.len()];
    let mut peak_mb = vec![vec![f64::NAN; VARIANTS.len()]; SCENES.len()];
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
                fastest[si][vi][rep] = r.fastest_ns();
                cpu[si][vi][rep] = r.median_cpu_ns();
                if let Some(kb) = r.facts.get("maxrss_kb") {
                    peak_mb[si][vi] = peak_mb[si][vi].max(kb / 1024.0);
                }
                facts[si] = r.facts;
                if let Some(p) = img {
                    last_images.insert((si, vi), p);
                }
            }
        }
    }
    let med_ms: Vec<Vec<f64>> = ns.iter().map(|s| s.iter().map(|v| median(v) / 1e6).collect()).collect();
    let (ratio, fastest_ratio, cpu_ratio) = (ratios_to_stock(&ns), ratios_to_stock(&fastest), ratios_to_stock(&cpu));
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
    Ok(Timing { med_ms, ratio, fastest_ratio, cpu_ratio, facts, banded, peak_mb, last_images })
}

/// Per scene and variant of `v[scene][variant][rep]`: the median over repetitions of the value
/// over stock's (variant 0) in the same repetition.
fn ratios_to_stock(v: &[Vec<Vec<f64>>]) -> Vec<Vec<f64>> {
    v.iter().map(|s| s.iter().map(|v| ratio_to_stock(v, &s[0])).collect()).collect()
}

/// The median over repetitions of `v[rep] / stock[rep]`.
fn ratio_to_stock(v: &[f64], stock: &[f64]) -> f64 {
    median(&v.iter().zip(stock).map(|(a, b)| a / b).collect::<Vec<_>>())
}

/// What `celgl bench --scene` times: the scenes, and the variants as indices into VARIANTS,
/// stock first.
pub(super) struct Focus {
    rows: Vec<&'static Scene>,
    cols: Vec<usize>,
}

impl Focus {
    /// The scenes whose label contains one of `scenes`, stock and the variants named in
    /// `variants` (every variant when empty); a message naming the valid ones otherwise.
    pub(super) fn pick(scenes: &[String], variants: &[String]) -> Result<Focus, String> {
        let rows: Vec<&Scene> = SCENES.iter().filter(|s| scenes.iter().any(|o| s.label.contains(o.as_str()))).collect();
        if rows.is_empty() {
            return Err(format!(
                "no scene matches {} (scenes: {})",
                scenes.join(", "),
                SCENES.iter().map(|s| s.label).collect::<Vec<_>>().join(", ")
            ));
        }
        let mut cols = vec![0];
        for v in variants {
            match VARIANTS.iter().position(|(n, _)| n == v) {
                Some(i) if !cols.contains(&i) => cols.push(i),
                Some(_) => {}
                None => {
                    return Err(format!(
                        "unknown variant '{v}' (valid: {})",
                        VARIANTS.iter().map(|v| v.0).collect::<Vec<_>>().join(", ")
                    ))
                }
            }
        }
        if variants.is_empty() {
            cols = (0..VARIANTS.len()).collect();
        }
        Ok(Focus { rows, cols })
    }
}

/// `celgl bench --scene`: the scenes and variants of `pick`, `reps` repetitions with the
/// variants in a rotated order within each. Per run three figures: the median frame, the
/// fastest frame (both after the warm-up) and the median CPU time of a frame (every thread
/// of the process: llvmpipe's rasteriser threads too); per variant and figure the median over
/// repetitions, and the median over repetitions of its ratio to stock's in the same repetition.
/// Returns the markdown table.
pub(super) fn focused_table(
    bench: &Bench,
    reps: usize,
    quick: bool,
    pick: &Focus,
    started: Instant,
) -> Result<String, String> {
    let Focus { rows, cols } = pick;
    // fig[scene][column][figure][rep]; figures: median frame, fastest frame, CPU per frame.
    let mut fig = vec![vec![vec![vec![f64::NAN; reps]; 3]; cols.len()]; rows.len()];
    #[allow(clippy::needless_range_loop)] // rep indexes the innermost level
    for rep in 0..reps {
        eprintln!("  repetition {}/{reps} ({:.0} s)", rep + 1, started.elapsed().as_secs_f64());
        for (si, sc) in rows.iter().enumerate() {
            let frames = if quick { sc.frames.1 } else { sc.frames.0 };
            for k in 0..cols.len() {
                let ci = (k + rep + si) % cols.len();
                let r = bench.run(sc.scene, sc.size, frames, sc.env, VARIANTS[cols[ci]].1, None)?;
                for (f, v) in [r.median_ns(), r.fastest_ns(), r.median_cpu_ns()].into_iter().enumerate() {
                    fig[si][ci][f][rep] = v;
                }
            }
        }
    }
    let mut md = format!(
        "\n## Scenes\n\n{reps} repetitions, variants alternating within each; per run the median frame, the fastest frame (after {WARMUP} warm-up frames) and the median CPU time of a frame (all the process's threads); ms = median over repetitions, ratio = median over repetitions of (variant / stock of the same repetition). Load average after: {}.\n\n| scene | variant | median frame | fastest frame | CPU per frame |\n|---|---|---:|---:|---:|\n",
        super::loadavg()
    );
    for (si, sc) in rows.iter().enumerate() {
        for (ci, &vi) in cols.iter().enumerate() {
            let _ = write!(md, "| {} | {} |", sc.label, VARIANTS[vi].0);
            for (v, stock) in fig[si][ci].iter().zip(&fig[si][0]) {
                let ratio = ratio_to_stock(v, stock);
                let _ = write!(md, " {:.3} ms ({ratio:.2}x) |", median(v) / 1e6);
            }
            md.push('\n');
        }
    }
    Ok(md)
}
