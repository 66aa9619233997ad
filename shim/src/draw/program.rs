//! The program executor (`Path::Program`): the toon GLSL program (`crate::shader`) bound around
//! a draw the driver evaluates: a display list, an array draw, or an immediate-mode primitive
//! in pixel mode or with normals from an array. The program reads the fixed-function state as
//! the driver executes the draw, so lists and buffers need nothing special.
//!
//! A `vertex_material` variant reads the material from generic attributes (the driver gives a
//! program gl_FrontMaterial as it was at glBegin, so a glMaterial between glBegin and glEnd
//! would not show): they are set from the model when the program is bound, and every
//! glMaterial between glBegin and glEnd of a program-path primitive, and every glMaterial
//! compiled into a list, sets them too ([`material_call`]), so they follow the material as
//! the driver executes the calls.
//!
//! Needs from the plan: the shading key, per-pixel or per-vertex, and the ramp unit.

use super::scope::{ProgramBound, RampBound};
use crate::gpu::Gpu;
use crate::real::call;
use crate::shader::{Variant, ALL_MATERIAL_ATTRS};
use celgl::gl as e;
use celgl::plan::{PassReason, Path, Plan};
use celgl::ramp::Ramp;
use celgl::state::GlState;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// The program and its ramp, bound until dropped (the ramp is unbound first).
pub struct Binding {
    /// Which binding this is (`Draw::begin`'s fast lane asks whether the one kept is the one
    /// it planned for, without comparing variants).
    id: u64,
    /// Boxed: a binding moves at every primitive of immediate mode's program path (into the
    /// active primitive, into `Kept`, out again), and the variant is most of its size.
    variant: Box<Variant>,
    unit: u32,
    /// `GlState::material_serial` when a `model_uniforms` program's uniforms were last set.
    model_at: u64,
    _ramp: RampBound,
    _program: ProgramBound,
    _two_side: Option<TwoSideColours>,
}

impl Binding {
    /// Which binding this is.
    pub fn id(&self) -> u64 {
        self.id
    }

    /// Whether the bound variant reads the material from the per-vertex attributes.
    pub fn vertex_material(&self) -> bool {
        self.variant.vertex_material
    }

    /// The material properties its program reads from the attributes
    /// (`Variant::material_attrs`).
    pub fn material_attrs(&self) -> u8 {
        self.variant.material_attrs
    }

    /// Whether its program takes the material per primitive (`Variant::between`).
    pub fn flat_material(&self) -> bool {
        self.variant.between
    }

    /// Whether its program takes the tracked colour per primitive (`Variant::colours_between`).
    pub fn flat_colours(&self) -> bool {
        self.variant.colours_between
    }

    /// Sets the material attributes this binding's program reads to the model's material.
    pub fn material_attributes(&self, st: &GlState) {
        material_attributes(st, &self.variant);
    }

    /// Sets a `model_uniforms` program's uniforms (it is bound) where the material changed
    /// since they were set: for `Draw::begin`'s fast lane, which runs only while nothing else
    /// they hold changed (`GlState::serial`; the material does not bump it). Only a variant
    /// that takes the whole material from the model can be stale there: a vertex-material
    /// one takes the fast lane only while every property changed between its primitives
    /// comes from the attributes (`Draw::kept_reads_between_props`), and the model's part of
    /// its colours is of the others.
    pub fn model_uniforms_in(&mut self, gpu: &mut Gpu, st: &GlState) {
        let v = &self.variant;
        if v.model_uniforms && !v.vertex_material && self.model_at != st.material_serial {
            self.set_model_uniforms(gpu, st, &celgl::toon::ModelUniforms::of(&st.lighting));
        }
    }

    /// Sets its program's model uniforms (it is bound) to `u`, the model's of `st`.
    fn set_model_uniforms(&mut self, gpu: &mut Gpu, st: &GlState, u: &celgl::toon::ModelUniforms) {
        gpu.set_model_uniforms(&self.variant, u);
        self.model_at = st.material_serial;
    }
}

/// How many contexts keep a binding between draws. Global so that every export's check is one
/// relaxed load while none does (as the split batch's `PENDING`).
static KEPT: AtomicUsize = AtomicUsize::new(0);

