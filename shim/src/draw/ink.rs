//! The ink pass (`celgl::plan::Pass::Ink`, the method in `celgl::ink`): the draw's geometry
//! again with its front faces culled and its back faces as wide lines of the ink program.
//! Lists and arrays are drawn again by their hooks under [`InkState`]; immediate-mode
//! primitives from the vertices kept as they came ([`Ink::primitive`]) or, on the split path,
//! from the primitive's own triangles batched beside its band pieces ([`Ink::triangles`]),
//! never from the pieces (their cut edges would be outlined too). Without the ink program
//! (no GLSL, or it failed to build) immediate mode gets the classic fixed-function outline
//! under the same culling and lines (`InkState::fixed`); without GLSL, so do the lists and
//! arrays the plan leaves stock (`celgl::plan::fixed_ink`, `Draw::fixed_ink_again`).

use super::scope::{ClientArrays, InkState};
use crate::real::call;
use celgl::gl as e;
use celgl::state::GlState;

/// At most this many vertices of one primitive are kept for its outline; a longer primitive
/// is drawn without one (its memory stays bounded).
pub const MAX_KEPT: usize = 1 << 20;

/// Keeps a vertex for the outline, up to [`MAX_KEPT`] (a primitive with more gets none).
#[inline]
pub fn keep(kept: &mut Vec<[f32; 4]>, v: [f32; 4]) {
    if kept.len() < MAX_KEPT {
        kept.push(v);
    }
}

/// What the ink pass draws with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ink {
    /// The ink program (`crate::shader::build_ink`).
    pub program: u32,
    /// The line width in pixels (`celgl::ink::line_width`), or the hull's offset.
    pub width: f32,
    /// The hull method: the location of the program's offset uniform (else lines).
    pub hull: Option<i32>,
    /// The lines' `u_facing` location and value (`crate::shader::ink_sources`).
    pub facing: Option<(i32, f32)>,
    /// Silhouettes drawn (false under `outline-method=screen`, which draws them at the swap).
    pub silhouette: bool,
    /// Creases drawn too (`crease=DEG`, immediate mode: from the same vertices).
    pub crease: Option<super::crease::Crease>,
    /// The classic fixed-function outline in this colour instead of the ink program (a
    /// driver without GLSL, or the program could not be built; immediate mode only, whose
    /// inked primitives are polygons: nothing in them is a line or a point the program's
    /// front-face discard would have had to spare).
    pub fixed: Option<[u8; 3]>,
    /// Two-sided lighting (an open surface whose back faces show): instead of the back faces,
    /// the outline of the open surface the consecutive primitives make (its border and folds,
    /// `celgl::ink::open_outline`), drawn with these lines when the split batch is drawn.
    pub open: Option<super::crease::Crease>,
}

impl Ink {
    /// The ink state for drawing again, until dropped.
    pub fn state(self, st: &GlState) -> InkState {
        match self.fixed {
            Some(rgb) => InkState::fixed(st, rgb, self.width),
            None => InkState::new(st, self.program, self.width, self.hull, self.facing),
        }
    }

    /// An immediate-mode primitive again from its kept vertices (positions only: the ink
    /// program reads nothing else). The current attributes are untouched.
    pub fn primitive(self, st: &GlState, mode: u32, verts: &[[f32; 4]]) {
        if verts.is_empty() || verts.len() >= MAX_KEPT {
            return;
        }
        if self.silhouette {
            let _ink = self.state(st);
            // Triangles of no area count as back faces: without them, as triangles.
            match celgl::ink::faced_triangles(mode, verts) {
                None => {
                    call!(glBegin(mode));
                    for v in verts {
                        call!(glVertex4f(v[0], v[1], v[2], v[3]));
                    }
                }
                Some(idx) => {
                    call!(glBegin(e::TRIANGLES));
                    for &i in &idx {
                        let v = verts[i as usize];
                        call!(glVertex4f(v[0], v[1], v[2], v[3]));
                    }
                }
            }
            call!(glEnd());
        }
        if let Some(c) = self.crease {
            c.draw_triangles(st, &celgl::ink::triangles_of(mode, verts));
        }
    }

    /// The open surface of two-sided primitives (triangles, 4 floats a vertex, drawn under the
    /// current matrices): its border and folds as lines, and its creases.
    pub fn open_triangles(self, st: &GlState, xyzw: &[f32]) {
        // As `celgl::ink::triangles_of(GL_TRIANGLES, ..)`: divided by w, those with a vertex at
        // w = 0 left out; in one pass.
        let tris: Vec<[glam::Vec3; 3]> = xyzw
            .chunks_exact(12)
            .filter_map(|t| {
                let at = |k: usize| (t[k + 3] != 0.0).then(|| glam::Vec3::new(t[k], t[k + 1], t[k + 2]) / t[k + 3]);
                Some([at(0)?, at(4)?, at(8)?])
            })
            .collect();
        if let Some(lines) = self.open {
            lines.draw_open_outline(st, &tris);
        }
        if let Some(c) = self.crease {
            c.draw_triangles(st, &tris);
        }
    }

    /// Triangles again from client memory, 4 floats a vertex; the program's client arrays
    /// put back.
    pub fn triangles(self, st: &GlState, xyzw: &[f32]) {
        let n = xyzw.len() / 4;
        if n == 0 {
            return;
        }
        if let Some(c) = self.crease {
            let verts: Vec<[f32; 4]> = xyzw.chunks_exact(4).map(|v| [v[0], v[1], v[2], v[3]]).collect();
            c.draw_triangles(st, &celgl::ink::triangles_of(e::TRIANGLES, &verts));
        }
        if !self.silhouette {
            return;
        }
        // Triangles of no area count as back faces: left out.
        let faced: Vec<f32>;
        let (xyzw, n) = {
            let verts = xyzw.as_chunks::<4>().0;
            match celgl::ink::faced_triangles(e::TRIANGLES, verts) {
                None => (xyzw, n),
                Some(idx) => {
                    faced = idx.iter().flat_map(|&i| verts[i as usize]).collect();
                    (&faced[..], idx.len())
                }
            }
        };
        if n == 0 {
            return;
        }
        let _ink = self.state(st);
        let _arrays = ClientArrays::save();
        call!(glBindBuffer(e::ARRAY_BUFFER, 0));
        for a in [e::COLOR_ARRAY, e::TEXTURE_COORD_ARRAY, e::FOG_COORD_ARRAY, e::SECONDARY_COLOR_ARRAY] {
            call!(glDisableClientState(a));
        }
        call!(glEnableClientState(e::VERTEX_ARRAY));
        // The driver reads the array during glDrawArrays only, while `xyzw` is alive.
        call!(glVertexPointer(4, e::FLOAT, 16, xyzw.as_ptr() as *const _));
        call!(glDrawArrays(e::TRIANGLES, 0, n as i32));
    }
}
