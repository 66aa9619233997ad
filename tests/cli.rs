//! The launcher's arguments (issue 12, "the launcher as people expect"): `--help` for each
//! command, usage errors in one line that name the argument, shell completions. Checked on
//! the exit statuses and the text, against the commands and options the README documents.
//! Needs `cargo build --release`.

use std::path::Path;
use std::process::{Command, Output};

fn celgl(args: &[&str]) -> Output {
    let exe = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/release/celgl");
    assert!(exe.exists(), "{} not found: run `cargo build --release` first", exe.display());
    Command::new(exe)
        .args(args)
        .env_remove("DISPLAY")
        .env_remove("LD_PRELOAD")
        .env_remove("CELGL_CONFIG")
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// Each command has its own `--help`, on stdout with exit status 0, listing its options.
#[test]
fn every_command_has_its_own_help() {
    let cases: &[(&str, &[&str])] = &[
        ("run", &["--set", "PROGRAM"]),
        ("snap", &["--frame", "--out", "--timeout", "--no-same-seed", "--set"]),
        ("doctor", &["--seconds", "--set", "PROGRAM"]),
        (
            "view",
            &["MODEL", "--crease", "--size", "--split", "--no-legend", "--frames", "--frame-ms", "--keys", "--set"],
        ),
        ("demo", &["--out", "--size", "--set"]),
        ("bench", &["--quick", "--accuracy", "--check", "--out-dir", "--scene", "--variant", "--reps"]),
        ("completions", &["SHELL", "bash"]),
    ];
    for (cmd, words) in cases {
        let o = celgl(&[cmd, "--help"]);
        let out = text(&o.stdout);
        assert!(o.status.success(), "{cmd} --help: {}", o.status);
        assert!(out.contains(&format!("Usage: celgl {cmd}")), "{cmd}: {out}");
        for w in *words {
            assert!(out.contains(w), "{cmd} --help lacks {w}: {out}");
        }
    }
    // `celgl` alone: the help on stderr and exit status 2, as before clap.
    let o = celgl(&[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("Usage: celgl"), "{}", text(&o.stderr));
}

/// A usage error is one line, "celgl: ...", exit status 2, naming the argument at fault and
/// pointing at that command's help; nothing runs.
#[test]
fn usage_errors_are_one_line_naming_the_argument() {
    let cases: &[(&[&str], &[&str])] = &[
        (&["snap", "--frame", "0", "--", "true"], &["--frame", "0", "celgl snap --help"]),
        (&["snap", "--timeout", "soon", "--", "true"], &["--timeout", "soon"]),
        (&["demo", "--size", "5"], &["--size", "5", "16..=2048"]),
        (&["run", "--set", "threshold=7", "--", "true"], &["--set", "threshold"]),
        (&["run", "stray", "--", "true"], &["stray"]),
        (&["run"], &["PROGRAM"]),
        (&["doctor", "--seconds", "0.1", "--", "true"], &["--seconds", "0.1", "celgl doctor --help"]),
        (&["view", "--crease", "200"], &["--crease", "200", "0..=180"]),
        (&["view", "--size", "wide"], &["--size", "wide"]),
        (&["view", "--keys", "3:z"], &["--keys", "'z'"]),
        (&["bench", "--fast"], &["--fast"]),
        // Checked before bench.c is compiled or anything runs.
        (&["bench", "--scene", "nosuch"], &["nosuch", "per triangle", "colour material"]),
        (&["bench", "--scene", "fill", "--variant", "fast"], &["'fast'", "auto", "smooth"]),
        (&["bench", "--variant", "auto"], &["--scene"]),
        (&["bench", "--reps", "0"], &["--reps", "1..=99"]),
        (&["frobnicate"], &["frobnicate"]),
    ];
    for (args, words) in cases {
        let o = celgl(args);
        let err = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: one line expected: {err:?}");
        assert!(err.starts_with("celgl: ") && !err.contains("error:"), "{args:?}: {err:?}");
        for w in *words {
            assert!(err.contains(w), "{args:?}: {w:?} missing from {err:?}");
        }
        assert!(o.stdout.is_empty(), "{args:?}: {}", text(&o.stdout));
    }
}

/// `celgl completions SHELL` prints a completion script that knows the commands and options.
#[test]
fn completions_know_the_commands() {
    for shell in ["bash", "zsh", "fish"] {
        let o = celgl(&["completions", shell]);
        let out = text(&o.stdout);
        assert!(o.status.success(), "{shell}: {}", text(&o.stderr));
        for w in ["snap", "doctor", "view", "no-same-seed", "crease"] {
            assert!(out.contains(w), "{shell} completions lack {w}");
        }
        // The hidden window command is not offered.
        assert!(!out.contains("__view-window"), "{shell} completions offer the hidden command");
    }
    let o = celgl(&["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("tcsh"), "{}", text(&o.stderr));
}
