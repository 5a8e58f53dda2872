//! `gradient_storage = "separate"` (issue 21: fewer channels fetched per sample, gradients
//! only where a sample is visible): a single-channel scalar texture read at every sample and
//! the pre-computed normals in an RGBA texture of their own, read only where a sample is lit.
//! The stored values and the trilinear filter are the interleaved layout's, so where a sample
//! is lit at a fetch (post, iso) the image is the interleaved one's to float32 rounding on
//! every technique. A slab (pre-integration, lit at its centre) reads the gradient at the lit
//! point itself, where the interleaved layout blends its two ends' texels: a small, stated
//! difference, and the f64 twin does the same.
//!
//! `gradient_storage = "auto"` (the default) is separate for IOS first-hit iso alone, where
//! only the hit is lit, and interleaved everywhere else.
//!
//! Tolerances: post and iso, separate against interleaved RMSE <= 1e-5 and max <= 1e-3
//! (measured: 0 on lavapipe); pre RMSE <= 1e-3, max <= 0.02 (measured: RMSE 2.7e-4 to 3.6e-4);
//! against the reference, the bounds of tests/reconstruction.rs. A deliberate break (the
//! normal read without undoing the UNORM remap) fails them.

mod common;
use common::*;
use voltex::scene::{file, Prepared, Scene};

const POST: Tolerance = Tolerance { rmse: 5e-4, max_abs: 0.02, pct_over: 0.1 };
const PRE: Tolerance = Tolerance { rmse: 1e-2, max_abs: 0.4, pct_over: 5.0 };

