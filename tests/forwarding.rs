//! Free forwarding (shim/src/slots.rs): every export is a one-instruction trampoline whose slot
//! holds the driver's function while nothing needs the call, and celgl's hook otherwise.
//! tests/programs/forwarding.c prints, at each point of a small program, where a few exports
//! send their calls; the expectations are the rules of the design: attribute and pass-through
//! calls reach the driver directly while no current context has lighting on or a list
//! compiling, state calls always reach the model (except under mode=off, where everything
//! goes to the driver); x86-64 only (elsewhere the exports are ordinary functions).
//!
//! Needs gcc, libosmesa6-dev, and `cargo build --release`.
#![cfg(target_arch = "x86_64")]

mod common;

use common::*;
use std::process::Command;

fn run(config: Option<&str>) -> String {
    run_case(&[], config)
}

/// The program, compiled once for both tests.
fn program() -> std::path::PathBuf {
    test_program("forwarding", &["OSMesa", "dl", "pthread"])
}

fn run_case(args: &[&str], config: Option<&str>) -> String {
    let bin = program();
    let mut cmd = Command::new("timeout");
    cmd.arg("60")
        .arg(bin)
        .args(args)
        .env_remove("LD_PRELOAD")
        .env_remove("CELGL_CONFIG")
        .env_remove("CELGL_CONFIG_FILE");
    if let Some(c) = config {
        cmd.env("LD_PRELOAD", shim_path()).env("CELGL_CONFIG", c);
    }
    let o = cmd.output().expect("run forwarding");
    assert!(o.status.success(), "{config:?}: {}\n{}", o.status, String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// What each phase should print for each name under `mode`.
fn expected(mode: &str) -> String {
    let follow = ["glVertex3f", "glNormal3f", "glColor4f", "glTexCoord2f", "glClear", "glViewport"];
    let state = ["glEnable", "glLightfv", "glMaterialfv", "glBegin", "glCallList"];
    let mut out = String::new();
    for (phase, followed) in [
        ("unlit", false),
        ("lit", true),
        ("unlit_again", false),
        ("compiling", true),
        ("compiled", false),
        ("none_current", false),
    ] {
        // The program's call sites (lazily bound, writable) go where the slot goes
        // (shim/src/callsites.rs).
        for n in follow {
            let w = if followed && mode != "off" { "celgl" } else { "driver" };
            out += &format!("{phase} {n} {w}\n{phase} {n} site {w}\n");
        }
        for n in state {
            let w = if mode == "off" { "driver" } else { "celgl" };
            out += &format!("{phase} {n} {w}\n{phase} {n} site {w}\n");
        }
    }
    out
}

#[test]
fn exports_jump_to_the_driver_while_nothing_is_followed() {
    let stock = run(None);
    let slots = |out: &str| out.lines().filter(|l| !l.contains(" site ")).count();
    assert!(
        stock.lines().filter(|l| !l.contains(" site ")).all(|l| l.ends_with(" stock")) && slots(&stock) == 66,
        "{stock}"
    );
    for mode in ["auto", "split", "vertex", "pixel", "off"] {
        let got = run(Some(&format!("mode={mode}")));
        assert_eq!(got, expected(mode), "mode={mode}");
    }
}

/// Slots are process-wide: while thread A's context has lighting on, thread B's unlit context
/// also goes through celgl's hooks, which must still forward B's calls as stock (B's image is
/// the stock driver's, byte for byte); when A's lighting goes off, B's calls reach the driver
/// directly again.
#[test]
fn an_unlit_thread_beside_a_lit_one_draws_as_stock() {
    let image_lines = |out: &str| out.lines().filter(|l| l.contains(" image ")).map(String::from).collect::<Vec<_>>();
    let stock = run_case(&["threads"], None);
    assert_eq!(image_lines(&stock).len(), 3, "{stock}");
    for mode in ["auto", "vertex", "pixel", "off"] {
        let got = run_case(&["threads"], Some(&format!("mode={mode}")));
        assert_eq!(image_lines(&got), image_lines(&stock), "mode={mode}: B's images");
        for (phase, a_lit) in [("b_a_unlit", false), ("b_a_lit", true), ("b_a_unlit_again", false)] {
            for name in ["glVertex3f", "glColor4f", "glClear"] {
                let w = if a_lit && mode != "off" { "celgl" } else { "driver" };
                for line in [format!("{phase} {name} {w}"), format!("{phase} {name} site {w}")] {
                    assert!(got.lines().any(|l| l == line), "mode={mode}: no '{line}' in\n{got}");
                }
            }
        }
    }
}

/// Call sites celgl must leave as the dynamic linker bound them: under `bind-calls=off`, and in
/// a program linked with `-z now` (its GOT is read-only after start: celgl changes no page's
/// protection). The slots behave as ever; no call site of the program ever reaches the driver
/// past celgl's export.
#[test]
fn call_sites_stay_bound_to_celgl_where_they_must() {
    let now = {
        let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/programs/forwarding.c");
        let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("celgl-forwarding-now");
        std::fs::create_dir_all(&dir).expect("create the build directory");
        let bin = dir.join("forwarding_now");
        celgl_launcher::cc::compile_c(&src, &bin, &["-O1", "-Wl,-z,now"], &["OSMesa", "dl", "pthread"])
            .unwrap_or_else(|e| panic!("{e}"));
        bin
    };
    let slot_lines = |out: &str| out.lines().filter(|l| !l.contains(" site ")).map(String::from).collect::<Vec<_>>();
    for (bin, config) in [
        (program(), "mode=auto,bind-calls=off"),
        (program(), "mode=off,bind-calls=off"),
        (now.clone(), "mode=auto"),
        (now, "mode=off"),
    ] {
        let mode = if config.contains("mode=off") { "off" } else { "auto" };
        let o = Command::new("timeout")
            .arg("60")
            .arg(&bin)
            .env("LD_PRELOAD", shim_path())
            .env("CELGL_CONFIG", config)
            .env_remove("CELGL_CONFIG_FILE")
            .output()
            .expect("run forwarding");
        assert!(o.status.success(), "{config}: {}", o.status);
        let got = String::from_utf8_lossy(&o.stdout).into_owned();
        assert_eq!(slot_lines(&got), slot_lines(&expected(mode)), "{} {config}: the slots", bin.display());
        let sites: Vec<_> = got.lines().filter(|l| l.contains(" site ")).collect();
        assert_eq!(sites.len(), 66, "{config}: a site line per name and phase:\n{got}");
        assert!(
            sites.iter().all(|l| l.ends_with(" site celgl") || l.ends_with(" site unbound")),
            "{} {config}: a call site reaches the driver past celgl:\n{got}",
            bin.display()
        );
    }
}

/// A shared library from tests/programs/NAME.c (gcc -shared -fPIC), once per test process.
fn test_library(name: &str) -> std::path::PathBuf {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/programs/{name}.c"));
    let dir =
        std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("celgl-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create the build directory");
    let lib = dir.join(format!("lib{name}.so"));
    let o = Command::new("gcc")
        .args(["-shared", "-fPIC", "-O1"])
        .arg(&src)
        .arg("-o")
        .arg(&lib)
        .arg("-ldl")
        .output()
        .expect("run gcc");
    assert!(o.status.success(), "gcc {}: {}", src.display(), String::from_utf8_lossy(&o.stderr));
    lib
}

/// A library loaded and unloaded while the call sites go straight to the driver makes celgl
/// scan the program's objects again: the sites it bound must still follow the slots to its
/// hooks once lighting goes on (they once stayed at the driver, taken for another's).
#[test]
fn call_sites_follow_the_slots_after_a_library_is_unloaded() {
    let lib = test_library("empty_lib");
    let o = Command::new("timeout")
        .arg("60")
        .arg(program())
        .env("LD_PRELOAD", shim_path())
        .env("CELGL_CONFIG", "mode=auto")
        .env("FORWARDING_DLOPEN", &lib)
        .env_remove("CELGL_CONFIG_FILE")
        .output()
        .expect("run forwarding");
    assert!(o.status.success(), "{}: {}", o.status, String::from_utf8_lossy(&o.stderr));
    assert_eq!(String::from_utf8_lossy(&o.stdout), expected("auto"));
}

/// A GL interposer preloaded before celgl (tests/programs/wrap_clear.c) keeps every one of the
/// program's calls: celgl binds no call site the loader would bind to that library, though
/// the site was still unbound when celgl first looked.
#[test]
fn call_sites_of_an_interposer_before_celgl_stay_its_own() {
    let wrap = test_library("wrap_clear");
    for config in ["mode=auto", "mode=off"] {
        let preload = format!("{} {}", wrap.display(), shim_path().display());
        let o = Command::new("timeout")
            .arg("60")
            .arg(program())
            .env("LD_PRELOAD", preload)
            .env("CELGL_CONFIG", config)
            .env_remove("CELGL_CONFIG_FILE")
            .output()
            .expect("run forwarding");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{config}: {}: {err}", o.status);
        assert!(err.lines().any(|l| l == "wrap_clear 4"), "{config}: the wrapper saw every glClear:\n{err}");
    }
}
