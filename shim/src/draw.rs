//! Immediate-mode interception: at glBegin with lighting on, the shim turns lighting off,
//! puts the toon ramp on a texture unit the program does not use, and from then on gives each
//! vertex the ramp coordinate of its signed L.n. glEnd puts every changed piece of state back.
//!
//! Two ways to colour the bands, picked per primitive:
//! - `Path::Colors`: a ramp texture holding the material's own shadow and lit colours (the
//!   seed's per-material texture), primary colour white: exact for constant materials and for
//!   textured surfaces (texel x toon colour).
//! - `Path::Weights`: under glColorMaterial, where the colour may change at every vertex, a
//!   ramp of weights w; each vertex carries C_i - C_s as primary and C_s as secondary colour,
//!   so GL draws C_s + w (C_i - C_s), still decided per pixel.
//! With two-sided lighting the primitive is recorded and drawn twice, culling each face in
//! turn, so back faces get the back material and -n as GL's two-sided lighting would.

use crate::config;
use crate::gpu::{Gpu, GL_COLOR_SUM};
use crate::real::{call, gl};
use celgl::gl as e;
use celgl::settings::Mode;
use celgl::state::GlState;
use celgl::toon::{LightSums, Lights, NormalTransform};
use glam::{Mat4, Vec3, Vec4};

const GL_TEXTURE_ENV: u32 = 0x2300;
const GL_TEXTURE_ENV_MODE: u32 = 0x2200;
const GL_MODULATE: u32 = 0x2100;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Path {
    Colors,
    Weights,
}

/// Counters for the log and reports.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stats {
    /// Lit glBegin/glEnd primitives cel-shaded.
    pub shaded: u64,
    /// Lit primitives passed through as stock, by reason.
    pub passed_in_list: u64,
    pub passed_no_unit: u64,
    pub passed_no_gpu: u64,
}

struct Recorded {
    v: [f32; 4],
    s: [f32; 2],
    colors: [(Vec3, Vec3, f32); 2],
}

struct Prim {
    mode: u32,
    unit: u32,
    path: Path,
    nx: NormalTransform,
    lights: Lights,
    sums: LightSums,
    mv: Mat4,
    two_side: bool,
    /// Ramp textures of the front and back material (Colors path).
    tex: [u32; 2],
    /// Last normal seen and its eye-space form: consecutive vertices often share a normal.
    last_normal: [f32; 3],
    last_eye: Option<Vec3>,
    /// Colours for the last colour epoch (Weights path).
    color_epoch: u64,
    colors: [(Vec3, Vec3, f32); 2],
    mtc: unsafe extern "C" fn(u32, f32),
}

/// The drawing side of a context.
pub struct Draw {
    gpu: Option<Gpu>,
    gpu_failed: bool,
    prim: Option<Prim>,
    record: Vec<Recorded>,
    warned_no_unit: bool,
    /// What happened so far.
    pub stats: Stats,
}

impl Draw {
    /// A context's drawing side before its first lit primitive.
    pub fn new() -> Draw {
        Draw {
            gpu: None,
            gpu_failed: false,
            prim: None,
            record: Vec::new(),
            warned_no_unit: false,
            stats: Stats::default(),
        }
    }

    /// Whether a shaded primitive is in progress.
    pub fn in_primitive(&self) -> bool {
        self.prim.is_some()
    }

