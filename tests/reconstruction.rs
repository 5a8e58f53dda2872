//! Reconstruction filters (thesis Sect. 2.2: nearest Eq 2.3, trilinear Eq 2.4, Mitchell-
//! Netravali tricubic Eq 2.5 and its B-spline from eight trilinear fetches) and gradient
//! estimators (Sect. 2.4.1: central Eq 2.9, Sobel-weighted 26-neighbour Eq 2.10, on the fly
//! from the reconstruction) on OOP, IOM and IOS against the f64 reference, which evaluates
//! the same kernels in f64.
//!
//! Tolerances, over premultiplied RGBA, bind over the frame and the covered pixels alike:
//! - post (lit): RMSE <= 5e-4, max <= 0.02, <= 0.1% of pixels over 2/255, as
//!   tests/ios_reference.rs (float32 vs f64 of the same kernels on a 16-bit volume; measured
//!   on this matrix: RMSE below 1e-5 and max below 1e-4 on every technique, filter and
//!   gradient);
//! - iso: `ISO_TOL` (a sample within float32 rounding of the iso-value may hit on one side
//!   and miss on the other; measured: no such pixel here);
//! - effects: `effect_tolerance` (hypertexture under nearest: RMSE 3e-4, max 0.012).
//!
//! Deliberate breaks must fail the same bounds: the reference with the wrong B and C, the
//! reference with central differences where the GPU has Sobel's, on-the-fly where the GPU
//! stores central differences.

mod common;
use common::*;
use proptest::prelude::*;
use voltex::scene::{file, GradientEstimator, Prepared, Reconstruction, Scene};
use voltex::volume::filter::{cubic_weights, mitchell_netravali};

const POST: Tolerance = Tolerance { rmse: 5e-4, max_abs: 0.02, pct_over: 0.1 };
const ISO: Tolerance = ISO_TOL;
/// Pre-integration: the 256^2 table read bilinearly against the exact slab integral.
const PRE: Tolerance = Tolerance { rmse: 1e-2, max_abs: 0.4, pct_over: 5.0 };

/// The filters: name, scene keys.
const FILTERS: &[(&str, &str)] = &[
    ("nearest", "reconstruction = \"nearest\""),
    ("trilinear", "reconstruction = \"trilinear\""),
    ("mitchell", "reconstruction = \"tricubic\""),
    ("bspline", "reconstruction = \"tricubic\"\ncubic_b = 1.0\ncubic_c = 0.0"),
];
const GRADIENTS: &[&str] = &["central", "sobel", "on-the-fly"];

/// The 64^2 BuckyBall at a rotated view (curvature everywhere, faces at every angle).
fn scene(technique: &str, class: &str, keys: &str) -> Scene {
    let text = format!(
        "technique = \"{technique}\"\nclassification = \"{class}\"\nsamples = 96\niso = 0.4\ntf = \"bucky\"\n\
         {keys}\n[dataset]\nkind = \"bucky\"\nsize = 32\n[viewport]\nwidth = 64\nheight = 64\n\
         [camera]\nyaw = 30\npitch = 20\n"
    );
    file::parse(&text, "reconstruction test", None, &[]).unwrap_or_else(|e| panic!("{e}"))
}

fn tolerance(class: &str) -> Tolerance {
    if class == "iso" {
        ISO
    } else {
        POST
    }
}

/// Every filter x gradient x {post, iso} on one technique against the reference.
fn every_filter_and_gradient(technique: &str) {
    with_gpu(|ctx, sh| {
        for (name, keys) in FILTERS {
            for g in GRADIENTS {
                for class in ["post", "iso"] {
                    let s = scene(technique, class, &format!("{keys}\ngradient = \"{g}\""));
                    eprint!("{technique} {name} {g} {class}: ");
                    check_against_reference(ctx, sh, &s, tolerance(class), 0.05);
                }
            }
        }
    });
}

#[test]
fn ios_every_filter_and_gradient_matches_the_reference() {
    every_filter_and_gradient("ios");
}

#[test]
fn oop_every_filter_and_gradient_matches_the_reference() {
    every_filter_and_gradient("oop");
}

#[test]
fn iom_every_filter_and_gradient_matches_the_reference() {
    every_filter_and_gradient("iom");
}

