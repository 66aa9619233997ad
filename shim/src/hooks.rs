//! The hand-written GL entry points: each records what the program set in the state model
//! (unless a display list is only being compiled) and forwards the call unchanged, except
//! glBegin/glEnd and the per-vertex calls, which the drawing side may take over.

use crate::context::with_current;
use crate::real::call;
use celgl::state::{frustum, ortho, rotation};
use glam::{Mat4, Vec3, Vec4};
use std::ffi::c_void;

/// The target of the generated glVertex* exports. True: consumed, do not forward.
#[inline]
pub fn vertex(v: [f32; 4]) -> bool {
    with_current(|c| c.draw.vertex(&c.state, v)).unwrap_or(false)
}

/// The target of the generated glNormal* exports (always forwarded).
#[inline]
pub fn normal(n: [f32; 3]) -> bool {
    with_current(|c| {
        if !c.state.compiling_only() {
            c.state.normal = Vec3::from_array(n);
        }
    });
    false
}

/// The target of the generated glColor* exports. Inside a shaded primitive the shim supplies
/// the colours itself, so the call is consumed.
#[inline]
pub fn color(rgba: [f32; 4]) -> bool {
    with_current(|c| {
        if c.state.compiling_only() {
            return false;
        }
        c.state.set_color(Vec4::from_array(rgba));
        c.draw.in_primitive()
    })
    .unwrap_or(false)
}

