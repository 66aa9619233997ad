//! Claes-style band splitting (Claes et al. 2001, the seed's "sub-division"): each triangle
//! whose vertices fall in different bands is cut along the iso-lines of the linearly
//! interpolated signed t = L.n, and every piece is filled with its band's colour. The boundary
//! is exactly where the per-vertex mode puts it (linear interpolation of the signed t, which is
//! also perspective-correct because the cut is made in object space), but nothing varies per
//! fragment but the colour: no ramp texture, no per-pixel program.

use crate::gl::{self, GLenum};
use crate::ramp::Ramp;
use glam::Vec3;

/// Floats of one input vertex: position (4), texture coordinate (4), shadow colour (3), lit
/// colour (3), alpha, t.
pub const IN: usize = 16;
/// Floats of one input vertex with several lights ([`VtxMulti`]): as [`Vtx`], then the t of
/// lights 1 to 7 and the factor f of lights 0 to 7 ([`t_slot`], [`f_slot`]); the colour slots
/// hold the band-independent colour (unclamped, [`BASE`]) and the diffuse material ([`DM`]).
pub const IN_MULTI: usize = 32;
/// 32-bit words of one output vertex: position (4 floats), colour (4 bytes, RGBA in memory
/// order), and, for textured primitives, the texture coordinate (4 floats). Compact, because
/// the driver copies every vertex of a client-array draw.
pub const OUT_PLAIN: usize = 5;
/// Words of a textured output vertex.
pub const OUT_TEX: usize = 9;

/// Words per output vertex.
pub const fn out_words(textured: bool) -> usize {
    if textured {
        OUT_TEX
    } else {
        OUT_PLAIN
    }
}

/// Floats of one input vertex with specular highlights ([`VtxSpec`]): the slots of
/// [`VtxMulti`] (one light: [`Vtx`]'s, with the light's factor in `f_slot(0)`), the face
/// ([`FACE`]: 0 front, 1 back) and each light's specular term ([`s_slot`]).
pub const IN_SPEC: usize = 40;
/// The face of a [`VtxSpec`] (0.0 front, 1.0 back): which material's specular products its
/// highlights add.
pub const FACE: usize = 31;

/// The slot of the specular term (N.H)^shininess of the `k`-th enabled light in a [`VtxSpec`]
/// (-1 where GL adds no specular).
pub const fn s_slot(k: usize) -> usize {
    IN_MULTI + k
}

/// An input vertex.
pub type Vtx = [f32; IN];
/// An input vertex of a primitive with specular highlights.
pub type VtxSpec = [f32; IN_SPEC];
/// An input vertex with several lights (each its own band).
pub type VtxMulti = [f32; IN_MULTI];

/// Offsets into [`Vtx`].
pub const POS: usize = 0;
pub const TEX: usize = 4;
pub const CS: usize = 8;
pub const CI: usize = 11;
pub const ALPHA: usize = 14;
pub const T: usize = 15;
/// With several lights: the base colour e_m + a_m (a_scene + sum f_i a_i), unclamped.
pub const BASE: usize = CS;
/// With several lights: the diffuse material d_m.
pub const DM: usize = CI;

/// The slot of the t of the `k`-th enabled light (light 0's is [`T`]).
pub const fn t_slot(k: usize) -> usize {
    T + k
}

/// The slot of the factor f of the `k`-th enabled light.
pub const fn f_slot(k: usize) -> usize {
    T + crate::gl::MAX_LIGHTS + k
}

/// What the pieces are drawn as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Output {
    Triangles,
    Lines,
    Points,
}

impl Output {
    /// The GL primitive to draw the output with.
    pub fn gl_mode(self) -> GLenum {
        match self {
            Output::Triangles => gl::TRIANGLES,
            Output::Lines => gl::LINES,
            Output::Points => gl::POINTS,
        }
    }
}

/// The output primitive for a glBegin mode; None for invalid modes.
pub fn output_for(mode: GLenum) -> Option<Output> {
    match mode {
        gl::POINTS => Some(Output::Points),
        gl::LINES | gl::LINE_STRIP | gl::LINE_LOOP => Some(Output::Lines),
        gl::TRIANGLES | gl::TRIANGLE_STRIP | gl::TRIANGLE_FAN | gl::QUADS | gl::QUAD_STRIP | gl::POLYGON => {
            Some(Output::Triangles)
        }
        _ => None,
    }
}

/// Calls `f` with the vertex indices of each triangle (or segment, or point) a glBegin mode
/// makes of `n` vertices, keeping GL's winding.
pub fn for_each_primitive(mode: GLenum, n: usize, mut f: impl FnMut(&[usize])) {
    match mode {
        gl::POINTS => (0..n).for_each(|i| f(&[i])),
        gl::LINES => (0..n / 2).for_each(|i| f(&[2 * i, 2 * i + 1])),
        gl::LINE_STRIP => (1..n).for_each(|i| f(&[i - 1, i])),
        gl::LINE_LOOP => {
            (1..n).for_each(|i| f(&[i - 1, i]));
            if n > 2 {
                f(&[n - 1, 0]);
            }
        }
        gl::TRIANGLES => (0..n / 3).for_each(|i| f(&[3 * i, 3 * i + 1, 3 * i + 2])),
        gl::TRIANGLE_STRIP => {
            (2..n).for_each(|i| if i % 2 == 0 { f(&[i - 2, i - 1, i]) } else { f(&[i - 1, i - 2, i]) })
        }
        gl::TRIANGLE_FAN | gl::POLYGON => (2..n).for_each(|i| f(&[0, i - 1, i])),
        gl::QUADS => (0..n / 4).for_each(|q| {
            let b = 4 * q;
            f(&[b, b + 1, b + 2]);
            f(&[b, b + 2, b + 3]);
        }),
        gl::QUAD_STRIP => (0..n.saturating_sub(2) / 2).for_each(|q| {
            let b = 2 * q;
            f(&[b, b + 1, b + 3]);
            f(&[b, b + 3, b + 2]);
        }),
        _ => {}
    }
}

