//! State changes as data. The shim turns each state call it intercepts into a [`StateOp`] and
//! either applies it to the context's [`GlState`] or, while a display list is being compiled,
//! records it in the list, so that glCallList can replay the list's effect on the model at
//! execution time (the driver executes the list itself; the model must follow it).

use crate::fxhash::FxHashMap;
use crate::gl::{self, GLenum};
use crate::state::GlState;
use glam::{Mat4, Vec3, Vec4};

/// One state-changing call.
#[derive(Clone, Debug, PartialEq)]
pub enum StateOp {
    Enable(GLenum, bool),
    Light(GLenum, GLenum, [f32; 4], u8),
    Material(GLenum, GLenum, [f32; 4], u8),
    LightModel(GLenum, [f32; 4], u8),
    ColorMaterial(GLenum, GLenum),
    CullFace(GLenum),
    MatrixMode(GLenum),
    LoadMatrix(Mat4),
    MultMatrix(Mat4),
    PushMatrix,
    PopMatrix,
    PushAttrib(u32),
    PopAttrib,
    ActiveTexture(GLenum),
    TexEnvMode(GLenum),
    /// glTexEnv(GL_TEXTURE_ENV, pname, v) of a GL_COMBINE parameter on the active unit.
    TexCombine(GLenum, f32),
    Color(Vec4),
    Normal(Vec3),
    UseProgram(u32),
    /// glCallList inside a list: replayed recursively.
    CallList(u32),
    /// One name of a glCallLists inside a list: the list base current when the list is
    /// executed (not when it was compiled) plus this offset, wrapping as GL's unsigned sum.
    CallListOffset(u32),
    /// glListBase.
    ListBase(u32),
    ShadeModel(GLenum),
    Fog(GLenum, f32),
    TexGenMode(GLenum, GLenum),
    PolygonMode(GLenum, GLenum),
    TexCoord(Vec4),
    /// glBindTexture(target, name) on the active unit.
    BindTexture(GLenum, u32),
    /// A draw (glBegin, glDraw*) compiled into a list: marks where the list's geometry sees
    /// the state.
    Draw,
    /// A glMaterial compiled between glBegin and glEnd (recorded after its `Material`): the
    /// list's draws need the material per vertex, which the toon program cannot read from
    /// gl_FrontMaterial (the driver gives a program the material current at glBegin).
    MaterialInPrimitive,
    /// A draw compiled into a list (recorded after its `Draw`) that the fixed-function outline
    /// must not draw again: points or lines (drawn again they would show in the ink colour),
    /// or colours from an array (the ink would take them). See `crate::ink::fixed_repeatable`.
    NoFixedInk,
    /// A glCallList of celgl's own "switch" list, compiled into the program's list just
    /// before a draw or call that follows a change of the shading state after an earlier draw
    /// of the same list ([`DisplayLists::wants_switch`]). Before each execution the shim
    /// records in it what the segment it opens needs (the toon program's variant, or
    /// fixed function), so one list can switch between shaded and stock draws.
    Switch(u32),
}

impl StateOp {
    /// Whether the op leaves alone everything the shim's per-vertex hooks depend on: the
    /// current colour, normal and texture coordinate, whether lighting or colour material is
    /// on, the list mode, the primitive in progress (the shim then republishes less after it).
    pub fn keeps_hooks(&self) -> bool {
        matches!(
            self,
            StateOp::Light(..)
                | StateOp::Material(..)
                | StateOp::LightModel(..)
                | StateOp::ColorMaterial(..)
                | StateOp::CullFace(..)
                | StateOp::MatrixMode(..)
                | StateOp::LoadMatrix(..)
                | StateOp::MultMatrix(..)
                | StateOp::PushMatrix
                | StateOp::PopMatrix
                | StateOp::ShadeModel(..)
                | StateOp::Fog(..)
                | StateOp::TexGenMode(..)
                | StateOp::PolygonMode(..)
                | StateOp::TexEnvMode(..)
                | StateOp::TexCombine(..)
        )
    }
}

/// One segment of a list run that switches shading between its draws: the draws after a
/// [`StateOp::Switch`] up to the next one, from [`DisplayLists::run`].
#[derive(Clone, Debug)]
pub struct SwitchSegment {
    /// The switch list that opens the segment.
    pub list: u32,
    /// The state at the switch (the state its first draw sees).
    pub state: GlState,
    /// Some draw of the segment is flat-shaded.
    pub flat: bool,
}

/// What a display list's draws see, from [`DisplayLists::draw_state`].
#[derive(Clone, Debug)]
pub struct ListDrawState {
    /// The state at the first draw; None when the lists draw nothing.
    pub first: Option<GlState>,
    /// Every draw sees the same shading conditions.
    pub uniform: bool,
}

/// What a run of lists (one glCallLists) does, from [`DisplayLists::run`].
#[derive(Clone, Debug)]
pub struct ListRun {
    /// The state at the first draw; None when the lists draw nothing.
    pub first: Option<GlState>,
    /// Every draw sees the same shading conditions.
    pub uniform: bool,
    /// Some draw of the run (as far as the walk went) is flat-shaded.
    pub flat: bool,
    /// Some primitive of the run (as far as the walk went) changes the material between its
    /// glBegin and glEnd.
    pub vertex_material: bool,
    /// The state after every list of the run, when the walk went through them all (it stops
    /// at the first draw that breaks uniformity): what replaying the run would give.
    pub after: Option<GlState>,
    /// No op after the run's first draw changes the lights, light model or material
    /// ([`StateOp::changes_lighting`]): every draw sees `first`'s.
    pub lights_fixed: bool,
    /// The segments opened by switch lists ([`StateOp::Switch`]), each switch once (a run
    /// that reaches one switch with two different shading states is not uniform); `first`
    /// is the state of the draws before the first switch. `uniform` then means every draw
    /// sees the shading state of its segment.
    pub switches: Vec<SwitchSegment>,
    /// The run's lists keep plain input for the toon program's lean variant
    /// ([`DisplayLists::plain_run`], found in the same pass).
    pub plain: bool,
}

impl StateOp {
    /// Whether applying this op can change what the draw plan decides for immediate mode or
    /// the toon program variant it binds (`GlState::serial`): everything but the current
    /// attributes, material values and matrices (the plan reads none of them; light
    /// positions are stored in eye space when set, so a later matrix does not move them).
    pub fn may_change_plan(&self) -> bool {
        !matches!(
            self,
            StateOp::Color(_)
                | StateOp::Normal(_)
                | StateOp::TexCoord(_)
                | StateOp::Material(..)
                | StateOp::MatrixMode(_)
                | StateOp::LoadMatrix(_)
                | StateOp::MultMatrix(_)
                | StateOp::PushMatrix
                | StateOp::PopMatrix
        )
    }

    /// Whether applying this op can change the state's [`crate::shading::ShadingKey`]
    /// (colours, normals, texture coordinates, matrices and materials cannot).
    pub fn may_change_key(&self) -> bool {
        !matches!(
            self,
            StateOp::Color(_)
                | StateOp::Normal(_)
                | StateOp::TexCoord(_)
                | StateOp::MatrixMode(_)
                | StateOp::LoadMatrix(_)
                | StateOp::MultMatrix(_)
                | StateOp::PushMatrix
                | StateOp::PopMatrix
                | StateOp::Material(..)
                | StateOp::ListBase(_)
                | StateOp::BindTexture(..)
                | StateOp::Draw
                | StateOp::MaterialInPrimitive
                | StateOp::NoFixedInk
                | StateOp::Switch(_)
        )
    }

    /// Whether a list of such ops only, called again right after itself, changes nothing a
    /// walk of a run follows ([`DisplayLists::run`]), so the walk may skip the second call:
    /// each sets a value absolutely (the current colour, normal or texture coordinate of the
    /// active unit, which none of them changes), to the value it set the first time, and none
    /// can change the shading key, so the second call's draws see the key, shade model and
    /// material the first call's saw (the colour a material tracks included: the same colour
    /// set again).
    pub fn repeats_as_nothing(&self) -> bool {
        matches!(
            self,
            StateOp::Color(_)
                | StateOp::Normal(_)
                | StateOp::TexCoord(_)
                | StateOp::Draw
                | StateOp::MaterialInPrimitive
                | StateOp::NoFixedInk
        )
    }

