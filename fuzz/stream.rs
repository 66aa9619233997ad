// Decoder shared by the cargo-fuzz target `state_stream` (fuzz/fuzz_targets/state_stream.rs)
// and the plain tests in tests/props.rs, both of which `include!` this file.
//
// It turns arbitrary bytes into a stream of the GL state calls the shim forwards to
// celgl::state::GlState (enables of any enum, glLight/glMaterial/glLightModel with any pname
// and any f32 bit pattern, glColorMaterial, matrix mode/load/mult/push/pop, push/pop attrib
// with any mask, glActiveTexture of any value, colours, glNewList/glEndList), applies them as
// the shim does (skipped while a list is only compiled), and at every "draw" op computes what
// the shim computes per vertex (NormalTransform, Lights, LightSums, terms, colors, ramp
// coordinates), asserting that everything is finite and in range. It also checks the state
// model's stack invariants after every op.
//
// No `use` of anything outside celgl, glam and std: the fuzz crate has only those.

use celgl::gl;
use celgl::ramp::Ramp;
use celgl::settings::Style;
use celgl::state::{frustum, ortho, rotation, GlState};
use celgl::toon::{LightSums, Lights, NormalTransform};
use glam::{Mat4, Vec3, Vec4};

/// What one stream did (lets tests check that the decoder reaches everything).
#[derive(Clone, Copy, Debug, Default)]
pub struct StreamStats {
    pub ops: usize,
    pub draws: usize,
    pub vertices: usize,
    pub lit_vertices: usize,
}

struct Bytes<'a> {
    d: &'a [u8],
    i: usize,
}

impl Bytes<'_> {
    fn done(&self) -> bool {
        self.i >= self.d.len()
    }
    fn u8(&mut self) -> u8 {
        let b = self.d.get(self.i).copied().unwrap_or(0);
        self.i += 1;
        b
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    /// Raw bit patterns, a table of special values, or small "ordinary" values.
    fn f32(&mut self) -> f32 {
        const SPECIAL: [f32; 24] = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            -0.5,
            2.0,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e-38,
            -1e-38,
            1e38,
            -1e38,
            f32::MAX,
            f32::MIN,
            f32::MIN_POSITIVE,
            1e-45, // smallest subnormal
            -1e-45,
            f32::EPSILON,
            90.0,
            180.0,
            128.0,
            1e-6,
        ];
        match self.u8() % 5 {
            0 | 1 => f32::from_bits(self.u32()),
            2 => SPECIAL[self.u8() as usize % SPECIAL.len()],
            _ => (self.u8() as i8) as f32 / 16.0,
        }
    }
    fn f32s(&mut self, n: usize) -> Vec<f32> {
        (0..n).map(|_| self.f32()).collect()
    }
    /// Mostly an enum from `table`, sometimes any u32.
    fn pick(&mut self, table: &[u32]) -> u32 {
        let b = self.u8();
        if (b as usize) < 224 {
            table[b as usize % table.len()]
        } else {
            self.u32()
        }
    }
}

const CAPS: &[u32] = &[
    gl::LIGHTING,
    gl::LIGHT0,
    gl::LIGHT0 + 1,
    gl::LIGHT0 + 2,
    gl::LIGHT0 + 7,
    gl::LIGHT0 + 8, // one past the last light
    gl::NORMALIZE,
    gl::RESCALE_NORMAL,
    gl::COLOR_MATERIAL,
    gl::TEXTURE_1D,
    gl::TEXTURE_2D,
    gl::TEXTURE_3D,
    gl::TEXTURE_CUBE_MAP,
    gl::CULL_FACE,
    gl::COLOR_SUM,
    0,
];
const LIGHTS: &[u32] = &[
    gl::LIGHT0,
    gl::LIGHT0 + 1,
    gl::LIGHT0 + 3,
    gl::LIGHT0 + 7,
    gl::LIGHT0 + 8,
    gl::LIGHT0 - 1,
    0,
];
const LIGHT_PNAMES: &[u32] = &[
    gl::AMBIENT,
    gl::DIFFUSE,
    gl::SPECULAR,
    gl::POSITION,
    gl::POSITION,
    gl::POSITION,
    gl::SPOT_DIRECTION,
    gl::SPOT_EXPONENT,
    gl::SPOT_CUTOFF,
    gl::CONSTANT_ATTENUATION,
    gl::LINEAR_ATTENUATION,
    gl::QUADRATIC_ATTENUATION,
    gl::EMISSION,
];
const FACES: &[u32] = &[gl::FRONT, gl::BACK, gl::FRONT_AND_BACK, 0];
const MATERIAL_PNAMES: &[u32] = &[
    gl::AMBIENT,
    gl::DIFFUSE,
    gl::SPECULAR,
    gl::EMISSION,
    gl::SHININESS,
    gl::AMBIENT_AND_DIFFUSE,
    gl::COLOR_INDEXES,
    gl::POSITION,
];
const MODEL_PNAMES: &[u32] = &[
    gl::LIGHT_MODEL_AMBIENT,
    gl::LIGHT_MODEL_TWO_SIDE,
    gl::LIGHT_MODEL_LOCAL_VIEWER,
    gl::LIGHT_MODEL_COLOR_CONTROL,
];
const MODES: &[u32] = &[
    gl::MODELVIEW,
    gl::PROJECTION,
    gl::TEXTURE,
    gl::COLOR,
    0x1703,
];
const MASKS: &[u32] = &[
    gl::LIGHTING_BIT,
    gl::ENABLE_BIT,
    gl::TRANSFORM_BIT,
    gl::TEXTURE_BIT,
    gl::CURRENT_BIT,
    gl::POLYGON_BIT,
    gl::FOG_BIT,
    gl::ALL_ATTRIB_BITS,
    gl::ENABLE_BIT | gl::LIGHTING_BIT,
    0,
];
const LIST_MODES: &[u32] = &[gl::COMPILE, gl::COMPILE_AND_EXECUTE];