    /// glBegin. True when the shim took the primitive over (it has called the real glBegin
    /// itself, or is recording).
    pub fn begin(&mut self, st: &GlState, mode: u32) -> bool {
        if !st.lighting.enabled || self.prim.is_some() || config::settings().mode == Mode::Off {
            return false;
        }
        if st.list_mode.is_some() {
            // Display lists are the "real programs" issue's: compiled as stock for now.
            self.stats.passed_in_list += 1;
            return false;
        }
        let Some(mtc) = gl().glMultiTexCoord1f else {
            return false;
        };
        if self.gpu.is_none() && !self.gpu_failed {
            self.gpu = Gpu::new();
            self.gpu_failed = self.gpu.is_none();
            if self.gpu_failed {
                config::log(
                    "driver lacks multitexture or 1D textures: passing lit drawing through",
                );
            }
        }
        let Some(gpu) = self.gpu.as_mut() else {
            self.stats.passed_no_gpu += 1;
            return false;
        };
        let unit = gpu.max_units.saturating_sub(1);
        if (unit as usize) < st.units_touched || unit == 0 {
            self.stats.passed_no_unit += 1;
            if !self.warned_no_unit {
                self.warned_no_unit = true;
                config::log("the program uses every texture unit: its lit drawing passes through");
            }
            return false;
        }
        let textured = st.units[..st.units_touched].iter().any(|u| u.any());
        let path = if st.lighting.color_material && !textured {
            Path::Weights
        } else {
            Path::Colors
        };
        let lighting = &st.lighting;
        let sums = LightSums::new(lighting);
        let mv = st.modelview.top();
        let two_side = lighting.model.two_side;

        call!(glDisable(e::LIGHTING));
        call!(glActiveTexture(e::TEXTURE0 + unit));
        call!(glEnable(e::TEXTURE_1D));
        // The unit is the shim's own; GL_MODULATE makes texel x toon colour.
        call!(glTexEnvi(
            GL_TEXTURE_ENV,
            GL_TEXTURE_ENV_MODE,
            GL_MODULATE as i32
        ));
        let mut tex = [0u32; 2];
        let mut alpha = 1.0;
        match path {
            Path::Colors => {
                for (face, slot) in tex
                    .iter_mut()
                    .enumerate()
                    .take(if two_side { 2 } else { 1 })
                {
                    let (cs, ci, a) = sums.colors(&lighting.materials[face]);
                    *slot = gpu.color_ramp(cs, ci);
                    if face == 0 {
                        alpha = a;
                    }
                }
                gpu.bind(tex[0]);
            }
            Path::Weights => {
                let w = gpu.weight_ramp();
                gpu.bind(w);
                tex = [w, w];
                call!(glEnable(GL_COLOR_SUM));
            }
        }
        call!(glActiveTexture(e::TEXTURE0 + st.active_texture as u32));
        if path == Path::Colors {
            call!(glColor4f(1.0, 1.0, 1.0, alpha));
        }
        let colors = [
            sums.colors(&lighting.materials[0]),
            sums.colors(&lighting.materials[1]),
        ];
        self.prim = Some(Prim {
            mode,
            unit,
            path,
            nx: NormalTransform::new(mv, st.transform.normalize, st.transform.rescale_normal),
            lights: Lights::new(lighting),
            sums,
            mv,
            two_side,
            tex,
            last_normal: [f32::NAN; 3],
            last_eye: None,
            color_epoch: st.color_epoch,
            colors,
            mtc,
        });
        self.stats.shaded += 1;
        if two_side {
            self.record.clear();
        } else {
            call!(glBegin(mode));
        }
        true
    }

    /// A vertex of the current primitive. True when consumed (recorded for two-sided drawing);
    /// false when the caller should forward the original glVertex call.
    #[inline]
    pub fn vertex(&mut self, st: &GlState, v: [f32; 4]) -> bool {
        let Some(p) = self.prim.as_mut() else {
            return false;
        };
        let n = st.normal.to_array();
        if n != p.last_normal {
            p.last_normal = n;
            p.last_eye = p.nx.eye_normal(st.normal);
        }
        let eye_pos = if p.lights.needs_position() {
            let q = p.mv * Vec4::from_array(v);
            let w = if q.w != 0.0 && q.w.is_finite() {
                q.w
            } else {
                1.0
            };
            q.truncate() / w
        } else {
            Vec3::ZERO
        };
        let (tf, tb) = p.lights.terms(p.last_eye, eye_pos);
        let ramp = self
            .gpu
            .as_ref()
            .map(|g| &g.ramp)
            .expect("gpu exists while a primitive does");
        if p.path == Path::Weights && p.color_epoch != st.color_epoch {
            p.color_epoch = st.color_epoch;
            p.colors = [
                p.sums.colors(&st.lighting.materials[0]),
                p.sums.colors(&st.lighting.materials[1]),
            ];
        }
        if p.two_side {
            self.record.push(Recorded {
                v,
                s: [ramp.coord(tf), ramp.coord(tb)],
                colors: p.colors,
            });
            return true;
        }
        if p.path == Path::Weights {
            emit_weight_colors(p.colors[0]);
        }
        // SAFETY: the real glMultiTexCoord1f, resolved non-null at glBegin, inside the
        // primitive the program began; the unit exists (below GL_MAX_TEXTURE_UNITS).
        unsafe { (p.mtc)(e::TEXTURE0 + p.unit, ramp.coord(tf)) };
        false
    }

