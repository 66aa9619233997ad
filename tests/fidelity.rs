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
