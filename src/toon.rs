//! The toon math: eye-space normals as the driver computes them, the light vectors, the signed
//! diffuse term t = L.n, and the two colours of the seed's ramp (Equations 4 and 5).
//!
//! Robust by construction: every function returns a finite value for any input (zero, tiny,
//! huge, NaN or infinite normals; singular matrices; a light at the vertex). Where there is no
//! direction at all the term is [`NO_LIGHT`] (-2), which the ramp maps to the shadow band.

use crate::state::{Lighting, Material};
use glam::{DMat3, Mat3, Mat4, Vec3, Vec4};

/// The t used when a vertex has no usable normal or no light reaches it: below every
/// threshold (thresholds are -1..1), the bottom of the clamped range.
pub const NO_LIGHT: f32 = -2.0;

/// Scales `v` to unit length without overflow or underflow. Infinite components give the
/// direction of the infinities; NaN or all-zero give None.
#[inline]
pub fn robust_normalize(v: Vec3) -> Option<Vec3> {
    let mut v = v;
    if !v.is_finite() {
        if v.is_nan() {
            return None;
        }
        v = Vec3::new(inf_sign(v.x), inf_sign(v.y), inf_sign(v.z));
    }
    let m = v.abs().max_element();
    if !(m > 0.0) {
        return None;
    }
    let u = v / m;
    let len = u.length();
    if !(len > 0.0) || !len.is_finite() {
        return None;
    }
    Some(u / len)
}

fn max_abs(m: DMat3) -> f64 {
    m.x_axis.abs().max_element().max(m.y_axis.abs().max_element()).max(m.z_axis.abs().max_element())
}

fn inf_sign(c: f32) -> f32 {
    if c.is_infinite() {
        c.signum()
    } else {
        0.0
    }
}

/// Lengths outside this range are degenerate input (a 1e-30 or 1e30 normal): celgl uses the
/// direction instead of reproducing the driver's overflow or underflow.
const SANE_MIN: f32 = 1e-12;
const SANE_MAX: f32 = 1e12;

/// Plain input, for which the toon program may skip its per-vertex robustness: with a plain
/// object normal (every component finite, the largest magnitude in [PLAIN_MIN, PLAIN_MAX]),
/// a plain modelview ([`plain_modelview`]) and plain directional lights ([`plain_direction`]),
/// the eye-space normal's largest component lies in (5.8e-11, 1.8e10), well inside
/// (SANE_MIN, SANE_MAX), so the robust program's selects all pick the plain arithmetic and
/// GL_NORMALIZE cannot overflow or underflow (derivation at [`plain_modelview`]).
/// The smallest largest-magnitude of a plain direction.
pub const PLAIN_MIN: f32 = 1e-6;
/// The largest magnitude of a plain direction.
pub const PLAIN_MAX: f32 = 1e6;

/// Whether an object-space normal (or a directional light's position) is plain: finite,
/// largest magnitude in [PLAIN_MIN, PLAIN_MAX]. On the bits (it runs per glNormal): the
/// magnitudes' bit patterns order as the magnitudes, and infinities and NaNs lie above every
/// finite one.
#[inline(always)]
pub fn plain_direction(v: [f32; 3]) -> bool {
    let a = v.map(|c| c.to_bits() & 0x7fff_ffff);
    let hi = a[0].max(a[1]).max(a[2]);
    (PLAIN_MIN.to_bits()..=PLAIN_MAX.to_bits()).contains(&hi)
}

/// Whether the modelview's upper 3x3 A is plain for the toon program: well conditioned and
/// of moderate scale. With F its Frobenius norm and s1 >= s2 >= s3 its singular values,
/// s1 <= F and s3 = |det| / (s1 s2) >= |det| / F^2, so F <= 1e4, |det| >= 1e-4 F^2 and
/// |det| >= 1e-3 F^3 give s1 <= 1e4, s3 >= 1e-4 and a condition s1 / s3 <= F^3 / |det| <= 1e3
/// (which the driver's f32 inverse holds well). The normal matrix A^-T has the singular
/// values 1/s1 .. 1/s3, within [1e-4, 1e4]: a plain normal (length 1e-6 .. 1.8e6) maps to
/// one of length 1e-10 .. 1.8e10, whose largest component is in (5.8e-11, 1.8e10). A uniform
/// scale s is plain for s in [3e-4, 5.7e3]. In f64: a scale of 1e-20 underflows the
/// determinant in f32.
pub fn plain_modelview(m: &Mat4) -> bool {
    let a = DMat3::from_cols(
        m.x_axis.truncate().as_dvec3(),
        m.y_axis.truncate().as_dvec3(),
        m.z_axis.truncate().as_dvec3(),
    );
    let f = (a.x_axis.length_squared() + a.y_axis.length_squared() + a.z_axis.length_squared()).sqrt();
    // NaN fails the comparisons.
    let det = a.determinant().abs();
    f <= 1e4 && det >= 1e-4 * f * f && det >= 1e-3 * f * f * f
}

/// Whether a matrix a display list multiplies or loads keeps the modelview plain whatever it
/// was: its upper 3x3 is a rotation (or reflection) to within 1e-4 (translations are free).
/// A list's scales, whose products the list cannot bound, count as not plain.
pub fn rigid(m: &Mat4) -> bool {
    let a = DMat3::from_cols(
        m.x_axis.truncate().as_dvec3(),
        m.y_axis.truncate().as_dvec3(),
        m.z_axis.truncate().as_dvec3(),
    );
    let d = a.transpose() * a - DMat3::IDENTITY;
    max_abs(d) <= 1e-4 // NaN fails
}

/// Takes object-space normals to eye space the way GL does: by the inverse transpose of the
/// modelview's upper 3x3 (spec 2.11.3), then GL_RESCALE_NORMAL's factor or GL_NORMALIZE.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalTransform {
    m: Mat3,
    normalize: bool,
    /// Without `normalize`: the object normal's length must be checked too (`eye_normal`);
    /// false where `m` is orthonormal to within 1e-6, so that an eye normal of ordinary length
    /// has an object normal of ordinary length but within 1e-6 of the bounds (a check
    /// saved per vertex: about 12 instructions).
    object_check: bool,
}

impl NormalTransform {
    /// Prepares the transform for a modelview and the two enables. Computed in f64: the
    /// determinant's sign decides which side a normal faces, and f32 gets it wrong for
    /// ill-conditioned matrices; cofactors of tiny or huge matrices under- or overflow f32.
    pub fn new(modelview: Mat4, normalize: bool, rescale: bool) -> NormalTransform {
        let a = DMat3::from_mat4(modelview.as_dmat4());
        let (a0, a1, a2) = (a.x_axis, a.y_axis, a.z_axis);
        // Cofactor matrix: inverse transpose times the determinant, defined for singular
        // matrices too.
        let cof = DMat3::from_cols(a1.cross(a2), a2.cross(a0), a0.cross(a1));
        let det = a0.dot(a1.cross(a2));
        if det != 0.0 && det.is_finite() && cof.is_finite() {
            let mut inv_t = cof * (1.0 / det);
            if rescale && !normalize {
                // f = 1 / |third row of the inverse|; the inverse's third row is inv_t's
                // third column.
                let r = inv_t.z_axis.length();
                if r > 0.0 && r.is_finite() {
                    inv_t *= 1.0 / r;
                }
            }
            let m = inv_t.as_mat3();
            let big = max_abs(inv_t);
            if m.is_finite() && (1e-30..=1e30).contains(&big) {
                // Orthonormal: |m n| = |n| to within 1e-6 (the check is on m^T m in f64).
                let mf = m.as_dmat3();
                let object_check = max_abs(mf.transpose() * mf - DMat3::IDENTITY) > 1e-6;
                return NormalTransform { m, normalize, object_check };
            }
            // The exact lengths do not fit f32: keep the direction only.
            return NormalTransform { m: (inv_t * (1.0 / big)).as_mat3(), normalize: true, object_check: false };
        }
        // Singular or non-finite modelview: only the direction of the cofactors means anything.
        let big = max_abs(cof);
        let m = if cof.is_finite() && big > 0.0 {
            (cof * (1.0 / big)).as_mat3()
        } else if cof.is_finite() {
            Mat3::ZERO
        } else {
            Mat3::IDENTITY
        };
        NormalTransform { m, normalize: true, object_check: false }
    }

