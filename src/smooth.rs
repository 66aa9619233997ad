//! `mode=smooth`: band boundaries that follow the smooth surface the vertex normals describe,
//! not the triangles.
//!
//! On a coarse mesh every other mode sits at the floor its interpolation allows: the pixel at
//! window position (x, y) shows the flat triangle's point there, and the band comes from the
//! normal interpolated at that point of the triangle. The smooth surface the normals describe
//! (the sphere the 8x16 mesh approximates) lies off the flat triangle, so the point of it that
//! the pixel shows is elsewhere on the patch, with another normal: the terminator is displaced
//! by about the distance between the two (a few pixels on the accuracy sphere).
//!
//! Here each lit triangle whose vertex normals diverge is refined in place: sub-triangles in
//! the triangle's own plane (the geometry, the silhouette and the depth stay the mesh's, so
//! nothing can crack or poke through other geometry), and at each sub-vertex the normal of the
//! point of the smooth patch that the same pixel shows. The patch is Phong tessellation's
//! (Boubekeur and Alexa 2008: the flat point projected onto each corner's tangent plane,
//! blended by the barycentric weights, shape factor [`SHAPE`]); the patch point on the view
//! ray through a sub-vertex is found by a few fixed-point steps in the triangle's barycentric
//! coordinates, and its normal is the normals interpolated at that point (the Phong normal).
//! The shim then computes t = L.n there and splits the sub-triangles into bands as `mode=split`
//! does.
//!
//! Where to refine: an edge is halved while the (Phong) normals at its two ends differ by more
//! than the angle limit and a band boundary may pass near it (the t of its two ends, widened
//! by a margin for how far the smooth surface's t can stray from them, [`margin`], reach a
//! band start), down to [`MAX_DEPTH`] halvings. Far from every boundary the whole triangle is
//! one band whatever the surface does, so it is left as it is. The decision depends only on the
//! edge's two ends, and every value is computed with the corners in one canonical order, so two
//! triangles that share an edge (same positions and normals) cut it at the same points, bit for
//! bit: no T-junctions. A triangle whose normals agree (a flat face) stays one triangle, its
//! corners exactly as given.

use glam::{Mat4, Vec3, Vec4};

/// Phong tessellation's shape factor (Boubekeur and Alexa recommend 3/4).
pub const SHAPE: f32 = 0.5;
/// The most halvings of an edge (a triangle becomes at most 4^MAX_DEPTH sub-triangles).
pub const MAX_DEPTH: u32 = 5;
/// The default angle limit in degrees (`smooth-angle`): the normals at an edge's two ends may
/// differ by this much before it is halved.
pub const DEFAULT_ANGLE: f32 = 4.0;
/// The smallest and largest `smooth-angle`.
pub const ANGLE_RANGE: (f32, f32) = (0.5, 60.0);
/// Fixed-point steps of the view-ray search.
const STEPS: usize = 3;

/// How far from the t at an edge's two ends the smooth surface's t can be, over the edge or
/// a triangle it bounds, for end normals `cos_phi` apart: normalising an interpolated normal
/// lengthens it by at most 1 / cos(phi) (at an edge's middle 1 / cos(phi/2); at a triangle's
/// centre with equal angles about 1 / (1 - (1 - cos phi) / 3)), so t moves by less than
/// 1 / cos(phi) - 1; the view-ray correction moves the point by a fraction of the patch's
/// height, of the same order. Twice 1 - cos(phi) covers both for phi up to 60 degrees (where
/// 1 / cos(phi) - 1 = 1 and 2 (1 - cos(phi)) = 1), and is taken at least 1e-3 (rounding).
pub fn margin(cos_phi: f32) -> f32 {
    (2.0 * (1.0 - cos_phi)).max(1e-3)
}

/// A corner of a triangle as the program gave it: object-space position (homogeneous) and
/// normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corner {
    /// glVertex's position.
    pub pos: [f32; 4],
    /// glNormal's normal (any length; GL's normalisation is the caller's).
    pub normal: Vec3,
    /// t = L.n there (the caller's lighting, as `t_of` of [`Refiner::refine`] would give it).
    pub t: f32,
}

/// A vertex of a refined triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Barycentric weights of the three corners (in the caller's order); a corner has one
    /// weight exactly 1.
    pub bary: [f32; 3],
    /// The canonical order in which to sum over the corners ([`Sample::mix`]).
    order: [u8; 3],
    /// The normal to light it with (object space; at a corner, the corner's own; elsewhere
    /// unit length times the interpolated length of the corners' normals, so GL's scaling of
    /// unnormalised normals is kept).
    pub normal: Vec3,
    /// The point to light it at (object space, w = 1): the smooth patch's point on the view ray
    /// through the sub-vertex (at a corner, the corner).
    pub surface: [f32; 4],
    /// t = L.n from `normal` at `surface` (the caller's lighting).
    pub t: f32,
    /// The interpolated (uncorrected) unit normal, for the refinement decision; zero if none.
    phong: Vec3,
    /// t from the uncorrected normal at the flat point (an edge's points depend on its two
    /// ends only), for the refinement decision.
    t_edge: f32,
}