    /// Whether this op can change what the toon program's model uniforms hold (the lights,
    /// the light model, the material, the colour material: `crate::toon::ModelUniforms`).
    pub fn changes_lighting(&self) -> bool {
        match *self {
            StateOp::Light(..)
            | StateOp::Material(..)
            | StateOp::LightModel(..)
            | StateOp::ColorMaterial(..)
            | StateOp::PopAttrib => true,
            StateOp::Enable(cap, _) => {
                cap == gl::LIGHTING || cap == gl::COLOR_MATERIAL || (gl::LIGHT0..gl::LIGHT0 + 8).contains(&cap)
            }
            _ => false,
        }
    }

    /// Whether this op, compiled into a list after one of its draws, makes the list's next
    /// draw or call take a switch ([`StateOp::Switch`]): it can change the shading key or the
    /// texture a draw samples. The shade model, the active unit and pushing attributes
    /// cannot by themselves.
    pub fn opens_segment(&self) -> bool {
        match self {
            StateOp::BindTexture(..) => true,
            StateOp::ShadeModel(_) | StateOp::ActiveTexture(_) | StateOp::PushAttrib(_) => false,
            o => o.may_change_key(),
        }
    }
}

/// What makes two draws of a switching list need the same switch content: the shading key
/// and the textures bound on the units it covers.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SegmentKey {
    key: crate::shading::ShadingKey,
    textures: [[u32; 4]; crate::shading::KEY_UNITS],
}

impl SegmentKey {
    fn of(st: &GlState) -> SegmentKey {
        SegmentKey {
            key: crate::shading::ShadingKey::of(st),
            textures: std::array::from_fn(|i| st.units.get(i).map_or([0; 4], |u| u.bound)),
        }
    }
}

/// The walk of [`DisplayLists::run`]: the simulated state and what the draws saw so far.
struct Walk {
    sim: GlState,
    first: Option<GlState>,
    uniform: bool,
    key: Option<crate::shading::ShadingKey>,
    /// An op that may change the key was applied since `key` was taken.
    dirty: bool,
    /// Ops still to visit ([`MAX_WALK_OPS`]).
    budget: usize,
    /// A draw saw glShadeModel(GL_FLAT).
    flat: bool,
    /// A primitive changes the material inside it.
    vertex_material: bool,
    /// See [`ListRun::lights_fixed`].
    lights_fixed: bool,
    /// The segments opened by the switches reached so far, with their keys.
    switches: Vec<(SwitchSegment, SegmentKey)>,
    /// The segment the walk is in (an index into `switches`; None: before any switch).
    segment: Option<usize>,
}

impl GlState {
    /// Applies one state change, as the driver would on executing the call.
    pub fn apply(&mut self, op: &StateOp) {
        if op.may_change_plan() {
            self.serial = self.serial.wrapping_add(1);
        }
        match *op {
            StateOp::Enable(cap, on) => {
                self.set_enabled(cap, on);
            }
            StateOp::Light(l, p, v, n) => self.light(l, p, &v[..n as usize]),
            StateOp::Material(f, p, v, n) => {
                self.material_serial = self.material_serial.wrapping_add(1);
                self.material(f, p, &v[..n as usize])
            }
            StateOp::LightModel(p, v, n) => self.light_model(p, &v[..n as usize]),
            StateOp::ColorMaterial(f, m) => self.color_material(f, m),
            StateOp::CullFace(m) => self.cull_face(m),
            StateOp::MatrixMode(m) => self.matrix_mode(m),
            StateOp::LoadMatrix(m) => self.load_matrix(m),
            StateOp::MultMatrix(m) => self.mult_matrix(m),
            StateOp::PushMatrix => {
                self.push_matrix();
            }
            StateOp::PopMatrix => {
                self.pop_matrix();
            }
            StateOp::PushAttrib(m) => {
                self.push_attrib(m);
            }
            StateOp::PopAttrib => {
                self.pop_attrib();
            }
            StateOp::ActiveTexture(u) => self.active_texture(u),
            StateOp::TexEnvMode(m) => self.tex_env_mode(m),
            StateOp::TexCombine(p, v) => self.tex_combine(p, v),
            StateOp::Color(c) => self.set_color(c),
            StateOp::Normal(n) => self.normal = n,
            StateOp::UseProgram(p) => self.program = p,
            StateOp::ListBase(b) => self.list_base = b,
            StateOp::ShadeModel(m) => self.shade_model(m),
            StateOp::Fog(p, v) => self.fog_param(p, v),
            StateOp::TexGenMode(c, m) => self.texgen_mode(c, m),
            StateOp::PolygonMode(f, m) => self.polygon_mode(f, m),
            StateOp::TexCoord(t) => self.texcoord = t,
            StateOp::BindTexture(t, n) => self.bind_texture(t, n),
            StateOp::CallList(_)
            | StateOp::CallListOffset(_)
            | StateOp::Draw
            | StateOp::MaterialInPrimitive
            | StateOp::NoFixedInk
            | StateOp::Switch(_) => {} // handled by DisplayLists
        }
    }
}

/// GL's limit on glCallList nesting (GL_MAX_LIST_NESTING is at least 64).
pub const MAX_LIST_NESTING: usize = 64;

/// The most recorded ops one replay or walk visits. Nesting alone does not bound the work: a
/// list that calls itself twice is 2^64 calls deep down to GL's nesting limit (the driver
/// never finishes such a list either). Past the budget the model stops following: the walk
/// calls the lists not uniform (drawn stock) and the replay stops where it got to.
pub const MAX_WALK_OPS: usize = 1 << 20;

/// The state effects of every display list of one share group.
#[derive(Clone, Debug, Default)]
pub struct DisplayLists {
    lists: FxHashMap<u32, Vec<StateOp>>,
    /// How many of `lists` hold any op: while none does, no run of lists changes the model
    /// (a font of glBitmap lists, which the model records as empty) and `run` looks at no
    /// name.
    nonempty: usize,
    /// The list being compiled, and its ops so far (they replace the old list at glEndList).
    compiling: Option<(u32, Vec<StateOp>)>,
    /// What the list being compiled does to normals, seen op by op (before consecutive
    /// normals are merged).
    compiling_normals: ListNormals,
    /// Each list's [`ListNormals`]; a list missing here is not known to be plain.
    normals: FxHashMap<u32, ListNormals>,
}

/// Whether a display list's draws keep plain input for the toon program's lean variant
/// ([`crate::state::GlState::plain_normals`]): every normal it gives plain, every matrix it
/// loads or multiplies rigid ([`crate::toon::rigid`]), every directional light it places of
/// a plain direction, no matrix or attribute popped that it did not push, and no vertices
/// from a source celgl cannot read (arrays, evaluators: [`DisplayLists::mark_odd`]).
#[derive(Clone, Debug, Default)]
struct ListNormals {
    odd: bool,
    /// The lists it calls (their plainness counts too).
    calls: Vec<u32>,
    matrix_depth: u32,
    attrib_depth: u32,
    /// The matrices it loads or multiplies (saturating): each rigid only to within 1e-4, so
    /// their product is bounded by their number ([`MAX_RIGID_PRODUCT`]).
    matrices: u32,
}

/// The most rigid matrices ([`crate::toon::rigid`]) a plain list or run of lists may load or
/// multiply in all. Each scales a vector by a factor in [sqrt(1 - 1e-4), sqrt(1 + 1e-4)], so
/// 4096 of them by at most 1.00005^4096 < 1.23 either way; plain input keeps the eye-space
/// normal's largest component in (5.8e-11, 1.8e10) ([`crate::toon::PLAIN_MIN`]), a factor 55
/// inside the robust program's (1e-12, 1e12) on both sides, so the lean variant's arithmetic
/// stays the robust one's. Counting loads too (which reset the product) only overcounts.
pub const MAX_RIGID_PRODUCT: u32 = 4096;

/// The most changes of name a run's plainness is looked up for ([`DisplayLists::plain_run`]).
const MAX_PLAIN_LOOKUPS: u32 = 64;

/// [`DisplayLists::plain_run`] as the names come, for a walk that looks at them anyway.
#[derive(Default)]
struct PlainRun {
    /// The last name looked up and the matrices one call of it loads or multiplies.
    last: Option<(u32, u32)>,
    lookups: u32,
    matrices: u64,
    /// Not plain (a list, a lookup too many, or the matrices of all the calls).
    broken: bool,
}

