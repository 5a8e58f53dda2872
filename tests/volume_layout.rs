//! `volume_layout` (issue 21: what lavapipe rewards): the volume texture stored with x and z
//! exchanged, so that a ray marching along z walks along texel rows instead of stepping a
//! whole slice of texels per sample. The image must not change: every read goes through one
//! coordinate swap (glsl/lib/volume.glsl `VTC`), and the texels are packed in the swapped
//! order (src/volume/texture.rs `Axes`).
//!
//! The volume is asymmetric on purpose: diagonal steps of 24 x 20 x 13 voxels at spacing
//! (1, 1, 2), so a swapped extent, a swapped index or a normal written in the wrong order
//! moves the steps. Tolerances: zyx against xyz RMSE <= 1e-5 and max <= 2/255 (tricubic
//! 2e-4 and 4/255), the filters' sums running in another order (measured: 0 but for tricubic,
//! RMSE up to 1.2e-4); against the f64 reference, each layout within the bounds below and the two errors'
//! RMSE within 1e-5 of each other.
//!
//! Deliberate breaks fail: packing the texels in xyz order under the swapped shader, and
//! swapping the texture's extent back.

mod common;
use common::*;
use voltex::scene::{file, Prepared, Scene};
use voltex::volume::texture::Axes;

// The steps' edges are hard for a lit composite: in either layout 0.14% of the covered
// pixels lie over 2/255 from the twin on IOS and IOM, 0.21% on OOP, whose RMSE is 1.2e-3
// (post) and 1.6e-3 (pre), max 0.12 (tests/gradient_storage.rs allows 0.1% on the BuckyBall).
const POST: Tolerance = Tolerance { rmse: 5e-4, max_abs: 0.02, pct_over: 0.5 };
const OOP_POST: Tolerance = Tolerance { rmse: 3e-3, max_abs: 0.2, pct_over: 0.5 };
const PRE: Tolerance = Tolerance { rmse: 1e-2, max_abs: 0.4, pct_over: 5.0 };

fn scene(technique: &str, class: &str, keys: &str) -> Scene {
    let text = format!(
        "technique = \"{technique}\"\nclassification = \"{class}\"\nsamples = 120\niso = 0.5\ntf = \"ramp\"\n\
         lighting = true\n{keys}\n[dataset]\nkind = \"steps\"\ndims = [24, 20, 13]\nlevels = 5\n\
         spacing = [1.0, 1.0, 2.0]\n[viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 25\npitch = 15\n"
    );
    file::parse(&text, "volume layout test", None, &[]).unwrap_or_else(|e| panic!("{e}"))
}

fn layout(s: &Scene, l: &str) -> Scene {
    let mut s = s.clone();
    s.volume_layout = match l {
        "xyz" => voltex::scene::VolumeLayout::Xyz,
        _ => voltex::scene::VolumeLayout::Zyx,
    };
    s
}

#[test]
fn the_swapped_layout_draws_the_same_image_on_every_technique_and_filter() {
    with_gpu(|ctx, sh| {
        let filters = [
            "",
            "reconstruction = \"nearest\"",
            "reconstruction = \"tricubic\"",
            "reconstruction = \"tricubic\"\ncubic_b = 1.0\ncubic_c = 0.0",
            "gradient = \"on-the-fly\"",
            "gradient = \"on-the-fly\"\nreconstruction = \"nearest\"",
            "gradient_storage = \"separate\"",
            "volume_precision = \"float32\"",
        ];
        let mut failures = Vec::new();
        for technique in ["ios", "oop", "iom"] {
            for class in ["post", "iso", "pre"] {
                for keys in filters {
                    let base = scene(technique, class, keys);
                    let (a, b) = (layout(&base, "xyz"), layout(&base, "zyx"));
                    assert_eq!((a.encoding().axes, b.encoding().axes), (Axes::Xyz, Axes::Zyx));
                    let prep = Prepared::new(&a).unwrap();
                    let ia = gpu_render(ctx, sh, &a, &prep).image;
                    let ib = gpu_render(ctx, sh, &b, &prep).image;
                    assert!(ib.first_non_finite().is_none(), "{technique} {class} {keys}");
                    assert!(ia.coverage() > 0.05, "the view must show the volume");
                    let e = ib.error(&ia, VISIBLE);
                    eprintln!("{technique} {class} [{}]: zyx vs xyz {e}", keys.replace('\n', ", "));
                    // Mitchell-Netravali's negative lobes cancel in its 64-voxel sum, which runs
                    // in the other order here: rounding grows (measured RMSE up to 1.2e-4, max
                    // 0.0087 at one pixel of IOM's pre-integrated B-spline).
                    let (rmse, max) = if keys.contains("tricubic") { (2e-4, 4.0 / 255.0) } else { (1e-5, 2.0 / 255.0) };
                    if !(e.rmse <= rmse && e.max_abs <= max) {
                        failures.push(format!("{technique} {class} [{}]: {e}", keys.replace('\n', ", ")));
                    }
                }
                let tol = match (technique, class) {
                    (_, "iso") => ISO_TOL,
                    (_, "pre") => PRE,
                    ("oop", _) => OOP_POST,
                    _ => POST,
                };
                let base = scene(technique, class, "");
                let ex = check_against_reference(ctx, sh, &layout(&base, "xyz"), tol, 0.05);
                let ez = check_against_reference(ctx, sh, &layout(&base, "zyx"), tol, 0.05);
                assert!((ez.rmse - ex.rmse).abs() <= 1e-5, "{technique} {class}: zyx {ez}, xyz {ex}");
            }
        }
        assert!(failures.is_empty(), "zyx and xyz differ:\n{}", failures.join("\n"));
    });
}

#[test]
fn auto_swaps_where_the_camera_looks_mainly_along_z() {
    for (yaw, pitch, want) in [
        (0.0, 0.0, Axes::Zyx),
        (30.0, 20.0, Axes::Zyx),
        (90.0, 0.0, Axes::Xyz),
        (0.0, 80.0, Axes::Xyz),
        (60.0, 0.0, Axes::Xyz),
    ] {
        let mut s = scene("ios", "post", "");
        s.camera.yaw = yaw;
        s.camera.pitch = pitch;
        assert_eq!(s.volume_axes(), want, "yaw {yaw} pitch {pitch}");
    }
    let s = file::parse("[dataset]\nkind = \"bucky\"\nsize = 16\n[camera.template]\n", "t", None, &[]).unwrap();
    assert!(s.camera.template.is_some());
    assert_eq!(s.volume_axes(), Axes::Xyz, "a template camera keeps the stored order");
}

#[test]
fn the_swapped_texture_has_the_swapped_extent_as_planned() {
    with_gpu(|ctx, sh| {
        for class in ["post", "iso"] {
            for keys in ["", "gradient_storage = \"separate\""] {
                let (rs, _) = built(ctx, sh, &layout(&scene("ios", class, keys), "zyx"));
                for r in rs.iter().filter(|r| r.name == "volume" || r.name == "gradient") {
                    assert!(r.kind.contains(" 13x20x24 "), "{class} {keys}: {} {}", r.name, r.kind);
                }
                let (rs, _) = built(ctx, sh, &layout(&scene("ios", class, keys), "xyz"));
                let v = rs.iter().find(|r| r.name == "volume").unwrap();
                assert!(v.kind.contains(" 24x20x13 "), "{}", v.kind);
            }
        }
    });
}
