//! Display lists, vertex arrays, buffer objects, several contexts and threads
//! under celgl (tests/scenes/scene.c scenes list_*, *_sphere(s), two_*),
//! checked against the same independent toon model as tests/offscreen.rs.
//!
//! Every scene must pass in the default mode (auto: the program per vertex for lists and arrays) and in mode=pixel, and
//! the same check must fail clearly on the render with the feature switched
//! off (lists=off / arrays=off: drawn as stock), which shows it can fail.
//!
//! Needs gcc, libosmesa6-dev, libglu1-mesa-dev, and `cargo build --release`.

mod common;

use common::*;

const N: usize = 256;

/// Configurations the toon checks must pass under.
const PASSING: [&str; 2] = ["", "mode=pixel"];

fn run(scene: &str, config: &str) -> Image {
    render(scene, N, N, Some(config), &[]).image
}

fn label(scene: &str, config: &str) -> String {
    if config.is_empty() {
        scene.to_string()
    } else {
        format!("{scene}[{}]", config.replace(['=', ','], "_"))
    }
}

/// Passes with the default config and mode=pixel; fails with `off`.  Every
/// configuration is run and reported before the first failure is raised.
fn passes_and_fails(scene: &str, e: &Expectation, off: &str) {
    let mut failures = Vec::new();
    for cfg in PASSING {
        let img = run(scene, cfg);
        let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            check_expect(&label(scene, cfg), &img, e);
        }));
        if res.is_err() {
            failures.push(label(scene, cfg));
        }
    }
    let res = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        assert_check_fails(&label(scene, off), &run(scene, off), e);
    }));
    if res.is_err() {
        failures.push(format!("{} (negative control)", label(scene, off)));
    }
    assert!(failures.is_empty(), "failed: {failures:?} (see the messages above)");
}

// --- the harness: the new scenes' geometry, validated against stock GL --------

/// Every new scene, rendered stock, follows GL's own Gouraud lighting under
/// the expectation used below: the expectations (rotation, materials, colour
/// arrays, the second light) are right independently of celgl.
#[test]
fn stock_list_and_array_scenes_follow_gouraud_model() {
    let cases: Vec<(&str, Expectation)> = vec![
        ("list_rotated", expect_ellipsoid_rotated()),
        ("list_rotated_cae", expect_ellipsoid_rotated()),
        ("list_rotated_outside", expect_ellipsoid_rotated()),
        ("list_material", expect_list_material()),
        ("list_nested", expect_colormat()),
        ("arrays_sphere", expect_sphere([1.0, 1.0, 1.0, 0.0])),
        ("elements_sphere", expect_sphere([1.0, 1.0, 1.0, 0.0])),
        ("vbo_sphere", expect_sphere([1.0, 1.0, 1.0, 0.0])),
        ("interleaved_sphere", expect_sphere([1.0, 1.0, 1.0, 0.0])),
        ("colorarray_spheres", expect_colormat()),
    ];
    let mut bad = Vec::new();
    for (name, e) in cases {
        let img = render(name, N, N, None, &[]).image;
        let (ok, total) = gouraud_match(&img, &e, 3);
        eprintln!("[stock {name}] Gouraud model: {ok}/{total}");
        if total < 10000 || (ok as f64) < 0.98 * total as f64 {
            img.save_png(&artifact_dir().join(format!("stock_{name}.png")));
            bad.push(format!("{name}: {ok}/{total}"));
        }
    }
    for name in ["two_contexts", "two_threads"] {
        let (r, b) = render_multi(name, N, N, None, &[], &[".b"]);
        for (img, light, which) in [(&r.image, [1.0, 1.0, 1.0, 0.0], "a"), (&b[0], LIGHT_B, "b")] {
            let e = expect_sphere(light);
            let (ok, total) = gouraud_match(img, &e, 3);
            eprintln!("[stock {name}.{which}] Gouraud model: {ok}/{total}");
            if total < 10000 || (ok as f64) < 0.98 * total as f64 {
                img.save_png(&artifact_dir().join(format!("stock_{name}_{which}.png")));
                bad.push(format!("{name}.{which}: {ok}/{total}"));
            }
        }
    }
    assert!(bad.is_empty(), "stock scenes off the model: {bad:?}");
}

