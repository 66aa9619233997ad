//! The launcher's arguments, parsed with clap (derive): one subcommand per command, `--help`
//! per command, errors that name the argument, and shell completions (`celgl completions`).

use crate::check_set;
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// The overview printed after the top-level `--help`: what each command does in full.
pub const OVERVIEW: &str = "\
COMMANDS IN DETAIL:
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
  celgl doctor [--seconds S] [--set KEY=VALUE]... -- PROGRAM [ARGS...]
      Run PROGRAM for S seconds (default 5) stock, then S seconds cel-shaded, on $DISPLAY or
      a private Xvfb, and print what GL it used (contexts, threads, immediate mode, lists,
      arrays; texturing, blending, fog, colour material, two-sided, flat, its own shaders,
      lights), what celgl shaded by path, what it passed through and why, and the frame time
      (median and mean of the swaps) against stock.
  celgl view [MODEL.obj] [--crease DEG] [--size WxH] [--split] [--frames N] [--set KEY=VALUE]...
      Show MODEL.obj (default: the built-in torus knot) in a window, drawn in legacy immediate
      mode compiled into display lists, with the shim preloaded so that it does the shading.
      The model is read before any window opens: a missing, empty, truncated or malformed OBJ
      or MTL is reported in one line naming the file and the line, exit code 1. Mouse: left
      drag orbits, right drag pans, the wheel zooms. Keys: s style, m mode, Up/Down threshold,
      o outline (where the shim has it), r reset the view, q or Escape quit. The settings
      the keys switch are written to a file the shim reads (CELGL_CONFIG_FILE). --split: a
      stock window beside the cel-shaded one, following its view.
  celgl demo [--out FILE.png] [--size N] [--set KEY=VALUE]...
      Render built-in scenes offscreen (OSMesa) with the stock driver and under celgl and
      write them side by side into FILE.png (default celgl-demo.png). Needs a C compiler
      and the OSMesa development files (libosmesa6-dev).
  celgl bench [--quick] [--out-dir DIR]
      Time scripts/bench/bench.c scenes stock and in every mode (off, vertex, pixel, split,
      auto, smooth), measure the bands' accuracy against the exact sphere, and glxgears FPS; write
      DIR/bench.md, DIR/bench.svg and DIR/accuracy.png (default bench-results/). Needs a C
      compiler, libosmesa6-dev, Xvfb.
  celgl bench --accuracy [--check]
      Only the accuracy table; with --check, exit 1 when a mode misses its floor by more
      than 10% (smooth: more than half the per-pixel floor on the 8x16 sphere, or more than
      it on the 32x64 one), draws a pixel off the ramp, or flickers on a static scene.
  celgl settings
      List the settings.
  celgl completions SHELL
      Print a completion script for SHELL (bash, zsh, fish, elvish, powershell).

ENVIRONMENT:
  CELGL_CONFIG       comma-separated KEY=VALUE settings, read by the shim
  CELGL_CONFIG_FILE  a file of KEY=VALUE lines (# comments), read first
  CELGL_SHIM         path of libcelgl_shim.so (default: next to this program); every command
                     refuses a path with a space or a colon, which LD_PRELOAD cannot carry
";

/// celgl: cel-shade unmodified legacy OpenGL 1.x programs
#[derive(Parser, Debug)]
#[command(name = "celgl", arg_required_else_help = true, disable_version_flag = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Cmd,
}

#[derive(Subcommand, Debug)]
pub enum Cmd {
    /// Run PROGRAM with libcelgl_shim.so preloaded and the settings in CELGL_CONFIG
    Run(RunArgs),
    /// Run PROGRAM stock and cel-shaded, capture frame N of each, write them side by side
    Snap(SnapArgs),
    /// Run PROGRAM stock then cel-shaded and report what GL it used and what celgl did
    Doctor(DoctorArgs),
    /// Show an OBJ model in a window, cel-shaded by the shim, with live switches
    View(ViewArgs),
    /// Render the built-in offscreen scenes stock and under celgl into one image
    Demo(DemoArgs),
    /// Time the benchmark scenes in every mode and measure the bands' accuracy
    Bench(BenchArgs),
    /// List the settings
    Settings,
    /// Print a shell completion script
    Completions {
        /// The shell to complete for
        shell: clap_complete::Shell,
    },
}

/// The window side of `celgl view` (`celgl __view-window ARGS`), run with the shim preloaded;
/// not a user command, so parsed apart (and absent from help and completions).
#[derive(Parser, Debug)]
#[command(name = "celgl __view-window")]
pub struct WindowCli {
    #[command(flatten)]
    pub args: ViewArgs,
}

/// `--set KEY=VALUE`, repeatable, each checked against the settings parser.
#[derive(Args, Debug, Clone, Default)]
pub struct Sets {
    /// A setting for the shim (see `celgl settings`); repeatable
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = check_set)]
    pub set: Vec<String>,
}

#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    pub sets: Sets,
    /// Print which shim, settings files and values would apply, and run nothing
    #[arg(long)]
    pub dry_run: bool,
    /// The program and its arguments, after --
    #[arg(last = true, required = true, value_name = "PROGRAM [ARGS]")]
    pub program: Vec<String>,
}

