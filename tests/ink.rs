//! Ink outlines (`outline=N`): on the analytic sphere under glOrtho (the sphere_dir sphere:
//! radius 1 in a [-1.2, 1.2] view, so its silhouette is the circle of radius W/2.4 pixels
//! about the centre), drawn from immediate mode (split, CPU ramp and program paths), a display
//! list, client arrays and buffer objects, the ink pixels lie in a ring outside the true
//! silhouette no wider than the set width (plus the margins derived below), none lies inside
//! it, and every direction has ink (the ring is closed). Unlit geometry and lit lines and
//! points get none; two-sided lighting gets the open surface's border and folds instead of the
//! back faces; the program's state reads back as it set it; outline=0 draws what celgl draws
//! without the setting.

mod common;

use common::{render, Image, Xvfb, LAT};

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
    // Every setting taken (an unknown value would be named on stderr, and the default used).
    assert!(!inked.stderr.contains("celgl"), "{name}: {}", inked.stderr);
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
    check_sphere("immediate-auto", ",outline-method=lines", &[("SCENE_DRAW", "immediate")], 2);
    // mode=smooth: the triangles refined before they are split; the ink from the program's own.
    check_sphere("immediate-smooth", ",outline-method=lines,mode=smooth", &[("SCENE_DRAW", "immediate")], 2);
}

#[test]
fn immediate_mode_cpu_ramp_and_program_paths_outline_the_silhouette() {
    check_sphere("immediate-vertex", ",outline-method=lines,mode=vertex", &[("SCENE_DRAW", "immediate")], 2);
    check_sphere("immediate-pixel", ",outline-method=lines,mode=pixel", &[("SCENE_DRAW", "immediate")], 2);
    // immediate=program: the toon program per vertex under auto (its vertices kept for the ink).
    check_sphere("immediate-program", ",outline-method=lines,immediate=program", &[("SCENE_DRAW", "immediate")], 2);
}

/// A driver without GLSL (GL 1.5 through MESA_GL_VERSION_OVERRIDE: no ink program) gets the
/// classic fixed-function outline on immediate mode, split path (auto, split, smooth) and CPU
/// ramp (vertex): the same ring bounds, the lit lines and points without ink, and the
/// program's state (lighting, texturing, fog, colour material, depth function, current
/// colour, line width, polygon mode, culling) read back as it set it.
#[test]
fn without_glsl_immediate_mode_gets_the_fixed_function_outline() {
    let env = [("SCENE_DRAW", "immediate"), ("MESA_GL_VERSION_OVERRIDE", "1.5")];
    for mode in ["auto", "split", "smooth", "vertex"] {
        check_sphere(&format!("gl15-{mode}"), &format!(",outline-method=lines,mode={mode}"), &env, 2);
    }
    check_sphere("gl15-vertex-3", ",outline-method=lines,mode=vertex", &env, 3);
}

/// Without GLSL (GL 1.5) lists and arrays are drawn stock, and outlined all the same by the
/// fixed-function outline: the list called again, the arrays drawn again, under its state. The
/// same ring bounds; the corners' lit lines (an array draw) and points (a list) get no ink,
/// and the program's state reads back as it set it.
#[test]
fn without_glsl_lists_and_arrays_get_the_fixed_function_outline() {
    for draw in ["list", "list_scaled", "arrays", "vbo"] {
        let env = [("SCENE_DRAW", draw), ("MESA_GL_VERSION_OVERRIDE", "1.5")];
        check_sphere(&format!("gl15-{draw}"), ",outline-method=lines", &env, 2);
    }
    let env = [("SCENE_DRAW", "list"), ("MESA_GL_VERSION_OVERRIDE", "1.5")];
    check_sphere("gl15-list-3-hull", ",outline-method=hull", &env, 3);
}

#[test]
fn display_lists_are_outlined_by_calling_them_again() {
    check_sphere("list", ",outline-method=lines", &[("SCENE_DRAW", "list")], 2);
    check_sphere("list-3", ",outline-method=lines", &[("SCENE_DRAW", "list")], 3);
    // A list that scales the modelview itself: called again from the first call's matrix.
    check_sphere("list-scaled", ",outline-method=lines", &[("SCENE_DRAW", "list_scaled")], 2);
}

#[test]
fn arrays_and_buffers_are_outlined() {
    check_sphere("arrays", ",outline-method=lines", &[("SCENE_DRAW", "arrays")], 2);
    check_sphere("vbo", ",outline-method=lines", &[("SCENE_DRAW", "vbo")], 2);
}

