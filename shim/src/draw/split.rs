//! The split executor (`Path::Split`): a lit immediate-mode primitive is recorded, cut along
//! the band boundaries on the CPU (`celgl::split`, after Claes et al.), and its pieces drawn
//! in flat band colours from client arrays with lighting off. One-sided triangles of
//! consecutive primitives are collected in a batch and drawn together by the next call that
//! could observe or change how they are drawn (see `crate::batch`); this module owns the batch
//! and the count of contexts that hold one.
//!
//! `Path::Smooth` is the same executor with each triangle refined first (`celgl::smooth`):
//! the program's vertices are kept with their normals, every triangle they complete is
//! refined where its normals diverge, and the sub-triangles, each sub-vertex with t from the
//! smooth surface's normal, go on to the splitter as a GL_TRIANGLES primitive would. One light
//! without attenuation only (the per-light vertices are split unrefined).
//!
//! Needs from the plan: nothing but the decision; the ramp comes at construction.

use super::ink::Ink;
use super::scope::{program_culls, ClientArrays, ColorMaterialOff, Culling, FlatShading, LightingOff};
use super::VertexTerms;
use crate::real::call;
use celgl::gl as e;
use celgl::ramp::Ramp;
use celgl::smooth::{Corner, Refiner};
use celgl::split::{Output, PrimStream, Splitter, Vtx, VtxMulti, VtxSpec};
use celgl::state::{GlState, Light, LightModel, Material};
use celgl::tone::ToneMap;
use celgl::toon::{LightColors, LightSums, LightTerm};
use glam::{Mat4, Vec3};
use std::sync::atomic::{AtomicUsize, Ordering};

/// How many contexts hold a batch not yet drawn. Global so that the check every GL export
/// makes is one relaxed load and touches no thread-local while nothing is pending anywhere.
static PENDING: AtomicUsize = AtomicUsize::new(0);

/// Whether any context may hold a pending batch (then the caller asks its own).
#[inline]
pub fn any_pending() -> bool {
    PENDING.load(Ordering::Relaxed) != 0
}

/// A batch is drawn once it holds this many words (about 1.6 MB), bounding its memory.
const MAX_BATCH_WORDS: usize = 400_000;

/// Client arrays the program may have enabled that would change celgl's draw: fog coordinate
/// and secondary colour (see `scope::ClientArrays` for why the others cannot).
const OTHER_ARRAYS: [u32; 2] = [e::FOG_COORD_ARRAY, e::SECONDARY_COLOR_ARRAY];

/// A primitive being recorded.
pub struct Prim {
    mode: u32,
    eval: VertexTerms,
    sums: LightSums,
    /// What the pieces are drawn as (None: an invalid mode, nothing is drawn).
    out_kind: Option<Output>,
    /// Faces recorded: 2 for two-sided triangles (each face drawn with its own colours and
    /// culling), else 1.
    faces: usize,
    color_epoch: u64,
    colors: [(Vec3, Vec3, f32); 2],
    /// The materials `colors` were made from: the next primitive with the same set-up, tone
    /// and materials keeps them (compared with `==`: a NaN never matches).
    colors_of: [Material; 2],
    /// Constant colours per piece: flat shading is exact and cheaper to fill.
    flat_ok: bool,
    /// Each light its own band (several lights), or one light whose factor varies: the
    /// per-light terms and colours, computed per vertex.
    per_light: Option<Box<PerLight>>,
    /// The primitive's own triangles join the batch's ink (the plan has an ink pass).
    ink: bool,
    /// Two-sided with an ink pass: its own triangles join the batch's open surface, outlined
    /// along its border and folds (`celgl::ink::open_outline`) when the batch is drawn.
    open: bool,
    /// The ramp's tone map, applied to the band colours as they are computed.
    tone: ToneMap,
    /// `Path::Smooth`: how triangles are refined before they are split (None: as they come).
    smooth: Option<Refiner>,
}

/// A vertex kept for refinement: the split input vertex ([`Vtx`], with its face's t), then
/// the program's normal.
type Raw = [f32; RAW];
const RAW: usize = celgl::split::IN + 4;
const NORMAL: usize = celgl::split::IN;

/// The per-light evaluation of a primitive (`celgl::toon::LightColors`).
struct PerLight {
    colors: LightColors,
    terms: [LightTerm; e::MAX_LIGHTS],
    /// Several lights (else one, with a varying factor: the seed's two colours scaled by f).
    several: bool,
    /// Specular highlights are drawn (`specular=on`, and a light and the material have a
    /// specular colour): vertices carry each light's specular term.
    spec: Option<SpecEval>,
}

/// What a primitive with specular highlights needs per vertex: GL's specular term of each
/// light (`celgl::toon::Lights::specular`) for the front and back material's shininess.
struct SpecEval {
    local_viewer: bool,
    shininess: [f32; 2],
}

