//! The drawing side of a context: asks the plan (`celgl::plan`) what to do with each lit draw
//! and hands it to the executor of the chosen path, one file each:
//! - `split.rs`: immediate mode cut into bands on the CPU, batched (the default for
//!   immediate mode);
//! - `cpu.rs`: immediate mode with a ramp coordinate per vertex (the seed's path);
//! - `program.rs`: the toon GLSL program around lists, arrays and per-pixel immediate mode.
//!
//! `scope.rs` holds the guards that put back whatever an executor changes. The ramp is built
//! once, from the settings, and handed to the executors that use it.

pub(crate) mod cpu;
pub mod crease;
pub mod ink;
pub mod program;
pub mod scope;
pub mod screen;
pub mod split;

use crate::config;
use crate::gpu::Gpu;
use celgl::plan::{self, Decision, DrawKind, Driver, Pass, PassReason, Path, Plan, PlanSettings, Stock};
use celgl::ramp::Ramp;
use celgl::shading::TexTarget;
use celgl::state::GlState;
use celgl::toon::{Lights, NormalTransform};
use glam::{Mat4, Vec3, Vec4};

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
    /// Draws outlined (an ink pass drawn; split primitives counted as they are outlined).
    pub inked: u64,
    /// Lit draws passed through as stock, with the reason.
    pub passed: Vec<(&'static str, u64)>,
    /// Unlit draws made with the program's own GLSL program (it may light them itself): left
    /// as they are, counted so that a report of nothing shaded says why.
    pub own_shaders: u64,
    /// Toon programs bound afresh (`Gpu::binds`; filled in by `crate::context::counts`).
    pub program_binds: u64,
}

impl Stats {
    /// Adds another context's counts.
    pub fn add(&mut self, o: &Stats) {
        self.immediate_cpu += o.immediate_cpu;
        self.immediate_split += o.immediate_split;
        self.immediate_shader += o.immediate_shader;
        self.lists += o.lists;
        self.arrays += o.arrays;
        self.inked += o.inked;
        self.own_shaders += o.own_shaders;
        self.program_binds += o.program_binds;
        for &(why, n) in &o.passed {
            match self.passed.iter_mut().find(|(w, _)| *w == why) {
                Some((_, k)) => *k += n,
                None => self.passed.push((why, n)),
            }
        }
    }

    fn pass(&mut self, why: &'static str) {
        match self.passed.iter_mut().find(|(w, _)| *w == why) {
            Some((_, n)) => *n += 1,
            None => self.passed.push((why, 1)),
        }
    }
}

/// What the plan gets of the settings: with cel-shading toggled off, mode=off (every draw
/// as stock, the model still following).
fn plan_settings(s: &celgl::settings::Settings) -> PlanSettings {
    let mut p = PlanSettings::from(s);
    if !config::shading() {
        p.mode = celgl::settings::Mode::Off;
    }
    p
}

/// The primitive in progress between glBegin and glEnd.
enum Active {
    Cpu(Box<cpu::Prim>),
    Program(program::Binding),
    Split(Box<split::Prim>),
}

/// The drawing side of a context.
pub struct Draw {
    /// Set by the list and array hooks just before `program_begin*`: the draw's own normals
    /// (the list's, `DisplayLists::plain`; the array's, read) are plain, so the lean variant
    /// may shade it where the state is plain too (`program::variant_of`). Taken (reset) by
    /// the next binding, so a draw nobody vouched for keeps the robust variant.
    pub source_plain: bool,
    /// Set by the list hooks beside `source_plain`: no op of the lists changes the lights,
    /// light model or material after their first draw (`ListRun::lights_fixed`,
    /// `Summary::lights_fixed`), so the program may take them from the model's uniforms.
    /// Taken by the next binding likewise.
    pub source_lights_fixed: bool,
    /// A glColor reached the driver outside a primitive under GL_COLOR_MATERIAL since the
    /// driver last began one. Mesa copies such a colour into the material only at its next
    /// vertex flush (a glBegin, a query of it), under the colour-material mode then current;
    /// a split primitive never reaches the driver, so a glColorMaterial after it would take
    /// the colour under the new mode where stock took it under the old (`begin` asks the
    /// driver for the current colour instead, which flushes it).
    pub color_unflushed: bool,
    settings: PlanSettings,
    /// The settings generation these settings, the ramp and the GPU objects were made for
    /// (see `config::generation`).
    generation: u32,
    fault: Option<u64>,
    ramp: Ramp,
    gpu: Option<Gpu>,
    gpu_failed: bool,
    active: Option<Active>,
    /// The program bound around a list or array draw, between `program_begin` and
    /// `program_end`.
    bound: Option<program::Binding>,
    /// The outline width, colour and method (`outline`, `outline-color`, `outline-method`);
    /// width 0: none.
    outline: (u32, [u8; 3], celgl::settings::OutlineMethod),
    /// The plan of the list or array draw in progress has an ink pass.
    ink_after: bool,
    /// The list or array draw in progress is drawn stock and may get the fixed-function
    /// outline ([`Draw::fixed_ink_again`], `celgl::plan::fixed_ink`).
    fixed_ink_after: bool,
    /// The list run in progress switches programs inside itself (`program_begin_switched`):
    /// what is bound after it is not the binding's variant, so it is not kept.
    switched: bool,
    /// The vertices of the immediate-mode primitive in progress on the program or CPU path,
    /// kept for its ink pass (None: it gets none).
    ink_verts: Option<(u32, Vec<[f32; 4]>)>,
    /// The binding of the last program draw, kept for the next one (see `program::Kept`).
    kept: Option<program::Kept>,
    cpu: cpu::CpuPath,
    split: split::SplitPath,
    /// Log lines said once.
    said: crate::lists::FxHashSet<&'static str>,
    /// The address and length of the line said last: a plan's note comes with every draw of
    /// its kind, and is found again without hashing it.
    last_said: (usize, usize),
    /// Vertices shaded on the CPU paths so far (for the `fault` test knob).
    vertices: u64,
    /// The program is between glBegin and glEnd (see `crate::begin_end`).
    inside: crate::begin_end::Inside,
    /// The program's vertices of the split primitive in progress, as it gave them, for
    /// handing the primitive to the driver (`hand_over`, `abandon`). Bounded: cleared each
    /// time it holds a chunk (`PrimStream::CHUNK`), about when the split path draws the
    /// primitive's completed part, so a handed-over primitive longer than that keeps what was
    /// drawn and gives the driver only the vertices since (a strip or fan loses the triangles
    /// that join the two).
    given: Vec<Given>,
    /// The window pixels per vertex of this split primitive's first chunk of `given`, taken
    /// where auto measures as the chunk was dropped: a primitive too long to keep whole is
    /// measured by its first chunk (`Draw::pixels_per_vertex`).
    first_chunk_ppv: Option<f32>,
    /// What happened so far.
    pub stats: Stats,
    /// What the program draws with (for `report=`).
    pub census: crate::census::Census,
    /// Under mode=auto: long immediate-mode primitives to the toon program, short ones split.
    imm: ImmChoice,
    /// Vertices of the split primitive in progress.
    prim_vertices: u32,
    /// The program has called glMaterial between glBegin and glEnd (outside a list being
    /// compiled) on this context: from then on its immediate-mode program draws read the
    /// material per vertex. Until then they take the lean variant, whose colours are per draw.
    materials_in_primitives: bool,
    /// Under colour material, the program has changed the colour after a primitive's first
    /// vertex (or made vertices celgl does not see inside one: glArrayElement, evaluators,
    /// glCallList) on this context: from then on its immediate-mode program draws interpolate
    /// the band colours. Until then auto's measured runs take them flat
    /// (`Variant::colours_between`).
    colours_in_primitives: bool,
    /// The primitive being planned is one mode=auto sends to the program after measuring a long
    /// split one (which would have seen a glMaterial inside it).
    measured_run: bool,
    /// This primitive's vertex attributes go straight to the driver (`slots::direct_attributes`):
    /// the model's current attributes are read back at its glEnd (`Draw::take_direct_ended`).
    direct: bool,
    /// A direct primitive just ended: the caller reads the current attributes back.
    direct_ended: bool,
    /// The last immediate-mode primitive the toon program drew through the whole plan, for
    /// the next: while nothing it was planned from has changed, the next binds nothing and
    /// plans nothing (`Draw::begin`'s fast lane).
    imm_program: Option<ImmProgram>,
    /// The mode of the split primitive in progress (for `Draw::pixels_per_vertex`).
    prim_mode: u32,
    /// The positions of a program primitive auto samples (`ImmChoice::sample_now`).
    sample: Option<Vec<[f32; 4]>>,
    /// `GlState::material_serial` at the last program primitive auto chose for its few pixels.
    material_seen: u64,
    /// `GlState::material_serial` when the toon program's material attributes
    /// (`MATERIAL_ATTRIBS`) were last made equal to the model's material; None: not known to
    /// be. A kept vertex-material binding's next primitive sets them only where they differ
    /// from this, and a glMaterial between primitives sets just the attribute it changes.
    attrs_at: Option<u64>,
    /// The material properties (`shader::material_attr_bits`) glMaterial changed outside a
    /// primitive since the last primitive this side began.
    material_props: u8,
    /// Those that changed between program primitives once they took the material per vertex
    /// (`ImmChoice::materials_between`): the ones a `between` variant reads from attributes
    /// (`Variant::material_attrs`); the others the driver gives as at the binding.
    between_props: u8,
    /// Screen outlines (`outline-method=screen`).
    screen: screen::ScreenInk,
    /// A buffer's normals copied out at an array draw (`Draw::buffer_scratch`), kept at its
    /// largest length so that a copy fills it without clearing it first.
    normal_scratch: Vec<u32>,
    /// `crease=DEG`.
    crease_deg: Option<f32>,
    /// `smooth-angle=DEG` (`Path::Smooth`).
    smooth_angle: f32,
    /// The crease program for a colour (None inside: it failed), with its lift uniform.
    crease_program: Option<crease::Built>,
    /// The primitives of the list being compiled, for its creases.
    crease_rec: Option<crease::CreaseRec>,
}

/// What the glBegin lane may do (see [`Draw::lane`]): glBegin of `mode`, `budget` times at
/// most, while the settings generation is `generation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lane {
    pub mode: u32,
    pub budget: u32,
    pub generation: u32,
}

/// What an immediate-mode program primitive was planned from ([`Draw::imm_program`]): the
/// model's serial (`GlState::serial`: every op that may change the plan or the variant), the
/// settings generation, the mode, auto's choice and whether glMaterial came inside a
/// primitive, and the binding it made.
#[derive(Clone, Copy, PartialEq)]
struct ImmProgram {
    serial: u64,
    generation: u32,
    mode: u32,
    program_first: bool,
    materials_in_primitives: bool,
    colours_in_primitives: bool,
    /// Its band colours travelled as varyings (`ImmChoice::fill`).
    fill: bool,
    /// The binding it made (`program::Binding::id`), kept after it for the next.
    binding: u64,
}

