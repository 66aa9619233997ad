//! The host program never suffers for celgl: an internal error (injected with the `fault`
//! test setting, in the middle of a primitive) leaves the program running with no GL error
//! (the scene program exits non-zero on any), drawing as stock from then on, with exactly one
//! log line when logging is on and none otherwise; celgl is silent by default; bad settings
//! files are named with their line.

mod common;
use celgl_launcher::cc::compile_c;
use common::*;

#[test]
fn internal_error_mid_primitive_falls_back_to_stock() {
    let stock = render("sphere_dir", 128, 128, None, &[]);
    let quiet = render("sphere_dir", 128, 128, Some("fault=100"), &[]);
    assert!(quiet.stderr.trim().is_empty(), "silent without log=: {:?}", quiet.stderr);
    let logged = render("sphere_dir", 128, 128, Some("fault=100,log=stderr"), &[]);
    let lines: Vec<&str> = logged.stderr.lines().filter(|l| l.contains("internal error")).collect();
    assert_eq!(lines.len(), 1, "one log line for the failure: {:?}", logged.stderr);
    assert!(lines[0].contains("internal error") && lines[0].contains("passes through"), "{}", lines[0]);
    // Everything after the fault is stock: only part of the first primitive (a polar cap)
    // can differ.
    let diff = stock.image.diff_count(&quiet.image);
    assert!(diff < 128 * 128 / 50, "{diff} pixels differ from stock");
    // And the image is not the cel image: the fallback really happened.
    let cel = render("sphere_dir", 128, 128, Some(""), &[]);
    assert!(cel.image.diff_count(&stock.image) > 10 * diff.max(1), "cel and stock differ far more");
}

#[test]
fn internal_error_puts_the_programs_state_back() {
    // `mixed` prints lighting, active texture, current colour and TEXTURE_1D after drawing.
    let stock = render("mixed", 128, 128, None, &[]);
    for fault in ["fault=5", "fault=300"] {
        let r = render("mixed", 128, 128, Some(fault), &[]);
        assert_eq!(r.stdout, stock.stdout, "{fault}: the program's state after an abandoned primitive");
    }
    let two_sided = render("two_sided", 128, 128, Some("fault=50"), &[]);
    assert!(two_sided.stderr.trim().is_empty());
}

#[test]
fn silent_by_default_and_with_every_mode() {
    for cfg in ["", "mode=pixel", "mode=off", "style=three-tone,threshold=0.2"] {
        for scene in ["sphere_dir", "colormat", "textured", "two_sided"] {
            let r = render(scene, 64, 64, Some(cfg), &[]);
            assert!(r.stderr.is_empty(), "{scene} [{cfg}] wrote to stderr: {:?}", r.stderr);
        }
    }
}

#[test]
fn settings_file_errors_name_the_file_and_line() {
    let dir = artifact_dir();
    let file = dir.join("celgl-test.conf");
    std::fs::write(&file, "# a comment\nthreshold=0.3\nstyle=plaid\n").unwrap();
    let f = file.to_str().unwrap();
    let r = render("sphere_dir", 64, 64, Some(""), &[("CELGL_CONFIG_FILE", f)]);
    let lines: Vec<&str> = r.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{:?}", r.stderr);
    assert!(
        lines[0].contains(&format!("{f}:3")) && lines[0].contains("plaid") && lines[0].contains("two-tone"),
        "{}",
        lines[0]
    );
    // The good line of the file still applies: threshold 0.3 lights more than the default.
    let default = render("sphere_dir", 64, 64, Some(""), &[]);
    assert_ne!(r.image.data, default.image.data);
    let missing = render("sphere_dir", 64, 64, Some(""), &[("CELGL_CONFIG_FILE", "/nonexistent/celgl.conf")]);
    assert_eq!(missing.stderr.lines().count(), 1, "{:?}", missing.stderr);
    assert_eq!(missing.image.data, default.image.data, "defaults still apply");
}

