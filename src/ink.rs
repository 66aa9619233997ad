//! Ink outlines (silhouettes) drawn from the intercepted geometry: the lit geometry drawn a
//! second time with its front faces culled and its back faces as wide lines in the ink colour.
//! Where a back face meets a front face (the silhouette) half of each line lies outside the
//! model and shows; the other half, and every other back-face line, lies behind the front
//! surface and is hidden by the depth test. The plan asks for it as [`crate::plan::Pass::Ink`].
//!
//! A display list is outlined by calling it again. Its state effects then run twice in the
//! driver: [`repeatable`] says whether that is harmless (every effect sets a value, so running
//! it again gives the same state, and the second run's geometry sees the first run's
//! transforms), and the model replays them once, as before.

use crate::gl;
use crate::ops::StateOp;

/// The width of the lines drawn for an outline `outline` pixels wide outside the silhouette:
/// the line is centred on the silhouette edge, so half of it shows.
pub fn line_width(outline: u32) -> f32 {
    2.0 * outline as f32
}

/// How deep nested lists are followed before a list counts as not repeatable.
const MAX_NESTING: usize = 8;

/// How many ops are looked at before a list counts as not repeatable (a list of more is
/// outlined only if it is cheaper to look at than this).
const MAX_OPS: usize = 1 << 16;

/// Whether display lists can be called a second time for their outline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Repeat {
    /// No: the second call would draw elsewhere or leave the driver's state otherwise.
    No,
    /// Yes, as they are.
    AsTheyAre,
    /// Yes, with the modelview matrix of the first call loaded for the second inside a
    /// glPushMatrix/glPopMatrix of celgl's: the lists multiply or load the modelview matrix
    /// outside a push of their own (xscreensaver's molecule scales at the start of its list),
    /// which a plain second call would apply twice.
    FromTheModelview,
}

impl Repeat {
    /// Whether the lists can be called again at all.
    pub fn possible(self) -> bool {
        self != Repeat::No
    }
}

/// Whether calling display lists a second time, right after the first call, can draw the same
/// geometry under the same transforms and leave the driver's state as one call leaves it,
/// with the ink state (culling, polygon mode, depth test, program) kept: matrix operations
/// only inside a glPushMatrix/glPopMatrix pair of their own, or on the modelview matrix
/// when the lists are called and end in modelview mode ([`Repeat::FromTheModelview`]); no
/// culled face, polygon mode or program set, culling and the depth test not switched off; no attribute push left
/// unbalanced; nested lists the same (glCallLists offsets depend on a list base the first call
/// may change: no). `start_mode` is the matrix mode when the lists are called; `ops_of` gives
/// a list's recorded ops (None: an empty or unknown list, which does nothing).
pub fn repeatable<'a>(
    lists: impl IntoIterator<Item = u32>,
    start_mode: gl::GLenum,
    ops_of: &impl Fn(u32) -> Option<&'a [StateOp]>,
) -> Repeat {
    let mut w =
        Walk { start_mode, mode: start_mode, unit: 0, depths: Vec::new(), attrib: 0, budget: MAX_OPS, moves: false };
    let ok = lists.into_iter().all(|l| w.list(l, 0, ops_of))
        && w.depths.iter().all(|&(_, d)| d == 0)
        && w.attrib == 0
        && (!w.moves || w.mode == gl::MODELVIEW);
    match (ok, w.moves) {
        (false, _) => Repeat::No,
        (true, false) => Repeat::AsTheyAre,
        (true, true) => Repeat::FromTheModelview,
    }
}

/// The walk of [`repeatable`].
struct Walk {
    start_mode: gl::GLenum,
    mode: gl::GLenum,
    /// The active texture unit relative to the call's (texture matrix stacks are per unit).
    unit: u32,
    /// Pushes not yet popped, per matrix stack (mode, unit).
    depths: Vec<((gl::GLenum, u32), i32)>,
    attrib: i32,
    budget: usize,
    /// The modelview matrix is multiplied or loaded outside a push of the lists' own.
    moves: bool,
}

impl Walk {
    fn depth(&mut self) -> &mut i32 {
        let key = (self.mode, if self.mode == gl::TEXTURE { self.unit } else { 0 });
        let i = match self.depths.iter().position(|&(k, _)| k == key) {
            Some(i) => i,
            None => {
                self.depths.push((key, 0));
                self.depths.len() - 1
            }
        };
        &mut self.depths[i].1
    }

    fn list<'a>(&mut self, l: u32, nesting: usize, ops_of: &impl Fn(u32) -> Option<&'a [StateOp]>) -> bool {
        let Some(ops) = ops_of(l) else { return true };
        if nesting >= MAX_NESTING || ops.len() > self.budget {
            return false;
        }
        self.budget -= ops.len();
        for op in ops {
            let ok = match *op {
                StateOp::MatrixMode(m) => {
                    self.mode = m;
                    true
                }
                StateOp::ActiveTexture(u) => {
                    // Relative to the unit active at the call: only equality matters.
                    self.unit = u.wrapping_add(1);
                    true
                }
                StateOp::PushMatrix => {
                    *self.depth() += 1;
                    true
                }
                StateOp::PopMatrix => {
                    let d = self.depth();
                    *d -= 1;
                    *d >= 0
                }
                StateOp::LoadMatrix(_) | StateOp::MultMatrix(_) => {
                    if *self.depth() > 0 {
                        true
                    } else {
                        // The modelview stack the lists were called with: celgl can load its
                        // matrix again for the second call.
                        self.moves = true;
                        self.mode == gl::MODELVIEW && self.start_mode == gl::MODELVIEW
                    }
                }
                StateOp::PushAttrib(_) => {
                    self.attrib += 1;
                    true
                }
                StateOp::PopAttrib => {
                    self.attrib -= 1;
                    self.attrib >= 0
                }
                // Culling and the depth test switched on again change nothing the ink state
                // needs (molecule enables culling in its list); off, the second call would
                // draw every face's edges, or the hidden ones.
                StateOp::Enable(cap, on) => on || ![gl::CULL_FACE, gl::DEPTH_TEST].contains(&cap),
                StateOp::CullFace(_) | StateOp::PolygonMode(..) | StateOp::UseProgram(_) => false,
                StateOp::CallListOffset(_) | StateOp::ListBase(_) => false,
                StateOp::CallList(n) => self.list(n, nesting + 1, ops_of),
                _ => true,
            };
            if !ok {
                return false;
            }
        }
        true
    }
}

