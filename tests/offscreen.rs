//! Offscreen integration tests: legacy GL 1.x scenes (tests/scenes/scene.c,
//! OSMesa) rendered stock and under the celgl preload, checked against an
//! independent model of celgl's documented toon shading.
//!
//! Needs gcc, libosmesa6-dev, libglu1-mesa-dev, and `cargo build --release`
//! (for target/release/libcelgl_shim.so) before `cargo test --release`.

mod common;

use common::*;

const N: usize = 256;
const DEFAULT: Option<&str> = Some("");

fn cel(scene: &str) -> Render {
    render(scene, N, N, DEFAULT, &[])
}

fn stock(scene: &str) -> Render {
    render(scene, N, N, None, &[])
}

fn check(name: &str, img: &Image, e: &Expectation) -> Report {
    let r = check_toon(img, e);
    r.assert_toon(name, img);
    r
}

// --- the harness itself -----------------------------------------------------

/// The stock (no preload) sphere is smoothly shaded: many colours, and it
/// follows GL's Gouraud lighting, C_s + max(L·n, 0) d_l d_m, per the model.
/// This shows the geometry model is right and that the toon checks can fail.
#[test]
fn stock_sphere_is_gouraud_not_two_tone() {
    let img = stock("sphere_dir").image;
    let colours = img.distinct_colours();
    eprintln!("stock sphere_dir: {colours} distinct colours");
    assert!(colours > 100, "stock render has only {colours} colours");

    let e = expect_sphere([1.0, 1.0, 1.0, 0.0]);
    let bounds = t_bounds(&e.mesh, &e.lighting, N, N);
    let (cs, ci) = e.lighting.bands_f(&e.materials[0]);
    let shade = |t: f64| to_bytes([0, 1, 2, 3].map(|k| cs[k] + t.max(0.0) * (ci[k] - cs[k])));
    let (mut total, mut ok) = (0usize, 0usize);
    for y in 0..N {
        for x in 0..N {
            let (u, v) = pixel_uv(x, y, N, N);
            let s = sphere_sample_unit(u, v);
            let (Some(surf), Some((lo, hi))) = (s.surf, bounds[y * N + x]) else {
                continue;
            };
            if s.edge < 1.5 * 2.4 / N as f64 {
                continue;
            }
            let t = e.lighting.t(surf.p, surf.n);
            let (a, b) = (shade(lo.min(t)), shade(hi.max(t)));
            let got = img.px(x, y);
            total += 1;
            if (0..4).all(|k| got[k] as i32 >= a[k] as i32 - 2 && got[k] as i32 <= b[k] as i32 + 2) {
                ok += 1;
            }
        }
    }
    eprintln!("stock gouraud: {ok}/{total}");
    assert!(total > 30000);
    assert!(ok as f64 >= 0.99 * total as f64, "stock Gouraud model: {ok}/{total}");

    // And the toon check rejects it.
    let r = check_toon(&img, &e);
    r.print("stock_sphere_dir_as_toon");
    assert!(r.fraction() < 0.9, "toon check accepted a stock image");
}

/// Every lit scene, rendered stock, follows GL's own lighting under the
/// harness's geometry and material model (positions, normals, facing, back
/// material, colour material, texture, variants): the model is validated
/// against the driver, independently of celgl.
#[test]
fn stock_scenes_follow_gouraud_model() {
    let cases: Vec<(&str, Expectation)> = vec![
        ("sphere_dir", expect_sphere([1.0, 1.0, 1.0, 0.0])),
        ("sphere_pos", expect_sphere([2.0, 1.5, 3.0, 1.0])),
        ("ellipsoid_normalize", expect_ellipsoid()),
        ("colormat", expect_colormat()),
        ("textured", expect_textured()),
        ("two_lights", expect_two_lights()),
        ("two_sided", expect_two_sided()),
        ("variants", expect_variants()),
    ];
    for (name, e) in cases {
        let img = stock(name).image;
        let (ok, total) = gouraud_match(&img, &e, 3);
        eprintln!("[stock {name}] Gouraud model: {ok}/{total}");
        if (ok as f64) < 0.98 * total as f64 {
            img.save_png(&artifact_dir().join(format!("stock_{name}.png")));
        }
        assert!(total > 10000, "[stock {name}] too few surface pixels: {total}");
        assert!(ok as f64 >= 0.98 * total as f64, "[stock {name}] Gouraud model: {ok}/{total}");
    }
}

