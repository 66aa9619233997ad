//! Creases (`crease=DEG`): the edges of lit immediate-mode, display-list and array geometry whose two
//! faces turn by more than DEG degrees (`celgl::ink::creases`), inked as lines `outline`
//! pixels wide with the crease program, under the depth test.
//!
//! Immediate mode: from the ink pass's own triangles (the split batch's, which holds the
//! consecutive primitives drawn under one set of matrices, or one primitive's kept vertices on
//! the program and CPU paths). Display lists: from the vertices of the glBegin/glEnd
//! primitives celgl sees while the list compiles, in object space, one crease set per run of
//! primitives with no matrix call or list call between them; stored per list
//! (`crate::lists::Lists::creases`), dropped when the list is compiled again or deleted, and
//! drawn after the list's bands under the modelview matrix each run had (the list's own matrix
//! calls walked from the matrix it is called with). Array draws inside lists are not seen.
//! Array draws (glDrawArrays, glDrawElements, glDrawRangeElements; not glMultiDraw*): from the
//! vertices the draw read, after its bands: the indices (client memory or the element buffer)
//! and the positions from the program's vertex array (client memory or its buffer object,
//! [`array_positions`]), once per draw, only when creases are on.
//!
//! Open surfaces (two-sided lighting, `outline-method=lines|hull`): in place of the back faces
//! (which show there), the border and folds (`celgl::ink::open_outline`) of array draws, from
//! the same vertices, and of display lists, from each run's triangles kept while the list
//! compiled (outlines on), found at each call under the run's modelview and the projection.
//!
//! A line lies on its edge, where the faces' depth equals its own: the crease program moves
//! each vertex towards the eye by twice the line's width in pixel footprints, so the line wins
//! the depth test against faces turned up to atan(4) = 76 degrees from the viewer across its
//! half width, and loses it against any surface in front by more than that.
//! Without GLSL the same lift is done on the CPU ([`lifted`]) and the lines drawn with fixed
//! function in the ink colour ([`Crease`]'s `fixed`).

use super::Draw;
use crate::real::call;
use celgl::gl as e;
use celgl::ops::StateOp;
use celgl::state::GlState;
use glam::{Mat4, Vec3};

/// The crease program built for a colour: its name and lift uniform (None: it failed).
pub type Built = ([u8; 3], Option<(u32, i32)>);

/// One run of a list's primitives: the index of its first draw op in the list, its crease
/// segments, and (where outlines come from the geometry) its triangles, whose open outline is
/// found when the list is called with two-sided lighting (`celgl::ink::open_outline`).
/// Under `outline-method=edges` also the run's edges with their triangles
/// (`celgl::ink::Faces`), found once, for its silhouette at each call.
pub type ListCreases = Vec<(usize, Vec<[Vec3; 2]>, Vec<[Vec3; 3]>, Option<celgl::ink::Faces>)>;

/// The crease program: vertices lifted towards the eye by `u_lift` / |P11| clip w eye units
/// (`u_lift` = 4 N / H: 2 N pixel footprints of 2 w / (|P11| H)), along the view ray under a
/// perspective projection and along +z under an orthographic one.
const VERTEX: &str = "#version 120
uniform float u_lift;
void main() {
    vec4 e = gl_ModelViewMatrix * gl_Vertex;
    vec3 p = e.xyz / e.w;
    float wc = abs((gl_ProjectionMatrix * vec4(p, 1.0)).w);
    vec3 toward = gl_ProjectionMatrix[2][3] != 0.0 ? -normalize(p) : vec3(0.0, 0.0, 1.0);
    p += toward * (u_lift / abs(gl_ProjectionMatrix[1][1]) * wc);
    gl_Position = gl_ProjectionMatrix * vec4(p, 1.0);
    gl_ClipVertex = vec4(p, 1.0);
}
";

fn fragment(rgb: [u8; 3]) -> String {
    let c = rgb.map(|x| x as f32 / 255.0);
    format!("#version 120\nvoid main() {{\n    gl_FragColor = vec4({:?}, {:?}, {:?}, 1.0);\n}}\n", c[0], c[1], c[2])
}

