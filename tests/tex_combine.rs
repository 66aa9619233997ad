//! GL_COMBINE (and NV_texture_env_combine4's GL_COMBINE4_NV) texture environments and textures
//! on units past 3 on the toon program's path.
//! Before, such draws passed through stock (lists, arrays) or took the CPU ramp (immediate
//! mode), whose lit colour is not the toon program's band.
//!
//! The oracle is GL 2.1 section 3.8.13 (tables 3.24-3.25, ARB_texture_env_crossbar, with
//! ATI_texture_env_combine3, EXT_texture_env_dot3 and NV_texture_env_combine4), written here
//! from the specifications; it is checked first against the stock driver's own output
//! (the same program under mode=off, lit by GL: the primary colour is GL's lighting), then
//! applied to the seed's lit colour C_i for celgl's output, on lists, arrays and immediate
//! mode in every mode.

mod common;

use std::path::PathBuf;
use std::process::Command;

fn program() -> PathBuf {
    common::test_program("tex_combine", &["OSMesa"])
}

fn run(how: &str, case: &Case, config: &str) -> [u8; 4] {
    let mut cmd = Command::new(program());
    cmd.arg(how).arg(case.units).args(case.params);
    common::preloaded_rgba(cmd, config, &format!("{how} {case:?}"))
}

type Rgba = [f64; 4];

/// Unit u's texel as the program uploads it, as the driver keeps it (8 bits per component,
/// the base format's expansion, GL 2.1 table 3.20).
fn texel(u: usize) -> Rgba {
    let q = |x: f64| (x * 255.0).round() / 255.0;
    let t = match u {
        0 => [0.6, 0.3, 0.9, 0.5],
        1 => [0.2, 0.8, 0.4, 0.7],
        2 => [0.35, 0.35, 0.35, 0.45], // LUMINANCE_ALPHA
        5 => [0.9, 0.1, 0.5, 0.25],
        6 => [0.15, 0.55, 0.75, 1.0], // RGB
        _ => [0.5; 4],
    };
    t.map(q)
}

/// Unit u's GL_TEXTURE_ENV_COLOR (a float: kept exactly).
fn env_colour(u: usize) -> Rgba {
    let u = u as f32;
    [0.1 + 0.1 * u, 0.5, 0.9 - 0.1 * u, 0.3 + 0.05 * u].map(|x| x as f64)
}

/// One unit's texture environment parameters, as GL keeps them (names without GL_).
#[derive(Clone)]
struct Env {
    mode: String,
    function: [String; 2],
    source: [[String; 4]; 2],
    operand: [[String; 4]; 2],
    scale: [f64; 2],
}

impl Default for Env {
    /// GL's initial values (GL 2.1 table 6.22); the fourth argument's (GL_SOURCE3_*_NV,
    /// GL_OPERAND3_*_NV) are Mesa's, GL_CONSTANT and GL_SRC_ALPHA (its texstate.c).
    fn default() -> Self {
        let s = |a: &str, b: &str, c: &str, d: &str| [a.to_string(), b.to_string(), c.to_string(), d.to_string()];
        Env {
            mode: "MODULATE".into(),
            function: ["MODULATE".into(), "MODULATE".into()],
            source: [
                s("TEXTURE", "PREVIOUS", "CONSTANT", "CONSTANT"),
                s("TEXTURE", "PREVIOUS", "CONSTANT", "CONSTANT"),
            ],
            operand: [
                s("SRC_COLOR", "SRC_COLOR", "SRC_ALPHA", "SRC_ALPHA"),
                s("SRC_ALPHA", "SRC_ALPHA", "SRC_ALPHA", "SRC_ALPHA"),
            ],
            scale: [1.0, 1.0],
        }
    }
}

#[derive(Debug)]
struct Case {
    units: &'static str,
    params: &'static [&'static str],
}