#[test]
fn the_hull_method_outlines_lists_and_arrays_within_the_same_bounds() {
    for draw in ["list", "list_scaled", "arrays", "vbo"] {
        check_sphere(&format!("hull-{draw}"), ",outline-method=hull", &[("SCENE_DRAW", draw)], 2);
    }
    // Immediate mode keeps lines under the hull setting (its normals are not kept).
    check_sphere("hull-immediate", ",outline-method=hull", &[("SCENE_DRAW", "immediate")], 2);
}

/// `outline-method=edges`: the silhouette edges found on the CPU (from immediate mode's
/// triangles, a list's recorded runs, the vertices an array draw read), drawn as the same
/// wide lines without drawing the geometry again: the same ring bounds on every path, with
/// and without GLSL.
#[test]
fn the_edges_method_outlines_the_silhouette_within_the_same_bounds() {
    let set = ",outline-method=edges";
    for draw in ["list", "list_scaled", "arrays", "vbo"] {
        check_sphere(&format!("edges-{draw}"), set, &[("SCENE_DRAW", draw)], 2);
    }
    for mode in ["auto", "vertex", "pixel", "smooth"] {
        check_sphere(
            &format!("edges-immediate-{mode}"),
            &format!("{set},mode={mode}"),
            &[("SCENE_DRAW", "immediate")],
            2,
        );
    }
    check_sphere("edges-list-3", set, &[("SCENE_DRAW", "list")], 3);
    // Positions celgl does not read back (half floats): the draw is outlined by drawing it
    // again, as `lines` does (before: no outline).
    check_sphere("edges-arrays-half", set, &[("SCENE_DRAW", "arrays_half")], 2);
    for draw in ["immediate", "list", "arrays"] {
        let env = [("SCENE_DRAW", draw), ("MESA_GL_VERSION_OVERRIDE", "1.5")];
        check_sphere(&format!("edges-gl15-{draw}"), set, &env, 2);
    }
}

/// A two-sided primitive (an open surface, outlined along its border) then two-sided lighting
/// switched off and a one-sided primitive, nothing between them that draws the pending
/// batch: the first keeps its own outline, as where a glPushMatrix/glPopMatrix between them
/// draws it first (before, under `edges`, the one-sided primitive's silhouette lines took
/// the whole pending surface over: no ink on the quad).
#[test]
fn a_two_sided_surface_keeps_its_outline_when_one_sided_primitives_follow() {
    let left = |img: &Image| (0..W * W).filter(|&i| i % W < W / 2 && img.px(i % W, i / W) == INK).count();
    for method in ["edges", "lines"] {
        let set = config(&format!(",outline-method={method}"), 2);
        let joined = render("two_sided_then_one", W, W, Some(&set), &[]);
        let apart = render("two_sided_then_one", W, W, Some(&set), &[("SCENE_SEP", "1")]);
        let (a, b) = (left(&joined.image), left(&apart.image));
        assert!(b > 0, "{method}: no ink on the quad even drawn apart");
        assert_eq!(a, b, "{method}: ink on the two-sided quad");
    }
}

#[test]
fn the_program_reads_back_its_own_state() {
    for draw in ["immediate", "list", "list_scaled", "arrays", "vbo"] {
        let stock = render("ink_sphere", W, W, None, &[("SCENE_DRAW", draw)]);
        assert!(stock.stdout.starts_with("fixed ") && stock.stdout.contains("\nstate "), "{}", stock.stdout);
        for method in ["lines", "hull", "edges"] {
            let set = config(&format!(",outline-method={method}"), 2);
            let inked = render("ink_sphere", W, W, Some(&set), &[("SCENE_DRAW", draw)]);
            assert_eq!(inked.stdout, stock.stdout, "{draw} {method}");
        }
    }
}

#[test]
fn unlit_geometry_gets_no_ink() {
    // Unlit: celgl passes it through, ink or not: the stock image.
    let stock = render("unlit", W, W, None, &[]);
    let inked = render("unlit", W, W, Some(&config("", 2)), &[]);
    assert_eq!(inked.image.diff_count(&stock.image), 0, "unlit geometry changed");
    // Two-sided lighting (an open surface whose back faces show): no back-face ink, but the
    // open surface's outline (`open_surfaces_are_outlined_along_their_rim_and_folds`).
}

#[test]
fn outline_off_draws_as_without_the_setting() {
    for scene in ["sphere_dir", "list_rotated", "arrays_sphere", "two_lights"] {
        let default = render(scene, W, W, Some("mode=auto"), &[]);
        let off = render(scene, W, W, Some("outline=0,outline_color=00FF00"), &[]);
        assert_eq!(off.image, default.image, "{scene}");
    }
}

// ---------------------------------------------------------------------------
// Screen outlines (`outline-method=screen`)
// ---------------------------------------------------------------------------

