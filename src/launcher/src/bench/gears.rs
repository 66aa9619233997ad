//! glxgears FPS on a private Xvfb, stock and in each variant (full run only).

use super::scenes::VARIANTS;
use crate::preload_env;
use crate::snap::Xvfb;
use std::io::BufRead;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// glxgears draws display lists, which split does not cut: it is left out there.
pub(super) const GEARS_SKIP: &[&str] = &["split"];

/// Runs glxgears ~11 s on `display` and returns the FPS of its second report.
pub(super) fn gears_fps(display: &str, shim: &Path, variant: Option<&str>) -> Result<f64, String> {
    let mut cmd = Command::new("glxgears");
    cmd.env("DISPLAY", display)
        .env("vblank_mode", "0")
        .env_remove("LD_PRELOAD")
        .env_remove("CELGL_CONFIG")
        .env_remove("CELGL_CONFIG_FILE");
    if let Some(set) = variant {
        cmd.envs(preload_env(&[shim], &[set.to_string()]));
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

/// glxgears in every variant but GEARS_SKIP, 3 alternating repetitions, on a private Xvfb:
/// the FPS per variant and, when a run failed, why.
pub(super) fn gears_runs(shim: &Path) -> (Vec<Vec<f64>>, String) {
    let mut gears: Vec<Vec<f64>> = vec![Vec::new(); VARIANTS.len()];
    let mut gears_note = String::new();
    match Xvfb::start(None) {
        Ok(x) => {
            'reps: for rep in 0..3 {
                for k in 0..VARIANTS.len() {
                    let vi = (k + rep) % VARIANTS.len();
                    if GEARS_SKIP.contains(&VARIANTS[vi].0) {
                        continue;
                    }
                    match gears_fps(&x.display, shim, VARIANTS[vi].1) {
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
    (gears, gears_note)
}