impl Prim {
    /// The program's primitive mode.
    pub fn mode(&self) -> u32 {
        self.mode
    }
}

/// Split triangles waiting to be drawn.
struct Batch {
    words: Vec<u32>,
    /// The positions (4 floats) of the batched primitives' own triangles, for their ink pass
    /// (drawn with the ink the batch holds, after the bands).
    ink: Vec<f32>,
    /// The positions of the two-sided primitives' own triangles since the last full flush
    /// (consecutive primitives under one set of matrices: one open surface), outlined at the
    /// next flush that is not only of the bands (`Core::flush_bands` keeps them).
    open: Vec<f32>,
    flat: bool,
    textured: bool,
    pending: bool,
}

impl Batch {
    /// Where a smooth primitive's own triangles of `face` go for their ink: the one-sided
    /// ink, the open surface (two-sided: the front face's), or nowhere.
    fn ink_of(&mut self, (ink, open): (bool, bool), face: usize) -> Option<&mut Vec<f32>> {
        match (face, ink, open) {
            (0, true, _) => Some(&mut self.ink),
            (0, _, true) => Some(&mut self.open),
            _ => None,
        }
    }

    fn set_pending(&mut self, now: bool) {
        match (self.pending, now) {
            (false, true) => {
                PENDING.fetch_add(1, Ordering::AcqRel);
            }
            (true, false) => {
                PENDING.fetch_sub(1, Ordering::AcqRel);
            }
            _ => {}
        }
        self.pending = now;
    }
}

/// The split path of one context.
pub struct SplitPath {
    core: Core,
    /// The primitive in progress, front and back, decomposed as it arrives: every
    /// `PrimStream::CHUNK` vertices its completed triangles (segments, points) are split and
    /// join the batch or are drawn, so a primitive of any length holds a few hundred KB.
    inputs: [PrimStream<Vtx>; 2],
    /// As `inputs`, for primitives under several lights (each its own band): wider vertices.
    inputs_multi: [PrimStream<VtxMulti>; 2],
    /// The last primitive's record, given back at glEnd, and what its light set-up was
    /// computed from: the next primitive under the same lights and modelview reuses the set-up
    /// (a material or colour change between primitives, as CAD programs and the benchmark's
    /// material scene make, leaves it as it is) and the allocation.
    spare: Option<Box<Prim>>,
    spare_key: Option<SetupKey>,
    /// As `inputs`, for primitives with specular highlights (any number of lights).
    inputs_spec: [PrimStream<VtxSpec>; 2],
    /// `Path::Smooth`: the program's primitive, front and back, as it arrives; the triangles
    /// it completes are refined into `inputs` (then a GL_TRIANGLES stream).
    raw: [PrimStream<Raw>; 2],
    /// Where the ramp's bands start (refinement is needed only near them).
    cuts: Vec<f32>,
}

/// What a primitive's light set-up is computed from: its `VertexTerms` (the modelview, GL_NORMALIZE
/// and GL_RESCALE_NORMAL, the lights), `LightSums` and `LightColors` (the lights and the light
/// model). Compared field by field with `==`, so a NaN anywhere never matches and the set-up is
/// computed again, as before.
pub(super) struct SetupKey {
    mv: Mat4,
    normalize: bool,
    rescale: bool,
    lights: [Light; e::MAX_LIGHTS],
    model: LightModel,
}

impl SetupKey {
    #[inline]
    pub(super) fn of(st: &GlState) -> SetupKey {
        SetupKey {
            mv: st.modelview.top(),
            normalize: st.transform.normalize,
            rescale: st.transform.rescale_normal,
            lights: st.lighting.lights,
            model: st.lighting.model,
        }
    }

    /// Whether `st` would give the same set-up (compared in place: no copy per primitive).
    #[inline]
    pub(super) fn matches(&self, st: &GlState) -> bool {
        self.normalize == st.transform.normalize
            && self.rescale == st.transform.rescale_normal
            && self.mv == st.modelview.top()
            && self.model == st.lighting.model
            && self.lights.iter().zip(&st.lighting.lights).all(|(a, b)| {
                // A disabled light counts for nothing in the set-up: only that it is off.
                a.enabled == b.enabled && (!a.enabled || a == b)
            })
    }
}

/// The split path's splitter, output buffer and batch (apart from the input streams, so that
/// draining a stream borrows both).
struct Core {
    splitter: Splitter,
    out: Vec<u32>,
    batch: Batch,
    /// The ink of the batch's outlined primitives (the same for every primitive: the
    /// settings' width and colour).
    ink: Option<Ink>,
    /// The ink of the batch's open surface (`Batch::open`): its lines.
    open: Option<Ink>,
}

