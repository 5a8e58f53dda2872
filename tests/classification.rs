//! Pre-integrated and interpolated multi-iso classification on the GPU (IOS) against the
//! f64 reference, which integrates every slab exactly (Eq 3.5) and finds exact crossings
//! (Eq 3.7) instead of using the 256^2 tables.
//!
//! Tolerances (a spiky TF gets its own, wider bound, stated where it is used):
//! - pre: the GPU reads a 256^2 table bilinearly, the reference integrates each slab at its
//!   exact scalars: RMSE <= 1e-3, max <= 0.05, <= 0.5% of pixels over 2/255 (measured RMSE
//!   1e-5 on the hydrogen TF);
//! - multi-iso: with `multi_iso = "exact"` (the default) crossings are exact and the error is
//!   float32 rounding; with `"table"` the weight table is read with nearest filtering, so a
//!   slab whose scalars lie within half a table cell of an iso-value may be classified on
//!   the other side and those pixels differ entirely. Both: RMSE <= 0.01, <= 1% over 2/255.

mod common;
use common::*;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

const PRE: Tolerance = Tolerance { rmse: 1e-3, max_abs: 0.05, pct_over: 0.5 };
const INT: Tolerance = Tolerance { rmse: 0.01, max_abs: f64::INFINITY, pct_over: 1.0 };

/// A small scene: `top` holds top-level keys, `tables` TOML tables; `set` overrides (for
/// keys the base already has: samples, camera).
fn scene_with(top: &str, tables: &str, set: &[&str]) -> Scene {
    let text =
        format!("{top}\n[dataset]\nkind = \"hydrogen\"\nsize = 40\n[viewport]\nwidth = 80\nheight = 80\n{tables}");
    let mut o: Vec<String> = vec!["samples=96".into(), "camera.yaw=35".into(), "camera.pitch=25".into()];
    o.extend(set.iter().map(|x| x.to_string()));
    parse(&text, "test", None, &o).unwrap_or_else(|e| panic!("{e}"))
}

fn scene(top: &str, tables: &str) -> Scene {
    scene_with(top, tables, &[])
}

#[test]
fn pre_integrated_unlit_and_lit_match_the_exact_slab_integral() {
    with_gpu(|ctx, sh| {
        for lit in [false, true] {
            let s = scene(&format!("classification = \"pre\"\ntf = \"hydrogen\"\nlighting = {lit}"), "");
            check_against_reference(ctx, sh, &s, PRE, 0.1);
        }
    });
}

#[test]
fn pre_integrated_spiky_tf_perspective_every_builder() {
    with_gpu(|ctx, sh| {
        for builder in ["brute", "engel", "lum"] {
            let s = scene_with(
                &format!("classification = \"pre\"\ntf = \"spiky\"\nlighting = false\npreintegration = \"{builder}\""),
                "",
                &["camera.projection=perspective", "camera.yaw=-20", "camera.pitch=10"],
            );
            // The reference is the exact integral, so Engel's colour approximation shows
            // here too; the bound is the same for all three builders.
            // (measured RMSE 2.1e-3 over the frame, 6.5e-3 over the 697 covered pixels; 1.4%
            // of the frame's pixels but 12.5% of the covered ones over 2/255: the spikes are
            // narrower than the table's bilinear footprint. The frame-wide 2.5% bound this
            // test had hid that an eighth of the object is visibly off.)
            check_against_reference(ctx, sh, &s, Tolerance { rmse: 8e-3, max_abs: 0.15, pct_over: 15.0 }, 0.02);
        }
    });
}

#[test]
fn multiple_semi_transparent_iso_surfaces_with_front_and_back_colours() {
    with_gpu(|ctx, sh| {
        let s = scene(
            "classification = \"multi-iso\"",
            "[[isos]]\nvalue = 0.3\nfront = [1.0, 0.3, 0.2]\nback = [0.2, 0.3, 1.0]\nopacity = 0.4\n\
             [[isos]]\nvalue = 0.6\nfront = [0.9, 0.9, 0.7]\n",
        );
        check_against_reference(ctx, sh, &s, INT, 0.05);
    });
}