    /// glEnd. True when the shim ended the primitive itself and put the state back.
    pub fn end(&mut self, st: &GlState) -> bool {
        let Some(p) = self.prim.take() else {
            return false;
        };
        if p.two_side {
            self.draw_two_sided(st, &p);
        } else {
            call!(glEnd());
        }
        restore(st, &p);
        true
    }

    /// After an internal failure: end and undo a primitive in progress, best effort.
    pub fn abandon(&mut self, st: &mut GlState) {
        if let Some(p) = self.prim.take() {
            if !p.two_side {
                call!(glEnd());
            }
            restore(st, &p);
        }
    }

    fn draw_two_sided(&mut self, st: &GlState, p: &Prim) {
        let culled = |face: u32| {
            st.cull_face && (st.cull_face_mode == face || st.cull_face_mode == e::FRONT_AND_BACK)
        };
        call!(glEnable(e::CULL_FACE));
        for (face, (gl_face, cull)) in [(e::FRONT, e::BACK), (e::BACK, e::FRONT)]
            .into_iter()
            .enumerate()
        {
            if culled(gl_face) {
                continue;
            }
            call!(glCullFace(cull));
            if p.path == Path::Colors && face == 1 {
                call!(glActiveTexture(e::TEXTURE0 + p.unit));
                if let Some(g) = self.gpu.as_ref() {
                    g.bind(p.tex[1]);
                }
                call!(glActiveTexture(e::TEXTURE0 + st.active_texture as u32));
                let a = p.sums.colors(&st.lighting.materials[1]).2;
                call!(glColor4f(1.0, 1.0, 1.0, a));
            }
            call!(glBegin(p.mode));
            for r in &self.record {
                if p.path == Path::Weights {
                    emit_weight_colors(r.colors[face]);
                }
                // SAFETY: as in `vertex`.
                unsafe { (p.mtc)(e::TEXTURE0 + p.unit, r.s[face]) };
                call!(glVertex4f(r.v[0], r.v[1], r.v[2], r.v[3]));
            }
            call!(glEnd());
        }
        if !st.cull_face {
            call!(glDisable(e::CULL_FACE));
        }
        call!(glCullFace(st.cull_face_mode));
    }
}

impl Default for Draw {
    fn default() -> Self {
        Draw::new()
    }
}

#[inline]
fn emit_weight_colors((cs, ci, a): (Vec3, Vec3, f32)) {
    let d = ci - cs;
    call!(glColor4f(d.x, d.y, d.z, a));
    call!(glSecondaryColor3f(cs.x, cs.y, cs.z));
}

/// Puts back everything `begin` changed, from the program's state as the model holds it.
fn restore(st: &GlState, p: &Prim) {
    call!(glEnable(e::LIGHTING));
    call!(glActiveTexture(e::TEXTURE0 + p.unit));
    call!(glDisable(e::TEXTURE_1D));
    call!(glActiveTexture(e::TEXTURE0 + st.active_texture as u32));
    if p.path == Path::Weights {
        if !st.color_sum {
            call!(glDisable(GL_COLOR_SUM));
        }
        call!(glSecondaryColor3f(0.0, 0.0, 0.0));
    }
    let c = st.color;
    call!(glColor4f(c.x, c.y, c.z, c.w));
}