/// A program that dlopens libOSMesa with RTLD_LOCAL and dlsyms every function (as SDL, GLEW
/// and glad load GL) is cel-shaded too: its surface shows exactly the seed's two colours,
/// computed here from the light and material it sets.
#[test]
fn program_loading_gl_with_dlopen_and_dlsym() {
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/programs/dlopen_osmesa.c");
    let bin = artifact_dir().join("dlopen_osmesa");
    compile_c(std::path::Path::new(src), &bin, &[], &["dl", "m"]).unwrap_or_else(|e| panic!("{e}"));
    let run = |preload: bool| {
        let out = artifact_dir().join(format!("dlopen-{preload}.rgba"));
        let mut cmd = std::process::Command::new(&bin);
        cmd.args(["128", "128"]).arg(&out).env_remove("LD_PRELOAD").env_remove("CELGL_CONFIG");
        if preload {
            cmd.env("LD_PRELOAD", shim_path());
        }
        let o = cmd.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(&out).unwrap()
    };
    let (cs, ci) = values::std_lighting([1.0, 1.0, 1.0, 0.0]).bands(&values::STD_MATERIAL);
    let surface = |img: &[u8]| -> Vec<[u8; 4]> {
        img.chunks(4).filter(|p| p[3] != 0).map(|p| [p[0], p[1], p[2], p[3]]).collect()
    };
    let cel = surface(&run(true));
    let lit = cel.iter().filter(|p| close(**p, ci, 1)).count();
    let shadow = cel.iter().filter(|p| close(**p, cs, 1)).count();
    assert!(cel.len() > 5000, "sphere drawn");
    assert_eq!(lit + shadow, cel.len(), "only the two band colours {cs:?} {ci:?}");
    assert!(lit > cel.len() / 10 && shadow > cel.len() / 10, "both bands: lit {lit} shadow {shadow}");
    // Without the shim the same program is smoothly lit: the check above would fail.
    let stock = surface(&run(false));
    let two = stock.iter().filter(|p| close(**p, ci, 1) || close(**p, cs, 1)).count();
    assert!(two < stock.len() / 2, "stock is not two-tone");
}

/// A driver without what a mode needs: mode=pixel on a GL 1.5 driver (no GLSL) falls back to
/// the per-vertex mode for immediate drawing, with one log line saying so.
#[test]
fn pixel_mode_falls_back_to_vertex_without_glsl() {
    let old_gl = [("MESA_GL_VERSION_OVERRIDE", "1.5")];
    let pixel = render("sphere_dir", 96, 96, Some("mode=pixel,log=stderr"), &old_gl);
    let vertex = render("sphere_dir", 96, 96, Some("mode=vertex"), &[]);
    assert_eq!(pixel.image.data, vertex.image.data);
    let lines: Vec<&str> = pixel.stderr.lines().filter(|l| l.contains("falls back")).collect();
    assert_eq!(lines.len(), 1, "{}", pixel.stderr);
}

/// A program's own shader is left alone: immediate mode, a display list and an array draw,
/// all lit and all with the program's GLSL program bound, are bit-identical to stock in every
/// mode.
#[test]
fn programs_own_shader_is_left_exactly_as_it_is() {
    let bin = own_shader_program("own_shader");
    let run = |config: Option<&str>| run_own_shader(&bin, config, false);
    let (stock, _) = run(None);
    assert!(stock.chunks(4).filter(|p| p[3] != 0).count() > 3000, "three spheres drawn");
    for mode in ["mode=auto", "mode=vertex", "mode=split", "mode=pixel"] {
        assert!(run(Some(mode)).0 == stock, "{mode}: the program's shaded draws changed");
    }
    // And the log says so, once (issue 9, item 11).
    let (_, log) = run(Some("log=stderr"));
    let said = log.lines().filter(|l| l.contains("the program draws with its own shaders: left as it is")).count();
    assert_eq!(said, 1, "{log}");
}

/// The same with lighting off (the program's shader lights the spheres itself, as hypertorus
/// and klein do): left exactly as it is, and the log says why nothing was shaded (before, it
/// said nothing: the draws are unlit to fixed function).
#[test]
fn programs_own_shader_with_lighting_off_is_left_as_it_is_and_said() {
    let bin = own_shader_program("own_shader_unlit");
    let run = |config: Option<&str>| run_own_shader(&bin, config, true);
    let (stock, _) = run(None);
    assert!(stock.chunks(4).filter(|p| p[3] != 0).count() > 3000, "three spheres drawn");
    for mode in ["mode=auto", "mode=pixel"] {
        assert!(run(Some(mode)).0 == stock, "{mode}: the program's draws changed");
    }
    let (_, log) = run(Some("log=stderr"));
    let said = log.lines().filter(|l| l.contains("the program draws with its own shaders: left as it is")).count();
    assert_eq!(said, 1, "{log}");
    let (_, log) = run(Some("log=stderr,mode=off"));
    assert!(!log.contains("its own shaders"), "mode=off says nothing of it: {log}");
}

/// own_shader.c built as `name` (each test its own: they run at once).
fn own_shader_program(name: &str) -> std::path::PathBuf {
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/programs/own_shader.c");
    let bin = artifact_dir().join(name);
    compile_c(std::path::Path::new(src), &bin, &[], &["OSMesa", "m"]).unwrap_or_else(|e| panic!("{e}"));
    bin
}