/// What creases are drawn with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crease {
    program: u32,
    lift: i32,
    /// The angle (`crease=DEG`).
    pub degrees: f32,
    /// The line width in pixels (`outline`).
    width: f32,
    /// Without GLSL: fixed-function lines in this colour, lifted on the CPU as the program
    /// lifts them ([`lines`]).
    fixed: Option<[u8; 3]>,
    /// Silhouette edges (`outline-method=edges`): not lifted, `celgl::ink::line_width` wide,
    /// so that, as the back-face method's lines, the half inside the silhouette loses the
    /// depth test to the front surface; open outlines are found as `celgl::ink::
    /// silhouette_edges`.
    flat: bool,
}

impl Crease {
    /// The crease program's lines (`lift`: its uniform's location).
    fn program(program: u32, lift: i32, degrees: f32, width: f32) -> Crease {
        Crease { program, lift, degrees, width, fixed: None, flat: false }
    }

    /// Draws crease segments (object space, under the current matrices) as lines; `st`: the
    /// program's state now (what the fixed-function lines' guards put back).
    pub fn draw(self, st: &GlState, segs: &[[Vec3; 2]]) {
        if segs.is_empty() {
            return;
        }
        let _s = CreaseState::new(self, st);
        lines(segs, self);
    }

    /// The creases of triangles (see `celgl::ink::creases`), drawn.
    pub fn draw_triangles(self, st: &GlState, tris: &[[Vec3; 3]]) {
        self.draw(st, &celgl::ink::creases(tris, self.degrees));
    }
}

/// The segments as lines under the current matrices. Without GLSL ([`Crease::fixed`]) each
/// end point is lifted on the CPU exactly as the crease program lifts it (the matrices and
/// viewport read from the driver: whatever the caller has loaded) and drawn back in object
/// coordinates through the inverse modelview matrix, so no matrix of the program's changes;
/// a singular modelview matrix draws nothing (nothing of the draw shows either).
fn lines(segs: &[[Vec3; 2]], c: Crease) {
    if c.fixed.is_none() {
        call!(glBegin(e::LINES));
        for [a, b] in segs {
            call!(glVertex3f(a.x, a.y, a.z));
            call!(glVertex3f(b.x, b.y, b.z));
        }
        call!(glEnd());
        return;
    }
    let (mut mv, mut p, mut vp) = ([0f32; 16], [0f32; 16], [0i32; 4]);
    call!(glGetFloatv(e::MODELVIEW_MATRIX, mv.as_mut_ptr()));
    call!(glGetFloatv(e::PROJECTION_MATRIX, p.as_mut_ptr()));
    call!(glGetIntegerv(e::VIEWPORT, vp.as_mut_ptr()));
    let (mv, p) = (Mat4::from_cols_array(&mv), Mat4::from_cols_array(&p));
    let lift = if vp[3] > 0 && !c.flat { 4.0 * c.width / vp[3] as f32 } else { 0.0 };
    let Some(pts) = lifted(segs, mv, p, lift) else { return };
    call!(glBegin(e::LINES));
    for v in pts {
        call!(glVertex4f(v.x, v.y, v.z, v.w));
    }
    call!(glEnd());
}

/// The crease program's lift on the CPU: each end point in eye space moved towards the eye by
/// `lift` / |P11| clip w (along the view ray under a perspective projection, along +z under an
/// orthographic one), back in object coordinates (homogeneous). None: the modelview matrix
/// cannot be inverted. End points at eye w = 0 are kept as they are.
pub fn lifted(segs: &[[Vec3; 2]], mv: Mat4, p: Mat4, lift: f32) -> Option<Vec<glam::Vec4>> {
    let inv = mv.inverse();
    let det = mv.determinant();
    if det == 0.0 || !det.is_finite() || !inv.is_finite() {
        return None;
    }
    let perspective = p.z_axis.w != 0.0;
    let p11 = p.y_axis.y.abs();
    let out = segs
        .iter()
        .flatten()
        .map(|a| {
            let eye = mv * a.extend(1.0);
            if eye.w == 0.0 || p11 == 0.0 {
                return a.extend(1.0);
            }
            let mut q = eye.truncate() / eye.w;
            let wc = (p * q.extend(1.0)).w.abs();
            let toward = if perspective { -q.normalize_or_zero() } else { Vec3::Z };
            q += toward * (lift / p11 * wc);
            inv * q.extend(1.0)
        })
        .collect();
    Some(out)
}

