//! The offscreen scenes of tests/offscreen.rs (which runs the default, `auto`) rendered in
//! each explicit mode, with the same toon checks:
//! - `vertex`: the seed's runtime step on the CPU, per-vertex signed L.n as a ramp coordinate;
//! - `split`: immediate mode cut along the band boundaries on the CPU, flat band colours;
//! - `pixel`: per-pixel L.n from the interpolated, renormalised normal (GLSL);
//! - `smooth`: immediate-mode triangles refined towards the smooth surface their normals
//!   describe, then split (lists and arrays per pixel).
//!
//! The skip margins come from rasterising each scene's tessellation and cover per-pixel as well
//! as per-vertex interpolation.
//!
//! Needs gcc, libosmesa6-dev, libglu1-mesa-dev, and `cargo build --release`.

mod common;

use common::*;

const N: usize = 256;

/// The scene checks, once per mode.
macro_rules! mode_tests {
    ($module:ident, $config:literal) => {
        mod $module {
            use super::*;

            const CONFIG: Option<&str> = Some($config);

            fn draw(scene: &str) -> Image {
                render(scene, N, N, CONFIG, &[]).image
            }

            fn check(name: &str, img: &Image, e: &Expectation) -> Report {
                check_expect(&format!("{}_{name}", stringify!($module)), img, e)
            }

            #[test]
            fn sphere_dir() {
                check("sphere_dir", &draw("sphere_dir"), &expect_sphere([1.0, 1.0, 1.0, 0.0]));
            }

            /// Each triangle its own primitive, the modelview, the light and GL_NORMALIZE
            /// changed between them with the picture the same (the split path reuses a
            /// primitive's light set-up for the next only where these are equal).
            #[test]
            fn sphere_turns() {
                check("sphere_turns", &draw("sphere_turns"), &expect_sphere([1.0, 1.0, 1.0, 0.0]));
            }

            /// Each triangle its own primitive with nothing between them that makes celgl
            /// put back what it keeps from one to the next (mode=vertex keeps lighting off and
            /// its ramp unit): the same sphere, and afterwards the program's state (the scene
            /// checks the current colours, lighting, texturing and the active unit itself).
            #[test]
            fn sphere_pertri_kept() {
                check("sphere_pertri_kept", &draw("sphere_pertri_kept"), &expect_sphere([1.0, 1.0, 1.0, 0.0]));
            }

            #[test]
            fn sphere_pos() {
                check("sphere_pos", &draw("sphere_pos"), &expect_sphere([2.0, 1.5, 3.0, 1.0]));
            }

            #[test]
            fn ellipsoid_normalize() {
                check("ellipsoid_normalize", &draw("ellipsoid_normalize"), &expect_ellipsoid());
            }

            #[test]
            fn colormat() {
                check("colormat", &draw("colormat"), &expect_colormat());
            }

            #[test]
            fn textured() {
                check("textured", &draw("textured"), &expect_textured());
            }

            #[test]
            fn two_sided() {
                check("two_sided", &draw("two_sided"), &expect_two_sided());
            }

            #[test]
            fn degenerate_small_and_huge_normals() {
                for name in ["degenerate_small", "degenerate_huge"] {
                    check(name, &draw(name), &expect_sphere([1.0, 1.0, 1.0, 0.0]));
                }
            }

            #[test]
            fn variants() {
                check("variants", &draw("variants"), &expect_variants());
            }

            /// Coarse tessellation, where interpolation matters most.
            #[test]
            fn coarse_sphere() {
                let env = [("SCENE_LAT", "8"), ("SCENE_LON", "16")];
                let e = expect_sphere_tess([1.0, 1.0, 1.0, 0.0], 8, 16);
                check("coarse_sphere", &render("sphere_dir", N, N, CONFIG, &env).image, &e);
            }

            /// Unlit drawing is untouched.
            #[test]
            fn unlit_is_bit_identical() {
                let a = render("unlit", N, N, None, &[]).image;
                let b = draw("unlit");
                let d = a.diff_count(&b);
                if d != 0 {
                    a.save_png(&artifact_dir().join(format!("{}_unlit_stock.png", stringify!($module))));
                    b.save_png(&artifact_dir().join(format!("{}_unlit_cel.png", stringify!($module))));
                }
                assert_eq!(d, 0, "unlit scene differs from stock in {d} pixels ({})", $config);
            }
        }
    };
}

mode_tests!(vertex, "mode=vertex");
mode_tests!(split, "mode=split");
mode_tests!(pixel, "mode=pixel");
mode_tests!(smooth, "mode=smooth");

fn coarse(config: &str) -> Image {
    render("sphere_dir", N, N, Some(config), &[("SCENE_LAT", "8"), ("SCENE_LON", "16")]).image
}

/// mode=split puts the boundary where mode=vertex does (both threshold the linearly
/// interpolated signed L.n): on the coarse sphere, where interpolation matters most, the two
/// images agree.
#[test]
fn split_matches_vertex_on_coarse_sphere() {
    let d = coarse("mode=split").diff_count(&coarse("mode=vertex"));
    eprintln!("coarse sphere: split vs vertex differ in {d} pixels");
    assert!(d < 150, "mode=split and mode=vertex differ in {d} pixels");
}

/// mode=pixel is really a different mode: on the coarse sphere its image differs from
/// mode=vertex (both pass the checks above).
#[test]
fn pixel_differs_from_vertex_on_coarse_sphere() {
    let d = coarse("mode=pixel").diff_count(&coarse("mode=vertex"));
    eprintln!("coarse sphere: pixel vs vertex differ in {d} pixels");
    assert!(d > 50, "mode=pixel and mode=vertex images differ in only {d} pixels");
}

/// Primitives far longer than the split path's streaming chunk (a triangle strip, a
/// two-sided quad strip, a line strip; `long_prims` in scene.c) give, pixel for pixel, the
/// image of the same triangles and segments drawn as many short primitives: streaming cuts
/// and draws exactly what splitting the whole primitive would. The CPU path (`mode=vertex`),
/// which draws a two-sided primitive in chunks, is held to the same.
#[test]
fn long_primitives_match_short_ones() {
    for config in ["mode=split", "mode=vertex"] {
        let long = render("long_prims", N, N, Some(config), &[]).image;
        let short = render("long_prims", N, N, Some(config), &[("SCENE_LONG_SHORT", "1")]).image;
        let d = long.diff_count(&short);
        eprintln!("long_prims {config}: long vs short primitives differ in {d} pixels");
        assert_eq!(d, 0, "{config}: one long primitive and short ones differ in {d} pixels");
        assert!(long.distinct_colours() >= 4, "{config}: the scene shows its bands");
    }
    let stock = render("long_prims", N, N, None, &[]).image;
    assert!(stock.diff_count(&render("long_prims", N, N, Some("mode=split"), &[]).image) > 1000, "celgl shades it");
}
