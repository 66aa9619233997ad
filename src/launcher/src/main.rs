//! The celgl launcher: runs programs with the shim preloaded, and renders the demo.

mod bench;
mod demo;
mod image;
mod snap;

use celgl::settings::{Settings, KEYS};
use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{Command, ExitCode};

const HELP: &str = "\
celgl: cel-shade unmodified legacy OpenGL 1.x programs

USAGE:
  celgl run [--set KEY=VALUE]... -- PROGRAM [ARGS...]
      Run PROGRAM with libcelgl_shim.so preloaded (prepended to any LD_PRELOAD) and the
      settings passed on in CELGL_CONFIG (after any CELGL_CONFIG already set).
  celgl snap [--frame N] [--out FILE.png] [--timeout S] [--set KEY=VALUE]... -- PROGRAM [ARGS...]
      Run PROGRAM twice, stock and cel-shaded, on $DISPLAY or a private Xvfb; capture frame N
      (default 10) from inside the shim at swap time; write both side by side to FILE.png
      (default celgl-snap.png), each alone to FILE.stock.png / FILE.cel.png, and print the
      shim's report (frames seen, draws shaded by kind, draws passed through and why).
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
  CELGL_SHIM         path of libcelgl_shim.so (default: next to this program)
";

fn settings_text() -> String {
    let mut s = String::from("SETTINGS (KEY=VALUE):\n");
    for (k, d) in KEYS {
        s.push_str(&format!("  {k:<10} {d}\n"));
    }
    s
}

/// The shim next to this executable, or CELGL_SHIM.
pub fn shim_path() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("CELGL_SHIM") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this program's path: {e}"))?;
    let p = exe.with_file_name("libcelgl_shim.so");
    if p.exists() {
        Ok(p)
    } else {
        Err(format!("{} not found (build with `cargo build --release`, or set CELGL_SHIM)", p.display()))
    }
}

/// Parses `--set KEY=VALUE` options, checking each against the settings parser so that a
/// mistake is reported before the program starts.
fn take_sets(args: &mut Vec<String>) -> Result<Vec<String>, String> {
    let mut sets = Vec::new();
    let mut i = 0;
    while i < args.len() {
        if args[i] == "--" {
            break;
        }
        if args[i] == "--set" {
            let kv = args.get(i + 1).cloned().ok_or("--set needs KEY=VALUE")?;
            let mut errors = Vec::new();
            Settings::default().apply_list(&kv, &mut errors);
            if let Some(e) = errors.first() {
                return Err(e.to_string());
            }
            sets.push(kv);
            args.drain(i..i + 2);
        } else if let Some(kv) = args[i].strip_prefix("--set=") {
            sets.push(kv.to_string());
            args.remove(i);
        } else {
            i += 1;
        }
    }
    Ok(sets)
}

/// The environment for a preloaded child: LD_PRELOAD with the shim first, CELGL_CONFIG with
/// the --set values appended.
pub fn preload_env(shim: &std::path::Path, sets: &[String]) -> Vec<(String, String)> {
    let mut preload = shim.display().to_string();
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
    let shim = shim_path()?;
    let err = Command::new(prog).args(&args[dd + 2..]).envs(preload_env(&shim, &sets)).exec();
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
            ExitCode::from(2)
        }
    }
}
