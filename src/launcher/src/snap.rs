//! `celgl snap`: runs a program twice (stock, then cel-shaded) on a display (a private Xvfb
//! when there is none), captures frame N from inside the shim at swap time, and writes the
//! two frames side by side with the shim's reports.

use crate::image::{read_png, write_grid};
use crate::procs::{catch_stop_signals, check_stop, end_group, own_group_dying_with_us, Group, Watchdog};
use crate::{preload_env, sameseed_path};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

/// A private X server in its own process group, stopped on drop (and by the watchdog, when
/// there is one, if the launcher dies).
pub struct Xvfb<'w> {
    child: Child,
    pub display: String,
    watchdog: Option<&'w Watchdog>,
}

impl<'w> Xvfb<'w> {
    /// Starts Xvfb on a display number it picks itself (-displayfd), so concurrent starts
    /// never race for the same number, and returns once it has accepted a client (an X11
    /// connection set-up answered "success"). A server that does not, in 5 s, is ended and
    /// another started (3 in all).
    pub fn start(watchdog: Option<&'w Watchdog>) -> Result<Xvfb<'w>, String> {
        Self::start_screen(watchdog, "1280x1024x24")
    }

    /// As `start`, with the screen's WIDTHxHEIGHTxDEPTH.
    pub fn start_screen(watchdog: Option<&'w Watchdog>, screen: &str) -> Result<Xvfb<'w>, String> {
        let mut last = String::new();
        for _ in 0..3 {
            let x = Self::spawn(watchdog, screen)?;
            match x.wait_ready(Duration::from_secs(5)) {
                Ok(()) => return Ok(x),
                // Dropping x ends it.
                Err(e) => last = e,
            }
        }
        Err(format!("Xvfb started 3 times, but never accepted a client: {last}"))
    }

    fn spawn(watchdog: Option<&'w Watchdog>, screen: &str) -> Result<Xvfb<'w>, String> {
        use std::io::BufRead;
        let mut cmd = Command::new("Xvfb");
        // -noreset: the readiness probe is a client too; without it the server would reset
        // when the probe (or a program run before the next) disconnects.
        cmd.args(["-displayfd", "1", "-screen", "0", screen, "-nolisten", "tcp", "-noreset"])
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::null());
        // SIGTERM lets Xvfb remove its lock and socket.
        own_group_dying_with_us(&mut cmd, libc::SIGTERM);
        let child = cmd.spawn().map_err(|e| format!("cannot start Xvfb (apt-get install xvfb): {e}"))?;
        if let Some(w) = watchdog {
            w.watch(child.id());
        }
        let mut x = Xvfb { child, display: String::new(), watchdog };
        let mut line = String::new();
        let read = x.child.stdout.take().map(|out| std::io::BufReader::new(out).read_line(&mut line));
        match (read, line.trim().parse::<u32>()) {
            (Some(Ok(_)), Ok(n)) => {
                x.display = format!(":{n}");
                Ok(x)
            }
            // Dropping x ends it.
            _ => Err("Xvfb did not start (no display number from -displayfd)".into()),
        }
    }

    fn wait_ready(&self, limit: Duration) -> Result<(), String> {
        celgl_launcher::x11::wait_ready(&self.display, limit)
    }
}

impl Drop for Xvfb<'_> {
    fn drop(&mut self) {
        // SIGTERM, then SIGKILL only if it does not stop in 3 s.
        end_group(&mut self.child, Duration::from_secs(3));
        if let Some(w) = self.watchdog {
            w.unwatch(self.child.id());
        }
    }
}

/// Starts `prog` on `display` with `preload` and the settings `sets`, in its own process group
/// that ends with the launcher (and with the returned group when it is dropped); its output
/// goes nowhere, its stdin is not the terminal's.
pub fn spawn_preloaded<'w>(
    watchdog: &'w Watchdog,
    preload: &[&Path],
    prog: &str,
    args: &[String],
    display: &str,
    sets: &[String],
) -> Result<Group<'w>, String> {
    let mut cmd = Command::new(prog);
    cmd.args(args)
        .env("DISPLAY", display)
        .envs(preload_env(preload, sets))
        // Not in the terminal's foreground group: it must not read from the terminal.
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit());
    own_group_dying_with_us(&mut cmd, libc::SIGKILL);
    Group::spawn(&mut cmd, watchdog, Duration::from_secs(2)).map_err(|e| format!("cannot run {prog}: {e}"))
}

