//! The report: bench.md (timing, accuracy and glxgears tables) and bench.svg (run time
//! against band accuracy).

use super::accuracy::{AccRow, Accuracy, FloorRow, ACC_MODES, IMMEDIATE_TESS, THRESHOLD};
use super::gears::GEARS_SKIP;
use super::program::WARMUP;
use super::scenes::{Timing, SCENES, VARIANTS};
use super::{loadavg, median};
use std::fmt::Write as _;
use std::path::Path;

pub(super) struct Point {
    pub(super) mode: &'static str,
    pub(super) scene: String,
    pub(super) share: f64,
    pub(super) ratio: f64,
}

pub(super) fn svg_plot(points: &[Point]) -> String {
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
        "smooth" => "#f08c00",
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

pub(super) fn trim_num(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Everything the report shows.
pub(super) struct Results<'a> {
    pub(super) quick: bool,
    pub(super) reps: usize,
    pub(super) load_before: &'a str,
    pub(super) timing: &'a Timing,
    /// The accuracy images' size.
    pub(super) n: usize,
    pub(super) acc_rows: &'a [AccRow],
    pub(super) floor_rows: &'a [FloorRow],
    pub(super) maps_png: &'a Path,
    /// The vertex-bound scene (index into SCENES), its size, its floors (a) and (b), and its
    /// accuracy per cel variant: (name, index into VARIANTS, accuracy).
    pub(super) imm: usize,
    pub(super) imm_n: usize,
    pub(super) imm_floor: &'a [Accuracy; 2],
    pub(super) imm_acc: &'a [(&'static str, usize, Accuracy)],
    /// glxgears FPS per variant, and why it is incomplete (empty: it is not).
    pub(super) gears: &'a [Vec<f64>],
    pub(super) gears_note: &'a str,
}

/// bench.md, all but its last line.
pub(super) fn markdown(r: &Results) -> String {
    let Results {
        quick,
        reps,
        load_before,
        timing,
        n,
        acc_rows,
        floor_rows,
        maps_png,
        imm_n,
        imm_floor,
        imm_acc,
        gears,
        gears_note,
        ..
    } = *r;
    let Timing { med_ms, ratio, fastest_ratio, cpu_ratio, facts, banded, peak_mb, .. } = timing;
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
    let _ = writeln!(md, "The same runs by two other figures, each the median over repetitions of (variant / stock of the same repetition): the fastest frame after the warm-up, and the median CPU time of a frame (every thread of the process, llvmpipe's rasteriser threads too).\n");
    let _ = write!(md, "| scene |");
    for (v, _) in &VARIANTS[1..] {
        let _ = write!(md, " {v} fastest | {v} CPU |");
    }
    let _ = writeln!(md);
    let _ = writeln!(md, "|---|{}", "---:|".repeat(2 * (VARIANTS.len() - 1)));
    for (si, sc) in SCENES.iter().enumerate() {
        let _ = write!(md, "| {} |", sc.label);
        for vi in 1..VARIANTS.len() {
            let _ = write!(md, " {:.2}x | {:.2}x |", fastest_ratio[si][vi], cpu_ratio[si][vi]);
        }
        let _ = writeln!(md);
    }
    let _ = writeln!(md);
    for (si, sc) in SCENES.iter().enumerate() {
        let per =
            facts[si].get("calls").map(|c| ("call", *c)).or_else(|| facts[si].get("vertices").map(|c| ("vertex", *c)));
        if let Some((unit, count)) = per {
            if ["forward", "immediate", "unlit", "long primitive", "long strip", "glCallLists", "glCallLists empty"]
                .contains(&sc.label)
            {
                let _ = write!(md, "- {}: ns per {unit}:", sc.label);
                for (vi, (v, _)) in VARIANTS.iter().enumerate() {
                    let _ = write!(md, " {v} {:.2}", med_ms[si][vi] * 1e6 / count);
                }
                let _ = writeln!(md);
            }
        }
    }
    for (si, sc) in SCENES.iter().enumerate() {
        if sc.label.starts_with("long") || sc.label.starts_with("glCallLists") {
            let _ = write!(md, "- {}: peak resident memory (MB):", sc.label);
            for (vi, (v, _)) in VARIANTS.iter().enumerate() {
                let _ = write!(md, " {v} {:.0}", peak_mb[si][vi]);
            }
            let _ = writeln!(md);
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
    for r in acc_rows {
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
    for ((lat, lon), fa, fb) in floor_rows {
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
    for (name, _, a) in imm_acc {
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
    md
}

/// The plot's points: every accuracy row, and the vertex-bound scene per cel variant.
pub(super) fn plot_points(r: &Results) -> Vec<Point> {
    let Results { timing, acc_rows, imm, imm_n, imm_acc, .. } = *r;
    let ratio = &timing.ratio;
    let mut points = Vec::new();
    for r in acc_rows {
        let label = format!("accuracy {}x{}", r.tess.0, r.tess.1);
        let si = SCENES.iter().position(|s| s.label == label).expect("timed");
        let vi = VARIANTS.iter().position(|(v, _)| *v == r.mode).expect("variant");
        points.push(Point { mode: r.mode, scene: label, share: r.acc.share(), ratio: ratio[si][vi] });
    }
    for (name, vi, a) in imm_acc {
        points.push(Point {
            mode: name,
            scene: format!("immediate ({imm_n}x{imm_n})"),
            share: a.share(),
            ratio: ratio[imm][*vi],
        });
    }
    points
}