/// The thesis's table lookup (Fig 3.15), nearest-filtered: a slab within half a table cell
/// of an iso-value may be classified on its other side (tolerance INT above).
#[test]
fn multi_iso_with_the_thesis_tables() {
    with_gpu(|ctx, sh| {
        let s = scene(
            "classification = \"multi-iso\"\nmulti_iso = \"table\"",
            "[[isos]]\nvalue = 0.3\nfront = [1.0, 0.3, 0.2]\nback = [0.2, 0.3, 1.0]\nopacity = 0.4\n\
             [[isos]]\nvalue = 0.6\nfront = [0.9, 0.9, 0.7]\n",
        );
        check_against_reference(ctx, sh, &s, INT, 0.05);
    });
}

#[test]
fn single_opaque_interpolated_iso_surface() {
    with_gpu(|ctx, sh| {
        let s = scene_with(
            "classification = \"multi-iso\"",
            "[[isos]]\nvalue = 0.45\nfront = [0.8, 0.8, 0.6]\n",
            &["samples=48"],
        );
        check_against_reference(ctx, sh, &s, INT, 0.05);
    });
}

/// The interpolated iso-surface removes the staircase of the single-sample Iso at a low
/// sample count: against a converged (2048-sample) reference, Int's error is lower.
#[test]
fn interpolated_iso_beats_first_hit_iso_at_low_sample_counts() {
    with_gpu(|ctx, sh| {
        let base = "iso_color = [0.8, 0.8, 0.6]\niso = 0.45";
        let int = scene_with(
            &format!("classification = \"multi-iso\"\n{base}"),
            "[[isos]]\nvalue = 0.45\nfront = [0.8, 0.8, 0.6]\n",
            &["samples=48"],
        );
        let iso = scene_with(&format!("classification = \"iso\"\n{base}"), "", &["samples=48"]);
        let converged = Scene { samples: 2048, ..int.clone() };
        let truth = reference(&converged, &Prepared::new(&converged).unwrap());
        let e_int = gpu_render(ctx, sh, &int, &Prepared::new(&int).unwrap()).image.error(&truth, VISIBLE);
        let e_iso = gpu_render(ctx, sh, &iso, &Prepared::new(&iso).unwrap()).image.error(&truth, VISIBLE);
        eprintln!("48 samples vs converged: Int {e_int}; Iso {e_iso}");
        // Both miss grazing hits the converged render finds between samples (max error 1 at
        // a few silhouette pixels); the staircase shows in the share of visibly wrong pixels
        // (measured 0.5% for Int, 4.6% for Iso).
        assert!(e_int.rmse <= e_iso.rmse, "Int {e_int} vs Iso {e_iso}");
        assert!(e_int.pct_over < 0.3 * e_iso.pct_over, "Int {e_int} should clearly beat Iso {e_iso}");
    });
}

#[test]
fn tables_are_created_only_for_their_classification() {
    for (class, tables) in [
        ("post", vec!["transfer function"]),
        ("iso", vec![]),
        ("pre", vec!["pre-integration table"]),
        ("multi-iso", vec![]),
        ("multi-iso\"\nmulti_iso = \"table", vec!["iso weight table", "iso colour table"]),
    ] {
        let s = scene(&format!("classification = \"{class}\""), "[[isos]]\nvalue = 0.5\nfront = [1, 1, 1]\n");
        let plan = voltex::render::plan(&s);
        let names: Vec<&str> = plan
            .resources
            .iter()
            .map(|r| r.name.as_str())
            .filter(|n| n.contains("table") || n.contains("transfer"))
            .collect();
        assert_eq!(names, tables, "{class}");
    }
}

/// The pre-integration table size is a parameter, and it matters for a spiky TF: a 32^2
/// table is visibly worse than a 512^2 one against the exact slab integral.
#[test]
fn pre_integration_table_size_trades_accuracy() {
    with_gpu(|ctx, sh| {
        let mut errors = Vec::new();
        for n in [32, 512] {
            let s = scene_with(
                &format!("classification = \"pre\"\ntf = \"spiky\"\nlighting = false\npreint_size = {n}"),
                "",
                &[],
            );
            let prep = Prepared::new(&s).unwrap();
            let e = gpu_render(ctx, sh, &s, &prep).image.error(&reference(&s, &prep), VISIBLE);
            eprintln!("pre-integration table {n}^2: {e}");
            errors.push(e.rmse);
        }
        assert!(errors[0] > 2.0 * errors[1], "{errors:?}");
    });
}
