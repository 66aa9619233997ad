//! The CPU ramp executor (`Path::CpuRamp`), the seed's runtime step: at glBegin lighting goes
//! off and the toon ramp goes on the plan's texture unit; each vertex gets the ramp coordinate
//! of its signed L.n before the program's glVertex is forwarded; glEnd puts everything back.
//! Two ways to colour the bands (`CpuColors`):
//! - per material: a ramp texture holding the material's own shadow and lit colours, primary
//!   colour white; exact for constant materials and under the program's own texture;
//! - weights: untextured, where the material may change at every vertex (glMaterial between
//!   glBegin and glEnd, glColor under glColorMaterial), a ramp of weights w; the vertices carry
//!   C_i - C_s as primary and C_s as secondary colour, set at glBegin and again after each
//!   change, so GL draws C_s + w (C_i - C_s), still decided per pixel.
//!
//! With specular highlights (weights, one light) the seed's second ramp goes on the unit after
//! the ramp's: a coordinate per vertex from GL's specular term, the texel edge at the
//! threshold, the texture adding the highlight colour (GL_ADD) after the ramp's weights have
//! modulated the diffuse part.
//!
//! With two-sided lighting the primitive is recorded and drawn twice, culling each face in
//! turn, so back faces get the back material and -n as GL's two-sided lighting would. A long
//! one is drawn in chunks of about `CHUNK` vertices, each cut where restarting the mode gives
//! the same triangles (after whole triangles or quads; strips after an even count, carrying
//! the last two vertices; fans carrying the first and the last), so the record stays
//! bounded. Polygons, points and lines are recorded whole.
//!
//! Needs from the plan: the colour scheme, two-sidedness, whether it draws highlights and the
//! ramp unit.

use super::scope::{program_culls, ColorMaterialOff, Culling, LightingOff, RampUnit, RimUnit, SpecularUnit};
use super::split::SetupKey;
use super::VertexTerms;
use crate::gpu::Gpu;
use crate::real::{call, gl};
use celgl::gl as e;
use celgl::plan::CpuColors;
use celgl::ramp::Ramp;
use celgl::state::GlState;
use celgl::tone::ToneMap;
use celgl::toon::LightSums;
use glam::{Vec3, Vec4};
use std::sync::atomic::{AtomicUsize, Ordering};

/// How many contexts keep a CPU ramp set-up after their last primitive ([`KeptScopes`]).
/// Global, as the split batch's count is, so that the check every GL export makes
/// (`batch::flush_pending`) is one relaxed load while nothing is kept anywhere.
static KEPT: AtomicUsize = AtomicUsize::new(0);

/// Whether any context may keep a CPU ramp set-up (then the caller asks its own).
#[inline]
pub fn any_kept() -> bool {
    KEPT.load(Ordering::Relaxed) != 0
}

type MultiTexCoord1f = unsafe extern "C" fn(u32, f32);

/// Recorded vertices of a two-sided primitive after which a chunk is drawn (when the mode
/// can be cut there).
const CHUNK: usize = 4096;

/// Where a two-sided primitive of `mode` can be cut after `len` recorded vertices: the
/// vertices to carry into the next chunk (`usize::MAX`: a fan's first and last), or None.
fn cut(mode: u32, len: usize) -> Option<usize> {
    match mode {
        e::TRIANGLES if len / 3 * 3 == len => Some(0),
        e::QUADS if len & 3 == 0 => Some(0),
        e::TRIANGLE_STRIP | e::QUAD_STRIP if len & 1 == 0 => Some(2),
        e::TRIANGLE_FAN => Some(usize::MAX),
        _ => None,
    }
}

/// What the primitive changed, put back when dropped.
pub struct Scopes {
    /// What the scopes were made for (the next primitive with the same can take them).
    made: Made,
    /// The ramp (and specular) texture bound now.
    bound: [u32; 2],
    _ramp_unit: RampUnit,
    _spec_unit: Option<SpecularUnit>,
    _rim_unit: Option<RimUnit>,
    _lighting: LightingOff,
    /// Dropped last: GL_COLOR_MATERIAL on again just before the program's colour is put back.
    _color_material: ColorMaterialOff,
}