/// Whether any context may keep a program bound between draws (then the caller asks its own).
#[inline]
pub fn any_kept() -> bool {
    KEPT.load(Ordering::Relaxed) != 0
}

/// A binding kept after its draw, so that the next draw of the same variant binds nothing:
/// binding and unbinding a program costs the driver more than a small draw (about 4 us each
/// in llvmpipe). Unbound (dropped) by the next call that could see it or needs fixed function:
/// every export draws a pending batch and drops a kept binding first, except the ones that
/// the program reads from GL's built-in state as it draws (vertex attributes, lights,
/// materials, matrices) and the draws themselves, which reuse it or drop it.
pub struct Kept(Option<Binding>);

impl Kept {
    pub fn new(b: Binding) -> Kept {
        KEPT.fetch_add(1, Ordering::AcqRel);
        Kept(Some(b))
    }

    fn take(mut self) -> Binding {
        self.0.take().expect("a kept binding holds one until taken")
    }

    /// The [`Binding::id`] of the binding it keeps.
    pub fn id(&self) -> Option<u64> {
        self.0.as_ref().map(|b| b.id)
    }

    /// Whether the binding it keeps reads the material attributes (`Binding::vertex_material`).
    pub fn vertex_material(&self) -> bool {
        self.0.as_ref().is_some_and(|b| b.vertex_material())
    }

    /// The material properties the binding it keeps reads from the attributes.
    pub fn material_attrs(&self) -> u8 {
        self.0.as_ref().map_or(0, |b| b.material_attrs())
    }

    /// Whether the binding it keeps takes the tracked colour per primitive
    /// (`Binding::flat_colours`).
    pub fn flat_colours(&self) -> bool {
        self.0.as_ref().is_some_and(|b| b.flat_colours())
    }

    /// Whether the binding it keeps draws specular highlights (from the driver's specular
    /// material and shininess).
    pub fn reads_specular(&self) -> bool {
        self.0.as_ref().is_some_and(|b| b.variant.specular.is_some())
    }

    /// Takes the binding for a primitive of the same variant (`Draw::begin`'s fast lane).
    pub fn reuse(self) -> Binding {
        self.take()
    }

    /// The context is going away: nothing may be unbound on it.
    pub fn forget(mut self) {
        std::mem::forget(self.0.take());
    }
}

impl Drop for Kept {
    fn drop(&mut self) {
        KEPT.fetch_sub(1, Ordering::AcqRel);
        // The binding (if still held) drops after this: unbound.
    }
}

/// GL_VERTEX_PROGRAM_TWO_SIDE on while the flat two-sided variant draws (the driver then takes
/// the back colours for back faces, flat-shaded as the front ones); the program's setting put
/// back on drop.
struct TwoSideColours {
    was: bool,
}

impl TwoSideColours {
    fn new() -> TwoSideColours {
        let mut v = 0i32;
        call!(glGetIntegerv(e::VERTEX_PROGRAM_TWO_SIDE, &mut v));
        if v == 0 {
            call!(glEnable(e::VERTEX_PROGRAM_TWO_SIDE));
        }
        TwoSideColours { was: v != 0 }
    }
}

impl Drop for TwoSideColours {
    fn drop(&mut self) {
        if !self.was {
            call!(glDisable(e::VERTEX_PROGRAM_TWO_SIDE));
        }
    }
}

