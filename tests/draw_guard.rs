//! celgl never crashes its host where the stock driver does not (issue 8, item 3):
//! tests/programs/range_indices.c makes lit glDrawRangeElements calls whose indices fall outside
//! [start, end] and past the arrays. Stock llvmpipe survives them; under celgl, in every mode,
//! the program must end the same way (exit status, no signal, same output).
//!
//! Needs gcc, libosmesa6-dev, and `cargo build --release`.

mod common;

use common::*;
use std::os::unix::process::ExitStatusExt;
use std::process::{Command, Output};

fn program() -> std::path::PathBuf {
    test_program("range_indices", &["OSMesa", "m"])
}

fn run(args: &[&str], config: Option<&str>) -> Output {
    let mut cmd = Command::new(program());
    cmd.args(args).env_remove("LD_PRELOAD").env_remove("CELGL_CONFIG").env_remove("CELGL_CONFIG_FILE");
    if let Some(c) = config {
        cmd.env("LD_PRELOAD", shim_path()).env("CELGL_CONFIG", format!("{c},log=stderr"));
    }
    cmd.output().expect("run range_indices")
}

fn ends_as_stock(args: &[&str]) {
    let stock = run(args, None);
    assert!(
        stock.status.success() && stock.stdout.ends_with(b"done\n"),
        "{args:?}: the stock run must survive for the test to mean anything: {}",
        stock.status
    );
    let mut bad = Vec::new();
    for mode in ["mode=auto", "mode=vertex", "mode=split", "mode=pixel"] {
        let o = run(args, Some(mode));
        if o.status.code() != stock.status.code() || o.status.signal().is_some() || o.stdout != stock.stdout {
            bad.push(format!("{mode}: {}\n{}", o.status, String::from_utf8_lossy(&o.stderr)));
        }
    }
    assert!(bad.is_empty(), "{args:?} ends differently from stock:\n{}", bad.join("\n"));
}

/// Positions and normals in a VBO, indices in an element buffer, an index past [start, end]
/// and past the four vertices.
#[test]
fn range_elements_from_buffers_with_indices_outside_the_range() {
    ends_as_stock(&["vbo"]);
    ends_as_stock(&["vbo", "lit_first"]);
}

/// Client arrays and client indices, an index past [start, end].
#[test]
fn range_elements_from_client_arrays_with_indices_outside_the_range() {
    ends_as_stock(&["client"]);
    ends_as_stock(&["client", "lit_first"]);
}

/// glDrawElements with indices past the VBO (no range to disagree with).
#[test]
fn elements_with_indices_past_the_buffer() {
    ends_as_stock(&["elements"]);
    ends_as_stock(&["elements", "lit_first"]);
}
