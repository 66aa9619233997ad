//! Ink outlines (`outline=N`): on the analytic sphere under glOrtho (the sphere_dir sphere:
//! radius 1 in a [-1.2, 1.2] view, so its silhouette is the circle of radius W/2.4 pixels
//! about the centre), drawn from immediate mode (split, CPU ramp and program paths), a display
//! list, client arrays and buffer objects, the ink pixels lie in a ring outside the true
//! silhouette no wider than the set width (plus the margins derived below), none lies inside
//! it, and every direction has ink (the ring is closed). Unlit geometry, lit lines and points,
//! and two-sided lighting get none; the program's state reads back as it set it; outline=0
//! draws what celgl draws without the setting.

mod common;

use common::{render, Image, LAT};

const W: usize = 240;
/// The silhouette's radius in pixels: the unit sphere in a view 2.4 wide.
const R: f64 = W as f64 / 2.4;
/// A colour the toon bands of the scene never make (the material is orange, the background
/// black).
const INK: [u8; 4] = [0, 255, 0, 255];

fn config(extra: &str, outline: u32) -> String {
    format!("outline={outline},outline_color=00FF00{extra}")
}

/// Pixel centre's distance from the image centre, and its angle.
fn polar(x: usize, y: usize) -> (f64, f64) {
    let (dx, dy) = (x as f64 + 0.5 - W as f64 / 2.0, y as f64 + 0.5 - W as f64 / 2.0);
    (dx.hypot(dy), dy.atan2(dx))
}

struct Ring {
    ink: usize,
    inside: usize,
    outside: usize,
    open_bins: usize,
    min_d: f64,
    max_d: f64,
}

/// Checks the ink of `img` against the circle: the tessellation puts the polygonal
/// silhouette at most `sag` = R (1 - cos(pi / 2 LAT)) inside the circle (the silhouette runs
/// along meridians, LAT segments over half a turn, vertices on the circle); a line of width
/// 2N centred on it covers pixel centres at most N from its centre line across it, so never
/// further than N outside the circle; a covered pixel's centre may lie up to half a pixel
/// diagonal (sqrt(2)/2) beyond the covered region's edge in either direction. Inside, the
/// line's hidden half loses the depth test to the front surface, which is nearer everywhere
/// inside the polygon, so no ink lies further in than the polygon's edge less that margin.
/// Pixels whose centre lies in the corners (|x| or |y| > 1.05 in scene units) hold the
/// scene's lit lines and points and are checked apart.
fn ring(img: &Image, n: u32) -> Ring {
    let sag = R * (1.0 - (std::f64::consts::PI / (2.0 * LAT as f64)).cos());
    let margin = std::f64::consts::SQRT_2 / 2.0;
    let (lo, hi) = (R - sag - margin, R + n as f64 + margin);
    let bins = 360;
    let mut hit = vec![false; bins];
    let mut r = Ring { ink: 0, inside: 0, outside: 0, open_bins: 0, min_d: f64::MAX, max_d: 0.0 };
    for y in 0..img.h {
        for x in 0..img.w {
            if img.px(x, y) != INK {
                continue;
            }
            let (d, a) = polar(x, y);
            r.ink += 1;
            r.min_d = r.min_d.min(d);
            r.max_d = r.max_d.max(d);
            if d < lo {
                r.inside += 1;
            } else if d > hi {
                r.outside += 1;
            }
            let b = ((a + std::f64::consts::PI) / std::f64::consts::TAU * bins as f64) as usize;
            hit[b.min(bins - 1)] = true;
        }
    }
    r.open_bins = hit.iter().filter(|&&h| !h).count();
    r
}

fn save(name: &str, img: &Image) {
    img.save_png(&common::artifact_dir().join(format!("ink-{name}.png")));
}

/// The ring is where it must be, closed, and the image inside the polygonal silhouette (less
/// the margin) is what celgl draws without outlines.
fn check_sphere(name: &str, base: &str, env: &[(&str, &str)], n: u32) {
    let inked = render("ink_sphere", W, W, Some(&config(base, n)), env);
    let plain = render("ink_sphere", W, W, Some(&format!("outline=0{base}")), env);
    save(name, &inked.image);
    let r = ring(&inked.image, n);
    println!(
        "{name}: {} ink pixels, {} inside, {} outside, {} of 360 directions without ink, d in [{:.2}, {:.2}] (R = {R})",
        r.ink, r.inside, r.outside, r.open_bins, r.min_d, r.max_d
    );
    assert!(r.ink > 0, "{name}: no ink at all");
    assert_eq!(r.inside, 0, "{name}: ink inside the silhouette (d from {:.2})", r.min_d);
    assert_eq!(r.outside, 0, "{name}: ink further out than the width (d to {:.2})", r.max_d);
    assert_eq!(r.open_bins, 0, "{name}: the ring is open in {} directions", r.open_bins);
    // Nothing else changed: every pixel that is not ink is as without outlines, but for
    // pixels the ink covers (the ring) and the lines' and points' corners, which must match
    // too (no ink on lines and points).
    let mut changed = 0;
    for y in 0..W {
        for x in 0..W {
            let (a, b) = (inked.image.px(x, y), plain.image.px(x, y));
            if a != b && a != INK {
                changed += 1;
            }
        }
    }
    assert_eq!(changed, 0, "{name}: {changed} pixels changed that are not ink");
    assert_eq!(inked.stdout, plain.stdout, "{name}: the program's state as it reads it back");
}