/// The crease program bound, lines of the width without stipple or smoothing; put back on
/// drop (fixed function again: the plan passes draws with a program of the program's own
/// through, and a kept toon binding is released before). Without GLSL the fixed-function
/// ink state instead (`scope::FixedInk`: lighting, texturing, fog, colour sum and colour
/// material off, the colour, GL_LEQUAL; put back).
struct CreaseState {
    _wide: super::scope::WideLines,
    fixed: Option<super::scope::FixedInk>,
}

impl CreaseState {
    fn new(c: Crease, st: &GlState) -> CreaseState {
        let wide = super::scope::WideLines::set(c.width);
        if let Some(rgb) = c.fixed {
            return CreaseState { _wide: wide, fixed: Some(super::scope::FixedInk::set(st, rgb)) };
        }
        call!(glUseProgram(c.program));
        let mut vp = [0i32; 4];
        call!(glGetIntegerv(e::VIEWPORT, vp.as_mut_ptr()));
        call!(glUniform1f(c.lift, if vp[3] > 0 && !c.flat { 4.0 * c.width / vp[3] as f32 } else { 0.0 }));
        CreaseState { _wide: wide, fixed: None }
    }
}

impl Drop for CreaseState {
    fn drop(&mut self) {
        if self.fixed.is_none() {
            call!(glUseProgram(0)); // then the lines' state, as the field drops
        }
    }
}

/// A list's primitives as they compile, for its creases.
#[derive(Default)]
pub struct CreaseRec {
    /// The primitive in progress: its mode and vertices.
    cur: Option<(u32, Vec<[f32; 4]>)>,
    /// The triangles of the run so far, and the op index of its first draw.
    run: Vec<[Vec3; 3]>,
    run_at: usize,
    /// Creases are on (else only the triangles are kept).
    creases: bool,
    /// The runs' triangles are kept (outline-method lines, hull or edges).
    keep_triangles: bool,
    /// The runs' edges are found (`outline-method=edges`).
    faces: bool,
    out: ListCreases,
}

/// At most this many vertices of a list are kept for its creases (a longer list gets creases
/// for its first runs only).
const MAX_LIST_VERTICES: usize = 1 << 20;

impl CreaseRec {
    fn close_run(&mut self, degrees: f32) {
        if !self.run.is_empty() {
            let segs = if self.creases { celgl::ink::creases(&self.run, degrees) } else { Vec::new() };
            let faces = self.faces.then(|| celgl::ink::Faces::new(&self.run));
            let tris = if self.keep_triangles { std::mem::take(&mut self.run) } else { Vec::new() };
            if !segs.is_empty() || !tris.is_empty() {
                self.out.push((self.run_at, segs, tris, faces));
            }
            self.run.clear();
        }
    }
}

/// Whether a recorded op ends a run of primitives under one matrix.
fn breaks_run(op: &StateOp) -> bool {
    matches!(
        op,
        StateOp::MatrixMode(_)
            | StateOp::LoadMatrix(_)
            | StateOp::MultMatrix(_)
            | StateOp::PushMatrix
            | StateOp::PopMatrix
            | StateOp::CallList(_)
            | StateOp::CallListOffset(_)
    )
}

impl Draw {
    /// The crease program (built on first use) for `crease=DEG`; None where off or it cannot be.
    pub(super) fn crease(&mut self) -> Option<Crease> {
        let degrees = self.crease_deg?;
        self.edge_lines(degrees)
    }

    /// The crease program's lines (built on first use), `outline` pixels wide in the outline
    /// colour, for creases of `degrees` or (0) any edges; without GLSL fixed-function lines
    /// lifted on the CPU ([`Crease::fixed`]); None without outlines or where the program
    /// failed.
    pub(super) fn edge_lines(&mut self, degrees: f32) -> Option<Crease> {
        let (width, rgb, _) = self.outline;
        if width == 0 {
            return None;
        }
        if !self.gpu()?.glsl {
            let fixed = Some(rgb);
            return Some(Crease { program: 0, lift: -1, degrees, width: width as f32, fixed, flat: false });
        }
        if let Some((c, p)) = self.crease_program {
            if c == rgb {
                return p.map(|(program, lift)| Crease::program(program, lift, degrees, width as f32));
            }
            if let Some((old, _)) = p {
                call!(glDeleteProgram(old));
            }
        }
        let g = self.gpu().filter(|g| g.glsl)?;
        let p = match crate::shader::build_from(g.glow(), VERTEX, &fragment(rgb)) {
            Ok(p) => {
                let id = p.0.get();
                let mut lift = -1;
                if let Some(f) = crate::real::gl().glGetUniformLocation {
                    // SAFETY: a linked program of this context and a NUL-terminated name.
                    lift = unsafe { f(id, c"u_lift".as_ptr()) };
                }
                Some((id, lift))
            }
            Err(log) => {
                crate::config::log(&format!("cannot build the crease program: {}", log.trim()));
                None
            }
        };
        self.crease_program = Some((rgb, p));
        p.map(|(program, lift)| Crease::program(program, lift, degrees, width as f32))
    }