/// Whether display lists [`repeatable`] for the ink program can also be called again under
/// the classic fixed-function outline (a driver without GLSL: front faces culled, back faces
/// as lines, lighting, texturing, fog, colour sum and colour material off, the ink as the
/// current colour), which has no program to keep the ink colour and spare lines and points:
/// no draw of theirs has points, lines or colours from an array ([`StateOp::NoFixedInk`]),
/// and they set no colour and switch on none of the state the outline switches off. Nested
/// lists the same, to the same depth; a list of more ops than [`MAX_OPS`] is not.
pub fn fixed_repeatable<'a>(
    lists: impl IntoIterator<Item = u32>,
    ops_of: &impl Fn(u32) -> Option<&'a [StateOp]>,
) -> bool {
    fn list<'a>(l: u32, nesting: usize, budget: &mut usize, ops_of: &impl Fn(u32) -> Option<&'a [StateOp]>) -> bool {
        let Some(ops) = ops_of(l) else { return true };
        if nesting >= MAX_NESTING || ops.len() > *budget {
            return false;
        }
        *budget -= ops.len();
        ops.iter().all(|op| match *op {
            StateOp::NoFixedInk | StateOp::Color(_) => false,
            StateOp::Enable(cap, on) => !on || !FIXED_INK_OFF.contains(&cap),
            StateOp::CallList(n) => list(n, nesting + 1, budget, ops_of),
            StateOp::CallListOffset(_) => false,
            _ => true,
        })
    }
    let mut budget = MAX_OPS;
    lists.into_iter().all(|l| list(l, 0, &mut budget, ops_of))
}

/// What the fixed-function outline switches off for its draw (`shim::draw::scope::FixedInk`).
const FIXED_INK_OFF: [gl::GLenum; 8] = [
    gl::LIGHTING,
    gl::TEXTURE_1D,
    gl::TEXTURE_2D,
    gl::TEXTURE_3D,
    gl::TEXTURE_CUBE_MAP,
    gl::FOG,
    gl::COLOR_SUM,
    gl::COLOR_MATERIAL,
];

/// The triangles of a glBegin/glEnd primitive of `mode` from its vertices (x, y, z, w), as
/// positions divided by w (triangles with a vertex at w = 0 are left out). Modes without
/// triangles give none.
pub fn triangles_of(mode: gl::GLenum, verts: &[[f32; 4]]) -> Vec<[glam::Vec3; 3]> {
    let mut out = Vec::new();
    if crate::split::output_for(mode) != Some(crate::split::Output::Triangles) {
        return out;
    }
    let at = |i: usize| {
        let v = verts[i];
        (v[3] != 0.0).then(|| glam::Vec3::new(v[0], v[1], v[2]) / v[3])
    };
    crate::split::for_each_primitive(mode, verts.len(), |idx| {
        if let [a, b, c] = *idx {
            if let (Some(a), Some(b), Some(c)) = (at(a), at(b), at(c)) {
                out.push([a, b, c]);
            }
        }
    });
    out
}

/// Whether a triangle has no area of its own: two vertices coincide, or all three nearly lie
/// on a line (the sine of its angle at the first under 1e-4, as [`creases`] counts slivers), or
/// a vertex is not finite. GL counts a triangle of zero area as back-facing (GL 2.1 2.14.1:
/// front-facing only for a positive area), so the back-face method would draw its edges as
/// ink across the face it lies in (glxgears' gear faces are quad strips with every other quad
/// folded onto an edge).
pub fn zero_area(t: &[glam::Vec3; 3]) -> bool {
    let (u, v) = (t[1] - t[0], t[2] - t[0]);
    // |u x v| > 1e-4 |u| |v|, squared (no square roots: this runs per triangle per draw).
    let len2 = u.cross(v).length_squared();
    !(len2 > 1e-8 * u.length_squared() * v.length_squared() && len2.is_finite())
}

/// The vertex indices of the triangles of a glBegin `mode` primitive of `verts` (x, y, z, w)
/// that have an area ([`zero_area`]), three per triangle in GL's winding, or None where none
/// lacks one (the primitive can then be drawn again as it is, its own edges outlined; the
/// triangles also outline the diagonals GL's quads and polygons do not show). A vertex at
/// w = 0 has no place in object space: such a triangle is kept.
pub fn faced_triangles(mode: gl::GLenum, verts: &[[f32; 4]]) -> Option<Vec<u32>> {
    if crate::split::output_for(mode) != Some(crate::split::Output::Triangles) {
        return None;
    }
    let at = |i: usize| {
        let v = verts[i];
        (v[3] != 0.0).then(|| glam::Vec3::new(v[0], v[1], v[2]) / v[3])
    };
    let mut out = Vec::new();
    let mut dropped = false;
    crate::split::for_each_primitive(mode, verts.len(), |idx| {
        if let [a, b, c] = *idx {
            if let (Some(p), Some(q), Some(r)) = (at(a), at(b), at(c)) {
                if zero_area(&[p, q, r]) {
                    dropped = true;
                    return;
                }
            }
            out.extend([a as u32, b as u32, c as u32]);
        }
    });
    dropped.then_some(out)
}