/// How mode=auto draws immediate mode, from what it measures: split primitives are counted, and
/// after one of at least [`ImmChoice::LONG`] vertices, or one covering fewer than
/// [`ImmChoice::FILL_PX`] window pixels per vertex, the next [`ImmChoice::RUN`] primitives take
/// the toon program (their vertices go to the driver untouched, uncounted), then one is split
/// and measured again. The program costs no CPU work per vertex (and with the binding kept and
/// the plan unchanged, none per primitive: `Draw::begin`'s fast lane); splitting costs about
/// 1000 instructions a vertex on the CPU but fills its flat pieces about 12 instructions a
/// pixel cheaper on llvmpipe, so it pays from about 80 pixels a vertex (the fill-bound scene;
/// measured in the benchmark: README, Measured).
#[derive(Default)]
struct ImmChoice {
    /// Primitives left to the program before one is split and measured again (after a long
    /// one: its vertices went to the driver unseen).
    program_left: u32,
    /// The program draws short primitives that cover few pixels: each [`ImmChoice::SAMPLE`]th
    /// one's vertices are looked at (`Draw::sample`), and one covering more goes back to split.
    small: bool,
    /// Program primitives until the next sampled one.
    sample_in: u32,
    /// The last measured primitive was long: its successors may send their attributes
    /// straight to the driver (`Draw::direct`).
    long: bool,
    /// A glMaterial came between program primitives: from then on they take the material
    /// per vertex (`Variant::vertex_material`).
    materials_between: bool,
    /// Split primitives until the next is measured for its pixels (after a fill-bound one:
    /// the viewport query and the area cost about 700 instructions a primitive).
    measure_in: u32,
    /// The state of [`ImmChoice::stride`]'s sequence.
    strides: u32,
    /// Measures in a row (up to [`ImmChoice::MAX_CALM`]) that found short primitives and
    /// kept the choice as it was: each doubles the stride between samples. A sample ends the
    /// glBegin lane (`Draw::lane`'s budget) and the lane's restart costs about 8000
    /// instructions (its first primitives through the hooks, the attribute slots switched
    /// twice, the fold): at one sample in 64, 0.6 M of the per-triangle scene's 20 M a frame.
    calm: u32,
    /// The running average of the window pixels a vertex of the measured short primitives
    /// (each new measure weighs a sixteenth), None before the first.
    pixels: Option<f32>,
    /// That average reached [`ImmChoice::COLOURS_PX`] (and has not fallen below a quarter
    /// of it since): the program's band colours travel as varyings (`Variant::fill`).
    fill: bool,
    /// The last long primitive, measured (whole below a split chunk, by its first chunk
    /// above), covered at least [`ImmChoice::LONG_COLOURS_PX`] window pixels a vertex: the run
    /// of program primitives after it takes the colours as varyings too (llvmpipe loads a
    /// uniform colour per fragment dearer than a flat varying).
    long_fill: bool,
}

impl ImmChoice {
    const LONG: u32 = 256;
    const RUN: u32 = 64;
    const SAMPLE: u32 = 64;
    /// At most 16 times [`ImmChoice::SAMPLE`] between samples while the choice holds.
    const MAX_CALM: u32 = 4;
    /// At most 8 times while glMaterials come between the program's primitives: a sample is
    /// also where the driver gets the materials kept from it (`context::materials_in`), and
    /// a longer run made llvmpipe's process slower though it ran fewer instructions (the
    /// material scene, 40 frames under `/usr/bin/time`: 0.57 s and 153k page faults at 16
    /// times, 0.36 s and 43k at 8, 0.39 s and 47k at 1; stock 0.48 s and 123k).
    const MAX_CALM_MATERIALS: u32 = 3;
    /// Below this many window pixels per vertex a primitive is vertex-bound.
    const FILL_PX: f32 = 80.0;
    /// From this many window pixels per vertex (a running average over the measured short
    /// primitives) the toon program's band colours travel as varyings rather than being
    /// computed per fragment (`Variant::fill`); back below a quarter of it, per fragment
    /// again. Each change binds another program (about 240k instructions on llvmpipe, the
    /// fragment work of some 1500 blocks), so the average is slow (a new measure weighs a
    /// sixteenth) and the band wide: a sphere's tiny polar triangles, drawn in a run, do not
    /// flip it twice a frame.
    /// Measured on llvmpipe (callgrind; README, Measured): the varyings cost about 31
    /// instructions a vertex (a 160k-vertex primitive at 64x64: +4.9 M), computing the colours
    /// per fragment about 166 a block of 4x4 pixels the fragment shader runs on (5040
    /// one-triangle primitives, 15764 blocks: +2.6 M). A triangle covering a pixel runs at
    /// least one block, so at 1 pixel a vertex (3 for an independent triangle, 1 for a strip's)
    /// the saving of at least 166 exceeds the cost of 93 or 31.
    const COLOURS_PX: f32 = 1.0;
    /// The same for the run after a long primitive ([`ImmChoice::long_fill`]), as
    /// `celgl::split::pixels_per_vertex` counts them (back faces too: about twice the
    /// pixels a closed mesh covers). The accuracy sphere at 256x256 (`BENCH_LAT`,
    /// `BENCH_LON`; bench.c), colours per fragment against as flat varyings: 8x16 (107 a
    /// vertex) 5.52 -> 4.68 M instructions a frame (stock 4.71 M), 16x32 (25) 9.91 -> 8.85 M,
    /// and faster in time; 32x64 (6) 17.44 -> 16.13 M but slower in time (median frames about
    /// 1.7 against 3.3 ms, stock 2.3-3.4 ms): llvmpipe runs the vertex shader, which the
    /// varyings make dearer, in the drawing thread and the fragments on its rasteriser
    /// threads; 24x48 (11) and 20x40 (16) read the same within the noise.
    const LONG_COLOURS_PX: f32 = 16.0;

    /// The primitives until the next sample: [`ImmChoice::SAMPLE`] on average times 2^calm,
    /// varied (a fixed-seed linear congruential sequence) so that a mesh drawn in rings of a
    /// multiple of it is not always sampled at the same place (a sphere's silhouette, where
    /// its triangles cover nothing).
    fn stride(&mut self) -> u32 {
        self.strides = self.strides.wrapping_mul(1_103_515_245).wrapping_add(12_345);
        (Self::SAMPLE / 2 + (self.strides >> 16) % Self::SAMPLE) << self.calm
    }

    /// Whether this program primitive's colours travel as varyings: a short one (not one of
    /// the run after a long primitive) after a measured one that covered many pixels a vertex.
    fn fill_now(&self) -> bool {
        if self.program_left > 0 {
            self.long_fill
        } else {
            self.small && self.fill
        }
    }

    fn take_program(&mut self) -> bool {
        let p = self.program_left > 0 || self.small;
        self.program_left = self.program_left.saturating_sub(1);
        p
    }

    /// Whether this short split primitive is to be measured for its pixels.
    fn measure_now(&mut self) -> bool {
        if self.measure_in > 0 {
            self.measure_in -= 1;
            return false;
        }
        true
    }

    /// Whether this program primitive's vertices are to be sampled.
    fn sample_now(&mut self) -> bool {
        if !self.small || self.program_left > 0 {
            return false;
        }
        self.sample_in = self.sample_in.saturating_sub(1);
        if self.sample_in == 0 {
            self.sample_in = self.stride();
            return true;
        }
        false
    }

    /// A split primitive of `vertices` ended, covering `pixels_per_vertex` (None: not
    /// measured), or (`sampled`) a program primitive sampled.
    fn measured(&mut self, vertices: u32, pixels_per_vertex: Option<f32>) {
        self.long = vertices >= Self::LONG;
        if self.long {
            self.long_fill = pixels_per_vertex.is_some_and(|p| p >= Self::LONG_COLOURS_PX);
            self.program_left = Self::RUN;
            self.small = false;
            self.calm = 0;
        } else if let Some(p) = pixels_per_vertex {
            let was = (self.small, self.fill);
            self.small = p < Self::FILL_PX;
            let avg = self.pixels.map_or(p, |a| a + (p - a) / 16.0);
            self.pixels = Some(avg);
            self.fill = avg >= Self::COLOURS_PX * if self.fill { 0.25 } else { 1.0 };
            let held = self.small && was == (self.small, self.fill);
            let most = if self.materials_between { Self::MAX_CALM_MATERIALS } else { Self::MAX_CALM };
            self.calm = if held { (self.calm + 1).min(most) } else { 0 };
            self.sample_in = self.stride();
            if !self.small {
                self.measure_in = Self::SAMPLE;
            }
        }
    }
}

/// [`celgl::split::pixels_per_vertex`] of a primitive of `mode` with the vertices `v`, under
/// the model's matrices and the driver's viewport.
fn window_pixels_per_vertex(st: &GlState, mode: u32, n: usize, v: impl Fn(usize) -> [f32; 4]) -> Option<f32> {
    let mut vp = [0i32; 4];
    crate::real::call!(glGetIntegerv(celgl::gl::VIEWPORT, vp.as_mut_ptr()));
    let mvp = st.projection.top() * st.modelview.top();
    Some(celgl::split::pixels_per_vertex(mode, n, v, &mvp, [vp[2] as f32, vp[3] as f32]))
}

/// A split primitive's `given` is full: dropped, its first chunk measured where auto chooses
/// (`Draw::first_chunk_ppv`; `vertices` counts the one about to be kept).
#[cold]
fn chunk_dropped(given: &mut Vec<Given>, first: &mut Option<f32>, auto: bool, st: &GlState, mode: u32, vertices: u32) {
    if auto && given.len() as u32 == vertices.saturating_sub(1) {
        *first = window_pixels_per_vertex(st, mode, given.len(), |i| given[i].v);
    }
    given.clear();
}