/// Binds the variant the plan names and the weight ramp on its unit. The binding lasts as
/// long as the returned guard.
/// A binding `kept` from an earlier draw is reused when it is this variant on this unit (the
/// material attributes set again: glMaterial outside a primitive does not set them), and
/// unbound otherwise.
pub fn bind(
    gpu: &mut Gpu,
    ramp: &Ramp,
    plan: &Plan,
    st: &GlState,
    kept: &mut Option<Kept>,
    source: Source,
) -> Result<Binding, PassReason> {
    let (variant, unit) = variant_of(ramp, plan, st, source)?;
    let vertex_material = variant.vertex_material;
    let model = variant.model_uniforms.then(|| celgl::toon::ModelUniforms::of(&st.lighting));
    if let Some(k) = kept.take() {
        if k.0.as_ref().is_some_and(|b| *b.variant == variant && b.unit == unit) {
            if vertex_material {
                material_attributes(st, &variant);
            }
            let mut b = k.take();
            if let Some(u) = &model {
                b.set_model_uniforms(gpu, st, u);
            }
            return Ok(b);
        }
    }
    if !gpu.bind_program(ramp, unit, &variant, model.as_ref()) {
        return Err(PassReason::ProgramFailed);
    }
    if vertex_material {
        material_attributes(st, &variant);
    }
    let program = ProgramBound::bound();
    let two_side = variant.back_colours().then(TwoSideColours::new);
    Ok(Binding {
        id: NEXT_BINDING.fetch_add(1, Ordering::Relaxed),
        variant: Box::new(variant),
        unit,
        model_at: st.material_serial,
        _ramp: RampBound::new(unit, st, || gpu.weight_ramp(ramp)),
        _program: program,
        _two_side: two_side,
    })
}

/// The next [`Binding::id`]. Global so that ids stay unique across contexts (a binding never
/// moves between contexts, but a counter per context would need its own plumbing); only ever
/// incremented.
static NEXT_BINDING: AtomicU64 = AtomicU64::new(1);

/// What the caller knows of a draw beyond the state it sees.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Source {
    /// The draw's own normals (an array's, a list's) are plain as far as the caller knows; the
    /// lean variant also needs the state plain (`GlState::plain_normals`).
    pub plain: bool,
    /// The draw covers many window pixels a vertex ([`Variant::fill`]).
    pub fill: bool,
    /// Immediate mode on a context that has set no material inside a primitive
    /// ([`Variant::between`]).
    pub between: bool,
    /// Immediate mode on a context that has changed no colour inside a primitive
    /// ([`Variant::colours_between`]).
    pub colours_between: bool,
    /// No light or matrix can change during the draw (immediate mode, arrays; a list may set
    /// them): the state's lights and modelview are the draw's ([`Variant::plain_lights`],
    /// [`Variant::plain_modelview`]).
    pub lights_fixed: bool,
    /// No light, light model or material can change during the draw (`lights_fixed`, or a
    /// list run without such ops after its first draw): the model's uniforms hold for it
    /// ([`Variant::model_uniforms`]).
    pub model_fixed: bool,
    /// With `between`: the material properties glMaterial changed between program
    /// primitives ([`Variant::material_attrs`]).
    pub material_attrs: u8,
}

/// The variant and ramp unit a program plan names for a draw seeing `st`, from `source`.
pub fn variant_of(ramp: &Ramp, plan: &Plan, st: &GlState, source: Source) -> Result<(Variant, u32), PassReason> {
    let Path::Program { per_pixel, flat, vertex_material } = plan.path else { return Err(PassReason::ProgramFailed) };
    let unit = plan.ramp_unit.ok_or(PassReason::NoMultitexture)?;
    let key = plan.key.ok_or(PassReason::ProgramFailed)?;
    let specular = ramp.specular().is_some().then(|| celgl::shading::SpecularKey::of(st));
    let mut v = Variant {
        key,
        per_pixel,
        flat,
        vertex_material,
        specular,
        plain: false,
        fill: false,
        between: false,
        colours_between: false,
        material_attrs: 0,
        plain_lights: false,
        plain_modelview: false,
        model_uniforms: false,
        model_dark: 0,
    };
    v.plain = source.plain && v.lean_normals_apply() && st.plain_normals();
    v.fill = source.fill && v.fragment_colours_apply();
    v.between = source.between && v.vertex_material && !v.per_pixel && v.uniform_colour_terms();
    v.colours_between = source.colours_between
        && key.color_material.is_some()
        && !v.vertex_material
        && !v.per_pixel
        && v.uniform_light_terms();
    v.material_attrs = match (v.vertex_material, v.between) {
        (false, _) => 0,
        (true, false) => ALL_MATERIAL_ATTRS,
        (true, true) => source.material_attrs,
    };
    v.model_uniforms = source.model_fixed
        && v.lean_normals_apply()
        && key.enabled_lights().all(|(_, k)| k == celgl::shading::LightKind::Directional);
    if v.model_uniforms {
        v.model_dark = celgl::toon::ModelUniforms::no_direction(&st.lighting);
    }
    v.plain_lights =
        !v.plain && !v.model_uniforms && source.lights_fixed && v.lean_normals_apply() && st.plain_lights();
    v.plain_modelview = !v.plain && source.lights_fixed && celgl::toon::plain_modelview(&st.modelview.top());
    Ok((v, unit))
}