impl Sample {
    /// The vertex attributes of this sample: the corners' `v` mixed by its weights, summed in
    /// the canonical order (the same bits from both triangles of a shared edge). A corner
    /// gives the corner's own values.
    pub fn mix<const W: usize>(&self, v: [&[f32; W]; 3]) -> [f32; W] {
        if let Some(k) = self.bary.iter().position(|&w| w == 1.0) {
            return *v[k];
        }
        let mut out = [0.0; W];
        for &k in &self.order {
            let (w, src) = (self.bary[k as usize], v[k as usize]);
            if w == 0.0 {
                continue;
            }
            for (o, s) in out.iter_mut().zip(src) {
                *o += w * s;
            }
        }
        out
    }
}

/// How triangles are refined: the angle limit and the view rays (from the matrices at
/// glBegin).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Refiner {
    cos_limit: f32,
    /// The object-space homogeneous point every view ray passes through: the eye (w != 0,
    /// perspective) or the direction of view (w = 0, orthographic); None: no matrices to
    /// find it (singular), and no correction along the ray.
    ray: Option<Vec4>,
}

/// The prepared triangle (canonical order).
struct Tri {
    /// Corner positions (affine) and unit normals, indexed like the caller's corners.
    p: [Vec3; 3],
    n: [Vec3; 3],
    len: [f32; 3],
    order: [u8; 3],
    /// [`margin`] of each edge, indexed by the corner opposite it.
    edge_margin: [f32; 3],
    /// The plane's normal (unnormalised) and the barycentric solve's terms.
    plane: Vec3,
    e1: Vec3,
    e2: Vec3,
    d00: f32,
    d01: f32,
    d11: f32,
    den: f32,
}

impl Refiner {
    /// A refiner for the angle limit in degrees (clamped to [`ANGLE_RANGE`]; NaN: the
    /// default), with view rays from the modelview and projection matrices.
    pub fn new(angle_deg: f32, modelview: Mat4, projection: Mat4) -> Refiner {
        let a = if angle_deg.is_nan() { DEFAULT_ANGLE } else { angle_deg.clamp(ANGLE_RANGE.0, ANGLE_RANGE.1) };
        // Points of one window position differ only in clip z: the ray through them is the
        // line to (P M)^-1 (0, 0, 1, 0).
        let mvp = projection * modelview;
        let ray = (mvp.determinant().abs() > 0.0)
            .then(|| mvp.inverse() * Vec4::Z)
            .filter(|r| r.is_finite() && r.length_squared() > 0.0)
            .map(|r| r / r.abs().max_element());
        Refiner { cos_limit: a.to_radians().cos(), ray }
    }

    /// Refines one triangle: `emit` gets each sub-triangle's three samples, in the
    /// triangle's winding, each with its t from `t_of(normal, point)` (object space; a
    /// corner's is its own [`Corner::t`]). `cuts`:
    /// where the bands start (refinement is only needed near them). A triangle that needs no
    /// refinement (normals that agree, no band boundary near, degenerate input: zero-area,
    /// zero or non-finite normals, w of 0) is given whole, its corners as they came. Returns
    /// the number of sub-triangles.
    pub fn refine(
        &self,
        c: [Corner; 3],
        cuts: &[f32],
        t_of: &mut dyn FnMut(Vec3, [f32; 4]) -> f32,
        mut emit: impl FnMut([&Sample; 3]),
    ) -> usize {
        let corner = |k: usize| {
            let mut bary = [0.0; 3];
            bary[k] = 1.0;
            let t = c[k].t;
            Sample { bary, order: [0, 1, 2], normal: c[k].normal, surface: c[k].pos, t, phong: Vec3::ZERO, t_edge: t }
        };
        let s: [Sample; 3] = std::array::from_fn(corner);
        // The common case first, without square roots: no two normals further apart than the
        // limit (the limit is below 90 degrees, so its cosine is positive). NaN counts as apart
        // (`prepare` then rejects it).
        let c2 = self.cos_limit * self.cos_limit;
        let apart = |a: Vec3, b: Vec3| {
            let d = a.dot(b);
            !(d > 0.0 && d * d >= c2 * a.length_squared() * b.length_squared())
        };
        let n = c.map(|k| k.normal);
        if !(apart(n[0], n[1]) || apart(n[1], n[2]) || apart(n[2], n[0])) {
            emit([&s[0], &s[1], &s[2]]);
            return 1;
        }
        let Some(tri) = self.prepare(&c) else {
            emit([&s[0], &s[1], &s[2]]);
            return 1;
        };
        let s = s.map(|mut x| {
            x.order = tri.order;
            x.phong = tri.n[x.bary.iter().position(|&w| w == 1.0).unwrap_or(0)];
            x
        });
        if !(0..3).any(|k| self.splits(&tri, &s[k], &s[(k + 1) % 3], cuts)) {
            emit([&s[0], &s[1], &s[2]]);
            return 1;
        }
        let mut count = 0;
        let mut counted = |x: [&Sample; 3]| {
            count += 1;
            emit(x)
        };
        let mut ctx = Ctx { tri: &tri, cuts, t_of, emit: &mut counted };
        self.recurse(&mut ctx, [&s[0], &s[1], &s[2]], 0);
        count
    }

