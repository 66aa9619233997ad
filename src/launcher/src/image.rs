//! RGBA images read back from GL (bottom row first) and written as PNG (top row first).

use std::path::Path;

/// An RGBA8 image, rows bottom to top as glReadPixels returns them.
pub struct Rgba {
    pub w: usize,
    pub h: usize,
    pub data: Vec<u8>,
}

impl Rgba {
    /// Reads a raw W*H*4 file.
    pub fn read_raw(path: &Path, w: usize, h: usize) -> Result<Rgba, String> {
        let data = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        if data.len() != w * h * 4 {
            return Err(format!("{}: {} bytes, expected {}", path.display(), data.len(), w * h * 4));
        }
        Ok(Rgba { w, h, data })
    }
}

/// Writes a grid of equally sized images (rows of columns) as one opaque PNG, with a gap.
pub fn write_grid(path: &Path, grid: &[Vec<Rgba>]) -> Result<(), String> {
    let gap = 4;
    let (cw, ch) = (grid[0][0].w, grid[0][0].h);
    let cols = grid.iter().map(|r| r.len()).max().unwrap_or(1);
    let (w, h) = (cols * cw + (cols - 1) * gap, grid.len() * ch + (grid.len() - 1) * gap);
    let mut out = vec![255u8; w * h * 3];
    for (r, row) in grid.iter().enumerate() {
        for (c, img) in row.iter().enumerate() {
            for y in 0..ch {
                let src_y = ch - 1 - y; // flip to top-first
                for x in 0..cw {
                    let s = &img.data[(src_y * cw + x) * 4..][..4];
                    let (ox, oy) = (c * (cw + gap) + x, r * (ch + gap) + y);
                    let d = &mut out[(oy * w + ox) * 3..][..3];
                    // Composite over a dark grey so transparent background reads as such.
                    let a = s[3] as u32;
                    for k in 0..3 {
                        d[k] = ((s[k] as u32 * a + 40 * (255 - a)) / 255) as u8;
                    }
                }
            }
        }
    }
    let file = std::fs::File::create(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut wr = enc.write_header().map_err(|e| e.to_string())?;
    wr.write_image_data(&out).map_err(|e| e.to_string())
}

/// Reads an 8-bit RGBA or RGB PNG into an image (rows stored bottom first like GL's).
pub fn read_png(path: &Path) -> Result<Rgba, String> {
    let f = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut dec = png::Decoder::new(std::io::BufReader::new(f));
    dec.set_transformations(png::Transformations::EXPAND);
    let mut r = dec.read_info().map_err(|e| format!("{}: {e}", path.display()))?;
    let mut buf = vec![0; r.output_buffer_size()];
    let info = r.next_frame(&mut buf).map_err(|e| format!("{}: {e}", path.display()))?;
    let (w, h) = (info.width as usize, info.height as usize);
    let ch = match info.color_type {
        png::ColorType::Rgba => 4,
        png::ColorType::Rgb => 3,
        other => return Err(format!("{}: unsupported PNG colour type {other:?}", path.display())),
    };
    let mut data = vec![0u8; w * h * 4];
    for y in 0..h {
        for x in 0..w {
            let s = &buf[((h - 1 - y) * w + x) * ch..][..ch];
            let d = &mut data[(y * w + x) * 4..][..4];
            d[..3].copy_from_slice(&s[..3]);
            d[3] = if ch == 4 { s[3] } else { 255 };
        }
    }
    Ok(Rgba { w, h, data })
}