impl Draw {
    /// A context's drawing side before its first lit primitive, with the process's settings.
    pub fn new() -> Draw {
        let s = config::settings();
        let generation = config::generation();
        let ramp = Ramp::from_settings(s);
        Draw {
            source_plain: false,
            source_lights_fixed: false,
            color_unflushed: false,
            settings: plan_settings(s),
            generation,
            fault: s.fault,
            split: split::SplitPath::new(&ramp),
            ramp,
            gpu: None,
            gpu_failed: false,
            active: None,
            bound: None,
            outline: (s.outline, s.outline_color, s.outline_method),
            ink_after: false,
            fixed_ink_after: false,
            switched: false,
            ink_verts: None,
            kept: None,
            cpu: cpu::CpuPath::default(),
            said: Default::default(),
            last_said: (0, 0),
            vertices: 0,
            inside: Default::default(),
            given: Vec::new(),
            first_chunk_ppv: None,
            stats: Stats::default(),
            census: Default::default(),
            imm: ImmChoice::default(),
            prim_vertices: 0,
            materials_in_primitives: false,
            colours_in_primitives: false,
            measured_run: false,
            direct: false,
            direct_ended: false,
            imm_program: None,
            prim_mode: 0,
            sample: None,
            material_seen: 0,
            attrs_at: None,
            material_props: 0,
            between_props: 0,
            screen: Default::default(),
            normal_scratch: Vec::new(),
            crease_deg: s.crease,
            smooth_angle: s.smooth_angle,
            crease_program: None,
            crease_rec: None,
        }
    }

    /// Whether celgl supplies the colours of the primitive in progress (glColor calls are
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

    /// Whether a shaded primitive in progress needs its vertices (the split and CPU paths
    /// record or colour them; the program path's go to the driver untouched).
    pub fn takes_vertices(&self) -> bool {
        matches!(self.active, Some(Active::Cpu(_) | Active::Split(_)))
            || self.ink_verts.is_some()
            || self.sample.is_some()
            || self.crease_takes_vertices()
    }

    /// Logs a line once per context.
    pub fn say_once(&mut self, line: &'static str) {
        let id = (line.as_ptr() as usize, line.len());
        if id == self.last_said {
            return; // said already
        }
        if self.said.insert(line) {
            config::log(line);
        }
        self.last_said = id;
    }

    /// Counts (and logs once) a lit draw passed through as stock.
    fn pass(&mut self, why: PassReason) {
        let text = why.text();
        self.stats.pass(text);
        if self.said.insert(text) && config::logging() {
            config::log(&format!("passing lit drawing through: {text}"));
        }
    }