/// own_shader's image and stderr, preloaded with `config` (None: stock).
fn run_own_shader(bin: &std::path::Path, config: Option<&str>, unlit: bool) -> (Vec<u8>, String) {
    let tag = format!("{}{}", config.unwrap_or("stock").replace(['=', ','], "_"), if unlit { "-unlit" } else { "" });
    let out = artifact_dir().join(format!("own-shader-{tag}.rgba"));
    let mut cmd = std::process::Command::new(bin);
    cmd.args(["192", "64"]).arg(&out).env_remove("LD_PRELOAD").env_remove("CELGL_CONFIG");
    if unlit {
        cmd.env("OWN_SHADER_UNLIT", "1");
    }
    if let Some(c) = config {
        cmd.env("LD_PRELOAD", shim_path()).env("CELGL_CONFIG", c);
    }
    let o = cmd.output().unwrap();
    assert!(o.status.success(), "{config:?}: {}", String::from_utf8_lossy(&o.stderr));
    (std::fs::read(&out).unwrap(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// The program's glPixelTransfer scale and bias (which apply to texture uploads) do not leak
/// into celgl's ramp textures: the sphere still shows exactly the seed's two colours in every
/// mode that uploads ramps.
#[test]
fn pixel_transfer_does_not_reach_the_ramp() {
    for mode in ["mode=vertex", "mode=pixel", "mode=auto"] {
        let plain = render("sphere_dir", 96, 96, Some(mode), &[]);
        let with = render("pixel_transfer", 96, 96, Some(mode), &[]);
        let d = plain.image.diff_count(&with.image);
        assert_eq!(d, 0, "{mode}: {d} pixels differ");
    }
    let stock = render("pixel_transfer", 96, 96, None, &[]);
    assert_eq!(
        stock.image.diff_count(&render("sphere_dir", 96, 96, None, &[]).image),
        0,
        "stock lit drawing ignores it"
    );
}

/// Fog keeps working under celgl: the band colour is fogged as the driver fogs lit colour. In
/// immediate mode the driver's own fog applies to the split pieces; from a display list the toon
/// program fogs. Checked against the analytic expectation inside each band (linear fog, start 0,
/// end 2, fog colour blue, distance |eye z| = the sphere's z): pixel = f C + (1 - f) blue with
/// f = (2 - z) / 2, C the band colour; and the list and immediate images agree.
#[test]
fn fog_is_applied_to_the_bands() {
    let n = 128;
    let (cs, ci) = values::std_lighting([1.0, 1.0, 1.0, 0.0]).bands(&values::STD_MATERIAL);
    let l = norm([1.0, 1.0, 1.0]);
    let imm = render("fog_immediate", n, n, Some(""), &[]).image;
    let list = render("fog_list", n, n, Some(""), &[]).image;
    let pixel = render("fog_list", n, n, Some("mode=pixel"), &[]).image;
    let mut checked = 0;
    for y in 0..n {
        for x in 0..n {
            let (u, v) = pixel_uv(x, y, n, n);
            let r2 = u * u + v * v;
            if r2 > 0.9 {
                continue; // silhouette
            }
            let z = (1.0 - r2).sqrt();
            let t = dot([u, v, z], l);
            if (t - 0.5).abs() < 0.05 {
                continue; // band boundary
            }
            let c = if t >= 0.5 { ci } else { cs };
            let f = (2.0 - z) / 2.0;
            let want = [
                (f * c[0] as f64).round() as u8,
                (f * c[1] as f64).round() as u8,
                (f * c[2] as f64 + (1.0 - f) * 255.0).round() as u8,
                c[3],
            ];
            for (name, img) in [("immediate", &imm), ("list", &list), ("list, pixel mode", &pixel)] {
                assert!(close(img.px(x, y), want, 3), "{name} at ({x},{y}): {:?} want {want:?}", img.px(x, y));
            }
            checked += 1;
        }
    }
    assert!(checked > 5000, "{checked} pixels checked");
}

/// Sphere-map texture coordinate generation (environment mapping) keeps working: from a display
/// list the toon program generates the coordinates itself, and the result agrees with immediate
/// mode, where celgl leaves unit 0 to the driver's own texgen (both texel x toon colour). Only
/// pixels on a texel edge or the band boundary may differ.
#[test]
fn sphere_map_texgen_matches_the_drivers() {
    let n = 128;
    let imm = render("texgen_immediate", n, n, Some(""), &[]).image;
    let list = render("texgen_list", n, n, Some(""), &[]).image;
    let surface = imm.data.chunks(4).filter(|p| p[3] != 0).count();
    let d = imm.diff_count(&list);
    assert!(surface > 5000, "sphere drawn");
    assert!(d * 50 < surface, "{d} of {surface} surface pixels differ between list and immediate");
    // And it is really textured and cel-shaded: stock (smooth) differs in most pixels.
    let stock = render("texgen_list", n, n, None, &[]).image;
    assert!(stock.diff_count(&list) > surface / 2);
}