/// The crease edges of a triangle mesh: the edges two triangles share (their end points equal
/// to the bit) whose faces' normals are more than `degrees` apart (the dihedral angle between
/// the faces less than 180 - `degrees`). Normals come from the triangles' winding, so a mesh
/// must be wound consistently (a flipped neighbour turns a flat edge into a crease). Edges of
/// one triangle only (the mesh's border), of more than two, and of degenerate triangles and
/// slivers are none. Deterministic: edges in the order of their first triangle.
pub fn creases(tris: &[[glam::Vec3; 3]], degrees: f32) -> Vec<[glam::Vec3; 2]> {
    let cos_max = degrees.to_radians().cos();
    // Per edge: (first triangle's normal, its end points, triangles sharing it, crease).
    type Seen = (glam::Vec3, [glam::Vec3; 2], u32, bool);
    let mut edges: EdgeMap = EdgeMap::default();
    let mut seen: Vec<Seen> = Vec::new();
    for t in tris {
        // Degenerate triangles and slivers (as at a pole whose vertices differ by rounding)
        // have no direction of their own.
        if zero_area(t) {
            continue;
        }
        let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            match edges.entry(edge_key(a, b)) {
                std::collections::hash_map::Entry::Occupied(e) => {
                    let s = &mut seen[*e.get()];
                    s.2 += 1;
                    s.3 = s.0.dot(n) < cos_max;
                }
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(seen.len());
                    seen.push((n, [a, b], 1, false));
                }
            }
        }
    }
    seen.into_iter().filter(|s| s.2 == 2 && s.3).map(|s| s.1).collect()
}

/// The outline of an open surface (drawn with two-sided lighting, where its back faces show)
/// seen through `mvp` (object to clip coordinates): its border, the edges of exactly one
/// triangle, and its silhouette where it folds over, the edges two triangles share (end points
/// equal to the bit) that face opposite ways on the screen (the signs of their projected
/// areas differ: which sign is the front does not matter). The back-face method cannot be used
/// there: the back faces it draws as ink are the surface the viewer sees. Triangles with a
/// vertex at or behind the eye (clip w <= 0) or of no projected area count for the edges they
/// share but face neither way. Deterministic: edges in the order of their first triangle.
pub fn open_outline(tris: &[[glam::Vec3; 3]], mvp: glam::Mat4) -> Vec<[glam::Vec3; 2]> {
    // Per edge: its end points, the triangles sharing it, the first one's facing, and whether
    // a later one faces the other way.
    let mut edges: EdgeMap = EdgeMap::default();
    let mut seen: Vec<([glam::Vec3; 2], u32, i8, bool)> = Vec::new();
    for t in tris {
        if t[0] == t[1] || t[1] == t[2] || t[2] == t[0] {
            continue; // no edges of its own
        }
        let f = facing(t, mvp);
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            match edges.entry(edge_key(a, b)) {
                std::collections::hash_map::Entry::Occupied(e) => {
                    let s = &mut seen[*e.get()];
                    s.1 += 1;
                    s.3 |= s.2 * f < 0;
                }
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(seen.len());
                    seen.push(([a, b], 1, f, false));
                }
            }
        }
    }
    seen.into_iter().filter(|s| s.1 == 1 || (s.1 == 2 && s.3)).map(|s| s.0).collect()
}

/// The silhouette of a surface seen through `mvp` (object to clip coordinates) with
/// one-sided lighting: the edges the back-face method's wide lines show on, found without
/// drawing the geometry again (`outline-method=edges`). An edge is on it where a front face
/// and a back face share it (end points equal to the bit), or where it borders one back face
/// only (the back-face method inks every back face's edges; of those only these can lie
/// beside a front face or open space). Front faces are those of positive projected area when
/// `ccw` (glFrontFace(GL_CCW)), negative otherwise, and back faces the rest (as GL counts a
/// face seen edge-on: the sides of a cube seen face-on outline its front square); triangles
/// wholly at or behind the eye face neither way, and those of no area ([`zero_area`]) count
/// for no edge. Deterministic: edges in the order of their first triangle.
pub fn silhouette_edges(tris: &[[glam::Vec3; 3]], mvp: glam::Mat4, ccw: bool) -> Vec<[glam::Vec3; 2]> {
    // One pass (the triangles are new at each draw): each edge's sides as they come.
    let facing = Facing::new(mvp, ccw);
    let mut edges: EdgeMap = EdgeMap::default();
    edges.reserve(tris.len() * 3 / 2);
    // Per edge: its end points, the triangles sharing it, and the sides they face.
    let mut seen: Vec<([glam::Vec3; 2], u32, u8)> = Vec::with_capacity(tris.len() * 3 / 2);
    for t in tris {
        if zero_area(t) {
            continue;
        }
        let n = (t[1] - t[0]).cross(t[2] - t[0]);
        let side = facing.side(t, n, n.length_squared());
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            match edges.entry(edge_key(a, b)) {
                std::collections::hash_map::Entry::Occupied(e) => {
                    let s = &mut seen[*e.get()];
                    s.1 += 1;
                    s.2 |= side;
                }
                std::collections::hash_map::Entry::Vacant(e) => {
                    e.insert(seen.len());
                    seen.push(([a, b], 1, side));
                }
            }
        }
    }
    seen.into_iter().filter(|s| on_silhouette(s.2, s.1)).map(|s| s.0).collect()
}

const FRONT: u8 = 1;
const BACK: u8 = 2;

/// Whether an edge of `n` triangles that face `seen` (FRONT and BACK or'ed) is on the
/// silhouette.
fn on_silhouette(seen: u8, n: u32) -> bool {
    seen == FRONT | BACK || (n == 1 && seen == BACK)
}

/// A triangle's side through a matrix ([`Faces::silhouette`] says how).
struct Facing {
    mvp: glam::Mat4,
    front: f32,
    by_plane: bool,
    eye: glam::Vec4,
    sign: f32,
    w_row: glam::Vec4,
}

impl Facing {
    fn new(mvp: glam::Mat4, ccw: bool) -> Facing {
        let front = if ccw { 1.0 } else { -1.0 };
        let det = mvp.determinant();
        let inv = mvp.inverse();
        let by_plane = det != 0.0 && det.is_finite() && inv.is_finite();
        Facing { mvp, front, by_plane, eye: inv.z_axis, sign: det.signum() * front, w_row: mvp.row(3) }
    }