    /// The eye-space normal used for lighting, or None where the input has no direction.
    /// Without GL_NORMALIZE the normal is used as given unless its object-space or eye-space
    /// length is outside [SANE_MIN, SANE_MAX] (an infinite one's is): then its direction, as
    /// the toon program's vertex shader decides it.
    #[inline]
    pub fn eye_normal(&self, n: Vec3) -> Option<Vec3> {
        let sane = |v: Vec3| (SANE_MIN * SANE_MIN..=SANE_MAX * SANE_MAX).contains(&v.length_squared());
        if !n.is_finite() {
            // An infinite normal's length is not ordinary: its direction.
            return robust_normalize(self.m * robust_normalize(n)?);
        }
        let e = self.m * n;
        if !self.normalize && sane(e) && (!self.object_check || sane(n)) {
            Some(e)
        } else {
            robust_normalize(e)
        }
    }
}

/// One enabled light, ready for per-vertex use.
#[derive(Clone, Copy, Debug, PartialEq)]
enum PreparedLight {
    /// Directional: one L for the whole primitive, and one factor: GL cones a directional
    /// light too (its spot factor from L), and never attenuates it.
    Directional { d: Option<Vec3>, f: f32 },
    /// Positional: L from the vertex to this eye-space point, optionally limited by a cone
    /// (spot direction, cos cutoff, exponent), attenuated unless the factors are GL's
    /// defaults (1, 0, 0).
    Positional { p: Vec3, spot: Option<(Vec3, f32, f32)>, atten: Option<[f32; 3]> },
}

/// One light's part at a vertex: the signed diffuse term t = L.n of the front face (the back
/// face's is -t) and the light's GL factor f, its attenuation times its spot factor (1 for a
/// directional light). f does not depend on the normal: it scales the light's ambient too.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightTerm {
    /// L.n, or [`NO_LIGHT`] where there is no direction (no normal, the light at the vertex).
    pub t: f32,
    /// Attenuation times spot factor, finite and in [0, [`MAX_FACTOR`]].
    pub f: f32,
}

/// The largest light factor used: an attenuation that divides by zero (all factors 0 at the
/// light) saturates whatever it lights instead of giving infinities.
pub const MAX_FACTOR: f32 = 1.0e6;

/// The enabled lights of a context, prepared once per primitive.
#[derive(Clone, Debug, PartialEq)]
pub struct Lights {
    lights: Vec<PreparedLight>,
    positional: bool,
    /// Some light's factor varies over a surface ([`Lights::factors_vary`]).
    varies: bool,
    /// Every light's factor is 1 everywhere ([`Lights::factors_one`]).
    ones: bool,
}

impl Lights {
    /// Prepares every enabled light.
    pub fn new(lighting: &Lighting) -> Lights {
        let mut lights = Vec::new();
        let (mut positional, mut varies, mut ones) = (false, false, true);
        for l in lighting.lights.iter().filter(|l| l.enabled) {
            let p = l.position;
            if p.w == 0.0 || !p.w.is_finite() {
                let d = robust_normalize(p.truncate());
                let f = if l.spot_cutoff != 180.0 {
                    let e = if l.spot_exponent.is_finite() { l.spot_exponent.max(0.0) } else { 0.0 };
                    match (d, robust_normalize(l.spot_direction)) {
                        (Some(d), Some(axis)) => spot_factor((-d).dot(axis), l.spot_cutoff.to_radians().cos(), e),
                        _ => 0.0,
                    }
                } else {
                    1.0
                };
                ones &= f == 1.0;
                lights.push(PreparedLight::Directional { d, f });
            } else {
                positional = true;
                let pt = p.truncate() / p.w;
                let pt = if pt.is_finite() { pt } else { p.truncate() };
                let spot = if l.spot_cutoff != 180.0 {
                    let e = if l.spot_exponent.is_finite() { l.spot_exponent.max(0.0) } else { 0.0 };
                    robust_normalize(l.spot_direction).map(|d| (d, l.spot_cutoff.to_radians().cos(), e))
                } else {
                    None
                };
                let atten = (l.attenuation != [1.0, 0.0, 0.0]).then_some(l.attenuation);
                varies |= spot.is_some() || atten.is_some_and(|[_, k1, k2]| k1 != 0.0 || k2 != 0.0);
                ones &= spot.is_none() && atten.is_none();
                lights.push(PreparedLight::Positional { p: pt, spot, atten });
            }
        }
        Lights { lights, positional, varies, ones }
    }

    /// Whether any light needs the eye-space vertex position.
    pub fn needs_position(&self) -> bool {
        self.positional
    }

    /// The signed diffuse terms (front, back) = max over lights of L.n and L.(-n). With
    /// several lights the band follows the light that reaches the vertex best; with one it is
    /// the seed's L.n. `eye_pos` is only read for positional lights.
    #[inline]
    pub fn terms(&self, n: Option<Vec3>, eye_pos: Vec3) -> (f32, f32) {
        let Some(n) = n else {
            return (NO_LIGHT, NO_LIGHT);
        };
        let mut front = f32::NEG_INFINITY;
        let mut back = f32::NEG_INFINITY;
        for l in &self.lights {
            let dir = match *l {
                PreparedLight::Directional { d, .. } => d,
                PreparedLight::Positional { p, spot, .. } => {
                    let d = robust_normalize(p - eye_pos);
                    match (d, spot) {
                        (Some(d), Some((axis, cos_cut, _))) if (-d).dot(axis) < cos_cut => None,
                        (d, _) => d,
                    }
                }
            };
            if let Some(d) = dir {
                let t = d.dot(n);
                front = front.max(t);
                back = back.max(-t);
            }
        }
        (sanitize(front), sanitize(back))
    }

    /// Number of enabled lights.
    pub fn count(&self) -> usize {
        self.lights.len()
    }

    /// Whether some light's factor f varies over a surface (an attenuation other than a
    /// constant one, or a spot cone): then a piece of one band has no single colour.
    pub fn factors_vary(&self) -> bool {
        self.varies
    }

    /// Whether every light's factor is 1 everywhere (no attenuation, no cone): then the
    /// seed's colours need no factor.
    pub fn factors_one(&self) -> bool {
        self.ones
    }

