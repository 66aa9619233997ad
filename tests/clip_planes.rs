//! A user clip plane clips celgl's draws exactly as it clips stock ones. The toon program
//! writes gl_ClipVertex only while the model says a clip plane is on (GLSL 1.20 clips against
//! the planes through it alone), so this checks the model follows the enable on every path:
//! the analytic sphere of scene `lights` under glOrtho(-1.2, 1.2), clip plane 0 keeping
//! x >= 0.1, drawn in immediate mode, from a display list and from arrays, in every mode.
//!
//! Needs gcc, libosmesa6-dev, libglu1-mesa-dev, and `cargo build --release`.

mod common;

use common::*;

const N: usize = 96;

/// The eye-space x of pixel column `px`'s centre (the modelview is the identity).
fn x_of(px: usize) -> f64 {
    -1.2 + 2.4 * (px as f64 + 0.5) / N as f64
}

#[test]
fn a_clip_plane_clips_every_path_as_stock() {
    let pixel = 2.4 / N as f64;
    let mut bad = Vec::new();
    for draw in ["immediate", "list", "arrays"] {
        let env = [("SCENE_LIGHTS", "dir"), ("SCENE_DRAW", draw), ("SCENE_CLIP", "1")];
        let drawn = |img: &Image, x: usize, y: usize| img.px(x, y)[3] != 0;
        let stock = render("lights", N, N, None, &env).image;
        let unclipped = render("lights", N, N, None, &env[..2]).image;
        // The plane does clip stock: nothing left of it (beyond the pixel on the line), and
        // the sphere there without it.
        let mut cut = 0;
        for y in 0..N {
            for x in 0..N {
                if x_of(x) < 0.1 - pixel {
                    assert!(!drawn(&stock, x, y), "{draw}: stock drew ({x}, {y}) left of the plane");
                    cut += drawn(&unclipped, x, y) as usize;
                }
            }
        }
        assert!(cut > 1000, "{draw}: the plane removes {cut} sphere pixels");
        for cfg in ["", "mode=split", "mode=vertex", "mode=pixel", "immediate=program"] {
            let cel = render("lights", N, N, Some(cfg), &env).image;
            // The same pixels covered, but for those on the line (x within one pixel of 0.1),
            // where the two rasterisations of the clipped edge may round differently.
            let mut wrong = 0;
            for y in 0..N {
                for x in 0..N {
                    if drawn(&cel, x, y) != drawn(&stock, x, y) && (x_of(x) - 0.1).abs() > pixel {
                        wrong += 1;
                    }
                }
            }
            if wrong != 0 {
                bad.push(format!("{draw} [{cfg}]: {wrong} pixels covered differently from stock"));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}
