//! `celgl demo`: the built-in offscreen scenes (the same legacy C program the tests use),
//! rendered by the stock driver and under celgl, written side by side.

use crate::image::{write_grid, Rgba};
use crate::{preload_env, shim_path};
use celgl_launcher::cc::compile_c;
use std::process::{Command, ExitCode};

const SCENE_C: &str = include_str!("../../../tests/scenes/scene.c");

/// The style gallery (`celgl demo --styles`, docs/images/styles/styles.png): the `lights`
/// scene's sphere under one directional light with a specular material, in each style;
/// (label, settings or None for stock, scene variables). Rows of [`GALLERY_COLUMNS`].
const GALLERY: &[GalleryCell] = &[
    ("stock", None, &[]),
    ("two-tone", Some(""), &[]),
    ("three-tone", Some("style=three-tone"), &[]),
    ("dark-comic", Some("style=dark-comic"), &[]),
    ("double-source", Some("style=double-source"), &[]),
    ("bands=4", Some("bands=4"), &[]),
    ("highlight", Some("highlight=1.3,highlight-threshold=0.85"), &[]),
    ("specular", Some("specular=on"), &[]),
    ("border", Some("border=0.15"), &[]),
    ("gooch", Some("style=gooch"), &[]),
    ("tints", Some("bands=3,tints=ffffff:ffb080:ffe0a0"), &[]),
    ("rim", Some("rim=0.35"), &[]),
    ("hatch", Some("hatch=on,bands=4"), &[]),
    ("hatch object", Some("hatch=on,bands=4,hatch-space=object"), &[]),
    ("no ambient, stock", None, &[("SCENE_TONE", "black")]),
    ("shadow=darker:0.4", Some("shadow=darker:0.4"), &[("SCENE_TONE", "black")]),
];

/// A gallery cell: its label, the settings (None: stock), the scene's variables.
type GalleryCell = (&'static str, Option<&'static str>, &'static [(&'static str, &'static str)]);

/// Cells per gallery row.
const GALLERY_COLUMNS: usize = 8;

/// `celgl demo --styles`.
fn gallery(bin: &std::path::Path, dir: &std::path::Path, out: &std::path::Path, size: usize) -> Result<(), String> {
    let shim = shim_path()?;
    let mut grid: Vec<Vec<Rgba>> = Vec::new();
    for (i, (label, set, env)) in GALLERY.iter().enumerate() {
        let raw = dir.join(format!("gallery-{i}.rgba"));
        let mut cmd = Command::new(bin);
        cmd.arg("lights").arg(size.to_string()).arg(size.to_string()).arg(&raw);
        cmd.env_remove("LD_PRELOAD").env_remove("CELGL_CONFIG").env_remove("CELGL_CONFIG_FILE");
        cmd.envs([("SCENE_LIGHTS", "dir"), ("SCENE_SPEC", "1")]).envs(env.iter().copied());
        if let Some(set) = set {
            cmd.envs(preload_env(&[&shim], &[set.to_string()]));
        }
        let st = cmd.status().map_err(|e| e.to_string())?;
        if !st.success() {
            return Err(format!("gallery cell {label} failed ({st})"));
        }
        if i % GALLERY_COLUMNS == 0 {
            grid.push(Vec::new());
        }
        grid.last_mut().expect("a row was pushed").push(Rgba::read_raw(&raw, size, size)?);
    }
    write_grid(out, &grid)?;
    let rows: Vec<String> =
        GALLERY.chunks(GALLERY_COLUMNS).map(|r| r.iter().map(|c| c.0).collect::<Vec<_>>().join(" | ")).collect();
    println!("wrote {} (rows: {})", out.display(), rows.join("; "));
    Ok(())
}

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
    if args.styles {
        gallery(&bin, dir.path(), &out, size)?;
        return Ok(ExitCode::SUCCESS);
    }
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