/// Runs `prog` with `preload` (the shim first) and the capture settings, in its own process
/// group, until the capture report appears (or the timeout, or a stop signal), then ends the group. Returns
/// the report text.
#[allow(clippy::too_many_arguments)]
pub fn capture(
    watchdog: &Watchdog,
    preload: &[&Path],
    prog: &str,
    args: &[String],
    display: &str,
    sets: &[String],
    png: &Path,
    frame: u32,
    timeout: Duration,
) -> Result<String, String> {
    check_stop()?;
    let mut sets = sets.to_vec();
    sets.push(format!("capture={}", png.display()));
    sets.push(format!("capture_frame={frame}"));
    let report = PathBuf::from(format!("{}.txt", png.display()));
    let _ = std::fs::remove_file(&report);
    let mut group = spawn_preloaded(watchdog, preload, prog, args, display, &sets)?;
    let t0 = Instant::now();
    loop {
        check_stop()?;
        if report.exists() {
            std::thread::sleep(Duration::from_millis(50));
            return std::fs::read_to_string(&report).map_err(|e| e.to_string());
        }
        if let Ok(Some(st)) = group.child.try_wait() {
            return Err(format!("{prog} exited ({st}) before frame {frame}"));
        }
        if t0.elapsed() > timeout {
            return Err(format!("{prog} did not reach frame {frame} in {}s", timeout.as_secs()));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    // Dropping the group ends the program and whatever it forked.
}

pub fn snap(args: crate::cli::SnapArgs) -> Result<ExitCode, String> {
    let (out, frame, timeout, same_seed, sets) =
        (args.out, args.frame, args.timeout, !args.no_same_seed, &args.sets.set[..]);
    let (prog, pargs) = args.program.split_first().ok_or("no PROGRAM after --")?;
    let (prog, pargs) = (prog.clone(), pargs.to_vec());
    // Before anything starts: a shim that cannot be preloaded is refused.
    let shim = crate::shim_for(&prog)?;
    // Both runs see the same wall clock and pid at start, so that a program seeding its scene
    // from them (the xscreensaver hacks: gettimeofday and getpid) draws the same scene twice.
    let sameseed = if same_seed { Some(sameseed_path(&shim)?) } else { None };
    let preload: Vec<&Path> = std::iter::once(shim.as_path()).chain(sameseed.as_deref()).collect();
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
    // From here on a stop signal ends what was started (the guards' Drop) before exiting;
    // the watchdog, dropped last, covers the launcher's own death.
    catch_stop_signals();
    let watchdog = Watchdog::start()?;
    watchdog.remove_on_death(work.path());
    let _xvfb;
    let display = match std::env::var("DISPLAY").ok().filter(|d| !d.is_empty()) {
        Some(d) => d,
        None => {
            let x = Xvfb::start(Some(&watchdog))?;
            let d = x.display.clone();
            _xvfb = x;
            d
        }
    };
    let t = Duration::from_secs(timeout);
    let mut stock_sets = sets.to_vec();
    stock_sets.push("mode=off".into());
    let _stock_report = capture(&watchdog, &preload, &prog, &pargs, &display, &stock_sets, &stock_tmp, frame, t)?;
    let cel_report = capture(&watchdog, &preload, &prog, &pargs, &display, sets, &cel_tmp, frame, t)?;
    let a = read_png(&stock_tmp)?;
    let b = read_png(&cel_tmp)?;
    if (a.w, a.h) != (b.w, b.h) {
        return Err(format!("the two frames differ in size ({}x{} and {}x{})", a.w, a.h, b.w, b.h));
    }
    write_grid(&out_tmp, &[vec![a, b]])?;
    check_stop()?;
    for (from, to) in [(&stock_tmp, &stock_png), (&cel_tmp, &cel_png), (&out_tmp, &out)] {
        std::fs::rename(from, to).map_err(|e| format!("cannot write {}: {e}", to.display()))?;
    }
    println!("wrote {} (stock | celgl), {} and {}", out.display(), stock_png.display(), cel_png.display());
    println!("--- celgl report ---\n{}", cel_report.trim_end());
    Ok(ExitCode::SUCCESS)
}
