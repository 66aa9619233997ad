//! Frame capture at swap time (`capture=FILE.png`, `capture_frame=N`): the back buffer is
//! read with glReadPixels just before the program's swap, so no X screenshot is needed, and
//! written as a PNG with a report (FILE.png.txt) of what the shim did. Both are written to a
//! temporary file beside them and renamed into place (never through a symbolic link); a
//! failure is one line on stderr.

use crate::config;
use crate::context::with_current;
use crate::real::call;
use celgl::gl as e;
use std::fmt::Write as _;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// Swaps seen in this process. Global because a program's frames are counted across its
/// windows and threads; only ever incremented.
static FRAMES: AtomicU32 = AtomicU32::new(0);

/// Called before the real swap with the drawable's size (None: unknown, use the viewport).
/// `size` asks the window system for the drawable's size; called only for the captured frame
/// (it costs round trips to the X server).
pub fn before_swap(size: impl FnOnce() -> Option<(i32, i32)>) {
    let n = FRAMES.fetch_add(1, Ordering::Relaxed) + 1;
    let s = config::settings();
    if let Some(path) = s.report.as_deref() {
        report_at_swap(path, n);
    }
    let Some(path) = s.capture.as_deref() else {
        return;
    };
    if n != s.capture_frame {
        return;
    }
    let size = size();
    let (w, h) = size.filter(|&(w, h)| w > 0 && h > 0).unwrap_or_else(|| {
        let mut vp = [0i32; 4];
        call!(glGetIntegerv(e::VIEWPORT, vp.as_mut_ptr()));
        (vp[0] + vp[2], vp[1] + vp[3])
    });
    if w <= 0 || h <= 0 || w > 16384 || h > 16384 {
        config::problem(&format!("capture: {path}: drawable size unknown, nothing written"));
        return;
    }
    let mut px = vec![0u8; w as usize * h as usize * 4];
    {
        let _pack = crate::draw::scope::ReadBackDefaults::set();
        call!(glReadPixels(0, 0, w, h, e::RGBA, e::UNSIGNED_BYTE, px.as_mut_ptr() as *mut _));
    }
    let report = with_current(|c| {
        let st = &c.draw.stats;
        let mut r = format!(
            "frames: {n}\nsize: {w}x{h}\nmode: {:?}\nimmediate_cpu: {}\nimmediate_split: {}\nimmediate_shader: {}\nlists: {}\narrays: {}\ninked: {}\nprogram_binds: {}\n",
            s.mode,
            st.immediate_cpu,
            st.immediate_split,
            st.immediate_shader,
            st.lists,
            st.arrays,
            st.inked,
            c.draw.program_binds()
        );
        for (why, k) in &st.passed {
            r.push_str(&format!("passed: {k} ({why})\n"));
        }
        if st.own_shaders > 0 {
            r.push_str(&format!("own_shaders: {} ({})\n", st.own_shaders, celgl::plan::PassReason::ProgramShader.text()));
        }
        r
    })
    .unwrap_or_else(|| format!("frames: {n}\nsize: {w}x{h}\n(no context state)\n"));
    match write_replacing(path, |f| write_png(f, w as usize, h as usize, &px)) {
        Ok(()) => {
            // The report is written last: its presence tells a waiting launcher the PNG is done.
            let txt = format!("{path}.txt");
            match write_replacing(&txt, |f| f.write_all(report.as_bytes()).map_err(|e| e.to_string())) {
                Ok(()) => config::log(&format!("captured frame {n} to {path}")),
                Err(e) => config::problem(&format!("capture: {txt}: {e}")),
            }
        }
        Err(e) => config::problem(&format!("capture: {path}: {e}")),
    }
}

/// The swaps' times for `report=`: the intervals between swaps (the last [`KEPT`]) and when
/// the report was last written. Global because frames are counted per process; the lock is
/// taken once a swap, only while `report=` is set.
static CLOCK: Mutex<Option<FrameClock>> = Mutex::new(None);

/// Frame intervals kept for the report's median (about 18 minutes at 60 frames a second).
const KEPT: usize = 1 << 16;

struct FrameClock {
    start: Instant,
    last: Instant,
    intervals: Vec<f32>,
    next: usize,
    written: Instant,
}

