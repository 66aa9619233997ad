//! The celgl launcher: runs programs with the shim preloaded, and renders the demo.

mod bench;
mod cli;
mod demo;
mod doctor;
mod elf;
mod image;
mod procs;
mod snap;
mod view;

use celgl::settings::{Settings, KEYS};
use cli::Cmd;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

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
pub(crate) fn check_set(kv: &str) -> Result<String, String> {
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

fn run(args: cli::RunArgs) -> Result<ExitCode, String> {
    let (prog, rest) = args.program.split_first().ok_or("no PROGRAM after --")?;
    let shim = shim_for(prog)?;
    let err = Command::new(prog).args(rest).envs(preload_env(&[&shim], &args.sets.set)).exec();
    Err(format!("cannot run {prog}: {err}"))
}

/// The user commands, for pointing at their `--help`.
const KNOWN: &[&str] = &["run", "snap", "doctor", "view", "demo", "bench", "settings", "completions"];

/// The arguments, parsed; help and clap's errors printed here. A usage error is one line,
/// "celgl: ...", naming the argument, with exit code 2 as every refusal of the launcher.
fn parse_args() -> Result<cli::Cli, ExitCode> {
    use clap::error::ErrorKind;
    use clap::{CommandFactory, FromArgMatches};
    let overview = format!("{}\n{}", cli::OVERVIEW, settings_text());
    let cmd = cli::Cli::command().after_long_help(overview.clone()).after_help(overview);
    let e = match cmd.try_get_matches().and_then(|m| cli::Cli::from_arg_matches(&m)) {
        Ok(c) => return Ok(c),
        Err(e) => e,
    };
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let _ = e.print();
            Err(ExitCode::SUCCESS)
        }
        // `celgl` alone: the help, on stderr, exit code 2.
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = e.print();
            Err(ExitCode::from(2))
        }
        _ => {
            // The first line and the indented ones after it (the arguments it names).
            let text = e.render().to_string();
            let mut lines = text.lines();
            let first = lines.next().unwrap_or("invalid arguments");
            let mut msg = first.strip_prefix("error: ").unwrap_or(first).to_string();
            for l in lines.take_while(|l| l.starts_with("  ") && !l.trim_start().starts_with("tip:")) {
                msg.push(' ');
                msg.push_str(l.trim());
            }
            let cmd = std::env::args().nth(1).filter(|a| !a.starts_with('-') && KNOWN.contains(&a.as_str()));
            let help = cmd.map_or("celgl --help".to_string(), |c| format!("celgl {c} --help"));
            eprintln!("celgl: {msg} (see {help})");
            Err(ExitCode::from(2))
        }
    }
}

fn main() -> ExitCode {
    // Not a user command: the helper `celgl snap` starts (see procs.rs).
    if std::env::args().nth(1).as_deref() == Some(procs::WATCHDOG) {
        return procs::run_watchdog();
    }
    // Not a user command either: the window process `celgl view` starts.
    if std::env::args().nth(1).as_deref() == Some(view::WINDOW_CMD) {
        use clap::Parser;
        let args = match cli::WindowCli::try_parse_from(std::env::args().skip(1)) {
            Ok(a) => a.args,
            Err(e) => {
                eprintln!("celgl: {}", e.render().to_string().lines().next().unwrap_or("bad arguments"));
                return ExitCode::from(2);
            }
        };
        return match view::window_guarded(args) {
            Ok(code) => code,
            Err(e) => {
                eprintln!("celgl: {e}");
                ExitCode::from(2)
            }
        };
    }
    let cli = match parse_args() {
        Ok(c) => c,
        Err(code) => return code,
    };
    let result = match cli.command {
        Cmd::Settings => {
            print!("{}", settings_text());
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Completions { shell } => {
            use clap::CommandFactory;
            clap_complete::generate(shell, &mut cli::Cli::command(), "celgl", &mut std::io::stdout());
            Ok(ExitCode::SUCCESS)
        }
        Cmd::Run(a) => run(a),
        Cmd::Demo(a) => demo::demo(a),
        Cmd::Snap(a) => snap::snap(a),
        Cmd::Bench(a) => bench::bench(a),
        Cmd::Doctor(a) => doctor::doctor(a),
        Cmd::View(a) => view::view(a),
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