/// Calls `f` with the vertex indices of each primitive that the `c`-th vertex of a glBegin
/// `mode` completes (`c` counts from 1), in [`for_each_primitive`]'s order. A line loop's
/// closing segment is not among them: it comes at the end ([`PrimStream::finish`]).
pub fn for_each_completed(mode: GLenum, c: usize, mut f: impl FnMut(&[usize])) {
    let i = c.wrapping_sub(1);
    match mode {
        gl::POINTS if c >= 1 => f(&[i]),
        gl::LINES if c >= 2 && c & 1 == 0 => f(&[i - 1, i]),
        gl::LINE_STRIP | gl::LINE_LOOP if c >= 2 => f(&[i - 1, i]),
        gl::TRIANGLES if c >= 3 && c / 3 * 3 == c => f(&[i - 2, i - 1, i]),
        gl::TRIANGLE_STRIP if c >= 3 => {
            if i & 1 == 0 {
                f(&[i - 2, i - 1, i])
            } else {
                f(&[i - 1, i - 2, i])
            }
        }
        gl::TRIANGLE_FAN | gl::POLYGON if c >= 3 => f(&[0, i - 1, i]),
        gl::QUADS if c >= 4 && c & 3 == 0 => {
            let b = c - 4;
            f(&[b, b + 1, b + 2]);
            f(&[b, b + 2, b + 3]);
        }
        gl::QUAD_STRIP if c >= 4 && c & 1 == 0 => {
            let b = c - 4;
            f(&[b, b + 1, b + 3]);
            f(&[b, b + 3, b + 2]);
        }
        _ => {}
    }
}

/// A glBegin/glEnd primitive decomposed as its vertices arrive, holding a bounded window of
/// them however long the primitive is: the vertices since the last [`PrimStream::drain`],
/// the three before (every mode's next primitive needs at most the three latest vertices)
/// and the first (fans, polygons and line loops). Draining at any points and finishing gives
/// exactly [`for_each_primitive`]'s primitives in its order.
#[derive(Clone, Debug)]
pub struct PrimStream<V> {
    mode: GLenum,
    window: Vec<V>,
    /// The index in the primitive of `window[0]`.
    base: usize,
    /// Vertices whose primitives have been given out.
    done: usize,
    first: Option<V>,
}

impl<V: Clone> PrimStream<V> {
    /// Vertices to keep before a drain is due ([`PrimStream::full`]).
    pub const CHUNK: usize = 4096;

    /// An empty stream.
    pub fn new() -> Self {
        PrimStream { mode: gl::POINTS, window: Vec::new(), base: 0, done: 0, first: None }
    }

    /// Starts a primitive of `mode` (forgetting anything of the last one).
    pub fn begin(&mut self, mode: GLenum) {
        self.mode = mode;
        self.window.clear();
        self.base = 0;
        self.done = 0;
        self.first = None;
    }

    /// The primitive's mode.
    pub fn mode(&self) -> GLenum {
        self.mode
    }

    /// Vertices so far.
    pub fn len(&self) -> usize {
        self.base + self.window.len()
    }

    /// Whether no vertex has arrived.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Appends a vertex.
    #[inline]
    pub fn push(&mut self, v: V) {
        self.window.push(v);
    }

    /// Whether enough vertices wait that the caller should drain.
    #[inline]
    pub fn full(&self) -> bool {
        self.window.len() >= Self::CHUNK
    }

    /// Gives `f` the vertices of every primitive completed since the last drain, then keeps
    /// only what later primitives can still need.
    pub fn drain(&mut self, mut f: impl FnMut(&[&V])) {
        self.give_completed(&mut f);
        let keep = 3.min(self.window.len());
        // Only fans, polygons and line loops go back to the first vertex.
        let needs_first = matches!(self.mode, gl::TRIANGLE_FAN | gl::POLYGON | gl::LINE_LOOP);
        if needs_first && self.first.is_none() && !self.window.is_empty() && self.base == 0 {
            self.first = Some(self.window[0].clone());
        }
        let cut = self.window.len() - keep;
        self.window.drain(..cut);
        self.base += cut;
    }

    /// glEnd: drains, closes a line loop, and forgets the primitive.
    pub fn finish(&mut self, mut f: impl FnMut(&[&V])) {
        // As a drain, without keeping anything for later primitives: there are none.
        self.give_completed(&mut f);
        let n = self.len();
        if self.mode == gl::LINE_LOOP && n > 2 {
            self.give(&[n - 1, 0], &mut f);
        }
        self.begin(self.mode);
    }

    /// Gives `f` the primitives completed since the last drain.
    #[inline]
    fn give_completed(&mut self, f: &mut impl FnMut(&[&V])) {
        let n = self.len();
        match self.mode {
            gl::TRIANGLES => self.give_independent::<3>(n, f),
            gl::QUADS => self.give_independent::<4>(n, f),
            _ => {
                for c in self.done + 1..=n {
                    for_each_completed(self.mode, c, |idx| self.give(idx, f));
                }
            }
        }
        self.done = n;
    }

    /// [`PrimStream::give_completed`] of independent triangles (`W` = 3) or quads (4): the
    /// primitives that end at a multiple of `W` in `done + 1 ..= n`, taken straight from the
    /// window, without asking [`for_each_completed`] at every vertex (the short primitives of
    /// immediate mode, one glBegin per triangle or quad, pay that per primitive). A primitive
    /// not complete at the last drain had at most `W - 1` <= 3 vertices then, all of which the
    /// window kept: all its vertices are in the window.
    #[inline]
    fn give_independent<const W: usize>(&self, n: usize, f: &mut impl FnMut(&[&V])) {
        let mut c = (self.done / W + 1) * W;
        while c <= n {
            let a = c - W - self.base;
            let v = &self.window[a..a + W];
            f(&[&v[0], &v[1], &v[2]]);
            if W == 4 {
                f(&[&v[0], &v[2], &v[3]]);
            }
            c += W;
        }
    }

    fn give(&self, idx: &[usize], f: &mut impl FnMut(&[&V])) {
        let at = |j: usize| -> &V {
            if j >= self.base {
                &self.window[j - self.base]
            } else {
                debug_assert_eq!(j, 0, "only the first vertex is kept from before the window");
                self.first.as_ref().expect("the first vertex is kept")
            }
        };
        match *idx {
            [a] => f(&[at(a)]),
            [a, b] => f(&[at(a), at(b)]),
            [a, b, c] => f(&[at(a), at(b), at(c)]),
            _ => {}
        }
    }
}

impl<V: Clone> Default for PrimStream<V> {
    fn default() -> Self {
        Self::new()
    }
}

/// The point where the edge a-b crosses t = c. Computed from the endpoints in a canonical
/// order, so the two triangles that share an edge get the same point (no cracks).
#[inline]
fn crossing(a: &Vtx, b: &Vtx, c: f32) -> Vtx {
    crossing_at(a, b, c, T)
}

/// [`crossing`] of the value in `slot`, for vertices of any width.
#[inline]
fn crossing_at<const W: usize>(a: &[f32; W], b: &[f32; W], c: f32, slot: usize) -> [f32; W] {
    let (a, b) = if key(a) <= key(b) { (a, b) } else { (b, a) };
    let d = b[slot] - a[slot];
    let s = if d != 0.0 { ((c - a[slot]) / d).clamp(0.0, 1.0) } else { 0.0 };
    let mut v = [0.0; W];
    for k in 0..W {
        v[k] = a[k] + (b[k] - a[k]) * s;
    }
    v[slot] = c;
    v
}

