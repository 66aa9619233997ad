//! The offscreen scenes of tests/offscreen.rs rendered with CELGL_CONFIG=mode=vertex (the
//! seed's runtime step on the CPU: per-vertex signed L.n as a 1D ramp coordinate; the default
//! `auto` splits instead): the same toon checks must pass.
//!
//! Needs gcc, libosmesa6-dev, libglu1-mesa-dev, and `cargo build --release`.

mod common;

use common::*;

const N: usize = 256;
const PIXEL: Option<&str> = Some("mode=vertex");

fn pixel(scene: &str) -> Image {
    render(scene, N, N, PIXEL, &[]).image
}

fn check(name: &str, img: &Image, e: &Expectation) -> Report {
    check_expect(&format!("vertex_{name}"), img, e)
}

#[test]
fn sphere_dir() {
    check("sphere_dir", &pixel("sphere_dir"), &expect_sphere([1.0, 1.0, 1.0, 0.0]));
}

#[test]
fn sphere_pos() {
    check("sphere_pos", &pixel("sphere_pos"), &expect_sphere([2.0, 1.5, 3.0, 1.0]));
}

#[test]
fn ellipsoid_normalize() {
    check("ellipsoid_normalize", &pixel("ellipsoid_normalize"), &expect_ellipsoid());
}

#[test]
fn colormat() {
    check("colormat", &pixel("colormat"), &expect_colormat());
}

#[test]
fn textured() {
    check("textured", &pixel("textured"), &expect_textured());
}

#[test]
fn two_lights() {
    check("two_lights", &pixel("two_lights"), &expect_two_lights());
}

#[test]
fn two_sided() {
    check("two_sided", &pixel("two_sided"), &expect_two_sided());
}

#[test]
fn degenerate_small_and_huge_normals() {
    for name in ["degenerate_small", "degenerate_huge"] {
        check(name, &pixel(name), &expect_sphere([1.0, 1.0, 1.0, 0.0]));
    }
}

#[test]
fn variants() {
    check("variants", &pixel("variants"), &expect_variants());
}

/// Coarse tessellation: per-pixel normals make the boundary smoother than the
/// facets; the rasterised margins cover both.
#[test]
fn coarse_sphere() {
    let env = [("SCENE_LAT", "8"), ("SCENE_LON", "16")];
    let e = expect_sphere_tess([1.0, 1.0, 1.0, 0.0], 8, 16);
    let img = render("sphere_dir", N, N, PIXEL, &env).image;
    check("coarse_sphere", &img, &e);
}

/// Unlit drawing is untouched in mode=vertex as well.
#[test]
fn unlit_is_bit_identical() {
    let a = render("unlit", N, N, None, &[]).image;
    let b = pixel("unlit");
    let d = a.diff_count(&b);
    if d != 0 {
        a.save_png(&artifact_dir().join("vertex_unlit_stock.png"));
        b.save_png(&artifact_dir().join("vertex_unlit_cel.png"));
    }
    assert_eq!(d, 0, "unlit scene differs from stock in {d} pixels (mode=vertex)");
}
