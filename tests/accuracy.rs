//! Accuracy and stability, measured the way the benchmark measures them, against an exact
//! reference: a sphere of 8 x 16 and 32 x 64 bands under glOrtho at 256x256, light (1,1,1),
//! threshold 0.5. For every mode the share of surface pixels in the wrong band (against the
//! analytic band of the true surface at each pixel centre) must be within 10% of the floor
//! its interpolation allows (an f64 software rasterisation of the same tessellation), with no
//! pixel off the ramp and identical frames of a static scene; `mode=smooth` at most half of
//! the per-pixel floor on the 8x16 sphere and no more than it on the 32x64 one. `celgl bench --accuracy --check`
//! does the measuring; it fails when a target is missed.

use std::process::Command;

#[test]
fn every_mode_reaches_its_floor() {
    let out = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("celgl-accuracy");
    let o = Command::new(concat!(env!("CARGO_MANIFEST_DIR"), "/target/release/celgl"))
        .args(["bench", "--accuracy", "--check", "--out-dir"])
        .arg(&out)
        .env("CELGL_SHIM", concat!(env!("CARGO_MANIFEST_DIR"), "/target/release/libcelgl_shim.so"))
        .env_remove("LD_PRELOAD")
        .env_remove("CELGL_CONFIG")
        .output()
        .expect("run celgl bench");
    let text = String::from_utf8_lossy(&o.stdout);
    eprintln!("{text}{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "a mode missed its accuracy target:\n{text}");
    for mode in ["vertex", "pixel", "split", "auto", "smooth"] {
        assert_eq!(
            text.lines().filter(|l| l.contains(&format!(" {mode} ")) && l.ends_with(" ok")).count(),
            2,
            "{mode}"
        );
    }
}
