//! Materials that change per vertex, flat shading in immediate mode, and glMaterial under
//! glColorMaterial (issue 9, items 2 and 4, and piglit's dlist-color-material). Each case is
//! judged by the seed's formula for the material GL says applies, with the stock driver's own
//! lighting checking first that the scene is what the formula assumes.
//!
//! Needs gcc, libosmesa6-dev, libglu1-mesa-dev, and `cargo build --release`.

mod common;

use common::*;

const N: usize = 128;

/// Every mode, auto (the default) first.
const MODES: [&str; 4] = ["", "mode=split", "mode=vertex", "mode=pixel"];

fn red() -> Material {
    Material { ambient: [0.9, 0.1, 0.1, 1.0], diffuse: [0.9, 0.1, 0.1, 1.0], emission: [0.0, 0.0, 0.0, 1.0] }
}

fn blue() -> Material {
    Material { ambient: [0.1, 0.2, 0.9, 0.5], diffuse: [0.1, 0.2, 0.9, 0.5], emission: [0.0, 0.0, 0.0, 1.0] }
}

/// The part of `material_strip` a pixel centre lies in: (upper strip, red half), or None near
/// the quad that blends the two materials (x in [-0.125, 0], with 2 pixels either side).
fn strip_part(x: usize, y: usize) -> Option<(bool, bool)> {
    let (u, v) = pixel_uv(x, y, N, N);
    let margin = 2.0 * 2.4 / N as f64;
    if u > -0.125 - margin && u < margin {
        return None;
    }
    Some((v > 0.0, u < 0.0))
}

