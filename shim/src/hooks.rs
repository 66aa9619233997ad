//! The hand-written GL entry points: each records what the program set in the state model
//! (unless a display list is only being compiled) and forwards the call unchanged, except
//! glBegin/glEnd and the per-vertex calls, which the drawing side may take over.

use crate::context::{with_current, with_fast, Fast, CONSUME, SLOW, TRACK, TRACKING, WATCH_NOW};
use crate::real::{call, forward};
use celgl::gl;
use celgl::ops::{call_lists_bytes, ListNames, StateOp};
use celgl::plan::DrawKind;
use celgl::state::{frustum, ortho, rotation};
use glam::{Mat4, Vec3, Vec4};
use std::ffi::c_void;
use std::sync::atomic::Ordering;

// The generated attribute exports call `X_fast` inline: Some(consumed) when the call was
// handled without the model, None when `X_slow` (out of line) must take it. Consumed: not
// forwarded.

/// The fast half of the generated glVertex* exports.
#[inline(always)]
pub fn vertex_fast(_: [f32; 4]) -> Option<bool> {
    if TRACKING.load(Ordering::Relaxed) == 0 {
        return Some(false); // no current context follows its attributes: straight to the driver
    }
    crate::context::vertex_fast()
}

/// The slow half of the generated glVertex* exports: the vertex of a primitive celgl records
/// or colours (per vertex on those paths: not cold).
#[inline(never)]
pub fn vertex_slow(v: [f32; 4]) -> bool {
    crate::context::vertex_taken(v)
}

/// The fast path of an attribute hook: Some(consumed) when it handled the call.
#[inline(always)]
fn fast_attr(mode: impl Fn(&Fast) -> u8, store: impl Fn(&Fast)) -> Option<bool> {
    with_fast(|f| match mode(f) {
        SLOW => None,
        m => {
            store(f);
            Some(m == CONSUME)
        }
    })
    .unwrap_or(Some(false))
}

/// The fast half of the generated glNormal* exports (forwarded unless the split path records).
#[inline(always)]
pub fn normal_fast(n: [f32; 3]) -> Option<bool> {
    if TRACKING.load(Ordering::Relaxed) == 0 {
        return Some(false); // no current context follows its attributes: straight to the driver
    }
    fast_attr(|f| f.attr_mode.get(), |f| f.normal.set(n))
}

/// glNormal while a list compiles.
#[cold]
#[inline(never)]
pub fn normal_slow(n: [f32; 3]) -> bool {
    with_current(|c| {
        if c.state.list_mode.is_none() {
            c.state.normal = Vec3::from_array(n);
            c.draw.consumes_attributes()
        } else {
            c.track(StateOp::Normal(Vec3::from_array(n)));
            false
        }
    })
    .unwrap_or(false)
}

/// The fast half of the generated glColor* exports. Inside a primitive on the CPU path the
/// shim supplies the colours itself, so the call is consumed.
#[inline(always)]
pub fn color_fast(rgba: [f32; 4]) -> Option<bool> {
    if TRACKING.load(Ordering::Relaxed) == 0 {
        return Some(false); // no current context follows its attributes: straight to the driver
    }
    with_fast(|f| match f.color_mode.get() {
        SLOW => None,
        TRACK => {
            let watch = f.color_watch.get();
            if watch != 0 && (watch & WATCH_NOW != 0 || f.lane_open()) && f.color.get() != rgba {
                return None; // a change inside a primitive whose colours travel flat
            }
            f.color.set(rgba);
            f.color_dirty.set(true);
            Some(false)
        }
        m => {
            f.color.set(rgba);
            Some(m == CONSUME)
        }
    })
    .unwrap_or(Some(false))
}

/// glColor while a list compiles, or colour material follows it on a CPU path (not cold: per
/// vertex there).
#[inline(never)]
pub fn color_slow(rgba: [f32; 4]) -> bool {
    with_current(|c| {
        c.draw.colour_call(&c.state, rgba);
        c.track(StateOp::Color(Vec4::from_array(rgba)));
        let consumed = c.draw.consumes_color() && !c.state.compiling_only();
        if !consumed && c.state.lighting.color_material && !c.draw.is_inside() {
            c.draw.color_unflushed = true;
        }
        consumed
    })
    .unwrap_or(false)
}

/// The fast half of the generated glTexCoord* exports (forwarded unless the split path
/// records).
#[inline(always)]
pub fn texcoord_fast(t: [f32; 4]) -> Option<bool> {
    if TRACKING.load(Ordering::Relaxed) == 0 {
        return Some(false); // no current context follows its attributes: straight to the driver
    }
    fast_attr(|f| f.attr_mode.get(), |f| f.texcoord.set(t))
}

/// glTexCoord while a list compiles.
#[cold]
#[inline(never)]
pub fn texcoord_slow(t: [f32; 4]) -> bool {
    with_current(|c| {
        if c.state.list_mode.is_none() {
            c.state.texcoord = Vec4::from_array(t);
            c.draw.consumes_attributes()
        } else {
            c.track(StateOp::TexCoord(Vec4::from_array(t)));
            false
        }
    })
    .unwrap_or(false)
}

/// A state call: into the model (or the list being compiled).
#[inline]
fn op(o: StateOp) {
    if o.keeps_hooks() {
        crate::context::with_current_state(|c| c.track(o));
    } else {
        with_current(|c| c.track(o));
    }
}

/// Packs up to four parameter values.
fn pack(v: &[f32]) -> ([f32; 4], u8) {
    let mut a = [0.0; 4];
    let n = v.len().min(4);
    a[..n].copy_from_slice(&v[..n]);
    (a, n as u8)
}

/// Reads `n` values from a program's pointer; empty for null.
///
/// # Safety
/// `p` is null or points to at least `n` readable values (the GL contract of the call).
unsafe fn read<T: Copy>(p: *const T, n: usize) -> Vec<T> {
    if p.is_null() {
        return Vec::new();
    }
    // SAFETY: guaranteed by the caller.
    unsafe { std::slice::from_raw_parts(p, n).to_vec() }
}

/// The glLight* hook: the generated exports read and convert the values (shim/build.rs,
/// FAMILIES); here they become the light's parameter.
pub fn light(light: u32, pname: u32, v: &[f32]) {
    let (a, n) = pack(v);
    op(StateOp::Light(light, pname, a, n));
}

/// The glMaterial* hook. The drawing side also sees it (the toon program's per-vertex material,
/// see `draw::program`); one inside a primitive of a list being compiled is marked in the list.
pub fn material(face: u32, pname: u32, v: &[f32]) {
    if crate::context::lane_material(face, pname, || v.try_into().ok(), false) {
        return;
    }
    let (a, n) = pack(v);
    // Between the glBegin lane's primitives, on the program that takes the material per
    // vertex: the model and the attribute, nothing else (the lane stays as it is).
    let between = crate::context::between_lane_primitives(|c| {
        if !c.draw.lane_material_ok(&c.state, crate::shader::material_attr_bits(face, pname))
            || (matches!(pname, gl::SPECULAR | gl::SHININESS) && c.draw.kept_reads_specular())
        {
            return false;
        }
        c.track(StateOp::Material(face, pname, a, n));
        c.draw.lane_material(&c.state, face, pname, &a[..n as usize]);
        true
    });
    if between {
        return;
    }
    crate::context::with_current_state(|c| {
        c.track(StateOp::Material(face, pname, a, n));
        let compiling = c.state.list_mode.is_some();
        if c.draw.material(&c.state, compiling, face, pname, &a[..n as usize]) {
            c.lists().record(StateOp::MaterialInPrimitive);
        }
    });
}

/// glMaterialfv before anything else: true where the hooks took it between the glBegin lane's
/// primitives and keep it from the driver for now (`context::lane_material` with `defer`);
/// the export then hands it to nobody.
///
/// # Safety
/// `params` is null or, as GL requires of glMaterialfv's caller, holds the values `pname`
/// takes (four for every pname read here).
#[inline(always)]
pub unsafe fn material_fv(face: u32, pname: u32, params: *const f32) -> bool {
    let values = || {
        // SAFETY: read only for the pnames `lane_material` takes (emission, ambient, diffuse,
        // both), each of four values, which the caller's `params` holds by GL's contract;
        // null is checked.
        (!params.is_null()).then(|| unsafe { params.cast::<[f32; 4]>().read_unaligned() })
    };
    crate::context::lane_material(face, pname, values, true)
}

/// The glLightModel* hook.
pub fn light_model(pname: u32, v: &[f32]) {
    let (a, n) = pack(v);
    op(StateOp::LightModel(pname, a, n));
}

/// The glTexEnv* hook: the texture environment mode of the active unit and its GL_COMBINE
/// parameters.
pub fn tex_env(target: u32, pname: u32, v: &[f32]) {
    if target != gl::TEXTURE_ENV {
        return;
    }
    if let Some(&m) = v.first() {
        if pname == gl::TEXTURE_ENV_MODE && m as u32 == gl::COMBINE4_NV {
            with_current(|c| c.learn_combine4());
        }
        op(if pname == gl::TEXTURE_ENV_MODE { StateOp::TexEnvMode(m as u32) } else { StateOp::TexCombine(pname, m) });
    }
}