/// The slab classifications on IOS (pre-integrated, multi-iso) with each filter, on the fly:
/// the gradient between two samples is computed where the slab is lit.
#[test]
fn ios_slabs_with_tricubic_and_on_the_fly_match_the_reference() {
    with_gpu(|ctx, sh| {
        for (name, keys) in &FILTERS[2..] {
            for (class, tol) in [("pre", PRE), ("multi-iso", ISO)] {
                let extra = "[[isos]]\nvalue = 0.4\nfront = [0.8, 0.8, 0.8]\nopacity = 0.7";
                let s = scene("ios", class, &format!("{keys}\ngradient = \"on-the-fly\"\n{extra}"));
                eprint!("ios {name} on-the-fly {class}: ");
                check_against_reference(ctx, sh, &s, tol, 0.05);
            }
        }
    });
}

/// GPU render of `gpu` against the reference render of `reference` on `prep`: the error,
/// which a deliberate break must put outside `tol`.
fn broken(gpu: &Scene, reference: &Scene, prep: &Prepared, tol: Tolerance) -> String {
    with_gpu(|ctx, sh| {
        let img = gpu_render(ctx, sh, gpu, &Prepared::new(gpu).unwrap()).image;
        let r = common::reference(reference, prep);
        let err = img.error(&r, VISIBLE);
        eprintln!("break: {err}");
        tol.violations(&err).unwrap_or_else(|| panic!("the deliberate break passed: {err}"))
    })
}

#[test]
fn wrong_b_and_c_fail() {
    for class in ["post", "iso"] {
        let s = scene("ios", class, "reconstruction = \"tricubic\"");
        // Catmull-Rom (B = 0, C = 0.5) in the reference where the GPU has B = C = 1/3.
        let wrong = Scene { cubic_b: 0.0, cubic_c: 0.5, ..s.clone() };
        let v = broken(&s, &wrong, &Prepared::new(&wrong).unwrap(), tolerance(class));
        eprintln!("{class}: {v}");
    }
}

#[test]
fn central_in_place_of_sobel_fails() {
    for class in ["post", "iso"] {
        let s = scene("ios", class, "gradient = \"sobel\"");
        let central = Scene { gradient: GradientEstimator::Central, ..s.clone() };
        // The reference lights with central differences where the GPU has Sobel's.
        let v = broken(&s, &s, &Prepared::new(&central).unwrap(), tolerance(class));
        eprintln!("{class}: {v}");
    }
}

#[test]
fn on_the_fly_in_place_of_stored_fails() {
    let s = scene("ios", "iso", "gradient = \"central\"");
    let otf = Scene { gradient: GradientEstimator::OnTheFly, ..s.clone() };
    broken(&s, &otf, &Prepared::new(&otf).unwrap(), ISO);
}

#[test]
fn trilinear_in_place_of_tricubic_fails() {
    let s = scene("ios", "post", "reconstruction = \"tricubic\"");
    let tri = Scene { reconstruction: Reconstruction::Trilinear, ..s.clone() };
    broken(&s, &tri, &Prepared::new(&tri).unwrap(), POST);
}

/// On the fly no gradient is stored: the volume texture is the scalar channel only (a quarter
/// of the RGBA layout's memory), and the shaders compute the gradient.
#[test]
fn on_the_fly_allocates_no_gradient_texture() {
    with_gpu(|ctx, sh| {
        for technique in ["ios", "oop", "iom"] {
            // Interleaved: auto would give IOS iso a gradient texture of its own.
            let stored = scene(technique, "iso", "gradient = \"central\"\ngradient_storage = \"interleaved\"");
            let otf = scene(technique, "iso", "gradient = \"on-the-fly\"");
            assert!(Prepared::new(&otf).unwrap().normals.is_none(), "no gradient is computed on the CPU");
            let (rs, _) = built(ctx, sh, &stored);
            let (ro, _) = built(ctx, sh, &otf);
            let volume = |r: &[voltex::render::Resource]| {
                r.iter().find(|x| x.name == "volume").cloned().unwrap_or_else(|| panic!("no volume in {r:?}"))
            };
            let (vs, vo) = (volume(&rs), volume(&ro));
            eprintln!("{technique}: stored {} {} B, on the fly {} {} B", vs.kind, vs.bytes, vo.kind, vo.bytes);
            assert!(vs.kind.contains("R16G16B16A16_UNORM") && vo.kind.contains("R16_UNORM"), "{vs:?} {vo:?}");
            assert_eq!(vo.bytes * 4, vs.bytes);
            assert!(rs.iter().chain(&ro).filter(|x| x.name.contains("gradient")).count() == 0);
            let plan = voltex::render::plan(&otf);
            assert!(
                plan.variants.iter().any(|v| v.defines.get("GRADIENT_ON_THE_FLY").map(String::as_str) == Some("1")),
                "the shaders compute the gradient: {:?}",
                plan.variants
            );
        }
    });
}

