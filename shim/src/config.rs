//! Settings and logging for the process the shim lives in.
//!
//! Everything here runs inside someone else's program, so: no write can fail the caller (a
//! full disk or a closed stderr is ignored), no open can block (O_NONBLOCK: a FIFO or a
//! device is refused, not waited on), nothing unbounded is read (settings files are capped),
//! no symbolic link is followed to a file celgl writes, and each problem is one line on
//! stderr, once.

use celgl::settings::{messages, one_line, Layer, LogTarget, Settings, MAX_FILE_BYTES};
use std::ffi::OsStr;
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::sync::atomic::{AtomicBool, AtomicPtr, AtomicU32, Ordering};
use std::sync::{Mutex, Once};

/// The settings in force. Global because the environment and the settings files are per
/// process. Each value is leaked on purpose: [`settings`] hands out `&'static` references that
/// callers may hold across a reload, and a reload happens only when the user changed a file
/// (one `Settings`, a few hundred bytes, each time).
static CURRENT: AtomicPtr<Settings> = AtomicPtr::new(std::ptr::null_mut());
static INIT: Once = Once::new();

/// Bumped at every change of what a draw must do (a reload, a toggle): each context's
/// drawing side compares it at its next lit draw, one relaxed load. Global for the same reason.
static GENERATION: AtomicU32 = AtomicU32::new(0);

/// mode=off in the settings read at start: the state calls are then forwarded untouched
/// (free forwarding) and the model never follows them, so no later reload can turn shading
/// on correctly. Fixed at the first read.
static STARTED_OFF: AtomicBool = AtomicBool::new(false);

/// Cel-shading switched on (the default) or off by the toggle key or SIGUSR1. Off, the model
/// still follows every call, so switching back on is right at once. Global: the toggle is
/// the user's, for the whole program.
static SHADING: AtomicBool = AtomicBool::new(true);

/// SIGUSR1s received and not yet acted on: the handler only counts (async-signal-safe).
static SIGNALS: AtomicU32 = AtomicU32::new(0);

/// The files the settings came from, with what they looked like, for the reload check.
/// Taken only at swaps (with try_lock: a swap on another thread checking already is enough).
static SOURCES: Mutex<Option<Sources>> = Mutex::new(None);

/// The process's settings. Problems in them are reported once, one line each (repeated ones
/// counted, see `celgl::settings::messages`), on stderr (the user asked for something celgl
/// cannot do), and the defaults stand in.
pub fn settings() -> &'static Settings {
    let p = CURRENT.load(Ordering::Acquire);
    if !p.is_null() {
        // SAFETY: CURRENT only ever holds pointers from Box::into_raw that are never freed.
        return unsafe { &*p };
    }
    INIT.call_once(|| {
        let files = sources();
        let s = load(&files);
        STARTED_OFF.store(s.mode == celgl::settings::Mode::Off, Ordering::Release);
        *SOURCES.lock().unwrap_or_else(|e| e.into_inner()) = Some(Sources::new(files));
        CURRENT.store(Box::into_raw(Box::new(s)), Ordering::Release);
    });
    // SAFETY: as above; INIT has stored a non-null pointer before call_once returns.
    unsafe { &*CURRENT.load(Ordering::Acquire) }
}

/// Whether mode=off was set when the program started (see [`STARTED_OFF`]).
pub fn started_off() -> bool {
    settings();
    STARTED_OFF.load(Ordering::Acquire)
}

/// Whether cel-shading is switched on (the toggle).
pub fn shading() -> bool {
    SHADING.load(Ordering::Relaxed)
}

/// The generation of the settings and the toggle (see [`GENERATION`]).
#[inline]
pub fn generation() -> u32 {
    GENERATION.load(Ordering::Acquire)
}

/// Switches cel-shading off or on for the whole program (the toggle key, SIGUSR1).
pub fn toggle() {
    let on = !SHADING.fetch_xor(true, Ordering::AcqRel);
    GENERATION.fetch_add(1, Ordering::AcqRel);
    log(if on { "toggled: cel-shading on" } else { "toggled: cel-shading off (drawing as stock)" });
}

/// A settings file and its stamp (inode, size, modification time; None: absent).
struct Source {
    what: &'static str,
    path: std::path::PathBuf,
    stamp: Option<(u64, u64, i64, i64)>,
}