impl PlainRun {
    /// Notes `calls` more calls in a row of list `n`; false once the run is not plain.
    #[inline]
    fn note_calls(&mut self, lists: &DisplayLists, n: u32, calls: u64) -> bool {
        if self.broken {
            return false;
        }
        let m = match self.last {
            Some((l, m)) if l == n => m,
            _ => {
                self.lookups += 1;
                match (self.lookups <= MAX_PLAIN_LOOKUPS).then(|| lists.plain_matrices(n)).flatten() {
                    Some(m) => {
                        self.last = Some((n, m));
                        m
                    }
                    None => {
                        self.broken = true;
                        return false;
                    }
                }
            }
        };
        self.matrices = self.matrices.saturating_add((m as u64).saturating_mul(calls));
        self.broken = self.matrices > MAX_RIGID_PRODUCT as u64;
        !self.broken
    }
}

impl ListNormals {
    fn note(&mut self, op: &StateOp) {
        use crate::toon::{plain_direction, rigid};
        match op {
            StateOp::Normal(n) => self.odd |= !plain_direction(n.to_array()),
            StateOp::LoadMatrix(m) | StateOp::MultMatrix(m) => {
                self.odd |= !rigid(m);
                self.matrices = self.matrices.saturating_add(1);
            }
            StateOp::PushMatrix => self.matrix_depth += 1,
            StateOp::PopMatrix => match self.matrix_depth.checked_sub(1) {
                Some(d) => self.matrix_depth = d,
                None => self.odd = true,
            },
            StateOp::PushAttrib(_) => self.attrib_depth += 1,
            StateOp::PopAttrib => match self.attrib_depth.checked_sub(1) {
                Some(d) => self.attrib_depth = d,
                None => self.odd = true,
            },
            &StateOp::Light(_, gl::POSITION, v, _) => self.odd |= v[3] == 0.0 && !plain_direction([v[0], v[1], v[2]]),
            &StateOp::CallList(l) => self.calls.push(l),
            StateOp::CallListOffset(_) => self.odd = true,
            _ => {}
        }
    }
}

impl DisplayLists {
    /// glNewList.
    pub fn begin(&mut self, list: u32) {
        self.compiling = Some((list, Vec::new()));
        self.compiling_normals = ListNormals::default();
    }

    /// The list being compiled draws vertices whose normals celgl cannot read (client arrays
    /// or evaluators): not plain.
    pub fn mark_odd(&mut self) {
        self.compiling_normals.odd = true;
    }

    /// Whether the draws of list `l` (and of the lists it calls, as they are now) keep plain
    /// input for the toon program's lean variant, given plain state when it is called (see
    /// [`ListNormals`]). False for a list the model does not know, or nesting deeper than 8 or
    /// wider than 64 lists in all.
    pub fn plain(&self, l: u32) -> bool {
        self.plain_matrices(l).is_some()
    }

    /// [`DisplayLists::plain`] for a run of lists (a glCallLists): each list plain and the
    /// matrices of all the calls at most [`MAX_RIGID_PRODUCT`]. A name repeating the one
    /// before is not looked up again, so a run of one list costs one lookup; past 64 changes
    /// of name the run is not looked through (false).
    pub fn plain_run(&self, names: impl IntoIterator<Item = u32>) -> bool {
        let mut p = PlainRun::default();
        names.into_iter().all(|n| p.note_calls(self, n, 1))
    }

    /// The matrices one call of list `l` loads or multiplies, where it is plain.
    fn plain_matrices(&self, l: u32) -> Option<u32> {
        let mut budget = 64;
        self.plain_within(l, 0, &mut budget).filter(|&m| m <= MAX_RIGID_PRODUCT)
    }

    fn plain_within(&self, l: u32, depth: usize, budget: &mut u32) -> Option<u32> {
        if depth > 8 || *budget == 0 {
            return None;
        }
        *budget -= 1;
        let n = self.normals.get(&l).filter(|n| !n.odd)?;
        n.calls.iter().try_fold(n.matrices, |m, &c| Some(m.saturating_add(self.plain_within(c, depth + 1, budget)?)))
    }

    /// Appends an op to the list being compiled. Consecutive colour or normal changes keep
    /// only the last one: only the final current value is state.
    pub fn record(&mut self, op: StateOp) {
        if let Some((_, ops)) = self.compiling.as_mut() {
            self.compiling_normals.note(&op);
            let same_kind = matches!(
                (ops.last(), &op),
                (Some(StateOp::Color(_)), StateOp::Color(_)) | (Some(StateOp::Normal(_)), StateOp::Normal(_))
            );
            if same_kind {
                *ops.last_mut().expect("non-empty") = op;
            } else {
                ops.push(op);
            }
        }
    }

    /// Whether the list being compiled needs a switch ([`StateOp::Switch`]) before the draw or
    /// call it is about to record: some op since its last draw, call or switch
    /// [`StateOp::opens_segment`], and there was such a draw or call before it. (Before its
    /// first draw, the state the list sets up is seen by the walk of the run that calls it.)
    pub fn wants_switch(&self) -> bool {
        let Some((_, ops)) = self.compiling.as_ref() else { return false };
        let mut opened = false;
        for op in ops.iter().rev() {
            match op {
                StateOp::Draw | StateOp::CallList(_) | StateOp::CallListOffset(_) | StateOp::Switch(_) => {
                    return opened;
                }
                o if o.opens_segment() => opened = true,
                _ => {}
            }
        }
        false
    }