    /// FRONT, BACK or 0 (every vertex at or behind the eye; with a matrix that cannot be
    /// inverted, any vertex) for triangle `t` of normal `n`
    /// ((p1 - p0) x (p2 - p0)) and `n2` = |n|^2.
    #[inline]
    fn side(&self, t: &[glam::Vec3; 3], n: glam::Vec3, n2: f32) -> u8 {
        if !self.by_plane {
            // GL counts a face of zero projected area (seen edge-on) as a back face.
            return match projected_area(t, self.mvp) {
                None => 0,
                Some(a) if a * self.front > 0.0 => FRONT,
                Some(_) => BACK,
            };
        }
        // Facing is the side of its plane the centre of projection lies on: right for the
        // visible part of a triangle that reaches behind the eye too (a wall passing the
        // camera); one wholly behind it shows nothing.
        if t.iter().all(|p| !(self.w_row.dot(p.extend(1.0)) > 0.0)) {
            return 0;
        }
        let v = self.eye.truncate() - self.eye.w * t[0];
        let s = n.dot(v);
        if s.is_nan() {
            0
        } else if s * s <= 1e-10 * n2 * v.length_squared() || s * self.sign <= 0.0 {
            BACK
        } else {
            FRONT
        }
    }
}

/// A mesh's triangles (those of area) and which of them share each edge, found once (for a
/// display list when it compiles), so that its silhouette at each draw ([`Faces::silhouette`])
/// costs a few operations a triangle and no hashing.
#[derive(Clone, Debug, Default)]
pub struct Faces {
    tris: Vec<[glam::Vec3; 3]>,
    /// Per triangle: (p1 - p0) x (p2 - p0) and its squared length.
    normals: Vec<(glam::Vec3, f32)>,
    /// Per edge: its end points, and its triangles' range in `sharing`.
    edges: Vec<([glam::Vec3; 2], u32, u32)>,
    sharing: Vec<u32>,
}

impl Faces {
    /// The triangles' edges (end points equal to the bit are one); triangles of no area
    /// ([`zero_area`]) are left out. Edges in the order of their first triangle.
    pub fn new(tris: &[[glam::Vec3; 3]]) -> Faces {
        let tris: Vec<[glam::Vec3; 3]> = tris.iter().filter(|t| !zero_area(t)).copied().collect();
        let normals = tris
            .iter()
            .map(|t| {
                let n = (t[1] - t[0]).cross(t[2] - t[0]);
                (n, n.length_squared())
            })
            .collect();
        let mut index: EdgeMap = EdgeMap::default();
        index.reserve(tris.len() * 3 / 2);
        // Per edge: end points and its triangles (the first inline, more in `extra`).
        let mut first: Vec<([glam::Vec3; 2], u32)> = Vec::with_capacity(tris.len() * 3 / 2);
        let mut extra: Vec<(u32, u32)> = Vec::new();
        for (i, t) in tris.iter().enumerate() {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                match index.entry(edge_key(a, b)) {
                    std::collections::hash_map::Entry::Occupied(e) => extra.push((*e.get() as u32, i as u32)),
                    std::collections::hash_map::Entry::Vacant(e) => {
                        e.insert(first.len());
                        first.push(([a, b], i as u32));
                    }
                }
            }
        }
        // Group the triangles per edge: counts, offsets, then fill.
        let mut count = vec![1u32; first.len()];
        for &(e, _) in &extra {
            count[e as usize] += 1;
        }
        let mut edges = Vec::with_capacity(first.len());
        let mut at = 0u32;
        for (k, (ends, _)) in first.iter().enumerate() {
            edges.push((*ends, at, count[k]));
            at += count[k];
        }
        let mut sharing = vec![0u32; at as usize];
        let mut fill: Vec<u32> = edges.iter().map(|e| e.1).collect();
        for (k, (_, t)) in first.iter().enumerate() {
            sharing[fill[k] as usize] = *t;
            fill[k] += 1;
        }
        for &(e, t) in &extra {
            sharing[fill[e as usize] as usize] = t;
            fill[e as usize] += 1;
        }
        Faces { tris, normals, edges, sharing }
    }

    /// The silhouette seen through `mvp`, as [`silhouette_edges`] defines it. A triangle's
    /// side is the sign of its projected area, found without projecting it: for clip
    /// coordinates c = M p with every w > 0, the area has the sign of det(M) times n . (E.xyz -
    /// E.w p0), where n is the triangle's object-space normal (p1 - p0) x (p2 - p0) and E =
    /// M^-1 (0, 0, 1, 0) the centre of projection in object space (the 3x3 determinant of
    /// the clip x, y, w rows is det(M) times the 4x4 one of p0, p1, p2, E). Seen edge-on up to
    /// rounding (the sine between n and E.xyz - E.w p0 under 1e-5): a back face. A matrix that
    /// cannot be inverted projects each triangle instead.
    pub fn silhouette(&self, mvp: glam::Mat4, ccw: bool) -> Vec<[glam::Vec3; 2]> {
        let facing = Facing::new(mvp, ccw);
        let sides: Vec<u8> = self.tris.iter().zip(&self.normals).map(|(t, &(n, n2))| facing.side(t, n, n2)).collect();
        let mut out = Vec::new();
        for &(ends, at, n) in &self.edges {
            let mut seen = 0u8;
            for &t in &self.sharing[at as usize..(at + n) as usize] {
                seen |= sides[t as usize];
            }
            if on_silhouette(seen, n) {
                out.push(ends);
            }
        }
        out
    }
}

