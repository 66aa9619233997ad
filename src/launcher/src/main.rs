//! The celgl launcher: runs programs with the shim preloaded, and renders the demo.

mod bench;
mod demo;
mod elf;
mod image;
mod procs;
mod snap;

use celgl::settings::{Settings, KEYS};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

const HELP: &str = "\
celgl: cel-shade unmodified legacy OpenGL 1.x programs

USAGE:
  celgl run [--set KEY=VALUE]... -- PROGRAM [ARGS...]
      Run PROGRAM with libcelgl_shim.so preloaded (prepended to any LD_PRELOAD) and the
      settings passed on in CELGL_CONFIG (after any CELGL_CONFIG already set).
  celgl snap [--frame N] [--out FILE.png] [--timeout S] [--no-same-seed] [--set KEY=VALUE]...
             -- PROGRAM [ARGS...]
      Run PROGRAM twice, stock and cel-shaded, on $DISPLAY or a private Xvfb; capture frame N
      (default 10) from inside the shim at swap time; write both side by side to FILE.png
      (default celgl-snap.png), each alone to FILE.stock.png / FILE.cel.png, and print the
      shim's report (frames seen, draws shaded by kind, draws passed through and why).
      Both runs see the same clock and pid at start (libcelgl_sameseed.so, preloaded too): the
      wall clock stands still at 2023-11-14 22:13:20 UTC for the first 64 reads and 2 s, then
      runs; the program's own getpid calls answer 4198400. So a scene seeded from them (the
      xscreensaver hacks) is the same in both frames. --no-same-seed: the real clock and pid.
      An output name that is a symbolic link is refused; the files are written beside it and
      renamed into place. The program runs in its own process group: when snap ends, however
      it ends (Ctrl-C, SIGTERM, even SIGKILL), the program, whatever it forked, and Xvfb end.
  celgl demo [--out FILE.png] [--size N] [--set KEY=VALUE]...
      Render built-in scenes offscreen (OSMesa) with the stock driver and under celgl and
      write them side by side into FILE.png (default celgl-demo.png). Needs a C compiler
      and the OSMesa development files (libosmesa6-dev).
  celgl bench [--quick] [--out-dir DIR]
      Time scripts/bench/bench.c scenes stock and in every mode (off, vertex, pixel, split,
      auto), measure the bands' accuracy against the exact sphere, and glxgears FPS; write
      DIR/bench.md, DIR/bench.svg and DIR/accuracy.png (default bench-results/). Needs a C
      compiler, libosmesa6-dev, Xvfb.
  celgl bench --accuracy [--check]
      Only the accuracy table; with --check, exit 1 when a mode misses its floor by more
      than 10%, draws a pixel off the ramp, or flickers on a static scene.
  celgl settings
      List the settings.
  celgl --help | -h
      This text.

