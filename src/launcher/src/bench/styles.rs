//! The style table: what each style costs against stock lighting, on the vertex-bound list
//! and immediate scenes and the fill-bound scene. Each repetition runs stock and every style
//! of a scene one after another, in an order rotated per repetition, as the scene table does;
//! per style the median over repetitions of its run's median frame time and of its ratio to
//! the stock run of the same repetition.

use super::median;
use super::program::Bench;
use std::fmt::Write as _;
use std::time::Instant;

/// The style rows: a label and the settings that make the style; more rows are one more line
/// each. bench.c is an OSMesa program (no swaps), so screen outlines are asked at glFinish,
/// which it calls once a frame.
pub(super) const STYLES: &[(&str, &str)] = &[
    ("two-tone (default)", ""),
    ("three-tone", "style=three-tone"),
    ("dark-comic", "style=dark-comic"),
    ("double-source", "style=double-source"),
    ("gooch", "style=gooch"),
    ("bands=4", "bands=4"),
    ("highlight", "highlight=1.3"),
    ("specular", "specular=on"),
    ("border", "border=0.1"),
    ("tints", "bands=3,tints=ffffff:ffe0c0:fff8f0"),
    ("shadow", "shadow=darker:0.4"),
    ("rim", "rim=0.3"),
    ("outline=2 edges (default)", "outline=2"),
    ("outline=2 lines", "outline=2,outline-method=lines"),
    ("outline=2 hull", "outline=2,outline-method=hull"),
    ("outline=2 screen", "outline=2,outline-method=screen,outline-finish=on"),
    ("screen + crease=60", "outline=2,outline-method=screen,outline-finish=on,crease=60"),
    ("screen + colour edges", "outline=2,outline-method=screen,outline-finish=on,outline-color-edges=on"),
    ("hatch", "hatch=on"),
];

/// The scenes of the table: (label, bench.c scene, size, frames full, frames quick).
const STYLE_SCENES: &[(&str, &str, usize, usize, usize)] =
    &[("list", "list", 64, 22, 8), ("immediate", "immediate", 64, 22, 8), ("fill", "fill", 1024, 8, 4)];

/// Times every style row whose label contains one of `only` (every row when empty) and
/// returns the markdown table.
pub(super) fn style_table(
    bench: &Bench,
    reps: usize,
    quick: bool,
    only: &[String],
    started: Instant,
) -> Result<String, String> {
    let rows: Vec<&(&str, &str)> =
        STYLES.iter().filter(|(l, _)| only.is_empty() || only.iter().any(|o| l.contains(o.as_str()))).collect();
    if rows.is_empty() {
        return Err(format!(
            "no style row matches {} (rows: {})",
            only.join(", "),
            STYLES.iter().map(|s| s.0).collect::<Vec<_>>().join(", ")
        ));
    }
    // ns[scene][row + 1][rep]; 0 is stock.
    let mut ns = vec![vec![vec![f64::NAN; reps]; rows.len() + 1]; STYLE_SCENES.len()];
    #[allow(clippy::needless_range_loop)] // rep indexes the innermost level
    for rep in 0..reps {
        eprintln!("  styles, repetition {}/{reps} ({:.0} s)", rep + 1, started.elapsed().as_secs_f64());
        for (si, &(_, scene, size, full, fast)) in STYLE_SCENES.iter().enumerate() {
            let frames = if quick { fast } else { full };
            let n = rows.len() + 1;
            for k in 0..n {
                let vi = (k + rep + si) % n;
                let set = if vi == 0 { None } else { Some(rows[vi - 1].1) };
                ns[si][vi][rep] = bench.run(scene, size, frames, &[], set, None)?.median_ns();
            }
        }
    }
    let mut md = String::from(
        "\n## Styles\n\nFrame time in ms (median over repetitions) and its ratio to stock lighting in the same repetition (median of the ratios).\n\n| style | settings |",
    );
    for (label, ..) in STYLE_SCENES {
        let _ = write!(md, " {label} ms | {label} x stock |");
    }
    md.push_str("\n|---|---|");
    md.push_str(&"---:|---:|".repeat(STYLE_SCENES.len()));
    md.push('\n');
    let mut line = |label: &str, set: &str, vi: usize| {
        let _ = write!(md, "| {label} | `{set}` |");
        for s in &ns {
            let ms = median(&s[vi]) / 1e6;
            let ratio = median(&s[vi].iter().zip(&s[0]).map(|(a, b)| a / b).collect::<Vec<_>>());
            let _ = write!(md, " {ms:.2} | {ratio:.2} |");
        }
        md.push('\n');
    };
    line("stock", "(no preload)", 0);
    for (i, (label, set)) in rows.iter().enumerate() {
        line(label, set, i + 1);
    }
    Ok(md)
}