/// Where screen outlines may lie (see `shim/src/draw/screen.rs`): a pixel is inked when a lit
/// pixel within N (pixel centres, integer offsets of length at most N) is nearer by more than
/// a surface tilted 85 degrees from the viewer can be. That lit pixel's centre is covered by
/// the tessellated sphere, so it lies inside the circle: ink lies at most N outside it. Inside,
/// ink could only come where the sphere's depth rises by more than tan(85 deg) = 11.4 pixel
/// footprints over one pixel (the surface within a tenth of a pixel of the rim for R = 100,
/// plus the last facet's sag): the lines' inner bound (R - sag - sqrt(2)/2) holds.
fn screen_bounds() -> (f64, f64) {
    let sag = R * (1.0 - (std::f64::consts::PI / (2.0 * LAT as f64)).cos());
    (R - sag - std::f64::consts::SQRT_2 / 2.0, R)
}

/// (ink pixels, inside, outside, directions without ink outside `skip` (an angle range in
/// radians that something covers), min and max distance) for screen outlines of width `n`.
fn screen_ring(img: &Image, n: u32, skip: Option<(f64, f64)>) -> Ring {
    let (lo, r) = screen_bounds();
    let hi = r + n as f64 + 1e-9;
    let bins = 360;
    let mut hit = vec![false; bins];
    let mut ring = Ring { ink: 0, inside: 0, outside: 0, open_bins: 0, min_d: f64::MAX, max_d: 0.0 };
    for y in 0..img.h {
        for x in 0..img.w {
            if img.px(x, y) != INK {
                continue;
            }
            let (d, a) = polar(x, y);
            ring.ink += 1;
            ring.min_d = ring.min_d.min(d);
            ring.max_d = ring.max_d.max(d);
            ring.inside += (d < lo) as usize;
            ring.outside += (d > hi) as usize;
            let b = ((a + std::f64::consts::PI) / std::f64::consts::TAU * bins as f64) as usize;
            hit[b.min(bins - 1)] = true;
        }
    }
    let centre = |b: usize| (b as f64 + 0.5) / bins as f64 * std::f64::consts::TAU - std::f64::consts::PI;
    ring.open_bins =
        (0..bins).filter(|&b| !hit[b] && !skip.is_some_and(|(a0, a1)| (a0..=a1).contains(&centre(b)))).count();
    ring
}

#[test]
fn screen_outlines_in_osmesa_programs_at_glfinish_when_asked() {
    let screen = ",outline-method=screen";
    for draw in ["immediate", "list", "list_scaled", "arrays", "vbo"] {
        let env = [("SCENE_DRAW", draw), ("SCENE_NO_CORNERS", "1")];
        let render = |scene: &str, w, h, c: Option<&str>, _: &[(&str, &str)]| render(scene, w, h, c, &env);
        let scene = "ink_sphere";
        let plain = render(scene, W, W, Some("outline=0"), &[]);
        // No swap, no outlines: as outline=0.
        let unasked = render(scene, W, W, Some(&config(screen, 2)), &[]);
        assert_eq!(unasked.image, plain.image, "{draw}: drawn without outline-finish");
        for n in [1, 2, 4] {
            let inked = render(scene, W, W, Some(&config(&format!("{screen},outline-finish=on"), n)), &[]);
            save(&format!("screen-{draw}-{n}"), &inked.image);
            let r = screen_ring(&inked.image, n, None);
            println!(
                "{draw} {n}: {} ink pixels, {} inside, {} outside, {} open, d in [{:.2}, {:.2}]",
                r.ink, r.inside, r.outside, r.open_bins, r.min_d, r.max_d
            );
            assert!(r.ink > 0 && r.inside == 0 && r.outside == 0 && r.open_bins == 0, "{draw} {n}");
            let changed = (0..W * W).filter(|&i| {
                let (x, y) = (i % W, i / W);
                inked.image.px(x, y) != plain.image.px(x, y) && inked.image.px(x, y) != INK
            });
            assert_eq!(changed.count(), 0, "{draw} {n}: pixels changed that are not ink");
            assert_eq!(inked.stdout, plain.stdout, "{draw} {n}: the program's state");
        }
    }
}