#[test]
fn bad_keys_name_the_key_and_the_fix() {
    for (keys, key) in [
        ("reconstruction = \"tricubic\"\ncubic_b = 1.5", "cubic_b"),
        ("reconstruction = \"tricubic\"\ncubic_c = -0.1", "cubic_c"),
        ("reconstruction = \"tricubic\"\n[accel]\nskipping = \"tf\"", "accel.skipping"),
    ] {
        let text = format!("{keys}\n");
        let e = file::parse(&text, "t", None, &[]).expect_err(keys);
        assert_eq!(e.key.as_deref(), Some(key), "{e}");
        eprintln!("{e}");
    }
    // An unknown filter or estimator: the line, and the values there are.
    for (text, expected) in [("reconstruction = \"cubic\"\n", "`tricubic`"), ("gradient = \"sobol\"\n", "`on-the-fly`")]
    {
        let m = file::parse(text, "t", None, &[]).expect_err(text).to_string();
        assert!(m.starts_with("t:1:") && m.contains(expected), "{m}");
        eprintln!("{m}");
    }
}

proptest! {
    /// Mitchell-Netravali's weights sum to 1 for every B, C and fraction (a partition of
    /// unity: a constant is reconstructed exactly), and the B-spline's are non-negative (so
    /// the eight-fetch evaluation is exact).
    #[test]
    fn cubic_weights_sum_to_one_and_bspline_is_non_negative(b in 0.0f64..=1.0, c in 0.0f64..=1.0, f in 0.0f64..1.0) {
        let w = cubic_weights(b, c, f);
        prop_assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{w:?}");
        let s = cubic_weights(1.0, 0.0, f);
        prop_assert!(s.iter().all(|x| *x >= 0.0), "{s:?}");
        // The kernel is continuous at |t| = 1 and vanishes at 2.
        prop_assert!((mitchell_netravali(b, c, 1.0 - 1e-9) - mitchell_netravali(b, c, 1.0 + 1e-9)).abs() < 1e-7);
        prop_assert!(mitchell_netravali(b, c, 2.0 - 1e-12).abs() < 1e-9);
    }
}

/// An effect that re-reads the volume (hypertexture's density stage reads the distance field
/// through `dist_field`) reads it through the scene's filter, as its twin does: each filter
/// on IOS, its soft region post-classified and pre-integrated, against the reference.
#[test]
fn hypertexture_reads_the_volume_through_the_filter() {
    with_gpu(|ctx, sh| {
        for (name, keys) in FILTERS {
            for class in ["post", "pre"] {
                let text = format!(
                    "technique = \"ios\"\nclassification = \"{class}\"\nsamples = 96\ntf = \"fire\"\niso = 0.5\n{keys}\n\
                     gradient = \"on-the-fly\"\n[dataset]\nkind = \"sphere-dist\"\nsize = 40\ninvert = true\n\
                     [viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 30\npitch = 20\n\
                     [[effects]]\nkind = \"hypertexture\"\ndmf = \"fireball\"\nr_i = 0.59\nr_o = 0.45\nfrequency = 6.0\n"
                );
                let s = file::parse(&text, "hypertexture", None, &[]).unwrap_or_else(|e| panic!("{e}"));
                eprint!("ios {name} hypertexture {class}: ");
                check_against_reference(ctx, sh, &s, effect_tolerance(class), 0.05);
            }
        }
    });
}
