//! The program executor (`Path::Program`): the toon GLSL program (`crate::shader`) bound around
//! a draw the driver evaluates: a display list, an array draw, or an immediate-mode primitive
//! in pixel mode or with normals from an array. The program reads the fixed-function state as
//! the driver executes the draw, so lists and buffers need nothing special.
//!
//! Needs from the plan: the shading key, per-pixel or per-vertex, and the ramp unit.

use super::scope::{ProgramBound, RampBound};
use crate::gpu::Gpu;
use crate::shader::Variant;
use celgl::plan::{PassReason, Path, Plan};
use celgl::ramp::Ramp;
use celgl::state::GlState;

/// The program and its ramp, bound until dropped (the ramp is unbound first).
pub struct Binding {
    _ramp: RampBound,
    _program: ProgramBound,
}

/// Binds the variant the plan names and the weight ramp on its unit. The binding lasts as
/// long as the returned guard.
pub fn bind(gpu: &mut Gpu, ramp: &Ramp, plan: &Plan, st: &GlState) -> Result<Binding, PassReason> {
    let Path::Program { per_pixel, flat } = plan.path else { return Err(PassReason::ProgramFailed) };
    let unit = plan.ramp_unit.ok_or(PassReason::NoMultitexture)?;
    if !gpu.bind_program(ramp, unit, &Variant { key: plan.key.ok_or(PassReason::ProgramFailed)?, per_pixel, flat }) {
        return Err(PassReason::ProgramFailed);
    }
    let program = ProgramBound::bound();
    Ok(Binding { _ramp: RampBound::new(unit, st, || gpu.weight_ramp(ramp)), _program: program })
}