/// Runs tests/programs/screen_ink.c on `display` under the shim with `config`: its printed
/// state lines and the window's pixels after the swap.
fn screen_ink_run(display: &str, config: &str) -> (String, Image) {
    let src = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/programs/screen_ink.c");
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("celgl-ink");
    std::fs::create_dir_all(&dir).unwrap();
    static BUILT: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    let bin = BUILT.get_or_init(|| {
        let bin = dir.join("screen_ink");
        celgl_launcher::cc::compile_c(&src, &bin, &["-O1"], &["GL", "X11", "m"]).unwrap_or_else(|e| panic!("{e}"));
        bin
    });
    let out = dir.join(format!("screen-{}-{}.rgba", std::process::id(), config.len()));
    let res = std::process::Command::new(bin)
        .arg(W.to_string())
        .arg(&out)
        .env("DISPLAY", display)
        .env("LD_PRELOAD", common::shim_path())
        .env("CELGL_CONFIG", config)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&res.stdout).into_owned();
    assert!(res.status.success(), "{config}: {stdout}{}", String::from_utf8_lossy(&res.stderr));
    let bytes = std::fs::read(&out).unwrap();
    (stdout, Image { w: W, h: W, data: bytes })
}

/// A GLX program's frame, outlined at its swap: the ink lies within N of the true circle and
/// never inside, on every side but where the unlit quad covers the silhouette; the unlit quad
/// in front, the unlit wireframe in a corner and the line and bitmap text (drawn without depth
/// writes) get none; every other pixel is outline=0's; the state the program reads after the
/// swap is what it read before.
#[test]
fn screen_outlines_at_a_glx_swap() {
    let x = Xvfb::start().expect("Xvfb (apt-get install xvfb)");
    let (plain_state, plain) = screen_ink_run(&x.1, "outline=0");
    // The quad covers x 0.6..1.15, y -0.25..0.25: the silhouette within asin(0.25) of angle 0.
    let covered = (0.25f64).asin() + 0.02;
    for n in [2, 3] {
        let (state, inked) = screen_ink_run(&x.1, &config(",outline-method=screen", n));
        save(&format!("screen-glx-{n}"), &inked);
        let r = screen_ring(&inked, n, Some((-covered, covered)));
        println!(
            "glx {n}: {} ink pixels, {} inside, {} outside, {} open, d in [{:.2}, {:.2}]",
            r.ink, r.inside, r.outside, r.open_bins, r.min_d, r.max_d
        );
        assert!(r.ink > 0, "no ink");
        assert_eq!((r.inside, r.outside, r.open_bins), (0, 0, 0), "ink inside, outside, or the ring open");
        let mut changed = 0;
        for y in 0..W {
            for x in 0..W {
                let (a, b) = (inked.px(x, y), plain.px(x, y));
                changed += (a != b && a != INK) as usize;
                // The quad's pixels (x 0.6..1.15, y -0.25..0.25 in scene units) stay blue.
                let (sx, sy) = ((x as f64 + 0.5) / R - 1.2, (y as f64 + 0.5) / R - 1.2);
                if (0.61..1.14).contains(&sx) && (-0.24..0.24).contains(&sy) {
                    assert_eq!(a, [0, 0, 255, 255], "the unlit quad at ({x}, {y})");
                }
            }
        }
        assert_eq!(changed, 0, "pixels changed that are not ink");
        let lines: Vec<&str> = state.lines().collect();
        assert_eq!(lines.len(), 2, "{state}");
        assert_eq!(lines[0].strip_prefix("before"), lines[1].strip_prefix("after"), "state after the swap");
        assert!(lines[1].ends_with("error=0x0"), "{state}");
        assert_eq!(plain_state.lines().count(), 2, "{plain_state}");
    }
}

// ---------------------------------------------------------------------------
// Creases (`crease=DEG`)
// ---------------------------------------------------------------------------

/// The crease_cube scene's cube (see scene.c), its edges projected: (end points in pixels,
/// whether a face beside the edge faces the viewer).
fn cube_edges() -> Vec<([[f64; 2]; 2], bool)> {
    cube_edge_faces().into_iter().map(|(s, front)| (s, front > 0)).collect()
}