    /// Each enabled light's (t, f) at a vertex, in the order of the enabled lights, into
    /// `out` (which must hold [`Lights::count`] terms; extra entries are left alone). With no
    /// normal t is [`NO_LIGHT`] but f is still the light's factor (it scales the ambient).
    /// `eye_pos` is only read for positional lights.
    #[inline]
    pub fn per_light(&self, n: Option<Vec3>, eye_pos: Vec3, out: &mut [LightTerm]) {
        for (l, o) in self.lights.iter().zip(out.iter_mut()) {
            let (dir, f) = match *l {
                PreparedLight::Directional { d, f } => (d, f),
                PreparedLight::Positional { p, spot, atten } => {
                    let v = p - eye_pos;
                    let d = robust_normalize(v);
                    let mut f = match atten {
                        None => 1.0,
                        Some([k0, k1, k2]) => {
                            let dist = v.length();
                            attenuation(k0 + k1 * dist + k2 * dist * dist)
                        }
                    };
                    if let Some((axis, cos_cut, exponent)) = spot {
                        f *= match d {
                            Some(d) => spot_factor((-d).dot(axis), cos_cut, exponent),
                            None => 0.0,
                        };
                    }
                    (d, f)
                }
            };
            let t = match (dir, n) {
                (Some(d), Some(n)) => sanitize(d.dot(n)),
                _ => NO_LIGHT,
            };
            *o = LightTerm { t, f: if f.is_finite() { f.clamp(0.0, MAX_FACTOR) } else { 0.0 } };
        }
    }
}

impl Lights {
    /// GL's specular term of every enabled light at a vertex (spec 2.14.1), into `out` (one
    /// per light, in [`Lights`]' order): (max(n.h, 0))^shininess, h the unit bisector of the
    /// unit light direction and the eye direction ((0, 0, 1), or from the vertex towards the
    /// eye at the origin under GL_LIGHT_MODEL_LOCAL_VIEWER), where n.L > 0; -1, below every
    /// threshold, elsewhere (GL adds no specular there) and where there is no direction. A
    /// shininess of 0 gives 1 (GL's 0^0). The term is not scaled by the light's factor f.
    /// The same arithmetic as the toon program's `spec{i}` (`shim/src/shader.rs`). Off the hot
    /// path: only draws with specular highlights call it.
    pub fn specular(&self, n: Option<Vec3>, eye_pos: Vec3, local_viewer: bool, shininess: f32, out: &mut [f32]) {
        let eye = if local_viewer { robust_normalize(-eye_pos) } else { Some(Vec3::Z) };
        for (l, o) in self.lights.iter().zip(out.iter_mut()) {
            let dir = match *l {
                PreparedLight::Directional { d, .. } => d,
                PreparedLight::Positional { p, .. } => robust_normalize(p - eye_pos),
            };
            *o = match (dir, n, eye) {
                (Some(d), Some(n), Some(v)) if d.dot(n) > 0.0 => match robust_normalize(d + v) {
                    Some(h) => {
                        let nh = n.dot(h).max(0.0);
                        let s = if shininess > 0.0 { nh.powf(shininess) } else { 1.0 };
                        if s.is_finite() {
                            s
                        } else {
                            -1.0
                        }
                    }
                    None => -1.0,
                },
                _ => -1.0,
            };
        }
    }
}

/// Each enabled light's specular product (light specular times material specular, rgb), in
/// [`Lights`]' order, for a material: the colour a highlight adds.
pub fn specular_products(lighting: &Lighting, m: &Material) -> Vec<Vec3> {
    lighting.lights.iter().filter(|l| l.enabled).map(|l| finite3(l.specular) * finite3(m.specular)).collect()
}

/// Whether the lights need more than the seed's one ramp coordinate per vertex and its two
/// colours: several enabled lights (each its own band), or a light with a factor (an
/// attenuation, a spot cone; a directional light's cone too). Without preparing the lights:
/// true where [`Lights::count`] is 2 or more or a light has a cone or attenuation factors
/// other than GL's defaults (then [`Lights::factors_one`] may be false).
pub fn needs_per_light(lighting: &Lighting) -> bool {
    let mut enabled = lighting.lights.iter().filter(|l| l.enabled);
    let Some(first) = enabled.next() else { return false };
    if enabled.next().is_some() {
        return true;
    }
    let p = first.position;
    let directional = p.w == 0.0 || !p.w.is_finite();
    first.spot_cutoff != 180.0 || (!directional && first.attenuation != [1.0, 0.0, 0.0])
}

/// Whether GL's specular term can show in a draw made now: some enabled light and the
/// material (front, or back under two-sided lighting; or glColorMaterial(GL_SPECULAR)) have a
/// specular colour. Where it cannot, specular highlights cost nothing: the draw keeps its path.
pub fn has_specular(lighting: &Lighting) -> bool {
    let rgb = |c: glam::Vec4| c.truncate() != Vec3::ZERO;
    let lights = lighting.lights.iter().any(|l| l.enabled && rgb(l.specular));
    let faces = if lighting.model.two_side { 2 } else { 1 };
    let material = lighting.materials[..faces].iter().any(|m| rgb(m.specular))
        || (lighting.color_material && lighting.color_material_mode == crate::gl::SPECULAR);
    lights && material
}

/// GL's attenuation 1 / (k0 + k1 d + k2 d^2) for the denominator given, finite.
#[inline]
fn attenuation(den: f32) -> f32 {
    if den > 0.0 {
        (1.0 / den).min(MAX_FACTOR)
    } else if den == 0.0 {
        MAX_FACTOR
    } else {
        0.0 // GL rejects negative factors; only NaN or an overflow gets here
    }
}

/// GL's spot factor for c = -L.axis: 0 outside the cone, c^exponent inside (spec 2.14.1).
#[inline]
fn spot_factor(c: f32, cos_cut: f32, exponent: f32) -> f32 {
    if !(c >= cos_cut) {
        0.0
    } else if exponent == 0.0 {
        1.0
    } else {
        c.max(0.0).powf(exponent)
    }
}

#[inline]
fn sanitize(t: f32) -> f32 {
    if t.is_nan() || t == f32::NEG_INFINITY {
        NO_LIGHT
    } else {
        t.clamp(-2.0, 2.0)
    }
}

/// The light sums a material's colours need: global plus every enabled light's ambient, and
/// every enabled light's diffuse.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSums {
    /// a_g plus the ambient of every enabled light.
    pub ambient: Vec3,
    /// The diffuse of every enabled light.
    pub diffuse: Vec3,
}

impl LightSums {
    /// Sums over the enabled lights.
    pub fn new(lighting: &Lighting) -> LightSums {
        let mut ambient = finite3(lighting.model.ambient);
        let mut diffuse = Vec3::ZERO;
        for l in lighting.lights.iter().filter(|l| l.enabled) {
            ambient += finite3(l.ambient);
            diffuse += finite3(l.diffuse);
        }
        LightSums { ambient, diffuse }
    }

    /// C_s before its clamp: e + (a_g + sum a_l) a_m.
    #[inline]
    pub fn base(&self, m: &Material) -> Vec3 {
        finite3(m.emission) + self.ambient * finite3(m.ambient)
    }

    /// The seed's two colours for a material, with its emission, clamped as GL clamps:
    /// C_s = e + (a_g + sum a_l) a_m (Equation 5), C_i = C_s + sum d_l d_m (Equation 4).
    /// Returns (shadow, lit, alpha); alpha is the material's diffuse alpha, as in GL.
    #[inline]
    pub fn colors(&self, m: &Material) -> (Vec3, Vec3, f32) {
        let base = self.base(m);
        let lit = base + self.diffuse * finite3(m.diffuse);
        let a = m.diffuse.w;
        let a = if a.is_finite() { a.clamp(0.0, 1.0) } else { 1.0 };
        (clamp01(base), clamp01(lit), a)
    }
}

