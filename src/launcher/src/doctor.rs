//! `celgl doctor -- PROGRAM [ARGS]`: runs a program for a few seconds stock (the shim under
//! mode=off) and then cel-shaded, each with `report=` (the shim's census of what it drew with
//! and what celgl did, see shim/src/census.rs), and prints what GL the program used, what
//! celgl shaded by path, what it passed through and why, and the frame time against stock.

use crate::procs::{catch_stop_signals, check_stop, Watchdog};
use crate::shim_for;
use crate::snap::Xvfb;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// A report as key -> values (a key such as `passed` may repeat).
type Report = BTreeMap<String, Vec<String>>;

fn parse(text: &str) -> Report {
    let mut r = Report::new();
    for line in text.lines() {
        if let Some((k, v)) = line.split_once(": ") {
            r.entry(k.to_string()).or_default().push(v.to_string());
        }
    }
    r
}

fn get<'a>(r: &'a Report, k: &str) -> &'a str {
    r.get(k).and_then(|v| v.first()).map_or("0", |s| s.as_str())
}

fn num(r: &Report, k: &str) -> f64 {
    get(r, k).split_whitespace().next().and_then(|v| v.parse().ok()).unwrap_or(0.0)
}

/// Runs the program for `secs` with `sets`, then ends it; the report it left.
#[allow(clippy::too_many_arguments)]
fn one_run(
    watchdog: &Watchdog,
    shim: &Path,
    prog: &str,
    args: &[String],
    display: &str,
    sets: &[String],
    report: &Path,
    secs: f64,
) -> Result<Report, String> {
    check_stop()?;
    let mut sets = sets.to_vec();
    sets.push(format!("report={}", report.display()));
    let mut group = crate::snap::spawn_preloaded(watchdog, &[shim], prog, args, display, &sets)?;
    let t0 = Instant::now();
    let mut exited = None;
    while t0.elapsed().as_secs_f64() < secs {
        check_stop()?;
        if let Ok(Some(st)) = group.child.try_wait() {
            exited = Some(st);
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    drop(group); // ends the program and whatever it forked
    match std::fs::read_to_string(report) {
        Ok(t) => Ok(parse(&t)),
        Err(_) => Err(match exited {
            Some(st) => format!("{prog} exited ({st}) before its first swap: nothing to report"),
            None => format!("{prog} did not swap in {secs} s (no window, or drawing offscreen without a swap)"),
        }),
    }
}

/// The table: what the program used, what celgl did, and the cost.
fn table(prog: &str, secs: f64, stock: &Report, cel: &Report) -> String {
    let mut t = String::new();
    let mut line = |s: String| {
        t.push_str(&s);
        t.push('\n');
    };
    line(format!("celgl doctor: {prog}, {secs} s stock (mode=off) then {secs} s cel-shaded"));
    line(String::new());
    line("GL the program used (cel-shaded run):".into());
    line(format!("  contexts {}, threads that made one current {}", get(cel, "contexts"), get(cel, "threads")));
    for (k, what) in [
        ("draws_immediate", "glBegin/glEnd primitives"),
        ("draws_lists", "glCallList(s) runs"),
        ("draws_arrays", "glDraw* (arrays or buffers)"),
    ] {
        line(format!("  {what:<28} {}", get(cel, k)));
    }
    let features: Vec<String> = [
        ("lit_textured", "textured"),
        ("lit_blended", "blended"),
        ("lit_fog", "fog"),
        ("lit_color_material", "colour material"),
        ("lit_two_sided", "two-sided lighting"),
        ("lit_flat", "flat shading"),
        ("lit_own_program", "its own GLSL program"),
        ("lit_wireframe", "polygons as lines/points"),
    ]
    .iter()
    .filter(|(k, _)| num(cel, k) > 0.0)
    .map(|(k, what)| format!("{what} {}", get(cel, k)))
    .collect();
    line(format!(
        "  lit draws with: {}",
        if features.is_empty() { "nothing special".into() } else { features.join(", ") }
    ));
    line(format!("  lights on at once: up to {}", get(cel, "lights_max")));
    line(String::new());
    line("What celgl did:".into());
    line(format!(
        "  shaded: immediate mode split {}, CPU ramp {}, program {}; lists {}; array draws {}",
        get(cel, "immediate_split"),
        get(cel, "immediate_cpu"),
        get(cel, "immediate_shader"),
        get(cel, "lists"),
        get(cel, "arrays")
    ));
    match cel.get("passed") {
        None => line("  lit draws passed through as stock: none".into()),
        Some(v) => {
            for p in v {
                line(format!("  passed through as stock: {p}"));
            }
        }
    }
    line(String::new());
    let ratio = |a: f64, b: f64| if a > 0.0 { format!("{:.2}x", b / a) } else { "n/a".into() };
    for k in ["median", "mean"] {
        let key = format!("frame_ms_{k}");
        let (a, b) = (num(stock, &key), num(cel, &key));
        line(format!("Frame time, {k} of the swaps: stock {a:.3} ms, cel-shaded {b:.3} ms: {}", ratio(a, b)));
    }
    line(format!("Frames: stock {}, cel-shaded {}", get(stock, "frames"), get(cel, "frames")));
    t
}

pub fn doctor(args: crate::cli::DoctorArgs) -> Result<ExitCode, String> {
    let (secs, sets) = (args.seconds, &args.sets.set[..]);
    let (prog, pargs) = args.program.split_first().ok_or("no PROGRAM after --")?;
    let (prog, pargs) = (prog.clone(), pargs.to_vec());
    let shim = shim_for(&prog)?;
    catch_stop_signals();
    let watchdog = Watchdog::start()?;
    let dir = tempfile::tempdir().map_err(|e| format!("cannot make a temporary folder: {e}"))?;
    watchdog.remove_on_death(dir.path());
    let own_x;
    let display = match std::env::var("DISPLAY").ok().filter(|d| !d.is_empty()) {
        Some(d) => d,
        None => {
            own_x = Xvfb::start(Some(&watchdog))?;
            own_x.display.clone()
        }
    };
    let mut stock_sets = sets.to_vec();
    stock_sets.push("mode=off".into());
    let stock = one_run(&watchdog, &shim, &prog, &pargs, &display, &stock_sets, &dir.path().join("stock.txt"), secs)?;
    let cel = one_run(&watchdog, &shim, &prog, &pargs, &display, sets, &dir.path().join("cel.txt"), secs)?;
    print!("{}", table(&prog, secs, &stock, &cel));
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_reads_both_reports() {
        let stock = parse("frames: 100\nframe_ms_median: 2.000\nframe_ms_mean: 2.5\n");
        let cel = parse(
            "frames: 90\nframe_ms_median: 3.000\nframe_ms_mean: 5\ncontexts: 1\nthreads: 1\ndraws_lists: 5 (5 lit)\nlit_flat: 5\n\
             lights_max: 2\nlists: 5\npassed: 3 (a GL_COMBINE texture environment)\npassed: 1 (other)\n",
        );
        let t = table("prog", 5.0, &stock, &cel);
        assert!(t.contains("glCallList(s) runs") && t.contains("5 (5 lit)"), "{t}");
        assert!(t.contains("flat shading 5") && t.contains("up to 2"), "{t}");
        assert!(t.contains("passed through as stock: 3 (a GL_COMBINE texture environment)"), "{t}");
        assert!(t.contains("median of the swaps: stock 2.000 ms, cel-shaded 3.000 ms: 1.50x"), "{t}");
        assert!(t.contains("mean of the swaps: stock 2.500 ms, cel-shaded 5.000 ms: 2.00x"), "{t}");
        assert!(t.contains("Frames: stock 100, cel-shaded 90"), "{t}");
    }
}
