//! Frame capture at swap time (`capture=FILE.png`, `capture_frame=N`): the back buffer is
//! read with glReadPixels just before the program's swap, so no X screenshot is needed, and
//! written as a PNG with a report (FILE.png.txt) of what the shim did.

use crate::config;
use crate::context::with_current;
use crate::glc::*;
use crate::real::call;
use std::io::Write;
use std::sync::atomic::{AtomicU32, Ordering};

/// Swaps seen in this process. Global because a program's frames are counted across its
/// windows and threads; only ever incremented.
static FRAMES: AtomicU32 = AtomicU32::new(0);

/// Called before the real swap with the drawable's size (None: unknown, use the viewport).
/// `size` asks the window system for the drawable's size; called only for the captured frame
/// (it costs round trips to the X server).
pub fn before_swap(size: impl FnOnce() -> Option<(i32, i32)>) {
    let n = FRAMES.fetch_add(1, Ordering::Relaxed) + 1;
    let s = config::settings();
    let Some(path) = s.capture.as_deref() else {
        return;
    };
    if n != s.capture_frame {
        return;
    }
    let size = size();
    let (w, h) = size.filter(|&(w, h)| w > 0 && h > 0).unwrap_or_else(|| {
        let mut vp = [0i32; 4];
        call!(glGetIntegerv(GL_VIEWPORT, vp.as_mut_ptr()));
        (vp[0] + vp[2], vp[1] + vp[3])
    });
    if w <= 0 || h <= 0 || w > 16384 || h > 16384 {
        config::log("capture: drawable size unknown, nothing written");
        return;
    }
    let mut px = vec![0u8; w as usize * h as usize * 4];
    // Save what glReadPixels depends on, read the back buffer, put it all back.
    let mut saved = [0i32; 6];
    for (i, p) in [
        GL_READ_BUFFER,
        GL_PACK_ALIGNMENT,
        GL_PACK_ROW_LENGTH,
        GL_PACK_SKIP_ROWS,
        GL_PACK_SKIP_PIXELS,
        GL_PIXEL_PACK_BUFFER_BINDING,
    ]
    .iter()
    .enumerate()
    {
        call!(glGetIntegerv(*p, &mut saved[i]));
    }
    if saved[5] != 0 {
        call!(glBindBuffer(GL_PIXEL_PACK_BUFFER, 0));
    }
    call!(glReadBuffer(GL_BACK));
    call!(glPixelStorei(GL_PACK_ALIGNMENT, 1));
    call!(glPixelStorei(GL_PACK_ROW_LENGTH, 0));
    call!(glPixelStorei(GL_PACK_SKIP_ROWS, 0));
    call!(glPixelStorei(GL_PACK_SKIP_PIXELS, 0));
    call!(glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, px.as_mut_ptr() as *mut _));
    call!(glReadBuffer(saved[0] as u32));
    call!(glPixelStorei(GL_PACK_ALIGNMENT, saved[1]));
    call!(glPixelStorei(GL_PACK_ROW_LENGTH, saved[2]));
    call!(glPixelStorei(GL_PACK_SKIP_ROWS, saved[3]));
    call!(glPixelStorei(GL_PACK_SKIP_PIXELS, saved[4]));
    if saved[5] != 0 {
        call!(glBindBuffer(GL_PIXEL_PACK_BUFFER, saved[5] as u32));
    }
    let report = with_current(|c| {
        let st = &c.draw.stats;
        let mut r = format!(
            "frames: {n}\nsize: {w}x{h}\nmode: {:?}\nimmediate_cpu: {}\nimmediate_split: {}\nimmediate_shader: {}\nlists: {}\narrays: {}\n",
            s.mode, st.immediate_cpu, st.immediate_split, st.immediate_shader, st.lists, st.arrays
        );
        for (why, k) in &st.passed {
            r.push_str(&format!("passed: {k} ({why})\n"));
        }
        r
    })
    .unwrap_or_else(|| format!("frames: {n}\nsize: {w}x{h}\n(no context state)\n"));
    match write_png(path, w as usize, h as usize, &px) {
        Ok(()) => {
            // The report is written last: its presence tells a waiting launcher the PNG is done.
            let txt = format!("{path}.txt");
            let ok = std::fs::File::create(&txt).and_then(|mut f| f.write_all(report.as_bytes()));
            if let Err(e) = ok {
                config::log(&format!("capture: cannot write {txt}: {e}"));
            }
            config::log(&format!("captured frame {n} to {path}"));
        }
        Err(e) => config::log(&format!("capture: cannot write {path}: {e}")),
    }
}

/// Writes bottom-first RGBA rows as a top-first PNG.
fn write_png(path: &str, w: usize, h: usize, px: &[u8]) -> Result<(), String> {
    let mut flipped = Vec::with_capacity(px.len());
    for y in (0..h).rev() {
        flipped.extend_from_slice(&px[y * w * 4..(y + 1) * w * 4]);
    }
    let f = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), w as u32, h as u32);
    enc.set_color(png::ColorType::Rgba);
    enc.set_depth(png::BitDepth::Eight);
    let mut wr = enc.write_header().map_err(|e| e.to_string())?;
    wr.write_image_data(&flipped).map_err(|e| e.to_string())
}
