//! Drawing: where lit geometry is shaded.
//!
//! Immediate mode in `mode=vertex` takes the seed's CPU path: at glBegin with lighting on,
//! the shim turns lighting off, puts the toon ramp on a texture unit the program does not use,
//! and gives each vertex the ramp coordinate of its signed L.n; glEnd puts every changed piece
//! of state back. Two ways to colour the bands, picked per primitive:
//! - `Path::Colors`: a ramp texture holding the material's own shadow and lit colours (the
//!   seed's per-material texture), primary colour white: exact for constant materials and for
//!   textured surfaces (texel x toon colour).
//! - `Path::Weights`: under glColorMaterial, where the colour may change at every vertex, a
//!   ramp of weights w; each vertex carries C_i - C_s as primary and C_s as secondary colour,
//!   so GL draws C_s + w (C_i - C_s), still decided per pixel.
//!
//! With two-sided lighting the primitive is recorded and drawn twice, culling each face in
//! turn, so back faces get the back material and -n as GL's two-sided lighting would.
//!
//! Display lists, vertex arrays, and every draw in `mode=pixel`, take the driver-side path
//! (`shader.rs`): the toon program is bound around the draw and reads the fixed-function
//! state as the driver executes it.

use crate::config;
use crate::glc::*;
use crate::gpu::Gpu;
use crate::real::{call, gl};
use crate::shader::{Decline, ToonPrograms, Variant};
use celgl::gl as e;
use celgl::settings::Mode;
use celgl::split::{Output, Splitter};
use celgl::state::GlState;
use celgl::toon::{LightSums, Lights, NormalTransform};
use glam::{Mat4, Vec3, Vec4};
use std::collections::HashSet;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Path {
    Colors,
    Weights,
}

/// What kind of draw call the driver-side path is shading (for the report).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrawKind {
    Immediate,
    List,
    Arrays,
}

/// Counters for the log and reports.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// Lit glBegin/glEnd primitives shaded on the CPU path.
    pub immediate_cpu: u64,
    /// Lit glBegin/glEnd primitives split into bands on the CPU.
    pub immediate_split: u64,
    /// Lit glBegin/glEnd primitives shaded by the program.
    pub immediate_shader: u64,
    /// glCallList(s) shaded by the program.
    pub lists: u64,
    /// glDraw* shaded by the program.
    pub arrays: u64,
    /// Lit draws passed through as stock, with the reason.
    pub passed: Vec<(&'static str, u64)>,
}

impl Stats {
    /// Counts (and logs once) a lit draw passed through as stock.
    pub fn pass_reason(&mut self, why: &'static str) {
        self.pass(why);
    }

    fn pass(&mut self, why: &'static str) {
        match self.passed.iter_mut().find(|(w, _)| *w == why) {
            Some((_, n)) => *n += 1,
            None => self.passed.push((why, 1)),
        }
    }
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
    eval: VertexTerms,
    sums: LightSums,
    two_side: bool,
    /// Ramp textures of the front and back material (Colors path).
    tex: [u32; 2],
    /// Colours for the last colour epoch (Weights path).
    color_epoch: u64,
    colors: [(Vec3, Vec3, f32); 2],
    mtc: unsafe extern "C" fn(u32, f32),
}

enum Active {
    Cpu(Box<Prim>),
    Shader,
    Split(Box<SplitPrim>),
}

/// The per-vertex half of the toon math for one primitive: t = L.n front and back.
struct VertexTerms {
    nx: NormalTransform,
    lights: Lights,
    mv: Mat4,
    /// Last normal seen and its eye-space form: consecutive vertices often share a normal.
    last_normal: [f32; 3],
    last_eye: Option<Vec3>,
}

impl VertexTerms {
    fn new(st: &GlState) -> VertexTerms {
        let mv = st.modelview.top();
        VertexTerms {
            nx: NormalTransform::new(mv, st.transform.normalize, st.transform.rescale_normal),
            lights: Lights::new(&st.lighting),
            mv,
            last_normal: [f32::NAN; 3],
            last_eye: None,
        }
    }