impl SplitPath {
    /// For the ramp's bands.
    pub fn new(ramp: &Ramp) -> SplitPath {
        SplitPath {
            core: Core {
                splitter: Splitter::new(ramp),
                out: Vec::new(),
                batch: Batch {
                    words: Vec::new(),
                    ink: Vec::new(),
                    open: Vec::new(),
                    flat: true,
                    textured: false,
                    pending: false,
                },
                ink: None,
                open: None,
            },
            inputs: [PrimStream::new(), PrimStream::new()],
            inputs_multi: [PrimStream::new(), PrimStream::new()],
            spare: None,
            spare_key: None,
            raw: [PrimStream::new(), PrimStream::new()],
            cuts: ramp.bands()[1..].iter().map(|b| b.start).collect(),
            inputs_spec: [PrimStream::new(), PrimStream::new()],
        }
    }

    /// Starts recording a primitive (the plan made sure `mode` is valid): nothing reaches the
    /// driver until glEnd or until a chunk of its vertices is complete. With `ink`, the
    /// primitive's triangles are outlined when the batch is drawn. `smooth`: `Path::Smooth`'s
    /// angle limit (`smooth-angle`).
    pub fn begin(&mut self, st: &GlState, mode: u32, ink: Option<Ink>, smooth: Option<f32>) -> Box<Prim> {
        let open = ink.is_some_and(|i| i.open.is_some());
        match ink {
            Some(i) if open => self.core.take_open(st, i),
            Some(i) => self.core.ink = Some(i),
            None => {}
        }
        let lighting = &st.lighting;
        self.inputs[0].begin(mode);
        self.inputs[1].begin(mode);
        let out_kind = celgl::split::output_for(mode);
        let two_side = lighting.model.two_side;
        let textured = st.units[0].any();
        if self.core.batch.pending && self.core.batch.textured != textured {
            self.flush(st);
        }
        self.core.splitter.textured = textured;
        let tone = self.core.splitter.tone();
        let colors = |sums: &LightSums| {
            [
                celgl::tone::toned(&tone, sums.colors(&lighting.materials[0])),
                celgl::tone::toned(&tone, sums.colors(&lighting.materials[1])),
            ]
        };
        let ink = ink.is_some() && !open;
        let faces = if two_side && out_kind == Some(Output::Triangles) { 2 } else { 1 };
        // Specular highlights depend on the material too: their set-up is made each time.
        let same = !self.core.splitter.draws_specular() && self.spare_key.as_ref().is_some_and(|k| k.matches(st));
        let mut p = match self.spare.take() {
            Some(mut p) if same => {
                // The same set-up: the light terms, sums and per-light colours stand (the
                // eye-space normal of the last normal too: it depends on the modelview only).
                if let Some(pl) = p.per_light.as_ref().filter(|pl| pl.several) {
                    self.inputs_multi[0].begin(mode);
                    self.inputs_multi[1].begin(mode);
                    let d: Vec<Vec3> = (0..pl.colors.count()).map(|i| pl.colors.diffuse(i)).collect();
                    self.core.splitter.set_lights(&d);
                } else {
                    self.core.splitter.set_lights(&[]);
                }
                p.mode = mode;
                p.out_kind = out_kind;
                p.faces = faces;
                p.color_epoch = st.color_epoch;
                if p.tone != tone || p.colors_of != lighting.materials {
                    p.colors = colors(&p.sums);
                    p.colors_of = lighting.materials;
                }
                p.tone = tone;
                p.ink = ink;
                p.open = open;
                p
            }
            _ => {
                let sums = LightSums::new(lighting);
                let eval = VertexTerms::new(st);
                let count = eval.lights.count();
                let spec = (self.core.splitter.draws_specular() && celgl::toon::has_specular(lighting)).then(|| {
                    let m = &lighting.materials;
                    let products = |face: usize| celgl::toon::specular_products(lighting, &m[face]);
                    self.core.splitter.set_specular(&products(0), &products(1));
                    self.inputs_spec[0].begin(mode);
                    self.inputs_spec[1].begin(mode);
                    SpecEval { local_viewer: lighting.model.local_viewer, shininess: [m[0].shininess, m[1].shininess] }
                });
                let per_light = (count >= 2 || !eval.lights.factors_one() || spec.is_some()).then(|| {
                    let colors = LightColors::new(lighting);
                    Box::new(PerLight {
                        terms: [LightTerm::default(); e::MAX_LIGHTS],
                        several: count >= 2,
                        colors,
                        spec,
                    })
                });
                match &per_light {
                    Some(p) if p.several => {
                        self.inputs_multi[0].begin(mode);
                        self.inputs_multi[1].begin(mode);
                        let d: Vec<Vec3> = (0..p.colors.count()).map(|i| p.colors.diffuse(i)).collect();
                        self.core.splitter.set_lights(&d);
                    }
                    _ => self.core.splitter.set_lights(&[]),
                }
                self.spare_key = Some(SetupKey::of(st));
                Box::new(Prim {
                    mode,
                    eval,
                    sums,
                    out_kind,
                    faces,
                    color_epoch: st.color_epoch,
                    colors: colors(&sums),
                    colors_of: lighting.materials,
                    tone,
                    flat_ok: false,
                    per_light,
                    ink,
                    open,
                    smooth: None,
                })
            }
        };
        p.flat_ok = !lighting.color_material && st.shade_model == e::SMOOTH && !p.eval.lights.factors_vary();
        p.smooth = smooth.filter(|_| p.per_light.is_none() && out_kind == Some(Output::Triangles)).map(|angle| {
            for f in 0..2 {
                self.raw[f].begin(mode);
                self.inputs[f].begin(e::TRIANGLES);
            }
            Refiner::new(angle, st.modelview.top(), st.projection.top())
        });
        p
    }

