//! OOP (view-aligned proxy slices, hardware back-to-front blending) against the f64
//! reference, which samples at the same slice planes.
//!
//! Tolerances depend on the blend target:
//! - rgba32f: RMSE <= 5e-4, max <= 0.02, <= 0.1% of pixels over 2/255 (measured 1e-5);
//! - rgba16f: RMSE <= 0.01, max <= 0.1 (measured 3.4e-3, 0.035 at 256 slices);
//! - rgba8: RMSE <= 0.05, max <= 0.3 (measured 0.019, 0.17), and its quantisation must
//!   show: RMSE >= 2e-3.
//!   Iso and multi-iso use the iso tolerance (whole silhouette pixels may flip).

mod common;
use common::*;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

const F32: Tolerance = Tolerance { rmse: 5e-4, max_abs: 0.02, pct_over: 0.1 };
const F16: Tolerance = Tolerance { rmse: 0.01, max_abs: 0.1, pct_over: 100.0 };
const U8: Tolerance = Tolerance { rmse: 0.05, max_abs: 0.3, pct_over: 100.0 };

fn scene(set: &[&str]) -> Scene {
    let text = "technique = \"oop\"\nsamples = 128\n[dataset]\nkind = \"hydrogen\"\nsize = 40\n[viewport]\nwidth = 80\nheight = 80\n[[isos]]\nvalue = 0.3\nfront = [1.0, 0.3, 0.2]\nback = [0.2, 0.3, 1.0]\nopacity = 0.4\n[[isos]]\nvalue = 0.6\nfront = [0.9, 0.9, 0.7]\n";
    let mut o: Vec<String> = vec!["camera.yaw=30".into(), "camera.pitch=20".into(), "iso=0.4".into()];
    o.extend(set.iter().map(|s| s.to_string()));
    parse(text, "test", None, &o).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn every_classification_at_float32_blending() {
    with_gpu(|ctx, sh| {
        for (class, lit) in [("post", false), ("post", true), ("pre", false), ("pre", true)] {
            let s = scene(&[&format!("classification={class}"), &format!("lighting={lit}")]);
            check_against_reference(ctx, sh, &s, F32, 0.1);
        }
        for class in ["iso", "multi-iso"] {
            check_against_reference(ctx, sh, &scene(&[&format!("classification={class}")]), ISO_TOL, 0.05);
        }
    });
}

#[test]
fn blend_precision_tolerances_and_8_bit_quantisation_shows() {
    with_gpu(|ctx, sh| {
        let e8 = check_against_reference(ctx, sh, &scene(&["precision=rgba8"]), U8, 0.1);
        check_against_reference(ctx, sh, &scene(&["precision=rgba16f"]), F16, 0.1);
        assert!(e8.rmse >= 2e-3, "8-bit blending must show its quantisation: {e8}");
    });
}

/// Several hundred low-opacity slices (about 0.01 each) into each target: the banding error
/// against the reference orders 8-bit > 16F > 32F.
#[test]
fn many_faint_slices_order_the_blend_formats() {
    let dir = std::env::temp_dir().join(format!("voltex-oop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // Opacity 0.061 per voxel; at 400 samples across 16 voxels (ratio 0.16) each slice
    // blends 1 - 0.939^0.16 = 0.0100.
    std::fs::write(dir.join("faint.tf"), "0 0.9 0.8 0.7 0.061\n1 0.9 0.8 0.7 0.061\n").unwrap();
    let text = format!(
        "technique = \"oop\"\nsamples = 400\nlighting = false\ntf = \"{}\"\n[dataset]\nkind = \"steps\"\ndims = [16, 16, 16]\nlevels = 1\n[viewport]\nwidth = 64\nheight = 64\n",
        dir.join("faint.tf").display()
    );
    with_gpu(|ctx, sh| {
        let mut errors = Vec::new();
        for p in ["rgba8", "rgba16f", "rgba32f"] {
            let s = parse(&text, "faint", None, &[format!("precision={p}")]).unwrap();
            let prep = Prepared::new(&s).unwrap();
            let g = gpu_render(ctx, sh, &s, &prep);
            let e = g.image.error(&reference(&s, &prep), VISIBLE);
            eprintln!("{p}: {e}");
            errors.push(e.rmse);
        }
        assert!(errors[0] > errors[1] && errors[1] > errors[2], "8-bit > 16F > 32F expected: {errors:?}");
        // Measured RMSE 0.144 (8-bit), 0.017 (16F), 2.5e-4 (32F: float32 shader arithmetic
        // over 400 slices).
        assert!(errors[2] < 1e-3, "32F must be near exact: {errors:?}");
    });
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn rotations_show_no_gaps_between_slices() {
    with_gpu(|ctx, sh| {
        for yaw in [30, 45, 60] {
            let s = scene(&[&format!("camera.yaw={yaw}"), &format!("camera.pitch={}", yaw / 2), "lighting=false"]);
            check_against_reference(ctx, sh, &s, F32, 0.1);
        }
    });
}

/// CPU polygons, hardware clip planes and no clipping render the same image; clipping
/// saves fragments (pipeline statistics), as the thesis's 75% oversize predicts.
#[test]
fn clip_modes_agree_and_clipping_saves_fragments() {
    with_gpu(|ctx, sh| {
        let mut frags = Vec::new();
        let mut images = Vec::new();
        for clip in ["cpu", "planes", "none"] {
            let s = scene(&[&format!("oop.clip={clip}"), "lighting=false"]);
            let prep = Prepared::new(&s).unwrap();
            let f = gpu_render(ctx, sh, &s, &prep);
            let e = f.image.error(&reference(&s, &prep), VISIBLE);
            assert!(e.rmse <= F32.rmse && e.max_abs <= F32.max_abs, "{clip}: {e}");
            frags.push(f.passes[0].fragment_invocations.expect("pipeline statistics"));
            images.push(f.image);
        }
        eprintln!("fragment invocations: cpu {}, planes {}, none {}", frags[0], frags[1], frags[2]);
        assert!(frags[2] as f64 > 2.0 * frags[0] as f64, "unclipped slices must cost far more fragments");
        assert!((frags[1] as f64) < 1.2 * frags[0] as f64, "hardware clip planes clip like the CPU");
    });
}

/// Fig 3.25 (conditional discard) and Fig 3.26 (alpha test) give the same image.
#[test]
fn iso_discard_and_alpha_test_agree() {
    with_gpu(|ctx, sh| {
        let a = scene(&["classification=iso", "oop.iso_test=discard"]);
        let b = scene(&["classification=iso", "oop.iso_test=alpha"]);
        let prep = Prepared::new(&a).unwrap();
        let (ia, ib) = (gpu_render(ctx, sh, &a, &prep).image, gpu_render(ctx, sh, &b, &prep).image);
        let e = ia.error(&ib, VISIBLE);
        assert!(e.max_abs < 1e-6, "{e}");
        check_against_reference(ctx, sh, &b, ISO_TOL, 0.05);
    });
}

#[test]
fn perspective_slices_match_the_reference_at_the_same_planes() {
    with_gpu(|ctx, sh| {
        let s = scene(&["camera.projection=perspective", "lighting=false"]);
        check_against_reference(ctx, sh, &s, F32, 0.1);
    });
}