/// The crease cube's 12 edges in pixels with how many of their two faces face the viewer (2:
/// an edge inside the visible outline, where the depth is continuous; 1: on the silhouette).
fn cube_edge_faces() -> Vec<([[f64; 2]; 2], usize)> {
    let v: [[f64; 3]; 8] = [
        [-0.6, -0.6, -0.6],
        [0.6, -0.6, -0.6],
        [0.6, 0.6, -0.6],
        [-0.6, 0.6, -0.6],
        [-0.6, -0.6, 0.6],
        [0.6, -0.6, 0.6],
        [0.6, 0.6, 0.6],
        [-0.6, 0.6, 0.6],
    ];
    let faces = [[0, 3, 2, 1], [4, 5, 6, 7], [0, 1, 5, 4], [3, 7, 6, 2], [0, 4, 7, 3], [1, 2, 6, 5]];
    let normals = [[0., 0., -1.], [0., 0., 1.], [0., -1., 0.], [0., 1., 0.], [-1., 0., 0.], [1., 0., 0.]];
    // glRotatef(30, 1, 0, 0) then glRotatef(40, 0, 1, 0): p' = Rx(30) Ry(40) p.
    let rot = |p: [f64; 3]| {
        let (a, b) = (30f64.to_radians(), 40f64.to_radians());
        let (x, z) = (p[0] * b.cos() + p[2] * b.sin(), -p[0] * b.sin() + p[2] * b.cos());
        [x, p[1] * a.cos() - z * a.sin(), p[1] * a.sin() + z * a.cos()]
    };
    let px = |p: [f64; 3]| {
        let q = rot(p);
        [(q[0] + 1.2) / 2.4 * W as f64, (q[1] + 1.2) / 2.4 * W as f64]
    };
    let mut edges: Vec<((usize, usize), usize)> = Vec::new();
    for (f, idx) in faces.iter().enumerate() {
        let front = usize::from(rot(normals[f])[2] > 0.0);
        for k in 0..4 {
            let (a, b) = (idx[k], idx[(k + 1) % 4]);
            let key = (a.min(b), a.max(b));
            match edges.iter_mut().find(|(e, _)| *e == key) {
                Some((_, n)) => *n += front,
                None => edges.push((key, front)),
            }
        }
    }
    assert_eq!(edges.len(), 12);
    edges.into_iter().map(|((a, b), n)| ([px(v[a]), px(v[b])], n)).collect()
}

/// Distance from point `p` to the segment `s`.
fn to_segment(p: [f64; 2], s: [[f64; 2]; 2]) -> f64 {
    let (d, w) = ([s[1][0] - s[0][0], s[1][1] - s[0][1]], [p[0] - s[0][0], p[1] - s[0][1]]);
    let t = ((w[0] * d[0] + w[1] * d[1]) / (d[0] * d[0] + d[1] * d[1])).clamp(0.0, 1.0);
    (w[0] - t * d[0]).hypot(w[1] - t * d[1])
}

/// Creases of the cube, immediate, from a list and from arrays (glDrawArrays, glDrawElements,
/// glMultiDrawArrays, glMultiDrawElements, glDrawArrays compiled into a list,
/// glDrawRangeElements from buffer objects), with outline-method=screen (whose
/// silhouettes OSMesa programs get only at glFinish under outline-finish, so the ink here is
/// the creases'): every ink pixel lies within N/2 + 1 of a visible edge (a line N wide covers
/// pixel centres N/2 across its centre line, plus half a pixel of rounding across and along
/// it); along the middle 80% of each visible edge an ink pixel centre lies within sqrt(2)/2 of
/// every point (a line 2 wide covers the pixel the point is in, or a neighbour); the hidden
/// edges' middles, away from the visible ones, get none; outside the ink the image is
/// outline=0's. A smooth sphere at crease=60 gets none.
/// The crease cube's ink (`crease_cube`, drawn as `env` says, with `set`): every ink pixel
/// near a visible cube edge, ink along every visible edge, none on hidden ones, nothing else
/// changed from outline=0.
fn check_crease_cube(draw: &str, set: &str, env: &[(&str, &str)], n: u32) {
    let edges = cube_edges();
    let inked = render("crease_cube", W, W, Some(set), env);
    let plain = render("crease_cube", W, W, Some("outline=0"), env);
    save(&format!("crease-cube-{draw}"), &inked.image);
    let ink: Vec<[f64; 2]> = (0..W * W)
        .filter(|&i| inked.image.px(i % W, i / W) == INK)
        .map(|i| [(i % W) as f64 + 0.5, (i / W) as f64 + 0.5])
        .collect();
    assert!(!ink.is_empty(), "{draw}: no crease ink");
    let reach = n as f64 / 2.0 + 1.0;
    let stray = ink.iter().filter(|p| !edges.iter().any(|(s, vis)| *vis && to_segment(**p, *s) <= reach)).count();
    assert_eq!(stray, 0, "{draw}: ink away from the visible edges");
    for (s, vis) in &edges {
        for k in 1..10 {
            let t = 0.1 + 0.8 * k as f64 / 10.0;
            let p = [s[0][0] + t * (s[1][0] - s[0][0]), s[0][1] + t * (s[1][1] - s[0][1])];
            let near = ink.iter().any(|q| (q[0] - p[0]).hypot(q[1] - p[1]) <= std::f64::consts::SQRT_2 / 2.0);
            let clear = edges.iter().all(|(o, ov)| !ov || to_segment(p, *o) > reach + 1.0);
            if *vis {
                assert!(near, "{draw}: no ink at {p:?} on a visible edge");
            } else if clear {
                assert!(!ink.iter().any(|q| (q[0] - p[0]).hypot(q[1] - p[1]) <= reach), "{draw}: a hidden edge inked");
            }
        }
    }
    let changed = (0..W * W)
        .filter(|&i| {
            let (a, b) = (inked.image.px(i % W, i / W), plain.image.px(i % W, i / W));
            a != b && a != INK
        })
        .count();
    assert_eq!(changed, 0, "{draw}: pixels changed that are not ink");
    assert_eq!(inked.stdout, plain.stdout, "{draw}: the program's state as it reads it back");
}