#[test]
fn immediate_mode_split_path_outlines_the_silhouette() {
    check_sphere("immediate-auto", "", &[("SCENE_DRAW", "immediate")], 2);
}

#[test]
fn immediate_mode_cpu_ramp_and_program_paths_outline_the_silhouette() {
    check_sphere("immediate-vertex", ",mode=vertex", &[("SCENE_DRAW", "immediate")], 2);
    check_sphere("immediate-pixel", ",mode=pixel", &[("SCENE_DRAW", "immediate")], 2);
    // immediate=program: the toon program per vertex under auto (its vertices kept for the ink).
    check_sphere("immediate-program", ",immediate=program", &[("SCENE_DRAW", "immediate")], 2);
}

#[test]
fn display_lists_are_outlined_by_calling_them_again() {
    check_sphere("list", "", &[("SCENE_DRAW", "list")], 2);
    check_sphere("list-3", "", &[("SCENE_DRAW", "list")], 3);
    // A list that scales the modelview itself: called again from the first call's matrix.
    check_sphere("list-scaled", "", &[("SCENE_DRAW", "list_scaled")], 2);
}

#[test]
fn arrays_and_buffers_are_outlined() {
    check_sphere("arrays", "", &[("SCENE_DRAW", "arrays")], 2);
    check_sphere("vbo", "", &[("SCENE_DRAW", "vbo")], 2);
}

#[test]
fn the_hull_method_outlines_lists_and_arrays_within_the_same_bounds() {
    for draw in ["list", "list_scaled", "arrays", "vbo"] {
        check_sphere(&format!("hull-{draw}"), ",outline-method=hull", &[("SCENE_DRAW", draw)], 2);
    }
    // Immediate mode keeps lines under the hull setting (its normals are not kept).
    check_sphere("hull-immediate", ",outline-method=hull", &[("SCENE_DRAW", "immediate")], 2);
}

#[test]
fn the_program_reads_back_its_own_state() {
    for draw in ["immediate", "list", "list_scaled", "arrays", "vbo"] {
        let stock = render("ink_sphere", W, W, None, &[("SCENE_DRAW", draw)]);
        assert!(stock.stdout.starts_with("state "), "{}", stock.stdout);
        for method in ["lines", "hull"] {
            let set = config(&format!(",outline-method={method}"), 2);
            let inked = render("ink_sphere", W, W, Some(&set), &[("SCENE_DRAW", draw)]);
            assert_eq!(inked.stdout, stock.stdout, "{draw} {method}");
        }
    }
}

#[test]
fn unlit_geometry_and_two_sided_lighting_get_no_ink() {
    // Unlit: celgl passes it through, ink or not: the stock image.
    let stock = render("unlit", W, W, None, &[]);
    let inked = render("unlit", W, W, Some(&config("", 2)), &[]);
    assert_eq!(inked.image.diff_count(&stock.image), 0, "unlit geometry changed");
    // Two-sided lighting (an open surface whose back faces show): no ink, the image of
    // outline=0.
    for mode in ["auto", "vertex", "pixel"] {
        let plain = render("two_sided", W, W, Some(&format!("outline=0,mode={mode}")), &[]);
        let inked = render("two_sided", W, W, Some(&config(&format!(",mode={mode}"), 2)), &[]);
        assert_eq!(inked.image.diff_count(&plain.image), 0, "two-sided lighting got ink ({mode})");
    }
}

#[test]
fn outline_off_draws_as_without_the_setting() {
    for scene in ["sphere_dir", "list_rotated", "arrays_sphere", "two_lights"] {
        let default = render(scene, W, W, Some("mode=auto"), &[]);
        let off = render(scene, W, W, Some("outline=0,outline_color=00FF00"), &[]);
        assert_eq!(off.image, default.image, "{scene}");
    }
}