    /// Where a buffer's normals may be read at an array draw (`Gpu::host_buffers`): the
    /// scratch space they are copied into; None where they are not read.
    /// `alone`: no other context shares this one's objects, so a buffer may be mapped for the
    /// read (no other thread can draw from it meanwhile); otherwise it is copied.
    pub fn buffer_scratch(&mut self, alone: bool) -> Option<program::BufferRead<'_>> {
        let g = self.gpu.as_ref().filter(|g| g.host_buffers)?;
        Some(program::BufferRead { scratch: &mut self.normal_scratch, map: alone, storage: g.buffer_storage })
    }

    fn gpu(&mut self) -> Option<&mut Gpu> {
        if self.gpu.is_none() && !self.gpu_failed {
            self.gpu = Gpu::new();
            self.gpu_failed = self.gpu.is_none();
        }
        self.gpu.as_mut()
    }

    /// The settings changed (a reload) or shading was toggled: the batch drawn with the old
    /// ramp, then the settings, the ramp and everything made from it (ramp textures, programs)
    /// made again from the new ones, lazily as draws need them.
    fn reconfigure(&mut self, st: &GlState) {
        self.kept = None; // its ramp texture and program may go
        self.cpu.release(st);
        self.split.flush(st);
        self.generation = config::generation();
        let s = config::settings();
        self.settings = plan_settings(s);
        self.fault = s.fault;
        self.outline = (s.outline, s.outline_color, s.outline_method);
        self.crease_deg = s.crease;
        self.smooth_angle = s.smooth_angle;
        let ramp = Ramp::from_settings(s);
        if ramp != self.ramp {
            self.split = split::SplitPath::new(&ramp);
            if let Some(g) = self.gpu.as_mut() {
                g.ramp_changed();
            }
            self.ramp = ramp;
        }
    }

    /// The program binds or deletes a texture name (see `Gpu::program_uses_texture`).
    pub fn program_uses_texture(&mut self, name: u32) {
        if let Some(g) = self.gpu.as_mut() {
            g.program_uses_texture(name);
        }
    }

    /// Whether a texture name is celgl's own (the program's glIsTexture answers false).
    pub fn owns_texture(&self, name: u32) -> bool {
        self.gpu.as_ref().is_some_and(|g| g.owns_texture(name))
    }

    /// The plan for a draw, with its pass-through counted and its note logged.
    fn decide(&mut self, st: &GlState, kind: DrawKind) -> Option<Plan> {
        self.decide_with(st, kind, |s| s)
    }

    /// As `decide`, with the plan's settings for this draw adjusted by `adjust` (taken after a
    /// reload has replaced them).
    fn decide_with(
        &mut self,
        st: &GlState,
        kind: DrawKind,
        adjust: impl FnOnce(PlanSettings) -> PlanSettings,
    ) -> Option<Plan> {
        if self.generation != config::generation() && self.active.is_none() && self.bound.is_none() {
            self.reconfigure(st);
        }
        self.census.note(st, &kind);
        let settings = adjust(self.settings);
        let d = plan::plan(settings, st, kind, ShimFacts { draw: self, st });
        if matches!(d, Decision::Shade(_) | Decision::Stock(Stock::Pass(_))) {
            self.screen_note(st, kind);
        }
        match d {
            Decision::Shade(p) => {
                if let Some(n) = p.note {
                    self.say_once(n);
                }
                Some(p)
            }
            Decision::Stock(Stock::Pass(why)) => {
                self.pass(why);
                None
            }
            // An unlit draw of the program's own shader (hypertorus, klein: their GLSL
            // lights it): said once and counted, as the lit ones are.
            Decision::Stock(Stock::Silent)
                if st.program != 0
                    && !st.lighting.enabled
                    && settings.mode != celgl::settings::Mode::Off
                    && !st.compiling_only() =>
            {
                self.stats.own_shaders += 1;
                self.say_once(PassReason::ProgramShader.text());
                None
            }
            Decision::Stock(_) => None,
        }
    }

    /// Binds the program around a list or array draw the driver evaluates. True when bound:
    /// the caller must call `program_end` after the draw. `st` is the state the draw's
    /// geometry sees (for a list: after what the list sets first). Never between the
    /// program's glBegin and glEnd (a glCallList there): the driver would reject the binding.
    pub fn program_begin(&mut self, st: &GlState, kind: DrawKind) -> bool {
        self.program_begin_then(st, kind, || ())
    }

    /// As `program_begin`, running `before` just before the program is bound (only then).
    pub fn program_begin_then(&mut self, st: &GlState, kind: DrawKind, before: impl FnOnce()) -> bool {
        let plain = std::mem::take(&mut self.source_plain);
        let lights_fixed = std::mem::take(&mut self.source_lights_fixed);
        self.fixed_ink_after = false;
        if self.active.is_some() || self.inside.is_inside() {
            return false;
        }
        self.cpu.release(st); // the draw sees fixed function's state as the program left it
        let p = self.decide(st, kind).filter(|p| matches!(p.path, Path::Program { .. }));
        let Some(p) = p else {
            self.kept = None; // the driver draws this as stock: fixed function
            self.fixed_ink_after = plan::fixed_ink(self.settings, st, kind) && self.gpu().is_some_and(|g| !g.glsl);
            return false;
        };
        before();
        let gpu = self.gpu.as_mut().expect("the plan asked for the driver");
        let model_fixed = lights_fixed || kind == DrawKind::Arrays;
        let lights_fixed = kind == DrawKind::Arrays;
        match program::bind(
            gpu,
            &self.ramp,
            &p,
            st,
            &mut self.kept,
            program::Source { plain, lights_fixed, model_fixed, ..Default::default() },
        ) {
            Ok(b) => {
                self.attrs_bound(&b, st);
                self.bound = Some(b);
                self.ink_after = p.passes.contains(&Pass::Ink);
                match kind {
                    DrawKind::List { .. } => self.stats.lists += 1,
                    _ => self.stats.arrays += 1,
                }
                true
            }
            Err(why) => {
                self.pass(why);
                false
            }
        }
    }

    /// Binds the toon program around a list run whose draws switch shading between them
    /// (`celgl::ops::ListRun::switches`: `first` is the state of the draws before the first
    /// switch, `flat` whether one of them is flat-shaded). Each segment gets its own plan;
    /// where one is shaded, the binding (program and weight ramp) is made for the first shaded
    /// one, the draws before the first switch get theirs (fixed function where they are
    /// stock), and the returned names are what each switch list must bind: a toon program
    /// variant, or 0 (fixed function) for a stock segment. None: the run draws stock (no
    /// segment shaded, a state the program itself drives with its own shader, the plans need
    /// two ramp units or colour modes, or a variant failed). No ink pass: the outline pass
    /// would run the switches again.
    pub fn program_begin_switched(
        &mut self,
        first: &GlState,
        flat: bool,
        segments: &[celgl::ops::SwitchSegment],
    ) -> Option<Vec<u32>> {
        let plain = std::mem::take(&mut self.source_plain);
        if self.active.is_some() || self.inside.is_inside() || self.bound.is_some() {
            return None;
        }
        self.kept = None; // nothing of celgl's bound while variants are built
        self.cpu.release(first); // nothing is kept here: the list's export put it back
        let states = std::iter::once((first, flat)).chain(segments.iter().map(|s| (&s.state, s.flat)));
        let mut plans = Vec::with_capacity(segments.len() + 1);
        for (st, flat) in states {
            if st.program != 0 {
                return None; // the program's own shader: fixed function is not what it set
            }
            let kind = DrawKind::List { uniform: true, flat, vertex_material: false, repeatable: false };
            let p = self.decide(st, kind).filter(|p| matches!(p.path, Path::Program { .. }));
            let v = match &p {
                Some(p) => {
                    Some(program::variant_of(&self.ramp, p, st, program::Source { plain, ..Default::default() }).ok()?)
                }
                None => None,
            };
            plans.push((p, v));
        }
        let outer = plans.iter().position(|(p, _)| p.is_some())?;
        let (unit, two_side) = plans[outer].1.map(|(v, u)| (u, v.back_colours()))?;
        if plans.iter().filter_map(|(_, v)| *v).any(|(v, u)| u != unit || v.back_colours() != two_side) {
            return None;
        }
        let ramp = &self.ramp;
        let gpu = self.gpu.as_mut()?;
        let mut names = Vec::with_capacity(segments.len());
        let mut drains = None;
        for (_, v) in &plans[1..] {
            names.push(match v {
                Some((v, u)) => {
                    let (name, d) = gpu.program_name(ramp, *u, v)?;
                    drains.get_or_insert(d);
                    if drains != Some(d) {
                        return None; // the cache started over: an earlier name may be gone
                    }
                    name
                }
                None => 0,
            });
        }
        let p = plans[outer].0.expect("a shaded plan");
        let st = if outer == 0 { first } else { &segments[outer - 1].state };
        let bound = program::bind(gpu, ramp, &p, st, &mut self.kept, program::Source { plain, ..Default::default() });
        let b = match bound {
            Ok(b) => b,
            Err(why) => {
                self.pass(why);
                return None;
            }
        };
        // Binding may have built the outer variant: the names taken must still be alive.
        let (v, u) = plans[outer].1.expect("a shaded plan");
        let gpu = self.gpu.as_mut()?;
        if drains.is_some_and(|d| gpu.program_name(&self.ramp, u, &v).map(|(_, d2)| d2) != Some(d)) {
            return None; // `b` drops: fixed function again
        }
        if outer != 0 {
            crate::real::call!(glUseProgram(0)); // the draws before the first switch are stock
        }
        self.bound = Some(b);
        self.switched = true;
        self.ink_after = false;
        self.stats.lists += 1;
        Some(names)
    }

    /// After a draw `program_begin` bound the program for: the binding is kept for the next
    /// draw (see `program::Kept`), unless the plan has an ink pass: then fixed function again,
    /// and the ink state for drawing the same call again (`st`: the state after the draw); the
    /// caller draws it while the guard lives.
    pub fn program_end(&mut self, st: &GlState) -> Option<scope::InkState> {
        self.program_end_bands();
        self.ink_again(st)
    }

    /// The first half of `program_end`: the binding kept, or (an ink pass follows) dropped.
    pub fn program_end_bands(&mut self) {
        if std::mem::take(&mut self.switched) {
            self.bound = None; // fixed function again (ProgramBound)
            self.kept = None;
        } else if self.ink_after {
            self.bound = None;
            self.kept = None;
        } else {
            self.kept = self.bound.take().map(program::Kept::new);
        }
    }

    /// Fixed function again now (a kept binding is unbound).
    pub fn release_kept(&mut self) {
        self.kept = None;
    }

    /// The second half of `program_end`: the ink state, if the plan has an ink pass (`st`:
    /// the state after the draw).
    pub fn ink_again(&mut self, st: &GlState) -> Option<scope::InkState> {
        if !std::mem::take(&mut self.ink_after) {
            return None;
        }
        let ink = self.ink(true)?;
        self.stats.inked += 1;
        // Creases of lists: `crease::list_creases`; two-sided array draws: their open outline
        // (`crease::Draw::array_open_outline`), not their back faces, which show.
        (ink.silhouette && !st.lighting.model.two_side).then(|| ink.state(st))
    }

    /// After a list or array draw `program_begin` left stock, on a driver without GLSL (no
    /// ink program): the classic fixed-function outline's state for drawing the same call
    /// again (`st`: the state after the draw), where the plan lets it
    /// (`celgl::plan::fixed_ink`) and `drawable` says so (asked only then: the caller's check
    /// that the draw has no points, lines or colours of its own, which the state would draw
    /// in ink or which would colour it). Silhouettes only, and not two-sided (the open
    /// outline instead) nor under `outline-method=screen` (which needs GLSL); `hull` is drawn
    /// as lines.
    pub fn fixed_ink_again(&mut self, st: &GlState, drawable: impl FnOnce() -> bool) -> Option<scope::InkState> {
        if !std::mem::take(&mut self.fixed_ink_after) || !drawable() {
            return None;
        }
        let (width, rgb, method) = self.outline;
        // Two-sided: the open outline instead (`fixed_array_lines`, `list_open_outline`).
        if width == 0 || method == celgl::settings::OutlineMethod::Screen || self.outlined_by_edges(st) {
            return None;
        }
        self.stats.inked += 1;
        Some(scope::InkState::fixed(st, rgb, celgl::ink::line_width(width)))
    }

    /// The back-face outline's state (as `outline-method=lines` has it) for drawing an array
    /// draw again whose silhouette edges could not be found (its vertices could not be read
    /// back): the ink program's lines, or `fixed` (the draw was left stock without GLSL) the
    /// fixed-function outline. The caller has checked that the plan inked the draw (it asked
    /// for the edges).
    pub fn lines_ink_again(&mut self, st: &GlState, fixed: bool) -> Option<scope::InkState> {
        let (width, rgb, _) = self.outline;
        if width == 0 || st.lighting.model.two_side {
            return None;
        }
        if fixed {
            return Some(scope::InkState::fixed(st, rgb, celgl::ink::line_width(width)));
        }
        Some(self.lines_ink(true, None)?.state(st))
    }

    /// Whether the list or array draw just left stock gets the fixed-function outline's lines
    /// (`fixed_ink_again` has not taken it yet): creases, and two-sided the open outline.
    pub fn fixed_ink_pending(&self) -> bool {
        self.fixed_ink_after
    }

    /// After an array draw `program_begin` left stock without GLSL, before `fixed_ink_again`:
    /// the fixed-function lines of its creases and (two-sided) its open outline.
    pub fn fixed_array_lines(&mut self, st: &GlState) -> (Option<crease::Crease>, Option<crease::Crease>) {
        if !self.fixed_ink_after {
            return (None, None);
        }
        let open = self.open_lines(st);
        (self.crease(), open)
    }

    /// Whether outlines are on (`outline` above 0).
    pub fn outlines(&self) -> bool {
        self.outline.0 > 0
    }

    /// The ink program and width, the program built on first use; None where it cannot be.
    /// `driver_draw`: a list or array draw, which the hull method can take (the driver has
    /// its normals); immediate mode is outlined with lines.
    fn ink(&mut self, driver_draw: bool) -> Option<ink::Ink> {
        use celgl::settings::OutlineMethod;
        let (width, rgb, method) = self.outline;
        // Lists' creases are drawn from their recorded edges, not by this ink.
        let crease = if driver_draw { None } else { self.crease() };
        if matches!(method, OutlineMethod::Edges | OutlineMethod::Screen) {
            // Nothing is drawn again: the silhouette edges are found from the triangles
            // (`ink_immediate`, `crease::Draw::list_creases`, `crease::Draw::array_open_outline`),
            // screen outlines at the swap; creases only.
            let ink = ink::Ink {
                program: 0,
                width: 0.0,
                hull: None,
                facing: None,
                silhouette: false,
                crease,
                fixed: None,
                open: None,
            };
            let wanted = method == OutlineMethod::Edges || crease.is_some() || driver_draw && self.crease_deg.is_some();
            return wanted.then_some(ink);
        }
        if driver_draw && method == OutlineMethod::Hull {
            let (program, loc) = self.gpu()?.ink_program(rgb, true)?;
            let ink = ink::Ink {
                program,
                width: width as f32,
                hull: Some(loc),
                facing: None,
                silhouette: true,
                crease,
                fixed: None,
                open: None,
            };
            return Some(ink);
        }
        self.lines_ink(driver_draw, crease)
    }

    /// The back-face lines' ink (`outline-method=lines`), the ink program built on first use;
    /// for immediate mode without it, the fixed-function outline.
    fn lines_ink(&mut self, driver_draw: bool, crease: Option<crease::Crease>) -> Option<ink::Ink> {
        let (width, rgb, _) = self.outline;
        let width = celgl::ink::line_width(width);
        match self.gpu()?.ink_program(rgb, false) {
            // Lists and arrays have their normals: back faces that turn toward the viewer are
            // not inked; immediate mode is drawn from positions only (none discarded).
            Some((program, loc)) => {
                let facing = Some((loc, if driver_draw { 0.5 } else { 2.0 }));
                Some(ink::Ink { program, width, hull: None, facing, silhouette: true, crease, fixed: None, open: None })
            }
            // Immediate mode without the ink program: the fixed-function outline. Lists and
            // arrays may hold lines and points, which only the program's discard spares.
            None if !driver_draw => Some(ink::Ink {
                program: 0,
                width,
                hull: None,
                facing: None,
                silhouette: true,
                crease,
                fixed: Some(rgb),
                open: None,
            }),
            None => None,
        }
    }

    /// The ink of an immediate-mode primitive drawn with `st`: [`Draw::ink`], or under
    /// two-sided lighting (whose back faces show) the open surface's outline and creases
    /// instead of the back faces, and under `outline-method=edges` its silhouette edges
    /// ([`Draw::open_lines`]; None where neither can be drawn: no GLSL).
    fn ink_immediate(&mut self, st: &GlState) -> Option<ink::Ink> {
        let mut ink = self.ink(false)?;
        if self.outlined_by_edges(st) {
            ink.open = self.open_lines(st);
            ink.silhouette = false;
            ink.fixed = None;
            if ink.open.is_none() && ink.crease.is_none() {
                return None;
            }
        }
        Some(ink)
    }

    /// glBegin. True when celgl took the primitive over (it has called the real glBegin
    /// itself, or is recording).
    /// The caller has handed over any recorded primitive and forwarded a nested glBegin.
    pub fn begin(&mut self, st: &GlState, mode: u32) -> bool {
        if self.active.is_some() || self.inside.is_inside() {
            return false;
        }
        if celgl::split::output_for(mode).is_some() {
            self.inside.enter(mode); // else GL_INVALID_ENUM: not inside
        }
        // A glMaterial between the primitives auto gave the program: Mesa hands a program the
        // material (gl_FrontMaterial, the light products) only at its next vertex flush, which
        // the program path's primitives do not cause, so they would keep a stale one; from then
        // on the program takes the material per vertex, from attributes set at each glBegin
        // (`ImmChoice::materials_between`; this primitive is planned afresh).
        if st.material_serial != self.material_seen && self.material_change_replans() {
            self.imm.materials_between = true;
            self.imm_program = None;
        }
        self.material_seen = st.material_serial;
        if self.imm.materials_between {
            self.between_props |= self.material_props;
        }
        self.material_props = 0;
        // mode=auto: a long primitive before this one takes the program for a while.
        let program_first = self.settings.mode == celgl::settings::Mode::Auto
            && !self.settings.immediate_program
            && self.imm.take_program();
        self.measured_run = program_first;
        if let Some(f) = &self.imm_program {
            let same = f.serial == st.serial
                && f.mode == mode
                && f.program_first == program_first
                && f.materials_in_primitives == self.materials_in_primitives
                && f.colours_in_primitives == self.colours_in_primitives
                && f.fill == self.imm.fill_now()
                && f.generation == self.generation
                && self.generation == config::generation()
                && self.kept.as_ref().and_then(|k| k.id()) == Some(f.binding)
                && self.kept_reads_between_props();
            if same {
                // As planned last time, with the program still bound: nothing to decide or bind.
                // Planned as the last program primitive, with the same state serial.
                let kind = DrawKind::Immediate(mode);
                self.census.note_immediate_again(st, mode);
                self.screen_note(st, kind);
                let mut b = self.kept.take().expect("checked above").reuse();
                if b.vertex_material() && self.attrs_at != Some(st.material_serial) {
                    b.material_attributes(st); // as `program::bind` on a kept binding
                    self.attrs_at = Some(st.material_serial);
                }
                if let Some(gpu) = self.gpu.as_mut() {
                    b.model_uniforms_in(gpu, st);
                }
                self.active = Some(Active::Program(b));
                self.stats.immediate_shader += 1;
                self.ink_verts = None;
                crate::real::call!(glBegin(mode));
                self.program_started(mode);
                return true;
            }
            self.imm_program = None;
        }
        let p = self.decide_with(st, DrawKind::Immediate(mode), |mut s| {
            s.immediate_program |= program_first;
            s
        });
        let Some(p) = p else {
            self.kept = None;
            self.cpu.release(st);
            return false;
        };
        if !matches!(p.path, Path::Program { .. }) {
            self.kept = None; // the split batch and the CPU ramp draw with fixed function
        }
        if !matches!(p.path, Path::CpuRamp { .. }) {
            self.cpu.release(st); // the CPU ramp reuses its last set-up itself when it can
        }
        let inked = p.passes.contains(&Pass::Ink);
        if matches!(p.path, Path::Split | Path::Smooth) {
            if std::mem::take(&mut self.color_unflushed) {
                let mut c = [0f32; 4];
                crate::real::call!(glGetFloatv(celgl::gl::CURRENT_COLOR, c.as_mut_ptr()));
            }
            self.given.clear();
            self.first_chunk_ppv = None;
            self.prim_vertices = 0;
            self.prim_mode = mode;
            let ink = if inked { self.ink_immediate(st) } else { None };
            self.stats.inked += ink.is_some() as u64;
            let smooth = (p.path == Path::Smooth).then_some(self.smooth_angle);
            self.active = Some(Active::Split(self.split.begin(st, mode, ink, smooth)));
            self.stats.immediate_split += 1;
            return true;
        }
        // Anything else draws now: the batch goes first (an open surface's outline waits for
        // the primitives that continue it).
        self.split.flush_bands(st);
        self.ink_verts = inked.then(|| (mode, Vec::new()));
        // `between`: auto chose the program from split primitives it saw, none of which (nor any
        // program primitive since) set a material inside.
        let source = program::Source {
            plain: false,
            fill: self.imm.fill_now(),
            between: self.measured_run && !self.materials_in_primitives,
            colours_between: self.measured_run && !self.colours_in_primitives,
            lights_fixed: true,
            model_fixed: true,
            material_attrs: self.between_props,
        };
        let gpu = self.gpu.as_mut().expect("the plan asked for the driver");
        match p.path {
            // Immediate mode: the robust program (its normals arrive after the binding).
            Path::Program { .. } => match program::bind(gpu, &self.ramp, &p, st, &mut self.kept, source) {
                Ok(b) => {
                    self.attrs_bound(&b, st);
                    // Untextured and uninked: what decided it is all in the serial (a texture's
                    // completeness is asked of the driver, which no op follows).
                    let textured = st.units[..st.units_touched].iter().any(|u| u.any());
                    self.imm_program = (!inked && !textured).then(|| ImmProgram {
                        serial: st.serial,
                        generation: self.generation,
                        mode,
                        program_first,
                        materials_in_primitives: self.materials_in_primitives,
                        colours_in_primitives: self.colours_in_primitives,
                        fill: source.fill,
                        binding: b.id(),
                    });
                    self.active = Some(Active::Program(b));
                    self.stats.immediate_shader += 1;
                    crate::real::call!(glBegin(mode));
                    self.program_started(mode);
                    true
                }
                Err(why) => {
                    self.pass(why);
                    false
                }
            },
            Path::CpuRamp { colors, two_side, specular, rim } => {
                let unit = p.ramp_unit.expect("the CPU ramp has a unit");
                let setup = cpu::Setup { unit, colors, two_side, specular, rim };
                match self.cpu.begin(gpu, &self.ramp, st, mode, setup) {
                    Some(prim) => {
                        self.active = Some(Active::Cpu(prim));
                        self.stats.immediate_cpu += 1;
                        true
                    }
                    None => false,
                }
            }
            Path::Split | Path::Smooth => unreachable!("handled above"),
        }
    }

    /// A vertex of the current primitive. True when consumed; false when the caller should
    /// forward the program's glVertex call.
    #[inline]
    pub fn vertex(&mut self, st: &GlState, v: [f32; 4]) -> bool {
        match self.active.as_mut() {
            Some(Active::Split(p)) => {
                count_vertex(&mut self.vertices, self.fault);
                self.prim_vertices = self.prim_vertices.saturating_add(1);
                if self.given.len() >= celgl::split::PrimStream::<celgl::split::Vtx>::CHUNK {
                    let auto = self.settings.mode == celgl::settings::Mode::Auto;
                    chunk_dropped(
                        &mut self.given,
                        &mut self.first_chunk_ppv,
                        auto,
                        st,
                        self.prim_mode,
                        self.prim_vertices,
                    );
                }
                self.given.push(Given { v, normal: st.normal, color: st.color, texcoord: st.texcoord });
                self.split.vertex(p, st, v);
                true
            }
            Some(Active::Cpu(p)) => {
                count_vertex(&mut self.vertices, self.fault);
                if let Some((_, k)) = self.ink_verts.as_mut() {
                    ink::keep(k, v);
                }
                self.cpu.vertex(p, &self.ramp, st, v)
            }
            Some(Active::Program(_)) => {
                if let Some((_, k)) = self.ink_verts.as_mut() {
                    ink::keep(k, v);
                }
                if let Some(s) = self.sample.as_mut().filter(|s| s.len() < ImmChoice::LONG as usize) {
                    s.push(v);
                }
                false
            }
            None => {
                self.crease_vertex(v); // a list compiling, for its creases
                false
            }
        }
    }

    /// The ink pass of the immediate-mode primitive just ended on the program or CPU path,
    /// if it has one: its vertices again under the ink state.
    fn ink_primitive(&mut self, st: &GlState) {
        let Some((mode, verts)) = self.ink_verts.take() else { return };
        if let Some(ink) = self.ink_immediate(st) {
            if ink.open.is_some() {
                self.split.keep_open(st, ink, mode, &verts);
            } else {
                ink.primitive(st, mode, &verts);
            }
            self.stats.inked += 1;
        }
    }

    /// glEnd. True when celgl ended the primitive itself and put the state back.
    pub fn end(&mut self, st: &GlState) -> bool {
        self.inside.leave();
        match self.active.take() {
            None => {
                self.crease_end();
                false
            }
            Some(Active::Program(bound)) => {
                crate::real::call!(glEnd());
                if std::mem::take(&mut self.direct) {
                    crate::slots::direct_attributes(false, crate::slots::Colours::Driver);
                    self.direct_ended = true;
                }
                if let Some(s) = self.sample.take() {
                    let ppv = window_pixels_per_vertex(st, self.prim_mode, s.len(), |i| s[i]);
                    self.imm.measured(s.len() as u32, ppv);
                }
                if self.ink_verts.is_some() {
                    drop(bound); // fixed function for the ink pass
                    self.ink_primitive(st);
                } else {
                    self.kept = Some(program::Kept::new(bound));
                }
                true
            }
            Some(Active::Split(mut p)) => {
                self.split.end(st, &mut p);
                self.split.give_back(p);
                let ppv = self.pixels_per_vertex(st);
                self.imm.measured(self.prim_vertices, ppv);
                true
            }
            Some(Active::Cpu(p)) => {
                // The set-up is kept for the next primitive, unless an ink pass draws now.
                self.cpu.end(st, p, self.ink_verts.is_none());
                self.ink_primitive(st);
                true
            }
        }
    }

    /// The window pixels per vertex of the split primitive that just ended (its vertices as
    /// given, all kept while it is shorter than a chunk), for auto's choice; None where auto
    /// does not choose, or specular highlights are on (the
    /// split path follows a specular change inside a primitive, the program does not: README).
    /// A long one is measured each time (once a run of `ImmChoice::RUN`), one longer than a
    /// chunk by its first chunk.
    fn pixels_per_vertex(&mut self, st: &GlState) -> Option<f32> {
        let n = self.prim_vertices as usize;
        let first_chunk = self.first_chunk_ppv.take();
        if self.settings.mode != celgl::settings::Mode::Auto || self.ramp.specular().is_some() {
            return None;
        }
        if n != self.given.len() {
            return first_chunk.filter(|_| n >= ImmChoice::LONG as usize);
        }
        // Short ones: measured once in `SAMPLE` split primitives while they are fill-bound,
        // never once a glMaterial came between program primitives (`ImmChoice::measure_now`).
        if n < ImmChoice::LONG as usize && !self.imm.measure_now() {
            return None;
        }
        window_pixels_per_vertex(st, self.prim_mode, n, |i| self.given[i].v)
    }

    /// Whether a glMaterial since the last primitive sends auto's short program primitives to
    /// the material per vertex (`ImmChoice::materials_between`), which `begin` plans afresh.
    fn material_change_replans(&self) -> bool {
        (self.imm.small || self.imm.program_left > 0) && !self.imm.materials_between
    }

    /// The glBegin lane (`crate::context::lane_begin`): Some when the next glBegin of the
    /// returned mode would take `begin`'s fast lane with nothing but counters changing (the
    /// same plan, the kept binding, no sample, no direct attributes, no ink), so the hooks may
    /// hand it and its glEnd to the driver without this side and count it for
    /// [`Draw::lane_fold`]. Asked after every call the hooks publish for; any later call that
    /// reaches this side folds the lane's primitives in first.
    pub fn lane(&self, st: &GlState) -> Option<Lane> {
        let f = self.imm_program.as_ref()?;
        if self.active.is_some()
            || self.inside.is_inside()
            || st.list_mode.is_some()
            || self.direct
            || self.sample.is_some()
            || self.ink_verts.is_some()
            || self.crease_takes_vertices()
            || f.serial != st.serial
            || f.generation != self.generation
            || f.materials_in_primitives != self.materials_in_primitives
            || f.colours_in_primitives != self.colours_in_primitives
            || f.fill != self.imm.fill_now()
            || (st.material_serial != self.material_seen && self.material_change_replans())
            || !self.census.last_immediate()
        {
            return None;
        }
        let kept = self.kept.as_ref()?;
        if kept.id() != Some(f.binding)
            || (kept.vertex_material() && self.attrs_at != Some(st.material_serial))
            || !self.kept_reads_between_props()
        {
            return None;
        }
        let choosing = self.settings.mode == celgl::settings::Mode::Auto && !self.settings.immediate_program;
        let budget = if !choosing {
            if f.program_first {
                return None;
            }
            u32::MAX
        } else {
            // `take_program` and `sample_now` change nothing but the sample countdown only
            // with no run after a long primitive left; the sampled primitive goes the slow way.
            if self.imm.program_left > 0 || f.program_first != self.imm.small || (self.imm.small && self.imm.long) {
                return None;
            }
            if self.imm.small {
                self.imm.sample_in.saturating_sub(1)
            } else {
                u32::MAX
            }
        };
        (budget > 0).then_some(Lane { mode: f.mode, budget, generation: self.generation })
    }

    /// Whether a glMaterial between the glBegin lane's primitives may go the lane's way
    /// (`hooks::material`): the kept program takes the material per vertex from attributes in
    /// step with the model, and auto already sends such primitives there (no replanning), so
    /// the call changes the model and one attribute and nothing the lane depends on.
    /// `bits`: the material properties the call sets (`shader::material_attr_bits`), which
    /// the kept program must read from the attributes.
    pub fn lane_material_ok(&self, st: &GlState, bits: u8) -> bool {
        self.active.is_none()
            && !self.inside.is_inside()
            && st.list_mode.is_none()
            && self.imm.materials_between
            && self.attrs_at == Some(st.material_serial)
            && self.kept.as_ref().is_some_and(|k| k.vertex_material() && bits & !k.material_attrs() == 0)
    }

    /// Whether the kept program (a vertex-material one) reads from the attributes every material
    /// property that changed between program primitives: else the driver would give it a
    /// stale one, and the next primitive binds a variant that reads it too.
    fn kept_reads_between_props(&self) -> bool {
        self.kept.as_ref().is_none_or(|k| !k.vertex_material() || self.between_props & !k.material_attrs() == 0)
    }

    /// The material properties the kept program reads from the attributes, for the hooks'
    /// glMaterial between lane primitives (`crate::context::lane_material`).
    pub fn kept_material_attrs(&self) -> u8 {
        self.kept.as_ref().map_or(0, |k| k.material_attrs())
    }

    /// Whether the kept program draws specular highlights (from the driver's specular material
    /// and shininess, which a glMaterial between primitives reaches only at a vertex flush).
    pub fn kept_reads_specular(&self) -> bool {
        self.kept.as_ref().is_some_and(|k| k.reads_specular())
    }

    /// Toon programs this context bound afresh (`Gpu::binds`).
    pub fn program_binds(&self) -> u64 {
        self.gpu.as_ref().map_or(0, |g| g.binds)
    }

    /// The glMaterials the hooks took between lane primitives (`crate::context::lane_material`,
    /// their attributes set as they came), after the model took them.
    pub fn lane_materials_in(&mut self, st: &GlState) {
        self.attrs_at = Some(st.material_serial);
    }

    /// That glMaterial, after the model took it: its attribute, as `material` sets it.
    pub fn lane_material(&mut self, st: &GlState, face: u32, pname: u32, v: &[f32]) {
        program::material_call(face, pname, v);
        self.attrs_at = Some(st.material_serial);
    }

    /// Takes in `n` primitives the glBegin lane handed to the driver since the last call that
    /// reached this side (see [`Draw::lane`]), as `begin`'s fast lane would have counted them;
    /// `open`: the last of them is still between glBegin and glEnd, and becomes this side's
    /// primitive in progress (its glEnd then comes here). Cannot panic (called outside the
    /// hooks' catch).
    /// `direct`: its vertex attributes went straight to the driver (the slots are back on the
    /// hooks now); an open primitive then reads them back after its glEnd, as a long direct one.
    pub fn lane_fold(&mut self, st: &GlState, n: u32, open: bool, direct: bool) {
        let Some(f) = self.imm_program else { return };
        self.census.note_immediate_repeats(u64::from(n));
        self.screen_note(st, DrawKind::Immediate(f.mode));
        self.stats.immediate_shader = self.stats.immediate_shader.wrapping_add(u64::from(n));
        let choosing = self.settings.mode == celgl::settings::Mode::Auto && !self.settings.immediate_program;
        if choosing && self.imm.small {
            self.imm.sample_in = self.imm.sample_in.saturating_sub(n);
        }
        self.measured_run = f.program_first;
        self.material_seen = st.material_serial;
        if open {
            self.inside.adopt(f.mode);
            self.prim_mode = f.mode;
            self.direct = direct;
            if let Some(k) = self.kept.take() {
                self.active = Some(Active::Program(k.reuse()));
            }
        }
    }

    /// A program primitive began (the real glBegin made): after a long primitive whose
    /// vertices celgl does not keep, its vertex attributes go straight to the driver (reading
    /// them back at glEnd costs the driver a flush, which a long primitive repays); in auto's
    /// run of short program primitives, every so often one is sampled.
    /// A binding just made: where its program reads the material attributes, `program::bind`
    /// set them to the model's material.
    fn attrs_bound(&mut self, b: &program::Binding, st: &GlState) {
        if b.vertex_material() {
            self.attrs_at = Some(st.material_serial);
        }
    }

    fn program_started(&mut self, mode: u32) {
        self.prim_mode = mode;
        if self.measured_run && self.imm.long && self.ink_verts.is_none() {
            use crate::slots::Colours;
            let colours = if self.colour_watch() != 0 { Colours::Hooks } else { Colours::Driver };
            self.direct = crate::slots::direct_attributes(true, colours);
        } else if self.settings.mode == celgl::settings::Mode::Auto && self.imm.sample_now() {
            self.sample = Some(Vec::new());
        }
    }

    /// Whether the primitive that just ended sent its vertex attributes straight to the
    /// driver, so the model's current normal, colour and texture coordinate must be read
    /// back (once).
    pub fn take_direct_ended(&mut self) -> bool {
        std::mem::take(&mut self.direct_ended)
    }

    /// A glColor of `rgba`, before the model takes it: one that changes the current colour
    /// under colour material, inside a primitive after its first vertex (a split primitive
    /// counts its vertices; the others' are not seen, so there any change counts), makes this
    /// context's program primitives interpolate the band colours from then on
    /// (`Variant::colours_between`). A colour set before a primitive's first vertex reaches
    /// all of them, which flat colours give exactly. The colour is compared last: per vertex
    /// on the CPU paths, the flags mostly decide.
    pub fn colour_call(&mut self, st: &GlState, rgba: [f32; 4]) {
        if self.colours_in_primitives || !st.lighting.color_material || !self.inside.is_inside() {
            return;
        }
        if st.color == Vec4::from_array(rgba) {
            return;
        }
        if !matches!(self.active, Some(Active::Split(_))) || self.prim_vertices > 0 {
            self.colours_inside();
        }
    }

    /// The driver makes vertices celgl does not see inside the primitive in progress
    /// (glArrayElement, glEvalCoord, glCallList: `crate::begin_end::hand_over`): they may
    /// carry colours, so under colour material as [`Draw::colour_call`].
    pub fn unseen_vertices(&mut self, st: &GlState) {
        if !self.colours_in_primitives && st.lighting.color_material && self.inside.is_inside() {
            self.colours_inside();
        }
    }

    fn colours_inside(&mut self) {
        self.colours_in_primitives = true;
        if matches!(&self.active, Some(Active::Program(b)) if b.flat_colours()) {
            self.say_once("a colour change between glBegin and glEnd under GL_COLOR_MATERIAL on a primitive the toon program draws with its colours per primitive: each of its triangles may take the colour at its last vertex (with flat colour varyings), later primitives interpolate it");
        }
    }

    /// What the glColor hooks must watch for ([`crate::context::WATCH_NOW`],
    /// [`crate::context::WATCH_LANE`]): a program primitive with its band colours per
    /// primitive is in progress, or the kept binding draws the lane's so.
    pub fn colour_watch(&self) -> u8 {
        if self.colours_in_primitives {
            return 0;
        }
        match &self.active {
            Some(Active::Program(b)) if b.flat_colours() => crate::context::WATCH_NOW,
            None if self.kept.as_ref().is_some_and(|k| k.flat_colours()) => crate::context::WATCH_LANE,
            _ => 0,
        }
    }

    /// A glMaterial call (after the model took it), before it reaches the driver. While a
    /// list is compiled (`compiling`), the toon program's material attributes are compiled
    /// beside it, so a list that changes the material inside a primitive can be shaded per
    /// vertex; true when the call is inside a primitive of the list (the list records that).
    /// Inside a primitive the program path draws, the attributes are set now.
    /// On the split path, a specular colour or shininess change inside a primitive with
    /// highlights takes effect from the next completed triangle (`SplitPath::material`); on
    /// the CPU ramp a shininess change from the next vertex (`CpuPath::shininess`).
    pub fn material(&mut self, st: &GlState, compiling: bool, face: u32, pname: u32, v: &[f32]) -> bool {
        if compiling {
            // Only where the toon program exists: a GL 1.x driver would raise an error the
            // program could see. (Gpu::new only asks; it makes no GL object, so nothing is
            // compiled into the list.)
            if self.gpu().is_some_and(|g| g.glsl) {
                program::material_call(face, pname, v);
            }
            return self.inside.is_inside();
        }
        if self.inside.is_inside() && !self.materials_in_primitives {
            self.materials_in_primitives = true;
            if matches!(&self.active, Some(Active::Program(b)) if !b.vertex_material()) {
                // The first glMaterial inside a primitive on this context came while the lean
                // variant draws one (a primitive of the toon program chosen after a long split
                // one, which saw none): the rest of this primitive keeps the material it began
                // with; the next takes the material per vertex.
                self.say_once("a glMaterial between glBegin and glEnd on a primitive the lean toon program draws: the rest of it keeps the material at glBegin, later primitives follow it per vertex");
            }
            if matches!(&self.active, Some(Active::Program(b)) if b.flat_material()) {
                // Likewise on the variant that took the material per primitive (flat colours):
                // each of this primitive's triangles takes the material at its last vertex.
                self.say_once("a glMaterial between glBegin and glEnd on a primitive the toon program draws with a material per primitive: each of its triangles may take the material at its last vertex (with flat colour varyings), later primitives follow it per vertex");
            }
        }
        let bits = crate::shader::material_attr_bits(face, pname);
        if !self.inside.is_inside() {
            self.material_props |= bits;
            if matches!(pname, celgl::gl::SPECULAR | celgl::gl::SHININESS) && self.kept_reads_specular() {
                // The kept program takes these from the driver, which would hand the new value
                // over only at its next vertex flush: the next draw binds it again (a flush).
                self.kept = None;
                self.imm_program = None;
            }
        }
        // The attributes were the model's material before this call (which bumped the
        // serial by one): setting the one it changes keeps them so.
        let in_sync = self.attrs_at == Some(st.material_serial.wrapping_sub(1));
        if self.active.is_none() && in_sync && self.kept.as_ref().is_some_and(|k| k.vertex_material()) {
            if bits & !self.kept.as_ref().map_or(0, |k| k.material_attrs()) != 0 {
                // A property the kept program takes from the driver, which would hand it the
                // new value only at its next vertex flush: the next primitive binds a variant
                // that reads it from an attribute too (the binding flushes).
                self.between_props |= bits;
                self.kept = None;
                self.imm_program = None;
                return false;
            }
            program::material_call(face, pname, v);
            self.attrs_at = Some(st.material_serial);
            return false;
        }
        match self.active.as_mut() {
            Some(Active::Program(_)) => {
                program::material_call(face, pname, v);
                if in_sync {
                    self.attrs_at = Some(st.material_serial);
                }
            }
            Some(Active::Split(p)) if matches!(pname, celgl::gl::SPECULAR | celgl::gl::SHININESS) => {
                self.split.material(st, p)
            }
            Some(Active::Cpu(p)) if pname == celgl::gl::SHININESS => self.cpu.shininess(st, p),
            _ => {}
        }
        false
    }

    /// glEndList of a list being compiled: a glBegin compiled into it without its glEnd ends
    /// with it.
    pub fn list_ended(&mut self) {
        self.inside.leave();
    }

    /// Whether the program is between glBegin and glEnd (one compiled into a list counts).
    pub fn is_inside(&self) -> bool {
        self.inside.is_inside()
    }

    /// Draws the split batch, if any, and unbinds a kept program (before anything that could
    /// observe either).
    pub fn flush(&mut self, st: &GlState) {
        self.kept = None;
        self.cpu.release(st);
        self.flush_split(st);
    }

    /// The split batch drawn; an open surface's outline waits while the program is inside a
    /// primitive the driver has begun (a CPU ramp or program primitive a glCallList went
    /// into: its lines would be rejected there).
    fn flush_split(&mut self, st: &GlState) {
        if self.inside.is_inside() {
            self.split.flush_bands(st);
        } else {
            self.split.flush(st);
        }
    }

    /// Draws the split batch, if any, keeping a kept program (before a call the program
    /// follows through GL's built-in state: a matrix call, a list or array draw). The two
    /// are never both there: a split primitive unbinds a kept program when it begins.
    pub fn flush_batch(&mut self, st: &GlState) {
        self.cpu.release(st); // the CPU ramp's set-up is fixed function's: any draw sees it
        if self.split.open_pending() && !self.inside.is_inside() {
            self.kept = None; // the open outline's lines unbind it
        }
        self.flush_split(st);
    }

    /// After an internal failure inside a primitive: leave the driver inside the primitive
    /// the program began (its remaining vertices and its glEnd pass straight through, so the
    /// program sees no GL error), and return what to put back once that glEnd has run.
    pub fn abandon(&mut self, st: &GlState) -> Option<PendingRestore> {
        self.ink_verts = None;
        match self.active.take()? {
            Active::Program(bound) => Some(PendingRestore { program: Some(bound), cpu: None }),
            Active::Split(p) => {
                // Nothing reached the driver yet: begin the program's primitive for it.
                self.give_split(st, &p);
                None
            }
            Active::Cpu(p) => Some(PendingRestore { program: None, cpu: Some(p.abandon(st)) }),
        }
    }

    /// Before a command GL does not allow between glBegin and glEnd, or one that makes
    /// vertices celgl cannot see (see `crate::begin_end`): a primitive celgl is recording
    /// rather than drawing is handed to the driver, which is then inside the program's
    /// primitive as stock GL would be. A split primitive is given to the driver as the
    /// program gave it (the real glBegin, its vertices so far, the current attributes) and
    /// draws as stock from here; a two-sided CPU primitive goes on one-sided. True when the
    /// program is between glBegin and glEnd.
    pub fn hand_over(&mut self, st: &GlState) -> bool {
        // The driver may now make vertices celgl does not see: no ink for this primitive.
        self.ink_verts = None;
        match self.active.take() {
            Some(Active::Split(p)) => {
                self.split.flush(st); // the primitives before this one keep their place
                self.give_split(st, &p);
            }
            Some(Active::Cpu(mut p)) => {
                self.cpu.hand_over(st, &mut p);
                self.active = Some(Active::Cpu(p));
            }
            other => self.active = other,
        }
        self.inside.is_inside()
    }

    /// The driver begins the split primitive `p` and gets its vertices so far, then the
    /// current attributes the program set.
    fn give_split(&mut self, st: &GlState, p: &split::Prim) {
        use crate::real::call;
        call!(glBegin(p.mode()));
        for g in self.given.drain(..) {
            let (c, n, t, v) = (g.color, g.normal, g.texcoord, g.v);
            call!(glColor4f(c.x, c.y, c.z, c.w));
            call!(glNormal3f(n.x, n.y, n.z));
            call!(glTexCoord4f(t.x, t.y, t.z, t.w));
            call!(glVertex4f(v[0], v[1], v[2], v[3]));
        }
        split::restore_current(st);
    }

    /// After an internal failure (the primitive in progress abandoned first): a program bound
    /// around a list or array draw is unbound now (the hook that would have unbound it passes
    /// through from now on), and the batch is dropped.
    pub fn fail(&mut self) {
        self.inside.leave();
        self.bound = None;
        self.ink_after = false;
        self.ink_verts = None;
        self.kept = None;
        self.cpu.drop_kept(); // `flush` put it back with the colour before, if it could
        self.split.drop_batch();
    }

    /// The context is going away (destroyed, or its thread exiting): nothing may be drawn or
    /// put back on it, so the guards of a primitive in progress are forgotten, not run.
    pub fn forget(&mut self) {
        self.inside.leave();
        std::mem::forget(self.active.take());
        std::mem::forget(self.bound.take());
        if let Some(k) = self.kept.take() {
            k.forget();
        }
        self.cpu.forget();
        self.split.drop_batch();
    }
}