    /// (front, back) signed diffuse terms of a vertex with this normal.
    #[inline]
    fn terms(&mut self, normal: Vec3, v: [f32; 4]) -> (f32, f32) {
        let n = normal.to_array();
        if n != self.last_normal {
            self.last_normal = n;
            self.last_eye = self.nx.eye_normal(normal);
        }
        let eye_pos = if self.lights.needs_position() {
            let q = self.mv * Vec4::from_array(v);
            let w = if q.w != 0.0 && q.w.is_finite() { q.w } else { 1.0 };
            q.truncate() / w
        } else {
            Vec3::ZERO
        };
        self.lights.terms(self.last_eye, eye_pos)
    }
}

/// A primitive being recorded for splitting (see `celgl::split`).
struct SplitPrim {
    mode: u32,
    eval: VertexTerms,
    sums: LightSums,
    two_side: bool,
    color_epoch: u64,
    colors: [(Vec3, Vec3, f32); 2],
    flat_ok: bool,
}

/// The drawing side of a context.
pub struct Draw {
    gpu: Option<Gpu>,
    gpu_failed: bool,
    active: Option<Active>,
    record: Vec<Recorded>,
    warned: HashSet<&'static str>,
    /// Vertices shaded on the CPU path so far (for the `fault` test knob).
    vertices: u64,
    /// The split path's band splitter, its recorded vertices (front, back) and its output.
    splitter: Option<Splitter>,
    split_in: [Vec<celgl::split::Vtx>; 2],
    split_out: Vec<u32>,
    /// Split triangles waiting to be drawn (see `batch.rs`), and whether all may be drawn flat.
    batch: Vec<u32>,
    batch_flat: bool,
    batch_textured: bool,
    batch_pending: bool,
    /// What happened so far.
    pub stats: Stats,
}

impl Draw {
    /// A context's drawing side before its first lit primitive.
    pub fn new() -> Draw {
        Draw {
            gpu: None,
            gpu_failed: false,
            active: None,
            record: Vec::new(),
            warned: HashSet::new(),
            vertices: 0,
            splitter: None,
            split_in: [Vec::new(), Vec::new()],
            split_out: Vec::new(),
            batch: Vec::new(),
            batch_flat: true,
            batch_textured: false,
            batch_pending: false,
            stats: Stats::default(),
        }
    }

    /// Whether the shim supplies the colours of the primitive in progress (glColor calls are
    /// then tracked, not forwarded).
    pub fn consumes_color(&self) -> bool {
        matches!(self.active, Some(Active::Cpu(_) | Active::Split(_)))
    }

    /// Whether glNormal and glTexCoord calls need not reach the driver now (the split path
    /// records them and sets the final values once at glEnd).
    #[inline]
    pub fn consumes_attributes(&self) -> bool {
        matches!(self.active, Some(Active::Split(_)))
    }

    /// Whether any shaded primitive is in progress.
    pub fn in_primitive(&self) -> bool {
        self.active.is_some()
    }

    /// Counts (and logs once) a lit draw passed through as stock.
    pub fn pass_reason(&mut self, why: &'static str) {
        self.pass(why);
    }

    fn pass(&mut self, why: &'static str) {
        self.stats.pass(why);
        if self.warned.insert(why) {
            config::log(&format!("passing lit drawing through: {why}"));
        }
    }

    fn gpu(&mut self) -> Option<&mut Gpu> {
        if self.gpu.is_none() && !self.gpu_failed {
            self.gpu = Gpu::new();
            self.gpu_failed = self.gpu.is_none();
        }
        self.gpu.as_mut()
    }

    /// The ramp unit, if the program leaves one free.
    fn free_unit(&mut self, st: &GlState) -> Option<u32> {
        let Some(gpu) = self.gpu() else {
            self.pass("the driver lacks multitexture or 1D textures");
            return None;
        };
        let unit = gpu.max_units.saturating_sub(1);
        if unit == 0 || (unit as usize) < st.units_touched {
            self.pass("the program uses every texture unit");
            return None;
        }
        Some(unit)
    }