struct Sources {
    files: Vec<Source>,
    /// The next time the files are looked at (a few times a second at most).
    next: std::time::Instant,
}

impl Sources {
    fn new(files: Vec<Source>) -> Sources {
        Sources { files, next: std::time::Instant::now() }
    }
}

fn stamp(path: &std::path::Path) -> Option<(u64, u64, i64, i64)> {
    use std::os::unix::fs::MetadataExt;
    let m = std::fs::metadata(path).ok()?;
    Some((m.ino(), m.size(), m.mtime(), m.mtime_nsec()))
}

/// The settings files, in the order they apply: the general one and the program's own in the
/// user's config folder (`$XDG_CONFIG_HOME/celgl/`, else `~/.config/celgl/`: `celgl.conf`, then
/// `PROGRAM.conf` after the program's name), then CELGL_CONFIG_FILE. The folder's files are
/// optional: absent, they are not an error (but watched, so one created later applies).
fn sources() -> Vec<Source> {
    let mut files = Vec::new();
    if let Some(dir) = config_dir() {
        files.push(Source { what: "settings file", path: dir.join("celgl.conf"), stamp: None });
        if let Some(name) = program_name() {
            files.push(Source { what: "program settings file", path: dir.join(format!("{name}.conf")), stamp: None });
        }
    }
    if let Some(p) = std::env::var_os("CELGL_CONFIG_FILE").filter(|p| !p.is_empty()) {
        files.push(Source { what: "CELGL_CONFIG_FILE", path: p.into(), stamp: None });
    }
    for f in &mut files {
        f.stamp = stamp(&f.path);
    }
    files
}

/// `$XDG_CONFIG_HOME/celgl` (an absolute path, as the XDG rules require), else
/// `$HOME/.config/celgl`.
pub fn config_dir() -> Option<std::path::PathBuf> {
    let abs = |v: std::ffi::OsString| Some(std::path::PathBuf::from(v)).filter(|p| p.is_absolute());
    std::env::var_os("XDG_CONFIG_HOME")
        .and_then(abs)
        .or_else(|| std::env::var_os("HOME").and_then(abs).map(|h| h.join(".config")))
        .map(|d| d.join("celgl"))
}

/// The program's name for its settings file: the last part of argv[0] (what the user typed),
/// when it is a plain file name; never `celgl` (that is the general file).
fn program_name() -> Option<String> {
    let a0 = std::env::args_os().next()?;
    let base = std::path::Path::new(&a0).file_name()?.to_str()?.to_string();
    let plain = !base.is_empty() && !base.starts_with('.') && base.len() <= 200 && base != "celgl";
    plain.then_some(base)
}

/// Reads and parses the files (the general, the program's, CELGL_CONFIG_FILE) and
/// CELGL_CONFIG on top, reporting problems.
fn load(files: &[Source]) -> Settings {
    // As bytes: one non-UTF-8 item must not discard the whole variable.
    let config = std::env::var_os("CELGL_CONFIG");
    let names: Vec<String> = files.iter().map(|f| f.path.to_string_lossy().into_owned()).collect();
    let layers = files
        .iter()
        .zip(&names)
        .filter(|(f, _)| f.stamp.is_some() || f.what == "CELGL_CONFIG_FILE")
        .map(|(f, name)| Layer { what: f.what, name, bytes: read_settings_file(f.path.as_os_str()) })
        .collect();
    let (mut s, errors) = Settings::load_layers(config.as_deref().map(OsStr::as_bytes), layers);
    for line in messages(&errors) {
        say(&line);
    }
    if let Some(path) = s.ramp_image.clone() {
        match read_ramp_image(OsStr::new(&path)) {
            Ok(w) => s.ramp_weights = Some(w),
            Err(why) => say(&format!("celgl: ramp-image {}: {why}; the style's ramp is kept", one_line(&path))),
        }
    }
    s
}