// --- display lists ----------------------------------------------------------------

/// A list compiled at one modelview, called at another (rotated 90 degrees
/// about z): shaded with the modelview, lights and normalize state of the
/// call.
#[test]
fn list_rotated() {
    passes_and_fails("list_rotated", &expect_ellipsoid_rotated(), "lists=off");
}

/// As list_rotated with GL_NORMALIZE enabled outside the list, before the
/// call (the list holds only the scale and the sphere).
#[test]
fn list_rotated_normalize_outside() {
    passes_and_fails("list_rotated_outside", &expect_ellipsoid_rotated(), "lists=off");
}

/// A list compiled in one context and called from another that shares its lists.
#[test]
fn list_shared_between_contexts() {
    passes_and_fails("list_shared", &expect_ellipsoid_rotated(), "lists=off");
}

/// GL_COMPILE_AND_EXECUTE: the execution while compiling is the frame.
#[test]
fn list_rotated_compile_and_execute() {
    passes_and_fails("list_rotated_cae", &expect_ellipsoid_rotated(), "lists=off");
}

/// glMaterialfv inside a list: each half shows its own two colours, and the
/// material current at the call does not show.
#[test]
fn list_material() {
    let e = expect_list_material();
    // The two halves' band colours are all distinct.
    assert_eq!(distinct_band_colours(&e), 4);
    passes_and_fails("list_material", &e, "lists=off");
}

/// Nested lists, glListBase + glCallLists(GL_UNSIGNED_BYTE), glColor and
/// glColorMaterial changes compiled into the lists (the colormat scene).
#[test]
fn list_nested() {
    passes_and_fails("list_nested", &expect_colormat(), "lists=off");
}

// --- vertex arrays and buffer objects ------------------------------------------------

#[test]
fn arrays_sphere() {
    passes_and_fails("arrays_sphere", &expect_sphere([1.0, 1.0, 1.0, 0.0]), "arrays=off");
}

/// glDrawElements (GL_UNSIGNED_INT) and glDrawRangeElements (GL_UNSIGNED_SHORT).
#[test]
fn elements_sphere() {
    passes_and_fails("elements_sphere", &expect_sphere([1.0, 1.0, 1.0, 0.0]), "arrays=off");
}

/// GL_ARRAY_BUFFER + GL_ELEMENT_ARRAY_BUFFER, pointers as offsets.
#[test]
fn vbo_sphere() {
    passes_and_fails("vbo_sphere", &expect_sphere([1.0, 1.0, 1.0, 0.0]), "arrays=off");
}

/// glInterleavedArrays(GL_N3F_V3F), GL_TRIANGLES and GL_QUAD_STRIP draws.
#[test]
fn interleaved_sphere() {
    passes_and_fails("interleaved_sphere", &expect_sphere([1.0, 1.0, 1.0, 0.0]), "arrays=off");
}

/// A colour array under glColorMaterial (AMBIENT_AND_DIFFUSE, then DIFFUSE).
#[test]
fn colorarray_spheres() {
    passes_and_fails("colorarray_spheres", &expect_colormat(), "arrays=off");
}

// --- several contexts and threads ---------------------------------------------------------

/// Checks image A against light (1,1,1,0) and image B against LIGHT_B, and
/// that each fails against the other's light (the lights are told apart).
fn check_pair(name: &str, cfg: &str, a: &Image, b: &Image) {
    let ea = expect_sphere([1.0, 1.0, 1.0, 0.0]);
    let eb = expect_sphere(LIGHT_B);
    let l = label(name, cfg);
    check_expect(&format!("{l}.a"), a, &ea);
    check_expect(&format!("{l}.b"), b, &eb);
    assert_check_fails(&format!("{l}.a_vs_light_b"), a, &eb);
    assert_check_fails(&format!("{l}.b_vs_light_a"), b, &ea);
}