ENVIRONMENT:
  CELGL_CONFIG       comma-separated KEY=VALUE settings, read by the shim
  CELGL_CONFIG_FILE  a file of KEY=VALUE lines (# comments), read first
  CELGL_SHIM         path of libcelgl_shim.so (default: next to this program); every command
                     refuses a path with a space or a colon, which LD_PRELOAD cannot carry
";

fn settings_text() -> String {
    let mut s = String::from("SETTINGS (KEY=VALUE):\n");
    for (k, d) in KEYS {
        s.push_str(&format!("  {k:<10} {d}\n"));
    }
    s
}

/// The shim next to this executable, or CELGL_SHIM; refused when the dynamic loader could not
/// preload it from there.
pub fn shim_path() -> Result<PathBuf, String> {
    let p = match std::env::var_os("CELGL_SHIM") {
        Some(p) => PathBuf::from(p),
        None => {
            let exe = std::env::current_exe().map_err(|e| format!("cannot find this program's path: {e}"))?;
            exe.with_file_name("libcelgl_shim.so")
        }
    };
    preloadable(&p)?;
    if !p.exists() {
        return Err(if std::env::var_os("CELGL_SHIM").is_some() {
            format!("CELGL_SHIM names {}, which does not exist", p.display())
        } else {
            format!("{} not found (build with `cargo build --release`, or set CELGL_SHIM)", p.display())
        });
    }
    Ok(p)
}

/// The shim for running `prog`: [`shim_path`] for a 64-bit program (or a script, whose
/// interpreter is taken to be the machine's own class), the 32-bit shim for a 32-bit one.
pub fn shim_for(prog: &str) -> Result<PathBuf, String> {
    let file = elf::resolve(prog);
    if file.as_deref().and_then(elf::class) != Some(32) {
        return shim_path();
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this program's path: {e}"))?;
    let tried = elf::shim32_candidates(&exe);
    let p = tried.iter().find(|p| p.exists()).ok_or_else(|| {
        format!(
            "{prog} is a 32-bit program and the 32-bit shim is not built (looked for {}); build it with              `rustup target add i686-unknown-linux-gnu && cargo build --release --target i686-unknown-linux-gnu              -p celgl_shim -p celgl-sameseed` (needs gcc-multilib), or set CELGL_SHIM32",
            tried.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        )
    })?;
    preloadable(p)?;
    Ok(p.clone())
}

/// The dynamic loader splits LD_PRELOAD on spaces and colons, so a shim whose path has one is
/// never loaded and the program would run unshaded without a word: refuse instead.
fn preloadable(p: &Path) -> Result<(), String> {
    use std::os::unix::ffi::OsStrExt;
    if p.as_os_str().as_bytes().iter().any(|&b| b == b' ' || b == b':') {
        return Err(format!(
            "the shim's path '{}' has a space or a colon, where LD_PRELOAD splits, so it would not be preloaded; \
             install celgl under a path without them, or set CELGL_SHIM to a copy of libcelgl_shim.so there",
            p.display()
        ));
    }
    Ok(())
}

/// Checks one `--set` value against the settings parser, so that a mistake is reported
/// before the program starts.
fn check_set(kv: &str) -> Result<String, String> {
    if kv.trim().is_empty() {
        return Err("--set needs KEY=VALUE".into());
    }
    let mut errors = Vec::new();
    Settings::default().apply_list(kv, &mut errors);
    match errors.first() {
        // The error's Display starts "celgl: " (for the shim's log lines); main adds its own.
        Some(e) => Err(e.what.clone()),
        None => Ok(kv.to_string()),
    }
}

/// Takes the `--set KEY=VALUE` and `--set=KEY=VALUE` options before `--`, each checked.
fn take_sets(args: &mut Vec<String>) -> Result<Vec<String>, String> {
    let mut sets = Vec::new();
    let mut i = 0;
    while i < args.len() {
        if args[i] == "--" {
            break;
        }
        if args[i] == "--set" {
            let kv = args.get(i + 1).ok_or("--set needs KEY=VALUE")?;
            sets.push(check_set(kv)?);
            args.drain(i..i + 2);
        } else if let Some(kv) = args[i].strip_prefix("--set=") {
            sets.push(check_set(kv)?);
            args.remove(i);
        } else {
            i += 1;
        }
    }
    Ok(sets)
}

/// `libcelgl_sameseed.so` (src/sameseed/), which `snap` preloads into both runs so that they
/// see the same wall clock and pid at start: beside the shim, else beside this executable.
pub fn sameseed_path(shim: &Path) -> Result<PathBuf, String> {
    const NAME: &str = "libcelgl_sameseed.so";
    let exe = std::env::current_exe().map(|e| e.with_file_name(NAME));
    let p = [Ok(shim.with_file_name(NAME)), exe].into_iter().flatten().find(|p| p.exists()).ok_or_else(|| {
        format!(
            "{NAME} not found beside {} (build with `cargo build --release`), \
             or pass --no-same-seed to let the two runs seed their scenes as they like",
            shim.display()
        )
    })?;
    preloadable(&p)?;
    Ok(p)
}

/// The environment for a preloaded child: LD_PRELOAD with `libs` (the shim, and for `snap` the
/// same-seed library) first, CELGL_CONFIG with the --set values appended.
pub fn preload_env(libs: &[&Path], sets: &[String]) -> Vec<(String, String)> {
    let mut preload = libs.iter().map(|l| l.display().to_string()).collect::<Vec<_>>().join(":");
    if let Ok(old) = std::env::var("LD_PRELOAD") {
        if !old.is_empty() {
            preload = format!("{preload}:{old}");
        }
    }
    let mut config: Vec<String> = std::env::var("CELGL_CONFIG").ok().filter(|c| !c.is_empty()).into_iter().collect();
    config.extend(sets.iter().cloned());
    vec![("LD_PRELOAD".into(), preload), ("CELGL_CONFIG".into(), config.join(","))]
}

fn run(mut args: Vec<String>) -> Result<ExitCode, String> {
    let sets = take_sets(&mut args)?;
    let Some(dd) = args.iter().position(|a| a == "--") else {
        return Err("usage: celgl run [--set KEY=VALUE]... -- PROGRAM [ARGS...]".into());
    };
    if let Some(extra) = args[..dd].first() {
        return Err(format!("unexpected argument '{extra}' before --"));
    }
    let prog = args.get(dd + 1).ok_or("no PROGRAM after --")?;
    let shim = shim_for(prog)?;
    let err = Command::new(prog).args(&args[dd + 2..]).envs(preload_env(&[&shim], &sets)).exec();
    Err(format!("cannot run {prog}: {err}"))
}

fn main() -> ExitCode {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    if args.is_empty() {
        eprint!("{HELP}");
        return ExitCode::from(2);
    }
    let cmd = args.remove(0);
    let result = match cmd.as_str() {
        // Not a user command: the helper `celgl snap` starts (see procs.rs).
        procs::WATCHDOG => return procs::run_watchdog(),
        "-h" | "--help" | "help" => {
            print!("{HELP}\n{}", settings_text());
            Ok(ExitCode::SUCCESS)
        }
        "settings" => {
            print!("{}", settings_text());
            Ok(ExitCode::SUCCESS)
        }
        "run" => run(args),
        "demo" => take_sets(&mut args).and_then(|sets| demo::demo(args, &sets)),
        "snap" => take_sets(&mut args).and_then(|sets| snap::snap(args, &sets)),
        "bench" => bench::bench(args),
        other => Err(format!("unknown command '{other}' (valid: run, snap, demo, bench, settings, --help)")),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("celgl: {e}");
            // Stopped by a signal: the conventional 128 + its number.
            procs::caught().map_or(ExitCode::from(2), |sig| ExitCode::from(128 + sig as u8))
        }
    }
}
