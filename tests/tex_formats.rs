//! Texture environments by base format on the toon program's path. GL combines a texel with
//! the fragment's colour by a table of the texture's base format (GL 2.1 tables 3.22 and
//! 3.23): an ALPHA texture under GL_MODULATE keeps the colour and scales only the alpha, a
//! LUMINANCE or RGB texture under GL_REPLACE keeps the fragment's alpha, an INTENSITY texture
//! under GL_BLEND or GL_ADD changes the alpha by the intensity. The toon program must do as
//! the table says (before: it multiplied by the sampled texel, so ALPHA textures came out black).
//!
//! The oracle is the table, written here from the specification; it is checked first against
//! the stock driver's own output (the same program under mode=off, lit by GL: the fragment
//! colour is GL's lighting), then applied to the seed's lit colour for celgl's output.

mod common;

use std::path::PathBuf;
use std::process::Command;

fn program() -> PathBuf {
    common::test_program("tex_formats", &["OSMesa"])
}

fn run(format: &str, env: &str, how: &str, config: &str) -> [u8; 4] {
    let mut cmd = Command::new(program());
    cmd.args([format, env, how]);
    common::preloaded_rgba(cmd, config, &format!("{format} {env} {how}"))
}

/// The texel the program uploads (R, G, B, A) as each base format keeps it: (colour, alpha),
/// None where the format has no such component.
fn texel(format: &str) -> (Option<[f64; 3]>, Option<f64>) {
    let (r, g, b, a) = (0.6, 0.3, 0.9, 0.5);
    match format {
        "alpha" => (None, Some(a)),
        "luminance" => (Some([r; 3]), None),
        "luminance_alpha" => (Some([r; 3]), Some(a)),
        "intensity" => (Some([r; 3]), Some(r)),
        "rgb" => (Some([r, g, b]), None),
        "rgba" => (Some([r, g, b]), Some(a)),
        _ => unreachable!(),
    }
}

/// GL 2.1 tables 3.22-3.23: the fragment (cf, af) after the texture environment.
fn env_table(format: &str, env: &str, cf: [f64; 3], af: f64) -> ([f64; 3], f64) {
    let (ct, at) = texel(format);
    let (cc, ac) = ([0.2, 0.4, 0.6], 0.7);
    let intensity = format == "intensity";
    let map = |f: &dyn Fn(f64, f64, f64) -> f64| ct.map(|t| [0, 1, 2].map(|i| f(cf[i], t[i], cc[i])));
    let colour = match env {
        "replace" => ct,
        "modulate" => map(&|f, t, _| f * t),
        "decal" => ct.map(|t| [0, 1, 2].map(|i| cf[i] * (1.0 - at.unwrap_or(1.0)) + t[i] * at.unwrap_or(1.0))),
        "blend" => map(&|f, t, c| f * (1.0 - t) + c * t),
        "add" => map(&|f, t, _| (f + t).min(1.0)),
        _ => unreachable!(),
    }
    .unwrap_or(cf);
    let alpha = match (env, at) {
        (_, None) => af,
        ("replace", Some(a)) => a,
        ("decal", Some(_)) => af,
        ("blend", Some(a)) if intensity => af * (1.0 - a) + ac * a,
        ("add", Some(a)) if intensity => (af + a).min(1.0),
        (_, Some(a)) => af * a,
    };
    (colour, alpha)
}

/// Within what 8-bit storage allows: the texel's and the colour's quantisation (half a step
/// each, times factors at most 1) and the result's rounding: 1.5 steps.
#[track_caller]
fn check(got: [u8; 4], (c, a): ([f64; 3], f64), what: &str) {
    let want = [c[0], c[1], c[2], a];
    let ok = got.iter().zip(want).all(|(&g, w)| (g as f64 - w * 255.0).abs() <= 1.5);
    assert!(ok, "{what}: got {got:?}, the table gives {:?}", want.map(|w| (w * 255.0 * 10.0).round() / 10.0));
}

const FORMATS: [&str; 6] = ["alpha", "luminance", "luminance_alpha", "intensity", "rgb", "rgba"];
const ENVS: [&str; 5] = ["modulate", "replace", "decal", "blend", "add"];
const AF: f64 = 0.75;
const STOCK: [f64; 3] = [0.04 + 0.8 * 0.8, 0.04 + 0.8 * 0.4, 0.04 + 0.8 * 0.2];
const LIT: [f64; 3] = [0.04 + 0.8, 0.04 + 0.4, 0.04 + 0.2];

/// DECAL is defined for RGB and RGBA only.
fn cases() -> impl Iterator<Item = (&'static str, &'static str)> {
    FORMATS
        .iter()
        .flat_map(|f| ENVS.iter().map(move |e| (*f, *e)))
        .filter(|(f, e)| *e != "decal" || f.starts_with("rgb"))
}

#[test]
fn the_table_is_what_the_stock_driver_does() {
    for (f, e) in cases() {
        check(run(f, e, "list", "mode=off"), env_table(f, e, STOCK, AF), &format!("stock {f} {e}"));
    }
}

#[test]
fn the_toon_program_combines_textures_by_base_format() {
    for (f, e) in cases() {
        for (how, config) in [("list", "mode=auto"), ("immediate", "mode=auto"), ("immediate", "mode=pixel")] {
            check(run(f, e, how, config), env_table(f, e, LIT, AF), &format!("celgl {config} {how}: {f} {e}"));
        }
    }
}