/// Without GLSL (GL 1.5) the creases are fixed-function lines lifted on the CPU as the crease
/// program lifts them: immediate mode, lists (left stock) and every array draw; the same
/// bounds. (Under the screen method, as above: its silhouettes need GLSL, so only the
/// creases are drawn.)
#[test]
fn without_glsl_creases_are_fixed_function_lines() {
    let n = 2u32;
    let set = config(",outline-method=screen,crease=60", n);
    for draw in ["immediate", "list", "arrays", "elements", "vbo", "multi", "multi_elements", "list_arrays"] {
        let env = [("SCENE_DRAW", draw), ("MESA_GL_VERSION_OVERRIDE", "1.5")];
        check_crease_cube(&format!("gl15-{draw}"), &set, &env, n);
    }
}

#[test]
fn creases_ink_the_cube_edges_and_not_a_smooth_sphere() {
    let n = 2u32;
    let ink_set = config(",outline-method=screen,crease=60", n);
    // glMultiDraw* (each face its own fan or strip: joined, they would make triangles across
    // faces) and arrays compiled into a list too.
    for draw in ["immediate", "list", "arrays", "elements", "vbo", "multi", "multi_elements", "list_arrays"] {
        check_crease_cube(draw, &ink_set, &[("SCENE_DRAW", draw)], n);
    }
    // The smooth sphere (facets 5.6 degrees apart), immediate, from a list and from arrays:
    // none.
    for draw in ["immediate", "list", "arrays", "vbo"] {
        let env = [("SCENE_DRAW", draw), ("SCENE_NO_CORNERS", "1")];
        let inked = render("ink_sphere", W, W, Some(&ink_set), &env);
        let plain = render("ink_sphere", W, W, Some("outline=0"), &env);
        assert_eq!(inked.image, plain.image, "{draw}: the sphere got creases");
    }
}

/// Ink outlines of an open surface under two-sided lighting (`outline-method=lines` and
/// `hull`): the far hemisphere of the unit sphere from glDrawElements, and (lines) from a
/// display list of one glBegin(GL_TRIANGLES). Facing the
/// viewer (its inside shows) its outline is its rim, the unit circle; turned 90 degrees about
/// x, the fold where it turns from the viewer (the upper half circle) and the rim edge-on (the
/// diameter y = 0). Lines N wide centred on mesh edges: every ink pixel centre lies within
/// N/2 + 1 of those curves plus the tessellation's sag (the rim and the fold are chords of the
/// circle: 1 - cos(pi / 64) of R, under 0.15 px); along them (away from the diameter's ends)
/// an ink centre lies within the same distance of every sampled point: the outline is closed.
/// (Not closer: at the fold the surface in front rises faster than the line is lifted, so
/// only the line's outer half, N/2 wide, shows; a strip 1 px wide holds a pixel centre
/// within 0.5 + sqrt(2) of each of its points.) Every other pixel is outline=0's. Before,
/// two-sided draws got no outline.
#[test]
fn open_surfaces_are_outlined_along_their_rim_and_folds() {
    check_open_bowl(
        &[
            ("lines", "arrays", "0"),
            ("lines", "arrays", "90"),
            ("hull", "arrays", "0"),
            ("hull", "arrays", "90"),
            ("lines", "list", "0"),
            ("lines", "list", "90"),
            // Immediate mode, one primitive per row, on every path: split (auto), smooth, the
            // CPU ramp (vertex), the program (pixel); hull keeps lines there.
            ("lines", "immediate", "0"),
            ("lines", "immediate", "90"),
            ("hull", "immediate", "90"),
            ("lines,mode=smooth", "immediate", "90"),
            ("lines,mode=vertex", "immediate", "0"),
            ("lines,mode=vertex", "immediate", "90"),
            ("lines,mode=pixel", "immediate", "90"),
            // Per pixel (the ink program's back faces under two-sided lighting) from lists and
            // arrays too: no ink on the inside that shows.
            ("lines,mode=pixel", "arrays", "0"),
            ("lines,mode=pixel", "list", "90"),
            ("hull,mode=pixel", "arrays", "0"),
            ("hull,mode=pixel", "arrays", "90"),
            // A glCallList inside a primitive the driver has begun, while the outline waits: it
            // waits on (its lines would be rejected inside the primitive).
            ("lines,mode=vertex", "immediate_call", "0"),
            ("lines", "immediate_call", "90"),
        ],
        &[],
    );
}