/// Sets the material attributes `variant` reads (`Variant::material_attrs`; the back face's
/// only where it is two-sided) to the model's material. The others are left alone: an
/// attribute once set makes every vertex after it larger in the driver.
fn material_attributes(st: &GlState, variant: &Variant) {
    let faces: u8 = if variant.key.two_side { 0x3f } else { 0x07 };
    for slot in crate::shader::material_slots(variant.material_attrs & faces) {
        let c = crate::shader::material_slot_value(st, slot);
        call!(glVertexAttrib4f(crate::shader::material_attrib(slot), c.x, c.y, c.z, c.w));
    }
}

/// The material attributes a glMaterial(face, pname, v) sets, as given (while a list is
/// compiled the calls go into the list beside the glMaterial, and execute where it does).
pub fn material_call(face: u32, pname: u32, v: &[f32]) {
    let &[r, g, b, a, ..] = v else { return };
    for slot in crate::shader::material_slots(crate::shader::material_attr_bits(face, pname)) {
        call!(glVertexAttrib4f(crate::shader::material_attrib(slot), r, g, b, a));
    }
}

/// The most bytes of a client normal array [`client_normals_plain`] reads.
const MAX_NORMAL_BYTES: usize = 1 << 26;

/// Whether the normals an array draw of the vertices `first .. first + count` reads are all
/// plain (`celgl::toon::plain_direction`), so the lean variant may shade it: true without a
/// normal array (the current normal, which `GlState::plain_normals` checks); false for normals
/// of a type other than GL_FLOAT, misaligned, or over 64 MiB (not read), and for normals in a
/// buffer object unless `buffers` gives the space to copy them into (`Gpu::host_buffers`).
/// Asked just before the draw, whose reads it repeats.
pub fn client_normals_plain(first: u32, count: u32, buffers: Option<BufferRead<'_>>) -> bool {
    let mut on = 0u8;
    call!(glGetBooleanv(e::NORMAL_ARRAY, &mut on));
    if on == 0 {
        return true;
    }
    let (mut ty, mut stride, mut buffer) = (0, 0, 0);
    let mut ptr: *mut std::ffi::c_void = std::ptr::null_mut();
    call!(glGetIntegerv(e::NORMAL_ARRAY_TYPE, &mut ty));
    call!(glGetIntegerv(e::NORMAL_ARRAY_STRIDE, &mut stride));
    call!(glGetIntegerv(e::NORMAL_ARRAY_BUFFER_BINDING, &mut buffer));
    call!(glGetPointerv(e::NORMAL_ARRAY_POINTER, &mut ptr));
    if ty as u32 != e::FLOAT || (buffer == 0 && ptr.is_null()) || stride < 0 {
        return false;
    }
    if count == 0 {
        return true;
    }
    let step = if stride > 0 { stride as usize } else { 12 };
    let (Some(start), Some(len)) =
        ((first as usize).checked_mul(step), ((count - 1) as usize).checked_mul(step).and_then(|l| l.checked_add(12)))
    else {
        return false;
    };
    // In a buffer, the pointer is the offset of the first normal.
    let Some(at) = (ptr as usize).checked_add(start) else { return false };
    if len > MAX_NORMAL_BYTES || at % 4 != 0 || step % 4 != 0 {
        return false;
    }
    if buffer != 0 {
        return match buffers {
            Some(read) => buffer_normals_plain(buffer as u32, at, len, step, read),
            None => false,
        };
    }
    // SAFETY: the GL contract for the draw the driver is about to make from this array: the
    // normal of every vertex first .. first + count, three floats at pointer + index * stride,
    // lies in the program's memory, so the span from the first's to the end of the last's
    // does (the driver reads it next); the start is aligned for f32 (checked above) and the
    // span is read, never written, while the program waits in its draw call. Read as u32:
    // every bit pattern is one.
    let words = unsafe { std::slice::from_raw_parts(at as *const u32, len / 4) };
    normals_plain(words, step / 4)
}