// --- lit scenes under celgl --------------------------------------------------

/// tests/modes.rs `sphere_turns`, under the default settings.
#[test]
fn sphere_turns() {
    let img = cel("sphere_turns").image;
    check("sphere_turns", &img, &expect_sphere([1.0, 1.0, 1.0, 0.0]));
}

#[test]
fn sphere_dir() {
    let img = cel("sphere_dir").image;
    check("sphere_dir", &img, &expect_sphere([1.0, 1.0, 1.0, 0.0]));
}

#[test]
fn sphere_pos() {
    let img = cel("sphere_pos").image;
    check("sphere_pos", &img, &expect_sphere([2.0, 1.5, 3.0, 1.0]));
}

#[test]
fn ellipsoid_normalize() {
    let img = cel("ellipsoid_normalize").image;
    check("ellipsoid_normalize", &img, &expect_ellipsoid());
}

#[test]
fn colormat() {
    let img = cel("colormat").image;
    let e = expect_colormat();
    // assert_toon checks every group (sphere) shows both of its own bands.
    check("colormat", &img, &e);
    // The four objects' band colours are all distinct from each other.
    assert_eq!(distinct_band_colours(&e), 8);
}

#[test]
fn textured() {
    let img = cel("textured").image;
    check("textured", &img, &expect_textured());
}

#[test]
fn two_sided() {
    let img = cel("two_sided").image;
    check("two_sided", &img, &expect_two_sided());
}

#[test]
fn variants() {
    let img = cel("variants").image;
    check("variants", &img, &expect_variants());
}

/// A coarse tessellation (8 x 16): the boundary follows the facets; the skip
/// margin comes from rasterising the same tessellation.
#[test]
fn coarse_sphere() {
    let env = [("SCENE_LAT", "8"), ("SCENE_LON", "16")];
    let e = expect_sphere_tess([1.0, 1.0, 1.0, 0.0], 8, 16);
    let img = render("sphere_dir", N, N, DEFAULT, &env).image;
    check("coarse_sphere", &img, &e);
}

#[test]
fn threshold_moves_boundary() {
    let img = render("sphere_dir", N, N, Some("threshold=0.3"), &[]).image;
    let mut e = expect_sphere([1.0, 1.0, 1.0, 0.0]);
    e.threshold = 0.3;
    let r = check("threshold_0.3", &img, &e);
    let d = check_toon(&cel("sphere_dir").image, &expect_sphere([1.0, 1.0, 1.0, 0.0]));
    eprintln!("lit pixels: threshold 0.3 {} vs default {}", r.groups[0].lit, d.groups[0].lit);
    assert!(r.groups[0].lit > d.groups[0].lit + 1000, "lower threshold must light more of the sphere");
}

// --- degenerate normals --------------------------------------------------------

#[test]
fn degenerate_small_and_huge_normals() {
    for name in ["degenerate_small", "degenerate_huge"] {
        let img = cel(name).image;
        check(name, &img, &expect_sphere([1.0, 1.0, 1.0, 0.0]));
    }
}

/// A directional light of a tiny or huge direction (1e-20, 1e25 times (1, 1, 1)) lights as its
/// direction does, GL's rule: the sphere's bands as under (1, 1, 1), in immediate mode (strips
/// auto gives the toon program after the first) and from arrays. (The toon program normalizes
/// only plain directions without its robust selects; these are not.)
#[test]
fn tiny_and_huge_light_directions_light_as_their_direction() {
    for scene in ["sphere_dir", "arrays_sphere"] {
        for scale in ["1e-20", "1e25"] {
            let img = render(scene, N, N, DEFAULT, &[("SCENE_LIGHT_SCALE", scale)]).image;
            check(&format!("{scene}_light_{scale}"), &img, &expect_sphere([1.0, 1.0, 1.0, 0.0]));
        }
    }
}