/// Without GLSL (GL 1.5) the same open outlines as fixed-function lines lifted on the CPU:
/// array draws and lists (left stock), immediate mode's split path and CPU ramp.
#[test]
fn without_glsl_open_surfaces_are_outlined_by_fixed_function_lines() {
    let cases = [
        ("lines", "arrays", "0"),
        ("lines", "arrays", "90"),
        ("lines", "list", "0"),
        ("lines", "list", "90"),
        ("lines", "immediate", "0"),
        ("lines", "immediate", "90"),
        ("lines,mode=vertex", "immediate", "90"),
    ];
    check_open_bowl(&cases, &[("MESA_GL_VERSION_OVERRIDE", "1.5")]);
}

/// The checks of `open_surfaces_are_outlined_along_their_rim_and_folds` for each (method and
/// mode, draw, rotation), with `extra` in the scene's environment.
fn check_open_bowl(cases: &[(&str, &str, &str)], extra: &[(&str, &str)]) {
    let n = 2u32;
    let sag = R * (1.0 - (std::f64::consts::PI / 64.0).cos());
    let reach = n as f64 / 2.0 + 1.0 + sag;
    let c = W as f64 / 2.0;
    for &(method, draw, rot) in cases {
        {
            let call = draw == "immediate_call";
            let draw = if call { "immediate" } else { draw };
            let mut env = vec![("SCENE_ROT", rot), ("SCENE_DRAW", draw)];
            if call {
                env.push(("SCENE_CALL_INSIDE", "1"));
            }
            env.extend_from_slice(extra);
            let inked = render("open_bowl", W, W, Some(&config(&format!(",outline-method={method}"), n)), &env);
            let mode = method.split_once(',').map_or(String::new(), |(_, m)| format!(",{m}"));
            let plain = render("open_bowl", W, W, Some(&format!("outline=0{mode}")), &env);
            let gl = if extra.is_empty() { "" } else { "-gl15" };
            let name = format!("open-bowl-{method}-{draw}{}-{rot}{gl}", if call { "-call" } else { "" });
            save(&name, &inked.image);
            let turned = rot == "90";
            // Distance of a pixel centre from the expected outline.
            let dist = |x: f64, y: f64| {
                let (dx, dy) = (x - c, y - c);
                let circle = (dx.hypot(dy) - R).abs();
                if !turned {
                    return circle;
                }
                let arc = if dy >= 0.0 { circle } else { (dx - R).hypot(dy).min((dx + R).hypot(dy)) };
                let diameter = if dx.abs() <= R { dy.abs() } else { (dx.abs() - R).hypot(dy) };
                arc.min(diameter)
            };
            let ink: Vec<[f64; 2]> = (0..W * W)
                .filter(|&i| inked.image.px(i % W, i / W) == INK)
                .map(|i| [(i % W) as f64 + 0.5, (i / W) as f64 + 0.5])
                .collect();
            assert!(!ink.is_empty(), "{name}: no ink");
            let stray: Vec<_> = ink.iter().filter(|p| dist(p[0], p[1]) > reach).collect();
            assert!(stray.is_empty(), "{name}: ink away from the outline: {:?}", &stray[..stray.len().min(5)]);
            // Sample points along the expected outline.
            let mut samples: Vec<[f64; 2]> = Vec::new();
            for k in 0..360 {
                let a = (k as f64 + 0.5).to_radians();
                if !turned || a.sin() > 0.05 {
                    samples.push([c + R * a.cos(), c + R * a.sin()]);
                }
            }
            if turned {
                for k in 1..40 {
                    samples.push([c - 0.9 * R + 1.8 * R * k as f64 / 40.0, c]);
                }
            }
            for p in &samples {
                let near = ink.iter().any(|q| (q[0] - p[0]).hypot(q[1] - p[1]) <= reach);
                assert!(near, "{name}: no ink at {p:?} on the outline");
            }
            let changed = (0..W * W)
                .filter(|&i| {
                    let (a, b) = (inked.image.px(i % W, i / W), plain.image.px(i % W, i / W));
                    a != b && a != INK
                })
                .count();
            assert_eq!(changed, 0, "{name}: pixels changed that are not ink");
            assert_eq!(inked.stdout, plain.stdout, "{name}: the program's state as it reads it back");
        }
    }
}