    /// The lines of open outlines for a draw lit with `st`: two-sided, the open surface's
    /// border and folds ([`Draw::edge_lines`]); one-sided under `outline-method=edges`, its
    /// silhouette edges ([`Crease::flat`]); None otherwise or where they cannot be drawn.
    pub(super) fn open_lines(&mut self, st: &GlState) -> Option<Crease> {
        let flat = self.open_kind(st)?;
        let c = self.edge_lines(0.0)?;
        Some(if flat { Crease { width: celgl::ink::line_width(self.outline.0), flat: true, ..c } } else { c })
    }

    /// Whether draws lit with `st` are outlined by open-outline lines ([`Draw::open_lines`])
    /// instead of being drawn again.
    pub(super) fn outlined_by_edges(&self, st: &GlState) -> bool {
        self.open_kind(st).is_some()
    }

    /// How draws lit with `st` are outlined by lines from their triangles: Some(false) the
    /// open surface's border and folds (two-sided), Some(true) the silhouette edges
    /// (`outline-method=edges`), None neither (drawn again, or screen outlines).
    fn open_kind(&self, st: &GlState) -> Option<bool> {
        use celgl::settings::OutlineMethod;
        match self.outline.2 {
            OutlineMethod::Screen => None,
            _ if st.lighting.model.two_side => Some(false),
            OutlineMethod::Edges => Some(true),
            _ => None,
        }
    }

    /// glNewList: the list's primitives are recorded for its creases when creases are on, and
    /// for its open outline when outlines come from the geometry (`lines`, `hull`).
    pub fn crease_list_begin(&mut self) {
        let keep_triangles = self.outline.2 != celgl::settings::OutlineMethod::Screen;
        let creases = self.crease_deg.is_some();
        let faces = self.outline.2 == celgl::settings::OutlineMethod::Edges;
        self.crease_rec = (self.outline.0 > 0 && (creases || keep_triangles)).then(|| CreaseRec {
            creases,
            keep_triangles,
            faces,
            ..CreaseRec::default()
        });
    }

    /// glBegin while a list compiles; `at`: the index of its draw op in the list.
    pub fn crease_begin(&mut self, mode: u32, at: usize) {
        if let Some(r) = self.crease_rec.as_mut() {
            if celgl::split::output_for(mode) == Some(celgl::split::Output::Triangles) {
                if r.run.is_empty() {
                    r.run_at = at;
                }
                r.cur = Some((mode, Vec::new()));
            }
        }
    }

    /// A vertex while a list compiles (the caller forwards it).
    #[inline]
    pub(super) fn crease_vertex(&mut self, v: [f32; 4]) {
        if let Some((_, verts)) = self.crease_rec.as_mut().and_then(|r| r.cur.as_mut()) {
            if verts.len() < MAX_LIST_VERTICES {
                verts.push(v);
            }
        }
    }

    /// glEnd while a list compiles.
    #[inline]
    pub(super) fn crease_end(&mut self) {
        if let Some(r) = self.crease_rec.as_mut() {
            if let Some((mode, verts)) = r.cur.take() {
                if r.run.len() < MAX_LIST_VERTICES {
                    r.run.extend(celgl::ink::triangles_of(mode, &verts));
                }
            }
        }
    }

    /// An op recorded into the list being compiled: a matrix or list call ends the run.
    #[inline]
    pub fn crease_recorded(&mut self, op: &StateOp) {
        if self.crease_rec.is_none() {
            return;
        }
        let degrees = self.crease_deg.unwrap_or(180.0);
        if let Some(r) = self.crease_rec.as_mut().filter(|_| breaks_run(op)) {
            r.close_run(degrees);
        }
    }