    /// The record of a primitive that ended, for the next one (`spare`).
    pub fn give_back(&mut self, p: Box<Prim>) {
        self.spare = Some(p);
    }

    /// Records a vertex with the current attributes.
    pub fn vertex(&mut self, p: &mut Prim, st: &GlState, v: [f32; 4]) {
        if p.smooth.is_some() {
            self.vertex_smooth(p, st, v);
            return;
        }
        // A material (or alpha) changed inside the primitive: the pieces' colours vary across
        // it, so they are no longer one colour each (flat shading would give each piece its
        // last vertex's colour: a fading alpha drawn in steps).
        if p.per_light.is_some() {
            if p.color_epoch != st.color_epoch {
                p.color_epoch = st.color_epoch;
                p.flat_ok = false;
            }
            self.vertex_per_light(p, st, v);
            return;
        }
        let (tf, tb) = p.eval.terms(st.normal, v);
        if p.color_epoch != st.color_epoch {
            p.color_epoch = st.color_epoch;
            p.flat_ok = false;
            p.colors = [
                celgl::tone::toned(&p.tone, p.sums.colors(&st.lighting.materials[0])),
                celgl::tone::toned(&p.tone, p.sums.colors(&st.lighting.materials[1])),
            ];
            p.colors_of = st.lighting.materials;
        }
        let tex = st.texcoord.to_array();
        for face in 0..p.faces {
            let (cs, ci, a) = p.colors[face];
            let t = if face == 0 { tf } else { tb };
            self.inputs[face].push([
                v[0], v[1], v[2], v[3], tex[0], tex[1], tex[2], tex[3], cs.x, cs.y, cs.z, ci.x, ci.y, ci.z, a, t,
            ]);
        }
        if self.inputs[0].full() {
            self.drain(st, p, false);
        }
    }

    /// [`SplitPath::vertex`] on `Path::Smooth`: the vertex is kept with its normal, and the
    /// triangles it completes are refined into the split input (each sub-vertex's t from the
    /// smooth surface's normal at the point its pixel shows).
    #[inline(never)]
    fn vertex_smooth(&mut self, p: &mut Prim, st: &GlState, v: [f32; 4]) {
        let Some(refiner) = p.smooth else { return };
        if p.color_epoch != st.color_epoch {
            p.color_epoch = st.color_epoch;
            p.flat_ok = false;
            p.colors = [
                celgl::tone::toned(&p.tone, p.sums.colors(&st.lighting.materials[0])),
                celgl::tone::toned(&p.tone, p.sums.colors(&st.lighting.materials[1])),
            ];
            p.colors_of = st.lighting.materials;
        }
        let (n, tex) = (st.normal.to_array(), st.texcoord.to_array());
        let (tf, tb) = p.eval.terms_out_of_line(st.normal, v);
        for face in 0..p.faces {
            let (cs, ci, a) = p.colors[face];
            let t = if face == 0 { tf } else { tb };
            self.raw[face].push([
                v[0], v[1], v[2], v[3], tex[0], tex[1], tex[2], tex[3], cs.x, cs.y, cs.z, ci.x, ci.y, ci.z, a, t, n[0],
                n[1], n[2], 0.0,
            ]);
            let (raw, input, eval) = (&mut self.raw[face], &mut self.inputs[face], &mut p.eval);
            let mut ink = self.core.batch.ink_of((p.ink, p.open), face);
            let cuts = &self.cuts;
            raw.drain(|tri| refine(&refiner, cuts, tri, face, eval, input, ink.as_deref_mut()));
        }
        if self.inputs[0].full() {
            self.drain(st, p, false);
        }
    }