    /// Whether the edge a-b is halved (by its two ends only): their normals differ by more
    /// than the limit and a band start lies within a margin of their t: [`margin`] of the
    /// edge, or of the triangle's edge it lies on (the smooth surface's t near it strays from
    /// the interpolated one by as much as over the whole edge), or inside the triangle of its
    /// widest edge.
    fn splits(&self, tri: &Tri, a: &Sample, b: &Sample, cuts: &[f32]) -> bool {
        let d = a.phong.dot(b.phong);
        if a.phong == Vec3::ZERO || b.phong == Vec3::ZERO || !(d < self.cos_limit) {
            return false;
        }
        let outer = match (0..3).find(|&j| a.bary[j] == 0.0 && b.bary[j] == 0.0) {
            Some(j) => tri.edge_margin[j],
            None => tri.edge_margin.iter().copied().fold(0.0, f32::max),
        };
        let m = margin(d).max(outer);
        let (lo, hi) = (a.t_edge.min(b.t_edge) - m, a.t_edge.max(b.t_edge) + m);
        // A NaN t (no light direction) compares false: no boundary known to be far.
        !(lo <= hi) || cuts.iter().any(|&c| lo <= c && c <= hi)
    }

    fn recurse(&self, x: &mut Ctx, s: [&Sample; 3], depth: u32) {
        let split = std::array::from_fn::<bool, 3, _>(|k| {
            depth < MAX_DEPTH && self.splits(x.tri, s[k], s[(k + 1) % 3], x.cuts)
        });
        let n = split.iter().filter(|&&x| x).count();
        let mid = |x: &mut Ctx, k: usize| {
            self.sample(x, std::array::from_fn(|i| 0.5 * (s[k].bary[i] + s[(k + 1) % 3].bary[i])))
        };
        let d = depth + 1;
        match n {
            0 => (x.emit)(s),
            3 => {
                let (m0, m1, m2) = (mid(x, 0), mid(x, 1), mid(x, 2));
                self.recurse(x, [s[0], &m0, &m2], d);
                self.recurse(x, [&m0, s[1], &m1], d);
                self.recurse(x, [&m2, &m1, s[2]], d);
                self.recurse(x, [&m0, &m1, &m2], d);
            }
            1 => {
                // Edge k (s[k]-s[k+1]) halved: two triangles through the opposite corner.
                let k = split.iter().position(|&x| x).unwrap_or(0);
                let (a, b, c) = (s[k], s[(k + 1) % 3], s[(k + 2) % 3]);
                let m = mid(x, k);
                self.recurse(x, [a, &m, c], d);
                self.recurse(x, [&m, b, c], d);
            }
            _ => {
                // Two edges halved: k is the one left whole (c-a below is it).
                let k = split.iter().position(|&x| !x).unwrap_or(0);
                let (a, b, c) = (s[(k + 1) % 3], s[(k + 2) % 3], s[k]);
                let (m0, m1) = (mid(x, (k + 1) % 3), mid(x, (k + 2) % 3));
                self.recurse(x, [&m0, b, &m1], d);
                self.recurse(x, [a, &m0, &m1], d);
                self.recurse(x, [a, &m1, c], d);
            }
        }
    }

    /// The triangle's corners in affine form, with unit normals, or None where it is not
    /// refined.
    fn prepare(&self, c: &[Corner; 3]) -> Option<Tri> {
        let mut p = [Vec3::ZERO; 3];
        let mut n = [Vec3::ZERO; 3];
        let mut len = [0.0; 3];
        for k in 0..3 {
            let [x, y, z, w] = c[k].pos;
            if !(w != 0.0 && w.is_finite()) {
                return None;
            }
            p[k] = Vec3::new(x, y, z) / w;
            let l = c[k].normal.length();
            if !(l > 0.0 && l.is_finite() && p[k].is_finite()) {
                return None;
            }
            n[k] = c[k].normal / l;
            len[k] = l;
        }
        // One order for every triangle that shares these corners.
        let key = |k: usize| {
            let q = c[k].pos.map(f32::to_bits);
            let m = c[k].normal.to_array().map(f32::to_bits);
            (q, m)
        };
        let mut order = [0u8, 1, 2];
        order.sort_by_key(|&k| key(k as usize));
        let [i0, i1, i2] = order.map(|k| k as usize);
        let e1 = p[i1] - p[i0];
        let e2 = p[i2] - p[i0];
        let plane = e1.cross(e2);
        let (d00, d01, d11) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let den = d00 * d11 - d01 * d01;
        if !(plane.length_squared() > 0.0 && den > 0.0 && den.is_finite()) {
            return None; // zero area
        }
        let edge_margin = std::array::from_fn(|j| margin(n[(j + 1) % 3].dot(n[(j + 2) % 3])));
        Some(Tri { p, n, len, order, edge_margin, plane, e1, e2, d00, d01, d11, den })
    }