    /// Whether lit drawing should be shaded now at all (`lit`: lighting is or will be on).
    fn wants(&self, lit: bool) -> bool {
        lit && self.active.is_none() && config::settings().mode != Mode::Off
    }

    /// Binds the toon program around a draw the driver evaluates (list, arrays, or immediate
    /// in pixel mode). True when bound: the caller must call `shader_end` after the draw.
    /// `st` is the state the draw's geometry sees (for a list: after what the list sets).
    pub fn shader_begin(&mut self, st: &GlState, kind: DrawKind) -> bool {
        if !self.wants(st.lighting.enabled) {
            return false;
        }
        if st.list_mode.is_some() {
            // Compiled as stock; shaded when the list is called.
            return false;
        }
        if config::settings().mode == Mode::Auto && self.warned.insert("auto: program") {
            config::log("auto: display lists and array draws take the toon program, per vertex");
        }
        if let Err(d) = ToonPrograms::check(st) {
            self.pass(d.reason());
            return false;
        }
        let Some(unit) = self.free_unit(st) else {
            return false;
        };
        let per_pixel = config::settings().mode == Mode::Pixel;
        let gpu = self.gpu.as_mut().expect("free_unit made it");
        if !gpu.bind_program(&Variant::for_state(st, per_pixel)) {
            if kind != DrawKind::Immediate {
                self.pass(Decline::NoGlsl.reason()); // immediate mode falls back instead
            }
            return false;
        }
        call!(glActiveTexture(e::TEXTURE0 + unit));
        let w = gpu.weight_ramp();
        gpu.bind(w);
        call!(glActiveTexture(e::TEXTURE0 + st.active_texture as u32));
        match kind {
            DrawKind::Immediate => self.stats.immediate_shader += 1,
            DrawKind::List => self.stats.lists += 1,
            DrawKind::Arrays => self.stats.arrays += 1,
        }
        true
    }

    /// Unbinds the toon program after a draw `shader_begin` bound it for.
    pub fn shader_end(&mut self) {
        if let Some(gpu) = self.gpu.as_mut() {
            gpu.unbind_program();
        }
    }