    /// [`SplitPath::vertex`] where each light gets its own band or a factor varies: t and f
    /// of every light at this vertex. One light: the seed's two colours scaled by its factor
    /// here; several: the base colour, the diffuse material, and each light's t and f (the back
    /// face takes -t and its own material).
    #[inline(never)] // kept out of `vertex`, so the one-light path inlines as before
    fn vertex_per_light(&mut self, p: &mut Prim, st: &GlState, v: [f32; 4]) {
        if p.per_light.as_ref().is_some_and(|pl| pl.spec.is_some()) {
            self.vertex_spec(p, st, v);
            return;
        }
        let Some(pl) = p.per_light.as_mut() else { return };
        let n = pl.colors.count();
        p.eval.per_light(st.normal, v, &mut pl.terms[..n]);
        let terms = &pl.terms[..n];
        let tex = st.texcoord.to_array();
        use celgl::split::{f_slot, t_slot, ALPHA, BASE, CI, CS, DM, IN_MULTI, T};
        for face in 0..p.faces {
            let m = &st.lighting.materials[face];
            let flip = |t: f32| if face == 1 && t > celgl::toon::NO_LIGHT { -t } else { t };
            if pl.several {
                let mut x = [0.0; IN_MULTI];
                x[..4].copy_from_slice(&v);
                x[4..8].copy_from_slice(&tex);
                let base = pl.colors.base(m, terms);
                let dm = m.diffuse.truncate();
                let dm = if dm.is_finite() { dm } else { Vec3::ZERO };
                x[BASE..BASE + 3].copy_from_slice(&base.to_array());
                x[DM..DM + 3].copy_from_slice(&dm.to_array());
                x[ALPHA] = pl.colors.color(m, &[], |_| 0.0).1;
                for (k, t) in terms.iter().enumerate() {
                    x[t_slot(k)] = flip(t.t);
                    x[f_slot(k)] = t.f;
                }
                self.inputs_multi[face].push(x);
            } else {
                let mut x = [0.0; celgl::split::IN];
                x[..4].copy_from_slice(&v);
                x[4..8].copy_from_slice(&tex);
                let (cs, ci, a) = celgl::tone::toned(&p.tone, pl.colors.tones(m, terms[0].f));
                x[CS..CS + 3].copy_from_slice(&cs.to_array());
                x[CI..CI + 3].copy_from_slice(&ci.to_array());
                x[ALPHA] = a;
                x[T] = flip(terms[0].t);
                self.inputs[face].push(x);
            }
        }
        if self.inputs[0].full() || self.inputs_multi[0].full() {
            self.drain(st, p, false);
        }
    }

    /// [`SplitPath::vertex`] with specular highlights: as [`SplitPath::vertex_per_light`]
    /// (several lights' terms and colours, or the seed's two colours scaled by the one light's
    /// factor), plus each light's specular term for the face and the face itself.
    #[inline(never)]
    fn vertex_spec(&mut self, p: &mut Prim, st: &GlState, v: [f32; 4]) {
        let Some(pl) = p.per_light.as_mut() else { return };
        let Some(sp) = pl.spec.as_ref() else { return };
        let n = pl.colors.count();
        let (normal, eye_pos) = p.eval.eye_always(st.normal, v);
        p.eval.lights.per_light(normal, eye_pos, &mut pl.terms[..n]);
        let terms = &pl.terms[..n];
        let mut s = [[-1.0f32; e::MAX_LIGHTS]; 2];
        for (face, sf) in s.iter_mut().enumerate().take(p.faces) {
            let nf = if face == 1 { normal.map(|x| -x) } else { normal };
            p.eval.lights.specular(nf, eye_pos, sp.local_viewer, sp.shininess[face], &mut sf[..n]);
        }
        let tex = st.texcoord.to_array();
        use celgl::split::{f_slot, s_slot, t_slot, ALPHA, BASE, CI, CS, DM, FACE, IN_SPEC, T};
        for (face, sf) in s.iter().enumerate().take(p.faces) {
            let m = &st.lighting.materials[face];
            let flip = |t: f32| if face == 1 && t > celgl::toon::NO_LIGHT { -t } else { t };
            let mut x = [0.0; IN_SPEC];
            x[..4].copy_from_slice(&v);
            x[4..8].copy_from_slice(&tex);
            if pl.several {
                let base = pl.colors.base(m, terms);
                let dm = m.diffuse.truncate();
                let dm = if dm.is_finite() { dm } else { Vec3::ZERO };
                x[BASE..BASE + 3].copy_from_slice(&base.to_array());
                x[DM..DM + 3].copy_from_slice(&dm.to_array());
                x[ALPHA] = pl.colors.color(m, &[], |_| 0.0).1;
                for (k, t) in terms.iter().enumerate() {
                    x[t_slot(k)] = flip(t.t);
                }
            } else {
                let f = terms.first().map_or(1.0, |t| t.f);
                let (cs, ci, a) = celgl::tone::toned(&p.tone, pl.colors.tones(m, f));
                x[CS..CS + 3].copy_from_slice(&cs.to_array());
                x[CI..CI + 3].copy_from_slice(&ci.to_array());
                x[ALPHA] = a;
                x[T] = terms.first().map_or(celgl::toon::NO_LIGHT, |t| flip(t.t));
            }
            for (k, t) in terms.iter().enumerate() {
                x[f_slot(k)] = t.f;
                x[s_slot(k)] = sf[k];
            }
            x[FACE] = face as f32;
            self.inputs_spec[face].push(x);
        }
        if self.inputs_spec[0].full() {
            self.drain(st, p, false);
        }
    }