/// How a buffer's normals may be read (`Draw::buffer_scratch`): mapped for reading (`map`:
/// no other context shares the buffer; `storage`: the driver has immutable storage, whose
/// flags are asked first), else copied into `scratch`.
pub struct BufferRead<'a> {
    pub scratch: &'a mut Vec<u32>,
    pub map: bool,
    pub storage: bool,
}

/// Whether reading an array draw's normals to vouch for them (`client_normals_plain`) can
/// pay: not where every enabled light is directional without a cone (the variant then takes
/// the model's uniforms) and the modelview is plain (its normals then take the bounded form,
/// `NormalInput::Bounded`). There the variant without the read draws at stock's cost, and
/// the read costs more than the plain normals save: arrays 61.44 -> 61.08 M, VBO 60.98 ->
/// 60.62 M instructions a frame (stock 61.14 M, 60.68 M) for 160k vertices; on a GPU the
/// vertex shader's difference is smaller still, the read on the CPU the same.
pub fn normal_scan_pays(st: &GlState) -> bool {
    use celgl::shading::LightKind;
    let directional =
        st.lighting.lights.iter().all(|l| matches!(LightKind::of(l), LightKind::Off | LightKind::Directional));
    !(directional && celgl::toon::plain_modelview(&st.modelview.top()))
}

/// [`normals_plain`] of the `len` bytes at offset `at` of `buffer`, bound to GL_ARRAY_BUFFER
/// for the read (its binding is put back): mapped read-only where `read` allows, else copied
/// (glGetBufferSubData). Not read (false) while the buffer is mapped or where the span does
/// not lie inside it: the read must raise no error the program could see.
fn buffer_normals_plain(buffer: u32, at: usize, len: usize, step: usize, read: BufferRead<'_>) -> bool {
    const IMMUTABLE_STORAGE: u32 = 0x821F;
    const STORAGE_FLAGS: u32 = 0x8220;
    const MAP_READ_BIT: i32 = 0x1;
    let mut was = 0i32;
    call!(glGetIntegerv(e::ARRAY_BUFFER_BINDING, &mut was));
    call!(glBindBuffer(e::ARRAY_BUFFER, buffer));
    let (mut size, mut mapped) = (0i32, 0i32);
    call!(glGetBufferParameteriv(e::ARRAY_BUFFER, e::BUFFER_SIZE, &mut size));
    call!(glGetBufferParameteriv(e::ARRAY_BUFFER, e::BUFFER_MAPPED, &mut mapped));
    let inside = usize::try_from(size).is_ok_and(|size| at.checked_add(len).is_some_and(|end| end <= size));
    let readable = mapped == 0 && inside;
    let map = readable
        && read.map
        && crate::real::gl().glMapBuffer.is_some()
        && crate::real::gl().glUnmapBuffer.is_some()
        && {
            let (mut immutable, mut flags) = (0i32, 0i32);
            if read.storage {
                call!(glGetBufferParameteriv(e::ARRAY_BUFFER, IMMUTABLE_STORAGE, &mut immutable));
                if immutable != 0 {
                    call!(glGetBufferParameteriv(e::ARRAY_BUFFER, STORAGE_FLAGS, &mut flags));
                }
            }
            immutable == 0 || flags & MAP_READ_BIT != 0
        };
    let plain = if map {
        let mut p: *mut std::ffi::c_void = std::ptr::null_mut();
        if let Some(f) = crate::real::gl().glMapBuffer {
            // SAFETY: the driver's glMapBuffer on the bound, unmapped buffer, read-only.
            p = unsafe { f(e::ARRAY_BUFFER, e::READ_ONLY) };
        }
        let plain = !p.is_null() && (p as usize).wrapping_add(at).is_multiple_of(4) && {
            // SAFETY: a mapping of the whole buffer, `size` bytes at `p`, readable until the
            // unmap below; the span at .. at + len lies inside it (checked above) and is
            // aligned for u32 (checked here); only read. Every bit pattern is a u32.
            let words = unsafe { std::slice::from_raw_parts((p as *const u8).add(at).cast::<u32>(), len / 4) };
            normals_plain(words, step / 4)
        };
        if let (false, Some(f)) = (p.is_null(), crate::real::gl().glUnmapBuffer) {
            // SAFETY: the driver's glUnmapBuffer of the buffer mapped above (its answer, false
            // only where the store was lost meanwhile, changes nothing read).
            let _ = unsafe { f(e::ARRAY_BUFFER) };
        }
        plain
    } else {
        readable && crate::real::gl().glGetBufferSubData.is_some() && {
            let words = len / 4;
            let scratch = read.scratch;
            if scratch.len() < words {
                scratch.resize(words, 0); // grown once; later copies overwrite it
            }
            let dst = &mut scratch[..words];
            // The span lies inside the unmapped buffer (checked above) and `dst` holds
            // len / 4 words, the len bytes (a multiple of 4: `len` is step * k + 12) GL copies.
            call!(glGetBufferSubData(e::ARRAY_BUFFER, at as isize, len as isize, dst.as_mut_ptr().cast()));
            normals_plain(dst, step / 4)
        }
    };
    call!(glBindBuffer(e::ARRAY_BUFFER, was as u32));
    plain
}