/// Mesa does not do as ARB_texture_env_crossbar says for a source on a unit that samples
/// nothing: it reads a value that changes with the operand (GL_SRC_ALPHA gives alpha 0,
/// GL_ONE_MINUS_SRC_ALPHA also 0; GL_SRC_COLOR black, GL_ONE_MINUS_SRC_COLOR red), so the
/// stock check leaves such cases out; celgl does as the specification says.
fn driver_defined(case: &Case) -> bool {
    case.params.iter().all(|p| match p.rsplit_once("=TEXTURE") {
        Some((_, n)) if !n.is_empty() => case.units.contains(n),
        _ => true,
    })
}

/// The fragment after every enabled unit's environment, from the primary colour `primary`.
fn oracle(case: &Case, primary: Rgba) -> Rgba {
    let units: Vec<usize> = case.units.bytes().map(|b| (b - b'0') as usize).collect();
    let mut envs = vec![Env::default(); 8];
    for p in case.params {
        let (u, rest) = p.split_once(':').unwrap();
        let (name, value) = rest.split_once('=').unwrap();
        // GL_SOURCE3_RGB_NV etc. are the fourth SRCn / OPERANDn.
        let name = &*name.replace("SOURCE3_", "SRC3_").replace("_NV", "");
        let e = &mut envs[u.parse::<usize>().unwrap()];
        let v = value.to_string();
        let idx = |prefix: &str| name.strip_prefix(prefix).and_then(|r| r[..1].parse::<usize>().ok());
        match name {
            "TEXTURE_ENV_MODE" => e.mode = v,
            "COMBINE_RGB" => e.function[0] = v,
            "COMBINE_ALPHA" => e.function[1] = v,
            "RGB_SCALE" => e.scale[0] = v.parse().unwrap(),
            "ALPHA_SCALE" => e.scale[1] = v.parse().unwrap(),
            n if n.starts_with("SRC") => e.source[n.ends_with("ALPHA") as usize][idx("SRC").unwrap()] = v,
            n if n.starts_with("OPERAND") => e.operand[n.ends_with("ALPHA") as usize][idx("OPERAND").unwrap()] = v,
            _ => panic!("{name}"),
        }
    }
    let mut c = primary;
    for &u in &units {
        let e = &envs[u];
        let t = texel(u);
        match e.mode.as_str() {
            // GL 2.1 table 3.22 for the formats used here (RGBA, RGB).
            "MODULATE" => c = [c[0] * t[0], c[1] * t[1], c[2] * t[2], c[3] * t[3]],
            "DECAL" => c = [0, 1, 2, 3].map(|i| if i == 3 { c[3] } else { c[i] * (1.0 - t[3]) + t[i] * t[3] }),
            "COMBINE" | "COMBINE4_NV" => {
                // NV_texture_env_combine4: ADD and ADD_SIGNED sum two products of four
                // arguments; the other functions are GL_COMBINE's (as Mesa has them).
                let four = e.mode == "COMBINE4_NV";
                let source = |s: &str| -> Option<Rgba> {
                    Some(match s {
                        "TEXTURE" => t,
                        "CONSTANT" => env_colour(u),
                        "PRIMARY_COLOR" => primary,
                        "PREVIOUS" => c,
                        "ZERO" => [0.0; 4],
                        "ONE" => [1.0; 4],
                        n => {
                            // ARB_texture_env_crossbar: a unit that samples nothing disables
                            // this unit's environment.
                            let j: usize = n.strip_prefix("TEXTURE").unwrap().parse().unwrap();
                            units.contains(&j).then(|| texel(j))?
                        }
                    })
                };
                let arg = |g: usize, a: usize| -> Option<[f64; 3]> {
                    let s = source(&e.source[g][a])?;
                    Some(match e.operand[g][a].as_str() {
                        "SRC_COLOR" => [s[0], s[1], s[2]],
                        "ONE_MINUS_SRC_COLOR" => [1.0 - s[0], 1.0 - s[1], 1.0 - s[2]],
                        "SRC_ALPHA" => [s[3]; 3],
                        "ONE_MINUS_SRC_ALPHA" => [1.0 - s[3]; 3],
                        o => panic!("{o}"),
                    })
                };
                let function = |g: usize, f: &str| -> Option<[f64; 3]> {
                    let n = match f {
                        "REPLACE" => 1,
                        "ADD" | "ADD_SIGNED" if four => 4,
                        "INTERPOLATE" | "MODULATE_ADD_ATI" | "MODULATE_SIGNED_ADD_ATI" | "MODULATE_SUBTRACT_ATI" => 3,
                        _ => 2,
                    };
                    let a: Vec<[f64; 3]> = (0..n).map(|k| arg(g, k)).collect::<Option<_>>()?;
                    let each = |h: &dyn Fn(usize) -> f64| [h(0), h(1), h(2)];
                    Some(match f {
                        "REPLACE" => a[0],
                        "ADD" if four => each(&|i| a[0][i] * a[1][i] + a[2][i] * a[3][i]),
                        "ADD_SIGNED" if four => each(&|i| a[0][i] * a[1][i] + a[2][i] * a[3][i] - 0.5),
                        "MODULATE" => each(&|i| a[0][i] * a[1][i]),
                        "ADD" => each(&|i| a[0][i] + a[1][i]),
                        "ADD_SIGNED" => each(&|i| a[0][i] + a[1][i] - 0.5),
                        "INTERPOLATE" => each(&|i| a[0][i] * a[2][i] + a[1][i] * (1.0 - a[2][i])),
                        "SUBTRACT" => each(&|i| a[0][i] - a[1][i]),
                        // ATI_texture_env_combine3.
                        "MODULATE_ADD_ATI" => each(&|i| a[0][i] * a[2][i] + a[1][i]),
                        "MODULATE_SIGNED_ADD_ATI" => each(&|i| a[0][i] * a[2][i] + a[1][i] - 0.5),
                        "MODULATE_SUBTRACT_ATI" => each(&|i| a[0][i] * a[2][i] - a[1][i]),
                        "DOT3_RGB" | "DOT3_RGBA" | "DOT3_RGB_EXT" | "DOT3_RGBA_EXT" => {
                            [4.0 * (0..3).map(|i| (a[0][i] - 0.5) * (a[1][i] - 0.5)).sum::<f64>(); 3]
                        }
                        f => panic!("{f}"),
                    })
                };
                let rgb = function(0, &e.function[0]);
                // DOT3_RGBA writes the alpha too (GL_COMBINE_ALPHA ignored); the alpha
                // functions read the alpha of their arguments (the first component here).
                let alpha = if e.function[0].starts_with("DOT3_RGBA") {
                    rgb.map(|v| v[0])
                } else {
                    function(1, &e.function[1]).map(|v| v[0])
                };
                // EXT_texture_env_dot3 ignores GL_RGB_SCALE (and, for DOT3_RGBA_EXT, the alpha's).
                let scale = match e.function[0].as_str() {
                    "DOT3_RGB_EXT" => [1.0, e.scale[1]],
                    "DOT3_RGBA_EXT" => [1.0, 1.0],
                    _ => e.scale,
                };
                if let (Some(rgb), Some(alpha)) = (rgb, alpha) {
                    let cl = |x: f64| x.clamp(0.0, 1.0);
                    c = [cl(rgb[0] * scale[0]), cl(rgb[1] * scale[0]), cl(rgb[2] * scale[0]), cl(alpha * scale[1])];
                }
            }
            m => panic!("{m}"),
        }
    }
    c
}