    /// glBegin. True when the shim took the primitive over (it has called the real glBegin
    /// itself, or is recording).
    pub fn begin(&mut self, st: &GlState, mode: u32) -> bool {
        if !self.wants(st.lighting.enabled) {
            return false;
        }
        if st.list_mode.is_some() {
            return false; // compiled as stock, shaded at glCallList
        }
        if st.program != 0 {
            self.pass(Decline::ProgramShader.reason());
            return false; // the program's own shader draws it, untouched
        }
        let mode_setting = config::settings().mode;
        let used = &st.units[..st.units_touched.max(1)];
        let splittable = st.polygon_mode == [e::FILL; 2]
            && !used.iter().any(|u| u.any_texgen() && u.any())
            && !used[1..].iter().any(|u| u.any());
        if matches!(mode_setting, Mode::Split | Mode::Auto) && splittable && !st.normal_array {
            if mode_setting == Mode::Auto && self.warned.insert("auto: split") {
                config::log("auto: immediate-mode primitives are split into bands on the CPU");
            }
            return self.split_begin(st, mode);
        }
        // Anything else draws now: the batch goes first.
        self.flush(st);
        if mode_setting == Mode::Pixel || st.normal_array {
            // Per-pixel bands, or normals the CPU cannot see (glArrayElement): the program.
            if self.shader_begin(st, DrawKind::Immediate) {
                self.active = Some(Active::Shader);
                call!(glBegin(mode));
                return true;
            }
            if st.normal_array || self.gpu.as_mut().is_none_or(|g| g.glsl_available()) {
                return false;
            }
            // The driver cannot run the program: per-vertex on the CPU instead.
            if self.warned.insert("pixel: fallback") {
                config::log("mode=pixel needs GLSL 1.20, which this driver lacks: immediate mode falls back to vertex");
            }
        }
        if mode_setting == Mode::Auto && self.warned.insert("auto: vertex") {
            config::log("auto: polygon mode lines or points, texgen, or several texture units: immediate mode takes the per-vertex ramp coordinate");
        }
        let Some(mtc) = gl().glMultiTexCoord1f else {
            return false;
        };
        let Some(unit) = self.free_unit(st) else {
            return false;
        };
        let gpu = self.gpu.as_mut().expect("free_unit made it");
        let textured = st.units[..st.units_touched].iter().any(|u| u.any());
        let path = if st.lighting.color_material && !textured { Path::Weights } else { Path::Colors };
        let lighting = &st.lighting;
        let sums = LightSums::new(lighting);
        let two_side = lighting.model.two_side;

        call!(glDisable(e::LIGHTING));
        call!(glActiveTexture(e::TEXTURE0 + unit));
        call!(glEnable(e::TEXTURE_1D));
        // The unit is the shim's own; GL_MODULATE makes texel x toon colour.
        call!(glTexEnvi(GL_TEXTURE_ENV, GL_TEXTURE_ENV_MODE, GL_MODULATE as i32));
        let mut tex = [0u32; 2];
        let mut alpha = 1.0;
        match path {
            Path::Colors => {
                for (face, slot) in tex.iter_mut().enumerate().take(if two_side { 2 } else { 1 }) {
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
        let colors = [sums.colors(&lighting.materials[0]), sums.colors(&lighting.materials[1])];
        self.active = Some(Active::Cpu(Box::new(Prim {
            mode,
            unit,
            path,
            eval: VertexTerms::new(st),
            sums,
            two_side,
            tex,
            color_epoch: st.color_epoch,
            colors,
            mtc,
        })));
        self.stats.immediate_cpu += 1;
        if two_side {
            self.record.clear();
        } else {
            call!(glBegin(mode));
        }
        true
    }

    /// Starts recording a primitive for the split path: nothing reaches the driver until
    /// glEnd.
    fn split_begin(&mut self, st: &GlState, mode: u32) -> bool {
        if celgl::split::output_for(mode).is_none() {
            return false; // GL_INVALID_ENUM: the driver reports it
        }
        if self.splitter.is_none() {
            let s = config::settings();
            self.splitter = Some(Splitter::new(&celgl::ramp::Ramp::new(s.style, s.threshold)));
        }
        let lighting = &st.lighting;
        let sums = LightSums::new(lighting);
        self.split_in[0].clear();
        self.split_in[1].clear();
        self.active = Some(Active::Split(Box::new(SplitPrim {
            mode,
            eval: VertexTerms::new(st),
            sums,
            two_side: lighting.model.two_side,
            color_epoch: st.color_epoch,
            colors: [sums.colors(&lighting.materials[0]), sums.colors(&lighting.materials[1])],
            // Constant colours per piece: flat shading is exact and cheaper to fill.
            flat_ok: !lighting.color_material && st.shade_model == e::SMOOTH,
        })));
        self.stats.immediate_split += 1;
        true
    }

    fn split_vertex(&mut self, st: &GlState, v: [f32; 4]) -> bool {
        let Some(Active::Split(p)) = self.active.as_mut() else {
            return false;
        };
        let (tf, tb) = p.eval.terms(st.normal, v);
        if p.color_epoch != st.color_epoch {
            p.color_epoch = st.color_epoch;
            p.colors = [p.sums.colors(&st.lighting.materials[0]), p.sums.colors(&st.lighting.materials[1])];
        }
        let faces = if p.two_side { 2 } else { 1 };
        for face in 0..faces {
            let (cs, ci, a) = p.colors[face];
            let tex = st.texcoord.to_array();
            let t = if face == 0 { tf } else { tb };
            self.split_in[face].push([
                v[0], v[1], v[2], v[3], tex[0], tex[1], tex[2], tex[3], cs.x, cs.y, cs.z, ci.x, ci.y, ci.z, a, t,
            ]);
        }
        true
    }

    /// Splits the recorded primitive and draws the pieces from client arrays with lighting
    /// off; puts back everything it changes.
    fn split_end(&mut self, st: &GlState, p: &SplitPrim) {
        let Some(out_kind) = celgl::split::output_for(p.mode) else { return };
        let culled = |face: u32| st.cull_face && (st.cull_face_mode == face || st.cull_face_mode == e::FRONT_AND_BACK);
        let faces: &[(usize, u32, u32)] = if p.two_side && out_kind == Output::Triangles {
            &[(0, e::FRONT, e::BACK), (1, e::BACK, e::FRONT)]
        } else {
            &[(0, 0, 0)]
        };
        let textured = st.units[0].any();
        if self.batch_pending && self.batch_textured != textured {
            self.flush(st);
        }
        let splitter = self.splitter.as_mut().expect("made at begin");
        splitter.textured = textured;
        if faces.len() == 1 && out_kind == Output::Triangles {
            // One-sided triangles join the batch, drawn by the next call that needs it.
            let verts = &self.split_in[0];
            let batch = &mut self.batch;
            celgl::split::for_each_primitive(p.mode, verts.len(), |idx| {
                splitter.push(&[&verts[idx[0]], &verts[idx[1]], &verts[idx[2]]], batch);
            });
            self.batch_flat &= p.flat_ok;
            self.batch_textured = textured;
            let was = self.batch_pending;
            self.batch_pending = !self.batch.is_empty();
            crate::batch::set_pending(was, self.batch_pending);
            if self.batch.len() > MAX_BATCH_WORDS {
                self.flush(st);
            }
            return;
        }
        self.flush(st);
        let splitter = self.splitter.as_mut().expect("made at begin");
        let mut out = std::mem::take(&mut self.split_out);
        call!(glDisable(e::LIGHTING));
        if p.flat_ok {
            call!(glShadeModel(e::FLAT));
        }
        for &(face, gl_face, cull) in faces {
            if gl_face != 0 && culled(gl_face) {
                continue;
            }
            out.clear();
            let verts = &self.split_in[face];
            celgl::split::for_each_primitive(p.mode, verts.len(), |idx| {
                let vs: [&celgl::split::Vtx; 3] = std::array::from_fn(|k| &verts[idx[k.min(idx.len() - 1)]]);
                splitter.push(&vs[..idx.len()], &mut out);
            });
            if out.is_empty() {
                continue;
            }
            if gl_face != 0 {
                call!(glEnable(e::CULL_FACE));
                call!(glCullFace(cull));
            }
            draw_arrays(st, out_kind.gl_mode(), &out, textured);
        }
        if p.two_side && out_kind == Output::Triangles {
            if !st.cull_face {
                call!(glDisable(e::CULL_FACE));
            }
            call!(glCullFace(st.cull_face_mode));
        }
        if p.flat_ok {
            call!(glShadeModel(e::SMOOTH));
        }
        call!(glEnable(e::LIGHTING));
        restore_current(st);
        self.split_out = out;
    }

    /// Draws the batch of split triangles, if any, with lighting off, and puts back what it
    /// changed. Called before anything that could observe or change how the batch is drawn.
    pub fn flush(&mut self, st: &GlState) {
        if !self.batch_pending {
            return;
        }
        call!(glDisable(e::LIGHTING));
        let flat = self.batch_flat && st.shade_model == e::SMOOTH;
        if flat {
            call!(glShadeModel(e::FLAT));
        }
        draw_arrays(st, e::TRIANGLES, &self.batch, self.batch_textured);
        if flat {
            call!(glShadeModel(e::SMOOTH));
        }
        if st.lighting.enabled {
            call!(glEnable(e::LIGHTING));
        }
        restore_current(st);
        self.batch.clear();
        self.batch_flat = true;
        self.batch_pending = false;
        crate::batch::set_pending(true, false);
    }

    /// Drops a pending batch without drawing it (its context is going away).
    pub fn drop_batch(&mut self) {
        if self.batch_pending {
            self.batch.clear();
            self.batch_pending = false;
            crate::batch::set_pending(true, false);
        }
    }

    /// A vertex of the current primitive. True when consumed (recorded for two-sided drawing);
    /// false when the caller should forward the original glVertex call.
    #[inline]
    pub fn vertex(&mut self, st: &GlState, v: [f32; 4]) -> bool {
        if matches!(self.active, Some(Active::Cpu(_) | Active::Split(_))) {
            self.vertices += 1;
            if config::settings().fault == Some(self.vertices) {
                panic!("fault injected at vertex {} (the fault setting)", self.vertices);
            }
        }
        if matches!(self.active, Some(Active::Split(_))) {
            return self.split_vertex(st, v);
        }
        let Some(Active::Cpu(p)) = self.active.as_mut() else {
            return false;
        };
        let (tf, tb) = p.eval.terms(st.normal, v);
        let ramp = self.gpu.as_ref().map(|g| &g.ramp).expect("gpu exists while a primitive does");
        if p.path == Path::Weights && p.color_epoch != st.color_epoch {
            p.color_epoch = st.color_epoch;
            p.colors = [p.sums.colors(&st.lighting.materials[0]), p.sums.colors(&st.lighting.materials[1])];
        }
        if p.two_side {
            self.record.push(Recorded { v, s: [ramp.coord(tf), ramp.coord(tb)], colors: p.colors });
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
        match self.active.take() {
            None => false,
            Some(Active::Shader) => {
                call!(glEnd());
                self.shader_end();
                true
            }
            Some(Active::Split(p)) => {
                self.split_end(st, &p);
                true
            }
            Some(Active::Cpu(p)) => {
                if p.two_side {
                    self.draw_two_sided(st, &p);
                } else {
                    call!(glEnd());
                }
                restore(st, &p);
                true
            }
        }
    }

    /// After an internal failure: end and undo a primitive in progress, best effort.
    /// After an internal failure inside a primitive: leave the driver inside the primitive
    /// the program began (its remaining vertices and its glEnd pass straight through, so the
    /// program sees no GL error), and return what to put back once that glEnd has run.
    pub fn abandon(&mut self, st: &GlState) -> Option<PendingRestore> {
        match self.active.take()? {
            Active::Shader => Some(PendingRestore { unbind_program: true, cpu: None }),
            Active::Split(p) => {
                // Nothing reached the driver yet: give it the current attributes and begin
                // the program's primitive for it.
                let (c, n, t) = (st.color, st.normal, st.texcoord);
                call!(glColor4f(c.x, c.y, c.z, c.w));
                call!(glNormal3f(n.x, n.y, n.z));
                call!(glTexCoord4f(t.x, t.y, t.z, t.w));
                call!(glBegin(p.mode));
                None
            }
            Active::Cpu(p) => {
                if p.two_side {
                    call!(glBegin(p.mode)); // the recorded part is lost; the rest draws stock
                }
                Some(PendingRestore {
                    unbind_program: false,
                    cpu: Some(CpuRestore {
                        unit: p.unit,
                        weights: p.path == Path::Weights,
                        active_texture: st.active_texture as u32,
                        color_sum: st.color_sum,
                        color: st.color,
                    }),
                })
            }
        }
    }

    fn draw_two_sided(&mut self, st: &GlState, p: &Prim) {
        let culled = |face: u32| st.cull_face && (st.cull_face_mode == face || st.cull_face_mode == e::FRONT_AND_BACK);
        call!(glEnable(e::CULL_FACE));
        for (face, (gl_face, cull)) in [(e::FRONT, e::BACK), (e::BACK, e::FRONT)].into_iter().enumerate() {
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

/// What a primitive abandoned after an internal failure still has to put back.
pub struct PendingRestore {
    unbind_program: bool,
    cpu: Option<CpuRestore>,
}

struct CpuRestore {
    unit: u32,
    weights: bool,
    active_texture: u32,
    color_sum: bool,
    color: Vec4,
}

impl PendingRestore {
    /// Runs after the program's glEnd: plain GL calls only.
    pub fn run(self) {
        if self.unbind_program {
            call!(glUseProgram(0));
        }
        if let Some(r) = self.cpu {
            restore_state(r.unit, r.weights, r.active_texture, r.color_sum, r.color);
        }
    }
}

/// Puts back everything the CPU path's `begin` changed, from the program's state as the
/// model holds it.
fn restore(st: &GlState, p: &Prim) {
    restore_state(p.unit, p.path == Path::Weights, st.active_texture as u32, st.color_sum, st.color);
}

fn restore_state(unit: u32, weights: bool, active_texture: u32, color_sum: bool, c: Vec4) {
    call!(glEnable(e::LIGHTING));
    call!(glActiveTexture(e::TEXTURE0 + unit));
    call!(glDisable(e::TEXTURE_1D));
    call!(glActiveTexture(e::TEXTURE0 + active_texture));
    if weights {
        if !color_sum {
            call!(glDisable(GL_COLOR_SUM));
        }
        call!(glSecondaryColor3f(0.0, 0.0, 0.0));
    }
    call!(glColor4f(c.x, c.y, c.z, c.w));
}

/// A batch is drawn once it holds this many words (about 1.6 MB), bounding its memory.
const MAX_BATCH_WORDS: usize = 400_000;

/// The current colour, normal and texture coordinate the program set, given back to the driver
/// after the shim drew with arrays of its own (which leave them undefined) or consumed them.
fn restore_current(st: &GlState) {
    let (c, n, t) = (st.color, st.normal, st.texcoord);
    call!(glColor4f(c.x, c.y, c.z, c.w));
    call!(glNormal3f(n.x, n.y, n.z));
    call!(glTexCoord4f(t.x, t.y, t.z, t.w));
}

/// Client arrays the program may have enabled that must not feed the shim's draw.
const OTHER_ARRAYS: [u32; 5] = [0x8075, 0x8077, 0x8079, 0x8457, 0x845E]; // normal, index, edge flag, fog, secondary

/// Draws output vertices of `celgl::split` (position, colour, texture coordinate) from client
/// arrays. The program's client array state is saved and put back with glPush/PopClientAttrib.
fn draw_arrays(st: &GlState, mode: u32, out: &[u32], textured: bool) {
    let words = celgl::split::out_words(textured);
    let stride = (words * 4) as i32;
    let base = out.as_ptr();
    call!(glPushClientAttrib(GL_CLIENT_VERTEX_ARRAY_BIT));
    call!(glBindBuffer(GL_ARRAY_BUFFER, 0));
    for a in OTHER_ARRAYS {
        call!(glDisableClientState(a));
    }
    for unit in 1..st.units_touched.max(1) {
        call!(glClientActiveTexture(e::TEXTURE0 + unit as u32));
        call!(glDisableClientState(GL_TEXTURE_COORD_ARRAY));
    }
    call!(glClientActiveTexture(e::TEXTURE0));
    call!(glEnableClientState(GL_VERTEX_ARRAY));
    call!(glEnableClientState(GL_COLOR_ARRAY));
    // The pointers stay inside `out` (offsets 4 and 5 words lie inside every vertex); the
    // driver reads the arrays during glDrawArrays only, while `out` is alive.
    call!(glVertexPointer(4, GL_FLOAT, stride, base as *const _));
    call!(glColorPointer(4, GL_UNSIGNED_BYTE, stride, base.wrapping_add(4) as *const _));
    if textured {
        call!(glEnableClientState(GL_TEXTURE_COORD_ARRAY));
        call!(glTexCoordPointer(4, GL_FLOAT, stride, base.wrapping_add(5) as *const _));
    } else {
        call!(glDisableClientState(GL_TEXTURE_COORD_ARRAY));
    }
    call!(glDrawArrays(mode, 0, (out.len() / words) as i32));
    call!(glPopClientAttrib());
}