/// Applies `f` to the state model unless a list is only being compiled.
#[inline]
fn track(f: impl FnOnce(&mut celgl::state::GlState)) {
    with_current(|c| {
        if !c.state.compiling_only() {
            f(&mut c.state)
        }
    });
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

fn light_param_count(pname: u32) -> usize {
    match pname {
        0x1200..=0x1203 => 4, // AMBIENT, DIFFUSE, SPECULAR, POSITION
        0x1204 => 3,          // SPOT_DIRECTION
        _ => 1,
    }
}

fn material_param_count(pname: u32) -> usize {
    match pname {
        0x1601 => 1, // SHININESS
        0x1603 => 3, // COLOR_INDEXES
        _ => 4,
    }
}

fn light_model_count(pname: u32) -> usize {
    if pname == celgl::gl::LIGHT_MODEL_AMBIENT {
        4
    } else {
        1
    }
}

/// Integer colours of glLightiv / glMaterialiv map [-2^31, 2^31-1] to [-1, 1]; positions and
/// other values convert directly (spec 2.14.2).
fn int_param(pname: u32, v: i32, colour_param: bool) -> f32 {
    let _ = pname;
    if colour_param {
        ((2.0 * v as f64 + 1.0) / 4294967295.0) as f32
    } else {
        v as f32
    }
}

macro_rules! export {
    ($(#[$m:meta])* fn $name:ident($($p:ident: $t:ty),*) $body:block) => {
        $(#[$m])*
        #[no_mangle]
        pub unsafe extern "C" fn $name($($p: $t),*) $body
    };
}

export!(
    /// glBegin: maybe taken over by the drawing side.
    fn glBegin(mode: u32) {
        if with_current(|c| c.draw.begin(&c.state, mode)) == Some(true) {
            return;
        }
        call!(glBegin(mode));
    }
);

export!(
    /// glEnd: the drawing side ends its primitive and puts the state back.
    fn glEnd() {
        if with_current(|c| c.draw.end(&c.state)) == Some(true) {
            return;
        }
        call!(glEnd());
    }
);

export!(
    fn glEnable(cap: u32) {
        track(|s| {
            s.set_enabled(cap, true);
        });
        call!(glEnable(cap));
    }
);

export!(
    fn glDisable(cap: u32) {
        track(|s| {
            s.set_enabled(cap, false);
        });
        call!(glDisable(cap));
    }
);

export!(
    fn glCullFace(mode: u32) {
        track(|s| s.cull_face(mode));
        call!(glCullFace(mode));
    }
);

export!(
    fn glLightf(light: u32, pname: u32, param: f32) {
        track(|s| s.light(light, pname, &[param]));
        call!(glLightf(light, pname, param));
    }
);

export!(
    fn glLighti(light: u32, pname: u32, param: i32) {
        track(|s| s.light(light, pname, &[param as f32]));
        call!(glLighti(light, pname, param));
    }
);

export!(
    fn glLightfv(light: u32, pname: u32, params: *const f32) {
        // SAFETY: the GL contract: params holds the values pname needs.
        let v = unsafe { read(params, light_param_count(pname)) };
        track(|s| s.light(light, pname, &v));
        call!(glLightfv(light, pname, params));
    }
);

export!(
    fn glLightiv(light: u32, pname: u32, params: *const i32) {
        // SAFETY: the GL contract: params holds the values pname needs.
        let raw = unsafe { read(params, light_param_count(pname)) };
        let colour = (0x1200..=0x1202).contains(&pname);
        let v: Vec<f32> = raw.iter().map(|&x| int_param(pname, x, colour)).collect();
        track(|s| s.light(light, pname, &v));
        call!(glLightiv(light, pname, params));
    }
);

export!(
    fn glLightModelf(pname: u32, param: f32) {
        track(|s| s.light_model(pname, &[param]));
        call!(glLightModelf(pname, param));
    }
);

export!(
    fn glLightModeli(pname: u32, param: i32) {
        track(|s| s.light_model(pname, &[param as f32]));
        call!(glLightModeli(pname, param));
    }
);

export!(
    fn glLightModelfv(pname: u32, params: *const f32) {
        // SAFETY: the GL contract: params holds the values pname needs.
        let v = unsafe { read(params, light_model_count(pname)) };
        track(|s| s.light_model(pname, &v));
        call!(glLightModelfv(pname, params));
    }
);

export!(
    fn glLightModeliv(pname: u32, params: *const i32) {
        // SAFETY: the GL contract: params holds the values pname needs.
        let raw = unsafe { read(params, light_model_count(pname)) };
        let colour = pname == celgl::gl::LIGHT_MODEL_AMBIENT;
        let v: Vec<f32> = raw.iter().map(|&x| int_param(pname, x, colour)).collect();
        track(|s| s.light_model(pname, &v));
        call!(glLightModeliv(pname, params));
    }
);

export!(
    fn glMaterialf(face: u32, pname: u32, param: f32) {
        track(|s| s.material(face, pname, &[param]));
        call!(glMaterialf(face, pname, param));
    }
);

export!(
    fn glMateriali(face: u32, pname: u32, param: i32) {
        track(|s| s.material(face, pname, &[param as f32]));
        call!(glMateriali(face, pname, param));
    }
);

export!(
    fn glMaterialfv(face: u32, pname: u32, params: *const f32) {
        // SAFETY: the GL contract: params holds the values pname needs.
        let v = unsafe { read(params, material_param_count(pname)) };
        track(|s| s.material(face, pname, &v));
        call!(glMaterialfv(face, pname, params));
    }
);

export!(
    fn glMaterialiv(face: u32, pname: u32, params: *const i32) {
        // SAFETY: the GL contract: params holds the values pname needs.
        let raw = unsafe { read(params, material_param_count(pname)) };
        let colour = pname != 0x1601 && pname != 0x1603;
        let v: Vec<f32> = raw.iter().map(|&x| int_param(pname, x, colour)).collect();
        track(|s| s.material(face, pname, &v));
        call!(glMaterialiv(face, pname, params));
    }
);

export!(
    fn glColorMaterial(face: u32, mode: u32) {
        track(|s| s.color_material(face, mode));
        call!(glColorMaterial(face, mode));
    }
);

export!(
    fn glMatrixMode(mode: u32) {
        track(|s| s.matrix_mode(mode));
        call!(glMatrixMode(mode));
    }
);

export!(
    fn glLoadIdentity() {
        track(|s| s.load_matrix(Mat4::IDENTITY));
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
    fn glLoadMatrixf(m: *const f32) {
        if let Some(mm) = mat_f(m) {
            track(|s| s.load_matrix(mm));
        }
        call!(glLoadMatrixf(m));
    }
);

export!(
    fn glLoadMatrixd(m: *const f64) {
        if let Some(mm) = mat_d(m) {
            track(|s| s.load_matrix(mm));
        }
        call!(glLoadMatrixd(m));
    }
);

export!(
    fn glMultMatrixf(m: *const f32) {
        if let Some(mm) = mat_f(m) {
            track(|s| s.mult_matrix(mm));
        }
        call!(glMultMatrixf(m));
    }
);

export!(
    fn glMultMatrixd(m: *const f64) {
        if let Some(mm) = mat_d(m) {
            track(|s| s.mult_matrix(mm));
        }
        call!(glMultMatrixd(m));
    }
);

export!(
    fn glLoadTransposeMatrixf(m: *const f32) {
        if let Some(mm) = mat_f(m) {
            track(|s| s.load_matrix(mm.transpose()));
        }
        call!(glLoadTransposeMatrixf(m));
    }
);

export!(
    fn glLoadTransposeMatrixd(m: *const f64) {
        if let Some(mm) = mat_d(m) {
            track(|s| s.load_matrix(mm.transpose()));
        }
        call!(glLoadTransposeMatrixd(m));
    }
);

export!(
    fn glMultTransposeMatrixf(m: *const f32) {
        if let Some(mm) = mat_f(m) {
            track(|s| s.mult_matrix(mm.transpose()));
        }
        call!(glMultTransposeMatrixf(m));
    }
);

export!(
    fn glMultTransposeMatrixd(m: *const f64) {
        if let Some(mm) = mat_d(m) {
            track(|s| s.mult_matrix(mm.transpose()));
        }
        call!(glMultTransposeMatrixd(m));
    }
);

export!(
    fn glRotatef(angle: f32, x: f32, y: f32, z: f32) {
        track(|s| s.mult_matrix(rotation(angle, x, y, z)));
        call!(glRotatef(angle, x, y, z));
    }
);

export!(
    fn glRotated(angle: f64, x: f64, y: f64, z: f64) {
        track(|s| s.mult_matrix(rotation(angle as f32, x as f32, y as f32, z as f32)));
        call!(glRotated(angle, x, y, z));
    }
);

export!(
    fn glTranslatef(x: f32, y: f32, z: f32) {
        track(|s| s.mult_matrix(Mat4::from_translation(Vec3::new(x, y, z))));
        call!(glTranslatef(x, y, z));
    }
);

export!(
    fn glTranslated(x: f64, y: f64, z: f64) {
        track(|s| {
            s.mult_matrix(Mat4::from_translation(Vec3::new(
                x as f32, y as f32, z as f32,
            )))
        });
        call!(glTranslated(x, y, z));
    }
);

export!(
    fn glScalef(x: f32, y: f32, z: f32) {
        track(|s| s.mult_matrix(Mat4::from_scale(Vec3::new(x, y, z))));
        call!(glScalef(x, y, z));
    }
);

export!(
    fn glScaled(x: f64, y: f64, z: f64) {
        track(|s| s.mult_matrix(Mat4::from_scale(Vec3::new(x as f32, y as f32, z as f32))));
        call!(glScaled(x, y, z));
    }
);

export!(
    fn glFrustum(l: f64, r: f64, b: f64, t: f64, n: f64, f: f64) {
        track(|s| s.mult_matrix(frustum(l, r, b, t, n, f)));
        call!(glFrustum(l, r, b, t, n, f));
    }
);

export!(
    fn glOrtho(l: f64, r: f64, b: f64, t: f64, n: f64, f: f64) {
        track(|s| s.mult_matrix(ortho(l, r, b, t, n, f)));
        call!(glOrtho(l, r, b, t, n, f));
    }
);

export!(
    fn glPushMatrix() {
        track(|s| {
            s.push_matrix();
        });
        call!(glPushMatrix());
    }
);

export!(
    fn glPopMatrix() {
        track(|s| {
            s.pop_matrix();
        });
        call!(glPopMatrix());
    }
);

export!(
    fn glPushAttrib(mask: u32) {
        track(|s| {
            s.push_attrib(mask);
        });
        call!(glPushAttrib(mask));
    }
);

export!(
    fn glPopAttrib() {
        track(|s| {
            s.pop_attrib();
        });
        call!(glPopAttrib());
    }
);

export!(
    fn glActiveTexture(texture: u32) {
        track(|s| s.active_texture(texture));
        call!(glActiveTexture(texture));
    }
);

export!(
    fn glActiveTextureARB(texture: u32) {
        track(|s| s.active_texture(texture));
        call!(glActiveTextureARB(texture));
    }
);

export!(
    fn glClientActiveTexture(texture: u32) {
        track(|s| s.touch_unit(texture));
        call!(glClientActiveTexture(texture));
    }
);

export!(
    fn glClientActiveTextureARB(texture: u32) {
        track(|s| s.touch_unit(texture));
        call!(glClientActiveTextureARB(texture));
    }
);

export!(
    fn glNewList(list: u32, mode: u32) {
        with_current(|c| c.state.list_mode = Some(mode));
        call!(glNewList(list, mode));
    }
);

export!(
    fn glEndList() {
        with_current(|c| c.state.list_mode = None);
        call!(glEndList());
    }
);

/// The hand-written exports, for the GetProcAddress wrappers.
pub const HAND_EXPORTS: &[(&str, *const c_void)] = &[
    ("glBegin", glBegin as *const c_void),
    ("glEnd", glEnd as *const c_void),
    ("glEnable", glEnable as *const c_void),
    ("glDisable", glDisable as *const c_void),
    ("glCullFace", glCullFace as *const c_void),
    ("glLightf", glLightf as *const c_void),
    ("glLighti", glLighti as *const c_void),
    ("glLightfv", glLightfv as *const c_void),
    ("glLightiv", glLightiv as *const c_void),
    ("glLightModelf", glLightModelf as *const c_void),
    ("glLightModeli", glLightModeli as *const c_void),
    ("glLightModelfv", glLightModelfv as *const c_void),
    ("glLightModeliv", glLightModeliv as *const c_void),
    ("glMaterialf", glMaterialf as *const c_void),
    ("glMateriali", glMateriali as *const c_void),
    ("glMaterialfv", glMaterialfv as *const c_void),
    ("glMaterialiv", glMaterialiv as *const c_void),
    ("glColorMaterial", glColorMaterial as *const c_void),
    ("glMatrixMode", glMatrixMode as *const c_void),
    ("glLoadIdentity", glLoadIdentity as *const c_void),
    ("glLoadMatrixf", glLoadMatrixf as *const c_void),
    ("glLoadMatrixd", glLoadMatrixd as *const c_void),
    ("glMultMatrixf", glMultMatrixf as *const c_void),
    ("glMultMatrixd", glMultMatrixd as *const c_void),
    (
        "glLoadTransposeMatrixf",
        glLoadTransposeMatrixf as *const c_void,
    ),
    (
        "glLoadTransposeMatrixd",
        glLoadTransposeMatrixd as *const c_void,
    ),
    (
        "glMultTransposeMatrixf",
        glMultTransposeMatrixf as *const c_void,
    ),
    (
        "glMultTransposeMatrixd",
        glMultTransposeMatrixd as *const c_void,
    ),
    ("glRotatef", glRotatef as *const c_void),
    ("glRotated", glRotated as *const c_void),
    ("glTranslatef", glTranslatef as *const c_void),
    ("glTranslated", glTranslated as *const c_void),
    ("glScalef", glScalef as *const c_void),
    ("glScaled", glScaled as *const c_void),
    ("glFrustum", glFrustum as *const c_void),
    ("glOrtho", glOrtho as *const c_void),
    ("glPushMatrix", glPushMatrix as *const c_void),
    ("glPopMatrix", glPopMatrix as *const c_void),
    ("glPushAttrib", glPushAttrib as *const c_void),
    ("glPopAttrib", glPopAttrib as *const c_void),
    ("glActiveTexture", glActiveTexture as *const c_void),
    ("glActiveTextureARB", glActiveTextureARB as *const c_void),
    (
        "glClientActiveTexture",
        glClientActiveTexture as *const c_void,
    ),
    (
        "glClientActiveTextureARB",
        glClientActiveTextureARB as *const c_void,
    ),
    ("glNewList", glNewList as *const c_void),
    ("glEndList", glEndList as *const c_void),
];