    /// glEndList: the list's creases (empty: none).
    pub fn crease_list_end(&mut self) -> ListCreases {
        let degrees = self.crease_deg.unwrap_or(180.0);
        match self.crease_rec.take() {
            Some(mut r) => {
                r.cur = None;
                r.close_run(degrees);
                r.out
            }
            None => Vec::new(),
        }
    }

    /// Whether a list being compiled records its primitives (creases, or triangles for open
    /// outlines).
    pub fn crease_recording(&self) -> bool {
        self.crease_rec.is_some()
    }

    /// An array draw's vertices (`mode`, positions as the driver read them) while a list
    /// compiles, recorded as a glBegin/glEnd primitive of the draw op at `at`.
    pub fn crease_primitive(&mut self, mode: u32, verts: &[[f32; 4]], at: usize) {
        self.crease_begin(mode, at);
        if let Some((_, kept)) = self.crease_rec.as_mut().and_then(|r| r.cur.as_mut()) {
            kept.extend_from_slice(&verts[..verts.len().min(MAX_LIST_VERTICES)]);
        }
        self.crease_end();
    }

    /// Whether the vertices of a list being compiled are wanted.
    #[inline]
    pub(super) fn crease_takes_vertices(&self) -> bool {
        self.crease_rec.as_ref().is_some_and(|r| r.cur.is_some())
    }

    /// After lists the plan shaded were called: their creases drawn under the modelview
    /// matrix each run had, walked from `st` (the state they were called with). `of` gives a
    /// list's ops and creases.
    pub fn list_creases<'a>(
        &mut self,
        state: &GlState,
        st: CalledWith,
        names: impl IntoIterator<Item = u32>,
        of: &impl Fn(u32) -> (Option<&'a [StateOp]>, Option<&'a ListCreases>),
    ) {
        if !st.drawable || (self.crease_deg.is_none() && !st.open) {
            return;
        }
        let mut runs: Vec<WalkedRun<'a>> = Vec::new();
        let mut w = Walk { mode: st.mode, stack: vec![st.modelview] };
        for l in names {
            w.list(l, 0, of, &mut runs);
        }
        if runs.is_empty() {
            return;
        }
        let Some(c) = self.edge_lines(self.crease_deg.unwrap_or(0.0)) else { return };
        let open = if st.open { self.open_lines(state) } else { None };
        self.release_kept();
        let mut st = st;
        let mut mode = 0i32;
        call!(glGetIntegerv(e::MATRIX_MODE, &mut mode));
        st.mode_after = mode as u32;
        if st.mode_after != e::MODELVIEW {
            call!(glMatrixMode(e::MODELVIEW));
        }
        call!(glPushMatrix());
        if self.crease_deg.is_some() {
            let _s = CreaseState::new(c, state);
            for (m, segs, ..) in &runs {
                call!(glLoadMatrixf(m.to_cols_array().as_ptr()));
                lines(segs, c);
            }
        }
        if let Some(o) = open {
            let ccw = front_ccw();
            let _s = CreaseState::new(o, state);
            for (m, _, tris, faces) in &runs {
                call!(glLoadMatrixf(m.to_cols_array().as_ptr()));
                let mvp = st.projection * *m;
                match faces.filter(|_| o.flat) {
                    Some(f) => lines(&o.lengthened(f.silhouette(mvp, ccw), mvp), o),
                    None => lines(&o.open_outline(tris, mvp, ccw), o),
                }
            }
        }
        call!(glPopMatrix());
        if st.mode_after != e::MODELVIEW {
            call!(glMatrixMode(st.mode_after));
        }
    }

    /// Whether creases are on (`crease=DEG` and an outline width).
    pub fn creases_on(&self) -> bool {
        self.crease_deg.is_some() && self.outline.0 > 0
    }
}

/// What list creases need of the state lists are called with.
#[derive(Clone, Copy)]
pub struct CalledWith {
    modelview: Mat4,
    mode: u32,
    /// The matrix mode after the lists (set again after the creases).
    mode_after: u32,
    /// Under the depth test, filled, with a free place on the modelview stack.
    drawable: bool,
    /// The projection (open outlines are found through it).
    projection: Mat4,
    /// The lists' open outlines are drawn ([`CalledWith::with_open`]).
    open: bool,
}