/// At a swap under `report=`: the frame's interval noted, and the report rewritten when a
/// second has passed since the last time (so a program that is killed leaves a recent one).
fn report_at_swap(path: &str, n: u32) {
    let now = Instant::now();
    let mut g = CLOCK.lock().unwrap_or_else(|e| e.into_inner());
    let c = g.get_or_insert_with(|| FrameClock { start: now, last: now, intervals: Vec::new(), next: 0, written: now });
    let ms = (now - c.last).as_secs_f32() * 1000.0;
    if n > 1 {
        if c.intervals.len() < KEPT {
            c.intervals.push(ms);
        } else {
            c.intervals[c.next] = ms;
            c.next = (c.next + 1) % KEPT;
        }
    }
    c.last = now;
    if n > 1 && (now - c.written).as_secs_f32() < 1.0 {
        return;
    }
    c.written = now;
    let mut sorted = c.intervals.clone();
    sorted.sort_by(f32::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
    let mean =
        if sorted.is_empty() { 0.0 } else { sorted.iter().map(|&x| x as f64).sum::<f64>() / sorted.len() as f64 };
    let elapsed = (now - c.start).as_secs_f64();
    drop(g);
    let (stats, census) = crate::context::counts();
    let mut r = String::new();
    let w = "a String takes every write";
    writeln!(r, "frames: {n}").expect(w);
    writeln!(r, "seconds: {elapsed:.3}").expect(w);
    writeln!(r, "frame_ms_median: {median:.3}").expect(w);
    writeln!(r, "frame_ms_mean: {mean:.3}").expect(w);
    writeln!(r, "mode: {:?}", config::settings().mode).expect(w);
    writeln!(r, "shading: {}", if config::shading() { "on" } else { "toggled off" }).expect(w);
    writeln!(r, "contexts: {}", crate::context::CONTEXTS_SEEN.load(Ordering::Relaxed)).expect(w);
    writeln!(r, "threads: {}", crate::context::THREADS_SEEN.load(Ordering::Relaxed)).expect(w);
    census.lines(&mut r);
    writeln!(
        r,
        "immediate_cpu: {}\nimmediate_split: {}\nimmediate_shader: {}\nlists: {}\narrays: {}\nprogram_binds: {}",
        stats.immediate_cpu,
        stats.immediate_split,
        stats.immediate_shader,
        stats.lists,
        stats.arrays,
        stats.program_binds
    )
    .expect(w);
    for (why, k) in &stats.passed {
        writeln!(r, "passed: {k} ({why})").expect(w);
    }
    if stats.own_shaders > 0 {
        writeln!(r, "own_shaders: {} ({})", stats.own_shaders, celgl::plan::PassReason::ProgramShader.text()).expect(w);
    }
    if let Err(e) = write_replacing(path, |f| f.write_all(r.as_bytes()).map_err(|e| e.to_string())) {
        // Said once: the next attempts, a second apart, would only repeat it.
        static SAID: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
        if !SAID.swap(true, Ordering::Relaxed) {
            config::problem(&format!("report: {path}: {e}"));
        }
    }
}

/// Temporary names in this process, so that two captures never pick the same one.
/// Global because names must be unique across threads; only ever incremented.
static TEMP_COUNTER: AtomicU32 = AtomicU32::new(0);

/// Writes a file at `path` without ever writing through a symbolic link or leaving a partial
/// file under the final name: `write` fills a new temporary file in the same folder, which
/// is then renamed over `path` (rename replaces a name, it never writes through it). The
/// temporary file is created exclusively (O_EXCL | O_NOFOLLOW) under a name of this process
/// (pid, time, counter), so a file or link planted at that name makes it try another name,
/// never write through the plant. A symbolic link at `path` is refused (the user may have
/// meant its target, but a planted link must not redirect celgl's writes), and so is anything
/// else that is not a regular file.
fn write_replacing(path: &str, write: impl FnOnce(&mut File) -> Result<(), String>) -> Result<(), String> {
    let target = Path::new(path);
    match std::fs::symlink_metadata(target) {
        Ok(md) if md.file_type().is_symlink() => return Err("is a symbolic link; not followed, nothing written".into()),
        Ok(md) if !md.is_file() => return Err("exists and is not a regular file; nothing written".into()),
        _ => {}
    }
    let name = target.file_name().ok_or_else(|| "names no file; nothing written".to_string())?;
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.subsec_nanos());
    let mut last = String::new();
    for _ in 0..8 {
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        let k = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        tmp_name.push(format!(".celgl-{}-{nanos:x}-{k}.tmp", std::process::id()));
        let tmp = dir.join(tmp_name);
        let mut f = match OpenOptions::new()
            .write(true)
            .create_new(true)
            .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC)
            .open(&tmp)
        {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                last = e.to_string();
                continue;
            }
            Err(e) => return Err(format!("cannot create a file in {}: {e}", dir.display())),
        };
        let done = write(&mut f).and_then(|()| std::fs::rename(&tmp, target).map_err(|e| e.to_string()));
        if done.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        return done;
    }
    Err(format!("no free temporary name in {}: {last}", dir.display()))
}

/// Writes bottom-first RGBA rows as a top-first PNG.
fn write_png(f: &mut File, w: usize, h: usize, px: &[u8]) -> Result<(), String> {
    let mut flipped = Vec::with_capacity(px.len());
    for y in (0..h).rev() {
        flipped.extend_from_slice(&px[y * w * 4..(y + 1) * w * 4]);
    }
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), w as u32, h as u32);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    let mut wr = enc.write_header().map_err(|e| e.to_string())?;
    wr.write_image_data(&flipped).map_err(|e| e.to_string())?;
    // Finish explicitly: errors of the last writes must not be lost in a drop.
    wr.finish().map_err(|e| e.to_string())
}