#[inline]
fn key<const W: usize>(v: &[f32; W]) -> [u32; 4] {
    [v[0].to_bits(), v[1].to_bits(), v[2].to_bits(), v[3].to_bits()]
}

/// Clips a convex polygon to t >= c (keep_above) or t < c, in place into `out`.
fn clip(poly: &[Vtx], c: f32, keep_above: bool, out: &mut Vec<Vtx>) {
    clip_at(poly, c, keep_above, T, out)
}

/// [`clip`] by the value in `slot`, for vertices of any width.
/// The part of `poly` whose slot `slot` lies in the band [from, to) (from = -inf: no lower
/// edge; to = None: no upper edge).
fn clip_band<const W: usize>(poly: &[[f32; W]], from: f32, to: Option<f32>, slot: usize) -> Vec<[f32; W]> {
    let mut a = poly.to_vec();
    let mut b = Vec::with_capacity(poly.len() + 2);
    if from > f32::NEG_INFINITY {
        clip_at(&a, from, true, slot, &mut b);
        std::mem::swap(&mut a, &mut b);
    }
    if let Some(t) = to {
        clip_at(&a, t, false, slot, &mut b);
        std::mem::swap(&mut a, &mut b);
    }
    a
}

fn clip_at<const W: usize>(poly: &[[f32; W]], c: f32, keep_above: bool, slot: usize, out: &mut Vec<[f32; W]>) {
    out.clear();
    let inside = |v: &[f32; W]| if keep_above { v[slot] >= c } else { v[slot] < c };
    for i in 0..poly.len() {
        let a = &poly[i];
        let b = &poly[(i + 1) % poly.len()];
        let (ia, ib) = (inside(a), inside(b));
        if ia {
            out.push(*a);
        }
        if ia != ib {
            out.push(crossing_at(a, b, c, slot));
        }
    }
}

/// Splits primitives into single-band pieces and writes them as output vertices.
pub struct Splitter {
    /// The ramp whose bands the pieces follow.
    ramp: Ramp,
    /// Band starts above -infinity, with each band's weight (first band: `first_weight`).
    cuts: Vec<(f32, f32)>,
    first_weight: f32,
    /// Whether output vertices carry the texture coordinate (set per primitive).
    pub textured: bool,
    a: Vec<Vtx>,
    b: Vec<Vtx>,
    /// With several lights, each light's diffuse d_i (per primitive; empty: one light, the
    /// seed's two colours).
    lights: Vec<Vec3>,
    /// Specular highlights of the primitives that follow ([`Splitter::set_specular`]): each
    /// light's specular product for the front and the back material.
    spec: [Vec<Vec3>; 2],
    /// The highlight's cut: (the ramp's specular threshold, weight 1); +infinity without.
    spec_cut: [(f32, f32); 1],
    /// [`Splitter::color_word`]'s last colour: the bits it was made from, and the word.
    last_color: ([u32; 8], u32),
}

impl Splitter {
    /// For a ramp's bands.
    pub fn new(ramp: &Ramp) -> Splitter {
        let bands = ramp.bands();
        Splitter {
            ramp: ramp.clone(),
            cuts: bands[1..].iter().map(|b| (b.start, b.weight)).collect(),
            first_weight: bands[0].weight,
            textured: false,
            a: Vec::with_capacity(8),
            b: Vec::with_capacity(8),
            lights: Vec::new(),
            spec: [Vec::new(), Vec::new()],
            spec_cut: [(ramp.specular().unwrap_or(f32::INFINITY), 1.0)],
            // All-zero slots at weight 0 pack to the zero word: a true entry.
            last_color: ([0; 8], 0),
        }
    }

    /// The specular products (light specular times material specular) of every enabled light
    /// for the front and back material of the primitives that follow, for
    /// [`Splitter::push_spec`]: where a light's term (`s_slot`) reaches the ramp's specular
    /// threshold, a piece adds its product times the light's factor (`f_slot`).
    pub fn set_specular(&mut self, front: &[Vec3], back: &[Vec3]) {
        for (slot, p) in self.spec.iter_mut().zip([front, back]) {
            slot.clear();
            slot.extend_from_slice(&p[..p.len().min(crate::gl::MAX_LIGHTS)]);
        }
    }

    /// The lights of the primitives that follow: with one light or none (`diffuse` shorter
    /// than 2) vertices carry the seed's two colours and one t; with several, every light gets
    /// its own band: vertices carry each light's t and f, the base colour and the diffuse
    /// material, and a piece's colour is clamp(base + d_m sum_i w(t_i) f_i d_i).
    pub fn set_lights(&mut self, diffuse: &[Vec3]) {
        if !self.lights.is_empty() {
            self.lights.clear();
        }
        if diffuse.len() >= 2 {
            self.lights.extend_from_slice(&diffuse[..diffuse.len().min(crate::gl::MAX_LIGHTS)]);
        }
    }

    /// Whether the ramp draws specular highlights (`specular=on`): primitives whose lights and
    /// material have a specular colour go through [`Splitter::push_spec`].
    pub fn draws_specular(&self) -> bool {
        self.ramp.specular().is_some()
    }

    /// The ramp's tone map (`crate::tone`).
    pub fn tone(&self) -> crate::tone::ToneMap {
        self.ramp.tone()
    }

    /// Emits a vertex of several lights' bands with the weights `w` (one per light).
    #[inline]
    fn emit_multi(&self, out: &mut Vec<u32>, v: &VtxMulti, w: &[f32]) {
        let c = self.multi_color(v, w);
        out.extend(v[POS..POS + 4].iter().map(|x| x.to_bits()));
        let b = crate::ramp::to_u8;
        out.push(u32::from_ne_bytes([b(c.x), b(c.y), b(c.z), b(v[ALPHA])]));
        if self.textured {
            out.extend(v[TEX..TEX + 4].iter().map(|x| x.to_bits()));
        }
    }