impl CalledWith {
    /// From the state before the lists' effects are replayed (the matrix mode after them is
    /// taken at drawing time from the driver's state: the lists may change it).
    pub fn of(st: &GlState) -> CalledWith {
        CalledWith {
            modelview: st.modelview.top(),
            mode: st.transform.matrix_mode,
            mode_after: st.transform.matrix_mode,
            drawable: st.depth_test
                && st.polygon_mode == [e::FILL; 2]
                && st.modelview.depth() < e::MAX_MODELVIEW_STACK_DEPTH,
            projection: st.projection.top(),
            open: false,
        }
    }

    /// With the lists' open outlines drawn too.
    pub fn with_open(self, open: bool) -> CalledWith {
        CalledWith { open, ..self }
    }
}

/// A run of a list met on the walk: the modelview it draws under, its creases, its triangles,
/// its edges.
type WalkedRun<'a> = (Mat4, &'a [[Vec3; 2]], &'a [[Vec3; 3]], Option<&'a celgl::ink::Faces>);

/// The modelview matrix through a list's ops.
struct Walk {
    mode: u32,
    stack: Vec<Mat4>,
}

impl Walk {
    fn set_top(&mut self, m: Mat4) {
        if let Some(t) = self.stack.last_mut() {
            *t = m;
        }
    }

    fn list<'a>(
        &mut self,
        l: u32,
        nesting: usize,
        of: &impl Fn(u32) -> (Option<&'a [StateOp]>, Option<&'a ListCreases>),
        out: &mut Vec<WalkedRun<'a>>,
    ) {
        let (Some(ops), creases) = of(l) else { return };
        if nesting >= 8 {
            return;
        }
        let mut next = creases.map(|c| c.iter().peekable());
        for (i, op) in ops.iter().enumerate() {
            let mv = self.mode == e::MODELVIEW;
            let top = *self.stack.last().expect("never empty");
            match *op {
                StateOp::MatrixMode(m) => self.mode = m,
                StateOp::LoadMatrix(m) if mv => self.set_top(m),
                StateOp::MultMatrix(m) if mv => self.set_top(top * m),
                StateOp::PushMatrix if mv => self.stack.push(top),
                StateOp::PopMatrix if mv && self.stack.len() > 1 => {
                    self.stack.pop();
                }
                StateOp::CallList(n) => self.list(n, nesting + 1, of, out),
                StateOp::Draw => {
                    if let Some(it) = next.as_mut() {
                        while it.peek().is_some_and(|(at, ..)| *at < i) {
                            it.next();
                        }
                        if let Some((_, segs, tris, faces)) = it.next_if(|(at, ..)| *at == i) {
                            out.push((top, segs, tris, faces.as_ref()));
                        }
                    }
                }
                _ => {}
            }
        }
    }
}

impl Draw {
    /// After an array draw the program was bound for: its crease ink, where the plan has an ink
    /// pass and creases are on (call before `program_end`, which takes the ink pass).
    pub fn array_crease(&mut self) -> Option<Crease> {
        if !self.ink_after {
            return None;
        }
        self.crease()
    }

    /// Whether lists the program was bound for (or, without GLSL, left stock with the
    /// fixed-function outline pending) are outlined by lines from their triangles: two-sided
    /// lighting (their open outline) or `outline-method=edges` (their silhouette edges), the
    /// plan's ink pass. Call before `ink_again`/`fixed_ink_again`.
    pub fn list_open_outline(&self, st: &GlState) -> bool {
        (self.ink_after || self.fixed_ink_after) && self.outlined_by_edges(st)
    }

    /// After a two-sided array draw the program was bound for, where the plan has an ink pass
    /// and silhouettes come from the geometry (`lines`, `hull`): the lines its open surface's
    /// outline is drawn with (`celgl::ink::open_outline`), in place of the back faces (which
    /// show there). Call before `program_end`.
    pub fn array_open_outline(&mut self, st: &GlState) -> Option<Crease> {
        if !self.ink_after {
            return None;
        }
        self.open_lines(st)
    }
}

impl Crease {
    /// The outline of the open surface `tris` (object space) under the current matrices `st`
    /// follows, drawn.
    pub fn draw_open_outline(self, st: &GlState, tris: &[[Vec3; 3]]) {
        let mvp = st.projection.top() * st.modelview.top();
        let ccw = self.flat && front_ccw();
        self.draw(st, &self.open_outline(tris, mvp, ccw));
    }