/// Two OSMesa contexts used alternately, each with its own light: a list
/// compiled in A is called in A again after B drew with arrays; B's final
/// frame is immediate mode.
#[test]
fn two_contexts() {
    for cfg in PASSING {
        let (r, b) = render_multi("two_contexts", N, N, Some(cfg), &[], &[".b"]);
        check_pair("two_contexts", cfg, &r.image, &b[0]);
    }
    // A's final frame is a display list: lists=off makes it stock.
    let (r, _) = render_multi("two_contexts", N, N, Some("lists=off"), &[], &[".b"]);
    assert_check_fails("two_contexts[lists_off].a", &r.image, &expect_sphere([1.0, 1.0, 1.0, 0.0]));
}

/// Two threads, each with its own context current at the same time, drawing
/// immediate, list and array frames in step; the last frame is arrays.
#[test]
fn two_threads() {
    for cfg in PASSING {
        for round in 0..3 {
            let (r, b) = render_multi("two_threads", N, N, Some(cfg), &[], &[".b"]);
            check_pair(&format!("two_threads#{round}"), cfg, &r.image, &b[0]);
        }
    }
    let (r, b) = render_multi("two_threads", N, N, Some("arrays=off"), &[], &[".b"]);
    assert_check_fails("two_threads[arrays_off].a", &r.image, &expect_sphere([1.0, 1.0, 1.0, 0.0]));
    assert_check_fails("two_threads[arrays_off].b", &b[0], &expect_sphere(LIGHT_B));
}

/// A list that turns its light from directional to positional between two draws needs two
/// toon programs: a switch list between the draws gives each its own (issue 9, item 1), so each
/// half of the sphere has the seed's two bands under its own light: the left half under the
/// directional light (1,1,1,0), the right under the positional (2,0,2,1). (Before, the list
/// was drawn stock; before that, the right half was shaded with the directional program.)
#[test]
fn list_changing_a_light_kind_between_draws_shades_each_draw_with_its_light() {
    let stock = render("list_light_kind", N, N, None, &[]).image;
    for cfg in ["", "mode=pixel", "mode=vertex"] {
        let cel = run("list_light_kind", cfg);
        assert_ne!(cel.diff_count(&stock), 0, "{}: shaded", label("list_light_kind", cfg));
        for (light, j0, left) in [([1.0, 1.0, 1.0, 0.0], LON / 4, true), ([2.0, 0.0, 2.0, 1.0], 3 * LON / 4, false)] {
            let sample = move |u: f64, v: f64| {
                let mut s = sphere_sample_unit(u, v);
                if (u < 0.0) != left {
                    s.surf = None; // the other half
                }
                s.edge = s.edge.min(u.abs());
                s
            };
            let e = Expectation {
                lighting: values::std_lighting(light),
                materials: vec![values::STD_MATERIAL],
                sample: &sample,
                mesh: sphere_mesh(LAT, LON, j0, j0 + LON / 2, &|p| p, &|p| p),
                threshold: 0.5,
                eps: 0.005,
                edge_px: 1.5,
                texture: None,
                tol: 1,
            };
            let rep = check_toon(&cel, &e);
            let g = &rep.groups[0];
            let name = format!("{} left={left}", label("list_light_kind", cfg));
            rep.print(&name);
            assert!(rep.fraction() >= 0.995 && g.other == 0 && g.lit > 0, "{name}: not the toon bands of its light");
        }
    }
}

/// A thread that exits with a context current does not take celgl's model of that context
/// with it: drawn on the main thread afterwards, the context is shaded with the state the
/// thread set (issue 8, item 11). Before, the model died with the thread and the sphere was
/// shaded from default state (here: drawn stock, as the model thought lighting was off).
#[test]
fn a_context_outlives_the_thread_it_was_current_on() {
    let stock = render("thread_exit_current", N, N, None, &[]).image;
    assert_eq!(stock.diff_count(&render("sphere_dir", N, N, None, &[]).image), 0, "the scene itself is sphere_dir");
    for cfg in PASSING {
        let cel = run("thread_exit_current", cfg);
        let want = run("sphere_dir", cfg);
        let diff = cel.diff_count(&want);
        assert_eq!(diff, 0, "{}: {diff} pixels differ from sphere_dir under celgl", label("thread_exit_current", cfg));
        assert_ne!(cel.diff_count(&stock), 0, "{cfg}: shaded");
    }
}
