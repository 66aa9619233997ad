//! `celgl snap`: runs a program twice (stock, then cel-shaded) on a display (a private Xvfb
//! when there is none), captures frame N from inside the shim at swap time, and writes the
//! two frames side by side with the shim's reports.

use crate::image::{read_png, write_grid};
use crate::{preload_env, shim_path};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

/// A private X server, stopped on drop.
pub struct Xvfb {
    child: Child,
    pub display: String,
}

impl Xvfb {
    /// Starts Xvfb on a display number it picks itself (-displayfd), so concurrent starts
    /// never race for the same number.
    pub fn start() -> Result<Xvfb, String> {
        use std::io::BufRead;
        let mut child = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "1280x1024x24", "-nolisten", "tcp"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .map_err(|e| format!("cannot start Xvfb (apt-get install xvfb): {e}"))?;
        let mut line = String::new();
        let read = child.stdout.take().map(|out| std::io::BufReader::new(out).read_line(&mut line));
        match (read, line.trim().parse::<u32>()) {
            (Some(Ok(_)), Ok(n)) => Ok(Xvfb { child, display: format!(":{n}") }),
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                Err("Xvfb did not start (no display number from -displayfd)".into())
            }
        }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        // SIGTERM lets Xvfb remove its lock and socket; SIGKILL only if it does not stop.
        // SAFETY: kill(2) on our own child's pid.
        unsafe { libc_kill(self.child.id() as i32, 15) };
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(3) {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Runs `prog` with the shim and capture settings until the capture report appears (or the
/// timeout), then stops it. Returns the report text.
pub fn capture(
    prog: &str,
    args: &[String],
    display: &str,
    sets: &[String],
    png: &Path,
    frame: u32,
    timeout: Duration,
) -> Result<String, String> {
    let shim = shim_path()?;
    let mut sets = sets.to_vec();
    sets.push(format!("capture={}", png.display()));
    sets.push(format!("capture_frame={frame}"));
    let report = PathBuf::from(format!("{}.txt", png.display()));
    let _ = std::fs::remove_file(&report);
    let mut child = Command::new(prog)
        .args(args)
        .env("DISPLAY", display)
        .envs(preload_env(&shim, &sets))
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| format!("cannot run {prog}: {e}"))?;
    let t0 = Instant::now();
    let result = loop {
        if report.exists() {
            std::thread::sleep(Duration::from_millis(50));
            break std::fs::read_to_string(&report).map_err(|e| e.to_string());
        }
        if let Ok(Some(st)) = child.try_wait() {
            break Err(format!("{prog} exited ({st}) before frame {frame}"));
        }
        if t0.elapsed() > timeout {
            break Err(format!("{prog} did not reach frame {frame} in {}s", timeout.as_secs()));
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    // SAFETY: kill(2) on the child's own pid with SIGTERM; a gentle stop before SIGKILL.
    unsafe { libc_kill(child.id() as i32, 15) };
    let t1 = Instant::now();
    while t1.elapsed() < Duration::from_secs(2) {
        if let Ok(Some(_)) = child.try_wait() {
            return result;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    result
}

extern "C" {
    #[link_name = "kill"]
    fn libc_kill(pid: i32, sig: i32) -> i32;
}

pub fn snap(mut args: Vec<String>, sets: &[String]) -> Result<ExitCode, String> {
    let mut out = PathBuf::from("celgl-snap.png");
    let mut frame = 10u32;
    let mut timeout = 60u64;
    let Some(dd) = args.iter().position(|a| a == "--") else {
        return Err(
            "usage: celgl snap [--frame N] [--out FILE.png] [--timeout S] [--set KEY=VALUE]... -- PROGRAM [ARGS...]"
                .into(),
        );
    };
    let rest = args.split_off(dd);
    let mut opts = args.into_iter();
    while let Some(a) = opts.next() {
        let mut val = || opts.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--out" => out = PathBuf::from(val()?),
            "--frame" => frame = val()?.parse().ok().filter(|&n| n >= 1).ok_or("--frame needs a number from 1")?,
            "--timeout" => timeout = val()?.parse().map_err(|_| "--timeout needs seconds")?,
            other => {
                return Err(format!(
                    "unknown snap option '{other}' (valid: --frame N, --out FILE.png, --timeout S, --set KEY=VALUE)"
                ))
            }
        }
    }
    let prog = rest.get(1).ok_or("no PROGRAM after --")?.clone();
    let pargs = rest[2..].to_vec();
    // Before anything starts: a shim that cannot be preloaded is refused.
    shim_path()?;
    let stem = out.with_extension("");
    let stock_png = PathBuf::from(format!("{}.stock.png", stem.display()));
    let cel_png = PathBuf::from(format!("{}.cel.png", stem.display()));
    // A link at an output name would have the file it points at overwritten: refuse it.
    for p in [&out, &stock_png, &cel_png] {
        if std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_symlink()) {
            return Err(format!(
                "{} is a symbolic link; refusing to write through it (remove it or choose another --out)",
                p.display()
            ));
        }
    }
    // Everything is written into a private folder beside the outputs, then renamed over the
    // final names: rename(2) replaces whatever is at the name, a link planted meanwhile too,
    // and never writes through it.
    let folder = match out.parent() {
        Some(f) if !f.as_os_str().is_empty() => f.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let work = tempfile::Builder::new()
        .prefix(".celgl-snap-")
        .tempdir_in(&folder)
        .map_err(|e| format!("cannot make a temporary folder in {}: {e}", folder.display()))?;
    if work.path().to_string_lossy().contains(',') {
        return Err(format!(
            "the output folder {} has a comma in its path, which the capture setting cannot carry",
            folder.display()
        ));
    }
    let (stock_tmp, cel_tmp, out_tmp) =
        (work.path().join("stock.png"), work.path().join("cel.png"), work.path().join("snap.png"));
    let _xvfb;
    let display = match std::env::var("DISPLAY").ok().filter(|d| !d.is_empty()) {
        Some(d) => d,
        None => {
            let x = Xvfb::start()?;
            let d = x.display.clone();
            _xvfb = x;
            d
        }
    };
    let t = Duration::from_secs(timeout);
    let mut stock_sets = sets.to_vec();
    stock_sets.push("mode=off".into());
    let _stock_report = capture(&prog, &pargs, &display, &stock_sets, &stock_tmp, frame, t)?;
    let cel_report = capture(&prog, &pargs, &display, sets, &cel_tmp, frame, t)?;
    let a = read_png(&stock_tmp)?;
    let b = read_png(&cel_tmp)?;
    if (a.w, a.h) != (b.w, b.h) {
        return Err(format!("the two frames differ in size ({}x{} and {}x{})", a.w, a.h, b.w, b.h));
    }
    write_grid(&out_tmp, &[vec![a, b]])?;
    for (from, to) in [(&stock_tmp, &stock_png), (&cel_tmp, &cel_png), (&out_tmp, &out)] {
        std::fs::rename(from, to).map_err(|e| format!("cannot write {}: {e}", to.display()))?;
    }
    println!("wrote {} (stock | celgl), {} and {}", out.display(), stock_png.display(), cel_png.display());
    println!("--- celgl report ---\n{}", cel_report.trim_end());
    Ok(ExitCode::SUCCESS)
}