/// Within `bound` steps of 1/255 ([`BOUND`]).
#[track_caller]
fn check(got: [u8; 4], want: Rgba, bound: f64, what: &str) {
    let ok = got.iter().zip(want).all(|(&g, w)| (g as f64 - w * 255.0).abs() <= bound);
    assert!(ok, "{what}: got {got:?}, the specification gives {:?}", want.map(|w| (w * 255.0 * 10.0).round() / 10.0));
}

const AF: f64 = 0.75;
/// GL's lit colour: a_m a_s (0.2 x 0.2) + L.n d_m.
const STOCK: Rgba = [0.04 + 0.8 * 0.8, 0.04 + 0.8 * 0.4, 0.04 + 0.8 * 0.2, AF];
/// The seed's lit colour C_i (L.n = 0.8 is past the threshold): a_m a_s + d_m.
const LIT: Rgba = [0.04 + 0.8, 0.04 + 0.4, 0.04 + 0.2, AF];

/// Environments covering every function for RGB and alpha, every source (the unit's texture,
/// another unit's, one that samples nothing, the environment colour, the primary colour, the
/// previous unit's result, zero and one), every operand, both scales, chains of units with classic
/// environments between, and textures on units 5 and 6.
const CASES: &[Case] = &[
    Case { units: "0", params: &["0:TEXTURE_ENV_MODE=COMBINE"] },
    Case {
        units: "0",
        params: &[
            "0:TEXTURE_ENV_MODE=COMBINE",
            "0:COMBINE_RGB=INTERPOLATE",
            "0:SRC2_RGB=PRIMARY_COLOR",
            "0:COMBINE_ALPHA=REPLACE",
        ],
    },
    Case {
        units: "01",
        params: &[
            "1:TEXTURE_ENV_MODE=COMBINE",
            "1:COMBINE_RGB=ADD_SIGNED",
            "1:SRC0_RGB=TEXTURE0",
            "1:SRC1_RGB=CONSTANT",
            "1:OPERAND1_RGB=ONE_MINUS_SRC_COLOR",
            "1:COMBINE_ALPHA=ADD",
            "1:SRC0_ALPHA=PRIMARY_COLOR",
            "1:OPERAND1_ALPHA=ONE_MINUS_SRC_ALPHA",
            "1:RGB_SCALE=2",
        ],
    },
    Case {
        units: "012",
        params: &[
            "0:TEXTURE_ENV_MODE=COMBINE",
            "0:COMBINE_RGB=SUBTRACT",
            "0:SRC0_RGB=PRIMARY_COLOR",
            "0:SRC1_RGB=TEXTURE",
            "0:OPERAND1_RGB=SRC_ALPHA",
            "0:COMBINE_ALPHA=SUBTRACT",
            "0:SRC0_ALPHA=CONSTANT",
            "0:SRC1_ALPHA=TEXTURE2",
            "0:OPERAND1_ALPHA=ONE_MINUS_SRC_ALPHA",
            "2:TEXTURE_ENV_MODE=COMBINE",
            "2:COMBINE_RGB=INTERPOLATE",
            "2:SRC0_RGB=PREVIOUS",
            "2:SRC1_RGB=TEXTURE1",
            "2:SRC2_RGB=TEXTURE",
            "2:OPERAND2_RGB=ONE_MINUS_SRC_ALPHA",
            "2:COMBINE_ALPHA=INTERPOLATE",
            "2:SRC0_ALPHA=PRIMARY_COLOR",
            "2:SRC1_ALPHA=TEXTURE0",
            "2:SRC2_ALPHA=TEXTURE",
            "2:ALPHA_SCALE=2",
        ],
    },
    Case {
        units: "05",
        params: &[
            "5:TEXTURE_ENV_MODE=COMBINE",
            "5:COMBINE_RGB=DOT3_RGB",
            "5:SRC1_RGB=PRIMARY_COLOR",
            "5:COMBINE_ALPHA=REPLACE",
            "5:SRC0_ALPHA=CONSTANT",
            "5:ALPHA_SCALE=4",
        ],
    },
    Case {
        units: "16",
        params: &[
            "6:TEXTURE_ENV_MODE=COMBINE",
            "6:COMBINE_RGB=DOT3_RGBA",
            "6:SRC0_RGB=TEXTURE1",
            "6:SRC1_RGB=CONSTANT",
            "6:OPERAND1_RGB=ONE_MINUS_SRC_COLOR",
            "6:RGB_SCALE=1",
            "6:ALPHA_SCALE=2",
        ],
    },
    Case {
        units: "0125",
        params: &[
            "1:TEXTURE_ENV_MODE=DECAL",
            "2:TEXTURE_ENV_MODE=COMBINE",
            "2:COMBINE_RGB=MODULATE",
            "2:SRC0_RGB=PREVIOUS",
            "2:OPERAND0_RGB=SRC_COLOR",
            "2:SRC1_RGB=TEXTURE",
            "2:RGB_SCALE=4",
            "5:TEXTURE_ENV_MODE=COMBINE",
            "5:COMBINE_RGB=REPLACE",
            "5:SRC0_RGB=PREVIOUS",
            "5:OPERAND0_RGB=ONE_MINUS_SRC_ALPHA",
            "5:COMBINE_ALPHA=MODULATE",
            "5:SRC1_ALPHA=PREVIOUS",
        ],
    },
    // ATI_texture_env_combine3's functions and GL_ZERO / GL_ONE sources.
    Case {
        units: "01",
        params: &[
            "0:TEXTURE_ENV_MODE=COMBINE",
            "0:COMBINE_RGB=MODULATE_ADD_ATI",
            "0:SRC1_RGB=PRIMARY_COLOR",
            "0:SRC2_RGB=CONSTANT",
            "0:COMBINE_ALPHA=MODULATE_SUBTRACT_ATI",
            "0:SRC1_ALPHA=ZERO",
            "0:SRC2_ALPHA=ONE",
            "0:OPERAND2_ALPHA=ONE_MINUS_SRC_ALPHA",
            "1:TEXTURE_ENV_MODE=COMBINE",
            "1:COMBINE_RGB=MODULATE_SIGNED_ADD_ATI",
            "1:SRC0_RGB=PREVIOUS",
            "1:SRC1_RGB=TEXTURE",
            "1:SRC2_RGB=ONE",
            "1:OPERAND2_RGB=SRC_COLOR",
            "1:RGB_SCALE=2",
        ],
    },
    // EXT_texture_env_dot3: the scales are ignored.
    Case {
        units: "05",
        params: &[
            "0:TEXTURE_ENV_MODE=COMBINE",
            "0:COMBINE_RGB=DOT3_RGB_EXT",
            "0:SRC1_RGB=PRIMARY_COLOR",
            "0:RGB_SCALE=2",
            "0:ALPHA_SCALE=2",
            "5:TEXTURE_ENV_MODE=COMBINE",
            "5:COMBINE_RGB=DOT3_RGBA_EXT",
            "5:SRC1_RGB=CONSTANT",
            "5:RGB_SCALE=4",
            "5:ALPHA_SCALE=4",
        ],
    },
    // NV_texture_env_combine4: ADD and ADD_SIGNED over four arguments (GL_ZERO through
    // ONE_MINUS_SRC_COLOR is one), the fourth argument's initial values, the crossbar, and
    // functions of GL_COMBINE (MODULATE, INTERPOLATE) under GL_COMBINE4_NV.
    Case {
        units: "0",
        params: &[
            "0:TEXTURE_ENV_MODE=COMBINE4_NV",
            "0:COMBINE_RGB=ADD",
            "0:SRC1_RGB=PRIMARY_COLOR",
            "0:SRC2_RGB=CONSTANT",
            "0:OPERAND2_RGB=ONE_MINUS_SRC_COLOR",
            "0:SOURCE3_RGB_NV=PREVIOUS",
            "0:OPERAND3_RGB_NV=ONE_MINUS_SRC_ALPHA",
            "0:COMBINE_ALPHA=ADD_SIGNED",
            "0:SRC1_ALPHA=ZERO",
            "0:OPERAND1_ALPHA=ONE_MINUS_SRC_ALPHA",
            "0:SRC2_ALPHA=PRIMARY_COLOR",
        ],
    },
    Case {
        units: "01",
        params: &[
            "1:TEXTURE_ENV_MODE=COMBINE4_NV",
            "1:COMBINE_RGB=ADD_SIGNED",
            "1:SRC0_RGB=TEXTURE0",
            "1:SRC1_RGB=ZERO",
            "1:OPERAND1_RGB=ONE_MINUS_SRC_COLOR",
            "1:SRC2_RGB=PREVIOUS",
            "1:OPERAND2_RGB=ONE_MINUS_SRC_COLOR",
            "1:ALPHA_SCALE=2",
        ],
    },
    Case {
        units: "06",
        params: &[
            "6:TEXTURE_ENV_MODE=COMBINE4_NV",
            "6:COMBINE_RGB=INTERPOLATE",
            "6:COMBINE_ALPHA=ADD",
            "6:SOURCE3_ALPHA_NV=TEXTURE0",
            "6:OPERAND3_ALPHA_NV=ONE_MINUS_SRC_ALPHA",
        ],
    },
    // A source on a unit that samples nothing: the unit's environment is off.
    Case { units: "01", params: &["1:TEXTURE_ENV_MODE=COMBINE", "1:COMBINE_RGB=REPLACE", "1:SRC0_RGB=TEXTURE4"] },
    // Textures past unit 3 under the classic environments.
    Case { units: "56", params: &["6:TEXTURE_ENV_MODE=DECAL"] },
];