    /// The sample at barycentric weights `w` (caller's order; never a corner: the corners
    /// are given, and midpoints of distinct points are none).
    fn sample(&self, x: &mut Ctx, w: [f32; 3]) -> Sample {
        let t = x.tri;
        let flat = t.point(w);
        let phong = t.normal(w).normalize_or_zero();
        let mut at = w;
        if let Some(dir) = self.ray.map(|r| r.truncate() - r.w * flat) {
            let dn = dir.dot(t.plane);
            // Rays that graze the plane (a triangle seen edge-on) are left uncorrected.
            if dn.abs() > 0.05 * dir.length() * t.plane.length() {
                for _ in 0..STEPS {
                    let v = t.displacement(at);
                    // Along the ray onto the plane: the in-plane offset of the patch point.
                    let delta = v - dir * (v.dot(t.plane) / dn);
                    let next = t.offset(w, -delta);
                    if !next.iter().all(|x| x.is_finite() && *x >= -0.5) {
                        at = w;
                        break;
                    }
                    at = next;
                }
            }
        }
        let normal = t.normal(at).normalize_or_zero() * t.sum_len(at);
        let surface = t.point(at) + t.displacement(at);
        let flat4 = [flat.x, flat.y, flat.z, 1.0];
        let phong_len = t.sum_len(w);
        let t_edge = (x.t_of)(phong * phong_len, flat4);
        let (normal, surface) = if normal.is_finite() && surface.is_finite() && normal != Vec3::ZERO {
            (normal, [surface.x, surface.y, surface.z, 1.0])
        } else {
            (phong * phong_len, flat4)
        };
        let tt = (x.t_of)(normal, surface);
        Sample { bary: w, order: t.order, normal, surface, t: tt, phong, t_edge }
    }
}

/// What the recursion carries.
struct Ctx<'a> {
    tri: &'a Tri,
    cuts: &'a [f32],
    t_of: &'a mut dyn FnMut(Vec3, [f32; 4]) -> f32,
    emit: &'a mut dyn FnMut([&Sample; 3]),
}

impl Tri {
    /// Sum over the corners in canonical order.
    fn sum(&self, w: [f32; 3], f: impl Fn(usize) -> Vec3) -> Vec3 {
        let mut s = Vec3::ZERO;
        for &k in &self.order {
            let wk = w[k as usize];
            if wk != 0.0 {
                s += wk * f(k as usize);
            }
        }
        s
    }

    /// The interpolated length of the corners' normals.
    fn sum_len(&self, w: [f32; 3]) -> f32 {
        self.order.iter().map(|&k| w[k as usize] * self.len[k as usize]).sum()
    }

    fn point(&self, w: [f32; 3]) -> Vec3 {
        self.sum(w, |k| self.p[k])
    }

    fn normal(&self, w: [f32; 3]) -> Vec3 {
        self.sum(w, |k| self.n[k])
    }

    /// Phong tessellation's offset of the patch from the flat point at `w`:
    /// SHAPE x (sum_k w_k proj_k(p) - p), proj_k onto corner k's tangent plane.
    fn displacement(&self, w: [f32; 3]) -> Vec3 {
        let p = self.point(w);
        -SHAPE * self.sum(w, |k| (p - self.p[k]).dot(self.n[k]) * self.n[k])
    }