/// Segments lengthened at both ends by `px` window pixels (seen through `mvp` on a viewport of
/// `size` pixels), along themselves in object space: wide lines end square across their major
/// axis, so two that meet at an angle leave a notch at the joint (where a silhouette turns
/// through 45 degrees, one x-major and the next y-major, no pixel of either covers it); half a
/// line's width more at each end closes it. Segments with an end at or behind the eye, or of
/// no length on the screen, are kept as they are.
pub fn lengthened(segs: &mut [[glam::Vec3; 2]], mvp: glam::Mat4, size: [f32; 2], px: f32) {
    for s in segs {
        let [a, b] = s.map(|p| mvp * p.extend(1.0));
        if !(a.w > 0.0 && b.w > 0.0) {
            continue;
        }
        let scale = glam::Vec2::from(size) * 0.5;
        let d = (b.truncate().truncate() / b.w - a.truncate().truncate() / a.w) * scale;
        let len = d.length();
        // An edge under a pixel long on the screen (seen end-on) closes no joint worth the
        // risk: lengthened by many times itself, an end would reach past the eye.
        if !(len >= 1.0 && len.is_finite()) {
            continue;
        }
        // At most by half the edge at each end, and only where both ends stay well in front
        // of the eye (clip w at least half of what it was: the line is not clipped away).
        let f = (px / len).min(0.5);
        let along = (s[1] - s[0]) * f;
        let out = [s[0] - along, s[1] + along];
        let w = out.map(|p| (mvp * p.extend(1.0)).w);
        if w[0] >= 0.5 * a.w && w[1] >= 0.5 * b.w {
            *s = out;
        }
    }
}

/// The side a triangle faces through `mvp`: the sign of its projected area (0 where a vertex
/// lies at or behind the eye, clip w <= 0, or the area is 0 or not a number).
fn facing(t: &[glam::Vec3; 3], mvp: glam::Mat4) -> i8 {
    let area = projected_area(t, mvp).unwrap_or(0.0);
    if area > 0.0 {
        1
    } else if area < 0.0 {
        -1
    } else {
        0
    }
}

/// Twice a triangle's signed area in normalized device coordinates through `mvp`; None where a
/// vertex lies at or behind the eye (clip w <= 0) or the area is not a number.
fn projected_area(t: &[glam::Vec3; 3], mvp: glam::Mat4) -> Option<f32> {
    let c = t.map(|p| mvp * p.extend(1.0));
    if c.iter().any(|c| !(c.w > 0.0)) {
        return None;
    }
    let q = c.map(|c| glam::Vec2::new(c.x / c.w, c.y / c.w));
    let (u, v) = (q[1] - q[0], q[2] - q[0]);
    let area = u.perp_dot(v);
    // Seen edge-on up to rounding (the sine of the projected angle under 1e-5): none.
    let edge_on = area * area <= 1e-10 * u.length_squared() * v.length_squared();
    Some(if edge_on { 0.0 } else { area }).filter(|a| !a.is_nan())
}

/// An edge's key: its end points' bits, in a fixed order.
type EdgeKey = [u32; 6];

fn edge_key(a: glam::Vec3, b: glam::Vec3) -> EdgeKey {
    let (ka, kb) = (a.to_array().map(f32::to_bits), b.to_array().map(f32::to_bits));
    let (lo, hi) = if ka <= kb { (ka, kb) } else { (kb, ka) };
    [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]]
}

/// Edges to their index, hashed with [`EdgeHasher`] (the outlines are found per draw).
type EdgeMap = std::collections::HashMap<EdgeKey, usize, std::hash::BuildHasherDefault<EdgeHasher>>;

/// A multiply-rotate hash (as rustc's FxHasher) for edge keys: the keys are the program's own
/// vertex bits, not input an attacker picks to collide, and SipHash cost more than the rest of
/// the outline.
#[derive(Default)]
struct EdgeHasher(u64);

