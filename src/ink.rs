//! Ink outlines (silhouettes) drawn from the intercepted geometry: the lit geometry drawn a
//! second time with its front faces culled and its back faces as wide lines in the ink colour.
//! Where a back face meets a front face (the silhouette) half of each line lies outside the
//! model and shows; the other half, and every other back-face line, lies behind the front
//! surface and is hidden by the depth test. The plan asks for it as [`crate::plan::Pass::Ink`].
//!
//! A display list is outlined by calling it again. Its state effects then run twice in the
//! driver: [`repeatable`] says whether that is harmless (every effect sets a value, so running
//! it again gives the same state, and the second run's geometry sees the first run's
//! transforms), and the model replays them once, as before.

use crate::gl;
use crate::ops::StateOp;

/// The width of the lines drawn for an outline `outline` pixels wide outside the silhouette:
/// the line is centred on the silhouette edge, so half of it shows.
pub fn line_width(outline: u32) -> f32 {
    2.0 * outline as f32
}

/// How deep nested lists are followed before a list counts as not repeatable.
const MAX_NESTING: usize = 8;

/// How many ops are looked at before a list counts as not repeatable (a list of more is
/// outlined only if it is cheaper to look at than this).
const MAX_OPS: usize = 1 << 16;

/// Whether calling display lists a second time, right after the first call, draws the same
/// geometry under the same transforms and leaves the driver's state as one call leaves it,
/// with the ink state (culling, polygon mode, depth test, program) kept: no matrix operation
/// outside a glPushMatrix/glPopMatrix pair of its own (a glTranslate would move the second
/// drawing and the program's matrix), no change of culling, polygon mode, depth test or
/// program, no attribute push left unbalanced, and nested lists the same (glCallLists
/// offsets depend on a list base the first call may change: not repeatable). `start_mode` is
/// the matrix mode when the lists are called; `ops_of` gives a list's recorded ops (None: an
/// empty or unknown list, which does nothing).
pub fn repeatable<'a>(
    lists: impl IntoIterator<Item = u32>,
    start_mode: gl::GLenum,
    ops_of: &impl Fn(u32) -> Option<&'a [StateOp]>,
) -> bool {
    let mut w = Repeat { mode: start_mode, unit: 0, depths: Vec::new(), attrib: 0, budget: MAX_OPS };
    lists.into_iter().all(|l| w.list(l, 0, ops_of)) && w.depths.iter().all(|&(_, d)| d == 0) && w.attrib == 0
}

/// The walk of [`repeatable`].
struct Repeat {
    mode: gl::GLenum,
    /// The active texture unit relative to the call's (texture matrix stacks are per unit).
    unit: u32,
    /// Pushes not yet popped, per matrix stack (mode, unit).
    depths: Vec<((gl::GLenum, u32), i32)>,
    attrib: i32,
    budget: usize,
}

impl Repeat {
    fn depth(&mut self) -> &mut i32 {
        let key = (self.mode, if self.mode == gl::TEXTURE { self.unit } else { 0 });
        let i = match self.depths.iter().position(|&(k, _)| k == key) {
            Some(i) => i,
            None => {
                self.depths.push((key, 0));
                self.depths.len() - 1
            }
        };
        &mut self.depths[i].1
    }

