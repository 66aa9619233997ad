//! celgl keeps its toon program bound from one shaded draw to the next (binding costs the
//! driver more than a small draw). The kept program must never shade what comes after it
//! differently: every draw after a shaded display list comes out exactly as it does without
//! the list before it (tests/programs/kept.c: the list on the left half, the draw on the right).
//! For the draws celgl leaves alone (a glRectf it passes through, unlit lists and arrays) the
//! oracle is the stock driver's own output; for the ones it shades (an immediate-mode quad,
//! the list again after a glTranslatef) it is the same draw made first, with nothing kept.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

const W: usize = 64;
const H: usize = 32;

fn program() -> &'static PathBuf {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let src = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/programs/kept.c");
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("celgl-kept");
        std::fs::create_dir_all(&dir).unwrap();
        let bin = dir.join("kept");
        celgl_launcher::cc::compile_c(&src, &bin, &["-O1"], &["OSMesa"]).unwrap_or_else(|e| panic!("{e}"));
        bin
    })
}

fn shim() -> PathBuf {
    std::env::var_os("CELGL_TEST_SHIM")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/release/libcelgl_shim.so"))
}

/// The buffer's columns [x0, x1) of every row.
fn run(case: &str, first: bool, config: &str, cols: (usize, usize)) -> Vec<u8> {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "celgl-kept/{case}-{first}-{}-{}.rgba",
        config.replace(['=', ','], "_"),
        std::process::id()
    ));
    let st = Command::new(program())
        .args([case, if first { "1" } else { "0" }, out.to_str().unwrap()])
        .env("LD_PRELOAD", shim())
        .env("CELGL_CONFIG", config)
        .env("XDG_CONFIG_HOME", env!("CARGO_TARGET_TMPDIR"))
        .env_remove("CELGL_CONFIG_FILE")
        .status()
        .unwrap();
    assert!(st.success(), "{case} {first} {config}: {st:?}");
    let px = std::fs::read(&out).unwrap();
    let _ = std::fs::remove_file(&out);
    assert_eq!(px.len(), W * H * 4);
    (0..H).flat_map(|y| px[(y * W + cols.0) * 4..(y * W + cols.1) * 4].to_vec()).collect()
}

const LEFT: (usize, usize) = (0, W / 2);
const RIGHT: (usize, usize) = (W / 2, W);

#[test]
fn a_kept_program_changes_no_draw_after_it() {
    for mode in ["mode=auto", "mode=vertex", "mode=pixel"] {
        // The list is shaded (so a program was bound, and kept).
        assert_ne!(
            run("rect", true, mode, LEFT),
            run("rect", true, "mode=off", LEFT),
            "{mode}: the list is not shaded"
        );
        for case in ["rect", "list_unlit", "arrays_unlit"] {
            let stock = run(case, false, "mode=off", RIGHT);
            let after = run(case, true, mode, RIGHT);
            let diff = stock.chunks(4).zip(after.chunks(4)).filter(|(a, b)| a != b).count();
            assert_eq!(diff, 0, "{mode} {case}: {diff} pixels differ from stock after a shaded list");
        }
        for case in ["immediate", "translated"] {
            let alone = run(case, false, mode, RIGHT);
            let after = run(case, true, mode, RIGHT);
            let diff = alone.chunks(4).zip(after.chunks(4)).filter(|(a, b)| a != b).count();
            assert_eq!(diff, 0, "{mode} {case}: {diff} pixels differ from the same draw made first");
        }
    }
}
