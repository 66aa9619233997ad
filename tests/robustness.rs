//! The host program never suffers for celgl: an internal error (injected with the `fault`
//! test setting, in the middle of a primitive) leaves the program running with no GL error
//! (the scene program exits non-zero on any), drawing as stock from then on, with exactly one
//! log line when logging is on and none otherwise; celgl is silent by default; bad settings
//! files are named with their line.

mod common;
use common::*;

#[test]
fn internal_error_mid_primitive_falls_back_to_stock() {
    let stock = render("sphere_dir", 128, 128, None, &[]);
    let quiet = render("sphere_dir", 128, 128, Some("fault=100"), &[]);
    assert!(quiet.stderr.trim().is_empty(), "silent without log=: {:?}", quiet.stderr);
    let logged = render("sphere_dir", 128, 128, Some("fault=100,log=stderr"), &[]);
    let lines: Vec<&str> = logged.stderr.lines().filter(|l| l.contains("celgl")).collect();
    assert_eq!(lines.len(), 1, "one log line: {:?}", logged.stderr);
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
