//! Settings and logging for the process the shim lives in.

use celgl::settings::{LogTarget, Settings};
use std::io::Write;
use std::sync::{Mutex, OnceLock};

/// The settings, read once from the environment. Global because the environment is per
/// process; immutable once read.
static SETTINGS: OnceLock<Settings> = OnceLock::new();

/// The process's settings. Problems in them are reported once, one line each, on stderr
/// (the user asked for something celgl cannot do), and the defaults stand in.
pub fn settings() -> &'static Settings {
    SETTINGS.get_or_init(|| {
        let config = std::env::var("CELGL_CONFIG").ok();
        let file = std::env::var("CELGL_CONFIG_FILE").ok();
        let (s, errors) = Settings::load(config.as_deref(), file.as_deref());
        for e in errors {
            say(&e.to_string());
        }
        s
    })
}

/// Writes one line on stderr, in one write, ignoring failure (stderr may be closed, full, or
/// a pipe nobody reads; none of that is the program's problem). Never panics, unlike
/// `eprintln!`.
pub fn say(line: &str) {
    let mut buf = String::with_capacity(line.len() + 1);
    buf.push_str(line);
    buf.push('\n');
    let _ = std::io::stderr().lock().write_all(buf.as_bytes());
}

/// The open log file, if `log=` names one. Global for the same reason as the settings; the
/// mutex serialises writers on several threads.
static LOG_FILE: Mutex<Option<std::fs::File>> = Mutex::new(None);

/// Writes one log line if logging is on; silent otherwise. Never fails the caller.
pub fn log(msg: &str) {
    match &settings().log {
        LogTarget::Off => {}
        LogTarget::Stderr => {
            say(&format!("celgl: {msg}"));
        }
        LogTarget::File(path) => {
            let Ok(mut guard) = LOG_FILE.lock() else {
                return;
            };
            if guard.is_none() {
                *guard = std::fs::OpenOptions::new().create(true).append(true).open(path).ok();
            }
            if let Some(f) = guard.as_mut() {
                let _ = writeln!(f, "celgl[{}]: {msg}", std::process::id());
            }
        }
    }
}

/// Whether logging is on (to skip formatting otherwise).
pub fn logging() -> bool {
    settings().log != LogTarget::Off
}