fn check_invariants(s: &GlState) {
    assert!((1..=gl::MAX_MODELVIEW_STACK_DEPTH).contains(&s.modelview.depth()));
    assert!((1..=gl::MAX_PROJECTION_STACK_DEPTH).contains(&s.projection.depth()));
    assert_eq!(s.texture_matrices.len(), gl::MAX_TEXTURE_UNITS);
    for t in &s.texture_matrices {
        assert!((1..=gl::MAX_TEXTURE_STACK_DEPTH).contains(&t.depth()));
    }
    assert!(s.attrib_depth() <= gl::MAX_ATTRIB_STACK_DEPTH);
    assert!(s.active_texture < gl::MAX_TEXTURE_UNITS);
    assert!(s.units_touched <= gl::MAX_TEXTURE_UNITS && s.units_touched > s.active_texture);
    assert_eq!(s.units.len(), gl::MAX_TEXTURE_UNITS);
}

fn matrix_from(b: &mut Bytes) -> Mat4 {
    match b.u8() % 8 {
        0 => Mat4::from_cols_array(&std::array::from_fn(|_| b.f32())),
        1 => rotation(b.f32(), b.f32(), b.f32(), b.f32()),
        2 => Mat4::from_scale(Vec3::new(b.f32(), b.f32(), b.f32())),
        3 => Mat4::from_translation(Vec3::new(b.f32(), b.f32(), b.f32())),
        4 => {
            let v = b.f32s(6);
            frustum(
                v[0] as f64,
                v[1] as f64,
                v[2] as f64,
                v[3] as f64,
                v[4] as f64,
                v[5] as f64,
            )
        }
        5 => {
            let v = b.f32s(6);
            ortho(
                v[0] as f64,
                v[1] as f64,
                v[2] as f64,
                v[3] as f64,
                v[4] as f64,
                v[5] as f64,
            )
        }
        6 => Mat4::IDENTITY,
        _ => Mat4::from_scale(Vec3::splat(b.f32())) * rotation(b.f32(), 0.3, -0.5, 0.8),
    }
}

/// What a draw computes; asserts everything the shim relies on.
fn draw(s: &GlState, b: &mut Bytes, stats: &mut StreamStats) {
    stats.draws += 1;
    let mv = s.modelview.top();
    let nx = NormalTransform::new(mv, s.transform.normalize, s.transform.rescale_normal);
    let lights = Lights::new(&s.lighting);
    let sums = LightSums::new(&s.lighting);
    let style = if b.u8() & 1 == 0 {
        Style::TwoTone
    } else {
        Style::ThreeTone
    };
    let ramp = Ramp::new(style, b.f32());
    for face in 0..2 {
        let (cs, ci, a) = sums.colors(&s.lighting.materials[face]);
        for c in [cs, ci] {
            assert!(
                c.is_finite() && c.cmpge(Vec3::ZERO).all() && c.cmple(Vec3::ONE).all(),
                "colour {c} for {:?} {sums:?}",
                s.lighting.materials[face]
            );
        }
        assert!(a.is_finite() && (0.0..=1.0).contains(&a), "alpha {a}");
        // The texels the shim uploads for these colours.
        assert_eq!(ramp.color_texels(cs, ci).len(), ramp.texel_count());
    }
    let normal = if b.u8() & 3 == 0 {
        s.normal
    } else {
        Vec3::new(b.f32(), b.f32(), b.f32())
    };
    let e = nx.eye_normal(normal);
    if let Some(e) = e {
        assert!(e.is_finite(), "eye normal {e} from {normal} {nx:?}");
    }
    let nverts = 1 + (b.u8() % 4) as usize;
    for _ in 0..nverts {
        stats.vertices += 1;
        let v = Vec4::new(
            b.f32(),
            b.f32(),
            b.f32(),
            if b.u8() & 7 == 0 { b.f32() } else { 1.0 },
        );
        // The shim's eye position (draw.rs: mv * v, divided by a usable w).
        let eye_pos = if lights.needs_position() {
            let q = mv * v;
            let w = if q.w != 0.0 && q.w.is_finite() {
                q.w
            } else {
                1.0
            };
            q.truncate() / w
        } else {
            Vec3::ZERO
        };
        let (tf, tb) = lights.terms(e, eye_pos);
        for t in [tf, tb] {
            assert!(t.is_finite() && (-2.0..=2.0).contains(&t), "term {t}");
            let c = ramp.coord(t);
            assert!(c.is_finite() && c.abs() < 10.0, "coord {c} for t {t}");
            let w = ramp.weight_at_coord(c);
            assert!((0.0..=1.0).contains(&w));
        }
        if tf > -1.0 || tb > -1.0 {
            stats.lit_vertices += 1;
        }
    }
}

