//! Settings and logging for the process the shim lives in.
//!
//! Everything here runs inside someone else's program, so: no write can fail the caller (a
//! full disk or a closed stderr is ignored), no open can block (O_NONBLOCK: a FIFO or a
//! device is refused, not waited on), nothing unbounded is read (settings files are capped),
//! no symbolic link is followed to a file celgl writes, and each problem is one line on
//! stderr, once.

use celgl::settings::{messages, one_line, LogTarget, Settings, MAX_FILE_BYTES};
use std::ffi::OsStr;
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::os::unix::ffi::OsStrExt;
use std::os::unix::fs::{FileTypeExt, OpenOptionsExt};
use std::sync::{Mutex, OnceLock};

/// The settings, read once from the environment. Global because the environment is per
/// process; immutable once read.
static SETTINGS: OnceLock<Settings> = OnceLock::new();

/// The process's settings. Problems in them are reported once, one line each (repeated ones
/// counted, see `celgl::settings::messages`), on stderr (the user asked for something celgl
/// cannot do), and the defaults stand in.
pub fn settings() -> &'static Settings {
    SETTINGS.get_or_init(|| {
        // As bytes: one non-UTF-8 item must not discard the whole variable.
        let config = std::env::var_os("CELGL_CONFIG");
        let file = std::env::var_os("CELGL_CONFIG_FILE").filter(|p| !p.is_empty());
        let name = file.as_deref().map(|p| p.to_string_lossy());
        let file = match (&file, &name) {
            (Some(p), Some(n)) => Some((n.as_ref(), read_settings_file(p))),
            _ => None,
        };
        let (mut s, errors) = Settings::load(config.as_deref().map(OsStr::as_bytes), file);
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