    /// The open outline of `tris` seen through `mvp`: its silhouette edges where these lines
    /// are [`Crease::flat`] (`ccw`: glFrontFace's winding), else its border and folds.
    fn open_outline(self, tris: &[[Vec3; 3]], mvp: Mat4, ccw: bool) -> Vec<[Vec3; 2]> {
        if self.flat {
            self.lengthened(celgl::ink::silhouette_edges(tris, mvp, ccw), mvp)
        } else {
            celgl::ink::open_outline(tris, mvp)
        }
    }
}

impl Crease {
    /// Whether these are silhouette-edge lines (`outline-method=edges`, one-sided).
    pub fn silhouette(self) -> bool {
        self.flat
    }

    /// Silhouette segments lengthened by half the line's width at each end on the current
    /// viewport (`celgl::ink::lengthened`: their joints closed).
    fn lengthened(self, mut segs: Vec<[Vec3; 2]>, mvp: Mat4) -> Vec<[Vec3; 2]> {
        let mut vp = [0i32; 4];
        call!(glGetIntegerv(e::VIEWPORT, vp.as_mut_ptr()));
        celgl::ink::lengthened(&mut segs, mvp, [vp[2] as f32, vp[3] as f32], self.width / 2.0);
        segs
    }
}

/// Whether front faces wind counter-clockwise (glFrontFace, which the model does not follow:
/// asked of the driver).
fn front_ccw() -> bool {
    let mut f = e::CCW as i32;
    call!(glGetIntegerv(e::FRONT_FACE, &mut f));
    f as u32 != e::CW
}

/// At most this many bytes of a vertex array are read for an array draw's creases (a larger
/// span gets none).
const MAX_ARRAY_BYTES: usize = 64 << 20;

/// The positions of an array draw's vertices (`indices`, in draw order), read from the
/// program's vertex array as the driver reads it: client memory, or the range of its buffer
/// object (glGetBufferSubData, the program's GL_ARRAY_BUFFER binding put back). None where
/// the array is off, of a type GL does not take for positions, mapped, or past its buffer, or
/// the draw has more than `ink::MAX_KEPT` vertices.
pub fn array_positions(indices: &[u32]) -> Option<Vec<[f32; 4]>> {
    if indices.is_empty() || indices.len() >= super::ink::MAX_KEPT {
        return None;
    }
    let mut on = 0u8;
    call!(glGetBooleanv(e::VERTEX_ARRAY, &mut on));
    if on == 0 {
        return None;
    }
    let (mut size, mut ty, mut stride, mut buffer) = (4, 0, 0, 0);
    let mut ptr: *mut std::ffi::c_void = std::ptr::null_mut();
    call!(glGetIntegerv(e::VERTEX_ARRAY_SIZE, &mut size));
    call!(glGetIntegerv(e::VERTEX_ARRAY_TYPE, &mut ty));
    call!(glGetIntegerv(e::VERTEX_ARRAY_STRIDE, &mut stride));
    call!(glGetIntegerv(e::VERTEX_ARRAY_BUFFER_BINDING, &mut buffer));
    call!(glGetPointerv(e::VERTEX_ARRAY_POINTER, &mut ptr));
    let elem = match ty as u32 {
        e::SHORT => 2,
        e::INT | e::FLOAT => 4,
        e::DOUBLE => 8,
        _ => return None,
    };
    let size = size.clamp(2, 4) as usize;
    let step = if stride > 0 { stride as usize } else { size * elem };
    let (lo, hi) = indices.iter().fold((u32::MAX, 0), |(lo, hi), &i| (lo.min(i), hi.max(i)));
    let start = (lo as usize).checked_mul(step)?;
    let len = ((hi - lo) as usize).checked_mul(step)?.checked_add(size * elem)?;
    if len > MAX_ARRAY_BYTES {
        return None;
    }
    let owned;
    let bytes: &[u8] = if buffer == 0 {
        if ptr.is_null() {
            return None;
        }
        // SAFETY: the GL contract for the draw the driver has just made from this array: every
        // index's vertex, `size` components of the array's type at pointer + index * stride,
        // lies in the program's memory, so the span from the lowest index's to the end of the
        // highest's does (the driver read it).
        unsafe { std::slice::from_raw_parts((ptr as *const u8).add(start), len) }
    } else {
        owned = buffer_bytes(buffer as u32, (ptr as usize).checked_add(start)?, len)?;
        &owned
    };
    let comp = |v: &[u8], k: usize| -> f32 {
        let b = &v[k * elem..(k + 1) * elem];
        match elem {
            2 => i16::from_ne_bytes([b[0], b[1]]) as f32,
            8 => f64::from_ne_bytes(b.try_into().expect("8 bytes")) as f32,
            _ if ty as u32 == e::INT => i32::from_ne_bytes(b.try_into().expect("4 bytes")) as f32,
            _ => f32::from_ne_bytes(b.try_into().expect("4 bytes")),
        }
    };
    let mut out = Vec::with_capacity(indices.len());
    for &i in indices {
        let at = (i - lo) as usize * step;
        let v = &bytes[at..at + size * elem];
        let mut p = [0.0, 0.0, 0.0, 1.0];
        for (k, c) in p.iter_mut().enumerate().take(size) {
            *c = comp(v, k);
        }
        out.push(p);
    }
    Some(out)
}