#[derive(Args, Debug)]
pub struct SnapArgs {
    /// Which swap to capture, from 1
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
    pub frame: u32,
    /// The side-by-side image; FILE.stock.png and FILE.cel.png are written beside it
    #[arg(long, value_name = "FILE.png", default_value = "celgl-snap.png")]
    pub out: PathBuf,
    /// Seconds each run may take to reach the frame
    #[arg(long, value_name = "S", default_value_t = 60)]
    pub timeout: u64,
    /// Let both runs see the real clock and pid (by default both see the same clock and pid
    /// at start, from libcelgl_sameseed.so)
    #[arg(long)]
    pub no_same_seed: bool,
    #[command(flatten)]
    pub sets: Sets,
    /// The program and its arguments, after --
    #[arg(last = true, required = true, value_name = "PROGRAM [ARGS]")]
    pub program: Vec<String>,
}

#[derive(Args, Debug)]
pub struct DoctorArgs {
    /// Seconds each run lasts, 0.5..=600
    #[arg(long, value_name = "S", default_value_t = 5.0, value_parser = seconds)]
    pub seconds: f64,
    #[command(flatten)]
    pub sets: Sets,
    /// The program and its arguments, after --
    #[arg(last = true, required = true, value_name = "PROGRAM [ARGS]")]
    pub program: Vec<String>,
}

#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    /// The model (Wavefront OBJ, with its MTL materials); default: the built-in torus knot
    pub model: Option<PathBuf>,
    /// Crease angle in degrees for the normals computed when the model has none: faces
    /// meeting at a sharper angle keep a hard edge (0..=180)
    #[arg(long, value_name = "DEG", default_value_t = 60.0, value_parser = crease_angle)]
    pub crease: f32,
    /// Window size
    #[arg(long, value_name = "WxH", default_value = "800x600", value_parser = window_size)]
    pub size: (u32, u32),
    /// Two windows side by side: stock (left) and cel-shaded (right, which takes the mouse and
    /// keys; the stock one follows its view)
    #[arg(long)]
    pub split: bool,
    /// No key legend drawn in the window's corner
    #[arg(long)]
    pub no_legend: bool,
    /// Quit after N frames (for scripted runs and tests)
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub frames: Option<u64>,
    /// At least MS milliseconds per frame (a frame-rate cap; scripted runs use it to give the
    /// shim time to see a key's settings)
    #[arg(long, value_name = "MS", value_parser = clap::value_parser!(u64).range(1..=10_000))]
    pub frame_ms: Option<u64>,
    /// Keys pressed at given frames, as FRAME:KEY,... (keys: s, m, o, l, r, up, down), as if
    /// typed; for scripted runs and tests
    #[arg(long, value_name = "FRAME:KEY,...", value_parser = crate::view::parse_script)]
    pub keys: Option<crate::view::KeyScript>,
    #[command(flatten)]
    pub sets: Sets,
}

#[derive(Args, Debug)]
pub struct DemoArgs {
    /// The output image
    #[arg(long, value_name = "FILE.png", default_value = "celgl-demo.png")]
    pub out: PathBuf,
    /// Width and height of each scene, 16..2048
    #[arg(long, value_name = "N", default_value_t = 256, value_parser = clap::value_parser!(u32).range(16..=2048))]
    pub size: u32,
    /// The style gallery instead: the test sphere in every style, one image
    #[arg(long)]
    pub styles: bool,
    #[command(flatten)]
    pub sets: Sets,
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Fewer repetitions, no glxgears
    #[arg(long)]
    pub quick: bool,
    /// Only the accuracy table
    #[arg(long)]
    pub accuracy: bool,
    /// With --accuracy: exit 1 when a mode misses its floor
    #[arg(long)]
    pub check: bool,
    /// Only the style table (each style's cost against stock lighting)
    #[arg(long)]
    pub styles: bool,
    /// Only the style rows whose label contains this (repeatable; e.g. --style gooch)
    #[arg(long = "style", value_name = "LABEL")]
    pub style: Vec<String>,
    /// Only the timing of the scenes whose label contains this (repeatable; e.g. --scene fill),
    /// with the fastest frame and the CPU time per frame too, written to scenes.md
    #[arg(long = "scene", value_name = "LABEL")]
    pub scene: Vec<String>,
    /// With --scene: only stock and this variant (repeatable: off, vertex, pixel, split, auto, smooth)
    #[arg(long = "variant", value_name = "NAME", requires = "scene")]
    pub variant: Vec<String>,
    /// Repetitions (default 5, 2 with --quick)
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..=99))]
    pub reps: Option<u16>,
    /// Where bench.md, bench.svg and accuracy.png go
    #[arg(long, value_name = "DIR", default_value = "bench-results")]
    pub out_dir: PathBuf,
}

fn seconds(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if (0.5..=600.0).contains(&v) => Ok(v),
        _ => Err(format!("'{s}' is not a number of seconds from 0.5 to 600")),
    }
}

fn crease_angle(s: &str) -> Result<f32, String> {
    let a: f32 = s.trim().parse().map_err(|_| format!("'{s}' is not a number of degrees"))?;
    if !(0.0..=180.0).contains(&a) {
        return Err(format!("{a} is outside 0..=180 degrees"));
    }
    Ok(a)
}

fn window_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("'{s}' is not WIDTHxHEIGHT with each 16..=8192 (such as 800x600)");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}