    /// The colour of a vertex of several lights' bands with the weights `w` (one per light),
    /// under the tone map (`v`: a [`VtxMulti`] or the same slots of a [`VtxSpec`]).
    #[inline]
    fn multi_color(&self, v: &[f32], w: &[f32]) -> Vec3 {
        let mut d = Vec3::ZERO;
        for (k, dk) in self.lights.iter().enumerate() {
            d += *dk * (w[k] * v[f_slot(k)]);
        }
        let base = Vec3::new(v[BASE], v[BASE + 1], v[BASE + 2]);
        let dm = Vec3::new(v[DM], v[DM + 1], v[DM + 2]);
        let mut c = base + d * dm;
        let tone = self.ramp.tone();
        if !tone.is_identity() {
            // Between the colour with every weight 0 and the one with every weight 1.
            let mut all = Vec3::ZERO;
            for (k, dk) in self.lights.iter().enumerate() {
                all += *dk * v[f_slot(k)];
            }
            let clamp = |x: Vec3| x.clamp(Vec3::ZERO, Vec3::ONE);
            c = tone.apply_between(clamp(c), clamp(base), clamp(base + all * dm));
        }
        c
    }

    /// The band weights of light `k`'s ramp over [lo, hi]: each band (from, to, weight) that
    /// the range meets.
    fn bands_over(&self, lo: f32, hi: f32, f: &mut impl FnMut(f32, Option<f32>, f32)) {
        let mut from = f32::NEG_INFINITY;
        let mut w = self.first_weight;
        for &(c, wk) in &self.cuts {
            if c > lo && from <= hi {
                f(from, Some(c), w);
            }
            from = c;
            w = wk;
        }
        if from <= hi {
            f(from, None, w);
        }
    }

    /// Several lights: cuts the convex polygon along light `k`'s band boundaries, then each
    /// piece along the next light's, and emits every final piece with its weights.
    fn split_multi(&self, poly: &[VtxMulti], k: usize, w: &mut [f32; crate::gl::MAX_LIGHTS], out: &mut Vec<u32>) {
        if k == self.lights.len() {
            for i in 2..poly.len() {
                self.emit_multi(out, &poly[0], w);
                self.emit_multi(out, &poly[i - 1], w);
                self.emit_multi(out, &poly[i], w);
            }
            return;
        }
        let slot = t_slot(k);
        let (mut lo, mut hi) = (poly[0][slot], poly[0][slot]);
        for x in &poly[1..] {
            lo = lo.min(x[slot]);
            hi = hi.max(x[slot]);
        }
        let (wl, wh) = (self.weight(lo), self.weight(hi));
        if wl == wh && !self.cuts.iter().any(|&(c, _)| c > lo && c <= hi) {
            w[k] = wl;
            self.split_multi(poly, k + 1, w, out);
            return;
        }
        let mut pieces: Vec<(Vec<VtxMulti>, f32)> = Vec::new();
        self.bands_over(lo, hi, &mut |from, to, wb| {
            let a = clip_band(poly, from, to, slot);
            if a.len() >= 3 {
                pieces.push((a, wb));
            }
        });
        for (piece, wb) in pieces {
            w[k] = wb;
            self.split_multi(&piece, k + 1, w, out);
        }
    }

    /// Several lights: a segment cut along every light's band boundaries.
    fn split_segment_multi(
        &self,
        a: &VtxMulti,
        b: &VtxMulti,
        k: usize,
        w: &mut [f32; crate::gl::MAX_LIGHTS],
        out: &mut Vec<u32>,
    ) {
        if k == self.lights.len() {
            self.emit_multi(out, a, w);
            self.emit_multi(out, b, w);
            return;
        }
        let slot = t_slot(k);
        let (lo, hi) = if a[slot] <= b[slot] { (a, b) } else { (b, a) };
        let mut start = *lo;
        for &(c, _) in &self.cuts {
            if c > lo[slot] && c <= hi[slot] {
                let x = crossing_at(lo, hi, c, slot);
                w[k] = self.weight(start[slot]);
                self.split_segment_multi(&start, &x, k + 1, w, out);
                start = x;
            }
        }
        w[k] = self.weight(start[slot].max(lo[slot]));
        self.split_segment_multi(&start, hi, k + 1, w, out);
    }

    /// [`Ramp::weight`] from the splitter's copy of the band starts.
    #[inline]
    fn weight(&self, t: f32) -> f32 {
        weight_in(&self.cuts, self.first_weight, t)
    }

    /// The packed colour of `v` at weight `w`. The last one is kept with what it was made
    /// from (the colour slots and `w`, bit for bit): the vertices of a primitive usually share
    /// their colours, and a quad's two triangles share two vertices.
    #[inline]
    fn color_word(&mut self, v: &Vtx, w: f32) -> u32 {
        let mut from = [0u32; 8];
        for (k, x) in from[..7].iter_mut().enumerate() {
            *x = v[CS + k].to_bits();
        }
        from[7] = w.to_bits();
        if from == self.last_color.0 {
            return self.last_color.1;
        }
        let c = |k: usize| crate::ramp::to_u8(v[CS + k] + (v[CI + k] - v[CS + k]) * w);
        let word = u32::from_ne_bytes([c(0), c(1), c(2), crate::ramp::to_u8(v[ALPHA])]);
        self.last_color = (from, word);
        word
    }

    #[inline]
    fn emit(&mut self, out: &mut Vec<u32>, v: &Vtx, w: f32) {
        let c = self.color_word(v, w);
        let b = |k: usize| v[k].to_bits();
        if self.textured {
            out.extend_from_slice(&[
                b(POS),
                b(POS + 1),
                b(POS + 2),
                b(POS + 3),
                c,
                b(TEX),
                b(TEX + 1),
                b(TEX + 2),
                b(TEX + 3),
            ]);
        } else {
            out.extend_from_slice(&[b(POS), b(POS + 1), b(POS + 2), b(POS + 3), c]);
        }
    }

    /// Appends the pieces of one primitive (1, 2 or 3 vertices) of several lights' bands to
    /// `out` (after [`Splitter::set_lights`] with several lights; with fewer, nothing).
    pub fn push_multi(&mut self, verts: &[&VtxMulti], out: &mut Vec<u32>) {
        if !self.lights.is_empty() {
            let mut w = [0.0; crate::gl::MAX_LIGHTS];
            match *verts {
                [a] => {
                    for (k, wk) in w.iter_mut().enumerate().take(self.lights.len()) {
                        *wk = self.weight(a[t_slot(k)]);
                    }
                    self.emit_multi(out, a, &w);
                }
                [a, b] => self.split_segment_multi(a, b, 0, &mut w, out),
                [a, b, c] => self.split_multi(&[*a, *b, *c], 0, &mut w, out),
                _ => {}
            }
        }
    }