/// The seed's second ramp on the unit after the ramp's (`Setup::specular`): a coordinate per
/// vertex from GL's specular term of the one light, mapped so that the texel edge falls at
/// the threshold; the texture adds the highlight colour (light times material specular).
struct Spec {
    unit: u32,
    threshold: f32,
    local_viewer: bool,
    shininess: [f32; 2],
    /// The specular textures of the front and back material.
    tex: [u32; 2],
}

impl Spec {
    /// The specular ramp's coordinate of term `s`: texel 1 (the highlight) from the threshold
    /// up, linear in s, so interpolation puts the edge where the interpolated term crosses the
    /// threshold (as the per-vertex program steps it).
    #[inline]
    fn coord(&self, s: f32) -> f32 {
        0.5 + 0.25 * (s - self.threshold)
    }
}

/// A primitive in progress on the CPU ramp path.
pub struct Prim {
    mode: u32,
    unit: u32,
    colors_kind: CpuColors,
    /// The set-up key, the per-vertex terms (`eval`) and the light sums.
    setup: Box<(SetupKey, VertexTerms, LightSums)>,
    sums: LightSums,
    two_side: bool,
    /// Ramp textures of the front and back material (per-material colours).
    tex: [u32; 2],
    /// Colours for the last colour epoch (weights).
    color_epoch: u64,
    colors: [(Vec3, Vec3, f32); 2],
    mtc: MultiTexCoord1f,
    /// The ramp's tone map, applied to the band colours as they are computed.
    tone: ToneMap,
    /// A chunk of the two-sided primitive has been drawn (the front ramp must be bound again).
    drawn: bool,
    /// Specular highlights on a second unit.
    spec: Option<Spec>,
    scopes: Scopes,
}

struct Recorded {
    v: [f32; 4],
    s: [f32; 2],
    /// The specular ramp's coordinates (front, back), when it is drawn.
    h: [f32; 2],
    colors: [(Vec3, Vec3, f32); 2],
}

/// What the CPU ramp needs from the plan.
pub struct Setup {
    /// The ramp's texture unit.
    pub unit: u32,
    /// How the bands get their colours.
    pub colors: CpuColors,
    /// Two-sided lighting.
    pub two_side: bool,
    /// Specular highlights on the unit after the ramp's.
    pub specular: bool,
    /// The rim light on the unit after the ramp's (`scope::RimUnit`).
    pub rim: bool,
}

/// The CPU ramp path of one context: the record of a two-sided primitive, and the set-up of
/// the last primitive while it is kept.
#[derive(Default)]
pub struct CpuPath {
    record: Vec<Recorded>,
    kept: Option<KeptScopes>,
    /// The last primitive's light set-up and what it was computed from: the next primitive
    /// under the same lights, light model and modelview (`SetupKey`, as the split path's)
    /// takes it as it is.
    spare: Option<Box<(SetupKey, VertexTerms, LightSums)>>,
}

/// What a primitive's scopes were made for: the next primitive with the same takes them as
/// they are (binding its own ramp textures).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Made {
    unit: u32,
    weights: bool,
    /// The ramp unit's RGB_SCALE (bits).
    scale: u32,
    specular: bool,
    rim: bool,
}

/// The last primitive's set-up (lighting off, the ramp's unit and the specular one), kept
/// after its glEnd: switched off and on around every primitive, it made the driver draw and
/// revalidate its state per primitive (in llvmpipe ~50,000 instructions each). Put back when
/// dropped: by the next call that is not a vertex attribute, a light, a material or another
/// primitive with the same set-up (`Draw::flush`, `Draw::flush_batch`, `Draw::begin`), as the
/// split batch is drawn; counted in [`KEPT`] meanwhile.
struct KeptScopes(Option<Scopes>);

impl KeptScopes {
    fn new(s: Scopes) -> KeptScopes {
        KEPT.fetch_add(1, Ordering::AcqRel);
        KeptScopes(Some(s))
    }

    /// The scopes, to be used again or forgotten (the count drops with `self`).
    fn take(mut self) -> Option<Scopes> {
        self.0.take()
    }
}

impl Drop for KeptScopes {
    fn drop(&mut self) {
        KEPT.fetch_sub(1, Ordering::AcqRel);
        // The scopes (if still held) drop after this: the state put back.
    }
}

