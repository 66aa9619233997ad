//! Fidelity on what real programs do (issue 9): each case is judged against GL's own rule,
//! with the stock driver checking that the rule holds for the scene itself.
//!
//! Needs gcc, libosmesa6-dev, libglu1-mesa-dev, and `cargo build --release`.

mod common;

use common::*;

const N: usize = 128;

/// Texturing enabled with an incomplete texture bound (texture 0, or a name whose mipmaps are
/// missing under the default mipmap filter) is, by GL's rule, drawn as if texturing were off:
/// stock draws the same image with and without it, and so must celgl in every mode and on
/// every path (immediate mode, a display list, vertex arrays). Before, the program path
/// sampled the incomplete texture as black.
#[test]
fn an_incomplete_texture_draws_as_untextured() {
    let mut bad = Vec::new();
    for scene in ["sphere_dir", "list_rotated", "arrays_sphere"] {
        // list_zero: a complete texture bound outside, texture 0 bound inside the list before
        // its draw (winduprobot's floor grid; before, the list's draw sampled texture 0 black).
        let cases: &[&str] =
            if scene == "list_rotated" { &["zero", "mipmap", "list_zero"] } else { &["zero", "mipmap"] };
        for &inc in cases {
            let env = [("SCENE_TEX_INCOMPLETE", inc)];
            let stock = render(scene, N, N, None, &env).image;
            assert_eq!(stock.diff_count(&render(scene, N, N, None, &[]).image), 0, "{scene} {inc}: GL's rule, stock");
            for cfg in ["", "mode=vertex", "mode=pixel"] {
                let with = render(scene, N, N, Some(cfg), &env).image;
                let without = render(scene, N, N, Some(cfg), &[]).image;
                let d = with.diff_count(&without);
                if d != 0 {
                    bad.push(format!("{scene} {inc} [{cfg}]: {d} pixels differ"));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// Infinite and subnormal normals get the band of their direction, as the CPU paths give it:
/// a quad facing +z with normal (0,0,+inf) or (0,0,1e-40) is lit (L.n = 0.577 > 0.5) and with
/// (0,0,-inf) in shadow, in every mode, immediate and from a list (issue 9, item 7: the program
/// gave infinite normals the shadow band). Subnormal normals are checked where celgl's CPU sees
/// them (immediate mode outside pixel mode): llvmpipe flushes subnormal vertex attributes to
/// zero before a shader runs, and GLSL 1.20 cannot see their bits (README, what does not work).
#[test]
fn infinite_and_subnormal_normals_get_the_band_of_their_direction() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let (cs, ci) = l.bands(&values::STD_MATERIAL);
    let mut bad = Vec::new();
    for (nz, want) in [("inf", ci), ("-inf", cs), ("1", ci), ("-1", cs), ("1e-40", ci), ("-1e-40", cs)] {
        for list in [false, true] {
            for cfg in ["", "mode=vertex", "mode=split", "mode=pixel"] {
                let program_path = list || cfg == "mode=pixel";
                if nz.contains("e-40") && program_path {
                    continue;
                }
                let mut env = vec![("SCENE_NZ", nz)];
                if list {
                    env.push(("SCENE_LIST", "1"));
                }
                let img = render("normal_quad", N, N, Some(cfg), &env).image;
                let centre = img.px(N / 2, N / 2);
                if !close(centre, want, 2) {
                    bad.push(format!("nz={nz} list={list} [{cfg}]: centre {centre:?}, want {want:?}"));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// Issue 10's lean toon program (no per-vertex robustness) is for plain input only: odd
/// normals from a client array (zero, NaN and infinite ones; the infinite give the band of
/// their direction, the others the shadow colour C_s, as `offscreen degenerate_zero_and_nan_
/// normals`), and a modelview scaled by 1e25 (the eye-space normal then 1e-25 long, which the
/// robust program takes by its direction: lit), must get the robust program's bands, in every
/// mode, immediate mode, lists and arrays. (Odd normals in lists and immediate mode:
/// `infinite_and_subnormal_normals_get_the_band_of_their_direction`.)
#[test]
fn odd_array_normals_and_scaled_modelviews_keep_the_robust_bands() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let (cs, ci) = l.bands(&values::STD_MATERIAL);
    let mut bad = Vec::new();
    // Client arrays, a buffer object (whose normals celgl reads where the driver keeps buffers
    // in host memory, as llvmpipe), and one rewritten after a draw with plain normals.
    for vbo in [None, Some("1"), Some("rewrite")] {
        for (nz, want) in [("inf", ci), ("-inf", cs), ("0", cs), ("nan", cs), ("1", ci), ("-1", cs)] {
            for cfg in ["", "mode=vertex", "mode=pixel"] {
                let mut env = vec![("SCENE_NZ", nz), ("SCENE_ARRAYS", "1")];
                env.extend(vbo.map(|v| ("SCENE_VBO", v)));
                let img = render("normal_quad", N, N, Some(cfg), &env).image;
                let centre = img.px(N / 2, N / 2);
                if !close(centre, want, 2) {
                    bad.push(format!("arrays {vbo:?} nz={nz} [{cfg}]: centre {centre:?}, want {want:?}"));
                }
            }
        }
    }
    for how in ["immediate", "list", "arrays"] {
        for cfg in ["", "mode=vertex", "mode=pixel", "mode=split"] {
            let centre = normal_quad_centre("1", Some("1e25"), how, cfg);
            if !close(centre, ci, 2) {
                bad.push(format!("modelview x1e25 {how} [{cfg}]: centre {centre:?}, want {ci:?}"));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// The centre pixel of `normal_quad` with the normal (0, 0, `nz`), the modelview scaled by
/// `mv`, drawn `how` (immediate, list or arrays) under `cfg`.
fn normal_quad_centre(nz: &str, mv: Option<&str>, how: &str, cfg: &str) -> [u8; 4] {
    let mut env = vec![("SCENE_NZ", nz)];
    env.extend(mv.map(|m| ("SCENE_MV_SCALE", m)));
    match how {
        "list" => env.push(("SCENE_LIST", "1")),
        "arrays" => env.push(("SCENE_ARRAYS", "1")),
        _ => {}
    }
    render("normal_quad", N, N, Some(cfg), &env).image.px(N / 2, N / 2)
}

/// The degenerate-length rule is decided on the object normal too, not only on the eye normal
/// (the README: tiny normals give the band of their direction): a normal 1e-13 long under a
/// modelview scaled by 1e-3 (plain: the toon program's bounded normal, issue 10) is 1e-10
/// long in eye space, which lit as given is t = 0.58e-10, the shadow band; as its direction,
/// lit. Also huge and tiny object normals from arrays through the bounded normal's scaling
/// (GL_NORMALIZE off). In every mode, immediate mode, lists and arrays; before, every mode gave
/// the first the shadow band.
#[test]
fn object_normals_of_degenerate_length_give_the_band_of_their_direction() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let (cs, ci) = l.bands(&values::STD_MATERIAL);
    let mut bad = Vec::new();
    let cases = [
        ("1e-13", Some("1e-3"), ci),
        ("-1e-13", Some("1e-3"), cs),
        ("1e30", None, ci),
        ("-1e30", None, cs),
        ("1e-30", None, ci),
        ("3e38", Some("0.01"), ci),
    ];
    for (nz, mv, want) in cases {
        for how in ["immediate", "list", "arrays"] {
            for cfg in ["", "mode=vertex", "mode=pixel", "mode=split"] {
                let centre = normal_quad_centre(nz, mv, how, cfg);
                if !close(centre, want, 2) {
                    bad.push(format!("nz={nz} modelview x{mv:?} {how} [{cfg}]: centre {centre:?}, want {want:?}"));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// A run of short program primitives sends its vertex attributes straight to the driver (the
/// glBegin lane, after a few in a row); a glNormal after the run is then not seen either, and
/// the model must read it back before the next draw that needs it: an array draw without a
/// normal array takes the current normal, here infinite, whose direction is lit (as
/// `odd_array_normals_and_scaled_modelviews_keep_the_robust_bands`); with the stale, plain
/// normal the model had, the lean program would shade it (`lane_attrs` in tests/scenes/scene.c).
#[test]
fn a_normal_after_a_run_of_small_primitives_reaches_the_model() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let (_, ci) = l.bands(&values::STD_MATERIAL);
    let bad = centre_in_every_mode("lane_attrs", &[], ci);
    assert!(bad.is_empty(), "{bad:#?}");
}

/// A run of short program primitives is drawn by one kept toon program whose light direction
/// and band colours come from uniforms celgl sets from its model (issue 10); a glLight between
/// them must reach those uniforms: after the light turns away from the normal, or loses its
/// direction, the quads over the middle take the shadow band (`lane_light` in
/// tests/scenes/scene.c). Stock GL agrees: the middle is lit by the ambient terms alone.
#[test]
fn a_light_changed_between_small_primitives_reaches_the_program() {
    let mut bad = Vec::new();
    for how in ["away", "none"] {
        bad.extend(centre_in_shadow("lane_light", &[("SCENE_LANE_LIGHT", how)], how));
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// Display lists whose lights stay fixed after their first draw take the light and the band
/// colours from uniforms set at the call (issue 10); a list that changes the light between
/// its draws must not: the quad drawn after the light turns away from it, or loses its
/// direction, takes the shadow band, in one list and in a glCallLists run of two (`list_light`
/// in tests/scenes/scene.c). Stock GL agrees.
#[test]
fn a_light_changed_inside_a_display_list_reaches_its_later_draws() {
    let mut bad = Vec::new();
    for how in ["away", "none"] {
        for calls in ["one", "run"] {
            let env = [("SCENE_LIST_LIGHT", how), ("SCENE_LIST_CALLS", calls)];
            bad.extend(centre_in_shadow("list_light", &env, &format!("{how} {calls}")));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// For the light tests above: `scene`'s centre takes the shadow band of the standard light
/// and material (the ambient terms alone) in stock GL (asserted) and in every mode (the modes
/// where it does not, each labelled with `label`).
fn centre_in_shadow(scene: &str, env: &[(&str, &str)], label: &str) -> Vec<String> {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let (cs, _) = l.bands(&values::STD_MATERIAL);
    let stock = render(scene, N, N, None, env).image.px(N / 2, N / 2);
    assert!(close(stock, cs, 2), "{label}: stock's middle {stock:?} is the ambient colour {cs:?}");
    centre_in_every_mode(scene, env, cs).into_iter().map(|b| format!("{label} {b}")).collect()
}

/// The modes where `scene`'s centre pixel is not `want` (within 2), each with what it was.
fn centre_in_every_mode(scene: &str, env: &[(&str, &str)], want: [u8; 4]) -> Vec<String> {
    let mut bad = Vec::new();
    for cfg in ["", "mode=vertex", "mode=pixel", "mode=split"] {
        let centre = render(scene, N, N, Some(cfg), env).image.px(N / 2, N / 2);
        if !close(centre, want, 2) {
            bad.push(format!("[{cfg}]: centre {centre:?}, want {want:?}"));
        }
    }
    bad
}

/// Under colour material, glColor calls between and inside the program's short primitives
/// reach the driver without the model taking each (issue 10: it takes the last at the next
/// call that reaches it, or reads it back after a run that sent it straight to the driver);
/// the material colour material left must be the last colour all the same: the quad drawn
/// after it is switched off takes the band of a red material, as stock GL tracked it
/// (`lane_color` in tests/scenes/scene.c).
#[test]
fn colour_material_leaves_the_last_colour_after_a_run_of_small_primitives() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let red = Material { ambient: [1.0, 0.0, 0.0, 1.0], diffuse: [1.0, 0.0, 0.0, 1.0], ..values::STD_MATERIAL };
    let (_, ci) = l.bands(&red);
    let stock = render("lane_color", N, N, None, &[]).image.px(N / 2, N / 2);
    assert!(stock[0] > 100 && stock[1] < 20 && stock[2] < 20, "stock lights the quad red: {stock:?}");
    let bad = centre_in_every_mode("lane_color", &[], ci);
    assert!(bad.is_empty(), "{bad:#?}");
}

/// Auto draws a long immediate-mode primitive that follows another with the toon program and
/// its vertex attributes straight to the driver (issue 10); the model must read the current
/// colour back at its glEnd, or colour material leaves it the material of before: the split
/// quads after (past auto's run of program primitives) take the band of a red material, as
/// stock GL tracked it (`direct_attrs` in tests/scenes/scene.c).
#[test]
fn attributes_sent_straight_to_the_driver_reach_the_model() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let red = Material { ambient: [1.0, 0.0, 0.0, 1.0], diffuse: [1.0, 0.0, 0.0, 1.0], ..values::STD_MATERIAL };
    let (_, ci) = l.bands(&red);
    let stock = render("direct_attrs", N, N, None, &[]).image;
    let cel = render("direct_attrs", N, N, Some(""), &[]).image;
    let (s, c) = (stock.px(N / 2, N / 2), cel.px(N / 2, N / 2));
    assert!(s[0] > 100 && s[1] < 30, "stock draws the red material: {s:?}");
    assert!(close(c, ci, 2), "centre {c:?}, want the red material's lit band {ci:?}");
}

/// A glMaterial between short primitives auto gave the toon program (they cover no pixels) is
/// seen by the primitive after it: the quad over the middle takes the red material's band, as
/// stock draws it red (`material_between` in tests/scenes/scene.c; xscreensaver's
/// superquadrics lost its stripes so).
#[test]
fn a_material_between_program_primitives_reaches_the_next() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let red = Material { ambient: [1.0, 0.0, 0.0, 1.0], diffuse: [1.0, 0.0, 0.0, 1.0], ..values::STD_MATERIAL };
    let (_, ci) = l.bands(&red);
    let stock = render("material_between", N, N, None, &[]).image;
    let s = stock.px(N / 2, N / 2);
    assert!(s[0] > 100 && s[1] < 30, "stock draws the red material: {s:?}");
    let mut bad = Vec::new();
    for env in [
        vec![],
        vec![("SCENE_TWO_SIDE", "1")],
        vec![("SCENE_POSITIONAL", "1")],
        vec![("SCENE_POSITIONAL", "1"), ("SCENE_TWO_SIDE", "1")],
    ] {
        for cfg in ["", "mode=vertex", "mode=split", "mode=pixel"] {
            let c = render("material_between", N, N, Some(cfg), &env).image.px(N / 2, N / 2);
            if !close(c, ci, 2) {
                bad.push(format!("[{cfg}] {env:?}: centre {c:?}, want the red material's lit band {ci:?}"));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// Each quad of `material_grid`'s 24 x 24 grid (tests/scenes/scene.c) with its centre pixel,
/// (i, j, x, y): the grid spans the window, N / 24 pixels a quad; rows from the bottom, as GL
/// reads them.
fn grid_centres() -> impl Iterator<Item = (usize, usize, usize, usize)> {
    const Q: usize = 24;
    (0..Q).flat_map(|j| (0..Q).map(move |i| (i, j, (2 * i + 1) * N / (2 * Q), (2 * j + 1) * N / (2 * Q))))
}

/// The lit band of each of `material_grid`'s four materials (tests/scenes/scene.c: red, green,
/// blue, white diffuse, ambient black) under the standard light (1, 1, 1, 0).
fn grid_lit_bands() -> Vec<[u8; 4]> {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let cols = [[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0]];
    cols.iter()
        .map(|&diffuse| l.bands(&Material { ambient: [0.0, 0.0, 0.0, 1.0], diffuse, ..values::STD_MATERIAL }).1)
        .collect()
}

/// Many small quads, each after a glMaterial of its own (the benchmark's material-change scene,
/// `material_grid` in tests/scenes/scene.c): every quad's centre takes the lit band of the
/// material set just before it, in every mode, as stock lights it with that material. Auto
/// sends these primitives to the toon program with the material per primitive. Also where a
/// glPopAttrib takes back another material set after it (no glMaterial says so).
#[test]
fn each_small_primitive_takes_the_material_set_before_it() {
    let lit = grid_lit_bands();
    let mut bad = Vec::new();
    for (env, cfg) in ["", "mode=vertex", "mode=split", "mode=pixel"]
        .into_iter()
        .flat_map(|c| [(vec![], c), (vec![("SCENE_GRID_POP", "1")], c)])
    {
        let stock = render("material_grid", N, N, None, &env).image;
        let cel = render("material_grid", N, N, Some(cfg), &env).image;
        let (n, mut wrong) = (24, 0);
        for (i, j, x, y) in grid_centres() {
            let (s, want) = (stock.px(x, y), lit[(i + 2 * j) % 4]);
            let hue = (0..3).all(|k| (s[k] > 40) == (want[k] > 0));
            assert!(hue, "stock lights quad ({i}, {j}) with its material: {s:?}, band {want:?}");
            if !close(cel.px(x, y), want, 2) {
                wrong += 1;
            }
        }
        if wrong != 0 {
            bad.push(format!("[{cfg}] {env:?}: {wrong} of {} quads not their material's lit band", n * n));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// Under colour material, a run of small quads each after a glColor of its own, which auto
/// draws with the band colours per primitive (flat colour varyings, `Variant::colours_between`,
/// issue 10), then quads with a glColor before each vertex (`colour_grid` in
/// tests/scenes/scene.c): each small quad's centre takes the lit band of its colour, and every
/// pixel of the square drawn last the lit band of the colour GL interpolates there (linear in
/// the position: the same whatever the triangulation), in every mode, as stock's lit colour
/// grows with it. Also where the grid's colours come just after each glBegin, before the first
/// vertex. Tried: without celgl learning of the colours inside primitives
/// (`Draw::colour_call`), auto draws each of the square's quads in one colour.
#[test]
fn colours_inside_primitives_after_a_run_of_flat_ones_are_interpolated() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let band = |c: [f64; 3]| {
        let c4 = [c[0], c[1], c[2], 1.0];
        l.bands(&Material { ambient: c4, diffuse: c4, ..values::STD_MATERIAL }).1
    };
    let cols = [[0.8, 0.0, 0.0], [0.0, 0.8, 0.0], [0.0, 0.0, 0.8], [0.8, 0.8, 0.8]];
    // Window pixel centre to the scene's coordinates (glOrtho(-1.2, 1.2), rows from the bottom).
    let at = |p: usize| -1.2 + 2.4 * (p as f64 + 0.5) / N as f64;
    let colour_at = |x: f64, y: f64| [0.2 + 0.6 * (x + 0.5), 0.2 + 0.6 * (y + 0.5), 0.5];
    // The square's pixels, a pixel away from its border.
    let square: Vec<usize> = (0..N).filter(|&p| at(p).abs() < 0.5 - 2.4 / N as f64).collect();
    let mut bad = Vec::new();
    for env in [vec![], vec![("SCENE_GRID_COLOUR_INSIDE", "1")]] {
        let stock = render("colour_grid", N, N, None, &env).image;
        let (lo, hi) = (square[0], square[square.len() - 1]);
        for (a, b) in [(stock.px(lo, lo), stock.px(hi, lo)), (stock.px(lo, lo), stock.px(lo, hi))] {
            assert!(b[0] + b[1] > a[0] + a[1] + 60, "stock's colour grows across the square: {a:?} to {b:?}");
        }
        for cfg in ["", "mode=vertex", "mode=split", "mode=pixel"] {
            let cel = render("colour_grid", N, N, Some(cfg), &env).image;
            let mut wrong = Vec::new();
            for (i, j, x, y) in grid_centres() {
                if at(x).abs() < 0.6 && at(y).abs() < 0.6 {
                    continue; // under the square
                }
                let want = band(cols[(i + 2 * j) % 4]);
                if !close(cel.px(x, y), want, 2) {
                    wrong.push(((x, y), cel.px(x, y), want));
                }
            }
            for &y in &square {
                for &x in &square {
                    let want = band(colour_at(at(x), at(y)));
                    if !close(cel.px(x, y), want, 2) {
                        wrong.push(((x, y), cel.px(x, y), want));
                    }
                }
            }
            if !wrong.is_empty() {
                let first = &wrong[..wrong.len().min(3)];
                bad.push(format!(
                    "[{cfg}] {env:?}: {} pixels not so, first (pixel, celgl, want) {first:?}",
                    wrong.len()
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// The same grid with an emission of its own before each quad from halfway on
/// (`SCENE_GRID_EMIT`): every quad takes the lit band of its material with the emission set
/// before it, as stock lights them. The toon program reads from attributes only the material
/// properties that changed between its primitives (at first the diffuse alone) and the others
/// from the driver, which hands them over only at a vertex flush: the first emission must make
/// celgl bind a program that reads it from an attribute too (tried: without that, auto draws
/// 72 of the quads with the emission before theirs).
#[test]
fn a_new_material_property_between_small_primitives_reaches_the_next() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let cols = [[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0]];
    let band = |k: usize, emission: f64| {
        let m =
            Material { ambient: [0.0, 0.0, 0.0, 1.0], diffuse: cols[k], emission: [emission, emission, emission, 1.0] };
        l.bands(&m).1
    };
    let env = [("SCENE_GRID_EMIT", "1")];
    let stock = render("material_grid", N, N, None, &env).image;
    let n = 24;
    let mut bad = Vec::new();
    for cfg in ["", "mode=vertex", "mode=split", "mode=pixel"] {
        let cel = render("material_grid", N, N, Some(cfg), &env).image;
        let mut wrong = Vec::new();
        for (i, j, x, y) in grid_centres() {
            let emission = match (j, i) {
                (j, _) if j < n / 2 => 0.0,
                (_, i) if i % 2 == 0 => 0.4,
                _ => 0.2,
            };
            let want = band((i + 2 * j) % 4, emission);
            let s = stock.px(x, y);
            let hue = (0..3).all(|k| (s[k] > 30) == (want[k] > 30) && (s[k] > 90) == (want[k] > 90));
            assert!(hue, "stock lights quad ({i}, {j}): {s:?}, band {want:?}");
            if !close(cel.px(x, y), want, 2) {
                wrong.push((i, j));
            }
        }
        if !wrong.is_empty() {
            bad.push(format!("[{cfg}]: {} quads not lit so, first {:?}", wrong.len(), &wrong[..wrong.len().min(4)]));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// The same grid under `specular=on`, each quad after a shininess of its own (`SCENE_GRID_SPEC`:
/// 1, a highlight where N.H = 0.888 passes the threshold 0.5, or 20, none): each quad's centre
/// is its lit band plus the specular product (0.5 grey) or the band alone, as stock lights them
/// brighter or not. The toon program reads the shininess from the driver, which hands a
/// glMaterial between primitives over only at its next vertex flush: the glMaterial must make
/// celgl bind the program again (before it did, pixel mode gave the 288 quads of shininess 20
/// the highlight of the shininess before).
#[test]
fn a_shininess_between_small_primitives_reaches_the_next() {
    let lit = grid_lit_bands();
    let env = [("SCENE_GRID_SPEC", "1")];
    let stock = render("material_grid", N, N, None, &env).image;
    let mut bad = Vec::new();
    for cfg in ["specular=on", "specular=on,mode=vertex", "specular=on,mode=split", "specular=on,mode=pixel"] {
        let cel = render("material_grid", N, N, Some(cfg), &env).image;
        let mut wrong = Vec::new();
        for (i, j, x, y) in grid_centres() {
            let band = lit[(i + 2 * j) % 4];
            let shiny = (i + j) % 2 == 0;
            let want = band.map(|c| if shiny { c.saturating_add(128) } else { c });
            let want = [want[0], want[1], want[2], band[3]];
            // Stock: a red quad with the highlight has green in it, one without has none.
            if band == lit[0] {
                let s = stock.px(x, y);
                assert!(if shiny { s[1] > 90 } else { s[1] < 30 }, "stock quad ({i}, {j}): {s:?}");
            }
            if !close(cel.px(x, y), want, 3) {
                wrong.push(((i, j), cel.px(x, y), want, stock.px(x, y)));
            }
        }
        if !wrong.is_empty() {
            let first = &wrong[..wrong.len().min(3)];
            bad.push(format!("[{cfg}]: {} quads not so, first (quad, celgl, want, stock) {first:?}", wrong.len()));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// The same grid, then a yellow diffuse and quads over the middle with no glMaterial
/// (`SCENE_GRID_AFTER`): they take the yellow material's lit band, as stock lights them. celgl
/// takes the glMaterials between the grid's quads without its model (the glBegin lane, issue
/// 10), this one too, and must still give the model the last before auto colours the middle
/// quads on the CPU from it (tried: auto fails so without `context::materials_in`).
#[test]
fn the_last_material_of_a_run_of_small_primitives_reaches_the_model() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let yellow = Material { ambient: [0.0, 0.0, 0.0, 1.0], diffuse: [1.0, 1.0, 0.0, 1.0], ..values::STD_MATERIAL };
    let (_, ci) = l.bands(&yellow);
    let env = [("SCENE_GRID_AFTER", "1")];
    let stock = render("material_grid", N, N, None, &env).image.px(N / 2, N / 2);
    assert!(stock[0] > 100 && stock[1] > 100 && stock[2] < 20, "stock lights the middle yellow: {stock:?}");
    let bad = centre_in_every_mode("material_grid", &env, ci);
    assert!(bad.is_empty(), "{bad:#?}");
}

/// The same grid, with calls GL rejects between glBegin and glEnd inside two of its quads (the
/// middle one and the last: `SCENE_GRID_REJECT`), with and without a glMaterial between the
/// quads: the rejected calls change nothing, so every quad's centre still takes the lit band
/// (the two quads with them in split mode: stock's colour, as designed), as stock draws every
/// quad lit. celgl hands most of these short primitives to the driver
/// without its drawing side (the glBegin lane, `Draw::lane`), so this is where it must still
/// see that the program is inside one: the model taking the glDisable(GL_LIGHTING) would draw
/// the quads after it stock-lit (tried: it fails so when the forbidden exports do not read the
/// lane's own flag, `context::lane_primitive_open`, as it did without the lane's `INSIDE` count
/// before).
#[test]
fn calls_rejected_inside_a_run_of_small_primitives_change_nothing() {
    let lit = grid_lit_bands();
    let mut bad = Vec::new();
    for cfg in ["", "mode=vertex", "mode=split", "mode=pixel"] {
        for same in [false, true] {
            let mut env = vec![("SCENE_GRID_REJECT", "1")];
            if same {
                env.push(("SCENE_GRID_SAME", "1"));
            }
            let stock = render("material_grid", N, N, None, &env).image;
            let cel = render("material_grid", N, N, Some(cfg), &env).image;
            let (n, mut wrong) = (24, Vec::new());
            for (i, j, x, y) in grid_centres() {
                let want = lit[if same { 0 } else { (i + 2 * j) % 4 }];
                let s = stock.px(x, y);
                assert!((0..3).all(|k| (s[k] > 40) == (want[k] > 0)), "stock lights quad ({i}, {j}): {s:?}");
                // The split path hands a primitive it records to the driver at a rejected
                // call, which then draws it as stock (`crate::begin_end`).
                let rejected_in = (i, j) == (n / 2, n / 2) || (i, j) == (n - 1, n - 1);
                let c = cel.px(x, y);
                let right = close(c, want, 2) || (rejected_in && close(c, s, 2));
                if !right {
                    wrong.push((i, j));
                }
            }
            if !wrong.is_empty() {
                bad.push(format!(
                    "[{cfg}] same material {same}: {} quads not lit, first {:?}",
                    wrong.len(),
                    &wrong[..wrong.len().min(4)]
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// glShadeModel(GL_FLAT): GL lights a flat-shaded triangle once, at its provoking vertex (the
/// third of each GL_TRIANGLES triple), and fills it with that colour; celgl must give each face
/// the band of its provoking vertex (issue 9, item 4). The stock driver draws the same mesh
/// with one colour per triangle to say which pixel belongs to which triangle; the band of each
/// triangle comes from its provoking vertex's L.n in f64. Checked on the program path: display
/// lists, and immediate mode in pixel mode.
#[test]
fn flat_shading_gives_each_face_the_band_of_its_provoking_vertex() {
    // Triangle k's provoking vertex, in the scene's order.
    let provoking: Vec<V3> = flat_provoking().into_iter().map(|(i, j)| flat_vertex(i, j)).collect();
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let (cs, ci) = l.bands(&values::STD_MATERIAL);
    let mut bad = Vec::new();
    for (list, cfg) in [(true, ""), (true, "mode=vertex"), (true, "mode=pixel"), (false, "mode=pixel")] {
        let mut env = vec![];
        if list {
            env.push(("SCENE_LIST", "1"));
        }
        let mut id_env = env.clone();
        id_env.push(("SCENE_IDS", "1"));
        let ids = render("flat_mesh", N, N, None, &id_env).image;
        let cel = render("flat_mesh", N, N, Some(cfg), &env).image;
        let (checked, wrong) = check_faces(&ids, &cel, |k| {
            let &p = provoking.get(k)?;
            let t = l.t(p, p);
            // f32 against f64 at the threshold: not checked.
            ((t - 0.5).abs() >= 1e-3).then_some(if t >= 0.5 { ci } else { cs })
        });
        assert!(checked > 5000, "list={list} [{cfg}]: only {checked} pixels on the mesh");
        if wrong != 0 {
            bad.push(format!("list={list} [{cfg}]: {wrong} of {checked} pixels not their face's band"));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// glCallLists compiled into a display list names its lists with the list base current when
/// the list runs, not when it was compiled (spec 5.4; issue 9, item 5). The list is compiled
/// under the base of a lit list and run under the base of one that turns lighting off: stock
/// draws the unlit sphere and celgl must leave it exactly so (before, the model followed the
/// compile-time name, bound the toon program for a lit draw and shaded the unlit sphere).
/// Run under the lit list's base, it is shaded: the background and the two toon bands.
#[test]
fn call_lists_in_a_list_use_the_base_at_execution() {
    let mut bad = Vec::new();
    let stock = render("list_base_exec", N, N, None, &[]).image;
    let lit_env = [("SCENE_BASE_LIT", "1")];
    let stock_lit = render("list_base_exec", N, N, None, &lit_env).image;
    assert!(stock.distinct_colours() <= 2, "stock: the unlit sphere is one colour on the background");
    assert!(stock.diff_count(&stock_lit) > 1000, "the two lists draw differently");
    for cfg in ["", "mode=vertex", "mode=pixel", "mode=split"] {
        let d = render("list_base_exec", N, N, Some(cfg), &[]).image.diff_count(&stock);
        if d != 0 {
            bad.push(format!("unlit [{cfg}]: {d} pixels differ from stock"));
        }
        let lit = render("list_base_exec", N, N, Some(cfg), &lit_env).image;
        if lit.distinct_colours() > 3 {
            bad.push(format!("lit [{cfg}]: {} colours, not the toon bands", lit.distinct_colours()));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// Textures on several units, of every target, with every texture-coordinate generation
/// mode and texture environment the program reproduces, are shaded, not passed through
/// (issue 9, item 10): the sphere with a 2D checker (object linear, modulate), a 1D ramp (eye
/// linear, add) and a cube map (reflection map, decal). The oracle is the stock driver's own
/// texturing: at each pixel celgl's band colour (its untextured image, C_s or C_i) must come
/// out of the texture units exactly as stock textures that colour on unlit geometry. A pixel
/// may differ by 2 per channel: the driver's fixed-function texturing and the toon program
/// each round once to 8 bits (1 each), and neither filters (nearest texels). A texel boundary
/// lies where the interpolated coordinate is within rounding of it, so a few pixels may pick
/// the neighbouring texel: at most one pixel in 200 of the sphere.
#[test]
fn textures_on_every_unit_and_target_are_shaded_as_fixed_function_textures_them() {
    textured_as_fixed_function(&[], &["mode=pixel"]);
}

/// As above with two more units past the fourth under GL_COMBINE (INTERPOLATE by the
/// environment colour with the primary alpha; ADD_SIGNED with another unit's texel at scale
/// 2, alpha MODULATE at scale 2): before, the lists were drawn stock and immediate mode took
/// the CPU ramp (issue 9, fidelity 3).
#[test]
fn combine_environments_on_units_past_the_fourth_are_shaded_as_fixed_function_textures_them() {
    textured_as_fixed_function(&[("SCENE_COMBINE", "1")], &["", "mode=split", "mode=vertex", "mode=pixel"]);
}

/// The same with unit 6 under GL_COMBINE4_NV (NV_texture_env_combine4: ADD_SIGNED of two
/// products, the fourth argument a texel's alpha, GL_ZERO through ONE_MINUS_SRC_COLOR, the
/// crossbar): before, the lists were drawn stock and immediate mode took the CPU ramp.
#[test]
fn combine4_environments_are_shaded_as_fixed_function_textures_them() {
    textured_as_fixed_function(&[("SCENE_COMBINE", "4")], &["", "mode=split", "mode=vertex", "mode=pixel"]);
}

/// The multitex scene with `extra` in its environment, lists under "", vertex and pixel,
/// immediate mode under `immediate`: each sphere pixel as stock textures its band colour.
fn textured_as_fixed_function(extra: &[(&'static str, &'static str)], immediate: &[&str]) {
    let m = values::STD_MATERIAL;
    let (cs, ci) = values::std_lighting([1.0, 1.0, 1.0, 0.0]).bands(&m);
    let colour = |c: [u8; 4]| format!("{},{},{}", c[0] as f64 / 255.0, c[1] as f64 / 255.0, c[2] as f64 / 255.0);
    let mut bad = Vec::new();
    for list in [false, true] {
        let mut env = extra.to_vec();
        if list {
            env.push(("SCENE_LIST", "1"));
        }
        let (cs_s, ci_s) = (colour(cs), colour(ci));
        let unlit = |c: &str| render("multitex", N, N, None, &[env.clone(), vec![("SCENE_UNLIT", c)]].concat()).image;
        let (stock_s, stock_i) = (unlit(&cs_s), unlit(&ci_s));
        let configs: &[&str] = if list { &["", "mode=vertex", "mode=pixel"] } else { immediate };
        for cfg in configs {
            let bands = render("sphere_dir", N, N, Some(cfg), &[]).image;
            let cel = render("multitex", N, N, Some(cfg), &env).image;
            let (mut wrong, mut sphere) = (0, 0);
            for y in 0..N {
                for x in 0..N {
                    let b = bands.px(x, y);
                    let oracle = if b == cs {
                        stock_s.px(x, y)
                    } else if b == ci {
                        stock_i.px(x, y)
                    } else {
                        continue; // background
                    };
                    sphere += 1;
                    if !close(cel.px(x, y), oracle, 2) {
                        wrong += 1;
                    }
                }
            }
            eprintln!("list {list} [{cfg}]: {wrong} of {sphere}");
            if sphere < N * N / 3 || wrong * 200 > sphere {
                cel.save_png(&artifact_dir().join(format!("multitex-{}{list}-{cfg}.png", extra.len())));
                bad.push(format!("list {list} [{cfg}]: {wrong} of {sphere} sphere pixels differ"));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// Under glShadeModel(GL_FLAT) the whole lit colour of a face is its provoking vertex's, the
/// material's colour included: with glColorMaterial and a colour per vertex, each face of the
/// faceted mesh takes the band colours of its provoking vertex's colour (crackberg's terrain;
/// before, the band was flat but the colours were interpolated across the face). Same bounds
/// as the test above: every pixel, to 2 per channel.
#[test]
fn flat_shading_takes_the_provoking_vertex_colour_too() {
    // As the scene computes the vertex (and its colour from it), in f32.
    let provoking: Vec<V3> =
        flat_provoking().into_iter().map(|(i, j)| flat_vertex(i, j).map(|c| c as f32 as f64)).collect();
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let mut bad = Vec::new();
    for (list, cfg) in [(true, ""), (true, "mode=vertex"), (true, "mode=pixel"), (false, ""), (false, "mode=pixel")] {
        let mut env = vec![("SCENE_CM", "1")];
        if list {
            env.push(("SCENE_LIST", "1"));
        }
        let ids = render("flat_mesh", N, N, None, &[("SCENE_IDS", "1")]).image;
        let cel = render("flat_mesh", N, N, Some(cfg), &env).image;
        let (checked, wrong) = check_faces(&ids, &cel, |k| {
            let &p = provoking.get(k)?;
            let t = l.t(p, p);
            if (t - 0.5).abs() < 1e-3 {
                return None;
            }
            let c = [0.5 + 0.5 * p[0], 0.5 + 0.5 * p[1], 0.5 + 0.5 * p[2], 1.0];
            let (cs, ci) = l.bands(&Material { ambient: c, diffuse: c, emission: [0.0, 0.0, 0.0, 1.0] });
            Some(if t >= 0.5 { ci } else { cs })
        });
        assert!(checked > 5000, "list={list} [{cfg}]: only {checked} pixels on the mesh");
        if wrong != 0 {
            bad.push(format!("list {list} [{cfg}]: {wrong} of {checked} pixels not the provoking vertex's colour"));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// A display list that switches lighting and texturing between its own draws (xscreensaver's
/// lavalite; issue 9, item 10): an unlit textured quad, the lit sphere, an unlit grey quad.
/// The lit sphere must get the seed's two colours by L.n at every pixel (before, the whole list
/// was drawn stock: smooth Gouraud shading), the unlit quads and the background exactly the
/// stock driver's pixels, and the state after the list (current program, lighting, texturing,
/// binding, active unit, errors) what stock leaves. Also with the draws in lists of their own
/// called between the switches, compiled with GL_COMPILE_AND_EXECUTE, called twice, called
/// under the program's own shader (drawn with it throughout, as stock) and then without, and
/// after 24 switches around off-screen triangles (more than the 8 spare switch lists the last
/// submission kept before a first compile: the list was drawn stock, as lament's were).
#[test]
fn a_list_that_switches_lighting_between_its_draws_shades_its_lit_draws() {
    let e = expect_sphere([1.0, 1.0, 1.0, 0.0]);
    let state = |out: &str| out.lines().find(|l| l.starts_with("state ")).unwrap_or("").to_string();
    let px_size = 2.4 / N as f64;
    let mut bad = Vec::new();
    for how in ["", "nested", "cae", "twice", "own", "many"] {
        let env = [("SCENE_SWITCH", how)];
        let stock = render("list_switch", N, N, None, &env);
        assert!(state(&stock.stdout).contains("program=0 lighting=1 texture_2d=0"), "{}", stock.stdout);
        let corners = (0..N * N).filter(|&i| stock.image.px(i % N, i / N) != [0, 0, 0, 0]).count();
        let sphere = check_toon(&stock.image, &e);
        assert!(sphere.fraction() < 0.5, "[{how}] stock is not toon-shaded: the check tells them apart");
        assert!(corners > sphere.groups[0].surface + 200, "[{how}] stock draws the corner quads");
        for cfg in ["", "mode=vertex", "mode=pixel", "mode=split", "mode=off"] {
            let r = render("list_switch", N, N, Some(cfg), &env);
            if state(&r.stdout) != state(&stock.stdout) {
                bad.push(format!(
                    "[{how}] [{cfg}] after the list: {} (stock: {})",
                    state(&r.stdout),
                    state(&stock.stdout)
                ));
            }
            let mut off_sphere = 0;
            for y in 0..N {
                for x in 0..N {
                    let (u, v) = pixel_uv(x, y, N, N);
                    let s = sphere_sample_unit(u, v);
                    let sphere_or_edge = s.surf.is_some() || s.edge < e.edge_px * px_size;
                    if cfg == "mode=off" || how == "own" || !sphere_or_edge {
                        off_sphere += (r.image.px(x, y) != stock.image.px(x, y)) as usize;
                    }
                }
            }
            if off_sphere != 0 {
                bad.push(format!("[{how}] [{cfg}]: {off_sphere} pixels off the lit sphere differ from stock"));
            }
            if cfg == "mode=off" || how == "own" {
                continue; // the own shader's frame is all stock's
            }
            let rep = check_toon(&r.image, &e);
            let g = &rep.groups[0];
            let banded = g.lit * 10 >= g.surface && g.shadow * 10 >= g.surface && g.other == 0;
            if rep.fraction() < 0.995 || !banded {
                bad.push(format!(
                    "[{how}] [{cfg}]: sphere {:.3} of pixels match the toon bands (lit {} shadow {} other {} of {})",
                    rep.fraction(),
                    g.lit,
                    g.shadow,
                    g.other,
                    g.surface
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// A display list that binds its texture itself (another name than the one bound when it is
/// called, here texture 0) is shaded with that texture: the sphere's band colours modulated by
/// the checker, as the immediate-mode textured scene (issue 9: the list's draws were judged by
/// the texture bound before the list, incomplete, and drawn untextured).
#[test]
fn a_list_that_binds_its_own_texture_is_shaded_with_it() {
    for cfg in ["", "mode=pixel", "mode=vertex"] {
        let img = render("textured", N, N, Some(cfg), &[("SCENE_TEX_IN_LIST", "1")]).image;
        check_toon(&img, &expect_textured()).assert_toon(&format!("textured_in_list[{cfg}]"), &img);
    }
}

/// glShadeModel(GL_FLAT) with four lights, each its own band, and a colour per vertex
/// (glColorMaterial): GL fills each face with its provoking vertex's colour, so each face must
/// have the per-light toon colour of its provoking vertex, C = a_m (a_scene + sum a_i) +
/// d_m sum_i [t_i >= 0.5] d_i (issue 9: only the first three lights' t were flat, and the
/// colours were interpolated across the face). From a list and in immediate mode, every mode,
/// one- and two-sided.
#[test]
fn flat_shading_with_four_lights_takes_the_provoking_vertex_bands_and_colour() {
    let provoking: Vec<V3> =
        flat_provoking().into_iter().map(|(i, j)| flat_vertex(i, j).map(|c| c as f32 as f64)).collect();
    let mut l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    for (pos, d) in [
        ([-1.0, 0.3, 0.5, 0.0], [0.3, 0.1, 0.1, 1.0]),
        ([0.0, -1.0, 0.4, 0.0], [0.1, 0.3, 0.1, 1.0]),
        ([-0.5, -0.5, 1.0, 0.0], [0.1, 0.1, 0.3, 1.0]),
    ] {
        // As the scene gives them, in f32.
        let pos = pos.map(|c: f64| c as f32 as f64);
        let diffuse = d.map(|c: f64| c as f32 as f64);
        l.lights.push(Light { pos, ambient: [0.0, 0.0, 0.0, 1.0], diffuse });
    }
    let mut bad = Vec::new();
    let cases = [
        (true, ""),
        (true, "mode=vertex"),
        (true, "mode=pixel"),
        (false, ""),
        (false, "mode=vertex"),
        (false, "mode=pixel"),
    ];
    let ids = render("flat_mesh", N, N, None, &[("SCENE_IDS", "1")]).image;
    for ((list, cfg), two) in cases.into_iter().flat_map(|c| [(c, false), (c, true)]) {
        let mut env = vec![("SCENE_CM", "1"), ("SCENE_FLAT_LIGHTS", "1")];
        if list {
            env.push(("SCENE_LIST", "1"));
        }
        if two {
            env.push(("SCENE_TWO_SIDE", "1")); // the faces seen are front faces
        }
        let cel = render("flat_mesh", N, N, Some(cfg), &env).image;
        let (checked, wrong) = check_faces(&ids, &cel, |k| {
            let &p = provoking.get(k)?;
            let dots = l.dots(p, p);
            if dots.iter().any(|t| (t - 0.5).abs() < 1e-3) {
                return None; // f32 against f64 at a threshold
            }
            let c = [0.5 + 0.5 * p[0], 0.5 + 0.5 * p[1], 0.5 + 0.5 * p[2], 1.0];
            let mut out = [0.0, 0.0, 0.0, 1.0];
            for (ch, o) in out.iter_mut().enumerate().take(3) {
                let mut v = l.model_ambient[ch] * c[ch];
                for (li, t) in l.lights.iter().zip(&dots) {
                    v += li.ambient[ch] * c[ch];
                    if *t >= 0.5 {
                        v += li.diffuse[ch] * c[ch];
                    }
                }
                *o = v;
            }
            Some(to_bytes(out))
        });
        assert!(checked > 5000, "list={list} [{cfg}]: only {checked} pixels on the mesh");
        if wrong != 0 {
            bad.push(format!(
                "list {list} two-sided {two} [{cfg}]: {wrong} of {checked} pixels not the provoking vertex's colour"
            ));
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}
