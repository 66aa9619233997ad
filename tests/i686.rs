//! 32-bit programs: the shim built for i686 (`cargo build --release --target
//! i686-unknown-linux-gnu -p celgl_shim -p celgl-sameseed`, done by scripts/test) shades a
//! 32-bit OSMesa program, and `celgl run` preloads the shim of the program's ELF class.
//!
//! The program is tests/programs/live.c built with -m32 (it prints the centre pixel of a lit
//! quad with L.n = 0.8 per frame, and raises SIGUSR1 between frames); the expectations are GL's
//! lighting for stock and the seed's lit colour for cel-shaded, as in tests/live.rs.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn live32() -> PathBuf {
    static BIN: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BIN.get_or_init(build_live32).clone()
}

fn build_live32() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("celgl-i686");
    std::fs::create_dir_all(&dir).unwrap();
    let bin = dir.join("live32");
    celgl_launcher::cc::compile_c(&root().join("tests/programs/live.c"), &bin, &["-O1", "-m32"], &[":libOSMesa.so.8"])
        .unwrap_or_else(|e| {
            panic!("{e}\n(32-bit builds need gcc-multilib and libosmesa6:i386: run scripts/setup-deps as root)")
        });
    bin
}

fn frames(out: &std::process::Output) -> Vec<[u8; 3]> {
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{:?}\n{s}\n{}", out.status, String::from_utf8_lossy(&out.stderr));
    s.lines()
        .filter_map(|l| {
            let v: Vec<u8> = l.strip_prefix("frame ")?.split(' ').skip(1).filter_map(|x| x.parse().ok()).collect();
            (v.len() == 3).then(|| [v[0], v[1], v[2]])
        })
        .collect()
}

fn near(px: [u8; 3], c: [f64; 3]) -> bool {
    px.iter().zip(c).all(|(&p, c)| (p as f64 - c * 255.0).abs() <= 1.0)
}

const LIT: [f64; 3] = [0.84, 0.44, 0.24];
const STOCK: [f64; 3] = [0.04 + 0.8 * 0.8, 0.04 + 0.8 * 0.4, 0.04 + 0.8 * 0.2];

fn command(bin: &Path) -> Command {
    let mut c = Command::new(bin);
    c.env("XDG_CONFIG_HOME", env!("CARGO_TARGET_TMPDIR")).env_remove("CELGL_CONFIG").env_remove("CELGL_CONFIG_FILE");
    c
}

#[test]
fn a_32_bit_program_is_shaded_by_the_32_bit_shim_through_celgl_run() {
    let shim32 = root().join("target/i686-unknown-linux-gnu/release/libcelgl_shim.so");
    assert!(shim32.exists(), "{} missing: scripts/test builds it", shim32.display());
    let bin = live32();
    // Stock: GL's lighting (one frame: without the shim, SIGUSR1 would end the program).
    let f = frames(&command(&bin).arg("once").output().unwrap());
    assert!(f.len() == 1 && near(f[0], STOCK), "stock {f:?}");
    // celgl run picks the 32-bit shim (the 64-bit one would be refused by the loader with an
    // error line, and the program would draw as stock); SIGUSR1 toggles there too.
    let celgl = root().join("target/release/celgl");
    let out = command(&celgl).arg("run").arg("--").arg(&bin).arg("signal").output().unwrap();
    let f = frames(&out);
    assert!(f.len() == 3 && near(f[0], LIT) && near(f[1], STOCK) && near(f[2], LIT), "celgl run {f:?}");
    assert!(out.stderr.is_empty(), "silent: {}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn celgl_run_says_what_to_build_when_the_32_bit_shim_is_missing() {
    let bin = live32();
    let celgl = root().join("target/release/celgl");
    let out = command(&celgl)
        .env("CELGL_SHIM32", "/nonexistent/libcelgl_shim.so")
        .args(["run", "--"])
        .arg(&bin)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains("32-bit") && err.contains("i686-unknown-linux-gnu"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}