impl CpuPath {
    /// Sets the state up and begins the program's primitive (or, two-sided, starts
    /// recording). None when the driver lacks glMultiTexCoord1f.
    pub fn begin(&mut self, gpu: &mut Gpu, ramp: &Ramp, st: &GlState, mode: u32, setup: Setup) -> Option<Box<Prim>> {
        let Setup { unit, colors: colors_kind, two_side, specular, rim } = setup;
        let mtc = gl().glMultiTexCoord1f?;
        let lighting = &st.lighting;
        let setup = match self.spare.take() {
            Some(s) if s.0.matches(st) => s,
            _ => Box::new((SetupKey::of(st), VertexTerms::new(st), LightSums::new(lighting))),
        };
        let sums = setup.2;
        let tone = ramp.tone();
        let weights = colors_kind == CpuColors::Weights;
        let mut tex = [0u32; 2];
        let scale = if weights { ramp.weight_scale() } else { 1.0 };
        let spec_on = specular && ramp.specular().is_some();
        let rim_on = rim && ramp.rim().is_some();
        let made = Made { unit, weights, scale: scale.to_bits(), specular: spec_on, rim: rim_on };
        let mut ramp_tex = |gpu: &mut Gpu| {
            // Made while the ramp unit is active, so an upload binds nothing on the program's.
            match colors_kind {
                CpuColors::PerMaterial => {
                    for (face, slot) in tex.iter_mut().enumerate().take(if two_side { 2 } else { 1 }) {
                        let (cs, ci, _) = celgl::tone::toned(&tone, sums.colors(&lighting.materials[face]));
                        *slot = gpu.color_ramp(ramp, cs, ci);
                    }
                }
                CpuColors::Weights => tex = [gpu.weight_ramp(ramp); 2],
            }
            tex[0]
        };
        // The last primitive's set-up, if it was made for the same (else put back now).
        let reused = self.kept.take().and_then(KeptScopes::take).filter(|k| k.made == made);
        let reusing = reused.is_some();
        let (scope_lighting, scope_color_material, ramp_unit, reused_spec, bound) = match reused {
            Some(Scopes {
                made: _,
                bound,
                _ramp_unit: ramp_unit,
                _spec_unit: spec_unit,
                _rim_unit: rim_unit,
                _lighting: lighting_off,
                _color_material: color_material_off,
            }) => {
                // The rim colour follows the material's lit colour: put back, set up again below.
                drop(rim_unit);
                // The weight ramp is one texture for the context, bound already: made again
                // only after a reload, and the program's binding or deleting of its name
                // draws first, both of which put back what is kept. (Selecting the unit alone
                // would make the driver draw what it has buffered.) A material's ramp may be
                // another texture, made while the ramp's unit is active.
                let t = if weights {
                    tex = [bound[0]; 2];
                    bound[0]
                } else {
                    let t = {
                        let _unit = super::scope::ActiveUnit::select(unit, st);
                        ramp_tex(gpu)
                    };
                    ramp_unit.bind(t, st);
                    t
                };
                (lighting_off, color_material_off, ramp_unit, spec_unit, [t, bound[1]])
            }
            None => {
                let lighting_off = LightingOff::new(st);
                let color_material_off = ColorMaterialOff::new(st);
                let ramp_unit = RampUnit::new(unit, weights, scale, st, || ramp_tex(gpu));
                (lighting_off, color_material_off, ramp_unit, None, [tex[0], 0])
            }
        };
        let mut bound = bound;
        let colors = [
            celgl::tone::toned(&tone, sums.colors(&lighting.materials[0])),
            celgl::tone::toned(&tone, sums.colors(&lighting.materials[1])),
        ];
        let mut spec = None;
        let mut spec_unit = None;
        if let (true, Some(threshold)) = (specular, ramp.specular()) {
            let m = &lighting.materials;
            let product = |face: usize| celgl::toon::specular_products(lighting, &m[face]).first().copied();
            let mut stex = [0u32; 2];
            let mut spec_tex = |gpu: &mut Gpu| {
                for (face, slot) in stex.iter_mut().enumerate().take(if two_side { 2 } else { 1 }) {
                    *slot = gpu.specular_ramp(product(face).unwrap_or(Vec3::ZERO));
                }
                stex[0]
            };
            spec_unit = Some(match reused_spec {
                Some(u) => {
                    let t = {
                        let _unit = super::scope::ActiveUnit::select(unit + 1, st);
                        spec_tex(gpu)
                    };
                    u.bind(t, st);
                    u
                }
                None => SpecularUnit::new(unit + 1, st, || spec_tex(gpu)),
            });
            bound[1] = stex[0];
            spec = Some(Spec {
                unit: unit + 1,
                threshold,
                local_viewer: lighting.model.local_viewer,
                shininess: [m[0].shininess, m[1].shininess],
                tex: stex,
            });
        }
        // The rim light on the unit after the ramp's: the rim colour (or the lit colour
        // brightened halfway to white) where N.V < W.
        let rim_unit = match (rim, ramp.rim()) {
            (true, Some((width, colour))) => {
                let rgb = colour.unwrap_or_else(|| {
                    let ci = colors[0].1;
                    [ci.x, ci.y, ci.z].map(|c| (((c.clamp(0.0, 1.0) + 1.0) / 2.0) * 255.0).round() as u8)
                });
                Some(RimUnit::new(unit + 1, st, rgb, || gpu.rim_cube(width)))
            }
            _ => None,
        };
        if two_side {
            if colors_kind == CpuColors::PerMaterial {
                call!(glColor4f(1.0, 1.0, 1.0, colors[0].2));
            }
            self.record.clear();
        } else {
            // The current colours carry on to the vertices; `vertex` sets them again only when
            // the material changes. Under a kept set-up they are set inside the primitive:
            // outside one, a colour call makes the driver draw what it has buffered (the
            // primitives before). Without one, before glBegin: inside, the driver stores them
            // with every vertex of the primitive (a long one pays for that). Never skipped:
            // the program's own glColor between primitives reaches the driver.
            let emit = || match colors_kind {
                CpuColors::PerMaterial => call!(glColor4f(1.0, 1.0, 1.0, colors[0].2)),
                CpuColors::Weights => emit_weight_colors(colors[0]),
            };
            if !reusing {
                emit();
            }
            call!(glBegin(mode));
            if reusing {
                emit();
            }
        }
        Some(Box::new(Prim {
            mode,
            unit,
            colors_kind,
            setup,
            sums,
            two_side,
            tex,
            color_epoch: st.color_epoch,
            colors,
            mtc,
            tone,
            drawn: false,
            spec,
            scopes: Scopes {
                made,
                bound,
                _ramp_unit: ramp_unit,
                _spec_unit: spec_unit,
                _rim_unit: rim_unit,
                _lighting: scope_lighting,
                _color_material: scope_color_material,
            },
        }))
    }