/// Decodes and runs one byte string. Panics on a violated property.
pub fn run_stream(data: &[u8]) -> StreamStats {
    let mut s = GlState::default();
    let mut b = Bytes { d: data, i: 0 };
    let mut stats = StreamStats::default();
    // Bounded so that a fuzzer's long input cannot take long.
    while !b.done() && stats.ops < 4096 {
        stats.ops += 1;
        let op = b.u8() % 20;
        // glNewList/glEndList and draws always happen; everything else is skipped while a
        // list is only compiled, as the shim's hooks do.
        let apply = !s.compiling_only();
        match op {
            0 | 1 => {
                let cap = b.pick(CAPS);
                if apply {
                    s.set_enabled(cap, op == 0);
                }
            }
            2 | 3 => {
                let (l, p) = (b.pick(LIGHTS), b.pick(LIGHT_PNAMES));
                let n = (b.u8() % 6) as usize;
                let v = b.f32s(n);
                if apply {
                    s.light(l, p, &v);
                }
            }
            4 => {
                let (f, p) = (b.pick(FACES), b.pick(MATERIAL_PNAMES));
                let n = (b.u8() % 6) as usize;
                let v = b.f32s(n);
                if apply {
                    s.material(f, p, &v);
                }
            }
            5 => {
                let p = b.pick(MODEL_PNAMES);
                let n = (b.u8() % 6) as usize;
                let v = b.f32s(n);
                if apply {
                    s.light_model(p, &v);
                }
            }
            6 => {
                let (f, m) = (b.pick(FACES), b.pick(MATERIAL_PNAMES));
                if apply {
                    s.color_material(f, m);
                }
            }
            7 => {
                let m = b.pick(MODES);
                if apply {
                    s.matrix_mode(m);
                }
            }
            8 => {
                let m = matrix_from(&mut b);
                if apply {
                    s.load_matrix(m);
                }
            }
            9 | 10 => {
                let m = matrix_from(&mut b);
                if apply {
                    s.mult_matrix(m);
                }
            }
            11 => {
                if apply {
                    let before = s.current_stack().depth();
                    let ok = s.push_matrix();
                    assert_eq!(s.current_stack().depth(), before + ok as usize);
                }
            }
            12 => {
                if apply {
                    let before = s.current_stack().depth();
                    let ok = s.pop_matrix();
                    assert_eq!(s.current_stack().depth() + ok as usize, before);
                }
            }
            13 => {
                let m = b.pick(MASKS);
                if apply {
                    let before = s.attrib_depth();
                    let ok = s.push_attrib(m);
                    assert_eq!(ok, before < gl::MAX_ATTRIB_STACK_DEPTH);
                }
            }
            14 => {
                if apply {
                    let before = s.attrib_depth();
                    let ok = s.pop_attrib();
                    assert_eq!(ok, before > 0);
                }
            }
            15 => {
                let u = match b.u8() % 4 {
                    0 => b.u32(),
                    1 => gl::TEXTURE0.wrapping_add(b.u8() as u32).wrapping_sub(8),
                    _ => gl::TEXTURE0 + (b.u8() % 40) as u32,
                };
                if apply {
                    if b.u8() & 1 == 0 {
                        s.active_texture(u);
                    } else {
                        s.touch_unit(u);
                    }
                }
            }
            16 => {
                let c = Vec4::new(b.f32(), b.f32(), b.f32(), b.f32());
                if apply {
                    s.set_color(c);
                }
            }
            17 => {
                // glNewList(mode) / glEndList.
                s.list_mode = match b.u8() % 3 {
                    0 => None,
                    1 => Some(b.pick(LIST_MODES)),
                    _ => Some(b.u32()),
                };
            }
            18 => {
                let n = Vec3::new(b.f32(), b.f32(), b.f32());
                if apply {
                    s.normal = n;
                }
            }
            _ => draw(&s, &mut b, &mut stats),
        }
        check_invariants(&s);
    }
    stats
}

/// A small deterministic generator (splitmix64) for running the decoder without a fuzzer.
pub fn pseudo_random_bytes(seed: u64, len: usize) -> Vec<u8> {
    let mut x = seed;
    let mut out = Vec::with_capacity(len + 8);
    while out.len() < len {
        x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = x;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        out.extend_from_slice(&z.to_le_bytes());
    }
    out.truncate(len);
    out
}
