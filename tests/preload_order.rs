//! celgl shares the process with other preloads. One that wraps a function the usual way,
//! dlsym(RTLD_NEXT, name), must get the next definition after itself even though celgl
//! exports its own dlsym: before, the answer was relative to celgl, so a preload loaded after
//! celgl got its own function back and recursed until the stack overflowed.
//!
//! Needs gcc and `cargo build --release`.

mod common;

use celgl_launcher::cc::compile_c;
use common::*;
use std::path::Path;
use std::process::Command;

#[test]
fn a_preload_after_celgl_gets_the_next_definition_from_rtld_next() {
    let dir = artifact_dir();
    let lib = dir.join("next_preload.so");
    let prog = dir.join("call_gettimeofday");
    let src = |f: &str| format!("{}/tests/programs/{f}", env!("CARGO_MANIFEST_DIR"));
    compile_c(Path::new(&src("next_preload.c")), &lib, &["-shared", "-fPIC"], &["dl"])
        .unwrap_or_else(|e| panic!("{e}"));
    compile_c(Path::new(&src("call_gettimeofday.c")), &prog, &[], &[]).unwrap_or_else(|e| panic!("{e}"));
    let shim = shim_path();
    for order in [format!("{}:{}", shim.display(), lib.display()), format!("{}:{}", lib.display(), shim.display())] {
        let o = Command::new(&prog).env("LD_PRELOAD", &order).env_remove("CELGL_CONFIG").output().expect("run");
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success() && out.contains("gettimeofday ok"),
            "LD_PRELOAD={order}: {:?}\n{out}{}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        );
    }
}