    /// The switch lists recorded in list `l` (what goes when the list is replaced or deleted).
    pub fn switches_of(&self, l: u32) -> impl Iterator<Item = u32> + '_ {
        self.lists.get(&l).into_iter().flatten().filter_map(|op| match *op {
            StateOp::Switch(s) => Some(s),
            _ => None,
        })
    }

    /// The switch lists of the lists `first .. first + range` (as glDeleteLists names them).
    pub fn switches_in_range(&self, first: u32, range: i32) -> Vec<u32> {
        let end = first as u64 + range.max(0) as u64;
        let mut out = Vec::new();
        for (&k, ops) in &self.lists {
            if (k as u64) >= first as u64 && (k as u64) < end {
                out.extend(ops.iter().filter_map(|op| match *op {
                    StateOp::Switch(s) => Some(s),
                    _ => None,
                }));
            }
        }
        out
    }

    /// The name of the list being compiled.
    pub fn compiling_name(&self) -> Option<u32> {
        self.compiling.as_ref().map(|(l, _)| *l)
    }

    /// How many ops the list being compiled has so far (0 when none is).
    pub fn recorded(&self) -> usize {
        self.compiling.as_ref().map_or(0, |(_, ops)| ops.len())
    }

    /// glEndList: the list now exists (replacing any old one). Returns its name.
    pub fn end(&mut self) -> Option<u32> {
        let (list, ops) = self.compiling.take()?;
        let normals = std::mem::take(&mut self.compiling_normals);
        if list != 0 {
            self.nonempty += !ops.is_empty() as usize;
            if self.lists.insert(list, ops).is_some_and(|old| !old.is_empty()) {
                self.nonempty -= 1;
            }
            self.normals.insert(list, normals);
        }
        Some(list)
    }

    /// glDeleteLists.
    pub fn delete(&mut self, first: u32, range: i32) {
        if range <= 0 {
            return;
        }
        if (range as usize) < self.lists.len() {
            for l in first..first.saturating_add(range as u32) {
                if self.lists.remove(&l).is_some_and(|old| !old.is_empty()) {
                    self.nonempty -= 1;
                }
                self.normals.remove(&l);
            }
        } else {
            let end = first as u64 + range as u64;
            let keep = |k: u32| (k as u64) < first as u64 || (k as u64) >= end;
            self.lists.retain(|&k, _| keep(k));
            self.normals.retain(|&k, _| keep(k));
            self.nonempty = self.lists.values().filter(|o| !o.is_empty()).count();
        }
    }

    /// The recorded ops of list `l` (None: unknown).
    pub fn ops(&self, l: u32) -> Option<&[StateOp]> {
        self.lists.get(&l).map(Vec::as_slice)
    }

    /// Whether the model knows list `l`.
    pub fn contains(&self, l: u32) -> bool {
        self.lists.contains_key(&l)
    }

    /// glCallList: applies the list's recorded effects to `st`, nested lists included, up to
    /// GL's nesting limit. Unknown lists do nothing, as in GL.
    pub fn call(&self, list: u32, st: &mut GlState) {
        let mut budget = MAX_WALK_OPS;
        self.call_nested(list, st, 0, &mut budget);
    }

    fn call_nested(&self, list: u32, st: &mut GlState, depth: usize, budget: &mut usize) {
        if depth >= MAX_LIST_NESTING {
            return;
        }
        let Some(ops) = self.lists.get(&list) else {
            return;
        };
        for op in ops {
            if *budget == 0 {
                return;
            }
            *budget -= 1;
            match *op {
                StateOp::CallList(l) => self.call_nested(l, st, depth + 1, budget),
                StateOp::CallListOffset(o) => self.call_nested(st.list_base.wrapping_add(o), st, depth + 1, budget),
                _ => st.apply(op),
            }
        }
    }

    /// Whether list `list`, executed with list base `base`, calls itself, directly or
    /// through the lists it calls (as far as the budget reaches; past it, yes). A glCallLists
    /// inside is resolved with `base`; where some list reached also sets the base (the names
    /// would depend on the order of execution), the answer is a conservative yes.
    pub fn calls_itself(&self, list: u32, base: u32) -> bool {
        let mut seen = std::collections::HashSet::new();
        let mut todo = vec![list];
        let mut budget = MAX_WALK_OPS;
        let mut base_set = false;
        let mut relative = false;
        while let Some(l) = todo.pop() {
            for op in self.lists.get(&l).map(Vec::as_slice).unwrap_or(&[]) {
                if budget == 0 {
                    return true;
                }
                budget -= 1;
                let inner = match *op {
                    StateOp::CallList(inner) => Some(inner),
                    StateOp::CallListOffset(o) => {
                        relative = true;
                        Some(base.wrapping_add(o))
                    }
                    StateOp::ListBase(_) => {
                        base_set = true;
                        None
                    }
                    _ => None,
                };
                if relative && base_set {
                    return true;
                }
                if let Some(inner) = inner {
                    if inner == list {
                        return true;
                    }
                    if seen.insert(inner) {
                        todo.push(inner);
                    }
                }
            }
        }
        false
    }

    /// The state the lists' draws will see, found by replaying their recorded effects on a
    /// copy of `st` up to each draw: `first` is the state at the first draw (None: the lists
    /// draw nothing), `uniform` says every later draw sees the same shading conditions
    /// ([`crate::shading::ShadingKey`]), so one toon program binding can shade them all.
    pub fn draw_state(&self, names: &[u32], st: &GlState) -> ListDrawState {
        let r = self.run(names.iter().copied(), st);
        ListDrawState { first: r.first, uniform: r.uniform }
    }

    /// [`DisplayLists::draw_state`] for a run of names in one pass, also giving the state
    /// after the run (so the caller need not replay it). The state is cloned once, not per
    /// name; a name repeating the one before skips the lookup, and a draw after nothing that
    /// could change the shading key skips computing it, so a long run of small lists costs
    /// little more than applying their ops.
    pub fn run(&self, names: impl IntoIterator<Item = u32>, st: &GlState) -> ListRun {
        if self.nonempty == 0 {
            // No list does anything the model follows: neither does the run.
            return ListRun {
                first: None,
                uniform: true,
                flat: false,
                vertex_material: false,
                lights_fixed: true,
                after: Some(st.clone()),
                switches: Vec::new(),
                plain: false, // nothing drawn
            };
        }
        let mut w = Walk {
            sim: st.clone(),
            first: None,
            uniform: true,
            key: None,
            dirty: true,
            budget: MAX_WALK_OPS,
            flat: false,
            vertex_material: false,
            lights_fixed: true,
            switches: Vec::new(),
            segment: None,
        };
        // Each name with the calls of it in a row, counted as the names are decoded (a few
        // instructions a name). A name that is no list or an empty one (a glCallLists over
        // names some of which are unused) changes nothing and is not walked; a list called
        // again right after itself is walked once where that changes nothing the walk follows
        // (`StateOp::repeats_as_nothing` for all its ops), else once a call.
        let mut plain = PlainRun::default();
        let mut names = names.into_iter();
        let mut next = names.next();
        while let Some(n) = next {
            let mut calls = 1u64;
            next = loop {
                match names.next() {
                    Some(m) if m == n => calls += 1,
                    other => break other,
                }
            };
            plain.note_calls(self, n, calls);
            let Some(ops) = self.lists.get(&n).map(Vec::as_slice).filter(|o| !o.is_empty()) else { continue };
            let walks = if calls > 1 && ops.iter().all(StateOp::repeats_as_nothing) { 1 } else { calls };
            for _ in 0..walks {
                self.walk_ops(ops, &mut w, 0);
                if !w.uniform {
                    // The walk stops; the plainness goes on over the rest.
                    let plain = !plain.broken && next.into_iter().chain(names).all(|n| plain.note_calls(self, n, 1));
                    return ListRun {
                        first: w.first,
                        uniform: false,
                        flat: w.flat,
                        vertex_material: w.vertex_material,
                        lights_fixed: w.lights_fixed,
                        after: None,
                        switches: w.switches.into_iter().map(|(s, _)| s).collect(),
                        plain,
                    };
                }
            }
        }
        ListRun {
            first: w.first,
            uniform: true,
            flat: w.flat,
            vertex_material: w.vertex_material,
            lights_fixed: w.lights_fixed,
            after: Some(w.sim),
            switches: w.switches.into_iter().map(|(s, _)| s).collect(),
            plain: !plain.broken,
        }
    }

    fn walk_ops(&self, ops: &[StateOp], w: &mut Walk, depth: usize) {
        for op in ops {
            if w.budget == 0 {
                w.uniform = false;
                return;
            }
            w.budget -= 1;
            let called = match *op {
                StateOp::CallList(l) => Some(l),
                StateOp::CallListOffset(o) => Some(w.sim.list_base.wrapping_add(o)),
                _ => None,
            };
            match (called, op) {
                (Some(l), _) => {
                    if depth + 1 < MAX_LIST_NESTING {
                        if let Some(inner) = self.lists.get(&l) {
                            self.walk_ops(inner, w, depth + 1);
                        }
                    }
                    if !w.uniform {
                        return;
                    }
                }
                (None, StateOp::MaterialInPrimitive) => w.vertex_material = true,
                (None, &StateOp::Switch(s)) => {
                    let k = SegmentKey::of(&w.sim);
                    w.dirty = false;
                    match w.switches.iter().position(|(seg, _)| seg.list == s) {
                        Some(i) if w.switches[i].1 != k => {
                            // One switch list cannot hold two contents in one execution.
                            w.uniform = false;
                            return;
                        }
                        Some(i) => w.segment = Some(i),
                        None => {
                            w.switches.push((SwitchSegment { list: s, state: w.sim.clone(), flat: false }, k));
                            w.segment = Some(w.switches.len() - 1);
                        }
                    }
                }
                (None, StateOp::Draw) if w.segment.is_some() => {
                    let i = w.segment.expect("in a segment");
                    w.switches[i].0.flat |= w.sim.shade_model == gl::FLAT;
                    if w.first.is_none() {
                        w.first = Some(w.sim.clone());
                    }
                    if w.dirty {
                        w.dirty = false;
                        if SegmentKey::of(&w.sim) != w.switches[i].1 {
                            w.uniform = false; // a change no switch covers
                            return;
                        }
                    }
                }
                (None, StateOp::Draw) => {
                    w.flat |= w.sim.shade_model == gl::FLAT;
                    if w.key.is_some() && !w.dirty {
                        continue;
                    }
                    let k = crate::shading::ShadingKey::of(&w.sim);
                    w.dirty = false;
                    match w.key {
                        None => {
                            w.key = Some(k);
                            w.first = Some(w.sim.clone());
                        }
                        Some(k0) if k0 != k => {
                            w.uniform = false;
                            return;
                        }
                        _ => {}
                    }
                }
                (None, _) => {
                    let key = op.may_change_key();
                    // Every op that changes the lights but the material may change the key.
                    if w.first.is_some() && (key || matches!(op, StateOp::Material(..))) && op.changes_lighting() {
                        w.lights_fixed = false;
                    }
                    w.dirty |= key || matches!(op, StateOp::BindTexture(..));
                    w.sim.apply(op);
                }
            }
        }
    }
}

/// glCallLists' array read in place: `n` names of type `ty` (GL_BYTE .. GL_4_BYTES), each
/// offset by the list base, decoded as they are iterated (a run of 10^7 names is not copied).
#[derive(Clone, Copy, Debug)]
pub struct ListNames<'a> {
    bytes: &'a [u8],
    ty: GLenum,
    size: usize,
    base: u32,
    /// glCallLists' names (offsets from the list base), not one glCallList's.
    relative: bool,
}