/// `len` bytes at `offset` of buffer object `name`, read with GL_ARRAY_BUFFER bound to it for
/// the read (the program's binding put back); None where it is mapped or too small.
fn buffer_bytes(name: u32, offset: usize, len: usize) -> Option<Vec<u8>> {
    let real = crate::real::gl();
    let (param, read) = (real.glGetBufferParameteriv?, real.glGetBufferSubData?);
    let mut bound = 0;
    call!(glGetIntegerv(e::ARRAY_BUFFER_BINDING, &mut bound));
    call!(glBindBuffer(e::ARRAY_BUFFER, name));
    let (mut have, mut mapped) = (0, 0);
    // SAFETY: queries of the bound array buffer, each writing one integer.
    unsafe {
        param(e::ARRAY_BUFFER, e::BUFFER_SIZE, &mut have);
        param(e::ARRAY_BUFFER, e::BUFFER_MAPPED, &mut mapped);
    }
    let fits = mapped == 0 && offset.checked_add(len).is_some_and(|end| end <= have.max(0) as usize);
    let out = fits.then(|| {
        let mut v = vec![0u8; len];
        // SAFETY: a range inside the bound, unmapped buffer, into `v` of that length.
        unsafe { read(e::ARRAY_BUFFER, offset as isize, len as isize, v.as_mut_ptr().cast()) };
        v
    });
    call!(glBindBuffer(e::ARRAY_BUFFER, bound as u32));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CPU lift is the crease program's: along +z under glOrtho, along the eye ray under a
    /// perspective projection, by lift / |P11| clip w eye units; back in object space.
    #[test]
    fn the_cpu_lift_moves_end_points_towards_the_eye_as_the_program_does() {
        let seg = [[Vec3::new(0.5, 0.0, -1.0), Vec3::new(0.0, 0.5, -1.0)]];
        let ortho = Mat4::orthographic_rh_gl(-1.2, 1.2, -1.2, 1.2, -10.0, 10.0);
        let mv = Mat4::from_scale(Vec3::splat(2.0));
        let out = lifted(&seg, mv, ortho, 0.1).expect("invertible");
        // Eye z of (0.5, 0, -1) is -2; lifted by 0.1 / (1 / 1.2) * 1 = 0.12 towards +z, so
        // -1.88 in eye space, -0.94 in object space.
        let a = out[0].truncate() / out[0].w;
        assert!((a - Vec3::new(0.5, 0.0, -0.94)).length() < 1e-5, "{a}");
        let persp = Mat4::perspective_rh_gl(1.0, 1.0, 0.1, 100.0);
        let out = lifted(&seg, Mat4::IDENTITY, persp, 0.1).expect("invertible");
        let a = out[0].truncate() / out[0].w;
        let p = seg[0][0];
        // Along the ray: towards the origin, by 0.1 / P11 * w_clip (w_clip = -z = 1).
        let want = p - p.normalize() * (0.1 / persp.y_axis.y * 1.0);
        assert!((a - want).length() < 1e-5, "{a} {want}");
        assert!(lifted(&seg, Mat4::ZERO, ortho, 0.1).is_none(), "singular modelview: none");
    }
}
