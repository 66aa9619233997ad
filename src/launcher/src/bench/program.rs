//! The benchmark program: scripts/bench/bench.c, compiled once, run per scene and variant.

use super::median;
use crate::{preload_env, shim_path};
use celgl_launcher::cc::compile_c;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

pub(super) const BENCH_C: &str = include_str!("../../../../scripts/bench/bench.c");

/// Warm-up frames left out of each run's median.
pub(super) const WARMUP: usize = 2;

/// The compiled benchmark program and where its outputs go.
pub(super) struct Bench {
    pub(super) dir: tempfile::TempDir,
    pub(super) bin: PathBuf,
    pub(super) shim: PathBuf,
}

/// What one run printed.
pub(super) struct RunOut {
    /// Frame times in ns, warm-up included.
    pub(super) frames: Vec<f64>,
    /// The CPU time of the process's threads in each frame, ns, warm-up included.
    pub(super) cpu: Vec<f64>,
    /// `# key value` lines.
    pub(super) facts: BTreeMap<String, f64>,
}

impl RunOut {
    pub(super) fn median_ns(&self) -> f64 {
        median(after_warmup(&self.frames))
    }

    /// The fastest frame after the warm-up, ns.
    pub(super) fn fastest_ns(&self) -> f64 {
        after_warmup(&self.frames).iter().copied().fold(f64::NAN, f64::min)
    }

    /// The median CPU time of a frame after the warm-up, ns.
    pub(super) fn median_cpu_ns(&self) -> f64 {
        median(after_warmup(&self.cpu))
    }
}

/// The frames after the warm-up (the last one where a run has no more).
fn after_warmup(v: &[f64]) -> &[f64] {
    &v[WARMUP.min(v.len().saturating_sub(1))..]
}

impl Bench {
    pub(super) fn new() -> Result<Bench, String> {
        let shim = shim_path()?;
        let dir = tempfile::tempdir().map_err(|e| format!("cannot make a temporary folder: {e}"))?;
        let src = dir.path().join("bench.c");
        let bin = dir.path().join("bench");
        std::fs::write(&src, BENCH_C).map_err(|e| e.to_string())?;
        compile_c(&src, &bin, &["-O2"], &["OSMesa", "m"])?;
        Ok(Bench { dir, bin, shim })
    }

    /// Runs one scene in one variant; `out`: where the last frame goes.
    pub(super) fn run(
        &self,
        scene: &str,
        size: usize,
        frames: usize,
        env: &[(&str, &str)],
        variant: Option<&str>,
        out: Option<&Path>,
    ) -> Result<RunOut, String> {
        let mut cmd = Command::new(&self.bin);
        cmd.arg(scene).arg(size.to_string()).arg(size.to_string()).arg(frames.to_string());
        match out {
            Some(p) => cmd.arg(p),
            None => cmd.arg("-"),
        };
        cmd.env_remove("LD_PRELOAD").env_remove("CELGL_CONFIG").env_remove("CELGL_CONFIG_FILE");
        for (k, v) in env {
            cmd.env(k, v);
        }
        if let Some(set) = variant {
            cmd.envs(preload_env(&[&self.shim], &[set.to_string()]));
        }
        let o = cmd.stderr(Stdio::piped()).output().map_err(|e| format!("cannot run bench: {e}"))?;
        let name = variant.unwrap_or("stock");
        if !o.status.success() {
            return Err(format!(
                "bench {scene} ({name}) failed ({}): {}",
                o.status,
                String::from_utf8_lossy(&o.stderr).trim()
            ));
        }
        let text = String::from_utf8_lossy(&o.stdout);
        let mut r = RunOut { frames: Vec::new(), cpu: Vec::new(), facts: BTreeMap::new() };
        for line in text.lines() {
            if let Some(f) = line.strip_prefix('#') {
                let mut it = f.split_whitespace();
                if let (Some(k), Some(v)) = (it.next(), it.next().and_then(|v| v.parse().ok())) {
                    r.facts.insert(k.to_string(), v);
                }
            } else {
                let mut it = line.split_whitespace().map(|v| v.parse::<f64>());
                if let (Some(Ok(wall)), Some(Ok(cpu)), None) = (it.next(), it.next(), it.next()) {
                    r.frames.push(wall);
                    r.cpu.push(cpu);
                }
            }
        }
        if r.frames.len() != frames {
            return Err(format!("bench {scene} ({name}) printed {} frame times, expected {frames}", r.frames.len()));
        }
        Ok(r)
    }
}