impl<'a> ListNames<'a> {
    /// The names of glCallLists' `bytes` (at most `n`); None for an unknown type
    /// (GL_INVALID_ENUM).
    pub fn new(n: usize, ty: GLenum, bytes: &'a [u8], base: u32) -> Option<ListNames<'a>> {
        let size = name_size(ty)?;
        let n = n.min(bytes.len() / size);
        Some(ListNames { bytes: &bytes[..n * size], ty, size, base, relative: true })
    }

    /// glCallList's one name (its native-endian bytes), which no list base offsets.
    pub fn single(name: &'a [u8; 4]) -> ListNames<'a> {
        ListNames { bytes: name, ty: gl::UNSIGNED_INT, size: 4, base: 0, relative: false }
    }

    /// glCallLists' offsets from the list base (the names without it); None for one
    /// glCallList's name.
    pub fn offsets(&self) -> Option<impl Iterator<Item = u32> + 'a> {
        self.relative.then(|| ListNames { base: 0, ..*self }.iter())
    }

    /// How many names.
    pub fn len(&self) -> usize {
        self.bytes.len() / self.size
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }

    /// The names, list base included, as glCallLists computes them. Decoded as they are
    /// iterated, the type matched once per name by a branch that always goes the same way
    /// (a closure matching it for every name cost 27 instructions a name).
    pub fn iter(&self) -> NamesIter<'a> {
        NamesIter { chunks: self.bytes.chunks_exact(self.size), ty: self.ty, base: self.base }
    }
}

/// The iterator of [`ListNames::iter`].
#[derive(Clone, Debug)]
pub struct NamesIter<'a> {
    chunks: std::slice::ChunksExact<'a, u8>,
    ty: GLenum,
    base: u32,
}

impl Iterator for NamesIter<'_> {
    type Item = u32;

    #[inline]
    fn next(&mut self) -> Option<u32> {
        let b = self.chunks.next()?;
        let v: u32 = match (self.ty, b) {
            (gl::UNSIGNED_INT | gl::INT, &[b0, b1, b2, b3]) => u32::from_ne_bytes([b0, b1, b2, b3]),
            (gl::UNSIGNED_BYTE, &[b0]) => b0 as u32,
            (gl::BYTE, &[b0]) => b0 as i8 as i32 as u32,
            (gl::UNSIGNED_SHORT, &[b0, b1]) => u16::from_ne_bytes([b0, b1]) as u32,
            (gl::SHORT, &[b0, b1]) => i16::from_ne_bytes([b0, b1]) as i32 as u32,
            // Saturating to i64, then wrapping as GL's unsigned arithmetic on the names.
            (gl::FLOAT, &[b0, b1, b2, b3]) => {
                return Some((self.base as i64).wrapping_add(f32::from_ne_bytes([b0, b1, b2, b3]) as i64) as u32)
            }
            // The n_BYTES types are big-endian byte sequences (spec 5.4).
            _ => b.iter().fold(0u32, |acc, &x| (acc << 8) | x as u32),
        };
        // Wrapping: the sum of the base and a signed name, modulo 2^32.
        Some(self.base.wrapping_add(v))
    }

    fn size_hint(&self) -> (usize, Option<usize>) {
        self.chunks.size_hint()
    }
}

fn name_size(ty: GLenum) -> Option<usize> {
    Some(match ty {
        gl::BYTE | gl::UNSIGNED_BYTE => 1,
        gl::SHORT | gl::UNSIGNED_SHORT | gl::GL_2_BYTES => 2,
        gl::GL_3_BYTES => 3,
        gl::INT | gl::UNSIGNED_INT | gl::FLOAT | gl::GL_4_BYTES => 4,
        _ => return None,
    })
}

/// Decodes glCallLists' array into a vector (see [`ListNames`]). Unknown types give no names.
pub fn call_lists_names(n: usize, ty: GLenum, bytes: &[u8], base: u32) -> Vec<u32> {
    ListNames::new(n, ty, bytes, base).map(|l| l.iter().collect()).unwrap_or_default()
}

