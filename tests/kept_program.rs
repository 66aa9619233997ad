//! celgl keeps its toon program bound from one shaded draw to the next (binding costs the
//! driver more than a small draw). The kept program must never shade what comes after it
//! differently: every draw after a shaded display list comes out exactly as it does without
//! the list before it (tests/programs/kept.c: the list on the left half, the draw on the right).
//! For the draws celgl leaves alone (a glRectf it passes through, unlit lists and arrays) the
//! oracle is the stock driver's own output; for the ones it shades (an immediate-mode quad,
//! the list again after a glTranslatef) it is the same draw made first, with nothing kept.

mod common;

use common::{shim_path, test_program};
use std::path::PathBuf;
use std::process::Command;

const W: usize = 64;
const H: usize = 32;

fn program() -> PathBuf {
    test_program("kept", &["OSMesa", "m"])
}

/// The buffer's columns [x0, x1) of every row.
fn run(case: &str, first: bool, config: &str, cols: (usize, usize)) -> Vec<u8> {
    run_cleared(case, first, config, cols, false)
}

/// As `run`; with `clear`, glClear, glFlush, glFinish, glViewport, glScissor and glGetError come between
/// the list and the case (the calls that keep celgl's program bound).
fn run_cleared(case: &str, first: bool, config: &str, cols: (usize, usize), clear: bool) -> Vec<u8> {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "celgl-kept/{case}-{first}-{clear}-{}-{}.rgba",
        config.replace(['=', ','], "_"),
        std::process::id()
    ));
    let mut cmd = Command::new(program());
    if clear {
        cmd.env("KEPT_CLEAR", "1");
    }
    let st = cmd
        .args([case, if first { "1" } else { "0" }, out.to_str().unwrap()])
        .env("LD_PRELOAD", shim_path())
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
            for clear in [false, true] {
                let after = run_cleared(case, true, mode, RIGHT, clear);
                let diff = stock.chunks(4).zip(after.chunks(4)).filter(|(a, b)| a != b).count();
                assert_eq!(
                    diff, 0,
                    "{mode} {case} (clear {clear}): {diff} pixels differ from stock after a shaded list"
                );
            }
        }
        for case in ["immediate", "translated"] {
            let alone = run(case, false, mode, RIGHT);
            let after = run(case, true, mode, RIGHT);
            let diff = alone.chunks(4).zip(after.chunks(4)).filter(|(a, b)| a != b).count();
            assert_eq!(diff, 0, "{mode} {case}: {diff} pixels differ from the same draw made first");
        }
    }
}

/// mode=auto measures immediate-mode primitives: after a long one (600 vertices) the next goes
/// to the toon program, per vertex, and says so in the log. Its pixels are the seed's two band
/// colours, as the split one's: C_s = a_g a_m = 0.04 and C_i = C_s + d_m (GL's default ambient
/// terms; material diffuse (0.8, 0.4, 0.2), light diffuse 1).
#[test]
fn auto_gives_long_primitives_to_the_program_in_the_seeds_colours() {
    let px = long_strips("long");
    let to8 = |c: f64| (c * 255.0).round() as i32;
    let ci = [to8(0.84), to8(0.44), to8(0.24)];
    let (lit, shadow) = count_bands(&px, W / 2 + 3..W - 3, ci);
    assert!(lit > 20 && shadow > 20, "both bands: {lit} lit, {shadow} shadow");
}

/// The same, with a glMaterial halfway along each strip, between glBegin and glEnd. The split
/// first strip sees it, so the program draws the second with the material per vertex (the
/// lean variant, whose colours are those at glBegin, would keep the first diffuse all along):
/// left of the change the lit band is C_s + (0.8, 0.4, 0.2), right of it C_s + (0.2, 0.8, 0.4).
/// The change falls between x = 0.4985 and 0.5015 (pixel 47.9 to 48.05), so the columns 46 to 50
/// are left out.
#[test]
fn auto_long_primitives_follow_a_glmaterial_inside_them() {
    let px = long_strips("long_material");
    let to8 = |c: f64| (c * 255.0).round() as i32;
    let (lit, shadow) = count_bands(&px, W / 2 + 3..46, [to8(0.84), to8(0.44), to8(0.24)]);
    assert!(lit > 10 && shadow > 10, "left of the change, both bands: {lit} lit, {shadow} shadow");
    let (lit, shadow) = count_bands(&px, 51..W - 3, [to8(0.24), to8(0.84), to8(0.44)]);
    assert!(lit > 5 && shadow > 5, "right of the change, both bands: {lit} lit, {shadow} shadow");
}

/// Runs kept.c's CASE (two long strips) under mode=auto, checks the log says the first was split
/// and the second drawn by the program, and returns the frame.
fn long_strips(case: &str) -> Vec<u8> {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("celgl-kept/{case}-{}.rgba", std::process::id()));
    let run = Command::new(program())
        .args([case, "0", out.to_str().unwrap()])
        .env("LD_PRELOAD", shim_path())
        .env("CELGL_CONFIG", "mode=auto,log=stderr")
        .env("XDG_CONFIG_HOME", env!("CARGO_TARGET_TMPDIR"))
        .env_remove("CELGL_CONFIG_FILE")
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{log}");
    assert!(log.contains("split into bands") && log.contains("long immediate-mode primitives"), "{log}");
    let px = std::fs::read(&out).unwrap();
    let _ = std::fs::remove_file(&out);
    px
}

/// Counts the pixels of the columns `xs` (rows clear of the strips' ends) in the lit band `ci`
/// and the shadow band C_s = 0.04; any other colour fails.
fn count_bands(px: &[u8], xs: std::ops::Range<usize>, ci: [i32; 3]) -> (usize, usize) {
    let cs = [(0.04f64 * 255.0).round() as i32; 3];
    let near = |p: &[u8], c: [i32; 3]| p.iter().zip(c).all(|(&a, b)| (a as i32 - b).abs() <= 1);
    let (mut lit, mut shadow) = (0, 0);
    for y in 6..H - 6 {
        for x in xs.clone() {
            let p = &px[(y * W + x) * 4..(y * W + x) * 4 + 3];
            match () {
                _ if near(p, ci) => lit += 1,
                _ if near(p, cs) => shadow += 1,
                _ => panic!("pixel ({x}, {y}) = {p:?} is neither band colour {cs:?} nor {ci:?}"),
            }
        }
    }
    (lit, shadow)
}