    /// Appends the pieces of one primitive (1, 2 or 3 vertices) with specular highlights to
    /// `out` (after [`Splitter::set_specular`]; several lights after [`Splitter::set_lights`]).
    /// Each piece is cut along every light's band boundaries (light 0's alone with one light,
    /// the seed's two colours), then along each light's highlight boundary, the level set
    /// where the linearly interpolated specular term equals the ramp's specular threshold:
    /// the boundary the per-vertex program draws (it interpolates the same term and steps at
    /// the threshold per fragment). A piece whose term reaches it adds the light's specular
    /// product times its factor, after the tone map, clamped as GL clamps the lit colour.
    pub fn push_spec(&mut self, verts: &[&VtxSpec], out: &mut Vec<u32>) {
        if self.ramp.specular().is_none() {
            return;
        }
        let nl = if self.lights.is_empty() { 1 } else { self.lights.len() };
        let mut w = [0.0; 2 * crate::gl::MAX_LIGHTS];
        match *verts {
            [a] => {
                for (level, wl) in w.iter_mut().enumerate().take(2 * nl) {
                    let (slot, cuts, first) = self.level(level, nl);
                    *wl = weight_in(cuts, first, a[slot]);
                }
                self.emit_spec(out, a, &w, nl);
            }
            [a, b] => self.segment_spec(a, b, 0, nl, &mut w, out),
            [a, b, c] => self.polygon_spec(&[*a, *b, *c], 0, nl, &mut w, out),
            _ => {}
        }
    }

    /// Level `level` of [`Splitter::push_spec`]'s cuts: the slot cut along, the cuts (start,
    /// weight) and the weight below the first. Levels 0..nl: each light's bands; nl..2 nl:
    /// each light's highlight (weight 1 from the threshold up).
    #[inline]
    fn level(&self, level: usize, nl: usize) -> (usize, &[(f32, f32)], f32) {
        if level < nl {
            let slot = if self.lights.is_empty() { T } else { t_slot(level) };
            (slot, &self.cuts, self.first_weight)
        } else {
            (s_slot(level - nl), &self.spec_cut, 0.0)
        }
    }

    fn polygon_spec(
        &self,
        poly: &[VtxSpec],
        level: usize,
        nl: usize,
        w: &mut [f32; 2 * crate::gl::MAX_LIGHTS],
        out: &mut Vec<u32>,
    ) {
        if level == 2 * nl {
            for i in 2..poly.len() {
                self.emit_spec(out, &poly[0], w, nl);
                self.emit_spec(out, &poly[i - 1], w, nl);
                self.emit_spec(out, &poly[i], w, nl);
            }
            return;
        }
        let (slot, cuts, first) = self.level(level, nl);
        let (mut lo, mut hi) = (poly[0][slot], poly[0][slot]);
        for x in &poly[1..] {
            lo = lo.min(x[slot]);
            hi = hi.max(x[slot]);
        }
        let (wl, wh) = (weight_in(cuts, first, lo), weight_in(cuts, first, hi));
        if wl == wh && !cuts.iter().any(|&(c, _)| c > lo && c <= hi) {
            w[level] = wl;
            self.polygon_spec(poly, level + 1, nl, w, out);
            return;
        }
        let mut from = f32::NEG_INFINITY;
        let mut wb = first;
        let mut bands = Vec::with_capacity(cuts.len() + 1);
        for &(c, wk) in cuts {
            bands.push((from, Some(c), wb));
            from = c;
            wb = wk;
        }
        bands.push((from, None, wb));
        for (from, to, wb) in bands {
            if to.is_some_and(|t| t <= lo) || from > hi {
                continue;
            }
            let a = clip_band(poly, from, to, slot);
            if a.len() >= 3 {
                w[level] = wb;
                self.polygon_spec(&a, level + 1, nl, w, out);
            }
        }
    }

    fn segment_spec(
        &self,
        a: &VtxSpec,
        b: &VtxSpec,
        level: usize,
        nl: usize,
        w: &mut [f32; 2 * crate::gl::MAX_LIGHTS],
        out: &mut Vec<u32>,
    ) {
        if level == 2 * nl {
            self.emit_spec(out, a, w, nl);
            self.emit_spec(out, b, w, nl);
            return;
        }
        let (slot, cuts, first) = self.level(level, nl);
        let (lo, hi) = if a[slot] <= b[slot] { (a, b) } else { (b, a) };
        let mut start = *lo;
        for &(c, _) in cuts {
            if c > lo[slot] && c <= hi[slot] {
                let x = crossing_at(lo, hi, c, slot);
                w[level] = weight_in(cuts, first, start[slot]);
                self.segment_spec(&start, &x, level + 1, nl, w, out);
                start = x;
            }
        }
        w[level] = weight_in(cuts, first, start[slot].max(lo[slot]));
        self.segment_spec(&start, hi, level + 1, nl, w, out);
    }

    /// Emits a vertex of [`Splitter::push_spec`] with the weights `w` (each light's band
    /// weight, then each light's highlight weight).
    #[inline]
    fn emit_spec(&self, out: &mut Vec<u32>, v: &VtxSpec, w: &[f32], nl: usize) {
        let mut c = if self.lights.is_empty() {
            let cs = Vec3::new(v[CS], v[CS + 1], v[CS + 2]);
            let ci = Vec3::new(v[CI], v[CI + 1], v[CI + 2]);
            cs + (ci - cs) * w[0]
        } else {
            self.multi_color(v, &w[..nl])
        };
        let products = &self.spec[usize::from(v[FACE] > 0.5)];
        for (k, p) in products.iter().enumerate().take(nl) {
            if w[nl + k] > 0.0 {
                c += *p * v[f_slot(k)];
            }
        }
        out.extend(v[POS..POS + 4].iter().map(|x| x.to_bits()));
        let b = crate::ramp::to_u8;
        out.push(u32::from_ne_bytes([b(c.x), b(c.y), b(c.z), b(v[ALPHA])]));
        if self.textured {
            out.extend(v[TEX..TEX + 4].iter().map(|x| x.to_bits()));
        }
    }

    /// Appends the pieces of one primitive (1, 2 or 3 vertices) to `out`.
    pub fn push(&mut self, verts: &[&Vtx], out: &mut Vec<u32>) {
        match verts.len() {
            1 => self.emit(out, verts[0], self.weight(verts[0][T])),
            2 => self.push_segment(verts[0], verts[1], out),
            3 => self.push_triangle(verts, out),
            _ => {}
        }
    }

    fn push_segment(&mut self, a: &Vtx, b: &Vtx, out: &mut Vec<u32>) {
        let (lo, hi) = if a[T] <= b[T] { (a, b) } else { (b, a) };
        let mut start = *lo;
        for k in 0..self.cuts.len() {
            let c = self.cuts[k].0;
            if c > lo[T] && c <= hi[T] {
                let x = crossing(lo, hi, c);
                let w = self.weight(start[T]);
                self.emit(out, &start, w);
                self.emit(out, &x, w);
                start = x;
            }
        }
        let w = self.weight(start[T].max(lo[T]));
        self.emit(out, &start, w);
        self.emit(out, hi, w);
    }

