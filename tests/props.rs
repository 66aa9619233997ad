#![allow(clippy::neg_cmp_op_on_partial_ord)] // NaN-aware comparisons on purpose
//! Property tests of celgl's GL-free core: the toon math (celgl::toon), ramps (celgl::ramp)
//! and the state model (celgl::state), against an independent f64 reference.
//!
//! `cargo test --release --test props -- --nocapture` also prints the largest |t - t_ref|
//! seen for well-conditioned inputs. The `#[ignore]`d tests are a long run of the fuzz
//! decoder (fuzz/stream.rs, shared with the cargo-fuzz target) and reproducers of known core
//! bugs; run them with `-- --ignored`.
//!
//! Every property runs on one fixed seed, so CI sees the same cases every run; to look for
//! new failures, `CELGL_PROPTEST_SEED=random` (or `=N`, or proptest's `PROPTEST_RNG_SEED=N`).
//! A failure prints the seed (reproduce with `CELGL_PROPTEST_SEED=N`) and the minimal
//! failing case.

use celgl::gl;
use celgl::ramp::Ramp;
use celgl::settings::Style;
use celgl::state::{GlState, Light, Lighting, Material};
use celgl::toon::{LightSums, Lights, NormalTransform, NO_LIGHT};
use glam::{DMat3, DVec3, Mat3, Mat4, Vec3, Vec4};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Mutex, OnceLock};

#[allow(dead_code)]
mod stream {
    include!("../fuzz/stream.rs");
}

/// The seed of a run when none is asked for: CI runs every property on the same cases.
const DEFAULT_SEED: u64 = 0xCE16_0008;

/// The seed every property of this test process runs on (one number reproduces a whole
/// run): DEFAULT_SEED; or CELGL_PROPTEST_SEED=N (or proptest's own PROPTEST_RNG_SEED=N);
/// or CELGL_PROPTEST_SEED=random for a fresh one, to look for new failures by hand.
fn seed() -> u64 {
    static SEED: OnceLock<u64> = OnceLock::new();
    *SEED.get_or_init(|| {
        let var = std::env::var("CELGL_PROPTEST_SEED").or_else(|_| std::env::var("PROPTEST_RNG_SEED"));
        match var.as_deref() {
            Err(_) => DEFAULT_SEED,
            Ok("random") => {
                use std::hash::{BuildHasher, Hasher};
                std::collections::hash_map::RandomState::new().build_hasher().finish()
            }
            Ok(n) => n.parse().unwrap_or_else(|_| panic!("CELGL_PROPTEST_SEED={n}: expected a number or 'random'")),
        }
    })
}

/// `cases` per property, or PROPTEST_CASES when set (for long runs), on [`seed`]. The seed is
/// printed (libtest shows it with a failure, next to proptest's minimal failing input), so a
/// failure says how to reproduce it.
fn config(cases: u32) -> ProptestConfig {
    let cases = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(cases);
    let seed = seed();
    eprintln!("proptest: seed {seed}, {cases} cases; reproduce with CELGL_PROPTEST_SEED={seed} PROPTEST_CASES={cases}");
    ProptestConfig { cases, failure_persistence: None, rng_seed: RngSeed::Fixed(seed), ..ProptestConfig::default() }
}

// --- strategies ---------------------------------------------------------------------------

/// One float component: ordinary values, extremes of both signs, subnormals, zeros, and now
/// and then NaN or an infinity.
fn comp() -> impl Strategy<Value = f32> {
    prop_oneof![
        10 => -10.0f32..10.0,
        3 => (any::<bool>(), -38.0f32..38.0).prop_map(|(neg, e)| {
            let v = 10f32.powf(e);
            if neg { -v } else { v }
        }),
        1 => (any::<bool>(), 1u32..0x0080_0000).prop_map(|(neg, bits)| {
            let v = f32::from_bits(bits); // subnormal
            if neg { -v } else { v }
        }),
        1 => prop_oneof![Just(0.0f32), Just(-0.0f32), Just(f32::MAX), Just(f32::MIN)],
        1 => prop_oneof![Just(f32::NAN), Just(f32::INFINITY), Just(f32::NEG_INFINITY)],
    ]
}

/// Any finite component, extremes included.
fn finite_comp() -> impl Strategy<Value = f32> {
    comp().prop_filter("finite", |v| v.is_finite())
}