impl Default for Draw {
    fn default() -> Self {
        Draw::new()
    }
}

/// What the plan asks of the driver, answered from the context's GL side.
struct ShimFacts<'a> {
    draw: &'a mut Draw,
    st: &'a GlState,
}

impl plan::Facts for ShimFacts<'_> {
    fn driver(&mut self) -> Option<Driver> {
        self.draw.gpu().map(|g| Driver { multitexture: true, max_units: g.max_units, glsl: g.glsl })
    }

    fn texture_format(&mut self, unit: usize, target: TexTarget) -> Option<celgl::shading::TexFormat> {
        let by_name = self.draw.gpu.as_ref().and_then(|g| g.texture_queries);
        texture_format(self.st, unit, target, by_name)
    }

    /// Once the program has done it on this context, and for every immediate-mode program draw
    /// but those mode=auto sends to the program after a long split primitive (with
    /// `immediate=program`, textured or wireframe primitives, the first primitive of all goes
    /// to the program, before a split one could have seen a glMaterial inside); and once a
    /// glMaterial came between auto's program primitives (`ImmChoice::materials_between`).
    fn materials_in_primitives(&mut self) -> bool {
        self.draw.materials_in_primitives || !self.draw.measured_run || self.draw.imm.materials_between
    }
}

/// The base format of the texture of `target` bound on unit `unit`, None when it is not
/// complete, asked of the driver: complete when its base level has an image (a cube map: its
/// +X face), and under a mipmap filter (without GL_GENERATE_MIPMAP) the next level and the 1x1
/// level exist too. (A full chain check would cost a query per level on every draw; a missing
/// chain is missing from level 1 on in practice.) The format is the base level's.
/// `by_name`: the driver's queries by texture name, for a texture the model has bound that
/// the driver has not yet (a display list binds it before its draw).
fn texture_format(
    st: &GlState,
    unit: usize,
    target: TexTarget,
    by_name: Option<crate::gpu::TextureQueries>,
) -> Option<celgl::shading::TexFormat> {
    use celgl::gl as e;
    use celgl::shading::TexFormat;
    let (bind, image) = match target {
        TexTarget::None => return None,
        TexTarget::D1 => (e::TEXTURE_1D, e::TEXTURE_1D),
        TexTarget::D2 => (e::TEXTURE_2D, e::TEXTURE_2D),
        TexTarget::D3 => (e::TEXTURE_3D, e::TEXTURE_3D),
        TexTarget::Cube => (e::TEXTURE_CUBE_MAP, e::TEXTURE_CUBE_MAP_POSITIVE_X),
    };
    let _unit = (st.active_texture != unit).then(|| scope::ActiveUnit::select(unit as u32, st));
    let int = |f: &dyn Fn(&mut i32)| {
        let mut v = 0;
        f(&mut v);
        v
    };
    // The draw sees the texture the model has bound (a display list may bind one before its
    // first draw; the driver still has the one from before the list). Texture 0 is asked for by
    // binding it for the queries (binding 0 never fails); another name the driver has not bound
    // yet is not bound here (it could be of another target: an error the program would see),
    // and the driver's binding is asked instead.
    let binding = match target {
        TexTarget::D1 => e::TEXTURE_BINDING_1D,
        TexTarget::D3 => e::TEXTURE_BINDING_3D,
        TexTarget::Cube => e::TEXTURE_BINDING_CUBE_MAP,
        _ => e::TEXTURE_BINDING_2D,
    };
    let model = celgl::state::TexUnit::target_index(bind).map_or(0, |i| st.units[unit].bound[i]);
    let driver = int(&|v| crate::real::call!(glGetIntegerv(binding, v))) as u32;
    let _zero = (model == 0 && driver != 0).then(|| scope::BoundTexture::zero(bind, driver));
    // Another name than the driver's, asked by name where the driver can (not a cube map,
    // whose faces the by-name queries do not take in GL 4.5): a name that is no texture
    // object yet becomes an empty one when the list binds it, incomplete.
    let named = by_name.filter(|_| model != 0 && model != driver && target != TexTarget::Cube);
    if named.is_some() {
        // SAFETY: the real glIsTexture, called with its GL signature on the program's thread.
        let object = crate::real::gl().glIsTexture.is_some_and(|f| unsafe { f(model) } != 0);
        if !object {
            return None;
        }
    }
    let tex = |p: u32| match named {
        // SAFETY: the driver's glGetTextureParameteriv (`TextureQueries`), with a texture
        // object's name (glIsTexture above) and one int written.
        Some(q) => int(&|v| unsafe { (q.parameter)(model, p, v) }),
        None => int(&|v| crate::real::call!(glGetTexParameteriv(bind, p, v))),
    };
    let level = |l: i32, p: u32| match named {
        // SAFETY: as `tex`, glGetTextureLevelParameteriv of a texture object, one int written.
        Some(q) => int(&|v| unsafe { (q.level_parameter)(model, l, p, v) }),
        None => int(&|v| crate::real::call!(glGetTexLevelParameteriv(image, l, p, v))),
    };
    let base = tex(e::TEXTURE_BASE_LEVEL).max(0);
    let (w, h) = (level(base, e::TEXTURE_WIDTH), level(base, e::TEXTURE_HEIGHT));
    let d = if target == TexTarget::D3 { level(base, e::TEXTURE_DEPTH) } else { 1 };
    if w <= 0 || h <= 0 || d <= 0 {
        return None;
    }
    let min = tex(e::TEXTURE_MIN_FILTER) as u32;
    if min != e::NEAREST && min != e::LINEAR && tex(e::GENERATE_MIPMAP) == 0 {
        let top = base + (31 - (w.max(h).max(d) as u32).leading_zeros()) as i32; // the 1x1 level
        let last = top.min(tex(e::TEXTURE_MAX_LEVEL));
        let chain =
            [base + 1, last].iter().filter(|&&l| l > base && l <= last).all(|&l| level(l, e::TEXTURE_WIDTH) > 0);
        if !chain {
            return None;
        }
    }
    let internal = level(base, e::TEXTURE_INTERNAL_FORMAT) as u32;
    Some(TexFormat::of_internal(internal).unwrap_or_else(|| {
        let size = |p| level(base, p);
        TexFormat::of_sizes(
            size(e::TEXTURE_RED_SIZE),
            size(e::TEXTURE_ALPHA_SIZE),
            size(e::TEXTURE_LUMINANCE_SIZE),
            size(e::TEXTURE_INTENSITY_SIZE),
        )
    }))
}