    /// The weights of the flat point at `w` moved by the in-plane vector `d`.
    fn offset(&self, w: [f32; 3], d: Vec3) -> [f32; 3] {
        let (a, b) = (d.dot(self.e1), d.dot(self.e2));
        let b1 = (self.d11 * a - self.d01 * b) / self.den;
        let b2 = (self.d00 * b - self.d01 * a) / self.den;
        let [i0, i1, i2] = self.order.map(|k| k as usize);
        let mut out = w;
        out[i0] -= b1 + b2;
        out[i1] += b1;
        out[i2] += b2;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ortho() -> Refiner {
        // glOrtho(-1.2, 1.2, -1.2, 1.2, -10, 10), identity modelview.
        let p = Mat4::orthographic_rh_gl(-1.2, 1.2, -1.2, 1.2, -10.0, 10.0);
        Refiner::new(DEFAULT_ANGLE, Mat4::IDENTITY, p)
    }

    /// The accuracy bench's light: t = L.n / |n| for L = (1, 1, 1) / sqrt(3), one band start
    /// at 0.5.
    fn bench_t(n: Vec3, _: [f32; 4]) -> f32 {
        n.dot(Vec3::ONE) / 3f32.sqrt() / n.length()
    }
    const CUTS: &[f32] = &[0.5];

    /// A t that is always at a band start: refinement by the angle alone.
    fn at_cut(_: Vec3, _: [f32; 4]) -> f32 {
        0.5
    }

    fn on_sphere(p: Vec3) -> Corner {
        Corner { pos: [p.x, p.y, p.z, 1.0], normal: p, t: bench_t(p, [0.0; 4]) }
    }

    /// The octahedron's faces (outward winding).
    fn octahedron() -> Vec<[Corner; 3]> {
        let (x, y, z) = (Vec3::X, Vec3::Y, Vec3::Z);
        let mut out = Vec::new();
        for sx in [1.0, -1.0] {
            for sy in [1.0, -1.0] {
                for sz in [1.0, -1.0] {
                    let (a, b, c) = (x * sx, y * sy, z * sz);
                    let tri = if sx * sy * sz > 0.0 { [a, b, c] } else { [a, c, b] };
                    out.push(tri.map(on_sphere));
                }
            }
        }
        out
    }

    /// The accuracy sphere's triangles (bench.c's build_sphere).
    fn sphere(lat: usize, lon: usize) -> Vec<[Corner; 3]> {
        use std::f64::consts::PI;
        let ring = |i: usize, j: usize| {
            if i == 0 {
                return Vec3::Y;
            }
            if i == lat {
                return -Vec3::Y;
            }
            let th = PI * i as f64 / lat as f64;
            let ph = 2.0 * PI * (j % lon) as f64 / lon as f64;
            Vec3::new((th.sin() * ph.cos()) as f32, th.cos() as f32, (th.sin() * ph.sin()) as f32)
        };
        let mut t = Vec::new();
        for i in 0..lat {
            for j in 0..lon {
                let (a, b, c, d) = (ring(i, j), ring(i + 1, j), ring(i + 1, j + 1), ring(i, j + 1));
                if i != lat - 1 {
                    t.push([a, b, c].map(on_sphere));
                }
                if i != 0 {
                    t.push([a, c, d].map(on_sphere));
                }
            }
        }
        t
    }

    /// The angle between two directions, in radians.
    fn angle(a: Vec3, b: Vec3) -> f32 {
        a.normalize().dot(b.normalize()).clamp(-1.0, 1.0).acos()
    }

    /// On a unit-sphere mesh viewed along z: every sub-vertex's smooth point lies near the
    /// sphere and its normal near the sphere's normal where the view ray through the
    /// sub-vertex meets the sphere, much nearer than the normal interpolated on the flat
    /// triangle (the per-pixel mode's). Returns (largest distance off the sphere over the
    /// triangle's bound, corrected normal error, uncorrected), the errors over sub-vertices
    /// seen at most 60 degrees from their normal.
    fn check_mesh(tris: &[[Corner; 3]]) -> (f32, f32, f32) {
        let r = ortho();
        let (mut off, mut worst, mut worst_flat) = (0.0f32, 0.0f32, 0.0f32);
        for c in tris {
            // Every t at a band start: refined by the angle alone, everywhere.
            let c = &c.map(|k| Corner { t: 0.5, ..k });
            // The largest angle between corner normals.
            let cos_phi = (0..3).map(|k| c[k].normal.dot(c[(k + 1) % 3].normal)).fold(1.0f32, f32::min);
            let bound = (1.0 - cos_phi).powi(2);
            r.refine(*c, CUTS, &mut at_cut, |s| {
                for x in s {
                    assert!(x.normal.is_finite() && (x.normal.length() - 1.0).abs() < 1e-5, "{x:?}");
                    let surf = Vec3::from_slice(&x.surface[..3]);
                    off = off.max((surf.length() - 1.0).abs() / bound.max(1e-12));
                    let flat = Vec3::from_slice(&x.mix([&c[0].pos, &c[1].pos, &c[2].pos])[..3]);
                    let z2 = 1.0 - flat.x * flat.x - flat.y * flat.y;
                    if z2 < 0.25 {
                        continue;
                    }
                    let truth = Vec3::new(flat.x, flat.y, z2.sqrt() * flat.z.signum());
                    worst = worst.max(angle(x.normal, truth));
                    worst_flat = worst_flat.max(angle(x.phong, truth));
                }
            });
        }
        (off, worst, worst_flat)
    }

    #[test]
    fn refined_sphere_meshes_have_the_spheres_normals() {
        // Shape 1/2 cancels the second-order gap between the patch and a sphere whose normals
        // are its radii (at an edge's middle, with angle phi between the end normals, the patch
        // lies at cos(phi/2) (1 + sin^2(phi/2) / 2) = 1 - 3/32 (1 - cos phi)^2 + ...): what is
        // left is fourth order.
        let (off, _, _) = check_mesh(&octahedron());
        assert!(off <= 0.5, "{off}");
        for m in [sphere(8, 16), sphere(32, 64)] {
            let (off, corrected, flat) = check_mesh(&m);
            assert!(off <= 0.5, "{off}");
            // The interpolated normal at the flat point is off by the flat triangle's
            // first-order misplacement; the patch point's, by the patch's fourth-order one.
            assert!(corrected <= 0.25 * flat, "{corrected} against {flat}");
        }
    }

    /// Rasterises triangles of (x, y, z, nx, ny, nz) at the pixel centres of an n x n window
    /// over [-1.2, 1.2]^2 (the accuracy bench's glOrtho), nearest surface wins: per pixel the
    /// band of t = L.n linearly interpolated from the vertices (`renormalise` false: the split
    /// and per-vertex modes), or of the interpolated normal renormalised (true: `mode=pixel`).
    fn raster(tris: &[[[f64; 6]; 3]], n: usize, renormalise: bool) -> Vec<Option<bool>> {
        let l = glam::DVec3::splat(1.0 / 3f64.sqrt());
        let mut depth = vec![f64::NEG_INFINITY; n * n];
        let mut out = vec![None; n * n];
        let to_px = |c: f64| (c + 1.2) / 2.4 * n as f64;
        for t in tris {
            let s: Vec<[f64; 2]> = t.iter().map(|p| [to_px(p[0]), to_px(p[1])]).collect();
            let area = (s[1][0] - s[0][0]) * (s[2][1] - s[0][1]) - (s[2][0] - s[0][0]) * (s[1][1] - s[0][1]);
            if area == 0.0 {
                continue;
            }
            let nrm = t.map(|p| glam::DVec3::new(p[3], p[4], p[5]));
            let tv = nrm.map(|m| l.dot(m) / m.length());
            let lo = |k: usize| s.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min).floor().max(0.0) as usize;
            let hi = |k: usize| (s.iter().map(|p| p[k]).fold(f64::NEG_INFINITY, f64::max).ceil() as usize).min(n);
            for y in lo(1)..hi(1) {
                for x in lo(0)..hi(0) {
                    let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                    let e = |i: usize, j: usize| {
                        (s[j][0] - s[i][0]) * (py - s[i][1]) - (s[j][1] - s[i][1]) * (px - s[i][0])
                    };
                    let w = [e(1, 2) / area, e(2, 0) / area, e(0, 1) / area];
                    if w.iter().any(|&wk| wk < 0.0) {
                        continue;
                    }
                    let z = w[0] * t[0][2] + w[1] * t[1][2] + w[2] * t[2][2];
                    let k = y * n + x;
                    if z <= depth[k] {
                        continue;
                    }
                    depth[k] = z;
                    let ti = if renormalise {
                        let m = w[0] * nrm[0] + w[1] * nrm[1] + w[2] * nrm[2];
                        l.dot(m) / m.length()
                    } else {
                        w[0] * tv[0] + w[1] * tv[1] + w[2] * tv[2]
                    };
                    out[k] = Some(ti >= 0.5);
                }
            }
        }
        out
    }