fn any_vec3() -> impl Strategy<Value = Vec3> {
    (comp(), comp(), comp()).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn any_vec4() -> impl Strategy<Value = Vec4> {
    (comp(), comp(), comp(), comp()).prop_map(|(x, y, z, w)| Vec4::new(x, y, z, w))
}

/// A unit direction.
fn direction() -> impl Strategy<Value = Vec3> {
    (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0)
        .prop_filter("nonzero", |(x, y, z)| x * x + y * y + z * z > 1e-4)
        .prop_map(|(x, y, z)| Vec3::new(x, y, z).normalize())
}

fn rotation3() -> impl Strategy<Value = Mat3> {
    (direction(), -7.0f32..7.0).prop_map(|(axis, a)| Mat3::from_axis_angle(axis, a))
}

/// A per-axis scale of either sign, 10^u.
fn axis_scale(u: f32) -> impl Strategy<Value = f32> {
    (any::<bool>(), -u..u).prop_map(|(neg, e)| {
        let v = 10f32.powf(e);
        if neg {
            -v
        } else {
            v
        }
    })
}

/// A well-conditioned modelview: R1 * diag(s) * R2 with max|s| / min|s| < 1e3 (the 2-norm
/// condition number of the upper 3x3), an overall scale in [1e-3, 1e3], mirrored or not,
/// plus a translation. Returns the matrix and its condition number.
fn well_conditioned_mv() -> impl Strategy<Value = (Mat4, f32)> {
    (
        rotation3(),
        rotation3(),
        (axis_scale(1.49), axis_scale(1.49), axis_scale(1.49)),
        -3.0f32..3.0,
        (-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0),
    )
        .prop_map(|(r1, r2, (a, b, c), k, (tx, ty, tz))| {
            let s = Vec3::new(a, b, c) * 10f32.powf(k);
            let m3 = r1 * Mat3::from_diagonal(s) * r2;
            let mut m = Mat4::from_mat3(m3);
            m.w_axis = Vec4::new(tx, ty, tz, 1.0);
            let cond = s.abs().max_element() / s.abs().min_element();
            (m, cond)
        })
}

/// Any modelview: rotations, non-uniform, mirrored and singular scales, translations, random
/// finite matrices with huge or tiny entries, and now and then NaN or infinite entries.
fn any_mv() -> impl Strategy<Value = Mat4> {
    let scale = prop_oneof![
        4 => axis_scale(3.0),
        1 => Just(0.0f32),
        1 => finite_comp(),
    ];
    prop_oneof![
        3 => well_conditioned_mv().prop_map(|(m, _)| m),
        2 => (rotation3(), (scale.clone(), scale.clone(), scale), rotation3()).prop_map(
            |(r1, (a, b, c), r2)| Mat4::from_mat3(r1 * Mat3::from_diagonal(Vec3::new(a, b, c)) * r2)
        ),
        2 => prop::array::uniform16(finite_comp()).prop_map(|a| Mat4::from_cols_array(&a)),
        1 => prop::array::uniform16(comp()).prop_map(|a| Mat4::from_cols_array(&a)),
        1 => Just(Mat4::ZERO),
    ]
}

/// A light: directional or positional (possibly a spot), with arbitrary colours.
fn any_light() -> impl Strategy<Value = Light> {
    (any_vec4(), prop_oneof![Just(180.0f32), 0.0f32..=90.0], any_vec3(), any_vec4(), any_vec4()).prop_map(
        |(position, spot_cutoff, spot_direction, ambient, diffuse)| Light {
            enabled: true,
            ambient,
            diffuse,
            specular: Vec4::ONE,
            position,
            spot_direction,
            spot_exponent: 0.0,
            spot_cutoff,
            attenuation: [1.0, 0.0, 0.0],
        },
    )
}

fn lighting_with(lights: &[Light]) -> Lighting {
    let mut l = Lighting { enabled: true, ..Lighting::default() };
    for (slot, light) in l.lights.iter_mut().zip(lights) {
        *slot = *light;
    }
    l
}

/// A light position for a vertex at `v` (eye space): directional, positional anywhere, or
/// positional at or within 1e-6 of the vertex.
fn light_position_near(v: Vec3) -> impl Strategy<Value = Vec4> {
    prop_oneof![
        3 => direction().prop_map(|d| d.extend(0.0)),
        3 => ((-20.0f32..20.0), (-20.0f32..20.0), (-20.0f32..20.0), prop_oneof![Just(1.0f32), 0.5f32..2.0])
            .prop_map(|(x, y, z, w)| Vec4::new(x * w, y * w, z * w, w)),
        1 => Just(v.extend(1.0)),
        2 => (direction(), 0.0f32..1e-6).prop_map(move |(d, r)| (v + d * r).extend(1.0)),
    ]
}

// --- the f64 reference ----------------------------------------------------------------------

fn d3(m: Mat4) -> DMat3 {
    Mat3::from_mat4(m).as_dmat3()
}

/// Frobenius condition number of the upper 3x3 (infinite when singular).
fn cond_f(m: Mat4) -> f64 {
    let a = d3(m);
    let det = a.determinant();
    if det == 0.0 || !det.is_finite() {
        return f64::INFINITY;
    }
    let fro = |m: DMat3| m.to_cols_array().iter().map(|v| v * v).sum::<f64>().sqrt();
    fro(a) * fro(a.inverse())
}

/// The eye normal GL (and celgl's documented degenerate-input rules) gives, in f64.
fn ref_eye_normal(mv: Mat4, normalize: bool, rescale: bool, n: Vec3) -> Option<DVec3> {
    let a = d3(mv);
    let n = n.as_dvec3();
    if !n.is_finite() || n == DVec3::ZERO {
        return None;
    }
    let det = a.determinant();
    let singular = !(det.abs() >= f32::MIN_POSITIVE as f64) || !det.is_finite();
    if singular {
        // celgl: only the direction, through the cofactor matrix.
        let cof = DMat3::from_cols(a.y_axis.cross(a.z_axis), a.z_axis.cross(a.x_axis), a.x_axis.cross(a.y_axis));
        let e = cof * n;
        return (e.length() > 0.0).then(|| e.normalize());
    }
    let inv_t = a.inverse().transpose();
    let mut e = inv_t * n;
    if normalize {
        return Some(e.normalize());
    }
    if rescale {
        e /= inv_t.z_axis.length();
    }
    let len = e.length();
    if (1e-12..=1e12).contains(&len) {
        Some(e)
    } else {
        Some(e / len)
    }
}

/// t = max over lights of L.n (front) and L.(-n) (back), clamped as celgl clamps. Lights must
/// not be spots.
fn ref_terms(lights: &[Light], e: Option<DVec3>, v: Vec3) -> (f64, f64) {
    let Some(e) = e else {
        return (NO_LIGHT as f64, NO_LIGHT as f64);
    };
    let (mut f, mut b) = (f64::NEG_INFINITY, f64::NEG_INFINITY);
    for l in lights {
        let p = l.position.as_dvec4();
        let d = if p.w == 0.0 { p.truncate() } else { p.truncate() / p.w - v.as_dvec3() };
        if d.length() > 0.0 {
            let t = d.normalize().dot(e);
            f = f.max(t);
            b = b.max(-t);
        }
    }
    let fix = |t: f64| {
        if t == f64::NEG_INFINITY {
            NO_LIGHT as f64
        } else {
            t.clamp(-2.0, 2.0)
        }
    };
    (fix(f), fix(b))
}

/// Condition number up to which the ill-conditioned property asks for the reference's band
/// (CELGL_MAX_COND overrides, for probing).
fn max_cond() -> f64 {
    std::env::var("CELGL_MAX_COND").ok().and_then(|v| v.parse().ok()).unwrap_or(1e4)
}

fn near_boundary(ramp: &Ramp, t: f64, eps: f64) -> bool {
    ramp.bands()[1..].iter().any(|b| (t - b.start as f64).abs() < eps)
}

fn ramp_for(three: bool, th: f32) -> Ramp {
    Ramp::new(if three { Style::ThreeTone } else { Style::TwoTone }, th)
}

/// Largest |t - t_ref| seen for well-conditioned inputs (f32 bits; positive floats order as
/// their bits), and the case that gave it.
static WORST: AtomicU32 = AtomicU32::new(0);
static WORST_CASE: Mutex<String> = Mutex::new(String::new());
/// Largest |t - t_ref| / (cond * f32::EPSILON) seen (f32 bits).
static WORST_RATIO: AtomicU32 = AtomicU32::new(0);
/// The same without GL_NORMALIZE: absolute, and as a fraction of the bound ([`raw_bound`]).
static WORST_RAW_ABS: AtomicU32 = AtomicU32::new(0);
static WORST_RAW: AtomicU32 = AtomicU32::new(0);

fn note_error(err: f32, normalize: bool, case: impl FnOnce() -> String) {
    let w = if normalize { &WORST } else { &WORST_RAW_ABS };
    if err.to_bits() > w.fetch_max(err.to_bits(), Ordering::Relaxed) && normalize {
        *WORST_CASE.lock().unwrap() = case();
    }
}

/// The epsilon of property (c). For modelviews whose upper 3x3 has 2-norm condition number
/// below 1e3, with GL_NORMALIZE, celgl's f32 t agrees with the f64 reference's to within
/// EPS_T, so the band agrees wherever the reference's t is at least EPS_T from a band
/// boundary. celgl builds the normal matrix in f64 (an f32 determinant flipped normals of
/// ill-conditioned matrices and lost tiny or huge scales); the error left is f32 rounding of
/// the normal and the dot product: worst seen 1.8e-6 in 20,000-case runs (0.75 * cond *
/// f32::EPSILON). `report_worst_error` prints the worst of each run.
const EPS_T: f64 = 2e-5;

/// f32's unit roundoff u: a rounded f32 operation's relative error is at most this.
const U: f64 = f32::EPSILON as f64 / 2.0;

/// gamma_k = k u / (1 - k u): the relative error bound of k rounded operations in a row
/// (Higham, Accuracy and Stability of Numerical Algorithms, 3.1).
fn gamma(k: f64) -> f64 {
    k * U / (1.0 - k * U)
}

/// The bound of property (c) without GL_NORMALIZE (GL_RESCALE_NORMAL or neither), derived
/// from what f32 arithmetic can deliver, not tuned. There t = L.e carries the eye normal's
/// length |e| (thousands for a modelview scaled by 1e-3, while t itself can be near 0 when e
/// is nearly perpendicular to L), so the error can only be bounded relative to |L| |e|, not
/// to |t|. celgl computes, in f32, from the same f32 inputs as the f64 reference:
///
/// 1. e = M n, M the f64 normal matrix rounded to f32 (1 rounding per entry), each component
///    3 products and 2 sums: |e_i' - e_i| <= gamma_4 (|M| |n|)_i. Write
///    S = || |M| |n| || (|M|: entrywise absolute values); S >= |e|, with equality up to the
///    cancellation in M n, so S is "the eye normal's length" as far as rounding can tell;
///    and |e'| <= (1 + gamma_4) S.
/// 2. L, the unit light vector: robust_normalize rounds the division by the largest
///    component (u), the sum of squares (gamma_3, halved by the square root, plus u for the
///    root) and the division by the length (u): at most 4.5 u per component relative to it,
///    so |L' - L| <= 4.5 u (|L| = 1). A positional light first takes p / w (exact for w = 1,
///    else at most u |p / w|) and p - v (one rounding of the result, u |p - v|); a relative
///    perturbation r of a vector moves its direction by at most 2 r. So
///    |L' - L| <= lambda u with lambda = 4.5 for a directional light and
///    4.5 + 2 (|p / w| [w != 1] + |p - v|) / |p - v| for a positional one.
/// 3. The dot product L'.e': 3 products and 2 sums, at most gamma_3 |L'| |e'|.
///
/// Together, per light (first-order terms; the products of two small errors are kept too):
///   |t' - t| <= |L| |e' - e| + |L' - L| |e'| + gamma_3 |L'| |e'|
///            <= (gamma_4 + (lambda u + gamma_3 (1 + lambda u)) (1 + gamma_4)) S.
/// The max over lights and the clamp to [-2, 2] do not increase differences. The f64
/// reference's own error (~1e-15 S) is covered by a margin of 16 f64 ulps of S. For a
/// directional light the bound is about 12 u S = 7e-7 S; `report_worst_error` prints the
/// worst error seen as a fraction of it.
fn raw_bound(mv: Mat4, rescale: bool, n: Vec3, lights: &[Light], v: Vec3) -> f64 {
    let inv_t = d3(mv).inverse().transpose();
    let m = if rescale { inv_t / inv_t.z_axis.length() } else { inv_t };
    let abs = DMat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
    let s = (abs * n.as_dvec3().abs()).length();
    let mut lambda: f64 = 0.0;
    for l in lights {
        let p = l.position.as_dvec4();
        let k = if p.w == 0.0 {
            4.5
        } else {
            let pt = p.truncate() / p.w;
            let d = (pt - v.as_dvec3()).length();
            if d == 0.0 {
                continue; // no direction: the light is skipped by both
            }
            let div = if p.w == 1.0 { 0.0 } else { pt.length() };
            4.5 + 2.0 * (div + d) / d
        };
        lambda = lambda.max(k);
    }
    let lu = lambda * U;
    (gamma(4.0) + (lu + gamma(3.0) * (1.0 + lu)) * (1.0 + gamma(4.0))) * s + 16.0 * f64::EPSILON * s
}

// --- properties -----------------------------------------------------------------------------

proptest! {
    #![proptest_config(config(1024))]

    /// (a) Terms and ramp coordinates are finite (and in range) for any normal, modelview,
    /// lights and enables.
    #[test]
    fn terms_and_coords_always_finite(
        mv in any_mv(),
        n in any_vec3(),
        lights in prop::collection::vec(any_light(), 0..4),
        eye in any_vec3(),
        normalize in any::<bool>(),
        rescale in any::<bool>(),
        th in comp(),
    ) {
        let nx = NormalTransform::new(mv, normalize, rescale);
        let e = nx.eye_normal(n);
        if let Some(e) = e {
            prop_assert!(e.is_finite(), "eye normal {e}");
        }
        let l = Lights::new(&lighting_with(&lights));
        let (f, b) = l.terms(e, eye);
        for t in [f, b] {
            prop_assert!(t.is_finite() && (-2.0..=2.0).contains(&t), "t = {t}");
            for three in [false, true] {
                let r = ramp_for(three, th);
                let s = r.coord(t);
                prop_assert!(s.is_finite() && s.abs() < 10.0, "s = {s} for t = {t}");
            }
        }
    }

    /// (a) Ramp::coord is finite and bounded for every f32, and NEAREST sampling of the
    /// texture gives the exact band away from boundaries (2-texel ramps: exact to 1e-6;
    /// fine ramps: to one texel, 2 / FINE_TEXELS in t).
    #[test]
    fn coord_finite_and_texture_matches_bands(
        t in prop_oneof![3 => -1.5f32..1.5, 1 => comp(), 1 => any::<u32>().prop_map(f32::from_bits)],
        th in prop_oneof![4 => -1.0f32..1.0, 1 => comp()],
        three in any::<bool>(),
    ) {
        let r = ramp_for(three, th);
        let s = r.coord(t);
        prop_assert!(s.is_finite() && s.abs() < 10.0, "s = {s} for t = {t}");
        // Fine (256-texel) ramps cover t in [-1, 1] only; below, texel 0 answers.
        if t.is_finite() && (!three || (-1.0..=1.0).contains(&t)) {
            let eps = if three { 2.0 / celgl::ramp::FINE_TEXELS as f64 } else { 1e-6 };
            if !near_boundary(&r, t as f64, eps) {
                prop_assert_eq!(r.weight_at_coord(s), r.weight(t), "t = {}", t);
            }
        } else if t.is_nan() && th > -0.99 {
            // (th near -1: see no_light_is_shadow_for_every_threshold.)
            prop_assert_eq!(r.weight_at_coord(s), 0.0);
        }
    }

    /// (b) With GL_NORMALIZE the band does not depend on the object normal's length: scaling
    /// by any k in [1e-30, 1e30] keeps the band, except within EPS_B of a boundary.
    #[test]
    fn normalize_makes_band_scale_invariant(
        mv in prop_oneof![
            3 => well_conditioned_mv().prop_map(|(m, _)| m),
            1 => (rotation3(), prop_oneof![Just(0.0f32), axis_scale(1.0)])
                .prop_map(|(r, z)| Mat4::from_mat3(r * Mat3::from_diagonal(Vec3::new(1.0, 2.0, z)))),
        ],
        dir in direction(),
        len in 0.1f32..10.0,
        k in -30.0f32..30.0,
        l in direction(),
        th in -1.0f32..1.0,
        three in any::<bool>(),
        rescale in any::<bool>(),
    ) {
        const EPS_B: f64 = 1e-4;
        let k = 10f32.powf(k);
        let n = dir * len;
        let nx = NormalTransform::new(mv, true, rescale);
        let mut s = GlState::default();
        s.set_enabled(gl::LIGHT0, true);
        s.light(gl::LIGHT0, gl::POSITION, &[l.x, l.y, l.z, 0.0]);
        let lights = Lights::new(&s.lighting);
        let (t1, _) = lights.terms(nx.eye_normal(n), Vec3::ZERO);
        let (t2, _) = lights.terms(nx.eye_normal(n * k), Vec3::ZERO);
        let r = ramp_for(three, th);
        if !near_boundary(&r, t1 as f64, EPS_B) {
            prop_assert_eq!(r.weight(t1), r.weight(t2), "t {} vs {} at k = {}", t1, t2, k);
        }
        prop_assert!((t1 - t2).abs() < 1e-4, "t {t1} vs {t2} at k = {k}");
    }

    /// (c) Well-conditioned modelviews: celgl's terms agree with the f64 reference to
    /// EPS_T, so the band agrees away from the boundaries. Prints the worst error.
    #[test]
    fn well_conditioned_terms_match_f64_reference(
        (mv, cond) in well_conditioned_mv(),
        dir in direction(),
        len in prop_oneof![Just(1.0f32), 0.1f32..10.0],
        v in (-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0).prop_map(|(x, y, z)| Vec3::new(x, y, z)),
        seeds in prop::collection::vec(any::<prop::sample::Index>(), 1..4),
        normalize in any::<bool>(),
        rescale in any::<bool>(),
        th in -1.0f32..1.0,
        three in any::<bool>(),
        lpos in prop::collection::vec(light_position_near(Vec3::ZERO), 3),
    ) {
        prop_assume!(cond < 1e3);
        // Lights: some placed relative to this vertex (strategies cannot see `v`, so those
        // are built here from the index seeds), the others as drawn.
        let lights: Vec<Light> = seeds.iter().zip(&lpos).map(|(ix, p)| {
            let mut p = *p;
            if p.w != 0.0 && ix.index(3) == 0 {
                // At, or within 1e-6 of, the vertex.
                let off = (p.truncate() / p.w).clamp_length_max(1.0) * 1e-6;
                p = (v + off * (ix.index(2) as f32)).extend(1.0);
            }
            Light { enabled: true, position: p, ..Light::default_light() }
        }).collect();
        let n = dir * len;
        let nx = NormalTransform::new(mv, normalize, rescale);
        let l = Lights::new(&lighting_with(&lights));
        let (f, b) = l.terms(nx.eye_normal(n), v);
        let (rf, rb) = ref_terms(&lights, ref_eye_normal(mv, normalize, rescale, n), v);
        let r = ramp_for(three, th);
        let raw_eps = raw_bound(mv, rescale, n, &lights, v);
        for (t, tr) in [(f, rf), (b, rb)] {
            let err = (t as f64 - tr).abs() as f32;
            if normalize {
                WORST_RATIO.fetch_max((err / (cond * f32::EPSILON)).to_bits(), Ordering::Relaxed);
            } else {
                // Without GL_NORMALIZE |e| (so the error) is not bounded by 1: see raw_bound.
                WORST_RAW.fetch_max((((err as f64) / raw_eps) as f32).to_bits(), Ordering::Relaxed);
            }
            note_error(err, normalize, || format!(
                "err {err:e}: t {t} ref {tr} cond {cond} normalize {normalize} rescale {rescale} \
                 n {n} v {v} mv {mv:?} lights {:?}",
                lights.iter().map(|l| l.position).collect::<Vec<_>>()));
            let eps = if normalize { EPS_T } else { raw_eps };
            prop_assert!(err as f64 <= eps, "t {t} ref {tr} (err {err:e}, bound {eps:e}), cond {cond}");
            if !near_boundary(&r, tr, eps) {
                prop_assert_eq!(r.weight(t), r.weight(tr as f32));
            }
        }
    }

    /// (c) Ill-conditioned, singular or extreme modelviews (moderate magnitudes, entries
    /// within 1e-15..1e15 where nonzero): finite terms, and the reference's band wherever its
    /// t is more than 0.1 from a boundary. With GL_NORMALIZE only: without it, GL's lighting
    /// of such normals is dominated by their (huge or tiny) lengths, which celgl replaces by
    /// directions on purpose.
    #[test]
    fn ill_conditioned_terms_finite_and_band_far_from_threshold(
        mv in prop_oneof![
            (rotation3(), (axis_scale(8.0), axis_scale(8.0), prop_oneof![Just(0.0f32), axis_scale(8.0)]), rotation3())
                .prop_map(|(r1, (a, b, c), r2)| Mat4::from_mat3(r1 * Mat3::from_diagonal(Vec3::new(a, b, c)) * r2)),
            prop::array::uniform16(prop_oneof![Just(0.0f32), axis_scale(4.0)]).prop_map(|a| Mat4::from_cols_array(&a)),
        ],
        dir in direction(),
        l in direction(),
        th in -1.0f32..1.0,
        three in any::<bool>(),
    ) {
        let n = dir;
        let nx = NormalTransform::new(mv, true, false);
        let lights = [Light { enabled: true, position: l.extend(0.0), ..Light::default_light() }];
        let (f, b) = Lights::new(&lighting_with(&lights)).terms(nx.eye_normal(n), Vec3::ZERO);
        prop_assert!(f.is_finite() && b.is_finite());
        let (rf, rb) = ref_terms(&lights, ref_eye_normal(mv, true, false, n), Vec3::ZERO);
        let r = ramp_for(three, th);
        for (t, tr) in [(f, rf), (b, rb)] {
            // Beyond cond ~1e6 f32 cannot resolve the inverse at all (1 / f32::EPSILON is
            // 8e6): only finiteness is asked there.
            if !near_boundary(&r, tr, 0.1) && cond_f(mv) < max_cond() {
                prop_assert_eq!(r.weight(t), r.weight(tr as f32),
                    "t {} ref {} cond {:e} mv {:?}", t, tr, cond_f(mv), mv);
            }
        }
    }

    /// (d) The two colours are finite and in [0, 1] for any material and light values,
    /// NaN and infinities included, and alpha is in [0, 1].
    #[test]
    fn colors_always_in_unit_range(
        lights in prop::collection::vec(any_light(), 0..9),
        global in any_vec4(),
        m in (any_vec4(), any_vec4(), any_vec4()),
    ) {
        let mut lighting = lighting_with(&lights);
        lighting.model.ambient = global;
        let mat = Material { ambient: m.0, diffuse: m.1, emission: m.2, ..Material::default() };
        let (cs, ci, a) = LightSums::new(&lighting).colors(&mat);
        for c in [cs, ci] {
            prop_assert!(c.is_finite() && c.cmpge(Vec3::ZERO).all() && c.cmple(Vec3::ONE).all(), "{c}");
        }
        prop_assert!(a.is_finite() && (0.0..=1.0).contains(&a), "{a}");
    }

    /// (d) With non-negative finite values of ordinary size (what GL programs use), the lit
    /// colour is never darker than the shadow colour.
    #[test]
    fn lit_is_never_darker_for_ordinary_values(
        lights in prop::collection::vec(any_light(), 0..9),
        vals in prop::array::uniform32(0.0f32..4.0),
    ) {
        let mut lights = lights;
        for (i, l) in lights.iter_mut().enumerate() {
            l.ambient = Vec4::from_slice(&vals[(i * 3) % 28..(i * 3) % 28 + 4]);
            l.diffuse = Vec4::from_slice(&vals[(i * 3 + 1) % 28..(i * 3 + 1) % 28 + 4]);
        }
        let lighting = lighting_with(&lights);
        let mat = Material {
            ambient: Vec4::from_slice(&vals[20..24]),
            diffuse: Vec4::from_slice(&vals[24..28]),
            emission: Vec4::from_slice(&vals[28..32]),
            ..Material::default()
        };
        let (cs, ci, _) = LightSums::new(&lighting).colors(&mat);
        prop_assert!(ci.cmpge(cs).all(), "lit {ci} darker than shadow {cs}");
    }
}

/// Ops of the state-model test.
#[derive(Clone, Debug)]
enum StackOp {
    PushMatrix,
    PopMatrix,
    PushAttrib(u32),
    PopAttrib,
    MatrixMode(u32),
    ActiveTexture(u32),
    LoadScale(f32),
}

fn stack_op() -> impl Strategy<Value = StackOp> {
    prop_oneof![
        4 => Just(StackOp::PushMatrix),
        3 => Just(StackOp::PopMatrix),
        3 => prop_oneof![
            Just(gl::ALL_ATTRIB_BITS), Just(gl::TRANSFORM_BIT), Just(gl::TEXTURE_BIT),
            Just(gl::ENABLE_BIT), Just(gl::LIGHTING_BIT), any::<u32>()
        ].prop_map(StackOp::PushAttrib),
        2 => Just(StackOp::PopAttrib),
        1 => prop_oneof![
            Just(gl::MODELVIEW), Just(gl::PROJECTION), Just(gl::TEXTURE), any::<u32>()
        ].prop_map(StackOp::MatrixMode),
        1 => prop_oneof![(0u32..40).prop_map(|i| gl::TEXTURE0 + i), any::<u32>()]
            .prop_map(StackOp::ActiveTexture),
        1 => comp().prop_map(StackOp::LoadScale),
    ]
}

proptest! {
    #![proptest_config(config(512))]

    /// (e) Random push/pop matrix/attrib sequences (with mode and unit changes) never panic,
    /// follow a simple depth model (push fails exactly at the limit, pop exactly at the
    /// bottom), and keep every depth within its limit.
    #[test]
    fn stacks_follow_the_depth_model(ops in prop::collection::vec(stack_op(), 0..300)) {
        let mut s = GlState::default();
        let mut attrib = 0usize;
        for op in ops {
            match op {
                StackOp::PushMatrix => {
                    let (d, max) = (s.current_stack().depth(), limit(&s));
                    prop_assert_eq!(s.push_matrix(), d < max);
                    prop_assert_eq!(s.current_stack().depth(), (d + 1).min(max));
                }
                StackOp::PopMatrix => {
                    let d = s.current_stack().depth();
                    prop_assert_eq!(s.pop_matrix(), d > 1);
                    prop_assert_eq!(s.current_stack().depth(), (d - 1).max(1));
                }
                StackOp::PushAttrib(m) => {
                    prop_assert_eq!(s.push_attrib(m), attrib < gl::MAX_ATTRIB_STACK_DEPTH);
                    attrib = (attrib + 1).min(gl::MAX_ATTRIB_STACK_DEPTH);
                }
                StackOp::PopAttrib => {
                    prop_assert_eq!(s.pop_attrib(), attrib > 0);
                    attrib = attrib.saturating_sub(1);
                }
                StackOp::MatrixMode(m) => s.matrix_mode(m),
                StackOp::ActiveTexture(u) => s.active_texture(u),
                StackOp::LoadScale(k) => s.load_matrix(Mat4::from_scale(Vec3::splat(k))),
            }
            prop_assert_eq!(s.attrib_depth(), attrib);
            prop_assert!(s.modelview.depth() >= 1 && s.modelview.depth() <= gl::MAX_MODELVIEW_STACK_DEPTH);
            prop_assert!(s.projection.depth() >= 1 && s.projection.depth() <= gl::MAX_PROJECTION_STACK_DEPTH);
            for t in &s.texture_matrices {
                prop_assert!(t.depth() >= 1 && t.depth() <= gl::MAX_TEXTURE_STACK_DEPTH);
            }
            prop_assert!(s.active_texture < gl::MAX_TEXTURE_UNITS);
        }
    }
}

fn limit(s: &GlState) -> usize {
    match s.transform.matrix_mode {
        gl::PROJECTION => gl::MAX_PROJECTION_STACK_DEPTH,
        gl::TEXTURE => gl::MAX_TEXTURE_STACK_DEPTH,
        _ => gl::MAX_MODELVIEW_STACK_DEPTH,
    }
}

trait DefaultLight {
    fn default_light() -> Light;
}
impl DefaultLight for Light {
    /// GL_LIGHT0's defaults (Light::default_for is private to the crate).
    fn default_light() -> Light {
        GlState::default().lighting.lights[0]
    }
}

// --- the fuzz decoder without cargo-fuzz -----------------------------------------------------

/// The decoder of the `state_stream` fuzz target over a few thousand pseudo-random inputs.
#[test]
fn state_stream_decoder_pseudo_random() {
    let mut total = stream::StreamStats::default();
    for seed in 0..3000u64 {
        let len = 16 + (seed as usize * 37) % 2000;
        let st = stream::run_stream(&stream::pseudo_random_bytes(seed, len));
        total.draws += st.draws;
        total.vertices += st.vertices;
        total.lit_vertices += st.lit_vertices;
        total.ops += st.ops;
    }
    assert!(total.draws > 1000 && total.lit_vertices > 100, "{total:?}");
}

/// The same for 200k inputs: `cargo test --release --test props -- --ignored --nocapture`.
#[test]
#[ignore]
fn state_stream_decoder_long() {
    let mut total = stream::StreamStats::default();
    for seed in 0..200_000u64 {
        let len = 16 + (seed.wrapping_mul(2654435761) as usize) % 4000;
        let st = stream::run_stream(&stream::pseudo_random_bytes(seed ^ 0xC316, len));
        total.draws += st.draws;
        total.vertices += st.vertices;
        total.lit_vertices += st.lit_vertices;
        total.ops += st.ops;
    }
    eprintln!("state_stream over 200k inputs: {total:?}");
}

/// Prints the worst |t - t_ref| of property (c) once it has run (test order is not fixed, so
/// this runs property (c) itself on a fixed seed sweep too).
#[test]
fn report_worst_error() {
    well_conditioned_terms_match_f64_reference();
    let w = f32::from_bits(WORST.load(Ordering::Relaxed));
    let ratio = f32::from_bits(WORST_RATIO.load(Ordering::Relaxed));
    let raw_abs = f32::from_bits(WORST_RAW_ABS.load(Ordering::Relaxed));
    let raw = f32::from_bits(WORST_RAW.load(Ordering::Relaxed));
    eprintln!(
        "property (c) without GL_NORMALIZE: bound raw_bound (about 12 u S); worst |t - t_ref| {raw_abs:e}, \
         worst fraction of the bound {raw:.2}"
    );
    eprintln!(
        "property (c) with GL_NORMALIZE: epsilon {EPS_T:e} for cond < 1e3; worst |t - t_ref| seen {w:e} \
         (worst |t - t_ref| / (cond * f32::EPSILON): {ratio:.2})\n  worst case: {}",
        WORST_CASE.lock().unwrap()
    );
    assert!((w as f64) <= EPS_T && raw <= 1.0, "worst {w:e} (normalize), {raw} of the bound (raw)");
}

proptest! {
    #![proptest_config(config(512))]

    /// With GL_NORMALIZE the band does not depend on a uniform scale of the modelview
    /// (R * k, k in [1e-30, 1e30]): the inverse transpose's direction is scale-free.
    #[test]
    fn normalize_makes_band_independent_of_modelview_scale(
        r in rotation3(),
        k in -30.0f32..30.0,
        n in direction(),
        l in direction(),
        th in -1.0f32..1.0,
    ) {
        let k = 10f32.powf(k);
        let lights = [Light { enabled: true, position: l.extend(0.0), ..Light::default_light() }];
        let lights = Lights::new(&lighting_with(&lights));
        let t = |m: Mat3| lights.terms(NormalTransform::new(Mat4::from_mat3(m), true, false).eye_normal(n), Vec3::ZERO).0;
        let (t1, tk) = (t(r), t(r * k));
        let ramp = ramp_for(false, th);
        if !near_boundary(&ramp, t1 as f64, 1e-4) {
            prop_assert_eq!(ramp.weight(t1), ramp.weight(tk), "t {} vs {} at k = {:e}, r {:?}", t1, tk, k, r);
        }
    }
}

/// A reproducer of the old relative bound's failure (1e-4 max(1, |t|), issue 8 item 17): a
/// modelview scaled by 1e-3 without GL_NORMALIZE makes |e| about 1,400 while t = -0.02; f32
/// delivers t to a few ulps of |e| (1.7e-4 here), far above 1e-4 but within raw_bound.
#[test]
fn long_eye_normal_nearly_perpendicular_to_the_light_meets_the_f32_bound() {
    let mv = Mat4::from_cols(
        Vec4::new(-0.0004446902, -0.00027784685, 0.0007451, 0.0),
        Vec4::new(-0.00034022302, 0.0008888463, -0.00048444828, 0.0),
        Vec4::new(0.00067603757, -0.0009807977, -0.00014471682, 0.0),
        Vec4::W,
    );
    let n = Vec3::new(0.67946464, 0.71834546, 0.14935713);
    let v = Vec3::new(5.5632777, -2.4078448, -6.055984);
    let lights = [Light { enabled: true, position: Vec4::new(0.0, 0.0, 0.0, 1.0), ..Light::default_light() }];
    let e = NormalTransform::new(mv, false, false).eye_normal(n);
    let (t, _) = Lights::new(&lighting_with(&lights)).terms(e, v);
    let (tr, _) = ref_terms(&lights, ref_eye_normal(mv, false, false, n), v);
    let err = (t as f64 - tr).abs();
    let bound = raw_bound(mv, false, n, &lights, v);
    let len = e.unwrap().length();
    assert!(len > 1000.0 && tr.abs() < 0.05 && err > 1e-4, "the case: |e| {len}, t {tr}, err {err:e}");
    assert!(err <= bound, "t {t} ref {tr}: err {err:e} over the f32 bound {bound:e} (|e| {len})");
}

/// NO_LIGHT (no usable normal, no light reaching the vertex) is documented as the shadow
/// band, for every threshold the settings accept (-1 to 1).
#[test]
fn no_light_is_shadow_for_every_threshold() {
    for th in [-1.0f32, -0.999, -0.5, 0.0, 0.5, 1.0] {
        for three in [false, true] {
            let r = ramp_for(three, th);
            assert_eq!(r.weight(NO_LIGHT), 0.0, "weight(NO_LIGHT), threshold {th}, three-tone {three}");
            assert_eq!(
                r.weight_at_coord(r.coord(NO_LIGHT)),
                0.0,
                "texel for NO_LIGHT, threshold {th}, three-tone {three}"
            );
        }
    }
}

/// GL_COLOR (ARB_imaging) has its own matrix stack: loading or pushing it must not touch
/// the modelview the normals are transformed by.
#[test]
fn color_matrix_mode_leaves_the_modelview_alone() {
    let mut s = GlState::default();
    s.matrix_mode(gl::COLOR);
    s.load_matrix(Mat4::from_scale(Vec3::new(-1.0, 0.0, 1.0)));
    s.push_matrix();
    assert_eq!(s.modelview.top(), Mat4::IDENTITY, "glLoadMatrix in GL_COLOR mode");
    assert_eq!(s.modelview.depth(), 1, "glPushMatrix in GL_COLOR mode");
}

/// Deterministic reproducers of the modelview-scale bug
/// (normalize_makes_band_independent_of_modelview_scale).
#[test]
fn tiny_or_huge_uniform_modelview_keeps_the_normal_direction() {
    let nx = NormalTransform::new(Mat4::from_scale(Vec3::splat(1e-25)), true, false);
    assert_eq!(nx.eye_normal(Vec3::Z), Some(Vec3::Z), "modelview scaled by 1e-25");
    let r = Mat3::from_rotation_z(1.0);
    let nx = NormalTransform::new(Mat4::from_mat3(r * 1e20), true, false);
    let e = nx.eye_normal(Vec3::X).unwrap();
    assert!((e - r * Vec3::X).length() < 1e-5, "modelview R * 1e20: {e} vs {}", r * Vec3::X);
}

/// For condition numbers from about 1e5 (well inside f32's 1 / EPSILON = 8e6) the f32
/// determinant can get the wrong sign, and dividing the (accurate) cofactors by it flips
/// the eye normal: front and back bands swap.
#[test]
fn ill_conditioned_modelview_keeps_the_normal_side() {
    let a = Mat3::from_cols(
        Vec3::new(0.00039685206, -0.0005137151, 0.0003625968),
        Vec3::new(0.0009684813, -0.0012536759, 0.0008848438),
        Vec3::new(0.00035702344, -0.00046218047, 0.00032620298),
    ); // cond_F 2.2e5; det 3.6e-19 < 0 in f64, +4.9e-18 in f32
    let n = Vec3::new(0.3, 0.5, 0.8).normalize();
    let want = ref_eye_normal(Mat4::from_mat3(a), true, false, n).unwrap();
    let got = NormalTransform::new(Mat4::from_mat3(a), true, false).eye_normal(n).unwrap();
    assert!(got.as_dvec3().dot(want) > 0.99, "eye normal {got} vs f64 {want}");
}