    /// A glMaterial(GL_SPECULAR or GL_SHININESS) inside the primitive (the model has it): the
    /// triangles completed so far are split with the highlight they were begun with, then the
    /// products and shininess follow the model for the vertices and triangles after (GL lights
    /// each vertex with the material current at it: exact where the change falls between
    /// independent triangles or quads; a strip's triangle spanning it takes the new colour,
    /// its vertices' terms each their own shininess). A primitive begun without highlights
    /// (no specular colour at glBegin) gets none.
    pub fn material(&mut self, st: &GlState, p: &mut Prim) {
        if p.per_light.as_ref().is_none_or(|pl| pl.spec.is_none()) {
            return;
        }
        self.drain(st, p, false);
        let lighting = &st.lighting;
        let m = &lighting.materials;
        let products = |face: usize| celgl::toon::specular_products(lighting, &m[face]);
        self.core.splitter.set_specular(&products(0), &products(1));
        if let Some(spec) = p.per_light.as_mut().and_then(|pl| pl.spec.as_mut()) {
            spec.shininess = [m[0].shininess, m[1].shininess];
        }
    }

    /// glEnd: splits what is left of the primitive.
    pub fn end(&mut self, st: &GlState, p: &mut Prim) {
        if let Some(refiner) = p.smooth {
            for face in 0..p.faces {
                let (raw, input, eval) = (&mut self.raw[face], &mut self.inputs[face], &mut p.eval);
                let mut ink = self.core.batch.ink_of((p.ink, p.open), face);
                let cuts = &self.cuts;
                raw.finish(|tri| refine(&refiner, cuts, tri, face, eval, input, ink.as_deref_mut()));
            }
        }
        self.drain(st, p, true);
    }

    /// Splits the primitives completed so far (at glEnd, `finish`: all of them): one-sided
    /// triangles join the batch; anything else is drawn now with lighting off, everything it
    /// changes put back. The pieces and their order are those of splitting the whole
    /// primitive at once; only a primitive longer than a chunk is drawn in several calls.
    fn drain(&mut self, st: &GlState, p: &Prim, finish: bool) {
        if p.per_light.as_ref().is_some_and(|pl| pl.spec.is_some()) {
            self.core.drain_streams(&mut self.inputs_spec, st, p, finish, Splitter::push_spec);
        } else if p.per_light.as_ref().is_some_and(|pl| pl.several) {
            self.core.drain_streams(&mut self.inputs_multi, st, p, finish, Splitter::push_multi);
        } else {
            self.core.drain_streams(&mut self.inputs, st, p, finish, Splitter::push);
        }
    }

    /// Draws the batch, if any, with lighting off, and puts back what it changed. Called
    /// before anything that could observe or change how the batch is drawn.
    pub fn flush(&mut self, st: &GlState) {
        self.core.flush(st)
    }

    /// Draws the batch's bands (before another path draws a primitive), keeping the open
    /// surface of two-sided primitives pending: the next primitive may continue it.
    pub fn flush_bands(&mut self, st: &GlState) {
        self.core.flush_bands(st)
    }

    /// Whether an open surface's outline is pending (drawn with a program of celgl's own at
    /// the next flush).
    pub fn open_pending(&self) -> bool {
        !self.core.batch.open.is_empty()
    }

    /// A two-sided primitive another path drew (the CPU ramp, the program): its triangles join
    /// the open surface, outlined with `ink` at the next flush.
    pub fn keep_open(&mut self, st: &GlState, ink: Ink, mode: u32, verts: &[[f32; 4]]) {
        self.core.take_open(st, ink);
        let open = &mut self.core.batch.open;
        if celgl::split::output_for(mode) == Some(celgl::split::Output::Triangles) {
            // The triangles' vertices as given (x, y, z, w): `Ink::open_triangles` divides.
            celgl::split::for_each_primitive(mode, verts.len(), |idx| {
                if let [a, b, c] = *idx {
                    [a, b, c].iter().for_each(|&i| open.extend_from_slice(&verts[i]));
                }
            });
        }
        self.core.open_pending(st);
    }

    /// Drops a pending batch without drawing it (its context is going away or failed).
    pub fn drop_batch(&mut self) {
        self.core.batch.words.clear();
        self.core.batch.ink.clear();
        self.core.batch.open.clear();
        self.core.batch.set_pending(false);
    }
}