/// What a toon program whose lights are fixed for the draw (immediate mode, arrays: no glLight
/// inside) takes from uniforms celgl sets from its model, instead of computing it from GL's
/// built-in state at every vertex or fragment: on llvmpipe a computation of uniforms alone
/// costs as much per vertex as one of attributes (the benchmark's material scene: 0.8 M
/// instructions a frame for the light's normalisation and the light sums).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelUniforms {
    /// Each light's unit direction with w 1 (the robust normalisation of its eye-space
    /// position, as [`Lights::new`] takes a directional light's), or all zero where it has
    /// none ([`ModelUniforms::no_direction`]: the program leaves those lights out) or is
    /// disabled.
    pub lights: [[f32; 4]; crate::gl::MAX_LIGHTS],
    /// [front, back]: the seed's C_s with the diffuse alpha ([`LightSums::colors`]).
    pub shadow: [[f32; 4]; 2],
    /// [front, back]: C_i with the diffuse alpha.
    pub lit: [[f32; 4]; 2],
    /// [front, back]: e_m + (a_g + sum a_l) a_m, unclamped (C_s before its clamp), for colours
    /// formed per vertex whose diffuse alone comes from elsewhere.
    pub base: [[f32; 3]; 2],
    /// The light sums ([`LightSums`]), for colours formed per vertex (colour material, the
    /// material from attributes): a_g plus every enabled light's ambient.
    pub ambient: [f32; 3],
    /// Every enabled light's diffuse.
    pub diffuse: [f32; 3],
}

impl ModelUniforms {
    /// The enabled lights with no direction (bit i for light i): a program that takes its
    /// lights from the model is made without them (no test of each light at every vertex).
    pub fn no_direction(lighting: &Lighting) -> u8 {
        let none = |l: &crate::state::Light| l.enabled && robust_normalize(l.position.truncate()).is_none();
        lighting.lights.iter().enumerate().filter(|(_, l)| none(l)).fold(0, |m, (i, _)| m | 1 << i)
    }

    /// From the model's lighting. Every value is finite (so equal values compare equal).
    pub fn of(lighting: &Lighting) -> ModelUniforms {
        let lights = std::array::from_fn(|i| {
            let l = &lighting.lights[i];
            match robust_normalize(l.position.truncate()).filter(|_| l.enabled) {
                Some(d) => [d.x, d.y, d.z, 1.0],
                None => [0.0; 4],
            }
        });
        let sums = LightSums::new(lighting);
        let colours = lighting.materials.map(|m| sums.colors(&m));
        // A sum of finite terms may overflow (and inf * 0 make NaN): clamped to the largest
        // floats, whose signs keep their meaning (NaN to the lowest).
        let finite = |v: Vec3| v.clamp(Vec3::splat(-f32::MAX), Vec3::splat(f32::MAX)).to_array();
        let base = lighting.materials.map(|m| finite(sums.base(&m)));
        ModelUniforms {
            lights,
            base,
            shadow: colours.map(|(s, _, a)| [s.x, s.y, s.z, a]),
            lit: colours.map(|(_, l, a)| [l.x, l.y, l.z, a]),
            ambient: finite(sums.ambient),
            diffuse: finite(sums.diffuse),
        }
    }
}

/// The lights' colours for the per-light toon formula (each light its own band, as three.js
/// and Godot toon shading do):
/// C = e_m + a_m (a_scene + sum_i f_i a_i) + d_m sum_i w(t_i) f_i d_i, clamped to [0, 1],
/// with w the ramp's weight and f_i the light's factor ([`LightTerm`]). With one light of
/// factor 1 and the two tones it is exactly the seed's C_s and C_i ([`LightSums::colors`]):
/// the sums are formed in the same order.
#[derive(Clone, Debug, PartialEq)]
pub struct LightColors {
    /// a_scene, the light model's ambient.
    scene: Vec3,
    /// Each enabled light's (ambient, diffuse), in the order of [`Lights`].
    lights: Vec<(Vec3, Vec3)>,
}

impl LightColors {
    /// The enabled lights' colours.
    pub fn new(lighting: &Lighting) -> LightColors {
        let lights =
            lighting.lights.iter().filter(|l| l.enabled).map(|l| (finite3(l.ambient), finite3(l.diffuse))).collect();
        LightColors { scene: finite3(lighting.model.ambient), lights }
    }

    /// Number of enabled lights.
    pub fn count(&self) -> usize {
        self.lights.len()
    }

    /// Light `i`'s diffuse colour d_i.
    pub fn diffuse(&self, i: usize) -> Vec3 {
        self.lights[i].1
    }

    /// The part of the colour no band changes, unclamped: e_m + a_m (a_scene + sum f_i a_i).
    #[inline]
    pub fn base(&self, m: &Material, terms: &[LightTerm]) -> Vec3 {
        let mut amb = self.scene;
        for ((a, _), t) in self.lights.iter().zip(terms) {
            amb += *a * t.f;
        }
        finite3(m.emission) + amb * finite3(m.ambient)
    }

    /// The colour (clamped) and alpha for the weight function `w` of the ramp.
    pub fn color(&self, m: &Material, terms: &[LightTerm], w: impl Fn(f32) -> f32) -> (Vec3, f32) {
        let mut dif = Vec3::ZERO;
        for ((_, d), t) in self.lights.iter().zip(terms) {
            dif += *d * (w(t.t) * t.f);
        }
        (clamp01(self.base(m, terms) + dif * finite3(m.diffuse)), alpha(m))
    }

    /// With one light of factor `f`: the two tones (C_s, C_i, alpha) of [`LightSums::colors`]
    /// with the light's ambient and diffuse scaled by f.
    #[inline]
    pub fn tones(&self, m: &Material, f: f32) -> (Vec3, Vec3, f32) {
        let (a, d) = self.lights.first().copied().unwrap_or((Vec3::ZERO, Vec3::ZERO));
        let (a, d) = if f == 1.0 { (a, d) } else { (a * f, d * f) };
        let base = finite3(m.emission) + (self.scene + a) * finite3(m.ambient);
        let lit = base + d * finite3(m.diffuse);
        (clamp01(base), clamp01(lit), alpha(m))
    }
}

/// A material's alpha as GL takes it: the diffuse alpha, clamped.
#[inline]
fn alpha(m: &Material) -> f32 {
    let a = m.diffuse.w;
    if a.is_finite() {
        a.clamp(0.0, 1.0)
    } else {
        1.0
    }
}

#[inline]
fn finite3(v: Vec4) -> Vec3 {
    let v = v.truncate();
    Vec3::select(v.cmpeq(v) & v.abs().cmplt(Vec3::splat(f32::INFINITY)), v, Vec3::ZERO)
}