    /// The share of pixels in the wrong band against the sphere's own band at each pixel
    /// centre (the accuracy bench's measure: light (1, 1, 1), threshold 0.5).
    fn wrong_share(bands: &[Option<bool>], n: usize) -> f64 {
        let l = [1.0 / 3f64.sqrt(); 3];
        let (mut surface, mut wrong) = (0, 0);
        for (k, b) in bands.iter().enumerate() {
            let (u, v) =
                (-1.2 + 2.4 * ((k % n) as f64 + 0.5) / n as f64, -1.2 + 2.4 * ((k / n) as f64 + 0.5) / n as f64);
            let r2 = u * u + v * v;
            if let (Some(b), true) = (b, r2 < 1.0) {
                surface += 1;
                let lit = (u * l[0] + v * l[1] + (1.0 - r2).sqrt() * l[2]) >= 0.5;
                wrong += (*b != lit) as usize;
            }
        }
        wrong as f64 / surface as f64
    }

    /// The accuracy bench's measure on the software rasterisation: the refined 8x16 sphere
    /// has at most half the wrong-band pixels of the per-pixel mode's floor (interpolated,
    /// renormalised normals on the unrefined mesh), the 32x64 sphere no more than that floor.
    #[test]
    fn refined_spheres_beat_the_per_pixel_floor() {
        let as_f64 = |p: [f32; 4], n: Vec3| [p[0], p[1], p[2], n.x, n.y, n.z].map(|v| v as f64);
        for ((lat, lon), share) in [((8, 16), 0.5), ((32, 64), 1.0)] {
            let mesh = sphere(lat, lon);
            let flat: Vec<_> = mesh.iter().map(|c| c.map(|k| as_f64(k.pos, k.normal))).collect();
            let per_vertex = wrong_share(&raster(&flat, 256, false), 256);
            let per_pixel = wrong_share(&raster(&flat, 256, true), 256);
            let mut refined = Vec::new();
            for c in &mesh {
                ortho().refine(*c, CUTS, &mut bench_t, |s| {
                    refined.push(s.map(|x| as_f64(x.mix([&c[0].pos, &c[1].pos, &c[2].pos]), x.normal)))
                });
            }
            let smooth = wrong_share(&raster(&refined, 256, false), 256);
            eprintln!(
                "{lat}x{lon}: per vertex {per_vertex:.5}, per pixel {per_pixel:.5}, smooth {smooth:.5} ({} triangles)",
                refined.len()
            );
            assert!(per_pixel < per_vertex);
            assert!(smooth <= share * per_pixel, "{lat}x{lon}: {smooth} against the floor {per_pixel}");
        }
    }

