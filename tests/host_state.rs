//! The program's own GL state and objects are not disturbed by celgl (issue 8, items 4-10):
//! tests/programs/host_state.c draws lit geometry in ways that stress them and prints the GL
//! errors and the state it can query; under celgl, in every mode, it must print exactly what
//! it prints stock (the stock driver is the oracle).
//!
//! Needs gcc, libosmesa6-dev, and `cargo build --release`.

mod common;

use common::*;
use std::process::Command;

fn program() -> std::path::PathBuf {
    test_program("host_state", &["OSMesa", "m"])
}

fn run_env(bin: &std::path::Path, case: &str, config: Option<&str>, env: &[(&str, &str)]) -> String {
    // A hang is a failure too: coreutils' timeout ends the program (exit 124).
    let mut cmd = Command::new("timeout");
    cmd.arg("60")
        .arg(bin)
        .arg(case)
        .env_remove("LD_PRELOAD")
        .env_remove("CELGL_CONFIG")
        .env_remove("CELGL_CONFIG_FILE");
    if let Some(c) = config {
        cmd.env("LD_PRELOAD", shim_path()).env("CELGL_CONFIG", c);
    }
    cmd.envs(env.iter().copied());
    let o = cmd.output().expect("run host_state");
    assert!(o.status.success(), "{case} {config:?}: {}\n{}", o.status, String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn same_as_stock(case: &str) {
    same_as_stock_with(case, "", &[]);
}

/// `same_as_stock` with `extra` settings after each mode and `env` set for both runs.
fn same_as_stock_with(case: &str, extra: &str, env: &[(&str, &str)]) {
    same_as_stock_in(case, &["mode=auto", "mode=vertex", "mode=split", "mode=pixel"], extra, env);
}

/// `same_as_stock_with` in the modes given.
fn same_as_stock_in(case: &str, modes: &[&str], extra: &str, env: &[(&str, &str)]) {
    let bin = program();
    let stock = run_env(&bin, case, None, env);
    assert!(stock.lines().count() >= 3, "{case}: the program printed too little:\n{stock}");
    let mut bad = Vec::new();
    for mode in modes {
        let mode = format!("{mode}{extra}");
        let cel = run_env(&bin, case, Some(&mode), env);
        if cel != stock {
            bad.push(format!("{mode}:\n--- stock\n{stock}--- celgl\n{cel}"));
        }
    }
    assert!(bad.is_empty(), "{case} differs from stock:\n{}", bad.join("\n"));
}

/// Item 6: with the client-attribute stack full, lit draws add no GL_STACK_OVERFLOW and leave
/// the program's entries alone (celgl saves the client arrays it uses by queries).
#[test]
fn a_full_client_attribute_stack_is_left_alone() {
    same_as_stock("client_stack_full");
}

/// Item 5: after the program selected GL_TEXTURE15 once, lit draws add no GL_INVALID_ENUM.
#[test]
fn a_high_texture_unit_selected_once_adds_no_errors() {
    same_as_stock("high_unit");
}

/// A list whose second triangle, after a change of the shading state (celgl calls a switch
/// list there), gives its normals after its vertices: it compiles and draws as stock (Mesa 22.3
/// replays such a list through its loopback, whose glEndList follows every list the list calls;
/// celgl's switch lists were made only after the program's glEndList, so it followed a null
/// pointer; found by the shim_stream fuzz target). Before: the program died at glEndList.
#[test]
fn a_list_with_an_attribute_after_a_vertex_compiles_as_stock() {
    same_as_stock("late_attribute_in_list");
}

/// A list holding a glBegin of a mode GL rejects, then a state change and lit draws: celgl
/// puts no call of its switch lists into it (Mesa 22.3 crashes at glEndList on a glBegin of
/// an invalid mode followed by a call of a list not made yet; found by the shim_stream fuzz
/// target). Before: the program died at glEndList.
#[test]
fn a_list_with_an_invalid_glbegin_compiles_as_stock() {
    same_as_stock("invalid_begin_in_list");
}

/// In a core-profile context a glTexEnvi(GL_COMBINE4_NV) gives the program stock's error
/// (GL_INVALID_OPERATION): celgl asks whether the driver has the extension only where a
/// GL_EXTENSIONS string exists (before, its glGetString(GL_EXTENSIONS) made the first error
/// GL_INVALID_ENUM).
#[test]
fn a_core_context_sees_stock_errors_from_texture_environment_calls() {
    same_as_stock("core_combine4");
}

/// A GL_COMPILE_AND_EXECUTE list with a glBegin inside a glBegin, light switches and an array
/// draw inside the primitive, then lit draws: the program sees what stock gives it (errors,
/// pixels). The shape of an unreduced shim_stream fuzz crash (Mesa died at glEndList under
/// celgl, not stock); this reduction does not crash either way, and stays as a check.
#[test]
fn a_list_with_a_nested_glbegin_compiles_as_stock() {
    same_as_stock("nested_begin_in_list");
}

/// The active unit a program selects past the 32 the model keeps (a driver with more combined
/// units: a shader's unit), and one past the driver's last (GL_INVALID_ENUM, the unit stays): lit
/// draws put back the program's unit, and its binding there stays.
#[test]
fn a_unit_past_the_models_32_stays_the_programs() {
    same_as_stock("unit_beyond_32");
}

/// Item 7: the secondary colour survives lit draws, and no ramp texture stays bound on any unit.
#[test]
fn secondary_colour_and_spare_unit_bindings_survive_lit_draws() {
    same_as_stock("secondary_colour");
}

/// Item 4: texture names the program picks itself (1 and 2, without glGenTextures) after lit
/// list and array draws get the program's own textures: no GL_INVALID_OPERATION, the red
/// texture shows red, and glIsTexture answers as stock.
#[test]
fn texture_names_the_program_picks_are_its_own() {
    same_as_stock("own_texture_names");
}

/// Lit draws whose normals are in buffer objects, which celgl reads back on llvmpipe (issue
/// 10) by binding and mapping or copying them: the program's binding, its own mapping, the
/// buffers' contents and the errors it sees are as stock's.
/// glMaterialfv between the small primitives of a run celgl draws with its toon program is
/// kept from the driver while the run lasts (issue 10: Mesa would put it into every vertex
/// after it); the driver must still have the last one wherever the program can see it: a
/// query after the run and inside it, after glGetError and glClear, around glPushAttrib, after
/// a glMaterialiv that does reach it at once, and in a lit glRectf (drawn by fixed function).
/// Everything printed as stock, in every mode (tried: without the material given to the
/// driver at the query, auto prints the diffuse of before the run).
#[test]
fn materials_kept_from_the_driver_reach_it_before_it_is_asked() {
    same_as_stock("material_run");
}

/// The same run in an EGL program that calls eglReleaseThread after it and then makes the same
/// context current again (tests/programs/egl_release.c): the driver gives back the last
/// diffuse, as stock. Before celgl followed eglReleaseThread, it handed the kept material over
/// with no context current, and the context made current again looked unchanged to it: the
/// driver kept the diffuse of before the run (tried: 0.1 0.8 0.3 against 0.9 0.2 0.1).
#[test]
fn materials_kept_from_the_driver_survive_egl_release_thread() {
    let bin = test_program("egl_release", &["EGL", "GL"]);
    let run = |config: Option<&str>| {
        let mut cmd = Command::new("timeout");
        cmd.arg("60").arg(&bin).env_remove("LD_PRELOAD").env_remove("CELGL_CONFIG").env_remove("CELGL_CONFIG_FILE");
        if let Some(c) = config {
            cmd.env("LD_PRELOAD", shim_path()).env("CELGL_CONFIG", c);
        }
        let o = cmd.output().expect("run egl_release");
        assert!(o.status.success(), "{config:?}: {}\n{}", o.status, String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let stock = run(None);
    assert!(stock.contains("0.9000 0.2000 0.1000 1.0000"), "stock gives the last diffuse: {stock}");
    for mode in ["mode=auto", "mode=vertex", "mode=split", "mode=pixel"] {
        assert_eq!(run(Some(mode)), stock, "{mode}");
    }
}

#[test]
fn buffer_normals_read_leave_the_programs_buffers_alone() {
    same_as_stock("vbo_normals");
}

/// Item 10: calls GL rejects between glBegin and glEnd (glDisable, matrix calls, a query,
/// glGetError, a nested glBegin, glDrawArrays, glNewList) raise GL_INVALID_OPERATION and change
/// nothing under celgl either, and the primitive around them is still drawn.
#[test]
fn calls_rejected_between_begin_and_end_are_rejected_as_stock() {
    same_as_stock("begin_end");
    same_as_stock("begin_end_two_sided");
}

/// Item 10, the other way round: glCallList and glArrayElement are allowed between glBegin and
/// glEnd and make vertices celgl cannot record; they land in the primitive, as stock.
#[test]
fn vertices_from_a_list_or_an_array_element_join_the_primitive() {
    same_as_stock("begin_end_vertices");
}

/// Item 10's limit: a glBegin compiled into a list is not the driver being inside a primitive
/// once the list ends (GL ends both at glEndList): the lit sphere after such a list is shaded
/// exactly as without it.
#[test]
fn a_glbegin_compiled_without_its_glend_ends_with_the_list() {
    for mode in ["mode=auto", "mode=vertex", "mode=pixel"] {
        let plain = render("sphere_dir", 96, 96, Some(mode), &[]);
        let d = plain.image.diff_count(&render("begin_in_list", 96, 96, Some(mode), &[]).image);
        assert_eq!(d, 0, "{mode}: {d} pixels differ from sphere_dir");
    }
    let stock = render("begin_in_list", 96, 96, None, &[]);
    assert_eq!(stock.image.diff_count(&render("sphere_dir", 96, 96, None, &[]).image), 0, "stock draws sphere_dir");
}

/// Item 8: inside a GL_COMPILE_AND_EXECUTE list (which celgl compiles only and executes at
/// glEndList, shaded) glIsEnabled, glGet*v, glGetMaterialfv and glGetLightfv see the list's own
/// calls, as stock, and the list's triangle is drawn.
#[test]
fn queries_inside_a_compile_and_execute_list_see_its_calls() {
    same_as_stock("compile_and_execute");
}

/// The same for the texture state (issue 9): glGetTexEnv (the mode, GL_COMBINE4_NV's
/// parameters, the scales, values GL rejects), glGetTexGen, the active unit and its binding.
#[test]
fn texture_queries_inside_a_compile_and_execute_list_see_its_calls() {
    same_as_stock("compile_and_execute_texture");
}

/// Item 9: a glNewList GL refuses (inside another list, then of list 0, with a bad mode, or
/// between glBegin and glEnd) starts no list in celgl's model either: the lit sphere after it
/// is shaded exactly as without it, in every mode.
#[test]
fn a_refused_new_list_leaves_shading_on() {
    let mut bad = Vec::new();
    for mode in ["mode=auto", "mode=split", "mode=vertex", "mode=pixel"] {
        let plain = render("sphere_dir", 96, 96, Some(mode), &[]);
        for scene in ["failed_new_list_zero", "failed_new_list_mode", "failed_new_list_begin"] {
            let d = plain.image.diff_count(&render(scene, 96, 96, Some(mode), &[]).image);
            if d != 0 {
                bad.push(format!("{scene} {mode}: {d} pixels differ from sphere_dir"));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
    let stock = render("failed_new_list_zero", 96, 96, None, &[]);
    assert_eq!(stock.image.diff_count(&render("sphere_dir", 96, 96, None, &[]).image), 0, "stock draws sphere_dir");
}

/// A display list that calls itself (found by the shim_stream fuzz target, fuzz/regressions):
/// compiled with GL_COMPILE_AND_EXECUTE, and with no context current, it must finish as it does
/// stock (celgl walked 2^64 nested calls and hung).
#[test]
fn a_list_that_calls_itself_finishes_as_stock() {
    same_as_stock("self_calling_list");
}

/// The current normal and colour after a lit display list are the list's last ones, as stock,
/// with the toon program bound around the list (a guard: Mesa 22.3 was seen to keep the
/// normal set outside the list's glBegin when a program of the application's own is bound).
#[test]
fn current_attributes_after_a_lit_list_are_the_lists_last() {
    same_as_stock("current_after_list");
}

/// A glEndList between the glBegin and glEnd of a GL_COMPILE_AND_EXECUTE list is rejected as
/// stock rejects it (the glBegin was executed): GL_INVALID_OPERATION, and the list goes on
/// (piglit gl-1.0-beginend-coverage; before, celgl's compile-only list ended there).
#[test]
fn an_end_list_inside_a_compile_and_execute_primitive_is_rejected() {
    same_as_stock("end_list_inside_cae");
    same_as_stock("end_list_inside_cae_unlit");
}

/// Texture names the program picks itself after lit draws with every texture celgl makes
/// (ramps, the specular ramp, the rim light's cube map: GL 1.5, where the CPU ramp draws rim
/// and specular): glIsTexture answers as stock and each binds as a 2D texture without
/// GL_INVALID_OPERATION (a celgl cube map under the name would raise it).
#[test]
fn names_the_program_picks_are_never_celgl_textures() {
    same_as_stock("picked_names");
    let gl15 = [("MESA_GL_VERSION_OVERRIDE", "1.5")];
    same_as_stock_with("picked_names", ",rim=0.4", &gl15);
    same_as_stock_with("picked_names", ",specular=on", &gl15);
}

/// celgl's own colour calls (the CPU ramp's white for a per-material ramp, its band weights)
/// never reach the program's material through GL_COLOR_MATERIAL: after textured and untextured
/// lit primitives, a glColorMaterial(GL_AMBIENT) leaves the diffuse the program's colour made
/// it, as stock (GL 1.5: the CPU ramp draws the textured primitive; and with rim, the
/// untextured one too). Under split and auto the untextured primitive never reaches the
/// driver: Mesa takes a glColor into the material only at its next vertex flush (a glBegin
/// does one), under the colour-material mode of then, so celgl flushes it for the driver.
#[test]
fn celgl_colours_never_reach_the_material() {
    let gl15 = [("MESA_GL_VERSION_OVERRIDE", "1.5")];
    same_as_stock_with("color_material_mode", "", &gl15);
    same_as_stock_with("color_material_mode", ",rim=0.4", &gl15);
    same_as_stock("color_material_mode");
}

/// A bound texture deleted inside a GL_COMPILE_AND_EXECUTE list: the binding GL reverts to 0
/// is what the query inside the list answers (the model follows the deletion).
#[test]
fn a_texture_deleted_inside_a_list_is_unbound() {
    same_as_stock("delete_bound_in_list");
}