    fn list<'a>(&mut self, l: u32, nesting: usize, ops_of: &impl Fn(u32) -> Option<&'a [StateOp]>) -> bool {
        let Some(ops) = ops_of(l) else { return true };
        if nesting >= MAX_NESTING || ops.len() > self.budget {
            return false;
        }
        self.budget -= ops.len();
        for op in ops {
            let ok = match *op {
                StateOp::MatrixMode(m) => {
                    self.mode = m;
                    true
                }
                StateOp::ActiveTexture(u) => {
                    // Relative to the unit active at the call: only equality matters.
                    self.unit = u.wrapping_add(1);
                    true
                }
                StateOp::PushMatrix => {
                    *self.depth() += 1;
                    true
                }
                StateOp::PopMatrix => {
                    let d = self.depth();
                    *d -= 1;
                    *d >= 0
                }
                StateOp::LoadMatrix(_) | StateOp::MultMatrix(_) => *self.depth() > 0,
                StateOp::PushAttrib(_) => {
                    self.attrib += 1;
                    true
                }
                StateOp::PopAttrib => {
                    self.attrib -= 1;
                    self.attrib >= 0
                }
                StateOp::Enable(cap, _) => ![gl::CULL_FACE, gl::DEPTH_TEST, gl::LIGHTING].contains(&cap),
                StateOp::CullFace(_) | StateOp::PolygonMode(..) | StateOp::UseProgram(_) => false,
                StateOp::CallListOffset(_) | StateOp::ListBase(_) => false,
                StateOp::CallList(n) => self.list(n, nesting + 1, ops_of),
                _ => true,
            };
            if !ok {
                return false;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Mat4, Vec3};

    fn check(lists: &[Vec<StateOp>], call: &[u32]) -> bool {
        let of = |l: u32| lists.get(l as usize).map(|v| v.as_slice());
        repeatable(call.iter().copied(), gl::MODELVIEW, &of)
    }

    #[test]
    fn set_only_lists_are_repeatable_relative_matrix_changes_are_not() {
        let m = Mat4::from_translation(Vec3::X);
        let gears = vec![StateOp::ShadeModel(gl::FLAT), StateOp::Normal(Vec3::Z), StateOp::Draw];
        let pushed = vec![StateOp::PushMatrix, StateOp::MultMatrix(m), StateOp::Draw, StateOp::PopMatrix];
        let moved = vec![StateOp::MultMatrix(m), StateOp::Draw];
        let loaded = vec![StateOp::LoadMatrix(m), StateOp::Draw];
        let unbalanced = vec![StateOp::PushMatrix, StateOp::Draw];
        let popped = vec![StateOp::PopMatrix, StateOp::Draw];
        let other_mode = vec![
            StateOp::PushMatrix,
            StateOp::MatrixMode(gl::PROJECTION),
            StateOp::MultMatrix(m),
            StateOp::MatrixMode(gl::MODELVIEW),
            StateOp::PopMatrix,
        ];
        let culls = vec![StateOp::Enable(gl::CULL_FACE, false), StateOp::Draw];
        let textured = vec![StateOp::Enable(gl::TEXTURE_2D, true), StateOp::BindTexture(gl::TEXTURE_2D, 3)];
        let lists = vec![gears, pushed, moved, loaded, unbalanced, popped, other_mode, culls, textured];
        for (l, want) in
            [(0, true), (1, true), (2, false), (3, false), (4, false), (5, false), (6, false), (7, false), (8, true)]
        {
            assert_eq!(check(&lists, &[l]), want, "list {l}");
        }
        assert!(check(&lists, &[0, 1, 8, 99]), "a run of repeatable lists (99: unknown, draws nothing)");
        assert!(!check(&lists, &[0, 2]));
        // Nested: a list calling a repeatable one is; calling one that moves is not.
        let nested =
            vec![vec![StateOp::CallList(1)], pushed_list(m), vec![StateOp::CallList(3)], vec![StateOp::MultMatrix(m)]];
        assert!(check(&nested, &[0]));
        assert!(!check(&nested, &[2]));
        // A list that calls itself is cut off at the nesting limit.
        let selfish = vec![vec![StateOp::CallList(0)]];
        assert!(!check(&selfish, &[0]));
        // A push in one list popped by the next of the run balances.
        let split = vec![vec![StateOp::PushMatrix, StateOp::MultMatrix(m)], vec![StateOp::PopMatrix]];
        assert!(check(&split, &[0, 1]));
        assert!(!check(&split, &[0]));
    }

    fn pushed_list(m: Mat4) -> Vec<StateOp> {
        vec![StateOp::PushMatrix, StateOp::MultMatrix(m), StateOp::Draw, StateOp::PopMatrix]
    }

    #[test]
    fn the_line_is_twice_the_outline() {
        assert_eq!(line_width(0), 0.0);
        assert_eq!(line_width(3), 6.0);
    }
}