/// `celgl::toon::plain_direction` of every normal in `words` (each normal three floats as
/// their bits, `step` words apart, the last possibly without its padding), without a branch per
/// normal: the least and greatest largest-component magnitude (as bits: see there).
fn normals_plain(words: &[u32], step: usize) -> bool {
    if step < 3 {
        return false; // a stride below the normal's size: overlapping normals, not read
    }
    const MAGNITUDE: u32 = 0x7fff_ffff;
    let hi3 = |n: &[u32]| (n[0] & MAGNITUDE).max(n[1] & MAGNITUDE).max(n[2] & MAGNITUDE);
    let (mut lo, mut hi) = (u32::MAX, 0u32);
    if step == 3 {
        // Tightly packed: eight normals at a time (`packed_blocks_plain`), the rest one by one.
        let blocks = words.len() / 24 * 24;
        if !packed_blocks_plain(&words[..blocks]) {
            return false;
        }
        for n in words[blocks..].chunks_exact(3) {
            let m = hi3(n);
            lo = lo.min(m);
            hi = hi.max(m);
        }
    } else {
        for n in words.chunks(step) {
            let m = hi3(n);
            lo = lo.min(m);
            hi = hi.max(m);
        }
    }
    lo >= celgl::toon::PLAIN_MIN.to_bits() && hi <= celgl::toon::PLAIN_MAX.to_bits()
}

/// `normals_plain` of tightly packed normals, `words.len()` a multiple of 24 (eight normals).
/// With SSE2, four words at a time: a normal is odd where one of its words' magnitudes is
/// above PLAIN_MAX (as bits, which order as the magnitudes, NaN and infinity above every
/// finite one) or all three are below PLAIN_MIN; the below-PLAIN_MIN flags of a block's 24
/// words make a 24-bit mask, in which normal k holds bits 3k, 3k + 1 and 3k + 2. About 6
/// instructions a normal, against 11 for the lanes the compiler made of the scalar form.
#[cfg(all(any(target_arch = "x86_64", target_arch = "x86"), target_feature = "sse2"))]
fn packed_blocks_plain(words: &[u32]) -> bool {
    #[cfg(target_arch = "x86")]
    use std::arch::x86::*;
    #[cfg(target_arch = "x86_64")]
    use std::arch::x86_64::*;
    debug_assert_eq!(words.len() % 24, 0);
    // Bit 3k of the mask: normal k's first word.
    const FIRSTS: u32 = 0x0024_9249;
    // SAFETY: SSE2 is enabled for this target (the cfg above), so these intrinsics are
    // available; every load reads four words inside `words` (24 a block, blocks whole), with
    // unaligned loads.
    unsafe {
        let magnitude = _mm_set1_epi32(0x7fff_ffff);
        let max = _mm_set1_epi32(celgl::toon::PLAIN_MAX.to_bits() as i32);
        let min = _mm_set1_epi32(celgl::toon::PLAIN_MIN.to_bits() as i32);
        let mut big = _mm_setzero_si128();
        let mut small_normals = 0u32;
        for block in words.chunks_exact(24) {
            let mut small = 0u32;
            for q in 0..6 {
                let v = _mm_and_si128(_mm_loadu_si128(block.as_ptr().add(4 * q).cast()), magnitude);
                // Magnitudes as bits are below 2^31: signed compares order them.
                big = _mm_or_si128(big, _mm_cmpgt_epi32(v, max));
                small |= (_mm_movemask_ps(_mm_castsi128_ps(_mm_cmplt_epi32(v, min))) as u32) << (4 * q);
            }
            small_normals |= small & (small >> 1) & (small >> 2) & FIRSTS;
        }
        _mm_movemask_epi8(big) == 0 && small_normals == 0
    }
}