/// The byte size of glCallLists' array for `n` names of type `ty` (0 for unknown types).
pub fn call_lists_bytes(n: usize, ty: GLenum) -> usize {
    n * name_size(ty).unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_list_is_plain_unless_it_gives_odd_input() {
        let mut d = DisplayLists::default();
        let compile = |d: &mut DisplayLists, l: u32, ops: &[StateOp], odd: bool| {
            d.begin(l);
            ops.iter().for_each(|o| d.record(o.clone()));
            if odd {
                d.mark_odd();
            }
            d.end();
        };
        let rot = Mat4::from_rotation_z(0.7) * Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0));
        let plain = [
            StateOp::PushMatrix,
            StateOp::MultMatrix(rot),
            StateOp::Normal(Vec3::new(0.0, 0.0, 1.0)),
            StateOp::Light(gl::LIGHT0, gl::POSITION, [1.0, 1.0, 1.0, 0.0], 4),
            StateOp::Light(gl::LIGHT1, gl::POSITION, [0.0, 0.0, 0.0, 1.0], 4), // positional
            StateOp::Draw,
            StateOp::PopMatrix,
        ];
        compile(&mut d, 1, &plain, false);
        assert!(d.plain(1));
        assert!(!d.plain(99), "unknown");
        // An odd normal between two plain ones: the list keeps only the last, the flag stays.
        let n = |x: f32| StateOp::Normal(Vec3::new(x, 0.0, 0.0));
        compile(&mut d, 2, &[n(1.0), n(0.0), n(1.0), StateOp::Draw], false);
        assert!(!d.plain(2), "a zero normal");
        for (l, op) in [
            (3, StateOp::MultMatrix(Mat4::from_scale(Vec3::splat(2.0)))),
            (4, StateOp::PopMatrix),
            (5, StateOp::PopAttrib),
            (6, StateOp::Light(gl::LIGHT0, gl::POSITION, [0.0, 0.0, 0.0, 0.0], 4)),
            (7, StateOp::CallListOffset(1)),
        ] {
            compile(&mut d, l, &[op.clone(), StateOp::Draw], false);
            assert!(!d.plain(l), "{op:?}");
        }
        compile(&mut d, 8, &[StateOp::Draw], true);
        assert!(!d.plain(8), "marked");
        compile(&mut d, 9, &[StateOp::CallList(1), StateOp::CallList(9)], false);
        assert!(!d.plain(9), "calls itself: past the nesting budget");
        compile(&mut d, 10, &[StateOp::CallList(1)], false);
        compile(&mut d, 11, &[StateOp::CallList(10), StateOp::CallList(2)], false);
        assert!(d.plain(10) && !d.plain(11), "plainness of the lists called");
        compile(&mut d, 2, &[n(1.0), StateOp::Draw], false);
        assert!(d.plain(11), "recompiled plain");
        d.delete(1, 1);
        assert!(!d.plain(10), "a deleted list is unknown");
    }

    /// Compiles list `l` from `ops`, as the hooks record them.
    fn compile(d: &mut DisplayLists, l: u32, ops: &[StateOp]) {
        d.begin(l);
        ops.iter().for_each(|o| d.record(o.clone()));
        d.end();
    }

    /// A run's plainness: one lookup per change of name, and the rigid matrices of all its
    /// calls bounded by MAX_RIGID_PRODUCT (each call of a list counts its own, nested ones
    /// included), so a long run of one moving list is not taken as plain past the bound.
    #[test]
    fn plain_runs_bound_their_matrices_and_lookups() {
        let mut d = DisplayLists::default();
        let rot = StateOp::MultMatrix(Mat4::from_rotation_y(0.01));
        compile(&mut d, 1, &[StateOp::Normal(Vec3::Z), StateOp::Draw]);
        compile(&mut d, 2, &[rot.clone(), StateOp::Draw]);
        compile(&mut d, 3, &[rot.clone(), StateOp::CallList(2)]); // two matrices a call
        compile(&mut d, 4, &[StateOp::Normal(Vec3::ZERO), StateOp::Draw]);
        let max = MAX_RIGID_PRODUCT as usize;
        assert!(d.plain_run(std::iter::repeat_n(1, 1_000_000)), "no matrices: any length");
        assert!(d.plain_run(std::iter::repeat_n(2, max)));
        assert!(!d.plain_run(std::iter::repeat_n(2, max + 1)), "past the bound");
        assert!(d.plain_run(std::iter::repeat_n(3, max / 2)));
        assert!(!d.plain_run(std::iter::repeat_n(3, max / 2 + 1)), "nested matrices count");
        assert!(!d.plain_run([1, 1, 4, 1]), "one list not plain");
        assert!(!d.plain_run([1, 99]), "an unknown name");
        let alternating = |k: usize| (0..k).map(|i| 1 + (i % 2) as u32 * 2); // 1, 3, 1, 3, ...
        assert!(d.plain_run(alternating(MAX_PLAIN_LOOKUPS as usize)));
        assert!(!d.plain_run(alternating(MAX_PLAIN_LOOKUPS as usize + 1)), "not looked through");
        assert!(d.plain_run(std::iter::empty()));
        // The walk of a run finds the same, also past a draw that breaks uniformity.
        let st = GlState::default();
        for names in
            [vec![2; max], vec![2; max + 1], vec![1, 1, 4, 1], alternating(65).collect(), alternating(64).collect()]
        {
            assert_eq!(d.run(names.iter().copied(), &st).plain, d.plain_run(names.iter().copied()), "{names:?}");
        }
        compile(&mut d, 5, &[StateOp::Draw, StateOp::Enable(gl::NORMALIZE, true)]);
        let broken = [5, 5, 1, 1, 2];
        let r = d.run(broken, &st);
        assert!(!r.uniform && r.plain, "plain over the names after the walk stopped");
        assert!(!d.run([5, 5, 4], &st).plain);
    }
    use crate::gl;
    use crate::state::rotation;

    /// A list that switches lighting and texturing between its draws wants a switch before
    /// each draw after a change (not before its first draw), and its run gives each switch's
    /// segment the state its draws see; a change with no switch before the draw it reaches, or
    /// one switch reached with two states, is not uniform.
    #[test]
    fn switch_lists_open_segments_of_a_list_that_switches_shading() {
        let mut lists = DisplayLists::default();
        let mut st = GlState::default();
        st.set_enabled(gl::LIGHTING, true);
        lists.begin(1);
        lists.record(StateOp::Enable(gl::LIGHTING, false));
        assert!(!lists.wants_switch(), "before the first draw");
        lists.record(StateOp::Draw);
        assert!(!lists.wants_switch(), "nothing changed since the draw");
        lists.record(StateOp::ShadeModel(gl::FLAT));
        assert!(!lists.wants_switch(), "the shade model alone");
        lists.record(StateOp::Enable(gl::LIGHTING, true));
        assert!(lists.wants_switch());
        lists.record(StateOp::Switch(100));
        lists.record(StateOp::Draw);
        lists.record(StateOp::BindTexture(gl::TEXTURE_2D, 3));
        assert!(lists.wants_switch(), "another texture");
        lists.record(StateOp::Enable(gl::TEXTURE_2D, true));
        lists.record(StateOp::Switch(101));
        lists.record(StateOp::CallList(2));
        lists.record(StateOp::Enable(gl::TEXTURE_2D, false));
        lists.end();
        lists.begin(2);
        lists.record(StateOp::Draw);
        lists.end();
        assert_eq!(lists.switches_of(1).collect::<Vec<_>>(), [100, 101]);
        assert_eq!(lists.switches_in_range(0, 3), [100, 101]);

        let r = lists.run([1], &st);
        assert!(r.uniform);
        assert!(!r.first.as_ref().expect("draws").lighting.enabled, "the first draw is unlit");
        assert_eq!(r.switches.len(), 2);
        let (a, b) = (&r.switches[0], &r.switches[1]);
        assert_eq!((a.list, b.list), (100, 101));
        assert!(a.state.lighting.enabled && a.flat && !a.state.units[0].enabled_2d);
        assert!(b.state.units[0].enabled_2d && b.state.units[0].bound[1] == 3, "list 2's draw is textured");
        assert!(!r.after.expect("walked").units[0].enabled_2d);

        // Called twice in one run, its first draw (no switch before it) would see the second
        // time the segment the first call ended in: not uniform (glCallLists then goes name by
        // name, each with its own binding).
        assert!(!lists.run([1, 1], &st).uniform);
        // A list that changes the key between draws without a switch.
        lists.begin(3);
        lists.record(StateOp::Draw);
        lists.record(StateOp::Enable(gl::LIGHTING, false));
        lists.record(StateOp::Draw);
        lists.end();
        assert!(!lists.run([3], &st).uniform);
        // A switch reached with two states: list 4 switches, list 5 calls it lit and unlit.
        lists.begin(4);
        lists.record(StateOp::Switch(102));
        lists.record(StateOp::Draw);
        lists.end();
        lists.begin(5);
        lists.record(StateOp::CallList(4));
        lists.record(StateOp::Enable(gl::LIGHTING, false));
        lists.record(StateOp::CallList(4));
        lists.end();
        assert!(lists.run([4, 4], &st).uniform);
        assert!(!lists.run([5], &st).uniform);
    }

    #[test]
    fn a_list_that_calls_itself_twice_is_walked_and_replayed_in_bounded_time() {
        let mut lists = DisplayLists::default();
        let mut st = GlState::default();
        st.set_enabled(gl::LIGHTING, true);
        lists.begin(2);
        lists.record(StateOp::Draw);
        lists.record(StateOp::CallList(2));
        lists.record(StateOp::CallList(2));
        lists.end();
        lists.begin(3);
        lists.record(StateOp::CallList(4));
        lists.end();
        assert!(lists.calls_itself(2, 0));
        assert!(!lists.calls_itself(3, 0));
        let t = std::time::Instant::now();
        let r = lists.run([2], &st);
        lists.call(2, &mut st);
        // 2^64 visits unbounded; the budget is 2^20 ops each, well under a second.
        assert!(t.elapsed() < std::time::Duration::from_secs(5), "{:?}", t.elapsed());
        assert!(r.first.is_some());
    }

    #[test]
    fn list_compiled_at_identity_called_under_rotation() {
        let mut lists = DisplayLists::default();
        let mut st = GlState::default();
        // A list that moves the model and sets a material, compiled at identity.
        lists.begin(1);
        lists.record(StateOp::PushMatrix);
        lists.record(StateOp::MultMatrix(Mat4::from_translation(Vec3::X)));
        lists.record(StateOp::Material(gl::FRONT, gl::DIFFUSE, [1.0, 0.0, 0.0, 1.0], 4));
        lists.record(StateOp::PopMatrix);
        lists.record(StateOp::MultMatrix(rotation(90.0, 0.0, 0.0, 1.0)));
        assert_eq!(lists.end(), Some(1));
        assert_eq!(st.modelview.top(), Mat4::IDENTITY, "compiling changes nothing");
        st.mult_matrix(rotation(30.0, 0.0, 1.0, 0.0));
        let before = st.modelview.top();
        lists.call(1, &mut st);
        assert_eq!(st.lighting.materials[0].diffuse, Vec4::new(1.0, 0.0, 0.0, 1.0));
        let want = before * rotation(90.0, 0.0, 0.0, 1.0);
        assert!(
            (st.modelview
                .top()
                .to_cols_array()
                .iter()
                .zip(want.to_cols_array())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max))
                < 1e-6
        );
    }

    #[test]
    fn nested_lists_and_nesting_limit() {
        let mut lists = DisplayLists::default();
        lists.begin(2);
        lists.record(StateOp::Enable(gl::LIGHTING, true));
        lists.end();
        lists.begin(3);
        lists.record(StateOp::CallList(2));
        lists.record(StateOp::Enable(gl::LIGHT0, true));
        lists.end();
        let mut st = GlState::default();
        lists.call(3, &mut st);
        assert!(st.lighting.enabled && st.lighting.lights[0].enabled);
        // A list calling itself stops at the nesting limit.
        lists.begin(4);
        lists.record(StateOp::MultMatrix(Mat4::from_scale(Vec3::splat(2.0))));
        lists.record(StateOp::CallList(4));
        lists.end();
        let mut st = GlState::default();
        lists.call(4, &mut st);
        assert_eq!(st.modelview.top().x_axis.x, 2f32.powi(MAX_LIST_NESTING as i32));
    }

    #[test]
    fn recompiling_replaces_and_delete_removes() {
        let mut lists = DisplayLists::default();
        lists.begin(5);
        lists.record(StateOp::Color(Vec4::ZERO));
        lists.record(StateOp::Color(Vec4::ONE));
        lists.end();
        assert_eq!(lists.lists[&5], vec![StateOp::Color(Vec4::ONE)], "only the last colour");
        lists.begin(5);
        lists.end();
        assert!(lists.lists[&5].is_empty());
        lists.delete(4, 3);
        assert!(!lists.contains(5));
        lists.delete(0, -1);
    }

    #[test]
    fn draw_state_sees_state_set_inside_the_list() {
        let mut lists = DisplayLists::default();
        lists.begin(1);
        lists.record(StateOp::Enable(gl::NORMALIZE, true));
        lists.record(StateOp::ColorMaterial(gl::FRONT, gl::DIFFUSE));
        lists.record(StateOp::Draw);
        lists.record(StateOp::MultMatrix(Mat4::from_scale(Vec3::splat(2.0))));
        lists.record(StateOp::Draw);
        lists.end();
        let st = GlState::default();
        let d = lists.draw_state(&[1], &st);
        let first = d.first.expect("draws");
        assert!(d.uniform, "a matrix change does not change the shading conditions");
        assert!(first.transform.normalize);
        assert_eq!(first.lighting.color_material_mode, gl::DIFFUSE);
        assert!(!st.transform.normalize, "the real state is not touched");
        // A list that turns lighting off between draws cannot be shaded with one binding.
        lists.begin(2);
        lists.record(StateOp::Enable(gl::LIGHTING, true));
        lists.record(StateOp::Draw);
        lists.record(StateOp::Enable(gl::LIGHTING, false));
        lists.record(StateOp::Draw);
        lists.end();
        assert!(!lists.draw_state(&[2], &st).uniform);
        // Nested: the draw inside list 1 sees what list 3 set before calling it.
        lists.begin(3);
        lists.record(StateOp::Enable(gl::LIGHTING, true));
        lists.record(StateOp::CallList(1));
        lists.end();
        let d = lists.draw_state(&[3], &st);
        assert!(d.first.expect("draws").lighting.enabled && d.uniform);
        assert!(lists.draw_state(&[99], &st).first.is_none());
    }

    #[test]
    fn push_attrib_inside_a_list_is_replayed_in_order() {
        let mut lists = DisplayLists::default();
        lists.begin(7);
        lists.record(StateOp::PushAttrib(gl::LIGHTING_BIT));
        lists.record(StateOp::Enable(gl::LIGHT0 + 1, true));
        lists.record(StateOp::Material(gl::FRONT, gl::DIFFUSE, [0.0, 1.0, 0.0, 1.0], 4));
        lists.record(StateOp::PopAttrib);
        lists.record(StateOp::Enable(gl::LIGHT0 + 2, true));
        lists.end();
        let mut st = GlState::default();
        lists.call(7, &mut st);
        assert!(!st.lighting.lights[1].enabled, "undone by the list's own glPopAttrib");
        assert_eq!(st.lighting.materials[0].diffuse, Vec4::new(0.8, 0.8, 0.8, 1.0));
        assert!(st.lighting.lights[2].enabled, "after the pop: kept");
        assert_eq!(st.attrib_depth(), 0);
    }

    #[test]
    fn call_lists_names_every_type() {
        let base = 100;
        assert_eq!(call_lists_names(2, gl::BYTE, &[0xff, 2], base), vec![99, 102]);
        assert_eq!(call_lists_names(2, gl::UNSIGNED_BYTE, &[0xff, 2], base), vec![355, 102]);
        assert_eq!(call_lists_names(1, gl::UNSIGNED_SHORT, &7u16.to_ne_bytes(), base), vec![107]);
        assert_eq!(call_lists_names(1, gl::SHORT, &(-7i16).to_ne_bytes(), base), vec![93]);
        assert_eq!(call_lists_names(1, gl::INT, &5i32.to_ne_bytes(), 0), vec![5]);
        assert_eq!(call_lists_names(1, gl::UNSIGNED_INT, &5u32.to_ne_bytes(), 0), vec![5]);
        assert_eq!(call_lists_names(1, gl::FLOAT, &5.0f32.to_ne_bytes(), 0), vec![5]);
        assert_eq!(call_lists_names(1, gl::GL_2_BYTES, &[1, 2], 0), vec![258]);
        assert_eq!(call_lists_names(1, gl::GL_3_BYTES, &[1, 2, 3], 0), vec![0x010203]);
        assert_eq!(call_lists_names(1, gl::GL_4_BYTES, &[0, 1, 2, 3], 0), vec![0x010203]);
        assert!(call_lists_names(3, 0x9999, &[0; 12], 0).is_empty());
        assert_eq!(call_lists_bytes(3, gl::GL_3_BYTES), 9);
    }

    /// A run of lists none of which holds an op is answered without looking at its names; the
    /// count of lists holding ops follows replacement and both ways of deleting, so a list
    /// that draws is always walked.
    #[test]
    fn runs_of_empty_lists_and_the_count_of_lists_with_ops() {
        let st = GlState::default();
        let mut lists = DisplayLists::default();
        let draws = |lists: &DisplayLists, names: &[u32]| lists.run(names.iter().copied(), &st).first.is_some();
        compile(&mut lists, 1, &[]);
        assert!(!draws(&lists, &[1, 1, 7]));
        compile(&mut lists, 2, &[StateOp::Draw]);
        assert!(draws(&lists, &[1, 2]));
        compile(&mut lists, 2, &[]); // replaced by an empty list
        assert!(!draws(&lists, &[2]));
        compile(&mut lists, 3, &[StateOp::Normal(Vec3::X), StateOp::Draw]);
        compile(&mut lists, 3, &[StateOp::Draw]); // replaced by another that draws
        assert!(draws(&lists, &[3]));
        lists.delete(3, 1); // one by one
        assert!(!draws(&lists, &[3]) && lists.nonempty == 0);
        compile(&mut lists, 4, &[StateOp::Draw]);
        compile(&mut lists, 5, &[StateOp::Draw]);
        lists.delete(0, 100); // a range wider than the lists: retained
        assert_eq!(lists.nonempty, 0);
        compile(&mut lists, 6, &[StateOp::Normal(Vec3::Y)]);
        let r = lists.run([1, 6], &st);
        assert_eq!(r.after.expect("walked").normal, Vec3::Y, "a list with ops is walked");
    }

    /// A list called again right after itself is skipped only where that second call changes
    /// nothing the walk follows: a list of current attributes and draws gives, over a long
    /// run of itself, the state replaying every call gives; a list that changes the key after
    /// its draw is walked again, and the second draw's key seen.
    #[test]
    fn repeated_lists_skipped_only_where_a_repeat_changes_nothing() {
        let mut lists = DisplayLists::default();
        let mut st = GlState::default();
        st.set_enabled(gl::LIGHTING, true);
        st.set_enabled(gl::COLOR_MATERIAL, true);
        let attrs = [
            StateOp::Color(Vec4::new(0.2, 0.4, 0.6, 1.0)),
            StateOp::Draw,
            StateOp::Normal(Vec3::Z),
            StateOp::TexCoord(Vec4::new(0.5, 0.0, 0.0, 1.0)),
            StateOp::NoFixedInk,
        ];
        assert!(attrs.iter().all(StateOp::repeats_as_nothing));
        compile(&mut lists, 1, &attrs);
        compile(&mut lists, 2, &[StateOp::Draw, StateOp::Enable(gl::NORMALIZE, true)]);
        compile(&mut lists, 3, &[StateOp::Draw, StateOp::MultMatrix(Mat4::from_translation(Vec3::X))]);
        let names: Vec<u32> = [1; 50].into_iter().chain([3; 7]).chain([1; 3]).collect();
        let r = lists.run(names.iter().copied(), &st);
        let mut replayed = st.clone();
        names.iter().for_each(|&n| lists.call(n, &mut replayed));
        let after = r.after.expect("uniform");
        assert!(r.uniform);
        assert_eq!(after.color, replayed.color);
        assert_eq!(after.normal, replayed.normal);
        assert_eq!(after.texcoord, replayed.texcoord);
        assert_eq!(after.lighting.materials[0].diffuse, replayed.lighting.materials[0].diffuse);
        assert_eq!(after.modelview.top(), replayed.modelview.top(), "list 3 moves on every call");
        assert!(!StateOp::Enable(gl::NORMALIZE, true).repeats_as_nothing());
        assert!(!lists.run([2, 2], &st).uniform, "the second call's draw sees GL_NORMALIZE");
        assert!(lists.run([2], &st).uniform);
    }

    /// A run walked in one pass gives the state replaying each list gives, sees the draws'
    /// uniformity across lists (also when the key changes in a list repeated from the one
    /// before), and its first state is that of the first draw.
    #[test]
    fn run_of_lists_in_one_pass() {
        let mut lists = DisplayLists::default();
        lists.begin(1); // draws, moves
        lists.record(StateOp::Draw);
        lists.record(StateOp::Normal(Vec3::Y));
        lists.record(StateOp::MultMatrix(Mat4::from_translation(Vec3::X)));
        lists.end();
        lists.begin(2); // sets a material only
        lists.record(StateOp::Material(gl::FRONT, gl::DIFFUSE, [1.0, 0.0, 0.0, 1.0], 4));
        lists.end();
        lists.begin(3); // toggles GL_NORMALIZE, then draws
        lists.record(StateOp::Enable(gl::NORMALIZE, true));
        lists.record(StateOp::Draw);
        lists.record(StateOp::Enable(gl::NORMALIZE, false));
        lists.end();
        let mut st = GlState::default();
        st.set_enabled(gl::LIGHTING, true);
        let names = [2, 1, 1, 2, 1, 99, 1];
        let r = lists.run(names, &st);
        assert!(r.uniform);
        let mut replayed = st.clone();
        for n in names {
            lists.call(n, &mut replayed);
        }
        let after = r.after.expect("walked through");
        assert_eq!(after.modelview.top(), replayed.modelview.top());
        assert_eq!(after.normal, Vec3::Y);
        assert_eq!(after.lighting.materials[0].diffuse, replayed.lighting.materials[0].diffuse);
        assert_eq!(r.first.expect("draws").lighting.materials[0].diffuse, Vec4::new(1.0, 0.0, 0.0, 1.0));
        assert!(!lists.run([1, 1, 3, 1], &st).uniform, "list 3's draw sees GL_NORMALIZE");
        assert!(lists.run([3, 3], &st).uniform, "both draws see GL_NORMALIZE");
        // Lights and materials set before the first draw are in `first`; after it, the draws
        // do not all see `first`'s.
        assert!(!r.lights_fixed, "list 2's material after list 1's draw");
        assert!(lists.run([2, 1, 1], &st).lights_fixed, "the material before any draw");
        assert!(lists.run([1, 3, 1], &st).lights_fixed, "GL_NORMALIZE is not lighting");
        lists.begin(4); // calls list 2
        lists.record(StateOp::CallList(2));
        lists.end();
        assert!(!lists.run([1, 4], &st).lights_fixed, "a material in a list called by a list");
        lists.begin(5);
        lists.record(StateOp::Light(gl::LIGHT0, gl::POSITION, [0.0, 1.0, 0.0, 0.0], 4));
        lists.end();
        assert!(!lists.run([1, 5, 1], &st).lights_fixed, "a light after a draw");
        let none = lists.run([2, 99], &st);
        assert!(none.first.is_none() && none.uniform && none.after.is_some());
        let names = ListNames::new(3, gl::UNSIGNED_BYTE, &[1, 2, 3, 4], 10).expect("known type");
        assert_eq!((names.len(), names.iter().collect::<Vec<_>>()), (3, vec![11, 12, 13]));
        assert!(ListNames::new(1, 0x9999, &[0; 4], 0).is_none());
    }

    /// Every glCallLists type decodes as spec 5.4 has it: signed types sign-extended, floats
    /// truncated, the n_BYTES types big-endian, the base added modulo 2^32.
    #[test]
    fn call_lists_names_of_every_type() {
        let base = 10u32;
        let names =
            |ty, bytes: &[u8], n| ListNames::new(n, ty, bytes, base).expect("known type").iter().collect::<Vec<_>>();
        assert_eq!(names(gl::BYTE, &[0xff, 3], 2), vec![9, 13]);
        assert_eq!(names(gl::UNSIGNED_BYTE, &[0xff, 3], 2), vec![265, 13]);
        assert_eq!(names(gl::SHORT, &(-20i16).to_ne_bytes(), 1), vec![10u32.wrapping_sub(20)]);
        assert_eq!(names(gl::UNSIGNED_SHORT, &40000u16.to_ne_bytes(), 1), vec![40010]);
        assert_eq!(names(gl::INT, &(-3i32).to_ne_bytes(), 1), vec![7]);
        assert_eq!(names(gl::UNSIGNED_INT, &u32::MAX.to_ne_bytes(), 1), vec![9]);
        assert_eq!(names(gl::FLOAT, &3.7f32.to_ne_bytes(), 1), vec![13]);
        assert_eq!(names(gl::FLOAT, &(-3.7f32).to_ne_bytes(), 1), vec![7]);
        assert_eq!(names(gl::GL_2_BYTES, &[1, 2], 1), vec![10 + 258]);
        assert_eq!(names(gl::GL_3_BYTES, &[1, 0, 2], 1), vec![10 + 65538]);
        assert_eq!(names(gl::GL_4_BYTES, &[0, 0, 1, 0], 1), vec![10 + 256]);
        // At most n, and no partial name.
        assert_eq!(names(gl::UNSIGNED_SHORT, &[1, 0, 2, 0, 3], 5).len(), 2);
    }

    /// A glCallLists compiled into a list names its lists with the list base current when
    /// the list runs (spec 5.4), not the one at compile time: replay, the one-pass walk and
    /// the self-call check all resolve it then, a glListBase inside the list included.
    #[test]
    fn call_lists_in_a_list_use_the_base_at_execution() {
        let mut lists = DisplayLists::default();
        lists.begin(10); // lights
        lists.record(StateOp::Enable(gl::LIGHTING, true));
        lists.record(StateOp::Draw);
        lists.end();
        lists.begin(20); // darkens
        lists.record(StateOp::Enable(gl::LIGHTING, false));
        lists.record(StateOp::Draw);
        lists.end();
        lists.begin(1); // glCallLists(1, .., {0})
        lists.record(StateOp::CallListOffset(0));
        lists.end();
        let names = ListNames::new(1, gl::UNSIGNED_BYTE, &[5], 7).expect("known type");
        assert_eq!(names.offsets().expect("glCallLists").collect::<Vec<_>>(), vec![5]);
        assert!(ListNames::single(&3u32.to_ne_bytes()).offsets().is_none());
        for (base, lit) in [(10, true), (20, false)] {
            let mut st = GlState::default();
            st.list_base = base;
            let r = lists.run([1], &st);
            assert_eq!(r.first.expect("draws").lighting.enabled, lit, "walk, base {base}");
            let mut replayed = st.clone();
            lists.call(1, &mut replayed);
            assert_eq!(replayed.lighting.enabled, lit, "replay, base {base}");
        }
        lists.begin(2); // glListBase(0) then glCallLists({2}): itself
        lists.record(StateOp::ListBase(0));
        lists.record(StateOp::CallListOffset(2));
        lists.end();
        assert!(!lists.calls_itself(1, 10) && lists.calls_itself(1, 1), "resolved with the base given");
        assert!(lists.calls_itself(2, 50), "a base set inside: conservatively yes");
        let mut st = GlState::default();
        st.list_base = 50;
        lists.call(2, &mut st); // bounded, with the base the list itself sets
        assert_eq!(st.list_base, 0);
    }

    #[test]
    fn a_material_inside_a_primitive_is_seen_through_nesting() {
        let mut lists = DisplayLists::default();
        lists.begin(1); // a primitive that switches material inside
        lists.record(StateOp::Draw);
        lists.record(StateOp::Material(gl::FRONT, gl::DIFFUSE, [0.0, 0.0, 1.0, 1.0], 4));
        lists.record(StateOp::MaterialInPrimitive);
        lists.end();
        lists.begin(2); // calls it
        lists.record(StateOp::CallList(1));
        lists.end();
        lists.begin(3); // a material outside its primitive
        lists.record(StateOp::Material(gl::FRONT, gl::DIFFUSE, [0.0, 0.0, 1.0, 1.0], 4));
        lists.record(StateOp::Draw);
        lists.end();
        let mut st = GlState::default();
        st.set_enabled(gl::LIGHTING, true);
        for (names, want) in [(&[1][..], true), (&[2], true), (&[3], false), (&[3, 2], true), (&[99], false)] {
            let r = lists.run(names.iter().copied(), &st);
            assert_eq!(r.vertex_material, want, "{names:?}");
            assert!(r.uniform, "materials never change the shading key");
        }
        let mut replayed = st.clone();
        lists.call(2, &mut replayed);
        assert_eq!(replayed.lighting.materials[0].diffuse, Vec4::new(0.0, 0.0, 1.0, 1.0), "the marker is no state");
    }
}