/// Once a frame (at a swap, or glFinish): acts on SIGUSR1s received, and a few times a second
/// looks whether a settings file changed, reading them all again if one did. Cheap when
/// nothing happened: two atomic loads, and a clock read while reloading is on.
pub fn at_frame() {
    let s = settings();
    if SIGNALS.swap(0, Ordering::AcqRel) % 2 == 1 {
        toggle();
    }
    if !s.reload {
        return;
    }
    let Ok(mut guard) = SOURCES.try_lock() else { return };
    let Some(src) = guard.as_mut() else { return };
    let now = std::time::Instant::now();
    if now < src.next {
        return;
    }
    src.next = now + std::time::Duration::from_millis(200);
    let mut changed = false;
    for f in &mut src.files {
        let st = stamp(&f.path);
        changed |= st != f.stamp;
        f.stamp = st;
    }
    if !changed {
        return;
    }
    let mut new = load(&src.files);
    if started_off() && new.mode != celgl::settings::Mode::Off {
        say("celgl: mode=off was set when the program started; restart it to shade");
        new.mode = celgl::settings::Mode::Off;
    }
    CURRENT.store(Box::into_raw(Box::new(new)), Ordering::Release);
    GENERATION.fetch_add(1, Ordering::AcqRel);
    log("settings files changed: read again");
}

/// SIGUSR1 toggles cel-shading (for programs without a keyboard: `kill -USR1 PID`). Installed
/// once, at the first MakeCurrent, and only where the program left SIGUSR1 at its default
/// (which would end the program): a program's own use of the signal is never taken over.
pub fn install_toggle_signal() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        extern "C" fn on_usr1(_: libc::c_int) {
            SIGNALS.fetch_add(1, Ordering::AcqRel); // an atomic add: async-signal-safe
        }
        // SAFETY: sigaction with zeroed structs filled as the man page requires; the handler
        // only does an atomic add. The old disposition is read first and kept unless default.
        unsafe {
            let mut old: libc::sigaction = std::mem::zeroed();
            if libc::sigaction(libc::SIGUSR1, std::ptr::null(), &mut old) != 0 || old.sa_sigaction != libc::SIG_DFL {
                return;
            }
            let mut sa: libc::sigaction = std::mem::zeroed();
            sa.sa_sigaction = on_usr1 as extern "C" fn(libc::c_int) as usize;
            sa.sa_flags = libc::SA_RESTART;
            libc::sigemptyset(&mut sa.sa_mask);
            libc::sigaction(libc::SIGUSR1, &sa, std::ptr::null_mut());
        }
    });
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

/// What kind of file `ft` is, for messages about files that are not regular.
fn kind(ft: std::fs::FileType) -> &'static str {
    if ft.is_dir() {
        "a directory"
    } else if ft.is_fifo() {
        "a FIFO"
    } else if ft.is_char_device() {
        "a character device"
    } else if ft.is_block_device() {
        "a block device"
    } else if ft.is_socket() {
        "a socket"
    } else if ft.is_symlink() {
        "a symbolic link"
    } else {
        "not a plain file"
    }
}

/// Reads a settings file: only a regular file (a FIFO would block the host in open or read,
/// a device like /dev/zero never ends), at most `MAX_FILE_BYTES`. The kind is checked by
/// name first, so a device is not even opened, and again on the open file (fstat), so a
/// file swapped in between is caught; the open is non-blocking either way.
fn read_settings_file(path: &OsStr) -> Result<Vec<u8>, String> {
    let not_regular = |ft| format!("not a regular file ({}); ignored", kind(ft));
    let md = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if !md.is_file() {
        return Err(not_regular(md.file_type()));
    }
    let f = OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK | libc::O_CLOEXEC)
        .open(path)
        .map_err(|e| e.to_string())?;
    let md = f.metadata().map_err(|e| e.to_string())?;
    if !md.is_file() {
        return Err(not_regular(md.file_type()));
    }
    let too_big = |n: u64| format!("larger than 1 MiB ({n} bytes); ignored");
    if md.len() > MAX_FILE_BYTES {
        return Err(too_big(md.len()));
    }
    let mut buf = Vec::new();
    f.take(MAX_FILE_BYTES + 1).read_to_end(&mut buf).map_err(|e| e.to_string())?;
    if buf.len() as u64 > MAX_FILE_BYTES {
        return Err(too_big(buf.len() as u64)); // it grew while being read
    }
    Ok(buf)
}