    /// A vertex: true when consumed (recorded for two-sided drawing), false when the caller
    /// forwards the program's glVertex (its ramp coordinate has been given).
    #[inline]
    pub fn vertex(&mut self, p: &mut Prim, ramp: &Ramp, st: &GlState, v: [f32; 4]) -> bool {
        if p.spec.is_some() {
            return self.vertex_spec(p, ramp, st, v);
        }
        self.vertex_with::<false>(p, ramp, st, v)
    }

    /// [`CpuPath::vertex`] with specular highlights. Out of line, so the path without them
    /// keeps its instructions.
    #[inline(never)]
    fn vertex_spec(&mut self, p: &mut Prim, ramp: &Ramp, st: &GlState, v: [f32; 4]) -> bool {
        self.vertex_with::<true>(p, ramp, st, v)
    }

    /// [`CpuPath::vertex`], with the specular ramp's coordinate where `SPEC`.
    #[inline(always)]
    fn vertex_with<const SPEC: bool>(&mut self, p: &mut Prim, ramp: &Ramp, st: &GlState, v: [f32; 4]) -> bool {
        let (tf, tb) = p.setup.1.terms(st.normal, v);
        let weights = p.colors_kind == CpuColors::Weights;
        if weights && p.color_epoch != st.color_epoch {
            // A glMaterial, or a glColor under glColorMaterial, since the last vertex.
            p.color_epoch = st.color_epoch;
            p.colors = [
                celgl::tone::toned(&p.tone, p.sums.colors(&st.lighting.materials[0])),
                celgl::tone::toned(&p.tone, p.sums.colors(&st.lighting.materials[1])),
            ];
            if !p.two_side {
                emit_weight_colors(p.colors[0]);
            }
        }
        let h = match (SPEC, &p.spec) {
            (true, Some(sp)) => specular_coords(&mut p.setup.1, sp, st, v, p.two_side),
            _ => [0.0; 2],
        };
        if p.two_side {
            self.record.push(Recorded { v, s: [ramp.coord(tf), ramp.coord(tb)], h, colors: p.colors });
            if self.record.len() >= CHUNK {
                if let Some(carry) = cut(p.mode, self.record.len()) {
                    self.draw_two_sided(st, p);
                    let n = self.record.len();
                    if carry == usize::MAX {
                        self.record.swap(1, n - 1);
                        self.record.truncate(2);
                    } else {
                        self.record.drain(..n - carry);
                    }
                }
            }
            return true;
        }
        // SAFETY: the real glMultiTexCoord1f, resolved non-null at glBegin, inside the
        // primitive the program began; the unit exists (below GL_MAX_TEXTURE_UNITS).
        unsafe { (p.mtc)(e::TEXTURE0 + p.unit, ramp.coord(tf)) };
        if let (true, Some(sp)) = (SPEC, &p.spec) {
            // SAFETY: as above; the plan gave the specular unit as the last one.
            unsafe { (p.mtc)(e::TEXTURE0 + sp.unit, h[0]) };
        }
        false
    }