/// The lit BuckyBall at a rotated view, 64^2.
fn scene(technique: &str, class: &str, keys: &str) -> Scene {
    let text = format!(
        "technique = \"{technique}\"\nclassification = \"{class}\"\nsamples = 96\niso = 0.4\ntf = \"bucky\"\n\
         lighting = true\n{keys}\n[dataset]\nkind = \"bucky\"\nsize = 32\n[viewport]\nwidth = 64\nheight = 64\n\
         [camera]\nyaw = 30\npitch = 20\n[light]\nspecular = 0.5\n"
    );
    file::parse(&text, "gradient storage test", None, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// The kind (type, extent, format) of the resource called `name`, if the renderer made one.
fn kind(rs: &[voltex::render::Resource], name: &str) -> Option<String> {
    rs.iter().find(|r| r.name == name).map(|r| r.kind.clone())
}

#[test]
fn separate_storage_draws_the_interleaved_image_on_every_technique() {
    with_gpu(|ctx, sh| {
        for technique in ["ios", "oop", "iom"] {
            for class in ["post", "iso", "pre"] {
                for precision in ["unorm16", "unorm8"] {
                    let keys = format!("volume_precision = \"{precision}\"");
                    let a = scene(technique, class, &format!("{keys}\ngradient_storage = \"interleaved\""));
                    let b = scene(technique, class, &format!("{keys}\ngradient_storage = \"separate\""));
                    assert!(!a.gradient_separate() && a.encoding().gradient, "{technique} {class}");
                    assert!(b.gradient_separate() && !b.encoding().gradient, "{technique} {class}");
                    let ia = gpu_render(ctx, sh, &a, &Prepared::new(&a).unwrap()).image;
                    let ib = gpu_render(ctx, sh, &b, &Prepared::new(&b).unwrap()).image;
                    assert!(ib.first_non_finite().is_none());
                    let e = ib.error(&ia, VISIBLE);
                    eprintln!("{technique} {class} {precision}: separate vs interleaved {e}");
                    let (rmse, max) = if class == "pre" { (1e-3, 0.02) } else { (1e-5, 1e-3) };
                    assert!(e.rmse <= rmse && e.max_abs <= max, "{technique} {class} {precision}: {e}");
                    assert!(ia.coverage() > 0.05, "the view must show the surface");
                }
                let s = scene(technique, class, "gradient_storage = \"separate\"");
                let tol = match class {
                    "iso" => ISO_TOL,
                    "pre" => PRE,
                    _ => POST,
                };
                check_against_reference(ctx, sh, &s, tol, 0.05);
            }
        }
    });
}

#[test]
fn the_volume_texture_holds_the_scalar_alone_and_the_gradient_its_own_texture() {
    with_gpu(|ctx, sh| {
        let (inter, _) = built(ctx, sh, &scene("ios", "post", ""));
        let (sep, fs) = built(ctx, sh, &scene("ios", "post", "gradient_storage = \"separate\""));
        assert!(kind(&inter, "volume").unwrap().contains("R16G16B16A16_UNORM"));
        assert!(kind(&inter, "gradient").is_none());
        assert!(kind(&sep, "volume").unwrap().ends_with("R16_UNORM"), "{:?}", kind(&sep, "volume"));
        assert!(kind(&sep, "gradient").unwrap().contains("R16G16B16A16_UNORM"));
        assert!(spirv_contains(&fs, "gradient_tex"), "the shader reads the gradient texture");
    });
}

#[test]
fn separate_storage_is_refused_with_other_filters_and_inert_without_a_stored_gradient() {
    for filter in ["nearest", "tricubic"] {
        let text = format!(
            "lighting = true\ngradient_storage = \"separate\"\nreconstruction = \"{filter}\"\n[dataset]\nkind = \"bucky\"\n"
        );
        let e = file::parse(&text, "t", None, &[]).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("gradient_storage"), "{e}");
        assert!(e.message.contains("reconstruction = \"trilinear\""), "{e}");
    }
    for keys in ["lighting = false", "lighting = true\ngradient = \"on-the-fly\""] {
        let text = format!("{keys}\ngradient_storage = \"separate\"\n[dataset]\nkind = \"bucky\"\n");
        let s = file::parse(&text, "t", None, &[]).unwrap();
        assert!(!s.gradient_separate());
        let inert = voltex::scene::inert::inert_keys(&s);
        assert!(inert.iter().any(|i| i.key == "gradient_storage"), "{keys}: {inert:?}");
    }
}

/// Auto resolves to separate for IOS first-hit iso with the trilinear filter and a stored
/// gradient, and to interleaved for every other technique, classification and filter; the
/// default IOS iso frame then allocates the scalar texture and the gradient's own, and draws
/// the interleaved image.
#[test]
fn auto_storage_is_separate_for_ios_first_hit_iso_alone() {
    for technique in ["ios", "oop", "iom"] {
        for class in ["post", "iso", "pre", "multi-iso"] {
            let keys = if class == "multi-iso" { "[[isos]]\nvalue = 0.4\nfront = [1.0, 0.5, 0.2]" } else { "" };
            let s = scene(technique, class, keys);
            assert_eq!(s.gradient_storage, voltex::scene::GradientStorage::Auto, "auto is the default");
            let want = technique == "ios" && class == "iso";
            assert_eq!(s.gradient_separate(), want, "{technique} {class}");
            assert_eq!(s.encoding().gradient, !want, "{technique} {class}: the volume texture's channels");
        }
    }
    // The study turns OOP and IOM scenes into IOS for their converged reference: they keep
    // their own (interleaved) texture, not the one auto would pick for IOS iso.
    for technique in ["oop", "iom"] {
        let c = voltex::study::sweep::converged_scene(&scene(technique, "iso", ""), 256, false);
        assert!(!c.gradient_separate() && c.encoding().gradient, "{technique}: converged scene");
    }
    for keys in ["reconstruction = \"nearest\"", "reconstruction = \"tricubic\"", "gradient = \"on-the-fly\""] {
        let s = scene("ios", "iso", keys);
        assert!(!s.gradient_separate(), "{keys}: separate is trilinear and stored only, and auto never refuses");
    }
    with_gpu(|ctx, sh| {
        let auto = scene("ios", "iso", "");
        let (rs, fs) = built(ctx, sh, &auto);
        assert!(kind(&rs, "volume").unwrap().ends_with("R16_UNORM"), "{:?}", kind(&rs, "volume"));
        assert!(kind(&rs, "gradient").unwrap().contains("R16G16B16A16_UNORM"), "{:?}", kind(&rs, "gradient"));
        assert!(spirv_contains(&fs, "gradient_tex"));
        let inter = scene("ios", "iso", "gradient_storage = \"interleaved\"");
        let ia = gpu_render(ctx, sh, &auto, &Prepared::new(&auto).unwrap()).image;
        let ib = gpu_render(ctx, sh, &inter, &Prepared::new(&inter).unwrap()).image;
        assert!(ia.first_non_finite().is_none());
        let e = ia.error(&ib, VISIBLE);
        eprintln!("ios iso: auto vs interleaved {e}");
        assert!(e.rmse <= 1e-5 && e.max_abs <= 1e-3 && ib.coverage() > 0.05, "{e}");
    });
}

/// `gradient_precision` is the separate gradient texture's own: auto stores a float32
/// volume's normals in RGBA16 UNORM beside the R32F scalar (and an 8- or 16-bit volume's at its
/// own precision), an explicit value takes that format; an interleaved gradient shares the
/// volume's texel, where the key is inert. The images: the float32 volume's first-hit iso (the
/// scalar unchanged, so the same hits) with 16-bit normals against float32 ones RMSE <= 1e-5
/// and max <= 1e-3 (a component off by at most 2^-16), and against the f64 reference within
/// the iso bounds; with 8-bit normals visibly further off (measured RMSE 6.5e-4, max 0.013,
/// 1.6% of the covered pixels over 2/255: outside the iso bounds against the reference, which
/// is what that choice costs; bound here at RMSE 2e-3, max 0.03). A deliberate break (the
/// 16-bit normal read without undoing the UNORM remap) fails the first bound.
#[test]
fn gradient_precision_is_the_separate_textures_own() {
    let f32_iso = |gp: &str| {
        let keys = if gp.is_empty() { String::new() } else { format!("gradient_precision = \"{gp}\"") };
        scene("ios", "iso", &format!("volume_precision = \"float32\"\n{keys}"))
    };
    use voltex::volume::texture::Precision;
    assert_eq!(f32_iso("").gradient_texture_precision(), Precision::Unorm16, "auto: at most 16 bits");
    assert_eq!(scene("ios", "iso", "volume_precision = \"unorm8\"").gradient_texture_precision(), Precision::Unorm8);
    assert_eq!(f32_iso("float32").gradient_texture_precision(), Precision::Float32);
    let inter = scene("ios", "post", "gradient_precision = \"unorm8\"");
    let inert = voltex::scene::inert::inert_keys(&inter);
    assert!(inert.iter().any(|i| i.key == "gradient_precision"), "interleaved: {inert:?}");
    assert!(!voltex::scene::inert::inert_keys(&f32_iso("unorm8")).iter().any(|i| i.key == "gradient_precision"));
    with_gpu(|ctx, sh| {
        for (gp, format) in
            [("", "R16G16B16A16_UNORM"), ("float32", "R32G32B32A32_SFLOAT"), ("unorm8", "R8G8B8A8_UNORM")]
        {
            let (rs, _) = built(ctx, sh, &f32_iso(gp));
            assert!(kind(&rs, "volume").unwrap().ends_with("R32_SFLOAT"), "{gp}: {:?}", kind(&rs, "volume"));
            assert!(kind(&rs, "gradient").unwrap().ends_with(format), "{gp}: {:?}", kind(&rs, "gradient"));
        }
        let render = |s: &Scene| gpu_render(ctx, sh, s, &Prepared::new(s).unwrap()).image;
        let full = render(&f32_iso("float32"));
        let (auto, eight) = (render(&f32_iso("")), render(&f32_iso("unorm8")));
        assert!(auto.first_non_finite().is_none() && eight.first_non_finite().is_none());
        let (e16, e8) = (auto.error(&full, VISIBLE), eight.error(&full, VISIBLE));
        eprintln!("float32 iso: 16-bit normals vs float32 {e16}; 8-bit {e8}");
        assert!(e16.rmse <= 1e-5 && e16.max_abs <= 1e-3 && full.coverage() > 0.05, "16-bit normals: {e16}");
        assert!(e8.rmse > 10.0 * e16.rmse.max(1e-7) && e8.max_abs > 1e-3, "8-bit normals show: {e8} against {e16}");
        assert!(e8.rmse <= 2e-3 && e8.max_abs <= 0.03, "8-bit normals: {e8}");
        check_against_reference(ctx, sh, &f32_iso(""), ISO_TOL, 0.05);
    });
}