/// The weights of a `ramp-image` PNG's first row (`celgl::ramp::image_weights`): read as a
/// settings file is (a regular file, at most 1 MiB, never blocking), at most 256 by 256
/// texels decoded.
fn read_ramp_image(path: &OsStr) -> Result<Vec<f32>, String> {
    let bytes = read_settings_file(path)?;
    let mut dec = png::Decoder::new(std::io::Cursor::new(bytes));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = dec.read_info().map_err(|e| format!("not a PNG celgl can read ({e})"))?;
    let (w, h) = (reader.info().width as usize, reader.info().height as usize);
    let max = celgl::ramp::MAX_IMAGE_TEXELS;
    if w == 0 || w > max || h == 0 || h > max {
        return Err(format!("{w}x{h} texels (valid: 1 to {max} wide and high; the first row is the ramp)"));
    }
    let mut buf = vec![0u8; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).map_err(|e| format!("not a PNG celgl can read ({e})"))?;
    let (ct, _) = reader.output_color_type();
    let row = &buf[..frame.line_size];
    let texels: Vec<[u8; 4]> = match ct {
        png::ColorType::Grayscale => row.iter().map(|&g| [g, g, g, 255]).collect(),
        png::ColorType::GrayscaleAlpha => row.chunks_exact(2).map(|c| [c[0], c[0], c[0], c[1]]).collect(),
        png::ColorType::Rgb => row.chunks_exact(3).map(|c| [c[0], c[1], c[2], 255]).collect(),
        png::ColorType::Rgba => row.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect(),
        png::ColorType::Indexed => return Err("a palette PNG the decoder did not expand".into()),
    };
    celgl::ramp::image_weights(&texels)
}

/// Opens `path` to append to or to create: never through a symbolic link (O_NOFOLLOW, and a
/// link is named as such), never blocking (O_NONBLOCK), and only a regular file. For log=.
fn open_for_append(path: &str) -> Result<File, String> {
    let link = || "is a symbolic link; not followed".to_string();
    match std::fs::symlink_metadata(path) {
        Ok(md) if md.file_type().is_symlink() => return Err(link()),
        Ok(md) if !md.is_file() => return Err(format!("is not a regular file ({})", kind(md.file_type()))),
        _ => {}
    }
    let f = OpenOptions::new()
        .create(true)
        .append(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK | libc::O_CLOEXEC)
        .open(path)
        .map_err(|e| if e.raw_os_error() == Some(libc::ELOOP) { link() } else { e.to_string() })?;
    let md = f.metadata().map_err(|e| e.to_string())?;
    if !md.is_file() {
        return Err(format!("is not a regular file ({})", kind(md.file_type())));
    }
    Ok(f)
}

/// The log file, if `log=` names one.
enum LogFile {
    /// Not opened yet: opened at the first log line.
    Unopened,
    Open(File),
    /// It could not be opened; said once on stderr, never tried again.
    Refused,
}

/// The log file's state. Global for the same reason as the settings; the mutex serialises
/// writers on several threads.
static LOG_FILE: Mutex<LogFile> = Mutex::new(LogFile::Unopened);

/// Writes one log line if logging is on; silent otherwise. Never fails the caller.
pub fn log(msg: &str) {
    match &settings().log {
        LogTarget::Off => {}
        LogTarget::Stderr => say(&format!("celgl: {}", one_line(msg))),
        LogTarget::File(path) => {
            let mut guard = LOG_FILE.lock().unwrap_or_else(|e| e.into_inner());
            if let LogFile::Unopened = *guard {
                *guard = match open_for_append(path) {
                    Ok(f) => LogFile::Open(f),
                    Err(why) => {
                        say(&format!("celgl: cannot open log file {}: {why}; logging is off", one_line(path)));
                        LogFile::Refused
                    }
                };
            }
            if let LogFile::Open(f) = &mut *guard {
                // One write per line, so lines of processes sharing the file do not interleave.
                let line = format!("celgl[{}]: {}\n", std::process::id(), one_line(msg));
                let _ = f.write_all(line.as_bytes());
            }
        }
    }
}

/// A problem with something the user asked for (a capture that cannot be written): one line
/// on stderr whether or not logging is on, and in the log file too when there is one.
pub fn problem(msg: &str) {
    say(&format!("celgl: {}", one_line(msg)));
    if matches!(settings().log, LogTarget::File(_)) {
        log(msg);
    }
}

/// Whether logging is on (to skip formatting otherwise).
pub fn logging() -> bool {
    settings().log != LogTarget::Off
}