impl Core {
    /// [`SplitPath::drain`] of the streams of one vertex width.
    fn drain_streams<V: Clone + AsRef<[f32]>>(
        &mut self,
        inputs: &mut [PrimStream<V>; 2],
        st: &GlState,
        p: &Prim,
        finish: bool,
        push: impl Fn(&mut Splitter, &[&V], &mut Vec<u32>) + Copy,
    ) {
        let take = |stream: &mut PrimStream<V>, f: &mut dyn FnMut(&[&V])| {
            if finish {
                stream.finish(f)
            } else {
                stream.drain(f)
            }
        };
        let Some(out_kind) = p.out_kind else {
            take(&mut inputs[0], &mut |_| {});
            return;
        };
        let two_faces = p.faces == 2;
        let textured = self.splitter.textured;
        if !two_faces && out_kind == Output::Triangles {
            let (splitter, batch) = (&mut self.splitter, &mut self.batch);
            // A smooth primitive's ink comes from its own triangles, not the refined ones
            // (`SplitPath::vertex_smooth`).
            if p.ink && p.smooth.is_none() {
                take(&mut inputs[0], &mut |vs| {
                    push(splitter, vs, &mut batch.words);
                    vs.iter().for_each(|v| batch.ink.extend_from_slice(&v.as_ref()[..4]));
                });
            } else if p.open && p.smooth.is_none() {
                // One-sided under `outline-method=edges`: the surface's silhouette edges are
                // found from its triangles when the batch is drawn.
                take(&mut inputs[0], &mut |vs| {
                    push(splitter, vs, &mut batch.words);
                    vs.iter().for_each(|v| batch.open.extend_from_slice(&v.as_ref()[..4]));
                });
            } else {
                take(&mut inputs[0], &mut |vs| push(splitter, vs, &mut batch.words));
            }
            batch.flat &= p.flat_ok;
            batch.textured = textured;
            let now = !batch.words.is_empty() || !batch.ink.is_empty() || !batch.open.is_empty();
            batch.set_pending(now);
            if batch.words.len() > MAX_BATCH_WORDS || batch.open.len() / 4 >= super::ink::MAX_KEPT {
                self.flush(st);
            }
            return;
        }
        // The bands go first; an open surface's triangles stay for the primitives after.
        self.flush_bands(st);
        let open = p.open && p.smooth.is_none();
        let mut out = std::mem::take(&mut self.out);
        {
            let _lighting = LightingOff::new(st);
            // The pieces' colours must not reach the program's material.
            let _color_material = ColorMaterialOff::new(st);
            let _flat = FlatShading::new(p.flat_ok, st);
            let culling = two_faces.then(|| Culling::new(st));
            let faces: &[(usize, u32, u32)] =
                if two_faces { &[(0, e::FRONT, e::BACK), (1, e::BACK, e::FRONT)] } else { &[(0, 0, 0)] };
            for &(face, gl_face, cull) in faces {
                out.clear();
                if gl_face != 0 && program_culls(st, gl_face) {
                    take(&mut inputs[face], &mut |_| {});
                    continue;
                }
                let splitter = &mut self.splitter;
                if open && face == 0 {
                    let open = &mut self.batch.open;
                    take(&mut inputs[face], &mut |vs| {
                        push(splitter, vs, &mut out);
                        vs.iter().for_each(|v| open.extend_from_slice(&v.as_ref()[..4]));
                    });
                } else {
                    take(&mut inputs[face], &mut |vs| push(splitter, vs, &mut out));
                }
                if out.is_empty() {
                    continue;
                }
                if let Some(c) = culling.as_ref() {
                    c.cull(cull);
                }
                draw_arrays(out_kind.gl_mode(), &out, textured);
            }
        }
        restore_current(st);
        out.clear();
        self.out = out;
        self.open_pending(st);
    }

    /// The open surface's outline is `ink` from now on: a pending surface outlined another
    /// way (two-sided border and folds against one-sided silhouette edges, another width or
    /// colour: `glLightModel` keeps the batch) is outlined first, its own way.
    fn take_open(&mut self, st: &GlState, ink: Ink) {
        if !self.batch.open.is_empty() && self.open.is_some_and(|o| o.open != ink.open) {
            self.flush(st); // its bands first: the lines' inner half loses the depth test to them
        }
        self.open = Some(ink);
    }

    /// After the open surface grew: pending, or (too many vertices) outlined now.
    fn open_pending(&mut self, st: &GlState) {
        if self.batch.open.len() / 4 >= super::ink::MAX_KEPT {
            self.flush(st);
        } else if !self.batch.open.is_empty() {
            self.batch.set_pending(true);
        }
    }