/// `normals_plain` of tightly packed normals, `words.len()` a multiple of 24, without SSE2.
#[cfg(not(all(any(target_arch = "x86_64", target_arch = "x86"), target_feature = "sse2")))]
fn packed_blocks_plain(words: &[u32]) -> bool {
    words.chunks_exact(3).all(|n| celgl::toon::plain_direction([n[0], n[1], n[2]].map(f32::from_bits)))
}

#[cfg(test)]
mod tests {
    use super::normals_plain;

    /// The array draw's normals are read only where the variant could use them: not under
    /// directional lights and a plain modelview, but under a positional light, a cone, or a
    /// modelview that scales by 10^5.
    #[test]
    fn normals_are_read_where_the_variant_needs_them() {
        use celgl::state::GlState;
        let mut st = GlState::default();
        st.lighting.enabled = true;
        st.lighting.lights[0].enabled = true;
        st.lighting.lights[0].position = glam::Vec4::new(1.0, 1.0, 1.0, 0.0);
        assert!(!super::normal_scan_pays(&st), "directional, identity modelview");
        let mut spot = st.clone();
        spot.lighting.lights[0].spot_cutoff = 30.0;
        assert!(super::normal_scan_pays(&spot), "a directional light with a cone");
        let mut point = st.clone();
        point.lighting.lights[1].enabled = true;
        point.lighting.lights[1].position = glam::Vec4::new(0.0, 0.0, 2.0, 1.0);
        assert!(super::normal_scan_pays(&point), "a positional light beside it");
        let mut scaled = st.clone();
        scaled.load_matrix(glam::Mat4::from_scale(glam::Vec3::splat(1e5))); // the modelview: the default mode
        assert!(super::normal_scan_pays(&scaled), "a modelview far from plain");
    }

    /// The scan against `plain_direction` normal by normal: fixed-seed random arrays of 0..60
    /// normals, tightly packed and strided, each normal plain or (one in eight) zero, NaN,
    /// infinite, tiny or huge, so that the odd one falls in the eight-lane blocks and in the
    /// remainder.
    #[test]
    fn the_scan_finds_every_odd_normal() {
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let odd = [0.0, f32::NAN, f32::INFINITY, -f32::INFINITY, 1e-7, 2e6, -3e7];
        for case in 0..3000 {
            let step = [3, 3, 4, 6][case % 4];
            let count = (next() % 61) as usize;
            let mut words = vec![0u32; (count.max(1) - 1) * step + 3];
            let mut want = true;
            for i in 0..count {
                let mut n = [0f32; 3];
                for c in &mut n {
                    *c = ((next() >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0;
                }
                n[(next() % 3) as usize] = 0.9; // a plain normal, whatever the others
                if next() % 8 == 0 {
                    n = [0.0; 3];
                    n[(next() % 3) as usize] = odd[(next() % odd.len() as u64) as usize];
                } else if next() % 16 == 0 {
                    // Every component tiny (odd), or all but one (plain).
                    n = [1e-7, -5e-7, 3e-8];
                    if next() % 2 == 0 {
                        n[(next() % 3) as usize] = -2e-6;
                    }
                }
                want &= celgl::toon::plain_direction(n);
                for (k, c) in n.iter().enumerate() {
                    words[i * step + k] = c.to_bits();
                }
            }
            if count == 0 {
                words.clear();
            }
            assert_eq!(normals_plain(&words, step), want, "case {case}: step {step}, count {count}, words {words:x?}");
        }
        assert!(!normals_plain(&[0x3f80_0000; 8], 2), "overlapping normals are not read");
    }
}