    /// The smooth point of each sub-vertex lies on the view ray through it: along the view
    /// direction under glOrtho, on the line from the eye under a perspective projection (the
    /// eye at (0, 0, 4) in object space under a modelview that moves the sphere 4 away), for
    /// triangles seen within 60 degrees of their normal (further off, the search need not
    /// converge and the sub-vertex keeps the patch's normal at its own place).
    #[test]
    fn smooth_points_lie_on_the_view_rays() {
        let mv = Mat4::from_translation(Vec3::new(0.0, 0.0, -4.0));
        let persp = Mat4::perspective_rh_gl(0.6, 1.0, 1.0, 10.0);
        let ortho_p = Mat4::orthographic_rh_gl(-1.2, 1.2, -1.2, 1.2, -10.0, 10.0);
        for (proj, eye) in [(persp, Some(Vec3::new(0.0, 0.0, 4.0))), (ortho_p, None)] {
            let r = Refiner::new(DEFAULT_ANGLE, mv, proj);
            let mut checked = 0;
            let mut worst = 0.0f32;
            for c in sphere(8, 16) {
                let p = c.map(|k| Vec3::from_slice(&k.pos[..3]));
                let plane = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
                r.refine(c, CUTS, &mut at_cut, |s| {
                    for x in s {
                        let flat = Vec3::from_slice(&x.mix([&c[0].pos, &c[1].pos, &c[2].pos])[..3]);
                        let surf = Vec3::from_slice(&x.surface[..3]);
                        let along = surf - flat;
                        if along.length() < 1e-6 {
                            continue; // a corner, or no correction
                        }
                        let dir = match eye {
                            Some(e) => flat - e,
                            None => Vec3::Z,
                        };
                        if dir.normalize().dot(plane).abs() < 0.5 {
                            continue; // seen from more than 60 degrees off the triangle's normal
                        }
                        let off = along.cross(dir.normalize()).length();
                        worst = worst.max(off / along.length());
                        checked += 1;
                    }
                });
            }
            assert!(checked > 100, "{checked}");
            // Each fixed-point step shrinks the miss by the patch's slope over the flat
            // triangle (below sin(phi / 2) = 0.28 for the mesh's widest angle, 32 degrees)
            // times the tangent of the view angle (at most tan 60 degrees = 1.73): after three
            // steps at most 0.48^3 = 0.11 of the point's offset is left.
            assert!(worst <= 0.11, "{worst} of the offset off the ray");
        }
    }

