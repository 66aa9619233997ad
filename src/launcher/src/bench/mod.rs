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

mod accuracy;
mod gears;
mod program;
mod report;
mod scenes;
mod styles;

use crate::image::{write_grid, Rgba};
use accuracy::{
    accuracy, accuracy_only, accuracy_rows, classify, exact_bands, floor_observed, floors, observed_of,
    sphere_triangles, ACC_MODES, ACC_SIZE, IMMEDIATE_TESS,
};
use gears::gears_runs;
use program::Bench;
use report::{markdown, plot_points, svg_plot, Results};
use scenes::{focused_table, time_scenes, Focus, SCENES, VARIANTS};
use std::fmt::Write as _;
use std::process::ExitCode;
use std::time::Instant;

/// The median of the finite values (NaN when there is none).
pub(super) fn median(v: &[f64]) -> f64 {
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

/// The p-quantile (nearest rank; 0 for no values).
pub(super) fn percentile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let i = ((p * s.len() as f64).ceil() as usize).clamp(1, s.len()) - 1;
    s[i]
}

/// The 1, 5 and 15 minute load averages.
pub(super) fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "?".into())
}

pub fn bench(args: crate::cli::BenchArgs) -> Result<ExitCode, String> {
    let (quick, accuracy_table_only, check, out_dir) = (args.quick, args.accuracy, args.check, args.out_dir);
    // The scenes and variants named are checked before anything is built or run.
    let focus = if args.scene.is_empty() { None } else { Some(Focus::pick(&args.scene, &args.variant)?) };
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let started = Instant::now();
    let load_before = loadavg();
    let bench = Bench::new()?;
    if accuracy_table_only {
        return accuracy_only(&bench, check);
    }
    let reps = args.reps.map_or(if quick { 2 } else { 5 }, usize::from);
    if let Some(focus) = &focus {
        let md = focused_table(&bench, reps, quick, focus, started)?;
        let mdp = out_dir.join("scenes.md");
        std::fs::write(&mdp, &md).map_err(|e| format!("{}: {e}", mdp.display()))?;
        print!("{md}");
        println!("wrote {}", mdp.display());
        return Ok(ExitCode::SUCCESS);
    }
    if args.styles {
        let md = styles::style_table(&bench, reps, quick, &args.style, started)?;
        let mdp = out_dir.join("styles.md");
        std::fs::write(&mdp, &md).map_err(|e| format!("{}: {e}", mdp.display()))?;
        print!("{md}");
        println!("wrote {}", mdp.display());
        return Ok(ExitCode::SUCCESS);
    }
    eprintln!(
        "celgl bench: {} run, {reps} repetitions, shim {}",
        if quick { "quick" } else { "full" },
        bench.shim.display()
    );

    let timing = time_scenes(&bench, reps, quick, started)?;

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
            let img = Rgba::read_raw(&timing.last_images[&(imm, vi)], imm_n, imm_n)?;
            imm_acc.push((*name, vi, accuracy(&observed_of(&classify(&img)), &imm_exact, imm_n)));
        }
    }

    let (gears, gears_note) = if quick {
        (vec![Vec::new(); VARIANTS.len()], String::new())
    } else {
        eprintln!("  glxgears ({:.0} s)", started.elapsed().as_secs_f64());
        gears_runs(&bench.shim)
    };

    let results = Results {
        quick,
        reps,
        load_before: &load_before,
        timing: &timing,
        n,
        acc_rows: &acc_rows,
        floor_rows: &floor_rows,
        maps_png: &maps_png,
        imm,
        imm_n,
        imm_floor: &imm_floor,
        imm_acc: &imm_acc,
        gears: &gears,
        gears_note: &gears_note,
    };
    let mut md = markdown(&results);
    eprintln!("  styles ({:.0} s)", started.elapsed().as_secs_f64());
    md.push_str(&styles::style_table(&bench, reps, quick, &args.style, started)?);
    let points = plot_points(&results);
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