impl std::hash::Hasher for EdgeHasher {
    fn finish(&self) -> u64 {
        // splitmix64's finaliser: the table's bucket bits depend on every input bit (float
        // keys such as 1.0 or 0.5 have all-zero low mantissa bits; without it a grid of
        // whole numbers landed in a few hundred buckets).
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn write(&mut self, bytes: &[u8]) {
        // Eight bytes a step (a key's end points arrive as one slice of 24 bytes).
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            let w = u64::from_le_bytes(c.try_into().expect("eight bytes"));
            self.0 = (self.0.rotate_left(5) ^ w).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
        }
        for &b in chunks.remainder() {
            self.write_u32(b as u32);
        }
    }
    fn write_u32(&mut self, i: u32) {
        self.0 = (self.0.rotate_left(5) ^ i as u64).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_usize(&mut self, i: usize) {
        self.0 = (self.0.rotate_left(5) ^ i as u64).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit cube as quads wound counter-clockwise seen from outside, as triangles.
    fn unit_cube() -> Vec<[glam::Vec3; 3]> {
        let c = |x: f32, y: f32, z: f32| [x, y, z, 1.0];
        let faces = [
            [c(0., 0., 0.), c(0., 1., 0.), c(1., 1., 0.), c(1., 0., 0.)],
            [c(0., 0., 1.), c(1., 0., 1.), c(1., 1., 1.), c(0., 1., 1.)],
            [c(0., 0., 0.), c(1., 0., 0.), c(1., 0., 1.), c(0., 0., 1.)],
            [c(0., 1., 0.), c(0., 1., 1.), c(1., 1., 1.), c(1., 1., 0.)],
            [c(0., 0., 0.), c(0., 0., 1.), c(0., 1., 1.), c(0., 1., 0.)],
            [c(1., 0., 0.), c(1., 1., 0.), c(1., 1., 1.), c(1., 0., 1.)],
        ];
        let verts: Vec<[f32; 4]> = faces.iter().flatten().copied().collect();
        triangles_of(gl::QUADS, &verts)
    }

    /// A square of two triangles, flat: its 4 border edges, not the diagonal. Folded (the
    /// second triangle turned over), the diagonal too. The closed cube (no border) seen along
    /// its diagonal: the six edges between faces turned to and from the viewer.
    #[test]
    fn an_open_surface_is_outlined_along_its_border_and_its_folds() {
        use glam::{Mat4, Vec3};
        let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        let flat = [[v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.)], [v(0., 0., 0.), v(1., 1., 0.), v(0., 1., 0.)]];
        let e = open_outline(&flat, Mat4::IDENTITY);
        assert_eq!(e.len(), 4, "{e:?}");
        assert!(!e.iter().any(|[a, b]| (*a - *b).abs().min_element() > 0.5), "no diagonal: {e:?}");
        // The second triangle folded over the diagonal onto the first (its far corner at
        // (1, 0, 0.5) on screen, wound the other way): the diagonal is a silhouette.
        let folded = [flat[0], [v(0., 0., 0.), v(1., 1., 0.), v(1., 0., 0.5)]];
        assert_eq!(open_outline(&folded, Mat4::IDENTITY).len(), 5);
        // The unit cube seen along its diagonal under an orthographic view: its six
        // silhouette edges (faces turned to and from the viewer meet there), no others.
        let tris = unit_cube();
        let view = Mat4::look_at_rh(Vec3::splat(3.0), Vec3::ZERO, Vec3::Y);
        let e = open_outline(&tris, Mat4::orthographic_rh_gl(-2., 2., -2., 2., 0.1, 10.) * view);
        assert_eq!(e.len(), 6, "{e:?}");
    }

    /// The cube seen along its diagonal: the six edges between faces turned to and from the
    /// viewer, whichever winding is the front. Seen face-on (its sides edge-on, back faces as
    /// GL counts them): the front square's four edges. A flat square: nothing where it faces
    /// the viewer, its border where it turns its back (what the back-face method inks).
    #[test]
    fn silhouette_edges_are_where_front_meets_back() {
        use glam::{Mat4, Vec3};
        let tris = unit_cube();
        let ortho = Mat4::orthographic_rh_gl(-2., 2., -2., 2., 0.1, 10.);
        let diagonal = ortho * Mat4::look_at_rh(Vec3::splat(3.0), Vec3::ZERO, Vec3::Y);
        for ccw in [true, false] {
            let e = silhouette_edges(&tris, diagonal, ccw);
            assert_eq!(Faces::new(&tris).silhouette(diagonal, ccw), e, "one pass and Faces agree");
            assert_eq!(e.len(), 6, "ccw {ccw}: {e:?}");
            // The two corners on the view axis, (0,0,0) and (1,1,1), are on no silhouette edge.
            assert!(e.iter().flatten().all(|p| *p != Vec3::ZERO && *p != Vec3::ONE), "{e:?}");
        }
        let face_on = ortho * Mat4::look_at_rh(Vec3::new(0.5, 0.5, 5.0), Vec3::new(0.5, 0.5, 0.0), Vec3::Y);
        let e = silhouette_edges(&tris, face_on, true);
        assert_eq!(e.len(), 4, "{e:?}");
        assert!(e.iter().flatten().all(|p| p.z == 1.0), "the front square's edges: {e:?}");
        let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
        let flat = [[v(0., 0., 0.), v(1., 0., 0.), v(1., 1., 0.)], [v(0., 0., 0.), v(1., 1., 0.), v(0., 1., 0.)]];
        assert!(silhouette_edges(&flat, Mat4::IDENTITY, true).is_empty());
        assert_eq!(silhouette_edges(&flat, Mat4::IDENTITY, false).len(), 4);
        // A triangle behind the eye faces neither way: no edge of its own.
        let persp = Mat4::perspective_rh_gl(1.0, 1.0, 0.1, 10.0);
        let behind = persp * Mat4::from_translation(Vec3::new(0., 0., 5.));
        assert!(silhouette_edges(&flat, behind, false).is_empty());
        // One that reaches from in front of the eye to behind it faces as its plane says: the
        // floor y = -1 under the eye from z = -10 to z = +10, wound to face up, seen from
        // above: front, no edge; wound to face down: back, its border (before: neither way).
        let up = [[v(-1., -1., -10.), v(-1., -1., 10.), v(1., -1., 10.)]];
        let down = [[v(-1., -1., -10.), v(1., -1., 10.), v(-1., -1., 10.)]];
        assert!(silhouette_edges(&up, persp, true).is_empty());
        assert_eq!(silhouette_edges(&down, persp, true).len(), 3);
        assert_eq!(Faces::new(&down).silhouette(persp, true).len(), 3);
    }

    /// A segment 10 pixels long on the screen grows by the asked pixels at each end, in
    /// object space along itself; one behind the eye stays.
    #[test]
    fn segments_lengthen_by_window_pixels() {
        use glam::{Mat4, Vec3};
        // [-1, 1] on a 100-pixel viewport: 50 pixels a unit.
        let mut s = [[Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.2, 0.0, 0.0)]];
        lengthened(&mut s, Mat4::IDENTITY, [100.0, 100.0], 2.5);
        assert!((s[0][0] - Vec3::new(-0.05, 0.0, 0.0)).length() < 1e-6, "{s:?}");
        assert!((s[0][1] - Vec3::new(0.25, 0.0, 0.0)).length() < 1e-6, "{s:?}");
        let p = Mat4::perspective_rh_gl(1.0, 1.0, 0.1, 10.0);
        let behind = [[Vec3::new(0.0, 0.0, 1.0), Vec3::new(0.2, 0.0, 1.0)]];
        let mut t = behind;
        lengthened(&mut t, p, [100.0, 100.0], 2.5);
        assert_eq!(t, behind);
        // Seen nearly end-on from near the eye: a fraction of a pixel on the screen, it stays
        // (lengthened by px / len, an end went past the eye and the line across the screen).
        let p = Mat4::perspective_rh_gl(1.0, 1.0, 0.02, 50.0);
        let end_on = [[Vec3::new(0.001, 0.0, -0.03), Vec3::new(0.0011, 0.0, -5.0)]];
        let mut t = end_on;
        lengthened(&mut t, p, [200.0, 200.0], 2.0);
        assert_eq!(t, end_on);
        // Long on the screen but reaching from near the eye far away: both ends stay in front.
        let mut t = [[Vec3::new(0.01, 0.0, -0.025), Vec3::new(2.0, 0.0, -5.0)]];
        lengthened(&mut t, p, [200.0, 200.0], 2.0);
        assert!(t[0].iter().all(|q| (p * q.extend(1.0)).w > 0.0), "{t:?}");
    }