/// Screen outlines from colour edges (`outline-color-edges=on`): the crease cube lit along z
/// under three tones with thresholds 0.53 and 0.6, so its three visible faces (L.n = 0.5,
/// 0.557, 0.663 after the rotation) fall in three bands. The depth is continuous across the
/// three edges between them, so depth edges alone leave those uninked (checked); with colour
/// edges, ink lies along the middle 80% of each (an ink centre within N/2 + 1 of every sampled
/// point: the line is N wide on the darker side), every ink pixel lies within N + 1 of a
/// visible edge (depth ink reaches N outside the silhouette), and every other pixel is
/// outline=0's. A crease between two faces in the same band would not be caught (their colours
/// are the same): that is what `crease=` is for.
#[test]
fn colour_edges_ink_the_creases_depth_misses() {
    let n = 2u32;
    let style = ",style=three-tone,thresholds=0.53:0.6";
    let plain = render("crease_cube", W, W, Some(&format!("outline=0{style}")), &[]);
    let edges = cube_edge_faces();
    let inner: Vec<[[f64; 2]; 2]> = edges.iter().filter(|(_, f)| *f == 2).map(|(s, _)| *s).collect();
    assert_eq!(inner.len(), 3, "three edges between visible faces");
    for colour in [false, true] {
        let extra = format!(
            ",outline-method=screen,outline-finish=on{style}{}",
            if colour { ",outline-color-edges=on" } else { "" }
        );
        let inked = render("crease_cube", W, W, Some(&config(&extra, n)), &[]);
        let name = format!("colour-edges-{colour}");
        save(&name, &inked.image);
        let ink: Vec<[f64; 2]> = (0..W * W)
            .filter(|&i| inked.image.px(i % W, i / W) == INK)
            .map(|i| [(i % W) as f64 + 0.5, (i / W) as f64 + 0.5])
            .collect();
        assert!(!ink.is_empty(), "{name}: no ink (the silhouette at least)");
        let reach = n as f64 + 1.0;
        let stray = ink.iter().filter(|p| !edges.iter().any(|(s, f)| *f > 0 && to_segment(**p, *s) <= reach)).count();
        assert_eq!(stray, 0, "{name}: ink away from the visible edges");
        for s in &inner {
            for k in 1..10 {
                let t = 0.1 + 0.8 * k as f64 / 10.0;
                let p = [s[0][0] + t * (s[1][0] - s[0][0]), s[0][1] + t * (s[1][1] - s[0][1])];
                let near = ink.iter().any(|q| (q[0] - p[0]).hypot(q[1] - p[1]) <= n as f64 / 2.0 + 1.0);
                assert_eq!(near, colour, "{name}: ink at {p:?} on an inner edge: {near}");
            }
        }
        let changed = (0..W * W)
            .filter(|&i| {
                let (a, b) = (inked.image.px(i % W, i / W), plain.image.px(i % W, i / W));
                a != b && a != INK
            })
            .count();
        assert_eq!(changed, 0, "{name}: pixels changed that are not ink");
    }
}

/// glxgears' gear face (the `gear_face` scene): a quad strip whose every other quad has two
/// coincident vertices, a zero-area triangle GL counts as back-facing, on an annulus that has
/// no back face. The back-face lines must not ink it: every pixel is outline=0's, from a list,
/// arrays and immediate mode, in every mode. (Before, each zero-area triangle's edges were
/// inked across the lit face, as radial spokes on glxgears' gears.)
#[test]
fn zero_area_triangles_on_a_lit_face_get_no_ink() {
    let n = 2;
    let mut bad = Vec::new();
    for draw in ["list", "arrays", "immediate"] {
        for mode in ["", ",mode=vertex", ",mode=pixel", ",mode=split"] {
            let env = [("SCENE_DRAW", draw)];
            let plain = render("gear_face", W, W, Some(&format!("outline=0{mode}")), &env);
            for method in ["lines", "edges"] {
                let inked =
                    render("gear_face", W, W, Some(&config(&format!(",outline-method={method}{mode}"), n)), &env);
                let lit = (0..W * W).filter(|&i| plain.image.px(i % W, i / W) != [0, 0, 0, 255]).count();
                assert!(lit > W * W / 4, "{draw}{mode}: the face is not drawn ({lit} pixels)");
                let ink = (0..W * W).filter(|&i| inked.image.px(i % W, i / W) != plain.image.px(i % W, i / W)).count();
                if ink > 0 {
                    save(&format!("gear-face-{method}-{draw}{}", mode.replace([',', '='], "-")), &inked.image);
                    bad.push(format!("{method} {draw}{mode}: {ink} pixels inked"));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