    fn push_triangle(&mut self, v: &[&Vtx], out: &mut Vec<u32>) {
        let (mut lo, mut hi) = (v[0][T], v[0][T]);
        for x in &v[1..] {
            lo = lo.min(x[T]);
            hi = hi.max(x[T]);
        }
        // Fast path: the whole triangle in one band.
        let (wl, wh) = (self.weight(lo), self.weight(hi));
        if wl == wh && !self.cuts.iter().any(|&(c, _)| c > lo && c <= hi) {
            out.reserve(3 * out_words(self.textured));
            for x in v {
                self.emit(out, x, wl);
            }
            return;
        }
        let mut a = std::mem::take(&mut self.a);
        let mut b = std::mem::take(&mut self.b);
        // Each band as (from, to, weight): the first from -infinity, the last to +infinity.
        let n = self.cuts.len();
        for k in 0..=n {
            let (from, w) = if k == 0 { (f32::NEG_INFINITY, self.first_weight) } else { self.cuts[k - 1] };
            let to = (k < n).then(|| self.cuts[k].0);
            if to.is_some_and(|t| t <= lo) || from > hi {
                continue;
            }
            a.clear();
            a.extend(v.iter().map(|x| **x));
            if from > f32::NEG_INFINITY {
                clip(&a, from, true, &mut b);
                std::mem::swap(&mut a, &mut b);
            }
            if let Some(t) = to {
                clip(&a, t, false, &mut b);
                std::mem::swap(&mut a, &mut b);
            }
            for i in 2..a.len() {
                self.emit(out, &a[0], w);
                self.emit(out, &a[i - 1], w);
                self.emit(out, &a[i], w);
            }
        }
        self.a = a;
        self.b = b;
    }
}

/// The weight at `x` of cuts (start, weight) above a first band of weight `first`: the
/// weight of the last cut at or below x ([`Ramp::weight`]'s rule).
fn weight_in(cuts: &[(f32, f32)], first: f32, x: f32) -> f32 {
    let mut w = first;
    if !(x > -2.0) {
        return w;
    }
    for &(c, wk) in cuts {
        if x >= c {
            w = wk;
        }
    }
    w
}