/// llvmpipe keeps the environment colour and the interpolated primary colour in 8 bits and
/// rounds its intermediate results (measured: ADD_SIGNED of a texel and 1 - 0.5 at scale 2
/// gives 152 where the exact value is 154, stock and celgl alike): each input up to half a
/// step off, through a function whose slope is at most 2 in its inputs (ADD, SUBTRACT;
/// DOT3's 4 (a - 0.5)(b - 0.5) on [0, 1]) and a scale of at most 4: 8 half steps, plus the
/// output's own rounding. (GL_COMBINE4_NV's a0 a1 + a2 a3 on [0, 1]: slope at most 4, at
/// scales 1 and 2 here: 8 half steps too.)
const BOUND: f64 = 0.5 + 8.0 * 0.5;

#[test]
fn the_specification_is_what_the_stock_driver_does() {
    for case in CASES.iter().filter(|c| driver_defined(c)) {
        for how in ["list", "immediate", "arrays"] {
            check(run(how, case, "mode=off"), oracle(case, STOCK), BOUND, &format!("stock {how} {case:?}"));
        }
    }
}

#[test]
fn the_toon_program_combines_as_gl_does() {
    for case in CASES {
        for how in ["list", "immediate", "arrays"] {
            for config in ["mode=auto", "mode=split", "mode=vertex", "mode=pixel"] {
                let got = run(how, case, config);
                check(got, oracle(case, LIT), BOUND, &format!("celgl {config} {how}: {case:?}"));
            }
        }
    }
}