    /// glEnd: ends (or, two-sided, draws) the primitive and puts the state back, or with
    /// `keep`, all of it but the current colour: the set-up is kept for the next primitive
    /// ([`KeptScopes`]).
    pub fn end(&mut self, st: &GlState, mut p: Box<Prim>, keep: bool) {
        if p.two_side {
            self.draw_two_sided(st, &mut p);
        } else {
            call!(glEnd());
        }
        let Prim { setup, scopes, .. } = *p;
        self.spare = Some(setup);
        if keep {
            // The program's current colour too is put back when the set-up is (a colour call
            // outside a primitive makes the driver draw what it has buffered).
            self.kept = Some(KeptScopes::new(scopes));
        } else {
            drop(scopes);
            restore_color(st);
        }
    }

    /// Puts back a set-up kept from the last primitive, if any, and the program's current
    /// colour: before anything that could observe or change the state it holds
    /// (fixed-function lighting off, the ramp's unit, the colour).
    #[inline]
    pub fn release(&mut self, st: &GlState) {
        if let Some(k) = self.kept.take() {
            drop(k);
            restore_color(st);
        }
    }

    /// After an internal failure: a kept set-up is put back, the current colour not.
    pub fn drop_kept(&mut self) {
        self.kept = None;
    }

    /// The context is going away: a kept set-up is forgotten, nothing put back.
    pub fn forget(&mut self) {
        if let Some(k) = self.kept.take() {
            std::mem::forget(k.take());
        }
    }

    /// A glMaterial(GL_SHININESS) inside the primitive (the model has it): the specular
    /// ramp's coordinates of the vertices after it take the new shininess, as GL lights each
    /// vertex with the material current at it. (A specular colour change cannot follow: the
    /// colour is the texture bound at glBegin.)
    pub fn shininess(&mut self, st: &GlState, p: &mut Prim) {
        if let Some(sp) = p.spec.as_mut() {
            let m = &st.lighting.materials;
            sp.shininess = [m[0].shininess, m[1].shininess];
        }
    }