    /// The plane test gives each triangle the side its projected area gives it: random
    /// triangles (fixed seed) through random perspective and orthographic views, with both
    /// windings, against projecting them, where every vertex lies in front of the eye and the
    /// face is not within 1e-3 of edge-on (where rounding may decide either way).
    #[test]
    fn the_plane_test_faces_triangles_as_their_projection_does() {
        use glam::{Mat4, Vec3};
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f32 / (1u64 << 53) as f32 * 2.0 - 1.0
        };
        let mut checked = 0;
        for case in 0..200 {
            let eye = Vec3::new(rnd(), rnd(), rnd()) * 6.0;
            let view =
                Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Y) * Mat4::from_scale(Vec3::new(1.0, 0.5 + rnd().abs(), 1.0));
            let proj = if case % 2 == 0 {
                Mat4::perspective_rh_gl(1.0, 1.3, 0.1, 50.0)
            } else {
                Mat4::orthographic_rh_gl(-3., 3., -2., 2., 0.1, 50.)
            };
            let mvp = proj * view;
            let t = [0; 3].map(|_| Vec3::new(rnd(), rnd(), rnd()) * 2.0);
            let (Some(area), false) = (projected_area(&t, mvp), zero_area(&t)) else { continue };
            let q = t.map(|p| mvp * p.extend(1.0));
            let (u, v) = ((q[1] / q[1].w - q[0] / q[0].w).truncate(), (q[2] / q[2].w - q[0] / q[0].w).truncate());
            if area.abs() < 1e-3 * u.truncate().length() * v.truncate().length() {
                continue;
            }
            for ccw in [true, false] {
                // One triangle: its edges are its border, inked where it is a back face.
                let back = (area > 0.0) != ccw;
                let e = Faces::new(&[t]).silhouette(mvp, ccw);
                assert_eq!(silhouette_edges(&[t], mvp, ccw), e, "one pass and Faces agree");
                assert_eq!(e.len(), if back { 3 } else { 0 }, "case {case} ccw {ccw}: area {area}, t {t:?}");
                checked += 1;
            }
        }
        assert!(checked > 200, "{checked}");
    }

    /// Edge keys of a grid of whole numbers (all-zero low mantissa bits) spread over the low
    /// bits a hash table takes its bucket from: of 65536 keys, the 16 low bits take at least
    /// 35000 values (uniform hashing gives about 41400; before the finaliser, 1024).
    #[test]
    fn grid_edge_keys_spread_over_the_low_bits() {
        use std::hash::{BuildHasher, BuildHasherDefault};
        let b = BuildHasherDefault::<EdgeHasher>::default();
        let mut seen = std::collections::HashSet::new();
        for x in 0..256 {
            for z in 0..256 {
                let (p, q) = (glam::Vec3::new(x as f32, 0.0, z as f32), glam::Vec3::new(x as f32 + 1.0, 0.0, z as f32));
                seen.insert(b.hash_one(edge_key(p, q)) & 0xffff);
            }
        }
        assert!(seen.len() >= 35000, "{} distinct low 16 bits", seen.len());
    }

    #[test]
    fn a_cube_has_twelve_creases_a_smooth_sphere_none() {
        use glam::Vec3;
        let tris = unit_cube();
        assert_eq!(tris.len(), 12);
        let e = creases(&tris, 60.0);
        assert_eq!(e.len(), 12, "{e:?}");
        for [a, b] in &e {
            let d = (*a - *b).abs();
            assert!((d.x + d.y + d.z - 1.0).abs() < 1e-6, "a cube edge, not a diagonal: {a} {b}");
        }
        assert!(creases(&tris, 90.0).is_empty(), "the cube's faces are exactly 90 degrees apart");
        // A sphere of 16 x 32 quads: neighbours at most 360/32 degrees apart.
        let p = |i: usize, j: usize| {
            let (th, ph) = (std::f32::consts::PI * i as f32 / 16.0, std::f32::consts::TAU * j as f32 / 32.0);
            let v = Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin());
            [v.x, v.y, v.z, 1.0]
        };
        let mut sphere = Vec::new();
        for i in 0..16 {
            let strip: Vec<[f32; 4]> = (0..=32).flat_map(|j| [p(i, j % 32), p(i + 1, j % 32)]).collect();
            sphere.extend(triangles_of(gl::QUAD_STRIP, &strip));
        }
        assert!(creases(&sphere, 60.0).is_empty());
        assert!(!creases(&sphere, 5.0).is_empty(), "finer than its facets: creases");
        assert!(triangles_of(gl::LINES, &[[0.0, 0.0, 0.0, 1.0]; 24]).is_empty());
    }
    use glam::{Mat4, Vec3};

    fn check(lists: &[Vec<StateOp>], call: &[u32]) -> bool {
        repeat(lists, call, gl::MODELVIEW) == Repeat::AsTheyAre
    }

    fn repeat(lists: &[Vec<StateOp>], call: &[u32], mode: gl::GLenum) -> Repeat {
        let of = |l: u32| lists.get(l as usize).map(|v| v.as_slice());
        repeatable(call.iter().copied(), mode, &of)
    }

    #[test]
    fn lists_that_move_the_modelview_are_repeated_from_its_matrix() {
        let m = Mat4::from_scale(Vec3::splat(0.9));
        let scaled = vec![StateOp::MultMatrix(m), StateOp::Draw];
        let loaded = vec![StateOp::LoadMatrix(m), StateOp::Draw];
        let projection =
            vec![StateOp::MatrixMode(gl::PROJECTION), StateOp::MultMatrix(m), StateOp::MatrixMode(gl::MODELVIEW)];
        let ends_elsewhere = vec![StateOp::MultMatrix(m), StateOp::MatrixMode(gl::PROJECTION)];
        let pops_below = vec![StateOp::MultMatrix(m), StateOp::PopMatrix];
        let lists = vec![scaled, loaded, projection, ends_elsewhere, pops_below];
        assert_eq!(repeat(&lists, &[0], gl::MODELVIEW), Repeat::FromTheModelview, "molecule's glScalef");
        assert_eq!(repeat(&lists, &[1], gl::MODELVIEW), Repeat::FromTheModelview);
        assert_eq!(repeat(&lists, &[0], gl::PROJECTION), Repeat::No, "called in another mode");
        for l in 2..5 {
            assert_eq!(repeat(&lists, &[l], gl::MODELVIEW), Repeat::No, "list {l}");
        }
        assert!(Repeat::FromTheModelview.possible() && Repeat::AsTheyAre.possible() && !Repeat::No.possible());
    }

    #[test]
    fn set_only_lists_are_repeatable_relative_matrix_changes_are_not() {
        let m = Mat4::from_translation(Vec3::X);
        let gears = vec![StateOp::ShadeModel(gl::FLAT), StateOp::Normal(Vec3::Z), StateOp::Draw];
        let pushed = vec![StateOp::PushMatrix, StateOp::MultMatrix(m), StateOp::Draw, StateOp::PopMatrix];
        let moved = vec![StateOp::MultMatrix(m), StateOp::Draw];
        let loaded = vec![StateOp::LoadMatrix(m), StateOp::Draw];
        let unbalanced = vec![StateOp::PushMatrix, StateOp::Draw];
        let popped = vec![StateOp::PopMatrix, StateOp::Draw];
        let other_mode = vec![
            StateOp::PushMatrix,
            StateOp::MatrixMode(gl::PROJECTION),
            StateOp::MultMatrix(m),
            StateOp::MatrixMode(gl::MODELVIEW),
            StateOp::PopMatrix,
        ];
        let culls = vec![StateOp::Enable(gl::CULL_FACE, false), StateOp::Draw];
        let enables = vec![StateOp::Enable(gl::CULL_FACE, true), StateOp::Enable(gl::DEPTH_TEST, true), StateOp::Draw];
        let faces = vec![StateOp::CullFace(gl::BACK), StateOp::Draw];
        let textured = vec![StateOp::Enable(gl::TEXTURE_2D, true), StateOp::BindTexture(gl::TEXTURE_2D, 3)];
        let lists = vec![gears, pushed, moved, loaded, unbalanced, popped, other_mode, culls, textured, enables, faces];
        let wants = [true, true, false, false, false, false, false, false, true, true, false];
        for (l, want) in wants.into_iter().enumerate() {
            assert_eq!(check(&lists, &[l as u32]), want, "list {l}");
        }
        assert!(check(&lists, &[0, 1, 8, 99]), "a run of repeatable lists (99: unknown, draws nothing)");
        assert!(!check(&lists, &[0, 2]));
        // Nested: a list calling a repeatable one is; calling one that moves is not.
        let nested =
            vec![vec![StateOp::CallList(1)], pushed_list(m), vec![StateOp::CallList(3)], vec![StateOp::MultMatrix(m)]];
        assert!(check(&nested, &[0]));
        assert!(!check(&nested, &[2]));
        // A list that calls itself is cut off at the nesting limit.
        let selfish = vec![vec![StateOp::CallList(0)]];
        assert!(!check(&selfish, &[0]));
        // A push in one list popped by the next of the run balances.
        let split = vec![vec![StateOp::PushMatrix, StateOp::MultMatrix(m)], vec![StateOp::PopMatrix]];
        assert!(check(&split, &[0, 1]));
        assert!(!check(&split, &[0]));
    }

    #[test]
    fn lists_with_lines_colours_or_lighting_switched_on_are_not_called_again_without_the_program() {
        let sphere = vec![StateOp::Material(gl::FRONT, gl::DIFFUSE, [1.0; 4], 4), StateOp::Draw];
        let points = vec![StateOp::Draw, StateOp::NoFixedInk];
        let coloured = vec![StateOp::Color(glam::Vec4::ONE), StateOp::Draw];
        let lit = vec![StateOp::Enable(gl::LIGHTING, true), StateOp::Draw];
        let textured = vec![StateOp::Enable(gl::TEXTURE_2D, true), StateOp::Draw];
        let unlit = vec![StateOp::Enable(gl::LIGHTING, false), StateOp::Enable(gl::CULL_FACE, true), StateOp::Draw];
        let calls_points = vec![StateOp::CallList(1)];
        let lists = [sphere, points, coloured, lit, textured, unlit, calls_points];
        let of = |l: u32| lists.get(l as usize).map(|v| v.as_slice());
        let wants = [true, false, false, false, false, true, false];
        for (l, want) in wants.into_iter().enumerate() {
            assert_eq!(fixed_repeatable([l as u32], &of), want, "list {l}");
        }
        assert!(fixed_repeatable([0, 5, 99], &of));
        assert!(!fixed_repeatable([0, 1], &of));
    }

    fn pushed_list(m: Mat4) -> Vec<StateOp> {
        vec![StateOp::PushMatrix, StateOp::MultMatrix(m), StateOp::Draw, StateOp::PopMatrix]
    }

    #[test]
    fn the_line_is_twice_the_outline() {
        assert_eq!(line_width(0), 0.0);
        assert_eq!(line_width(3), 6.0);
    }

    #[test]
    fn zero_area_triangles_are_left_out_of_the_outline() {
        use glam::Vec3;
        // glxgears' face strip: inner, outer, the inner again, the next outer.
        let v = |x: f32, y: f32| [x, y, 0.0, 1.0];
        let strip = [v(0.3, 0.0), v(1.0, 0.0), v(0.3, 0.0), v(0.9, 0.4), v(0.2, 0.2), v(0.7, 0.7)];
        let tris = faced_triangles(gl::QUAD_STRIP, &strip).expect("some have no area");
        assert_eq!(tris.len() % 3, 0);
        for t in tris.chunks(3) {
            let p = [0, 1, 2].map(|k| Vec3::new(strip[t[k] as usize][0], strip[t[k] as usize][1], 0.0));
            assert!(!zero_area(&p), "{t:?}");
        }
        // A plain quad keeps its own edges (drawn as it is).
        assert_eq!(faced_triangles(gl::QUADS, &[v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)]), None);
        assert!(zero_area(&[Vec3::ZERO, Vec3::X, Vec3::X * 2.0]), "collinear");
        assert!(zero_area(&[Vec3::ZERO, Vec3::X, Vec3::splat(f32::NAN)]), "not finite");
        assert!(!zero_area(&[Vec3::ZERO, Vec3::X, Vec3::Y]));
    }
}
