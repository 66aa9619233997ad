//! `celgl view [MODEL.obj]`: the model read (and checked) first, before any window, so a bad
//! file is one line and exit code 1 with no display at all; then the viewer runs itself
//! (`celgl __view-window`) with libcelgl_shim.so preloaded, so that the shim shades what it
//! draws: celgl's own client. The settings the keys switch live in a file of their own
//! (CELGL_CONFIG_FILE for the window process), rewritten at each key, which the shim reads.

mod gl;
mod live;
mod window;

use crate::cli::ViewArgs;
use crate::{preload_env, shim_path};
use celgl_launcher::model::{self, Model, Source};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// The hidden subcommand of the window process.
pub const WINDOW_CMD: &str = "__view-window";

/// `--keys 3:m,10:s`: keys pressed at frames, as (frame, key) pairs.
#[derive(Debug, Clone)]
pub struct KeyScript(pub Vec<(u64, String)>);

pub fn parse_script(s: &str) -> Result<KeyScript, String> {
    s.split(',')
        .filter(|i| !i.trim().is_empty())
        .map(|item| {
            let (f, k) = item.split_once(':').ok_or_else(|| format!("'{item}' is not FRAME:KEY"))?;
            let f: u64 = f.trim().parse().map_err(|_| format!("'{f}' in '{item}' is not a frame number"))?;
            let k = k.trim().to_ascii_lowercase();
            if !window::SCRIPT_KEYS.contains(&k.as_str()) {
                return Err(format!("'{k}' in '{item}' is not a key (valid: {})", window::SCRIPT_KEYS.join(", ")));
            }
            Ok((f, k))
        })
        .collect::<Result<Vec<_>, String>>()
        .map(KeyScript)
}

/// Reads the model the arguments name (the built-in one without), with progress on stderr.
fn load(args: &ViewArgs) -> Result<Model, model::LoadError> {
    match &args.model {
        Some(p) => model::load(&Source::File(p), args.crease, true),
        None => model::load(&model::builtin(), args.crease, true),
    }
}

/// KEY=VALUE items of a comma list (CELGL_CONFIG) or of a settings file's lines.
fn items(text: &str, sep: char) -> impl Iterator<Item = (&str, &str)> {
    text.split(sep).filter_map(|l| {
        let l = l.trim();
        if l.is_empty() || l.starts_with('#') {
            return None;
        }
        l.split_once('=').map(|(k, v)| (k.trim(), v.trim()))
    })
}