/// The window pixels a primitive of `n` vertices covers per vertex, about: the sum of its
/// triangles' areas after `mvp` and the perspective divide, in a viewport of `size` pixels,
/// over `n` (triangles reaching behind the eye count nothing; lines and points none). What
/// auto weighs between splitting a short primitive (its pieces fill cheaply) and the toon
/// program (no CPU work per vertex).
pub fn pixels_per_vertex(
    mode: GLenum,
    n: usize,
    pos: impl Fn(usize) -> [f32; 4],
    mvp: &glam::Mat4,
    size: [f32; 2],
) -> f32 {
    if n == 0 || output_for(mode) != Some(Output::Triangles) {
        return 0.0;
    }
    let window = |i: usize| {
        let c = *mvp * glam::Vec4::from_array(pos(i));
        (c.w > 0.0).then(|| glam::Vec2::new(c.x / c.w * size[0] * 0.5, c.y / c.w * size[1] * 0.5))
    };
    let mut area = 0.0f32;
    for_each_primitive(mode, n, |t| {
        if let [a, b, c] = *t {
            if let (Some(a), Some(b), Some(c)) = (window(a), window(b), window(c)) {
                let twice = (b - a).perp_dot(c - a).abs();
                if twice.is_finite() {
                    area += 0.5 * twice;
                }
            }
        }
    });
    area / n as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pixels_per_vertex_is_the_window_area_over_the_vertices() {
        let quad = [[-1.0, -1.0, 0.0, 1.0], [1.0, -1.0, 0.0, 1.0], [1.0, 1.0, 0.0, 1.0], [-1.0, 1.0, 0.0, 1.0]];
        let id = glam::Mat4::IDENTITY;
        let p = |i: usize| quad[i];
        assert_eq!(pixels_per_vertex(gl::QUADS, 4, p, &id, [256.0, 128.0]), 256.0 * 128.0 / 4.0);
        let half = glam::Mat4::from_scale(glam::Vec3::splat(0.5));
        assert_eq!(pixels_per_vertex(gl::POLYGON, 4, p, &half, [256.0, 256.0]), 128.0 * 128.0 / 4.0);
        // w = 2 halves each side: a quarter of the area.
        let w2 = [[-1.0, -1.0, 0.0, 2.0], [1.0, -1.0, 0.0, 2.0], [1.0, 1.0, 0.0, 2.0]];
        assert_eq!(pixels_per_vertex(gl::TRIANGLES, 3, |i| w2[i], &id, [100.0, 100.0]), 100.0 * 100.0 / 8.0 / 3.0);
        let behind = [[-1.0, -1.0, 0.0, -1.0], [1.0, -1.0, 0.0, 1.0], [1.0, 1.0, 0.0, 1.0]];
        assert_eq!(pixels_per_vertex(gl::TRIANGLES, 3, |i| behind[i], &id, [100.0, 100.0]), 0.0);
        assert_eq!(pixels_per_vertex(gl::LINES, 4, p, &id, [100.0, 100.0]), 0.0);
        assert_eq!(pixels_per_vertex(gl::TRIANGLES, 0, p, &id, [100.0, 100.0]), 0.0);
    }
    use crate::settings::Style;

    fn vtx(x: f32, y: f32, t: f32) -> Vtx {
        let mut v = [0.0; IN];
        v[0] = x;
        v[1] = y;
        v[3] = 1.0;
        v[CI..CI + 3].copy_from_slice(&[1.0, 1.0, 1.0]);
        v[ALPHA] = 1.0;
        v[T] = t;
        v
    }

    const OUT: usize = OUT_PLAIN;

    fn f(out: &[u32]) -> Vec<f32> {
        out.iter().map(|&b| f32::from_bits(b)).collect()
    }

    /// The red byte of an output vertex.
    fn red(v: &[u32]) -> u8 {
        v[4].to_ne_bytes()[0]
    }

    fn area(out: &[u32]) -> f32 {
        out.chunks(OUT * 3)
            .map(|t| {
                let t = f(t);
                let (a, b, c) = (&t[0..2], &t[OUT..OUT + 2], &t[2 * OUT..2 * OUT + 2]);
                0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]))
            })
            .sum()
    }

    #[test]
    fn straddling_triangle_is_cut_at_the_threshold() {
        let ramp = Ramp::new(Style::TwoTone, 0.5);
        let mut s = Splitter::new(&ramp);
        let (a, b, c) = (vtx(0.0, 0.0, 0.0), vtx(1.0, 0.0, 1.0), vtx(0.0, 1.0, 0.0));
        let mut out = Vec::new();
        s.push(&[&a, &b, &c], &mut out);
        assert_eq!(out.len() % (3 * OUT), 0);
        assert!((area(&out) - 0.5).abs() < 1e-6, "pieces cover the triangle with its winding");
        // Lit pieces (colour 1) lie where x >= 0.5 (t = x), shadow pieces where x <= 0.5.
        for v in out.chunks(OUT) {
            let lit = red(v) == 255;
            let x = f32::from_bits(v[0]);
            assert!(if lit { x >= 0.5 - 1e-6 } else { x <= 0.5 + 1e-6 }, "{v:?}");
        }
        let lit_area: f32 = out.chunks(OUT * 3).filter(|t| red(t) == 255).map(area).sum();
        assert!((lit_area - 0.125).abs() < 1e-6, "{lit_area}");
    }

    #[test]
    fn one_band_triangles_pass_unchanged() {
        let ramp = Ramp::new(Style::TwoTone, 0.5);
        let mut s = Splitter::new(&ramp);
        let mut out = Vec::new();
        let (a, b, c) = (vtx(0.0, 0.0, 0.6), vtx(1.0, 0.0, 0.9), vtx(0.0, 1.0, 0.7));
        s.push(&[&a, &b, &c], &mut out);
        assert_eq!(out.len(), 3 * OUT);
        assert_eq!(&f(&out[0..2]), &[0.0, 0.0]);
        assert_eq!(&f(&out[OUT..OUT + 2]), &[1.0, 0.0]);
    }

    #[test]
    fn three_bands_and_shared_edges_meet_exactly() {
        let ramp = Ramp::new(Style::ThreeTone, 0.4);
        let mut s = Splitter::new(&ramp);
        let (a, b, c, d) = (vtx(0.0, 0.0, -1.0), vtx(1.0, 0.0, 1.0), vtx(0.0, 1.0, 1.0), vtx(1.0, 1.0, -0.5));
        let mut out1 = Vec::new();
        let mut out2 = Vec::new();
        s.push(&[&a, &b, &c], &mut out1);
        s.push(&[&c, &b, &d], &mut out2);
        assert!((area(&out1) - 0.5).abs() < 1e-5 && (area(&out2) - 0.5).abs() < 1e-5);
        // Points on the shared edge b-c from both triangles are bit-identical.
        let on_edge = |out: &[u32]| -> Vec<[u32; 2]> {
            let mut v: Vec<[u32; 2]> = out
                .chunks(OUT)
                .filter(|v| (f32::from_bits(v[0]) + f32::from_bits(v[1]) - 1.0).abs() < 1e-6)
                .map(|v| [v[0], v[1]])
                .collect();
            v.sort();
            v.dedup();
            v
        };
        assert_eq!(on_edge(&out1), on_edge(&out2));
        let weights: std::collections::BTreeSet<u8> = out1.chunks(OUT).map(red).collect();
        assert_eq!(weights.len(), 3, "three bands present");
    }

    /// A multi-light vertex at (x, y) with t0 = x, t1 = y, f = 1, base 0, diffuse material 1.
    fn vtx2(x: f32, y: f32) -> VtxMulti {
        let mut v = [0.0; IN_MULTI];
        v[0] = x;
        v[1] = y;
        v[3] = 1.0;
        v[DM..DM + 3].copy_from_slice(&[1.0, 1.0, 1.0]);
        v[ALPHA] = 1.0;
        v[t_slot(0)] = x;
        v[t_slot(1)] = y;
        v[f_slot(0)] = 1.0;
        v[f_slot(1)] = 1.0;
        v
    }

    /// Two lights, red with t0 = x and blue with t1 = y: the square [0,1]^2 is cut along x = 0.5
    /// and y = 0.5 into four tones, each a quarter of the area, shared edges bit-identical.
    #[test]
    fn several_lights_cut_along_every_lights_boundary() {
        let ramp = Ramp::new(Style::TwoTone, 0.5);
        let mut s = Splitter::new(&ramp);
        s.set_lights(&[Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0)]);
        let (a, b, c, d) = (vtx2(0.0, 0.0), vtx2(1.0, 0.0), vtx2(1.0, 1.0), vtx2(0.0, 1.0));
        let (mut out1, mut out2) = (Vec::new(), Vec::new());
        s.push_multi(&[&a, &b, &c], &mut out1);
        s.push_multi(&[&a, &c, &d], &mut out2);
        let out: Vec<u32> = out1.iter().chain(&out2).copied().collect();
        assert!((area(&out) - 1.0).abs() < 1e-6, "pieces cover the square");
        let tone = |v: &[u32]| {
            let [r, _, b, _] = v[4].to_ne_bytes();
            (r, b)
        };
        for (want, (x0, y0)) in
            [((0, 0), (0.0, 0.0)), ((255, 0), (0.5, 0.0)), ((0, 255), (0.0, 0.5)), ((255, 255), (0.5, 0.5))]
        {
            let a: f32 = out.chunks(OUT * 3).filter(|t| tone(t) == want).map(area).sum();
            assert!((a - 0.25).abs() < 1e-6, "tone {want:?}: area {a}");
            for v in out.chunks(OUT).filter(|v| tone(v) == want) {
                let (x, y) = (f32::from_bits(v[0]), f32::from_bits(v[1]));
                assert!(x >= x0 - 1e-6 && x <= x0 + 0.5 + 1e-6 && y >= y0 - 1e-6 && y <= y0 + 0.5 + 1e-6);
            }
        }
        // Cut points on the shared diagonal a-c are the same in both triangles.
        let on_diag = |out: &[u32]| -> Vec<[u32; 2]> {
            let mut v: Vec<[u32; 2]> = out
                .chunks(OUT)
                .filter(|v| (f32::from_bits(v[0]) - f32::from_bits(v[1])).abs() < 1e-6)
                .map(|v| [v[0], v[1]])
                .collect();
            v.sort();
            v.dedup();
            v
        };
        assert_eq!(on_diag(&out1), on_diag(&out2));
        // A light's factor scales its diffuse: f0 = 0.5 halves red.
        let mut e = vtx2(0.9, 0.1);
        e[f_slot(0)] = 0.5;
        let mut p = Vec::new();
        s.push_multi(&[&e], &mut p);
        assert_eq!(tone(&p), (128, 0));
    }

    /// One light, lit everywhere (t = 0.9), specular term s = x, threshold 0.5: the
    /// triangle is cut along x = 0.5; pieces with x >= 0.5 add the front product (0.2, 0.4,
    /// 0.6) times the factor, the back face's vertex its own product; a segment likewise.
    #[test]
    fn specular_pieces_are_cut_at_the_threshold_and_add_the_product() {
        let s = crate::settings::Settings::load(Some(b"specular=on"), None).0;
        let ramp = Ramp::from_settings(&s);
        let mut sp = Splitter::new(&ramp);
        assert!(sp.draws_specular());
        sp.set_specular(&[Vec3::new(0.2, 0.4, 0.6)], &[Vec3::new(0.0, 0.0, 0.2)]);
        let v = |x: f32, y: f32, face: f32, f: f32| {
            let mut a = [0.0; IN_SPEC];
            a[..16].copy_from_slice(&vtx(x, y, 0.9));
            a[CI..CI + 3].copy_from_slice(&[0.4, 0.4, 0.4]);
            a[s_slot(0)] = x;
            a[f_slot(0)] = f;
            a[FACE] = face;
            a
        };
        let (a, b, c) = (v(0.0, 0.0, 0.0, 1.0), v(1.0, 0.0, 0.0, 1.0), v(0.0, 1.0, 0.0, 1.0));
        let mut out = Vec::new();
        sp.push_spec(&[&a, &b, &c], &mut out);
        assert!((area(&out) - 0.5).abs() < 1e-6, "pieces cover the triangle");
        let hl = |v: &[u32]| v[4].to_ne_bytes() == [153, 204, 255, 255];
        let plain = |v: &[u32]| v[4].to_ne_bytes() == [102, 102, 102, 255];
        for v in out.chunks(OUT) {
            let x = f32::from_bits(v[0]);
            assert!(if hl(v) { x >= 0.5 - 1e-6 } else { plain(v) && x <= 0.5 + 1e-6 }, "{v:?}");
        }
        let hl_area: f32 = out.chunks(OUT * 3).filter(|t| hl(t)).map(area).sum();
        assert!((hl_area - 0.125).abs() < 1e-6, "{hl_area}");
        // The back face's product, times a factor of 0.5.
        let mut out = Vec::new();
        sp.push_spec(&[&v(0.9, 0.0, 1.0, 0.5)], &mut out);
        assert_eq!(out[4].to_ne_bytes(), [102, 102, 128, 255]);
        // A segment from x = 0 to 1: cut at 0.5.
        let mut out = Vec::new();
        sp.push_spec(&[&a, &b], &mut out);
        assert_eq!(out.len(), 4 * OUT);
        assert_eq!(f32::from_bits(out[OUT]), 0.5);
        assert!(plain(&out[..OUT]) && hl(&out[3 * OUT..]));
    }

    #[test]
    fn primitives_of_every_mode() {
        let count = |mode, n| {
            let mut k = 0;
            for_each_primitive(mode, n, |_| k += 1);
            k
        };
        assert_eq!(count(gl::TRIANGLE_STRIP, 6), 4);
        assert_eq!(count(gl::QUAD_STRIP, 6), 4);
        assert_eq!(count(gl::QUADS, 8), 4);
        assert_eq!(count(gl::POLYGON, 5), 3);
        assert_eq!(count(gl::LINE_LOOP, 4), 4);
        assert_eq!(count(gl::LINES, 5), 2);
        let mut strip = Vec::new();
        for_each_primitive(gl::TRIANGLE_STRIP, 4, |t| strip.push(t.to_vec()));
        assert_eq!(strip, vec![vec![0, 1, 2], vec![2, 1, 3]], "winding kept");
    }

    #[test]
    fn segments_split_at_band_starts() {
        let ramp = Ramp::new(Style::TwoTone, 0.5);
        let mut s = Splitter::new(&ramp);
        let mut out = Vec::new();
        s.push(&[&vtx(0.0, 0.0, 0.0), &vtx(1.0, 0.0, 1.0)], &mut out);
        assert_eq!(out.len(), 4 * OUT);
        assert_eq!(f32::from_bits(out[OUT]), 0.5);
        assert_eq!(red(&out[0..OUT]), 0);
        assert_eq!(red(&out[3 * OUT..]), 255);
    }

    #[test]
    fn textured_output_carries_the_texture_coordinate() {
        let ramp = Ramp::new(Style::TwoTone, 0.5);
        let mut s = Splitter::new(&ramp);
        s.textured = true;
        let mut v = vtx(0.0, 0.0, 0.9);
        v[TEX..TEX + 4].copy_from_slice(&[0.25, 0.75, 0.0, 1.0]);
        let mut out = Vec::new();
        s.push(&[&v], &mut out);
        assert_eq!(out.len(), OUT_TEX);
        assert_eq!(f(&out[5..9]), vec![0.25, 0.75, 0.0, 1.0]);
    }

    /// The streaming decomposition, drained at random points, gives exactly the
    /// whole-primitive decomposition for every mode and many lengths (fixed seed).
    #[test]
    fn streaming_decomposition_matches_the_whole_primitive() {
        let modes = [
            gl::POINTS,
            gl::LINES,
            gl::LINE_STRIP,
            gl::LINE_LOOP,
            gl::TRIANGLES,
            gl::TRIANGLE_STRIP,
            gl::TRIANGLE_FAN,
            gl::QUADS,
            gl::QUAD_STRIP,
            gl::POLYGON,
        ];
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rand = |m: usize| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % m as u64) as usize
        };
        let mut stream = PrimStream::<usize>::new();
        for &mode in &modes {
            for round in 0..300 {
                let n = if round < 12 { round } else { rand(if round % 10 == 0 { 20_000 } else { 300 }) };
                let mut whole = Vec::new();
                for_each_primitive(mode, n, |idx| whole.push(idx.to_vec()));
                let mut streamed = Vec::new();
                stream.begin(mode);
                // Drain every vertex, never, or at random points.
                let every = [1, usize::MAX, 1 + rand(40)][round % 3];
                for v in 0..n {
                    stream.push(v);
                    if (v + 1) % every == 0 || (every > 1 && rand(every) == 0) || stream.full() {
                        stream.drain(|vs| streamed.push(vs.iter().map(|&&x| x).collect::<Vec<_>>()));
                    }
                }
                stream.finish(|vs| streamed.push(vs.iter().map(|&&x| x).collect::<Vec<_>>()));
                assert_eq!(streamed, whole, "mode {mode:#x}, {n} vertices");
                assert!(stream.window.capacity() <= 2 * PrimStream::<usize>::CHUNK + 8);
            }
        }
    }
}