    #[test]
    fn a_flat_quad_is_not_subdivided() {
        let r = ortho();
        let n = Vec3::new(0.2, 0.3, 0.9);
        let q = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]].map(|p| Corner {
            pos: [p[0], p[1], p[2], 1.0],
            normal: n,
            t: 0.5,
        });
        for tri in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            let mut got = Vec::new();
            assert_eq!(r.refine(tri, CUTS, &mut at_cut, |s| got.push(s.map(|x| (x.bary, x.normal, x.surface)))), 1);
            let corners = tri.map(|c| (c.normal, c.pos));
            assert_eq!(got.len(), 1);
            for (k, (b, n, p)) in got[0].iter().enumerate() {
                assert_eq!(b[k], 1.0);
                assert_eq!((*n, *p), corners[k]);
            }
        }
    }

    #[test]
    fn shared_edges_are_cut_at_the_same_points() {
        // Two triangles of the 8x16 sphere that share an edge, one given in another order:
        // the cut points on the edge are the same bits from both.
        // Every t at a band start: cut by the angle alone.
        let tris: Vec<_> = sphere(8, 16).into_iter().map(|c| c.map(|k| Corner { t: 0.5, ..k })).collect();
        let r = ortho();
        let edge_points = |c: [Corner; 3], a: usize, b: usize| {
            let mut pts = Vec::new();
            r.refine(c, CUTS, &mut at_cut, |s| {
                for x in s {
                    let others = (0..3).filter(|&k| k != a && k != b);
                    if others.clone().all(|k| x.bary[k] == 0.0) {
                        let p = x.mix([&c[0].pos, &c[1].pos, &c[2].pos]);
                        pts.push(p.map(f32::to_bits));
                    }
                }
            });
            pts.sort();
            pts.dedup();
            pts
        };
        // Triangles 0 ([a, b, c]) and 1 ([a, c, d]) of the first band share a-c... the first
        // ring's triangles: [pole, b, c] only; take the second band's pair (i = 1, j = 0).
        let (t0, t1) = (tris[16], tris[17]);
        assert_eq!(t0[0], t1[0]);
        assert_eq!(t0[2], t1[1]);
        let e0 = edge_points(t0, 0, 2);
        let rotated = [t1[1], t1[2], t1[0]];
        let e1 = edge_points(rotated, 2, 0);
        assert!(e0.len() > 2, "the edge is cut");
        assert_eq!(e0, e1);
    }

    #[test]
    fn degenerate_input_gives_finite_output() {
        let r = ortho();
        let good = |p: [f32; 3]| Corner { pos: [p[0], p[1], p[2], 1.0], normal: Vec3::from(p), t: 0.5 };
        let cases: Vec<[Corner; 3]> = vec![
            // zero and NaN normals
            [good([1.0, 0.0, 0.0]), Corner { normal: Vec3::ZERO, ..good([0.0, 1.0, 0.0]) }, good([0.0, 0.0, 1.0])],
            [good([1.0, 0.0, 0.0]), Corner { normal: Vec3::NAN, ..good([0.0, 1.0, 0.0]) }, good([0.0, 0.0, 1.0])],
            // zero area (a repeated corner, collinear corners)
            [good([1.0, 0.0, 0.0]), good([1.0, 0.0, 0.0]), good([0.0, 0.0, 1.0])],
            [good([1.0, 0.0, 0.0]), good([0.0, 0.0, 0.0]), good([-1.0, 0.0, 0.0])],
            // w = 0, infinite position, opposite normals, huge and tiny coordinates
            [
                Corner { pos: [1.0, 0.0, 0.0, 0.0], ..good([1.0, 0.0, 0.0]) },
                good([0.0, 1.0, 0.0]),
                good([0.0, 0.0, 1.0]),
            ],
            [
                Corner { pos: [f32::INFINITY, 0.0, 0.0, 1.0], ..good([1.0, 0.0, 0.0]) },
                good([0.0, 1.0, 0.0]),
                good([0.0, 0.0, 1.0]),
            ],
            [
                Corner { normal: Vec3::Z, ..good([0.0, 0.0, 0.0]) },
                Corner { normal: -Vec3::Z, ..good([1.0, 0.0, 0.0]) },
                Corner { normal: Vec3::X, ..good([0.0, 1.0, 0.0]) },
            ],
            [good([1e30, 0.0, 0.0]), good([0.0, 1e30, 0.0]), good([0.0, 0.0, 1e30])],
            [good([1e-30, 0.0, 0.0]), good([0.0, 1e-30, 0.0]), good([0.0, 0.0, 1e-30])],
        ];
        let singular = Refiner::new(DEFAULT_ANGLE, Mat4::ZERO, Mat4::IDENTITY);
        let nan_angle = Refiner::new(f32::NAN, Mat4::IDENTITY, Mat4::IDENTITY);
        for c in &cases {
            for r in [r, singular, nan_angle] {
                let n = r.refine(*c, CUTS, &mut bench_t, |s| {
                    for x in s {
                        let corner = x.bary.iter().position(|&w| w == 1.0);
                        assert!(x.bary.iter().all(|w| w.is_finite()), "{c:?} {x:?}");
                        if corner.is_none() {
                            assert!(x.normal.is_finite() && x.surface.iter().all(|v| v.is_finite()), "{c:?} {x:?}");
                        }
                    }
                });
                assert!((1..=4usize.pow(MAX_DEPTH)).contains(&n), "{n}");
            }
        }
    }

    #[test]
    fn the_angle_limit_sets_the_depth() {
        // A quarter of a great circle's worth of normals over one edge: halved until the
        // pieces turn by at most the limit.
        let tri = [on_sphere(Vec3::X), on_sphere(Vec3::Y), on_sphere(Vec3::new(1.0, 1.0, 1.0).normalize())];
        let count = |deg: f32| Refiner::new(deg, Mat4::IDENTITY, Mat4::IDENTITY).refine(tri, CUTS, &mut at_cut, |_| {});
        // X-Y turns by 90 degrees: halved once (45 each); the edges to the third corner (55)
        // stay whole, and so does the new one to it (35).
        assert_eq!(count(60.0), 2);
        assert!(count(10.0) > count(30.0));
        assert!(count(0.5) <= 4usize.pow(MAX_DEPTH));
    }
}