/// A driver without NV_texture_env_combine4 (Mesa told so by MESA_EXTENSION_OVERRIDE) rejects
/// GL_COMBINE4_NV and its fourth arguments: the unit keeps GL_MODULATE, stock and under celgl
/// (before, celgl's model took the mode and shaded as GL_COMBINE4_NV).
#[test]
fn combine4_is_rejected_where_the_driver_has_no_combine4() {
    let asked = &CASES.iter().find(|c| c.params.first() == Some(&"0:TEXTURE_ENV_MODE=COMBINE4_NV")).expect("case");
    let params: Vec<&'static str> =
        asked.params.iter().copied().filter(|p| !p.contains("COMBINE4_NV") && !p.contains("3_")).collect();
    let kept = Case { units: asked.units, params: Box::leak(params.into_boxed_slice()) };
    let run_without = |how: &str, config: &str| {
        let mut cmd = Command::new(program());
        cmd.arg(how)
            .arg(asked.units)
            .args(asked.params)
            .env("MESA_EXTENSION_OVERRIDE", "-GL_NV_texture_env_combine4")
            .env("TEX_COMBINE_REJECTED", "1");
        common::preloaded_rgba(cmd, config, &format!("{how} {asked:?} without combine4"))
    };
    for how in ["list", "immediate", "arrays"] {
        check(run_without(how, "mode=off"), oracle(&kept, STOCK), BOUND, &format!("stock {how}"));
        for config in ["mode=auto", "mode=vertex", "mode=pixel"] {
            check(run_without(how, config), oracle(&kept, LIT), BOUND, &format!("celgl {config} {how}"));
        }
    }
}
