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
        for inc in ["zero", "mipmap"] {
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
