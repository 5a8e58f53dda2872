//! Lum et al.'s lit pre-integration (thesis Sect. 3.3.3, `preint_lighting = "weighted"`):
//! each end of a slab lit with its own gradient, weighted by the back's share of the slab's
//! opacity (a second n x n table), on OOP, IOM and IOS against the f64 twin (which integrates
//! the share exactly); the centre blend in the twin fails the same comparison; the table is
//! planned and built only where it is used; what it buys against a converged lit render is
//! measured (printed) next to the centre blend.

mod common;
use common::*;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

/// The GPU reads both tables bilinearly at 256^2 where the twin integrates each slab and its
/// share exactly. Measured on lavapipe (Mesa 22.3.6), worst of the three techniques: RMSE
/// 4e-5 (covered 9e-5), max 0.0041; the centre blend in the twin: RMSE 2.1-2.3e-3, max 0.10,
/// 6.4-6.6% of the covered pixels over 2/255 (it differs most where slabs are opaque: few
/// samples, a dense TF). The bound is a fifth of tests/classification.rs's lit pre.
const PRE: Tolerance = Tolerance { rmse: 2e-4, max_abs: 0.02, pct_over: 0.5 };

fn scene(technique: &str, lighting: &str, samples: u32) -> Scene {
    scene_dense(technique, lighting, samples, 1.0)
}

fn scene_dense(technique: &str, lighting: &str, samples: u32, opacity: f64) -> Scene {
    let text = format!(
        "technique = \"{technique}\"\nclassification = \"pre\"\ntf = \"hydrogen\"\nsamples = {samples}\n\
         tf_opacity = {opacity}\n\
         preint_lighting = \"{lighting}\"\n[dataset]\nkind = \"hydrogen\"\nsize = 40\n\
         [viewport]\nwidth = 80\nheight = 80\n[camera]\nyaw = 35\npitch = 25\n[light]\nspecular = 0.6\n"
    );
    parse(&text, "preint lighting test", None, &[]).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn weighted_lighting_matches_the_twin_and_the_centre_blend_fails() {
    with_gpu(|ctx, sh| {
        for technique in ["ios", "oop", "iom"] {
            let s = scene_dense(technique, "weighted", 24, 3.0);
            check_against_reference(ctx, sh, &s, PRE, 0.1);
            let gpu = gpu_render(ctx, sh, &s, &Prepared::new(&s).unwrap());
            let centre = scene_dense(technique, "centre", 24, 3.0);
            let e = gpu.image.error(&reference(&centre, &Prepared::new(&centre).unwrap()), VISIBLE);
            eprintln!("{technique}: weighted GPU against the centre twin {e}");
            assert!(PRE.violations(&e).is_some(), "{technique}: the centre blend passed for weighted: {e}");
        }
    });
}

#[test]
fn the_weight_table_is_planned_only_where_it_is_used() {
    let names =
        |s: &Scene| -> Vec<String> { voltex::render::plan(s).resources.iter().map(|r| r.name.clone()).collect() };
    assert!(names(&scene("ios", "weighted", 48)).iter().any(|n| n == "pre-integration weights"));
    assert!(!names(&scene("ios", "centre", 48)).iter().any(|n| n == "pre-integration weights"));
    let mut unlit = scene("ios", "weighted", 48);
    unlit.lighting = false;
    assert!(!names(&unlit).iter().any(|n| n == "pre-integration weights"));
    assert!(Prepared::new(&unlit).unwrap().preint_weights.is_none());
}

/// What the weighted lighting buys: error of each against a converged lit post-classified
/// f64 render (the limit pre-integration converges to), at a few sample counts: both
/// converge toward it, and on this volume the weighted lighting is the closer at the low
/// counts (measured RMSE 2.3e-3 centre against 1.9e-3 weighted at 24 samples, 9.3e-4
/// against 8.0e-4 at 48, 6.5e-4 against 6.3e-4 at 96).
#[test]
fn error_against_a_converged_lit_render_next_to_the_centre_blend() {
    let conv = {
        let mut c = scene("ios", "centre", 1024);
        c.classification = voltex::scene::Classification::Post;
        c.accel.ert = 1.0;
        c
    };
    let truth = reference(&conv, &Prepared::new(&conv).unwrap());
    let mut last = [f64::INFINITY; 2];
    for samples in [24, 48, 96] {
        let mut row = [0.0; 2];
        for (k, mode) in ["centre", "weighted"].into_iter().enumerate() {
            let s = scene("ios", mode, samples);
            let e = reference(&s, &Prepared::new(&s).unwrap()).error(&truth, VISIBLE);
            row[k] = e.rmse;
        }
        eprintln!("{samples} samples: RMSE against converged lit post: centre {:.5}, weighted {:.5}", row[0], row[1]);
        assert!(
            row[0] < last[0] * 1.05 && row[1] < last[1] * 1.05,
            "no convergence at {samples}: {row:?} after {last:?}"
        );
        last = row;
    }
}