/// The glFog* hook: the fog mode and the fog coordinate source.
pub fn fog(pname: u32, v: &[f32]) {
    if pname == gl::FOG_MODE || pname == gl::FOG_COORD_SRC {
        if let Some(&x) = v.first() {
            op(StateOp::Fog(pname, x));
        }
    }
}

/// The glTexGen* hook: the generation mode of a coordinate.
pub fn tex_gen(coord: u32, pname: u32, v: &[u32]) {
    if pname == gl::TEXTURE_GEN_MODE {
        if let Some(&m) = v.first() {
            op(StateOp::TexGenMode(coord, m));
        }
    }
}

/// A hand-written export. A command GL does not allow between glBegin and glEnd (every form
/// but `begin_end` and `hands_over`) is only forwarded while the program is between them, for
/// the driver to reject it (see `crate::begin_end`). Otherwise it first draws the split path's
/// pending batch (so the batch keeps its place in the command order), except with
/// `keep_batch` for calls that cannot change how the batched geometry is drawn (lights and
/// materials are baked into its colours). `begin_end`: allowed between glBegin and glEnd,
/// the body does everything; `hands_over`: allowed there, but makes vertices celgl cannot
/// record, so a recorded primitive is handed to the driver first. `keeps_program` (matrix
/// calls, array draws) and `draws_lists` (glCallList(s), otherwise as `hands_over`) draw the
/// batch but leave a kept toon program bound (`draw::program::Kept`): the program reads the
/// matrices from GL's built-in state, and the draws reuse or unbind it themselves.
///
/// The export itself is a trampoline through its slot (`crate::slots`, a state slot: the
/// driver's function only under mode=off); the body is the hook `<name>::hook`.
macro_rules! export {
    (@slotted $(#[$m:meta])* fn $name:ident($($p:ident: $t:ty),*) $(-> $ret:ty)? $body:block) => {
        $(#[$m])*
        #[cfg(target_arch = "x86_64")]
        #[unsafe(naked)]
        #[no_mangle]
        pub unsafe extern "C" fn $name($($p: $t),*) $(-> $ret)? {
            // SAFETY: a tail jump to the slot's target, a function of this signature (the hook
            // or the driver's): arguments, stack and return address are the caller's.
            core::arch::naked_asm!(
                "jmp qword ptr [rip + {slots} + {offset}]",
                slots = sym crate::generated::SLOTS,
                offset = const crate::generated::slot::$name * 8,
            )
        }
        $(#[$m])*
        #[cfg(not(target_arch = "x86_64"))]
        #[no_mangle]
        pub unsafe extern "C" fn $name($($p: $t),*) $(-> $ret)? {
            // SAFETY: the hook of the same signature, with the caller's arguments.
            unsafe { $name::hook($($p),*) }
        }
        /// The hook behind the export's slot.
        #[allow(non_snake_case)]
        pub mod $name {
            #[allow(unused_imports)]
            use super::*;
            /// The hook: what the export does while its slot points here.
            pub unsafe extern "C" fn hook($($p: $t),*) $(-> $ret)? $body
        }
    };
    (begin_end; $(#[$m:meta])* fn $name:ident($($p:ident: $t:ty),* $(,)?) $body:block) => {
        export!(@slotted $(#[$m])* fn $name($($p: $t),*) $body);
    };
    (hands_over; $(#[$m:meta])* fn $name:ident($($p:ident: $t:ty),* $(,)?) $body:block) => {
        export!(@slotted $(#[$m])* fn $name($($p: $t),*) {
            crate::begin_end::hand_over();
            crate::batch::flush_pending();
            $body
        });
    };
    (keeps_program; $(#[$m:meta])* fn $name:ident($($p:ident: $t:ty),* $(,)?) $body:block) => {
        export!(@slotted $(#[$m])* fn $name($($p: $t),*) {
            if crate::begin_end::rejected() {
                call!($name($($p),*));
                return;
            }
            crate::batch::flush_batch();
            $body
        });
    };
    (draws_lists; $(#[$m:meta])* fn $name:ident($($p:ident: $t:ty),* $(,)?) $body:block) => {
        export!(@slotted $(#[$m])* fn $name($($p: $t),*) {
            crate::begin_end::hand_over();
            crate::batch::flush_batch();
            $body
        });
    };
    (keep_batch; $(#[$m:meta])* fn $name:ident($($p:ident: $t:ty),* $(,)?) $body:block) => {
        export!(@slotted $(#[$m])* fn $name($($p: $t),*) {
            if crate::begin_end::rejected() {
                call!($name($($p),*));
                return;
            }
            $body
        });
    };
    ($(#[$m:meta])* fn $name:ident($($p:ident: $t:ty),* $(,)?) $body:block) => {
        export!(@slotted $(#[$m])* fn $name($($p: $t),*) {
            if crate::begin_end::rejected() {
                call!($name($($p),*));
                return;
            }
            crate::batch::flush_pending();
            $body
        });
    };
    ($(#[$m:meta])* fn $name:ident($($p:ident: $t:ty),* $(,)?) -> $ret:ty $body:block) => {
        export!(@slotted $(#[$m])* fn $name($($p: $t),*) -> $ret {
            if crate::begin_end::rejected() {
                return match crate::real::gl().$name {
                    // SAFETY: the real driver's function, with the caller's arguments.
                    Some(f) => unsafe { f($($p),*) },
                    // SAFETY: the driver lacks it: the all-zero value of its type.
                    None => unsafe { core::mem::zeroed() },
                };
            }
            crate::batch::flush_pending();
            $body
        });
    };
}

export!(
    begin_end;
    /// glBegin: maybe taken over by the drawing side. A nested glBegin is rejected (the
    /// outer primitive goes on, as stock).
    fn glBegin(mode: u32) {
        // The lane first: it takes a glBegin only outside any primitive of this thread's
        // context (its own open one included), so the rejection below is for the rest. Its
        // quick form calls nothing before the driver's glBegin; the rest is out of line.
        if crate::context::lane_begin_quick(mode) {
            return crate::real::forward_tail!(glBegin(mode: u32));
        }
        begin_general(mode)
    }
);

/// glBegin past the lane's quick form: the lane's general form (the thread's first lookup,
/// the end of a streak), else the drawing side. The C ABI, as the hook's: a tail call there.
#[inline(never)]
extern "C" fn begin_general(mode: u32) {
    if crate::context::lane_begin(mode) {
        forward!(glBegin(mode));
        return;
    }
    begin_drawing_side(mode);
}

/// glBegin past the lane (out of line, so that the lane's few loads and stores need no
/// stack frame of the rest's size): rejected inside a primitive, else maybe taken over by
/// the drawing side.
#[inline(never)]
fn begin_drawing_side(mode: u32) {
    if crate::begin_end::rejected() {
        call!(glBegin(mode));
        return;
    }
    let took = with_current(|c| {
        if c.state.list_mode.is_some() {
            compile_switch(c);
            let at = {
                let mut l = c.lists();
                l.compiled_begin(mode);
                l.record(StateOp::Draw);
                let at = l.recorded().saturating_sub(1);
                if !has_faces(mode) {
                    l.record(StateOp::NoFixedInk);
                }
                at
            };
            c.draw.crease_begin(mode, at);
        }
        c.draw.begin(&c.state, mode)
    });
    if took == Some(true) {
        return;
    }
    crate::batch::flush_pending();
    call!(glBegin(mode));
}

export!(
    begin_end;
    /// glEnd: the drawing side ends its primitive and puts the state back.
    fn glEnd() {
        if crate::context::lane_end_quick() == Some(true) {
            return crate::real::forward_tail!(glEnd());
        }
        end_general()
    }
);

/// glEnd past the lane's quick form (as [`begin_general`]).
#[inline(never)]
extern "C" fn end_general() {
    if crate::context::lane_end() {
        forward!(glEnd());
        return;
    }
    end_drawing_side();
}

/// glEnd past the lane (out of line, as [`begin_drawing_side`]).
#[inline(never)]
fn end_drawing_side() {
    let ended = with_current(|c| {
        let took = c.draw.end(&c.state);
        if c.draw.take_direct_ended() {
            crate::context::fetch_current_attributes(&mut c.state);
        }
        took
    });
    if ended == Some(true) {
        return;
    }
    call!(glEnd());
    crate::context::finish_abandoned_primitive();
}

export!(
    fn glEnable(cap: u32) {
        op(StateOp::Enable(cap, true));
        call!(glEnable(cap));
    }
);

export!(
    fn glDisable(cap: u32) {
        op(StateOp::Enable(cap, false));
        call!(glDisable(cap));
    }
);

export!(
    fn glCullFace(mode: u32) {
        op(StateOp::CullFace(mode));
        call!(glCullFace(mode));
    }
);

export!(
    keep_batch;
    fn glColorMaterial(face: u32, mode: u32) {
        op(StateOp::ColorMaterial(face, mode));
        call!(glColorMaterial(face, mode));
    }
);

export!(
    keeps_program;
    fn glMatrixMode(mode: u32) {
        op(StateOp::MatrixMode(mode));
        call!(glMatrixMode(mode));
    }
);

export!(
    keeps_program;
    fn glLoadIdentity() {
        op(StateOp::LoadMatrix(Mat4::IDENTITY));
        call!(glLoadIdentity());
    }
);

fn mat_f(m: *const f32) -> Option<Mat4> {
    // SAFETY: the GL contract: m points to 16 floats (column-major).
    let v = unsafe { read(m, 16) };
    (v.len() == 16).then(|| Mat4::from_cols_slice(&v))
}

fn mat_d(m: *const f64) -> Option<Mat4> {
    // SAFETY: the GL contract: m points to 16 doubles (column-major).
    let v = unsafe { read(m, 16) };
    (v.len() == 16).then(|| Mat4::from_cols_slice(&v.iter().map(|&x| x as f32).collect::<Vec<_>>()))
}

export!(
    keeps_program;
    fn glLoadMatrixf(m: *const f32) {
        if let Some(mm) = mat_f(m) {
            op(StateOp::LoadMatrix(mm));
        }
        call!(glLoadMatrixf(m));
    }
);

export!(
    keeps_program;
    fn glLoadMatrixd(m: *const f64) {
        if let Some(mm) = mat_d(m) {
            op(StateOp::LoadMatrix(mm));
        }
        call!(glLoadMatrixd(m));
    }
);

export!(
    keeps_program;
    fn glMultMatrixf(m: *const f32) {
        if let Some(mm) = mat_f(m) {
            op(StateOp::MultMatrix(mm));
        }
        call!(glMultMatrixf(m));
    }
);

export!(
    keeps_program;
    fn glMultMatrixd(m: *const f64) {
        if let Some(mm) = mat_d(m) {
            op(StateOp::MultMatrix(mm));
        }
        call!(glMultMatrixd(m));
    }
);

export!(
    keeps_program;
    fn glLoadTransposeMatrixf(m: *const f32) {
        if let Some(mm) = mat_f(m) {
            op(StateOp::LoadMatrix(mm.transpose()));
        }
        call!(glLoadTransposeMatrixf(m));
    }
);

export!(
    keeps_program;
    fn glLoadTransposeMatrixd(m: *const f64) {
        if let Some(mm) = mat_d(m) {
            op(StateOp::LoadMatrix(mm.transpose()));
        }
        call!(glLoadTransposeMatrixd(m));
    }
);

export!(
    keeps_program;
    fn glMultTransposeMatrixf(m: *const f32) {
        if let Some(mm) = mat_f(m) {
            op(StateOp::MultMatrix(mm.transpose()));
        }
        call!(glMultTransposeMatrixf(m));
    }
);

export!(
    keeps_program;
    fn glMultTransposeMatrixd(m: *const f64) {
        if let Some(mm) = mat_d(m) {
            op(StateOp::MultMatrix(mm.transpose()));
        }
        call!(glMultTransposeMatrixd(m));
    }
);

export!(
    keeps_program;
    fn glRotatef(angle: f32, x: f32, y: f32, z: f32) {
        op(StateOp::MultMatrix(rotation(angle, x, y, z)));
        call!(glRotatef(angle, x, y, z));
    }
);

export!(
    keeps_program;
    fn glRotated(angle: f64, x: f64, y: f64, z: f64) {
        op(StateOp::MultMatrix(rotation(angle as f32, x as f32, y as f32, z as f32)));
        call!(glRotated(angle, x, y, z));
    }
);

export!(
    keeps_program;
    fn glTranslatef(x: f32, y: f32, z: f32) {
        op(StateOp::MultMatrix(Mat4::from_translation(Vec3::new(x, y, z))));
        call!(glTranslatef(x, y, z));
    }
);

export!(
    keeps_program;
    fn glTranslated(x: f64, y: f64, z: f64) {
        op(StateOp::MultMatrix(Mat4::from_translation(Vec3::new(x as f32, y as f32, z as f32))));
        call!(glTranslated(x, y, z));
    }
);

export!(
    keeps_program;
    fn glScalef(x: f32, y: f32, z: f32) {
        op(StateOp::MultMatrix(Mat4::from_scale(Vec3::new(x, y, z))));
        call!(glScalef(x, y, z));
    }
);

export!(
    keeps_program;
    fn glScaled(x: f64, y: f64, z: f64) {
        op(StateOp::MultMatrix(Mat4::from_scale(Vec3::new(x as f32, y as f32, z as f32))));
        call!(glScaled(x, y, z));
    }
);

export!(
    keeps_program;
    fn glFrustum(l: f64, r: f64, b: f64, t: f64, n: f64, f: f64) {
        op(StateOp::MultMatrix(frustum(l, r, b, t, n, f)));
        call!(glFrustum(l, r, b, t, n, f));
    }
);

export!(
    keeps_program;
    fn glOrtho(l: f64, r: f64, b: f64, t: f64, n: f64, f: f64) {
        op(StateOp::MultMatrix(ortho(l, r, b, t, n, f)));
        call!(glOrtho(l, r, b, t, n, f));
    }
);

export!(
    keeps_program;
    fn glPushMatrix() {
        op(StateOp::PushMatrix);
        call!(glPushMatrix());
    }
);

export!(
    keeps_program;
    fn glPopMatrix() {
        op(StateOp::PopMatrix);
        call!(glPopMatrix());
    }
);

export!(
    fn glPushAttrib(mask: u32) {
        op(StateOp::PushAttrib(mask));
        call!(glPushAttrib(mask));
    }
);

export!(
    fn glPopAttrib() {
        op(StateOp::PopAttrib);
        call!(glPopAttrib());
    }
);

export!(
    fn glActiveTexture(texture: u32) {
        with_current(|c| c.learn_unit_limit(texture));
        op(StateOp::ActiveTexture(texture));
        call!(glActiveTexture(texture));
    }
);

export!(
    fn glActiveTextureARB(texture: u32) {
        with_current(|c| c.learn_unit_limit(texture));
        op(StateOp::ActiveTexture(texture));
        call!(glActiveTextureARB(texture));
    }
);

export!(
    fn glClientActiveTexture(texture: u32) {
        with_current(|c| c.state.touch_unit(texture)); // client state: never compiled
        call!(glClientActiveTexture(texture));
    }
);

export!(
    fn glClientActiveTextureARB(texture: u32) {
        with_current(|c| c.state.touch_unit(texture)); // client state: never compiled
        call!(glClientActiveTextureARB(texture));
    }
);

export!(
    /// glBindTexture: a name the program picks itself never reaches one of celgl's ramps.
    fn glBindTexture(target: u32, texture: u32) {
        with_current(|c| c.draw.program_uses_texture(texture));
        op(StateOp::BindTexture(target, texture));
        call!(glBindTexture(target, texture));
    }
);

export!(
    /// glDeleteTextures: deleting a name celgl's ramp has deletes the ramp, which celgl then
    /// forgets, as if the program had deleted an unused name.
    fn glDeleteTextures(n: i32, textures: *const u32) {
        if n > 0 && !textures.is_null() {
            // SAFETY: the GL contract: `textures` holds n names.
            let names = unsafe { std::slice::from_raw_parts(textures, n as usize) };
            with_current(|c| {
                c.state.textures_deleted(names);
                names.iter().for_each(|&t| c.draw.program_uses_texture(t))
            });
        }
        call!(glDeleteTextures(n, textures));
    }
);

export!(
    /// glIsTexture: celgl's own ramps are not the program's textures.
    fn glIsTexture(texture: u32) -> u8 {
        if with_current(|c| c.draw.owns_texture(texture)) == Some(true) {
            return 0;
        }
        // SAFETY: the real glIsTexture, called with its GL signature on the program's thread.
        crate::real::gl().glIsTexture.map_or(0, |f| unsafe { f(texture) })
    }
);

/// Shades a glCallList/glCallLists execution: binds the toon program around the real call
/// when the lists' draws share one shading key, then (if `replay`) brings the model to the
/// state after the lists. The run is walked once (`DisplayLists::run`), so a glCallLists of
/// many names costs one walk, one binding and one real call. With `whole_run`, a run whose
/// draws do not share one key does nothing and returns false (the caller goes list by list).
fn call_lists(names: &ListNames, replay: bool, whole_run: bool, real: impl Fn()) -> bool {
    let step = with_current(|c| {
        if let Some((bound, m0)) = call_summarised(c, names) {
            return Some((bound, None, m0)); // the model replays the list in place afterwards
        }
        if !c.state.compiling_only() {
            let run = c.lists().run(names.iter(), &c.state);
            if whole_run && !run.uniform {
                return None;
            }
            record_calls(c, names);
            let executing = c.state.list_mode.is_none();
            if executing && !run.switches.is_empty() {
                c.draw.source_plain = run.plain;
                if switched(c, &run) {
                    return Some((true, run.after, None));
                }
                empty_switches(c); // drawn stock, below
            } else if executing && !run.uniform {
                empty_switches(c);
            }
            let (repeatable, m0) = repeatable(c, names);
            c.draw.source_plain = run.plain;
            c.draw.source_lights_fixed = run.lights_fixed;
            let bound = match &run.first {
                Some(first) => c.draw.program_begin(
                    first,
                    DrawKind::List {
                        uniform: run.uniform && run.switches.is_empty(),
                        flat: run.flat,
                        vertex_material: run.vertex_material,
                        repeatable,
                    },
                ),
                None => false,
            };
            return Some((bound, run.after, m0));
        }
        record_calls(c, names);
        Some((false, None, None))
    });
    if matches!(step, Some(Some((false, _, _)))) {
        // Drawn as stock (or compiled): a toon program kept from an earlier draw must not
        // shade it.
        with_current(|c| c.draw.release_kept());
    }
    let (bound, after, m0) = match step {
        Some(None) => return false,
        Some(Some(s)) => s,
        None => (false, None, None),
    };
    real();
    let ink = with_current(|c| {
        if bound {
            c.draw.program_end_bands();
        }
        // Where the lists' creases are drawn from: the state they were called with. Left
        // stock without GLSL with the fixed-function outline pending: fixed-function lines.
        let lined = bound || c.draw.fixed_ink_pending();
        let open = lined && c.draw.list_open_outline(&c.state);
        let called = (lined && (c.draw.creases_on() || open))
            .then(|| crate::draw::crease::CalledWith::of(&c.state).with_open(open));
        if replay && !c.state.compiling_only() {
            match after {
                Some(after) => {
                    c.state = after;
                    c.state.touch();
                }
                None => {
                    let lists = c.lists.clone();
                    let l = lists.lock().unwrap_or_else(|e| e.into_inner());
                    for n in names.iter() {
                        l.call(n, &mut c.state);
                        c.state.touch();
                    }
                }
            }
        }
        if let Some(called) = called {
            let lists = c.lists.clone();
            let l = lists.lock().unwrap_or_else(|e| e.into_inner());
            if l.has_creases() {
                let of = |n: u32| (l.ops(n), l.creases(n));
                c.draw.list_creases(&c.state, called, names.iter(), &of);
            }
        }
        // The ink pass, if the plan has one, set up from the state after the lists (what the
        // driver has now, and what the ink state's guards put back).
        // Drawn stock without GLSL: the fixed-function outline, where no draw of the lists
        // has points, lines or colours of its own (`celgl::ink::fixed_repeatable`).
        if bound {
            c.draw.ink_again(&c.state)
        } else {
            let lists = c.lists.clone();
            c.draw.fixed_ink_again(&c.state, || {
                let l = lists.lock().unwrap_or_else(|e| e.into_inner());
                celgl::ink::fixed_repeatable(names.iter(), &|n| l.ops(n))
            })
        }
    })
    .flatten();
    if let Some(_ink) = ink {
        // The lists' state effects run twice in the driver, harmlessly (`repeatable`).
        let _from = m0.map(crate::draw::scope::ModelviewAgain::load);
        real();
    }
    true
}

/// Whether the lists can be called a second time for their outline (`celgl::ink::repeatable`),
/// and the modelview matrix to call them with when they move it themselves (read from the
/// driver before the first call); only looked at where outlines are on. The second call then
/// needs one free place on the modelview stack.
fn repeatable(c: &crate::context::Context, names: &ListNames) -> (bool, Option<[f32; 16]>) {
    use celgl::ink::Repeat;
    if !c.draw.outlines() {
        return (false, None);
    }
    let lists = c.lists();
    match celgl::ink::repeatable(names.iter(), c.state.transform.matrix_mode, &|l| lists.ops(l)) {
        Repeat::No => (false, None),
        Repeat::AsTheyAre => (true, None),
        Repeat::FromTheModelview if c.state.modelview.depth() < gl::MAX_MODELVIEW_STACK_DEPTH => {
            let mut m = [0f32; 16];
            call!(glGetFloatv(gl::MODELVIEW_MATRIX, m.as_mut_ptr()));
            (true, Some(m))
        }
        Repeat::FromTheModelview => (false, None),
    }
}

/// A call of one list with a summary (`crate::lists::Summary`: it cannot change the shading
/// key and calls no list), outside list compilation: the program is bound for it as the walk
/// of `call_lists` would bind it, without the walk. Its first draw sees the state as it is now
/// but for the shade model, which the summary gives. None: not such a call.
fn call_summarised(c: &mut crate::context::Context, names: &ListNames) -> Option<(bool, Option<[f32; 16]>)> {
    if c.state.list_mode.is_some() || names.len() != 1 {
        return None;
    }
    let s = c.lists().summary(names.iter().next()?)?;
    if !s.draws {
        return Some((false, None));
    }
    let entry = c.state.shade_model;
    let flat = s.flat[(entry == gl::FLAT) as usize];
    c.state.shade_model = s.first_shade.unwrap_or(entry);
    let (repeatable, m0) = repeatable(c, names);
    let kind = DrawKind::List { uniform: true, flat, vertex_material: false, repeatable };
    c.draw.source_plain = names.iter().next().is_some_and(|l| c.lists().plain(l));
    c.draw.source_lights_fixed = s.lights_fixed;
    let bound = c.draw.program_begin(&c.state, kind);
    c.state.shade_model = entry;
    c.state.touch();
    Some((bound, m0))
}

/// While a list compiles, glCallList(s) inside it are recorded: a glCallList by its name, a
/// glCallLists by its offsets, since GL adds the list base current at execution time.
fn record_calls(c: &mut crate::context::Context, names: &ListNames) {
    if c.state.list_mode.is_some() {
        compile_switch(c);
        let mut lists = c.lists();
        match names.offsets() {
            Some(offsets) => offsets.for_each(|o| lists.record(StateOp::CallListOffset(o))),
            None => names.iter().for_each(|l| lists.record(StateOp::CallList(l))),
        }
    }
}

/// While a list compiles: before the draw or call about to be compiled, a call of a new switch
/// list where the list needs one (`DisplayLists::wants_switch`: it changed its shading state
/// since an earlier draw), so that each execution can give the draws after it their own
/// program (`switched`). Only where lists are shaded at all.
fn compile_switch(c: &mut crate::context::Context) {
    if !lists_shaded() {
        return;
    }
    let mut lists = c.lists();
    if !lists.wants_switch() {
        return;
    }
    let Some(n) = lists.new_switch() else { return };
    lists.record(StateOp::Switch(n));
    drop(lists);
    call!(glCallList(n));
}

/// A run of lists with switch lists in it, outside any list compilation: each segment's
/// program recorded into its switch list (only where it changed) and the binding made for
/// the run (`Draw::program_begin_switched`). False: nothing bound (the caller draws it stock).
fn switched(c: &mut crate::context::Context, run: &celgl::ops::ListRun) -> bool {
    use crate::lists::SwitchContent;
    if !run.uniform || run.vertex_material || run.after.as_ref().is_none_or(|a| a.program != 0) {
        return false;
    }
    if run.switches.iter().any(|s| c.lists().switch(s.list).is_none()) {
        return false; // the program took a switch's name for a list of its own
    }
    let Some(first) = run.first.as_ref() else { return false };
    let Some(names) = c.draw.program_begin_switched(first, run.flat, &run.switches) else { return false };
    let want: Vec<_> = run.switches.iter().zip(names).map(|(s, p)| (s.list, SwitchContent::Program(p))).collect();
    fill_switches(c, &want);
    true
}

/// Records into each switch list what it must hold, where it holds something else.
fn fill_switches(c: &crate::context::Context, want: &[(u32, crate::lists::SwitchContent)]) {
    let mut lists = c.lists();
    for &(n, content) in want {
        if lists.switch(n).is_some_and(|held| held != content) {
            call!(glNewList(n, gl::COMPILE));
            if let crate::lists::SwitchContent::Program(p) = content {
                call!(glUseProgram(p));
            }
            call!(glEndList());
            lists.set_switch(n, content);
        }
    }
}

/// Every switch list empty (a run drawn stock executes as the program compiled it).
fn empty_switches(c: &crate::context::Context) {
    let full = c.lists().full_switches();
    if !full.is_empty() {
        let want: Vec<_> = full.into_iter().map(|n| (n, crate::lists::SwitchContent::Empty)).collect();
        fill_switches(c, &want);
    }
}

/// Before the program's glNewList (outside any list and primitive): spare switch lists made,
/// empty, for the list to call (`Lists::top_up`: they must exist by its glEndList).
fn spare_switches(c: &crate::context::Context) {
    if !lists_shaded() {
        return;
    }
    let is_list = |n: u32| {
        // SAFETY: the real glIsList, called with its GL signature on the program's thread.
        crate::real::gl().glIsList.is_some_and(|f| unsafe { f(n) } != 0)
    };
    let made = c.lists().top_up(is_list);
    let mut not_made = Vec::new();
    for n in made {
        call!(glNewList(n, gl::COMPILE));
        call!(glEndList());
        // The driver rejects the glNewList where it still has a primitive open that the
        // model does not (a MakeCurrent or a glEndList inside one): a name it did not make
        // is no spare, or a list calling it would call a missing list (Mesa then crashes at
        // that list's glEndList if it replays it through its loopback).
        if !is_list(n) {
            not_made.push(n);
        }
    }
    if !not_made.is_empty() {
        c.lists().not_made(&not_made);
    }
}

/// Whether display lists are shaded (`lists=on`, and the shim did not start under mode=off).
fn lists_shaded() -> bool {
    crate::config::settings().lists && !crate::config::started_off()
}

/// After glEndList or glDeleteLists: the switch lists of replaced or deleted lists deleted.
fn settle_switches(c: &crate::context::Context) {
    let dropped = c.lists().take_dropped();
    for n in dropped {
        call!(glDeleteLists(n, 1));
    }
}

/// One list's name as a run of one.
fn one_name(list: &[u8; 4]) -> ListNames<'_> {
    ListNames::single(list)
}

export!(
    draws_lists;
    fn glCallList(list: u32) {
        call_lists(&one_name(&list.to_ne_bytes()), true, false, || call!(glCallList(list)));
    }
);

export!(
    draws_lists;
    fn glCallLists(n: i32, ty: u32, lists: *const c_void) {
        let len = call_lists_bytes(n.max(0) as usize, ty);
        let base = with_current(|c| c.state.list_base);
        let (Some(base), false) = (base, len == 0 || lists.is_null()) else {
            call!(glCallLists(n, ty, lists)); // the driver reports the bad type or count
            return;
        };
        // SAFETY: the GL contract: `lists` holds n names of type `ty`; they are read while
        // this call runs, as the driver reads them.
        let bytes = unsafe { std::slice::from_raw_parts(lists as *const u8, len) };
        let Some(names) = ListNames::new(n as usize, ty, bytes, base) else {
            call!(glCallLists(n, ty, lists));
            return;
        };
        // The whole run at once, with the program's own array, when its draws share one
        // shading key.
        if call_lists(&names, true, true, || call!(glCallLists(n, ty, lists))) {
            return;
        }
        // Otherwise one list at a time, so each is shaded with the state it sets up for
        // itself; the names already include the list base, as glCallLists would compute them.
        for name in names.iter() {
            call_lists(&one_name(&name.to_ne_bytes()), true, false, || call!(glCallList(name)));
        }
    }
);

export!(
    fn glListBase(base: u32) {
        op(StateOp::ListBase(base));
        call!(glListBase(base));
    }
);

export!(
    fn glDeleteLists(list: u32, range: i32) {
        with_current(|c| {
            let mut lists = c.lists();
            lists.delete(list, range);
            lists.program_takes(list, range.max(0) as u32);
        });
        call!(glDeleteLists(list, range));
        with_current(|c| {
            if c.state.list_mode.is_none() {
                settle_switches(c);
            }
        });
    }
);

export!(
    /// glNewList. GL_COMPILE_AND_EXECUTE is compiled only and called at glEndList, so that
    /// its execution is shaded like any glCallList (unless lists are never shaded: then it
    /// is the driver's own). Until then the driver has not executed the list's calls, so
    /// queries there are answered from the model where it can (see `celgl::query` and the
    /// query hooks below). The alternatives are worse: compiled with the driver's
    /// GL_COMPILE_AND_EXECUTE, the execution could not be shaded (whatever celgl did around
    /// it would be compiled too), and GL has no way to execute a call without compiling it
    /// while a list compiles, or to execute the part of a list compiled so far.
    fn glNewList(list: u32, mode: u32) {
        let real_mode = with_current(|c| {
            // The model starts a list only where GL does: not of list 0 (GL_INVALID_VALUE),
            // not with another mode (GL_INVALID_ENUM), not inside a list being compiled (nor
            // between glBegin and glEnd, where the export only forwards the call; both
            // GL_INVALID_OPERATION). The driver reports the error.
            let valid = list != 0 && matches!(mode, gl::COMPILE | gl::COMPILE_AND_EXECUTE);
            if !valid || c.state.list_mode.is_some() {
                return mode;
            }
            if !c.draw.is_inside() {
                spare_switches(c);
            }
            c.state.list_mode = Some(mode);
            c.state.touch();
            let mut lists = c.lists();
            lists.program_takes(list, 1); // a switch list's name is the program's now
            lists.compile_start(list);
            drop(lists);
            c.draw.crease_list_begin();
            if mode == gl::COMPILE_AND_EXECUTE && lists_shaded() {
                c.deferred_execute = Some(list);
                gl::COMPILE
            } else {
                mode
            }
        })
        .unwrap_or(mode);
        call!(glNewList(list, real_mode));
    }
);

export!(
    begin_end;
    /// glEndList. GL ends a list being compiled even inside a glBegin compiled into it, and the
    /// primitive with it; without a list it raises GL_INVALID_OPERATION, inside a primitive or
    /// not (so a recorded one is not handed over).
    fn glEndList() {
        crate::batch::flush_pending();
        // A GL_COMPILE_AND_EXECUTE list's glBegin is executed by stock GL, so a glEndList
        // before its glEnd is a command issued inside glBegin/glEnd: Mesa raises
        // GL_INVALID_OPERATION and ends the list, leaving the primitive going on. The driver,
        // compiling only (see glNewList), would raise nothing: it first gets a glNewList,
        // which GL rejects while a list compiles with that error and no other effect (spec
        // 5.4). The list is then executed plainly (below), its glBegin left open for the
        // program's vertices and glEnd, as stock.
        let open_primitive = with_current(|c| c.deferred_execute.is_some() && c.draw.is_inside()) == Some(true);
        if open_primitive {
            call!(glNewList(1, gl::COMPILE));
        }
        call!(glEndList());
        let deferred = with_current(|c| {
            if c.state.list_mode.is_some() {
                c.draw.list_ended();
            }
            c.state.list_mode = None;
            c.state.touch();
            let creases = c.draw.crease_list_end();
            let mut lists = c.lists();
            if let Some(l) = lists.end() {
                lists.set_creases(l, creases);
            }
            drop(lists);
            if !open_primitive {
                settle_switches(c);
            }
            let list = c.deferred_execute.take()?;
            // A list that calls itself, run now that it is complete, would recurse down to
            // GL's nesting limit (2^64 calls for two self-calls: the driver hangs); stock GL
            // ran those inner calls against the name's old contents while compiling. Its
            // execution is left out (logged).
            if c.lists().calls_itself(list, c.state.list_base) {
                crate::config::log("a GL_COMPILE_AND_EXECUTE list calls itself: its first execution is left out");
                return None;
            }
            Some(list)
        })
        .flatten();
        if let (Some(list), true) = (deferred, open_primitive) {
            call!(glCallList(list));
        } else if let Some(list) = deferred {
            // Its state effects were applied to the model while it was compiled.
            call_lists(&one_name(&list.to_ne_bytes()), false, false, || call!(glCallList(list)));
        }
    }
);

/// Inside a GL_COMPILE_AND_EXECUTE list that celgl compiles only (see glNewList), the answer
/// the model has for a query (the driver's would be from before the list); None elsewhere.
fn deferred_answer<R>(f: impl FnOnce(&celgl::state::GlState) -> Option<R>) -> Option<R> {
    with_current(|c| c.deferred_execute.and_then(|_| f(&c.state))).flatten()
}

/// Writes a query's values through the program's pointer.
///
/// # Safety
/// `out` is null or holds as many values as GL writes for the query (the GL contract).
unsafe fn write<T: Copy>(out: *mut T, v: &[T]) {
    if !out.is_null() {
        // SAFETY: guaranteed by the caller.
        unsafe { std::ptr::copy_nonoverlapping(v.as_ptr(), out, v.len()) };
    }
}

export!(
    /// glIsEnabled: from the model inside a list being compiled and executed (glNewList).
    fn glIsEnabled(cap: u32) -> u8 {
        if let Some(on) = deferred_answer(|st| celgl::query::is_enabled(st, cap)) {
            return on as u8;
        }
        // SAFETY: the real glIsEnabled, called with its GL signature on the program's thread.
        crate::real::gl().glIsEnabled.map_or(0, |f| unsafe { f(cap) })
    }
);

export!(
    /// glGetBooleanv: from the model inside a list being compiled and executed (glNewList).
    fn glGetBooleanv(pname: u32, data: *mut u8) {
        match deferred_answer(|st| celgl::query::get(st, pname)) {
            // SAFETY: `data` holds the values GL writes for `pname`.
            Some(v) => unsafe { write(data, &v.as_bool()) },
            None => call!(glGetBooleanv(pname, data)),
        }
    }
);

export!(
    /// glGetIntegerv: from the model inside a list being compiled and executed (glNewList),
    /// for integer-valued state.
    fn glGetIntegerv(pname: u32, data: *mut i32) {
        match deferred_answer(|st| celgl::query::get(st, pname).and_then(|v| v.as_i32())) {
            // SAFETY: `data` holds the values GL writes for `pname`.
            Some(v) => unsafe { write(data, &v) },
            None => call!(glGetIntegerv(pname, data)),
        }
    }
);

export!(
    /// glGetFloatv: from the model inside a list being compiled and executed (glNewList).
    fn glGetFloatv(pname: u32, data: *mut f32) {
        match deferred_answer(|st| celgl::query::get(st, pname)) {
            // SAFETY: `data` holds the values GL writes for `pname`.
            Some(v) => unsafe { write(data, v.as_f32()) },
            None => call!(glGetFloatv(pname, data)),
        }
    }
);

export!(
    /// glGetDoublev: from the model inside a list being compiled and executed (glNewList).
    fn glGetDoublev(pname: u32, data: *mut f64) {
        match deferred_answer(|st| celgl::query::get(st, pname)) {
            // SAFETY: `data` holds the values GL writes for `pname`.
            Some(v) => unsafe { write(data, &v.as_f32().iter().map(|&x| x as f64).collect::<Vec<_>>()) },
            None => call!(glGetDoublev(pname, data)),
        }
    }
);

export!(
    /// glGetMaterialfv: from the model inside a list being compiled and executed (glNewList).
    fn glGetMaterialfv(face: u32, pname: u32, params: *mut f32) {
        match deferred_answer(|st| celgl::query::material(st, face, pname)) {
            // SAFETY: `params` holds the values GL writes for `pname`.
            Some(v) => unsafe { write(params, v.as_f32()) },
            None => call!(glGetMaterialfv(face, pname, params)),
        }
    }
);

export!(
    /// glGetLightfv: from the model inside a list being compiled and executed (glNewList).
    fn glGetLightfv(light: u32, pname: u32, params: *mut f32) {
        match deferred_answer(|st| celgl::query::light(st, light, pname)) {
            // SAFETY: `params` holds the values GL writes for `pname`.
            Some(v) => unsafe { write(params, v.as_f32()) },
            None => call!(glGetLightfv(light, pname, params)),
        }
    }
);

export!(
    /// glGetTexEnvfv: from the model inside a list being compiled and executed (glNewList).
    fn glGetTexEnvfv(target: u32, pname: u32, params: *mut f32) {
        match deferred_answer(|st| celgl::query::tex_env(st, target, pname)) {
            // SAFETY: `params` holds the values GL writes for `pname`.
            Some(v) => unsafe { write(params, v.as_f32()) },
            None => call!(glGetTexEnvfv(target, pname, params)),
        }
    }
);

export!(
    /// glGetTexEnviv: from the model inside a list being compiled and executed (glNewList).
    fn glGetTexEnviv(target: u32, pname: u32, params: *mut i32) {
        match deferred_answer(|st| celgl::query::tex_env(st, target, pname).and_then(|v| v.as_i32())) {
            // SAFETY: `params` holds the values GL writes for `pname`.
            Some(v) => unsafe { write(params, &v) },
            None => call!(glGetTexEnviv(target, pname, params)),
        }
    }
);

export!(
    /// glGetTexGeniv: from the model inside a list being compiled and executed (glNewList).
    fn glGetTexGeniv(coord: u32, pname: u32, params: *mut i32) {
        match deferred_answer(|st| celgl::query::tex_gen(st, coord, pname).and_then(|v| v.as_i32())) {
            // SAFETY: `params` holds the values GL writes for `pname`.
            Some(v) => unsafe { write(params, &v) },
            None => call!(glGetTexGeniv(coord, pname, params)),
        }
    }
);

export!(
    /// glGetTexGenfv: from the model inside a list being compiled and executed (glNewList).
    fn glGetTexGenfv(coord: u32, pname: u32, params: *mut f32) {
        match deferred_answer(|st| celgl::query::tex_gen(st, coord, pname)) {
            // SAFETY: `params` holds the values GL writes for `pname`.
            Some(v) => unsafe { write(params, v.as_f32()) },
            None => call!(glGetTexGenfv(coord, pname, params)),
        }
    }
);

export!(
    /// glGetTexGendv: from the model inside a list being compiled and executed (glNewList).
    fn glGetTexGendv(coord: u32, pname: u32, params: *mut f64) {
        match deferred_answer(|st| celgl::query::tex_gen(st, coord, pname)) {
            // SAFETY: `params` holds the values GL writes for `pname`.
            Some(v) => unsafe { write(params, &v.as_f32().iter().map(|&x| x as f64).collect::<Vec<_>>()) },
            None => call!(glGetTexGendv(coord, pname, params)),
        }
    }
);

/// The mode of an array draw and the vertex indices of each of its draws (one, or a
/// glMultiDraw*'s each), in draw order.
type ArrayVertices = Option<(u32, Vec<Vec<u32>>)>;

/// Shades an array draw: the toon program around the real call. `before` runs only when the
/// program is about to be bound. `vertices` gives the draw's mode and vertex indices, asked
/// for only when its creases are drawn (`crease=`) or, compiled into a list, recorded for the
/// list's creases and open outline.
/// `range`: the vertices first .. first + count the draw reads, where known (glDrawArrays,
/// glDrawRangeElements), for the lean toon program (`program::client_normals_plain`).
fn array_draw(
    mode: u32,
    range: Option<(u32, u32)>,
    before: impl FnOnce(),
    real: impl Fn(),
    vertices: impl FnOnce() -> ArrayVertices,
) {
    let mut vertices = Some(vertices);
    let bound = with_current(|c| {
        if c.state.list_mode.is_some() {
            compile_switch(c);
            // Points, lines or colours from an array, compiled into the list: no fixed-function
            // outline for it (asked once per compiled draw; a query is not compiled).
            let no_fixed_ink = !has_faces(mode) || {
                let mut on = 0u8;
                call!(glGetBooleanv(gl::COLOR_ARRAY, &mut on));
                on != 0
            };
            let at = {
                let mut l = c.lists();
                l.record(StateOp::Draw);
                let at = l.recorded().saturating_sub(1);
                if no_fixed_ink {
                    l.record(StateOp::NoFixedInk);
                }
                at
            };
            if c.state.normal_array {
                c.lists().mark_odd(); // normals from an array, compiled: not read
            }
            // GL compiles the vertices the arrays hold now: read as the driver reads them.
            if c.draw.crease_recording() {
                if let Some((mode, draws)) = vertices.take().and_then(|f| f()) {
                    for idx in draws {
                        if let Some(v) = crate::draw::crease::array_positions(&idx) {
                            c.draw.crease_primitive(mode, &v, at);
                        }
                    }
                }
            }
        }
        c.draw.source_plain = c.state.list_mode.is_none()
            && crate::draw::program::normal_scan_pays(&c.state)
            && range.is_some_and(|(first, count)| {
                // This context's and the share table's hold on its objects: no other context.
                let alone = std::sync::Arc::strong_count(&c.lists) <= 2;
                crate::draw::program::client_normals_plain(first, count, c.draw.buffer_scratch(alone))
            });
        c.draw.program_begin_then(&c.state, DrawKind::Arrays, before)
    }) == Some(true);
    real();
    if !bound {
        // Drawn stock without GLSL: the fixed-function outline, for faces only, and without
        // the program's colour array (the ink is the current colour); its creases and open
        // outline as fixed-function lines.
        let (crease, open) = with_current(|c| c.draw.fixed_array_lines(&c.state)).unwrap_or_default();
        if let Some(_ink) = with_current(|c| c.draw.fixed_ink_again(&c.state, || has_faces(mode))).flatten() {
            let _colors = crate::draw::scope::ColorArrayOff::set();
            real();
        }
        if !array_lines(crease, open, vertices) && has_faces(mode) {
            // Silhouette edges from vertices that cannot be read: the back-face outline.
            if let Some(_ink) = with_current(|c| c.draw.lines_ink_again(&c.state, true)).flatten() {
                let _colors = crate::draw::scope::ColorArrayOff::set();
                real();
            }
        }
        return;
    }
    let (crease, open) =
        with_current(|c| (c.draw.array_crease(), c.draw.array_open_outline(&c.state))).unwrap_or_default();
    // The ink pass, if the plan has one: the same draw again under the ink state.
    if let Some(_ink) = with_current(|c| c.draw.program_end(&c.state)).flatten() {
        real();
    }
    if !array_lines(crease, open, vertices) {
        // Silhouette edges from vertices that cannot be read: the back-face outline.
        if let Some(_ink) = with_current(|c| c.draw.lines_ink_again(&c.state, false)).flatten() {
            real();
        }
    }
}

/// An array draw's creases and (two-sided) its open outline, from the vertices it read. False
/// where its silhouette edges (`outline-method=edges`) were wanted but not every vertex could
/// be read (`crease::array_positions`): the caller outlines it by drawing it again.
fn array_lines(
    crease: Option<crate::draw::crease::Crease>,
    open: Option<crate::draw::crease::Crease>,
    mut vertices: Option<impl FnOnce() -> ArrayVertices>,
) -> bool {
    if crease.is_none() && open.is_none() {
        return true;
    }
    let mut complete = true;
    let tris = vertices.take().and_then(|f| f()).map(|(mode, draws)| {
        let mut tris = Vec::new();
        for idx in draws {
            match crate::draw::crease::array_positions(&idx) {
                Some(v) => tris.extend(celgl::ink::triangles_of(mode, &v)),
                None => complete = false,
            }
        }
        tris
    });
    let silhouette = open.is_some_and(|o| o.silhouette());
    let Some(tris) = tris else { return !silhouette };
    if let Some(c) = crease {
        with_current(|cx| c.draw_triangles(&cx.state, &tris));
    }
    match open {
        Some(_) if silhouette && !complete => false,
        Some(o) => {
            with_current(|c| o.draw_open_outline(&c.state, &tris));
            true
        }
        None => true,
    }
}

/// Whether a primitive mode draws faces (triangles, quads, polygons).
fn has_faces(mode: u32) -> bool {
    celgl::split::output_for(mode) == Some(celgl::split::Output::Triangles)
}

/// The indices of an element draw (client memory or the bound element buffer), for its
/// creases; None where they cannot be read without a GL error.
fn element_indices(count: i32, ty: u32, indices: *const c_void) -> Option<Vec<u32>> {
    let size = match ty {
        gl::UNSIGNED_BYTE => 1,
        gl::UNSIGNED_SHORT => 2,
        gl::UNSIGNED_INT => 4,
        _ => return None,
    };
    if count <= 0 || count as usize >= crate::draw::ink::MAX_KEPT {
        return None;
    }
    let src = IndexSource::of(count as usize * size, indices)?;
    let mut out = Vec::with_capacity(count as usize);
    src.each_piece(size, |b| each_index(b, size, |i| out.push(i)));
    Some(out)
}

/// The counts of a glMultiDraw*'s `drawcount` draws (None: none, or a null array), their sum
/// at most `ink::MAX_KEPT`.
fn multi_counts<'a>(count: *const i32, drawcount: i32) -> Option<&'a [i32]> {
    if count.is_null() || drawcount <= 0 || drawcount as usize >= crate::draw::ink::MAX_KEPT {
        return None;
    }
    // SAFETY: GL reads `drawcount` counts from `count` for this call, which the driver just
    // made: the program passed that many.
    let counts = unsafe { std::slice::from_raw_parts(count, drawcount as usize) };
    let total: i64 = counts.iter().map(|&n| n.max(0) as i64).sum();
    (total < crate::draw::ink::MAX_KEPT as i64).then_some(counts)
}

/// The indices first..first + count of a glDrawArrays, for its creases.
fn range_indices(first: i32, count: i32) -> Option<Vec<u32>> {
    (first >= 0 && count > 0 && (count as usize) < crate::draw::ink::MAX_KEPT)
        .then(|| (first as u32..).take(count as usize).collect())
}

/// A glDrawRangeElements whose indices fall outside its [start, end]: they are clamped into
/// the range. The driver trusts the range: llvmpipe, given a range no larger than the count,
/// shades only the vertices start..=end and looks every index up among them, so an index
/// outside reads past the shaded vertices, the further the larger a shaded vertex is. Fixed
/// function's are small enough that stock often survives; the toon program's (more outputs)
/// are not, and drawing such a call as stock is no cure either (whether the read faults
/// depends on what lies past the buffer). The results are undefined by the specification;
/// clamped, no read goes past what the driver fetched, so celgl's draw is safer than stock.
/// Indices inside the range but past the arrays are harmless (the driver clamps its fetches).
/// None (the call as made) when every index is inside, or the indices cannot be read without
/// a GL error (a mapped element buffer, indices past its end: the driver has the last word).
fn clamped_indices(start: u32, end: u32, count: i32, ty: u32, indices: *const c_void) -> Option<Vec<u32>> {
    let size = match ty {
        gl::UNSIGNED_BYTE => 1,
        gl::UNSIGNED_SHORT => 2,
        gl::UNSIGNED_INT => 4,
        _ => return None, // the driver reports the bad type and draws nothing
    };
    if count <= 0 || end < start {
        return None; // nothing drawn, or GL_INVALID_VALUE
    }
    let src = IndexSource::of(count as usize * size, indices)?;
    let mut outside = false;
    src.each_piece(size, |b| outside |= any_outside(b, size, start, end));
    if !outside {
        return None;
    }
    let mut out = Vec::with_capacity(count as usize);
    src.each_piece(size, |b| each_index(b, size, |i| out.push(i.clamp(start, end))));
    Some(out)
}

/// Where an element draw's indices are: client memory, or a range of the bound element buffer.
enum IndexSource<'a> {
    Client(&'a [u8]),
    Buffer { offset: usize, len: usize, read: unsafe extern "C" fn(u32, isize, isize, *mut c_void) },
}

impl IndexSource<'_> {
    /// The `len` bytes of indices at `indices`; None when they cannot be read without a GL
    /// error (a mapped element buffer, a range past its end: the driver has the last word).
    fn of(len: usize, indices: *const c_void) -> Option<IndexSource<'static>> {
        let mut buffer = 0;
        call!(glGetIntegerv(gl::ELEMENT_ARRAY_BUFFER_BINDING, &mut buffer));
        if buffer == 0 {
            if indices.is_null() {
                return None; // the program's own fault, the same with or without celgl
            }
            // SAFETY: the GL contract: client indices are `len` bytes of values of the call's
            // type (the driver reads the same bytes).
            return Some(IndexSource::Client(unsafe { std::slice::from_raw_parts(indices as *const u8, len) }));
        }
        let real = crate::real::gl();
        let (Some(param), Some(read)) = (real.glGetBufferParameteriv, real.glGetBufferSubData) else {
            return None;
        };
        let (mut have, mut mapped) = (0, 0);
        // SAFETY: queries of the bound element buffer, each writing one integer.
        unsafe {
            param(gl::ELEMENT_ARRAY_BUFFER, gl::BUFFER_SIZE, &mut have);
            param(gl::ELEMENT_ARRAY_BUFFER, gl::BUFFER_MAPPED, &mut mapped);
        }
        let offset = indices as usize;
        if mapped != 0 || offset.checked_add(len).is_none_or(|e| e > have.max(0) as usize) {
            return None;
        }
        Some(IndexSource::Buffer { offset, len, read })
    }

    /// The indices, a whole number of `size`-byte indices at a time, into `f`.
    fn each_piece(&self, size: usize, mut f: impl FnMut(&[u8])) {
        match *self {
            IndexSource::Client(bytes) => f(bytes),
            IndexSource::Buffer { offset, len, read } => {
                // In pieces, so that checking a large draw needs no allocation.
                let mut chunk = [0u8; 16384];
                let step = chunk.len() / size * size;
                let mut at = 0;
                while at < len {
                    let n = step.min(len - at);
                    let p = chunk.as_mut_ptr().cast();
                    // SAFETY: a range inside the bound, unmapped element buffer, into `chunk`.
                    unsafe { read(gl::ELEMENT_ARRAY_BUFFER, (offset + at) as isize, n as isize, p) };
                    f(&chunk[..n]);
                    at += n;
                }
            }
        }
    }
}

/// Calls `f` with each index in `bytes`, each `size` bytes long.
#[inline(always)]
fn each_index(bytes: &[u8], size: usize, mut f: impl FnMut(u32)) {
    match size {
        1 => bytes.iter().for_each(|&b| f(b as u32)),
        2 => bytes.as_chunks::<2>().0.iter().for_each(|c| f(u16::from_ne_bytes(*c) as u32)),
        _ => bytes.as_chunks::<4>().0.iter().for_each(|c| f(u32::from_ne_bytes(*c))),
    }
}

/// Whether any index in `bytes` (each `size` bytes long) lies outside [start, end]. No early
/// exit and no min/max: the comparison with the span vectorises (about 0.1 ns an index).
fn any_outside(bytes: &[u8], size: usize, start: u32, end: u32) -> bool {
    let span = end - start;
    let mut outside = false;
    each_index(bytes, size, |i| outside |= i.wrapping_sub(start) > span);
    outside
}

/// Draws `indices` (clamped ones, in client memory) in place of the program's, with its
/// element buffer unbound around the call.
fn draw_clamped(mode: u32, start: u32, end: u32, indices: &[u32]) {
    let mut buffer = 0;
    call!(glGetIntegerv(gl::ELEMENT_ARRAY_BUFFER_BINDING, &mut buffer));
    if buffer != 0 {
        call!(glBindBuffer(gl::ELEMENT_ARRAY_BUFFER, 0));
    }
    call!(glDrawRangeElements(mode, start, end, indices.len() as i32, gl::UNSIGNED_INT, indices.as_ptr().cast()));
    if buffer != 0 {
        call!(glBindBuffer(gl::ELEMENT_ARRAY_BUFFER, buffer as u32));
    }
}

export!(
    keeps_program;
    fn glDrawArrays(mode: u32, first: i32, count: i32) {
        let range = (first >= 0 && count > 0).then_some((first as u32, count as u32));
        array_draw(mode, range, || (), || call!(glDrawArrays(mode, first, count)), || {
            Some((mode, vec![range_indices(first, count)?]))
        });
    }
);

export!(
    keeps_program;
    fn glDrawElements(mode: u32, count: i32, ty: u32, indices: *const c_void) {
        array_draw(
            mode,
            None,
            || (),
            || call!(glDrawElements(mode, count, ty, indices)),
            || Some((mode, vec![element_indices(count, ty, indices)?])),
        );
    }
);

export!(
    keeps_program;
    fn glDrawRangeElements(mode: u32, start: u32, end: u32, count: i32, ty: u32, indices: *const c_void) {
        let clamped = std::cell::RefCell::new(None);
        array_draw(
            mode,
            None, // indices may be sloppy about [start, end]: not read for the lean program
            || *clamped.borrow_mut() = clamped_indices(start, end, count, ty, indices),
            || match clamped.borrow().as_ref() {
                Some(ix) => {
                    with_current(|c| {
                        c.draw.say_once("glDrawRangeElements with indices outside [start, end]: clamped into it")
                    });
                    draw_clamped(mode, start, end, ix);
                }
                None => call!(glDrawRangeElements(mode, start, end, count, ty, indices)),
            },
            || {
                let ix = match clamped.borrow().as_ref() {
                    Some(ix) => ix.clone(),
                    None => element_indices(count, ty, indices)?,
                };
                Some((mode, vec![ix]))
            },
        );
    }
);

export!(
    keeps_program;
    fn glMultiDrawArrays(mode: u32, first: *const i32, count: *const i32, drawcount: i32) {
        array_draw(
            mode,
            None,
            || (),
            || call!(glMultiDrawArrays(mode, first, count, drawcount)),
            || {
                if first.is_null() {
                    return None;
                }
                let draws = multi_counts(count, drawcount)?
                    .iter()
                    .enumerate()
                    // SAFETY: `first` holds `drawcount` values, as for `count` (the driver read them).
                    .filter_map(|(k, &n)| range_indices(unsafe { *first.add(k) }, n))
                    .collect();
                Some((mode, draws))
            },
        );
    }
);

export!(
    keeps_program;
    fn glMultiDrawElements(mode: u32, count: *const i32, ty: u32, indices: *const *const c_void, drawcount: i32) {
        array_draw(
            mode,
            None,
            || (),
            || call!(glMultiDrawElements(mode, count, ty, indices, drawcount)),
            || {
                if indices.is_null() {
                    return None;
                }
                let draws = multi_counts(count, drawcount)?
                    .iter()
                    .enumerate()
                    // SAFETY: `indices` holds `drawcount` pointers, as `count` holds counts (the
                    // driver read them); each is read as `element_indices` reads one draw's.
                    .filter_map(|(k, &n)| element_indices(n, ty, unsafe { *indices.add(k) }))
                    .collect();
                Some((mode, draws))
            },
        );
    }
);

export!(
    fn glEnableClientState(cap: u32) {
        if cap == gl::NORMAL_ARRAY {
            with_current(|c| {
                c.state.normal_array = true;
                c.state.touch();
            });
        }
        call!(glEnableClientState(cap));
    }
);

export!(
    fn glDisableClientState(cap: u32) {
        if cap == gl::NORMAL_ARRAY {
            with_current(|c| {
                c.state.normal_array = false;
                c.state.touch();
            });
        }
        call!(glDisableClientState(cap));
    }
);

export!(
    /// glInterleavedArrays enables the arrays its format names, normals among them.
    fn glInterleavedArrays(format: u32, stride: i32, pointer: *const c_void) {
        let normals = matches!(
            format,
            gl::N3F_V3F | gl::C4F_N3F_V3F | gl::T2F_N3F_V3F | gl::T2F_C4F_N3F_V3F | gl::T4F_C4F_N3F_V4F
        );
        with_current(|c| {
            c.state.normal_array = normals;
            c.state.touch();
        });
        call!(glInterleavedArrays(format, stride, pointer));
    }
);

export!(
    keeps_program;
    /// glFinish: the end of a frame for programs without a window (OSMesa), so the toggle
    /// signal and changed settings files are acted on here as at a swap. A kept toon program
    /// stays bound: finishing observes no binding.
    fn glFinish() {
        if crate::config::settings().outline_finish {
            crate::batch::flush_pending(); // the screen outline pass binds its own program
        }
        crate::draw::screen::at_finish();
        let generation = crate::config::generation();
        let _ = std::panic::catch_unwind(crate::config::at_frame);
        if crate::config::generation() != generation {
            crate::batch::flush_pending(); // toggled or reloaded: nothing of the old plan stays
        }
        call!(glFinish());
    }
);

export!(
    fn glShadeModel(mode: u32) {
        op(StateOp::ShadeModel(mode));
        call!(glShadeModel(mode));
    }
);

export!(
    fn glPolygonMode(face: u32, mode: u32) {
        op(StateOp::PolygonMode(face, mode));
        call!(glPolygonMode(face, mode));
    }
);

export!(
    fn glUseProgram(program: u32) {
        op(StateOp::UseProgram(program));
        call!(glUseProgram(program));
    }
);

export!(
    fn glUseProgramObjectARB(program: u32) {
        op(StateOp::UseProgram(program));
        call!(glUseProgramObjectARB(program));
    }
);

#[cfg(test)]
mod tests {
    use crate::generated::*;
    use celgl::gl;

    /// The integer-to-float conversion of colours (spec 2.14.2): [-2^31, 2^31-1] to [-1, 1].
    fn normalised(x: i32) -> f32 {
        ((2.0 * x as f64 + 1.0) / 4294967295.0) as f32
    }

    const SAMPLES: [i32; 7] = [i32::MIN, -65536, -1, 0, 1, 1 << 20, i32::MAX];

    #[test]
    fn indices_outside_a_range_are_found_in_every_index_type() {
        use super::{any_outside, each_index};
        let ints: [u32; 4] = [3, 7, 5, 70000];
        let bytes: Vec<u8> = ints.iter().flat_map(|i| i.to_ne_bytes()).collect();
        assert!(!any_outside(&bytes, 4, 3, 70000));
        assert!(any_outside(&bytes, 4, 3, 69999));
        assert!(any_outside(&bytes, 4, 4, 70000));
        let shorts: Vec<u8> = [3u16, 7, 65535].iter().flat_map(|i| i.to_ne_bytes()).collect();
        assert!(!any_outside(&shorts, 2, 0, 65535) && any_outside(&shorts, 2, 4, 65535));
        assert!(!any_outside(&[0, 2, 255], 1, 0, 255) && any_outside(&[0, 2, 255], 1, 1, 255));
        let mut seen = Vec::new();
        each_index(&shorts, 2, |i| seen.push(i.clamp(4, 10)));
        assert_eq!(seen, [4, 7, 10]);
    }

    #[test]
    fn parameter_counts() {
        assert_eq!([gl::AMBIENT, gl::DIFFUSE, gl::SPECULAR, gl::POSITION].map(light_count), [4; 4]);
        assert_eq!(light_count(gl::SPOT_DIRECTION), 3);
        assert_eq!([gl::SPOT_EXPONENT, gl::SPOT_CUTOFF, gl::QUADRATIC_ATTENUATION].map(light_count), [1; 3]);
        assert_eq!(material_count(gl::SHININESS), 1);
        assert_eq!(material_count(gl::COLOR_INDEXES), 3);
        assert_eq!(
            [gl::AMBIENT, gl::DIFFUSE, gl::SPECULAR, gl::EMISSION, gl::AMBIENT_AND_DIFFUSE].map(material_count),
            [4; 5]
        );
        assert_eq!(light_model_count(gl::LIGHT_MODEL_AMBIENT), 4);
        assert_eq!(
            [gl::LIGHT_MODEL_TWO_SIDE, gl::LIGHT_MODEL_LOCAL_VIEWER, gl::LIGHT_MODEL_COLOR_CONTROL]
                .map(light_model_count),
            [1; 3]
        );
        // Parameters celgl does not follow are not read.
        assert_eq!((tex_env_count(gl::TEXTURE_ENV_MODE), tex_env_count(gl::TEXTURE_ENV_COLOR)), (1, 0));
        assert_eq!(
            [gl::COMBINE_RGB, gl::SRC2_ALPHA, gl::OPERAND1_RGB, gl::RGB_SCALE, gl::ALPHA_SCALE].map(tex_env_count),
            [1; 5]
        );
        let nv = [gl::SOURCE3_RGB_NV, gl::SOURCE3_ALPHA_NV, gl::OPERAND3_RGB_NV, gl::OPERAND3_ALPHA_NV];
        assert_eq!(nv.map(tex_env_count), [1; 4], "NV_texture_env_combine4's fourth argument");
        assert_eq!([gl::FOG_MODE, gl::FOG_COORD_SRC, gl::FOG_COLOR, gl::FOG_DENSITY].map(fog_count), [1, 1, 0, 0]);
        assert_eq!((tex_gen_count(gl::TEXTURE_GEN_MODE), tex_gen_count(gl::OBJECT_PLANE)), (1, 0));
    }

    #[test]
    fn integer_values_convert_as_the_specification_says() {
        for x in SAMPLES {
            // Colours are normalised ...
            for p in [gl::AMBIENT, gl::DIFFUSE, gl::SPECULAR] {
                assert_eq!(light_int(p, x), normalised(x));
            }
            for p in [gl::AMBIENT, gl::DIFFUSE, gl::SPECULAR, gl::EMISSION, gl::AMBIENT_AND_DIFFUSE] {
                assert_eq!(material_int(p, x), normalised(x));
            }
            assert_eq!(light_model_int(gl::LIGHT_MODEL_AMBIENT, x), normalised(x));
            // ... everything else converts directly.
            for p in [gl::POSITION, gl::SPOT_DIRECTION, gl::SPOT_EXPONENT, gl::SPOT_CUTOFF, gl::CONSTANT_ATTENUATION] {
                assert_eq!(light_int(p, x), x as f32);
            }
            for p in [gl::SHININESS, gl::COLOR_INDEXES] {
                assert_eq!(material_int(p, x), x as f32);
            }
            for p in [gl::LIGHT_MODEL_TWO_SIDE, gl::LIGHT_MODEL_LOCAL_VIEWER, gl::LIGHT_MODEL_COLOR_CONTROL] {
                assert_eq!(light_model_int(p, x), x as f32);
            }
            assert_eq!(fog_int(gl::FOG_MODE, x), x as f32);
            assert_eq!(tex_env_int(gl::TEXTURE_ENV_MODE, x), x as f32);
            assert_eq!(tex_gen_int(gl::TEXTURE_GEN_MODE, x), x as u32);
        }
        assert_eq!(light_int(gl::DIFFUSE, i32::MAX), 1.0);
        assert_eq!(light_int(gl::DIFFUSE, i32::MIN), -1.0);
        assert_eq!(material_int(gl::SHININESS, 50), 50.0);
        assert_eq!(tex_gen_int(gl::TEXTURE_GEN_MODE, gl::SPHERE_MAP as i32), gl::SPHERE_MAP);
    }
}
