//! `celgl demo`: the built-in offscreen scenes (the same legacy C program the tests use),
//! rendered by the stock driver and under celgl, written side by side.

use crate::image::{write_grid, Rgba};
use crate::{preload_env, shim_path};
use celgl_launcher::cc::compile_c;
use std::process::{Command, ExitCode};

const SCENE_C: &str = include_str!("../../../tests/scenes/scene.c");

/// Scenes shown, one row each.
const SCENES: &[&str] = &["sphere_dir", "colormat", "textured", "two_sided"];

pub fn demo(args: crate::cli::DemoArgs) -> Result<ExitCode, String> {
    let (out, size, sets) = (args.out, args.size as usize, &args.sets.set[..]);
    let shim = shim_path()?;
    let dir = tempfile::tempdir().map_err(|e| format!("cannot make a temporary folder: {e}"))?;
    let src = dir.path().join("scene.c");
    let bin = dir.path().join("scene");
    std::fs::write(&src, SCENE_C).map_err(|e| e.to_string())?;
    compile_c(&src, &bin, &["-O1"], &["OSMesa", "GLU", "m"])?;
    let mut columns: Vec<(String, Option<Vec<String>>)> =
        vec![("stock".into(), None), ("celgl".into(), Some(sets.to_vec()))];
    if sets.is_empty() {
        columns.push(("celgl three-tone".into(), Some(vec!["style=three-tone".into()])));
    }
    let mut grid = Vec::new();
    for scene in SCENES {
        let mut row = Vec::new();
        for (i, (_, cfg)) in columns.iter().enumerate() {
            let raw = dir.path().join(format!("{scene}-{i}.rgba"));
            let mut cmd = Command::new(&bin);
            cmd.arg(scene).arg(size.to_string()).arg(size.to_string()).arg(&raw);
            cmd.env_remove("LD_PRELOAD");
            if let Some(sets) = cfg {
                cmd.envs(preload_env(&[&shim], sets));
            }
            let st = cmd.status().map_err(|e| e.to_string())?;
            if !st.success() {
                return Err(format!("scene {scene} failed ({st})"));
            }
            row.push(Rgba::read_raw(&raw, size, size)?);
        }
        grid.push(row);
    }
    write_grid(&out, &grid)?;
    let names: Vec<&str> = columns.iter().map(|c| c.0.as_str()).collect();
    println!("wrote {} (rows: {}; columns: {})", out.display(), SCENES.join(", "), names.join(" | "));
    Ok(ExitCode::SUCCESS)
}