    /// [`SplitPath::flush`].
    fn flush(&mut self, st: &GlState) {
        if !self.batch.pending {
            return;
        }
        self.flush_bands(st);
        if !self.batch.open.is_empty() {
            if let Some(ink) = self.open {
                ink.open_triangles(st, &self.batch.open);
            }
            self.batch.open.clear();
        }
        self.batch.set_pending(false);
    }

    /// The batch's bands and one-sided ink drawn, the open surface (`Batch::open`) kept
    /// pending.
    fn flush_bands(&mut self, st: &GlState) {
        if !self.batch.pending {
            return;
        }
        if !self.batch.words.is_empty() || !self.batch.ink.is_empty() {
            {
                // The batch was made with lighting on; the program may have switched it off
                // since only through a call that flushed first.
                let _lighting = LightingOff::new(st);
                // The batch's colours must not reach the program's material.
                let _color_material = ColorMaterialOff::new(st);
                let _flat = FlatShading::new(self.batch.flat, st);
                draw_arrays(e::TRIANGLES, &self.batch.words, self.batch.textured);
            }
            if let (Some(ink), false) = (self.ink, self.batch.ink.is_empty()) {
                ink.triangles(st, &self.batch.ink);
            }
            self.batch.ink.clear();
            restore_current(st);
        }
        self.batch.words.clear();
        self.batch.flat = true;
        self.batch.set_pending(!self.batch.open.is_empty());
    }
}

impl Drop for SplitPath {
    fn drop(&mut self) {
        self.core.batch.set_pending(false);
    }
}

/// Refines one triangle of a smooth primitive into split input vertices of `face` (0 front,
/// 1 back): the corners' attributes mixed, t from the sample's normal and point. `ink`: the
/// batch's ink, which takes the triangle as the program gave it.
fn refine(
    refiner: &Refiner,
    cuts: &[f32],
    tri: &[&Raw],
    face: usize,
    eval: &mut VertexTerms,
    input: &mut PrimStream<Vtx>,
    ink: Option<&mut Vec<f32>>,
) {
    let [a, b, c] = tri else { return };
    if let Some(ink) = ink {
        [a, b, c].iter().for_each(|v| ink.extend_from_slice(&v[..4]));
    }
    let corner = |r: &Raw| Corner {
        pos: [r[0], r[1], r[2], r[3]],
        normal: Vec3::new(r[NORMAL], r[NORMAL + 1], r[NORMAL + 2]),
        t: r[celgl::split::T],
    };
    let mut t_of = |n: Vec3, at: [f32; 4]| {
        let (tf, tb) = eval.terms_out_of_line(n, at);
        if face == 0 {
            tf
        } else {
            tb
        }
    };
    refiner.refine([corner(a), corner(b), corner(c)], cuts, &mut t_of, |s| {
        for x in s {
            let m = x.mix([*a, *b, *c]);
            let mut v: Vtx = [0.0; celgl::split::IN];
            v.copy_from_slice(&m[..celgl::split::IN]);
            v[celgl::split::T] = x.t;
            input.push(v);
        }
    });
}

/// The current colour, normal and texture coordinate the program set, given back to the driver
/// after celgl drew with arrays of its own (which leave them undefined) or consumed them.
pub fn restore_current(st: &GlState) {
    let (c, n, t) = (st.color, st.normal, st.texcoord);
    call!(glColor4f(c.x, c.y, c.z, c.w));
    call!(glNormal3f(n.x, n.y, n.z));
    call!(glTexCoord4f(t.x, t.y, t.z, t.w));
}

/// Draws output vertices of `celgl::split` (position, colour, texture coordinate) from client
/// arrays; the program's client array state is saved and put back.
fn draw_arrays(mode: u32, out: &[u32], textured: bool) {
    let words = celgl::split::out_words(textured);
    let stride = (words * 4) as i32;
    let base = out.as_ptr();
    let _arrays = ClientArrays::save();
    call!(glBindBuffer(e::ARRAY_BUFFER, 0));
    for a in OTHER_ARRAYS {
        call!(glDisableClientState(a));
    }
    call!(glEnableClientState(e::VERTEX_ARRAY));
    call!(glEnableClientState(e::COLOR_ARRAY));
    // The pointers stay inside `out` (offsets 4 and 5 words lie inside every vertex); the
    // driver reads the arrays during glDrawArrays only, while `out` is alive.
    call!(glVertexPointer(4, e::FLOAT, stride, base as *const _));
    call!(glColorPointer(4, e::UNSIGNED_BYTE, stride, base.wrapping_add(4) as *const _));
    if textured {
        call!(glEnableClientState(e::TEXTURE_COORD_ARRAY));
        call!(glTexCoordPointer(4, e::FLOAT, stride, base.wrapping_add(5) as *const _));
    } else {
        call!(glDisableClientState(e::TEXTURE_COORD_ARRAY));
    }
    call!(glDrawArrays(mode, 0, (out.len() / words) as i32));
}