#[inline]
fn clamp01(v: Vec3) -> Vec3 {
    v.clamp(Vec3::ZERO, Vec3::ONE)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gl;
    use crate::state::GlState;

    #[test]
    fn model_uniforms_are_the_lights_directions_and_the_seeds_colours() {
        let mut st = GlState::default();
        let l = &mut st.lighting;
        l.lights[0].enabled = true;
        l.lights[0].position = Vec4::new(0.0, 3.0, 4.0, 0.0);
        l.lights[1].enabled = true;
        l.lights[1].position = Vec4::ZERO; // no direction
        l.lights[2].position = Vec4::new(1.0, 0.0, 0.0, 0.0); // disabled
        l.lights[3].enabled = true;
        l.lights[3].position = Vec4::new(f32::INFINITY, 0.0, 0.0, 0.0);
        l.lights[0].ambient = Vec4::new(0.1, 0.2, 0.3, 1.0);
        l.lights[1].diffuse = Vec4::new(0.5, 0.25, f32::NAN, 1.0);
        l.model.ambient = Vec4::new(0.2, 0.2, 0.2, 1.0);
        l.materials[0].diffuse = Vec4::new(0.8, 0.4, 0.2, 0.5);
        l.materials[1].ambient = Vec4::new(1.0, 0.0, 0.5, 1.0);
        let u = ModelUniforms::of(&st.lighting);
        assert_eq!(u.lights[0], [0.0, 0.6, 0.8, 1.0]);
        assert_eq!(u.lights[1], [0.0; 4]);
        assert_eq!(u.lights[2], [0.0; 4]);
        assert_eq!(u.lights[3], [1.0, 0.0, 0.0, 1.0]);
        assert!(u.lights[4..].iter().all(|d| *d == [0.0; 4]));
        assert_eq!(ModelUniforms::no_direction(&st.lighting), 0b10, "light 1 (light 2 is disabled)");
        // a_g + the enabled lights' ambient (light 1's is GL's default 0); d: 1 + 0.5 + 1 (light
        // 3's default diffuse is 0: only light 0's default is 1), its NaN part left out.
        let sums = LightSums::new(&st.lighting);
        assert_eq!(u.ambient, sums.ambient.to_array());
        assert_eq!(u.diffuse, sums.diffuse.to_array());
        assert_eq!(u.diffuse, [1.5, 1.25, 1.0]);
        for face in 0..2 {
            let (s, i, a) = sums.colors(&st.lighting.materials[face]);
            assert_eq!(u.shadow[face], [s.x, s.y, s.z, a]);
            assert_eq!(u.lit[face], [i.x, i.y, i.z, a]);
        }
        assert_eq!(u.shadow[0][3], 0.5);
        for face in 0..2 {
            assert_eq!(u.base[face], sums.base(&st.lighting.materials[face]).to_array());
        }
        // The back face's ambient (1, 0, 0.5) times a_g + light 0's ambient (0.3, 0.4, 0.5),
        // plus the default emission (0): 0.3, 0, 0.25.
        assert_eq!(u.base[1], [0.3, 0.0, 0.25]);
        // Huge light colours overflow their sum: kept finite, so equal models compare equal.
        st.lighting.lights[0].diffuse = Vec4::splat(f32::MAX);
        st.lighting.lights[3].diffuse = Vec4::splat(f32::MAX);
        let u = ModelUniforms::of(&st.lighting);
        assert!(u.diffuse.iter().all(|x| *x == f32::MAX));
        assert_eq!(u, ModelUniforms::of(&st.lighting));
    }

    #[test]
    fn plain_directions_are_finite_and_of_moderate_length() {
        for v in [[0.0, 0.0, 1.0], [0.3, -0.4, 0.5], [1e-6, 0.0, 0.0], [0.0, -1e6, 3.0]] {
            assert!(plain_direction(v), "{v:?}");
        }
        let nan = f32::NAN;
        let inf = f32::INFINITY;
        for v in [[0.0; 3], [nan, 1.0, 0.0], [1.0, nan, 0.0], [0.0, 0.0, inf], [1e-7, 0.0, 0.0], [2e6, 0.0, 0.0]] {
            assert!(!plain_direction(v), "{v:?}");
        }
    }

    #[test]
    fn plain_and_rigid_matrices() {
        let r = Mat4::from_rotation_translation(
            glam::Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.2, 2.0),
            Vec3::new(5.0, -3.0, 1e6),
        );
        assert!(plain_modelview(&r) && rigid(&r));
        let s = |k: f32| Mat4::from_scale(Vec3::splat(k));
        assert!(plain_modelview(&s(0.01)) && plain_modelview(&s(1000.0)) && !rigid(&s(1.01)));
        assert!(!plain_modelview(&s(1e-4)) && !plain_modelview(&s(1e4)));
        assert!(!plain_modelview(&Mat4::from_scale(Vec3::new(1.0, 1.0, 0.0))), "singular");
        assert!(!plain_modelview(&Mat4::from_scale(Vec3::new(1.0, 1.0, 1e-4))), "ill-conditioned");
        let nan = Mat4::from_cols_array(&[f32::NAN; 16]);
        assert!(!plain_modelview(&nan) && !rigid(&nan));
        assert!(rigid(&Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0))), "a reflection");
    }

    /// The derivation at `plain_modelview`, checked: random plain matrices (fixed seed;
    /// scales over the whole plain range, rotations, shears) times random plain normals give
    /// eye-space normals well inside the range where the robust program's arithmetic is the
    /// plain one.
    #[test]
    fn plain_input_gives_eye_normals_inside_the_sane_range() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 40) as f32 / (1u64 << 24) as f32 // [0, 1)
        };
        let mut tried = 0;
        for i in 0..200_000 {
            let scale = 10f32.powf(next() * 8.0 - 4.0);
            let m = Mat4::from_cols_array(&std::array::from_fn(|_| (next() * 2.0 - 1.0) * scale));
            if !plain_modelview(&m) {
                continue;
            }
            tried += 1;
            let len = 10f32.powf(next() * 12.0 - 6.0);
            let n = Vec3::new(next() * 2.0 - 1.0, next() * 2.0 - 1.0, next() * 2.0 - 1.0) * len;
            if !plain_direction(n.to_array()) {
                continue;
            }
            let a = DMat3::from_mat4(m.as_dmat4());
            let e = a.inverse().transpose() * n.as_dvec3();
            let big = e.abs().max_element();
            assert!(
                big > SANE_MIN as f64 * 10.0 && big < SANE_MAX as f64 / 10.0,
                "case {i}: m {m} n {n}: eye normal {e}"
            );
        }
        assert!(tried > 10_000, "only {tried} plain matrices drawn");
    }

    fn lit_state() -> GlState {
        let mut s = GlState::default();
        s.set_enabled(gl::LIGHTING, true);
        s.set_enabled(gl::LIGHT0, true);
        s
    }

    #[test]
    fn seed_equations_for_one_light() {
        let mut s = lit_state();
        s.light(gl::LIGHT0, gl::AMBIENT, &[0.1, 0.2, 0.3, 1.0]);
        s.light(gl::LIGHT0, gl::DIFFUSE, &[0.5, 0.5, 0.5, 1.0]);
        s.light_model(gl::LIGHT_MODEL_AMBIENT, &[0.2, 0.2, 0.2, 1.0]);
        s.material(gl::FRONT, gl::AMBIENT, &[1.0, 0.5, 0.25, 1.0]);
        s.material(gl::FRONT, gl::DIFFUSE, &[0.8, 0.4, 0.2, 0.5]);
        let (cs, ci, a) = LightSums::new(&s.lighting).colors(&s.lighting.materials[0]);
        // C_s = a_g a_m + a_l a_m ; C_i = C_s + d_l d_m
        let exp_cs = Vec3::new(0.3 * 1.0, 0.4 * 0.5, 0.5 * 0.25);
        assert!((cs - exp_cs).length() < 1e-6);
        assert!((ci - (exp_cs + Vec3::new(0.4, 0.2, 0.1))).length() < 1e-6);
        assert_eq!(a, 0.5);
    }

    #[test]
    fn colours_include_emission_and_clamp() {
        let mut s = lit_state();
        s.material(gl::FRONT, gl::EMISSION, &[0.9, 0.0, 0.0, 1.0]);
        s.material(gl::FRONT, gl::DIFFUSE, &[1.0, 1.0, 1.0, 1.0]);
        let (cs, ci, _) = LightSums::new(&s.lighting).colors(&s.lighting.materials[0]);
        assert!((cs - Vec3::new(0.94, 0.04, 0.04)).length() < 1e-6);
        assert_eq!(ci, Vec3::new(1.0, 1.0, 1.0));
    }

    #[test]
    fn directional_light_term_is_l_dot_n() {
        let mut s = lit_state();
        s.light(gl::LIGHT0, gl::POSITION, &[1.0, 1.0, 1.0, 0.0]);
        let lights = Lights::new(&s.lighting);
        let nx = NormalTransform::new(Mat4::IDENTITY, false, false);
        let n = Vec3::new(0.0, 0.0, 1.0);
        let (f, b) = lights.terms(nx.eye_normal(n), Vec3::ZERO);
        assert!((f - 1.0 / 3f32.sqrt()).abs() < 1e-6);
        assert!((b + 1.0 / 3f32.sqrt()).abs() < 1e-6);
    }

    #[test]
    fn positional_light_per_vertex_and_at_the_vertex() {
        let mut s = lit_state();
        s.light(gl::LIGHT0, gl::POSITION, &[0.0, 0.0, 2.0, 1.0]);
        let lights = Lights::new(&s.lighting);
        assert!(lights.needs_position());
        let n = Some(Vec3::Z);
        assert!((lights.terms(n, Vec3::ZERO).0 - 1.0).abs() < 1e-6);
        let (f, _) = lights.terms(n, Vec3::new(2.0, 0.0, 2.0));
        assert!(f.abs() < 1e-6, "light beside the vertex: grazing");
        assert_eq!(lights.terms(n, Vec3::new(0.0, 0.0, 2.0)), (NO_LIGHT, NO_LIGHT));
    }

    #[test]
    fn spot_cone_excludes_vertices_outside() {
        let mut s = lit_state();
        s.light(gl::LIGHT0, gl::POSITION, &[0.0, 0.0, 5.0, 1.0]);
        s.light(gl::LIGHT0, gl::SPOT_DIRECTION, &[0.0, 0.0, -1.0]);
        s.light(gl::LIGHT0, gl::SPOT_CUTOFF, &[10.0]);
        let lights = Lights::new(&s.lighting);
        assert!(lights.terms(Some(Vec3::Z), Vec3::ZERO).0 > 0.99);
        assert_eq!(lights.terms(Some(Vec3::Z), Vec3::new(4.0, 0.0, 0.0)).0, NO_LIGHT);
    }

    #[test]
    fn normal_matrix_is_inverse_transpose() {
        let mv = Mat4::from_scale(Vec3::new(2.0, 1.0, 1.0));
        let nx = NormalTransform::new(mv, false, false);
        // The plane x + y = 0 has normal (1,1,0); scaled by 2 in x its normal is (0.5, 1, 0).
        let e = nx.eye_normal(Vec3::new(1.0, 1.0, 0.0)).unwrap();
        assert!((e - Vec3::new(0.5, 1.0, 0.0)).length() < 1e-6);
        let nx = NormalTransform::new(mv, true, false);
        let e = nx.eye_normal(Vec3::new(1.0, 1.0, 0.0)).unwrap();
        assert!((e - Vec3::new(0.5, 1.0, 0.0).normalize()).length() < 1e-6);
    }

    #[test]
    fn rescale_normal_undoes_uniform_scale() {
        let mv = Mat4::from_scale(Vec3::splat(4.0)) * Mat4::from_rotation_z(0.3);
        let nx = NormalTransform::new(mv, false, true);
        let e = nx.eye_normal(Vec3::X).unwrap();
        assert!((e.length() - 1.0).abs() < 1e-5);
        let raw = NormalTransform::new(mv, false, false).eye_normal(Vec3::X).unwrap();
        assert!((raw.length() - 0.25).abs() < 1e-6, "without rescale GL lights with |n| = 1/4");
    }

    #[test]
    fn mirrored_transform_flips_normal_like_gl() {
        let mv = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
        let e = NormalTransform::new(mv, true, false).eye_normal(Vec3::X).unwrap();
        assert!((e - Vec3::NEG_X).length() < 1e-6);
    }

    #[test]
    fn degenerate_normals_get_the_unit_normals_band() {
        let nx = NormalTransform::new(Mat4::IDENTITY, true, false);
        let d = Vec3::new(0.3, -0.4, 0.866).normalize();
        for scale in [1e-30f32, 1e30, 1e-38, 1e-44, 3e38] {
            // Subnormal inputs keep few bits: compare with the direction of what was passed.
            let v = d * scale;
            let v64 = v.as_dvec3();
            let want = (v64 / v64.length()).as_vec3();
            let e = nx.eye_normal(v).unwrap();
            assert!((e - want).length() < 1e-5, "scale {scale}: {e} vs {want}");
            assert!((e - d).length() < 0.1, "scale {scale}: same band as the unit normal");
        }
        assert_eq!(nx.eye_normal(Vec3::ZERO), None);
        assert_eq!(nx.eye_normal(Vec3::new(f32::NAN, 0.0, 1.0)), None);
        let e = nx.eye_normal(Vec3::new(f32::INFINITY, 0.0, 1.0)).unwrap();
        assert_eq!(e, Vec3::X);
        // Without GL_NORMALIZE the degenerate lengths still give the direction.
        let raw = NormalTransform::new(Mat4::IDENTITY, false, false);
        assert!((raw.eye_normal(d * 1e-30).unwrap() - d).length() < 1e-5);
    }

    /// Without GL_NORMALIZE a normal is used as given only where its object-space length is
    /// ordinary too: 1e-13 under a modelview scaled by 1e-3 (eye length 1e-10, in range) and
    /// an infinite one under a scale of 2 (its unit direction would be 0.5 long) give their
    /// direction, as the toon program's vertex shader does; an ordinary one stays as given.
    #[test]
    fn object_normals_of_degenerate_length_give_their_direction() {
        let d = Vec3::new(0.3, -0.4, 0.866).normalize();
        let small = NormalTransform::new(Mat4::from_scale(Vec3::splat(1e-3)), false, false);
        assert!((small.eye_normal(d * 1e-13).unwrap() - d).length() < 1e-5);
        assert!((small.eye_normal(d * 1e-3).unwrap() - d).length() < 1e-5, "1e-3 * 1e3: as given");
        let half = NormalTransform::new(Mat4::from_scale(Vec3::splat(2.0)), false, false);
        assert_eq!(half.eye_normal(Vec3::new(0.0, f32::INFINITY, 0.0)), Some(Vec3::Y));
        assert!((half.eye_normal(d).unwrap() - d * 0.5).length() < 1e-6, "as given");
        assert!((half.eye_normal(d * 2e12).unwrap() - d).length() < 1e-5);
    }

    #[test]
    fn singular_modelview_still_gives_a_direction() {
        let mv = Mat4::from_scale(Vec3::new(1.0, 1.0, 0.0)); // flattened onto z = 0
        let nx = NormalTransform::new(mv, false, false);
        let e = nx.eye_normal(Vec3::new(0.0, 0.0, 1.0)).unwrap();
        assert!((e - Vec3::Z).length() < 1e-6);
        let zero = NormalTransform::new(Mat4::ZERO, true, false);
        assert_eq!(zero.eye_normal(Vec3::Z), None);
        let nan = NormalTransform::new(Mat4::from_cols_array(&[f32::NAN; 16]), true, false);
        assert!(nan.eye_normal(Vec3::Z).is_some_and(|e| e.is_finite()));
    }

    #[test]
    fn several_lights_take_the_best() {
        let mut s = lit_state();
        s.set_enabled(gl::LIGHT0 + 1, true);
        s.light(gl::LIGHT0, gl::POSITION, &[1.0, 0.0, 0.0, 0.0]);
        s.light(gl::LIGHT0 + 1, gl::POSITION, &[-1.0, 0.0, 0.0, 0.0]);
        let lights = Lights::new(&s.lighting);
        assert_eq!(lights.terms(Some(Vec3::X), Vec3::ZERO).0, 1.0);
        assert_eq!(lights.terms(Some(Vec3::NEG_X), Vec3::ZERO).0, 1.0);
        assert!(lights.terms(Some(Vec3::Z), Vec3::ZERO).0.abs() < 1e-6);
    }

    fn terms_of(l: &Lights, n: Option<Vec3>, eye: Vec3) -> Vec<LightTerm> {
        let mut out = vec![LightTerm::default(); l.count()];
        l.per_light(n, eye, &mut out);
        out
    }

    fn two_tone(t: f32) -> f32 {
        if t >= 0.5 {
            1.0
        } else {
            0.0
        }
    }

    #[test]
    fn one_directional_light_gives_exactly_the_seed_colours() {
        let mut s = lit_state();
        s.light(gl::LIGHT0, gl::AMBIENT, &[0.1, 0.2, 0.3, 1.0]);
        s.light(gl::LIGHT0, gl::DIFFUSE, &[0.5, 0.7, 0.9, 1.0]);
        s.light(gl::LIGHT0, gl::POSITION, &[1.0, 1.0, 1.0, 0.0]);
        s.light_model(gl::LIGHT_MODEL_AMBIENT, &[0.2, 0.2, 0.2, 1.0]);
        s.material(gl::FRONT, gl::AMBIENT, &[1.0, 0.5, 0.25, 1.0]);
        s.material(gl::FRONT, gl::DIFFUSE, &[0.8, 0.4, 0.2, 0.5]);
        s.material(gl::FRONT, gl::EMISSION, &[0.01, 0.02, 0.03, 1.0]);
        let m = &s.lighting.materials[0];
        let (cs, ci, a) = LightSums::new(&s.lighting).colors(m);
        let lc = LightColors::new(&s.lighting);
        assert_eq!(lc.tones(m, 1.0), (cs, ci, a), "bit for bit");
        let lights = Lights::new(&s.lighting);
        assert!(!lights.factors_vary());
        for n in [Vec3::new(1.0, 1.0, 1.0).normalize(), Vec3::Z, Vec3::NEG_X] {
            let t = terms_of(&lights, Some(n), Vec3::ZERO);
            assert_eq!(t[0].f, 1.0);
            assert_eq!(t[0].t, lights.terms(Some(n), Vec3::ZERO).0, "the same t as the seed's");
            let want = if t[0].t >= 0.5 { ci } else { cs };
            assert_eq!(lc.color(m, &t, two_tone), (want, a));
        }
    }

    /// Red light from +x, blue from +y: each light's diffuse counts only where its own t
    /// passes the threshold, so four tones; every light's ambient counts everywhere.
    #[test]
    fn two_lights_give_four_tones_each_from_its_own_band() {
        let mut s = lit_state();
        s.set_enabled(gl::LIGHT0 + 1, true);
        s.light(gl::LIGHT0, gl::POSITION, &[1.0, 0.0, 0.0, 0.0]);
        s.light(gl::LIGHT0, gl::DIFFUSE, &[0.8, 0.0, 0.0, 1.0]);
        s.light(gl::LIGHT0, gl::AMBIENT, &[0.1, 0.0, 0.0, 1.0]);
        s.light(gl::LIGHT0 + 1, gl::POSITION, &[0.0, 1.0, 0.0, 0.0]);
        s.light(gl::LIGHT0 + 1, gl::DIFFUSE, &[0.0, 0.0, 0.6, 1.0]);
        s.light(gl::LIGHT0 + 1, gl::AMBIENT, &[0.0, 0.0, 0.2, 1.0]);
        s.light_model(gl::LIGHT_MODEL_AMBIENT, &[0.1, 0.1, 0.1, 1.0]);
        s.material(gl::FRONT, gl::AMBIENT, &[1.0, 1.0, 1.0, 1.0]);
        s.material(gl::FRONT, gl::DIFFUSE, &[1.0, 1.0, 1.0, 1.0]);
        let m = &s.lighting.materials[0];
        let lights = Lights::new(&s.lighting);
        let lc = LightColors::new(&s.lighting);
        let base = Vec3::new(0.2, 0.1, 0.3);
        let cases = [
            (Vec3::new(1.0, 1.0, 0.0).normalize(), Vec3::new(1.0, 0.1, 0.9)),
            (Vec3::X, Vec3::new(1.0, 0.1, 0.3)),
            (Vec3::Y, Vec3::new(0.2, 0.1, 0.9)),
            (Vec3::Z, base),
        ];
        for (n, want) in cases {
            let (c, _) = lc.color(m, &terms_of(&lights, Some(n), Vec3::ZERO), two_tone);
            assert!((c - want).length() < 1e-6, "n {n}: {c} vs {want}");
        }
        // No normal: the shadow tone, ambient still counted.
        let (c, _) = lc.color(m, &terms_of(&lights, None, Vec3::ZERO), two_tone);
        assert!((c - base).length() < 1e-6);
    }

    #[test]
    fn attenuation_scales_ambient_and_diffuse() {
        let mut s = lit_state();
        s.light(gl::LIGHT0, gl::POSITION, &[0.0, 0.0, 4.0, 1.0]);
        s.light(gl::LIGHT0, gl::AMBIENT, &[0.4, 0.4, 0.4, 1.0]);
        s.light(gl::LIGHT0, gl::CONSTANT_ATTENUATION, &[1.0]);
        s.light(gl::LIGHT0, gl::LINEAR_ATTENUATION, &[0.5]);
        s.light(gl::LIGHT0, gl::QUADRATIC_ATTENUATION, &[0.25]);
        s.light_model(gl::LIGHT_MODEL_AMBIENT, &[0.0, 0.0, 0.0, 1.0]);
        s.material(gl::FRONT, gl::AMBIENT, &[1.0, 1.0, 1.0, 1.0]);
        s.material(gl::FRONT, gl::DIFFUSE, &[1.0, 1.0, 1.0, 1.0]);
        let lights = Lights::new(&s.lighting);
        assert!(lights.factors_vary());
        // d = 2: 1 / (1 + 1 + 1) = 1/3.
        let t = terms_of(&lights, Some(Vec3::Z), Vec3::new(0.0, 0.0, 2.0));
        assert!((t[0].f - 1.0 / 3.0).abs() < 1e-6 && (t[0].t - 1.0).abs() < 1e-6);
        let lc = LightColors::new(&s.lighting);
        let (c, _) = lc.color(&s.lighting.materials[0], &t, two_tone);
        assert!((c - Vec3::splat(1.4 / 3.0)).length() < 1e-6, "{c}");
        let (cs, ci, _) = lc.tones(&s.lighting.materials[0], t[0].f);
        assert!((cs - Vec3::splat(0.4 / 3.0)).length() < 1e-6 && (ci - c).length() < 1e-6);
        // Only a constant factor: f is the same everywhere.
        s.light(gl::LIGHT0, gl::LINEAR_ATTENUATION, &[0.0]);
        s.light(gl::LIGHT0, gl::QUADRATIC_ATTENUATION, &[0.0]);
        s.light(gl::LIGHT0, gl::CONSTANT_ATTENUATION, &[2.0]);
        let lights = Lights::new(&s.lighting);
        assert!(!lights.factors_vary());
        assert_eq!(terms_of(&lights, Some(Vec3::Z), Vec3::ZERO)[0].f, 0.5);
        // All factors zero at the light: finite, saturating.
        s.light(gl::LIGHT0, gl::CONSTANT_ATTENUATION, &[0.0]);
        let t = terms_of(&Lights::new(&s.lighting), Some(Vec3::Z), Vec3::new(0.0, 0.0, 4.0));
        assert_eq!(t[0], LightTerm { t: NO_LIGHT, f: MAX_FACTOR });
    }

    #[test]
    fn spot_factor_is_zero_outside_the_cone_and_a_power_inside() {
        let mut s = lit_state();
        s.light(gl::LIGHT0, gl::POSITION, &[0.0, 0.0, 5.0, 1.0]);
        s.light(gl::LIGHT0, gl::SPOT_DIRECTION, &[0.0, 0.0, -2.0]);
        s.light(gl::LIGHT0, gl::SPOT_CUTOFF, &[30.0]);
        s.light(gl::LIGHT0, gl::SPOT_EXPONENT, &[4.0]);
        s.light(gl::LIGHT0, gl::AMBIENT, &[0.5, 0.5, 0.5, 1.0]);
        s.light_model(gl::LIGHT_MODEL_AMBIENT, &[0.0, 0.0, 0.0, 1.0]);
        s.material(gl::FRONT, gl::AMBIENT, &[1.0, 1.0, 1.0, 1.0]);
        let lights = Lights::new(&s.lighting);
        assert!(lights.factors_vary());
        assert!((terms_of(&lights, Some(Vec3::Z), Vec3::ZERO)[0].f - 1.0).abs() < 1e-6);
        // 2 off axis at distance 5 below: cos = 5 / sqrt(29) = 0.928 (inside 30 degrees,
        // cos 30 = 0.866), f = cos^4.
        let c = 5.0 / 29f32.sqrt();
        let t = terms_of(&lights, Some(Vec3::Z), Vec3::new(2.0, 0.0, 0.0));
        assert!((t[0].f - c.powi(4)).abs() < 1e-5, "{:?}", t[0]);
        // Outside the cone the light's ambient is gone too.
        let out = terms_of(&lights, Some(Vec3::Z), Vec3::new(4.0, 0.0, 0.0));
        assert_eq!(out[0].f, 0.0);
        assert!(out[0].t > 0.0, "t stays L.n: the band is the geometry's, the factor removes the light");
        let lc = LightColors::new(&s.lighting);
        let (c, _) = lc.color(&s.lighting.materials[0], &out, two_tone);
        assert_eq!(c, Vec3::ZERO);
    }

    /// GL cones a directional light as well (piglit infinite-spot-light): its spot factor
    /// comes from its direction, the same everywhere.
    #[test]
    fn a_directional_light_has_a_constant_spot_factor() {
        let mut s = lit_state();
        s.light(gl::LIGHT0, gl::POSITION, &[0.0, 0.0, 1.0, 0.0]);
        s.light(gl::LIGHT0, gl::SPOT_DIRECTION, &[0.0, -(3f32.sqrt()), -1.0]);
        s.light(gl::LIGHT0, gl::SPOT_CUTOFF, &[70.0]);
        s.light(gl::LIGHT0, gl::SPOT_EXPONENT, &[1.0]);
        let l = Lights::new(&s.lighting);
        assert!(!l.factors_vary() && !l.factors_one());
        for n in [Vec3::Z, Vec3::X] {
            let t = terms_of(&l, Some(n), Vec3::new(5.0, 1.0, 0.0));
            assert!((t[0].f - 0.5).abs() < 1e-6, "cos 60 = 0.5: {:?}", t[0]);
        }
        s.light(gl::LIGHT0, gl::SPOT_CUTOFF, &[50.0]);
        assert_eq!(terms_of(&Lights::new(&s.lighting), Some(Vec3::Z), Vec3::ZERO)[0].f, 0.0, "outside the cone");
    }

    #[test]
    fn needs_per_light_agrees_with_the_prepared_lights() {
        let mut s = lit_state();
        let check = |s: &GlState| {
            let l = Lights::new(&s.lighting);
            let prepared = l.count() >= 2 || !l.factors_one();
            assert!(needs_per_light(&s.lighting) || !prepared, "never false where the lights need it");
            needs_per_light(&s.lighting)
        };
        assert!(!check(&s));
        s.light(gl::LIGHT0, gl::POSITION, &[0.0, 0.0, 2.0, 1.0]);
        assert!(!check(&s), "a point light without attenuation: one coordinate");
        s.light(gl::LIGHT0, gl::QUADRATIC_ATTENUATION, &[0.1]);
        assert!(check(&s));
        s.light(gl::LIGHT0, gl::QUADRATIC_ATTENUATION, &[0.0]);
        s.light(gl::LIGHT0, gl::SPOT_CUTOFF, &[30.0]);
        assert!(check(&s));
        s.light(gl::LIGHT0, gl::POSITION, &[0.0, 0.0, 2.0, 0.0]);
        s.light(gl::LIGHT0, gl::SPOT_DIRECTION, &[1.0, 0.0, -1.0]);
        assert!(check(&s), "a directional light's cone counts");
        assert_eq!(terms_of(&Lights::new(&s.lighting), Some(Vec3::Z), Vec3::ZERO)[0].f, 0.0);
        s.light(gl::LIGHT0, gl::SPOT_CUTOFF, &[180.0]);
        s.light(gl::LIGHT0, gl::CONSTANT_ATTENUATION, &[2.0]);
        assert!(!check(&s), "a directional light is never attenuated");
        s.light(gl::LIGHT0, gl::POSITION, &[0.0, 0.0, 2.0, 1.0]);
        assert!(check(&s), "a constant attenuation scales the colours");
        s.light(gl::LIGHT0, gl::CONSTANT_ATTENUATION, &[1.0]);
        s.set_enabled(gl::LIGHT0 + 3, true);
        assert!(check(&s));
        s.set_enabled(gl::LIGHT0, false);
        s.set_enabled(gl::LIGHT0 + 3, false);
        assert!(!check(&s));
    }

    #[test]
    fn no_lights_means_shadow() {
        let s = GlState::default();
        let lights = Lights::new(&s.lighting);
        assert_eq!(lights.terms(Some(Vec3::Z), Vec3::ZERO), (NO_LIGHT, NO_LIGHT));
    }
}
