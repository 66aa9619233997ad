//! GL state changed for a draw and put back by scopes: each guard changes the state in its
//! constructor and restores what the program had in `Drop`, so no path can change a piece of
//! state and forget to put it back (after apitrace's FakeUnpackScope and glutin's
//! MakeCurrentGuard). Guards that live across hook calls (a primitive from glBegin to glEnd)
//! are stored with the primitive; a context that goes away with a primitive in progress
//! forgets them instead of touching a context that may be gone (see `Draw::forget`).
//!
//! The current colour, normal and texture coordinate are not in a guard: they are put back
//! from the model at the end of the draw (the program may set them inside the primitive).

use crate::glc::*;
use crate::real::call;
use celgl::gl as e;
use celgl::state::GlState;

/// Another texture unit selected; the program's active unit selected again on drop.
pub struct ActiveUnit {
    back: u32,
}

impl ActiveUnit {
    /// Selects `unit` (an index) until dropped; `st` says which unit the program had active.
    pub fn select(unit: u32, st: &GlState) -> ActiveUnit {
        call!(glActiveTexture(e::TEXTURE0 + unit));
        ActiveUnit { back: st.active_texture as u32 }
    }
}

impl Drop for ActiveUnit {
    fn drop(&mut self) {
        call!(glActiveTexture(e::TEXTURE0 + self.back));
    }
}

/// Lighting switched off; switched on again on drop when the program had it on.
pub struct LightingOff {
    was_on: bool,
}

impl LightingOff {
    /// Switches fixed-function lighting off.
    pub fn new(st: &GlState) -> LightingOff {
        call!(glDisable(e::LIGHTING));
        LightingOff { was_on: st.lighting.enabled }
    }
}

impl Drop for LightingOff {
    fn drop(&mut self) {
        if self.was_on {
            call!(glEnable(e::LIGHTING));
        }
    }
}

/// Flat shading while the program's is smooth (when `wanted`).
pub struct FlatShading {
    active: bool,
}

impl FlatShading {
    /// Flat shading if `wanted` and the program's model is smooth.
    pub fn new(wanted: bool, st: &GlState) -> FlatShading {
        let active = wanted && st.shade_model == e::SMOOTH;
        if active {
            call!(glShadeModel(e::FLAT));
        }
        FlatShading { active }
    }
}

impl Drop for FlatShading {
    fn drop(&mut self) {
        if self.active {
            call!(glShadeModel(e::SMOOTH));
        }
    }
}

/// Face culling changed for drawing one face at a time; the program's enable and face back
/// on drop.
pub struct Culling {
    enabled: bool,
    mode: u32,
}

impl Culling {
    /// Enables culling (the faces are chosen with [`Culling::cull`]).
    pub fn new(st: &GlState) -> Culling {
        call!(glEnable(e::CULL_FACE));
        Culling { enabled: st.cull_face, mode: st.cull_face_mode }
    }

    /// Culls `face`.
    pub fn cull(&self, face: u32) {
        call!(glCullFace(face));
    }
}

impl Drop for Culling {
    fn drop(&mut self) {
        if !self.enabled {
            call!(glDisable(e::CULL_FACE));
        }
        call!(glCullFace(self.mode));
    }
}

/// Whether the program culls `face` itself (then celgl draws nothing for it).
pub fn program_culls(st: &GlState, face: u32) -> bool {
    st.cull_face && (st.cull_face_mode == face || st.cull_face_mode == e::FRONT_AND_BACK)
}

/// The program's client vertex-array state, saved and put back on drop.
pub struct ClientArrays(());

impl ClientArrays {
    /// Saves the client vertex-array state.
    pub fn save() -> ClientArrays {
        call!(glPushClientAttrib(GL_CLIENT_VERTEX_ARRAY_BIT));
        ClientArrays(())
    }
}

impl Drop for ClientArrays {
    fn drop(&mut self) {
        call!(glPopClientAttrib());
    }
}

/// A toon program bound in place of fixed function (the program had none of its own bound:
/// the plan passes such draws through); fixed function again on drop.
pub struct ProgramBound(());

impl ProgramBound {
    /// Marks the program the caller has just bound.
    pub fn bound() -> ProgramBound {
        ProgramBound(())
    }
}

impl Drop for ProgramBound {
    fn drop(&mut self) {
        call!(glUseProgram(0));
    }
}

/// The CPU ramp path's texture unit: 1D texturing with the ramp, GL_MODULATE, and (weights)
/// colour sum; all switched off on drop, the colour sum as the program had it and its
/// secondary colour back to 0.
pub struct RampUnit {
    unit: u32,
    /// The program's active unit (it cannot change inside a primitive).
    back: u32,
    weights: bool,
    color_sum: bool,
}

impl RampUnit {
    /// Sets the unit up for the ramp texture that `tex` makes (it runs while the unit is
    /// active); `weights` also enables colour sum.
    pub fn new(unit: u32, weights: bool, st: &GlState, tex: impl FnOnce() -> u32) -> RampUnit {
        let _unit = ActiveUnit::select(unit, st);
        call!(glEnable(e::TEXTURE_1D));
        // The unit is celgl's own; GL_MODULATE makes texel x toon colour.
        call!(glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE as i32));
        call!(glBindTexture(e::TEXTURE_1D, tex()));
        if weights {
            call!(glEnable(GL_COLOR_SUM));
        }
        RampUnit { unit, back: st.active_texture as u32, weights, color_sum: st.color_sum }
    }

    /// Binds another ramp texture on the unit.
    pub fn bind(&self, tex: u32, st: &GlState) {
        let _unit = ActiveUnit::select(self.unit, st);
        call!(glBindTexture(e::TEXTURE_1D, tex));
    }
}

impl Drop for RampUnit {
    fn drop(&mut self) {
        call!(glActiveTexture(e::TEXTURE0 + self.unit));
        call!(glDisable(e::TEXTURE_1D));
        call!(glActiveTexture(e::TEXTURE0 + self.back));
        if self.weights {
            if !self.color_sum {
                call!(glDisable(GL_COLOR_SUM));
            }
            call!(glSecondaryColor3f(0.0, 0.0, 0.0));
        }
    }
}