/// glMaterial between glBegin and glEnd changes the material of the vertices after it (spec
/// 2.6.3, 2.14.3): a strip switching from red to blue (alpha 0.5, blended over black) in the
/// middle of the primitive shows red's band on its left part and blue's, at half intensity, on
/// its right, in immediate mode and in a display list, filled and under glPolygonMode(GL_LINE),
/// one- and two-sided (moebius draws its net so), untextured and under a white texture
/// (GL_MODULATE: the same colours, by the textured paths), in every mode. The upper strip is lit (L.n = 0.577), the lower in shadow (L.n < 0): the
/// lit and the shadow colour of both materials are checked. Stock draws the same scene with
/// Gouraud lighting of the same materials (checked first, on the same pixels).
#[test]
fn material_changes_inside_a_primitive_show_in_the_bands() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let lit_dir = [0.0, 0.0, 1.0];
    let shadow_dir = norm([-0.6, -0.6, 0.529]);
    let mut bad = Vec::new();
    for (list, line, two_side, tex) in (0..16).map(|i| (i & 1 != 0, i & 2 != 0, i & 4 != 0, i & 8 != 0)) {
        {
            let mut env = vec![];
            for (on, var) in
                [(list, "SCENE_LIST"), (line, "SCENE_LINE"), (two_side, "SCENE_TWO_SIDE"), (tex, "SCENE_TEX")]
            {
                if on {
                    env.push((var, "1"));
                }
            }
            let what = format!("list={list} line={line} two_side={two_side} tex={tex}");
            // The expectation of a pixel: (Gouraud, toon band), alpha applied as blending does.
            let expect = |upper: bool, left: bool| {
                let m = if left { red() } else { blue() };
                let a = if line { 1.0 } else { m.diffuse[3] };
                let n = if upper { lit_dir } else { shadow_dir };
                let t = l.t([0.0; 3], n);
                let (cs, ci) = l.bands_f(&m);
                let gouraud: [f64; 4] =
                    [0, 1, 2, 3].map(|k| (cs[k] + t.max(0.0) * l.lights[0].diffuse[k] * m.diffuse[k]).clamp(0.0, 1.0));
                let band = if t >= 0.5 { ci } else { cs };
                let scale = |c: [f64; 4]| to_bytes([c[0] * a, c[1] * a, c[2] * a, 1.0]);
                (scale(gouraud), scale(band))
            };
            let stock = render("material_strip", N, N, None, &env).image;
            let mut drawn = Vec::new();
            let mut stock_wrong = 0;
            for y in 0..N {
                for x in 0..N {
                    let p = stock.px(x, y);
                    if p[..3] == [0, 0, 0] {
                        continue;
                    }
                    let Some((upper, left)) = strip_part(x, y) else { continue };
                    if !close([p[0], p[1], p[2], 255], expect(upper, left).0, 2) {
                        stock_wrong += 1;
                    }
                    drawn.push((x, y, upper, left));
                }
            }
            assert!(drawn.len() > if line { 300 } else { 5000 }, "{what}: stock drew only {} pixels", drawn.len());
            assert_eq!(stock_wrong, 0, "{what}: stock is not the Gouraud lighting the test assumes");
            for cfg in MODES {
                let cel = render("material_strip", N, N, Some(cfg), &env).image;
                let mut wrong = [0usize; 4];
                for &(x, y, upper, left) in &drawn {
                    let p = cel.px(x, y);
                    if !close([p[0], p[1], p[2], 255], expect(upper, left).1, 2) {
                        wrong[(upper as usize) * 2 + left as usize] += 1;
                    }
                }
                if wrong.iter().any(|&w| w != 0) {
                    cel.save_png(
                        &artifact_dir().join(format!("material_strip_{list}_{line}_{two_side}_{tex}_{cfg}.png")),
                    );
                    bad.push(format!(
                        "{what} [{cfg}]: wrong pixels (lower blue, lower red, upper blue, upper red) = {wrong:?} of {}",
                        drawn.len()
                    ));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// piglit's dlist-color-material: while GL_COLOR_MATERIAL is on, the tracked property follows
/// the current colour (spec 2.14.3), so a glMaterial of that property from a display list
/// changes nothing (Mesa ignores it, immediate or listed). The quad drawn afterwards is lit
/// with the property green: stock's Gouraud colour is checked for that, and celgl's lit band
/// must be the seed's C_i of the same material, in every mode, for a quad drawn in immediate
/// mode and one drawn from a list.
#[test]
fn a_listed_material_of_a_tracked_property_changes_nothing() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let green = [0.0, 1.0, 0.0, 1.0];
    let t = l.t([0.0; 3], [0.0, 0.0, 1.0]);
    let mut bad = Vec::new();
    for cm in ["diffuse", "ambient"] {
        let mut m = values::STD_MATERIAL;
        if cm == "diffuse" {
            m.diffuse = green;
        } else {
            m.ambient = green;
        }
        let (cs, ci) = l.bands_f(&m);
        let gouraud = to_bytes([0, 1, 2, 3].map(|k| cs[k] + t * l.lights[0].diffuse[k] * m.diffuse[k]));
        for list in [false, true] {
            let mut env = vec![("SCENE_CM", cm)];
            if list {
                env.push(("SCENE_LIST", "1"));
            }
            let stock = render("dlist_color_material", N, N, None, &env).image.px(N / 2, N / 2);
            assert!(close(stock, gouraud, 2), "{cm} list={list}: stock {stock:?}, Gouraud {gouraud:?}");
            for cfg in MODES {
                let c = render("dlist_color_material", N, N, Some(cfg), &env).image.px(N / 2, N / 2);
                if !close(c, to_bytes(ci), 2) {
                    bad.push(format!("{cm} list={list} [{cfg}]: {c:?}, want C_i {:?}", to_bytes(ci)));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// glShadeModel(GL_FLAT) in immediate mode (issue 9, item 4): GL lights each triangle once, at
/// its provoking vertex (the third of each GL_TRIANGLES triple), so every face of the faceted
/// `flat_mesh` has one colour, the band of its provoking vertex's normal. The stock driver
/// draws the mesh unlit with one colour per triangle to say which pixel belongs to which.
/// Checked in every mode for immediate mode (the split and CPU paths drew smooth bands
/// across flat faces) and for the list, with one material, and with a colour per vertex under
/// glColorMaterial, one- and two-sided (crackberg does both): the face takes its provoking
/// vertex's colour too.
#[test]
fn flat_shading_in_immediate_mode_gives_each_face_its_provoking_band() {
    let vertex = flat_vertex;
    // Triangle k's provoking vertex (i, j), in the scene's order.
    let provoking = flat_provoking();
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let colour = |i: usize, j: usize| {
        let c = [[0.9, 0.2, 0.2, 1.0], [0.2, 0.9, 0.3, 1.0], [0.2, 0.3, 0.9, 1.0]][(i + j) % 3];
        Material { ambient: c, diffuse: c, emission: [0.0, 0.0, 0.0, 1.0] }
    };
    let mut bad = Vec::new();
    for (list, colours, two_side) in (0..8).map(|i| (i & 1 != 0, i & 2 != 0, i & 4 != 0)) {
        let mut env: Vec<(&str, &str)> = if list { vec![("SCENE_LIST", "1")] } else { vec![] };
        let mut id_env = env.clone();
        id_env.push(("SCENE_IDS", "1"));
        let ids = render("flat_mesh", N, N, None, &id_env).image;
        if colours {
            env.push(("SCENE_FLAT_COLORS", "1"));
        }
        if two_side {
            // The faces seen are front faces: stock draws the same image two-sided.
            let one = render("flat_mesh", N, N, None, &env).image;
            env.push(("SCENE_TWO_SIDE", "1"));
            assert_eq!(render("flat_mesh", N, N, None, &env).image.diff_count(&one), 0, "stock, two-sided");
        }
        for cfg in MODES {
            let cel = render("flat_mesh", N, N, Some(cfg), &env).image;
            let (checked, wrong) = check_faces(&ids, &cel, |k| {
                let &(i, j) = provoking.get(k)?;
                let p = vertex(i, j);
                let t = l.t(p, p);
                if (t - 0.5).abs() < 1e-3 {
                    return None; // f32 against f64 at the threshold
                }
                let (cs, ci) = l.bands(&if colours { colour(i, j) } else { values::STD_MATERIAL });
                Some(if t >= 0.5 { ci } else { cs })
            });
            let what = format!("list={list} colours={colours} two_side={two_side} [{cfg}]");
            assert!(checked > 5000, "{what}: only {checked} pixels on the mesh");
            if wrong != 0 {
                bad.push(format!("{what}: {wrong} of {checked} pixels not their face's band"));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}

/// A diffuse alpha that fades across a primitive (a glMaterial per vertex, or a glColor under
/// glColorMaterial: xscreensaver sonar's sweep) fades in the toon colour as GL interpolates it:
/// every pixel of the lit strip is the lit band C_i times the alpha interpolated linearly in x,
/// blended over black, in every mode, immediate and from a list (issue 9: the split path drew
/// each piece in one colour, its last vertex's, so the fade came in steps). Stock draws the
/// same fade on its Gouraud colour (checked first).
#[test]
fn an_alpha_that_fades_inside_a_primitive_fades_in_the_band() {
    let l = values::std_lighting([1.0, 1.0, 1.0, 0.0]);
    let t = l.t([0.0; 3], [0.0, 0.0, 1.0]);
    let (_, ci) = l.bands_f(&values::STD_MATERIAL);
    let gouraud: Vec<f64> = (0..3)
        .map(|k| {
            let m = &values::STD_MATERIAL;
            let s = m.emission[k] + (l.model_ambient[k] + l.lights[0].ambient[k]) * m.ambient[k];
            (s + t * l.lights[0].diffuse[k] * m.diffuse[k]).min(1.0)
        })
        .collect();
    let px = 2.4 / N as f64;
    let mut bad = Vec::new();
    for (cm, list) in [(false, false), (false, true), (true, false), (true, true)] {
        let mut env = vec![];
        if cm {
            env.push(("SCENE_CM", "1"));
        }
        if list {
            env.push(("SCENE_LIST", "1"));
        }
        // Pixels inside the strip (a pixel from its edges), with the alpha GL interpolates there.
        let pixels: Vec<(usize, usize, f64)> = (0..N * N)
            .filter_map(|i| {
                let (x, y) = (i % N, i / N);
                let (u, v) = pixel_uv(x, y, N, N);
                (u.abs() < 1.0 - px && v.abs() < 0.5 - px).then_some((x, y, (1.0 - u) / 2.0))
            })
            .collect();
        let faded = |c: &[f64], a: f64| to_bytes([c[0] * a, c[1] * a, c[2] * a, 1.0]);
        let rgb = |p: [u8; 4]| [p[0], p[1], p[2], 255];
        let stock = render("alpha_fade", N, N, None, &env).image;
        let stock_wrong =
            pixels.iter().filter(|&&(x, y, a)| !close(rgb(stock.px(x, y)), faded(&gouraud, a), 2)).count();
        assert_eq!(stock_wrong, 0, "cm={cm} list={list}: stock is not the fade the test assumes");
        for cfg in MODES {
            let cel = render("alpha_fade", N, N, Some(cfg), &env).image;
            let wrong = pixels.iter().filter(|&&(x, y, a)| !close(rgb(cel.px(x, y)), faded(&ci, a), 2)).count();
            if wrong != 0 {
                bad.push(format!("cm={cm} list={list} [{cfg}]: {wrong} of {} pixels not C_i faded", pixels.len()));
            }
        }
    }
    assert!(bad.is_empty(), "{bad:#?}");
}