    /// A command that needs the driver inside the program's primitive (`Draw::hand_over`): a
    /// two-sided primitive, recorded so far, is begun and given its front face's vertices, and
    /// goes on one-sided; a one-sided one is inside already.
    pub fn hand_over(&mut self, st: &GlState, p: &mut Prim) {
        if !p.two_side {
            return;
        }
        p.two_side = false;
        let weights = p.colors_kind == CpuColors::Weights;
        if p.drawn && !weights {
            // Earlier chunks were drawn: the back face's ramp may be bound.
            p.scopes._ramp_unit.bind(p.tex[0], st);
            let a = p.sums.colors(&st.lighting.materials[0]).2;
            call!(glColor4f(1.0, 1.0, 1.0, a));
        }
        call!(glBegin(p.mode));
        for r in self.record.drain(..) {
            if weights {
                emit_weight_colors(r.colors[0]);
            }
            // SAFETY: as in `vertex`.
            unsafe { (p.mtc)(e::TEXTURE0 + p.unit, r.s[0]) };
            if let Some(sp) = &p.spec {
                // SAFETY: as in `vertex`.
                unsafe { (p.mtc)(e::TEXTURE0 + sp.unit, r.h[0]) };
            }
            call!(glVertex4f(r.v[0], r.v[1], r.v[2], r.v[3]));
        }
    }

    fn draw_two_sided(&mut self, st: &GlState, p: &mut Prim) {
        let culling = Culling::new(st);
        for (face, (gl_face, cull)) in [(e::FRONT, e::BACK), (e::BACK, e::FRONT)].into_iter().enumerate() {
            if program_culls(st, gl_face) {
                continue;
            }
            culling.cull(cull);
            let weights = p.colors_kind == CpuColors::Weights;
            if !weights && (face == 1 || p.drawn) {
                p.scopes._ramp_unit.bind(p.tex[face], st);
                let a = p.sums.colors(&st.lighting.materials[face]).2;
                call!(glColor4f(1.0, 1.0, 1.0, a));
            }
            if let (Some(sp), Some(unit)) = (&p.spec, &p.scopes._spec_unit) {
                if face == 1 || p.drawn {
                    unit.bind(sp.tex[face], st);
                }
            }
            call!(glBegin(p.mode));
            for r in &self.record {
                if weights {
                    emit_weight_colors(r.colors[face]);
                }
                // SAFETY: as in `vertex`.
                unsafe { (p.mtc)(e::TEXTURE0 + p.unit, r.s[face]) };
                if let Some(sp) = &p.spec {
                    // SAFETY: as in `vertex`.
                    unsafe { (p.mtc)(e::TEXTURE0 + sp.unit, r.h[face]) };
                }
                call!(glVertex4f(r.v[0], r.v[1], r.v[2], r.v[3]));
            }
            call!(glEnd());
        }
        p.drawn = true;
    }
}

impl Prim {
    /// After an internal failure inside the primitive: the driver is left inside the
    /// primitive the program began (its remaining vertices and its glEnd pass through), and
    /// what to put back after that glEnd is returned.
    pub fn abandon(self: Box<Self>, st: &GlState) -> (Scopes, Vec4) {
        if self.two_side {
            call!(glBegin(self.mode)); // the recorded part is lost; the rest draws stock
        }
        (self.scopes, st.color)
    }
}

/// The specular ramp's coordinates (front, back) of a vertex: GL's term of the one light for
/// each face's normal and shininess (`celgl::toon::Lights::specular`). Out of line: only
/// primitives with highlights call it.
#[inline(never)]
fn specular_coords(eval: &mut VertexTerms, sp: &Spec, st: &GlState, v: [f32; 4], two_side: bool) -> [f32; 2] {
    let (n, eye_pos) = eval.eye_always(st.normal, v);
    let mut h = [0.0; 2];
    for (face, c) in h.iter_mut().enumerate().take(if two_side { 2 } else { 1 }) {
        let nf = if face == 1 { n.map(|x| -x) } else { n };
        let mut s = [-1.0f32];
        eval.lights.specular(nf, eye_pos, sp.local_viewer, sp.shininess[face], &mut s);
        *c = sp.coord(s[0]);
    }
    h
}

/// The program's current colour, given back to the driver.
fn restore_color(st: &GlState) {
    call!(glColor4f(st.color.x, st.color.y, st.color.z, st.color.w));
}

#[inline]
fn emit_weight_colors((cs, ci, a): (Vec3, Vec3, f32)) {
    let d = ci - cs;
    call!(glColor4f(d.x, d.y, d.z, a));
    call!(glSecondaryColor3f(cs.x, cs.y, cs.z));
}