/// Zero and NaN normals: every surface pixel is exactly one of the two band
/// colours (no NaN garbage); for zero normals, all C_s.
#[test]
fn degenerate_zero_and_nan_normals() {
    let e = expect_sphere([1.0, 1.0, 1.0, 0.0]);
    let (cs, ci) = e.lighting.bands(&e.materials[0]);
    for name in ["degenerate_zero", "degenerate_nan"] {
        let img = cel(name).image;
        let (mut surface, mut n_s, mut n_i, mut bg_bad) = (0, 0, 0, 0);
        for y in 0..N {
            for x in 0..N {
                let (u, v) = pixel_uv(x, y, N, N);
                let s = sphere_sample_unit(u, v);
                if s.edge < 1.5 * 2.4 / N as f64 {
                    continue;
                }
                let got = img.px(x, y);
                if s.surf.is_none() {
                    bg_bad += (got != [0, 0, 0, 0]) as usize;
                    continue;
                }
                surface += 1;
                n_s += close(got, cs, 1) as usize;
                n_i += close(got, ci, 1) as usize;
            }
        }
        eprintln!("[{name}] surface {surface} C_s {n_s} C_i {n_i} background bad {bg_bad}");
        let save = || {
            let p = artifact_dir().join(format!("{name}.png"));
            img.save_png(&p);
            p.display().to_string()
        };
        assert_eq!(bg_bad, 0, "[{name}] background changed ({})", save());
        assert_eq!(n_s + n_i, surface, "[{name}] pixels of neither band colour ({})", save());
        if name == "degenerate_zero" {
            assert_eq!(n_s, surface, "[{name}] zero normals must give C_s everywhere ({})", save());
        }
    }
}

// --- things that must not change ------------------------------------------------

#[test]
fn unlit_is_bit_identical() {
    let a = stock("unlit").image;
    let b = cel("unlit").image;
    assert!(a.distinct_colours() > 50, "unlit scene is too plain to be a test");
    let d = a.diff_count(&b);
    if d != 0 {
        a.save_png(&artifact_dir().join("unlit_stock.png"));
        b.save_png(&artifact_dir().join("unlit_cel.png"));
    }
    assert_eq!(d, 0, "unlit scene differs from stock in {d} pixels");
}

#[test]
fn mixed_restores_state() {
    let s = stock("mixed");
    let c = cel("mixed");
    assert!(s.stdout.starts_with("state "), "stock stdout: {:?}", s.stdout);
    assert_eq!(c.stdout, s.stdout, "GL state after drawing differs from stock");

    // Outside the sphere (and its 2-pixel rim) the image must equal stock.
    let mut diff = 0;
    let mut nonblack = 0;
    for y in 0..N {
        for x in 0..N {
            let (u, v) = pixel_uv(x, y, N, N);
            if (u * u + v * v).sqrt() < 1.0 + 2.0 * 2.4 / N as f64 {
                continue;
            }
            let (a, b) = (s.image.px(x, y), c.image.px(x, y));
            nonblack += (a != [0, 0, 0, 0]) as usize;
            diff += (a != b) as usize;
        }
    }
    assert!(nonblack > 1000, "the unlit parts of mixed are missing ({nonblack} pixels)");
    if diff != 0 {
        s.image.save_png(&artifact_dir().join("mixed_stock.png"));
        c.image.save_png(&artifact_dir().join("mixed_cel.png"));
    }
    assert_eq!(diff, 0, "unlit parts of mixed differ from stock in {diff} pixels");

    // The sphere itself is cel-shaded; the corners are not background here,
    // so check only the sphere's pixels.
    let sample = |u: f64, v: f64| {
        let s = sphere_sample_unit(u, v);
        if s.surf.is_none() {
            // Outside: not checked here (compared with stock above).
            Sample { surf: None, edge: 0.0 }
        } else {
            s
        }
    };
    let mut e = expect_sphere([1.0, 1.0, 1.0, 0.0]);
    e.sample = &sample;
    check("mixed", &c.image, &e);
}

// --- configuration ----------------------------------------------------------------

#[test]
fn unknown_config_key_warns_once() {
    let r = render("sphere_dir", N, N, Some("bogus=1"), &[]);
    eprintln!("stderr with bogus=1: {:?}", r.stderr);
    let naming: Vec<&str> = r.stderr.lines().filter(|l| l.contains("bogus")).collect();
    assert_eq!(naming.len(), 1, "expected exactly one stderr line naming `bogus`, stderr was {:?}", r.stderr);
    let d = cel("sphere_dir").image;
    assert_eq!(r.image.diff_count(&d), 0, "bogus=1 changed the image");
    // And it is still the cel image, not stock.
    check("bogus_config", &r.image, &expect_sphere([1.0, 1.0, 1.0, 0.0]));
}