#[inline]
fn count_vertex(n: &mut u64, fault: Option<u64>) {
    *n += 1;
    if fault == Some(*n) {
        panic!("fault injected at vertex {n} (the fault setting)");
    }
}

/// A vertex of a split primitive as the program gave it.
struct Given {
    v: [f32; 4],
    normal: Vec3,
    color: Vec4,
    texcoord: Vec4,
}

/// What a primitive abandoned after an internal failure still has to put back.
pub struct PendingRestore {
    program: Option<program::Binding>,
    cpu: Option<(cpu::Scopes, Vec4)>,
}

impl PendingRestore {
    /// Runs after the program's glEnd: plain GL calls only.
    pub fn run(self) {
        drop(self.program);
        if let Some((scopes, c)) = self.cpu {
            drop(scopes);
            crate::real::call!(glColor4f(c.x, c.y, c.z, c.w));
        }
    }

    /// The context is going away: put nothing back.
    pub fn forget(self) {
        std::mem::forget(self);
    }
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
        let eye_pos = self.eye(normal, v);
        self.lights.terms(self.last_eye, eye_pos)
    }

    /// [`VertexTerms::terms`] out of line, for `Path::Smooth`'s sub-vertices: a further
    /// inlined caller would make the compiler keep the light terms out of line on the split
    /// path's per-vertex hot path (measured: 26 instructions a vertex more).
    #[inline(never)]
    fn terms_out_of_line(&mut self, normal: Vec3, v: [f32; 4]) -> (f32, f32) {
        self.terms(normal, v)
    }

    /// Each enabled light's (t, f) at a vertex with this normal (`Lights::per_light`).
    fn per_light(&mut self, normal: Vec3, v: [f32; 4], out: &mut [celgl::toon::LightTerm]) {
        let eye_pos = self.eye(normal, v);
        self.lights.per_light(self.last_eye, eye_pos, out)
    }

    /// The eye-space normal and the eye-space position, computed whatever the lights (the
    /// specular term under a local viewer needs the position). Off the hot path.
    fn eye_always(&mut self, normal: Vec3, v: [f32; 4]) -> (Option<Vec3>, Vec3) {
        let n = normal.to_array();
        if n != self.last_normal {
            self.last_normal = n;
            self.last_eye = self.nx.eye_normal(normal);
        }
        let q = self.mv * Vec4::from_array(v);
        let w = if q.w != 0.0 && q.w.is_finite() { q.w } else { 1.0 };
        (self.last_eye, q.truncate() / w)
    }

    /// Updates the eye-space normal for this normal and returns the eye-space position (only
    /// computed where a light needs it). Always inlined: with two callers the compiler would
    /// otherwise keep the normal transform out of line on the one-light hot path.
    #[inline(always)]
    fn eye(&mut self, normal: Vec3, v: [f32; 4]) -> Vec3 {
        let n = normal.to_array();
        if n != self.last_normal {
            self.last_normal = n;
            self.last_eye = self.nx.eye_normal(normal);
        }
        if self.lights.needs_position() {
            let q = self.mv * Vec4::from_array(v);
            let w = if q.w != 0.0 && q.w.is_finite() { q.w } else { 1.0 };
            q.truncate() / w
        } else {
            Vec3::ZERO
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ImmChoice;

    /// Auto's choice for immediate mode: a long split primitive gives the program a run of
    /// primitives, then one is split again; a short one covering few pixels gives the program
    /// the primitives after, every `SAMPLE`th sampled, until a sample covers more pixels a
    /// vertex than `FILL_PX` (fill-bound: split again); long ones may go direct.
    #[test]
    fn auto_takes_the_program_for_long_or_vertex_bound_primitives() {
        let mut c = ImmChoice::default();
        assert!(!c.take_program(), "nothing measured: split");
        c.measured(3, Some(ImmChoice::FILL_PX * 2.0));
        assert!(!c.take_program(), "fill-bound: split");
        c.measured(ImmChoice::LONG, None);
        assert!(c.long);
        assert!(!c.fill_now(), "an unmeasured long primitive: colours per fragment");
        let run = (0..ImmChoice::RUN + 1).filter(|_| c.take_program()).count() as u32;
        assert_eq!(run, ImmChoice::RUN, "a run, then split to measure again");
        // A long primitive covering LONG_COLOURS_PX a vertex: its run takes the colours as
        // varyings; one covering less, or too long to measure, does not.
        for (ppv, fill) in [(Some(ImmChoice::LONG_COLOURS_PX), true), (Some(6.0), false), (None, false)] {
            c.measured(ImmChoice::LONG + 400, ppv);
            assert!(c.take_program() && c.fill_now() == fill, "{ppv:?}");
            while c.take_program() {}
        }
        c.measured(3, Some(2.0));
        assert!(!c.long);
        let mut sampled = 0;
        for _ in 0..10 * ImmChoice::SAMPLE {
            assert!(c.take_program(), "vertex-bound: the program");
            sampled += c.sample_now() as u32;
        }
        // Strides from SAMPLE / 2 to 3 SAMPLE / 2 - 1: over 10 SAMPLE primitives, from 6 to 20.
        assert!((6..=20).contains(&sampled), "about one in SAMPLE sampled: {sampled}");
        c.measured(3, Some(ImmChoice::FILL_PX));
        assert!(!c.take_program(), "a sample covering FILL_PX a vertex: split again");
        let skipped = (0..ImmChoice::SAMPLE).filter(|_| !c.measure_now()).count() as u32;
        assert_eq!(skipped, ImmChoice::SAMPLE, "fill-bound: the next SAMPLE split primitives unmeasured");
        assert!(c.measure_now(), "then one measured");
        c.materials_between = true;
        c.measured(3, Some(2.0));
        assert!(c.take_program(), "a glMaterial between program primitives: still the program (per vertex)");
    }

    /// While the samples keep finding short primitives and the same choice, the stride between
    /// them doubles up to 16 times SAMPLE; a change (the colours' choice, a fill-bound
    /// primitive, a long one) goes back to SAMPLE.
    #[test]
    fn samples_grow_rarer_while_the_choice_holds() {
        let mut c = ImmChoice::default();
        // The mean stride over many draws of the sequence, in SAMPLEs.
        let mean = |c: &mut ImmChoice| {
            let n = 400;
            (0..n).map(|_| c.stride() as f64).sum::<f64>() / n as f64 / ImmChoice::SAMPLE as f64
        };
        c.measured(3, Some(0.5));
        assert_eq!(c.calm, 0, "the first measure changes the choice");
        assert!((0.9..1.1).contains(&mean(&mut c)));
        for k in 1..=6 {
            c.measured(3, Some(0.5));
            assert_eq!(c.calm, k.min(ImmChoice::MAX_CALM), "after {k} measures that held");
        }
        // Strides from 2^4 (SAMPLE / 2) to 2^4 (3 SAMPLE / 2 - 1): a mean of about 16.
        assert!((15.0..17.0).contains(&mean(&mut c)), "{}", mean(&mut c));
        c.measured(3, Some(ImmChoice::COLOURS_PX * 40.0));
        assert!(c.fill_now() && c.calm == 0, "the colours' choice changed: sampled often again");
        c.measured(3, Some(ImmChoice::COLOURS_PX * 40.0));
        assert_eq!(c.calm, 1);
        c.measured(3, Some(ImmChoice::FILL_PX));
        assert!(!c.small && c.calm == 0, "fill-bound");
        c.measured(3, Some(2.0));
        c.measured(3, Some(2.0));
        c.measured(ImmChoice::LONG, None);
        assert_eq!(c.calm, 0, "a long primitive");
        // glMaterials between the program's primitives: at most 8 times.
        c.materials_between = true;
        for _ in 0..6 {
            c.measured(3, Some(0.5));
        }
        assert_eq!(c.calm, ImmChoice::MAX_CALM_MATERIALS);
    }

    #[test]
    fn colours_travel_as_varyings_from_a_pixel_a_vertex_on_average() {
        let mut c = ImmChoice::default();
        c.measured(3, Some(ImmChoice::COLOURS_PX * 0.9));
        assert!(c.small && !c.fill_now(), "below COLOURS_PX: colours per fragment");
        c.measured(3, Some(ImmChoice::COLOURS_PX * 3.0));
        // The average: 0.9 + (3.0 - 0.9) / 16 = 1.03 of COLOURS_PX.
        assert!(c.fill_now(), "the average reached COLOURS_PX");
        // Nothing covered: the average falls by a sixteenth each time, 1.03 * (15/16)^k, below
        // a quarter from k = 22.
        for k in 1..=22 {
            c.measured(3, Some(0.0));
            assert_eq!(c.fill_now(), k < 22, "after {k} empty measures");
        }
        c.measured(3, Some(100.0));
        assert!(c.fill && !c.small && !c.fill_now(), "fill-bound: split, no program");
        c.measured(3, Some(2.0));
        c.measured(ImmChoice::LONG, None);
        assert!(c.take_program() && !c.fill_now(), "the run after a long primitive: per fragment");
    }
}