/// `celgl view`: checks the model, then runs the window process under the shim and waits.
pub fn view(args: ViewArgs) -> Result<ExitCode, String> {
    let t0 = std::time::Instant::now();
    let m = match load(&args) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("celgl: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    eprintln!(
        "celgl view: {} read: {} triangle{}, {} material{}, {} ({:.2} s)",
        m.name,
        m.triangles,
        if m.triangles == 1 { "" } else { "s" },
        m.groups.len(),
        if m.groups.len() == 1 { "" } else { "s" },
        if m.computed_normals > 0 {
            format!("normals computed for {} (crease {}°)", m.computed_normals, args.crease)
        } else {
            "normals from the file".into()
        },
        t0.elapsed().as_secs_f64()
    );
    drop(m);
    let shim = shim_path()?;

    // The settings: the viewer's keys in its own file (after the user's file's lines, which it
    // copies), everything else in CELGL_CONFIG as `celgl run` passes it.
    let managed = live::managed();
    let mut file = String::new();
    if let Some(user) = std::env::var_os("CELGL_CONFIG_FILE").filter(|v| !v.is_empty()) {
        let text = std::fs::read_to_string(&user).map_err(|e| {
            format!("CELGL_CONFIG_FILE names {}, which cannot be read: {e}", Path::new(&user).display())
        })?;
        file.push_str(&format!("# from {}\n{text}\n", Path::new(&user).display()));
    }
    let inherited = std::env::var("CELGL_CONFIG").unwrap_or_default();
    let mut env_items = Vec::new();
    file.push_str("# celgl view: the settings its keys switch\n");
    for (k, v) in items(&inherited, ',').chain(args.sets.set.iter().flat_map(|s| items(s, ','))) {
        if managed.contains(&k) {
            file.push_str(&format!("{k}={v}\n"));
        } else {
            env_items.push(format!("{k}={v}"));
        }
    }
    let dir = tempfile::Builder::new()
        .prefix("celgl-view-")
        .tempdir()
        .map_err(|e| format!("cannot make a temporary folder: {e}"))?;
    let settings = dir.path().join("settings.conf");
    std::fs::write(&settings, &file).map_err(|e| format!("cannot write {}: {e}", settings.display()))?;

    let exe = std::env::current_exe().map_err(|e| format!("cannot find this program's path: {e}"))?;
    // The window process gets the same arguments (after `view`).
    let rest: Vec<String> = std::env::args().skip_while(|a| a != "view").skip(1).collect();
    let mut env = preload_env(&[&shim], &[]);
    // CELGL_CONFIG as built here: the inherited items less the managed ones, then --set's.
    env.retain(|(k, _)| k != "CELGL_CONFIG");
    let spawn = |extra: &[(&str, String)], config: String| -> Result<std::process::Child, String> {
        let mut cmd = Command::new(&exe);
        cmd.arg(WINDOW_CMD)
            .args(&rest)
            .envs(env.clone())
            .env("CELGL_CONFIG", config)
            .env("CELGL_CONFIG_FILE", &settings)
            .envs(extra.iter().map(|(k, v)| (k, v)));
        // Killed with the launcher, however it ends.
        crate::procs::dying_with_us(&mut cmd, libc::SIGTERM);
        cmd.spawn().map_err(|e| format!("cannot run {}: {e}", exe.display()))
    };
    let code = |st: std::io::Result<std::process::ExitStatus>| match st.ok().and_then(|s| s.code()) {
        Some(c) => ExitCode::from(c.clamp(0, 255) as u8),
        None => ExitCode::from(2),
    };
    if !args.split {
        return Ok(code(spawn(&[], env_items.join(","))?.wait()));
    }
    // Split: the stock window on the left, pinned to mode=off (CELGL_CONFIG wins over the
    // file the keys write), capturing to FILE.stock.png where a capture is asked for; the
    // cel-shaded window on the right takes the input and writes its camera for the other.
    let camera = dir.path().join("camera.txt").display().to_string();
    let stock_items: Vec<String> = env_items
        .iter()
        .map(|i| match i.split_once('=') {
            Some(("capture", f)) => format!("capture={}.stock.png", f.strip_suffix(".png").unwrap_or(f)),
            _ => i.clone(),
        })
        .chain(["mode=off".to_string()])
        .collect();
    let mut stock = spawn(
        &[("CELGL_VIEW_ROLE", "follow".into()), ("CELGL_VIEW_CAMERA", camera.clone()), ("CELGL_VIEW_AT", "0,0".into())],
        stock_items.join(","),
    )?;
    let cel = spawn(
        &[
            ("CELGL_VIEW_ROLE", "lead".into()),
            ("CELGL_VIEW_CAMERA", camera),
            ("CELGL_VIEW_AT", format!("{},0", args.size.0 + 8)),
        ],
        env_items.join(","),
    );
    let st = match cel {
        Ok(mut c) => c.wait(),
        Err(e) => Err(std::io::Error::other(e)),
    };
    // With --frames both stop by themselves; otherwise the stock side ends with the other.
    if args.frames.is_none() {
        // SAFETY: kill(2) on the pid of a child this process started and has not waited for.
        unsafe { libc::kill(stock.id() as libc::pid_t, libc::SIGTERM) };
    }
    let _ = stock.wait();
    Ok(code(st))
}

/// The window process: the model read again (it is a new process), then the window.
pub fn window(args: ViewArgs) -> Result<ExitCode, String> {
    let m = match load(&args) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("celgl: {e}");
            return Ok(ExitCode::from(1));
        }
    };
    let settings = std::env::var_os("CELGL_CONFIG_FILE").map(PathBuf::from);
    window::run(args, m, settings)
}

/// [`window`], with a panic in the window stack (a library winit needs missing, say) turned
/// into one line instead of a backtrace.
pub fn window_guarded(args: ViewArgs) -> Result<ExitCode, String> {
    use std::sync::{Arc, Mutex};
    let message = Arc::new(Mutex::new(String::new()));
    let m = message.clone();
    std::panic::set_hook(Box::new(move |info| {
        let text = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic".into());
        if let Ok(mut g) = m.lock() {
            *g = text;
        }
    }));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| window(args)));
    let _ = std::panic::take_hook();
    r.unwrap_or_else(|_| {
        let text = message.lock().map(|g| g.clone()).unwrap_or_default();
        Err(format!("the viewer failed: {}", text.lines().next().unwrap_or("")))
    })
}
