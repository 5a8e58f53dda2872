//! Maximum and minimum intensity projection (thesis Eq 2.21) on OOP, IOM and IOS against the
//! f64 reference, which takes the extremum over the same sample positions (IOS and IOM:
//! entry + i * step; OOP: the slice hits) and then applies the TF.
//!
//! Tolerances, over premultiplied RGBA in [0, 1], over the frame and over the covered
//! pixels (measured values in the comments of each constant):
//! - IOS, IOM in rgba32f: one float32 extremum vs the f64 one, then the same TF:
//!   RMSE <= 1e-4, max <= 5e-3, <= 0.1% of pixels over 2/255 (measured on lavapipe: RMSE
//!   <= 4e-6, max 1e-5);
//! - OOP, and IOM in rgba16f, add the blend target's rounding of the extremum (rgba8: 1/510,
//!   rgba16f: 2^-12 relative) and OOP's silhouette pixels, where a rasterised slice polygon
//!   takes or misses a slice sample that the exact ray-box test keeps (on a distance field
//!   the extremum lies on the box faces, so such a pixel may change a lot):
//!   RMSE <= 5e-3, max <= 0.05, <= 0.5% of pixels over 2/255 (measured: rgba8 RMSE 1.3e-3,
//!   max 0.012, 0.1% over; rgba16f RMSE 4.1e-4, max 0.011; IOM rgba16f RMSE 4.1e-4, max
//!   0.0017).
//!
//! An 8-bit volume rounds the scalars themselves and takes the wider bound (measured max
//! 0.009).
//!
//! Each comparison must be able to fail: min where max is meant (and the reverse), and
//! compositing (post) instead of projection, are far outside them.

mod common;
use common::*;
use voltex::scene::file::{parse, parse_with_warnings};
use voltex::scene::{Prepared, Scene};

const TIGHT: Tolerance = Tolerance { rmse: 1e-4, max_abs: 5e-3, pct_over: 0.1 };
const TARGET: Tolerance = Tolerance { rmse: 5e-3, max_abs: 0.05, pct_over: 0.5 };

/// Hydrogen under its TF, turned: MIP shows the lobes' peaks.
const HYDROGEN: &str = "tf = \"hydrogen\"\nsamples = 96\n[dataset]\nkind = \"hydrogen\"\nsize = 48\n\
    [viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 30.0\npitch = 20.0\n";
/// A sphere's distance field (positive outside) under the ramp TF: MinIP shows the closest
/// approach of each ray to the sphere, MIP the box's corners (the extremum on the faces).
const SPHERE: &str = "tf = \"ramp\"\nsamples = 96\n[dataset]\nkind = \"sphere-dist\"\nsize = 40\n\
    [viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 25.0\npitch = 15.0\n";

fn scene(base: &str, set: &[&str]) -> Scene {
    let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    parse(base, "mip", None, &o).unwrap_or_else(|e| panic!("{e}"))
}

fn tolerance(s: &Scene) -> Tolerance {
    use voltex::scene::{BlendPrecision, Technique};
    // An 8-bit volume rounds the scalars the extremum is taken over (measured max 0.009).
    if s.volume_precision == voltex::volume::texture::Precision::Unorm8 {
        return TARGET;
    }
    match (s.technique, s.precision) {
        (Technique::Ios, _) | (Technique::Iom, BlendPrecision::Rgba32f) => TIGHT,
        _ => TARGET,
    }
}

/// Every technique, MIP and MinIP, each blend precision the technique has.
#[test]
fn every_technique_and_precision_matches_the_reference() {
    with_gpu(|ctx, sh| {
        for (tech, precisions) in
            [("ios", &["rgba32f"][..]), ("iom", &["rgba16f", "rgba32f"]), ("oop", &["rgba8", "rgba16f", "rgba32f"])]
        {
            for p in precisions {
                for (class, base) in [("mip", HYDROGEN), ("minip", SPHERE), ("mip", SPHERE)] {
                    let (t, c, pr) =
                        (format!("technique={tech}"), format!("classification={class}"), format!("precision={p}"));
                    let s = scene(base, &[&t, &c, &pr]);
                    eprint!("{tech} {p} {class} ");
                    let e = check_against_reference(ctx, sh, &s, tolerance(&s), 0.1);
                    eprintln!("  covered RMSE {:.2e}", e.rmse_covered);
                }
            }
        }
    });
}

/// A deliberate break fails: the GPU's MIP against the reference's MinIP (and the reverse),
/// and against post-classification (compositing), are outside even the wider tolerance.
#[test]
fn min_for_max_and_compositing_for_projection_are_caught() {
    with_gpu(|ctx, sh| {
        for tech in ["ios", "iom", "oop"] {
            let t = format!("technique={tech}");
            for (class, other, base) in [("mip", "minip", SPHERE), ("minip", "mip", SPHERE), ("mip", "post", HYDROGEN)]
            {
                let s = scene(base, &[&t, &format!("classification={class}")]);
                let prep = Prepared::new(&s).unwrap();
                let gpu = gpu_render(ctx, sh, &s, &prep);
                let wrong = scene(base, &[&t, &format!("classification={other}")]);
                let wrong_prep = Prepared::new(&wrong).unwrap();
                let e = gpu.image.error(&reference(&wrong, &wrong_prep), VISIBLE);
                eprintln!("{tech} {class} against the reference's {other}: {e}");
                assert!(TARGET.violations(&e).is_some(), "{tech}: {class} vs {other} passed: {e}");
                let right = gpu.image.error(&reference(&s, &prep), VISIBLE);
                assert!(tolerance(&s).violations(&right).is_none(), "{tech} {class}: {right}");
            }
        }
    });
}

/// IOS skipping for MIP / MinIP (a block that cannot beat the running extremum is passed):
/// bit-identical images, and fewer samples where the extremum is reached early.
#[test]
fn skipping_blocks_that_cannot_beat_the_extremum_is_exact() {
    with_gpu(|ctx, sh| {
        for (class, base) in [("mip", HYDROGEN), ("minip", SPHERE), ("mip", SPHERE)] {
            for block in ["4", "8"] {
                let set = [
                    format!("classification={class}"),
                    format!("accel.skip_block={block}"),
                    "count_samples=true".into(),
                ];
                let set: Vec<&str> = set.iter().map(String::as_str).collect();
                let (off, on) = scene_pair(base, "mip", &set, "accel.skipping=tf");
                let (po, pn) = (Prepared::new(&off).unwrap(), Prepared::new(&on).unwrap());
                let (a, b) = (gpu_render(ctx, sh, &off, &po), gpu_render(ctx, sh, &on, &pn));
                assert!(b.image.first_non_finite().is_none());
                assert!(a.image.coverage() > 0.1, "{class}: the view shows too little to test");
                let same =
                    a.image.data.iter().zip(&b.image.data).all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits));
                assert!(
                    same,
                    "{class} block {block}: skipping changed the image: {}",
                    b.image.error(&a.image, VISIBLE)
                );
                let sum = |f: &voltex::render::FrameResult| {
                    f.sample_counts.as_ref().unwrap().iter().map(|&n| n as u64).sum::<u64>()
                };
                let (sa, sb) = (sum(&a), sum(&b));
                eprintln!(
                    "{class} block {block}: {sa} samples without skipping, {sb} with ({:.0}%)",
                    100.0 * sb as f64 / sa as f64
                );
                assert!(sb < sa, "{class} block {block}: skipping took {sb} samples, no fewer than {sa}");
                // And the skipped image still matches the reference.
                check_against_reference(ctx, sh, &on, TIGHT, 0.1);
            }
        }
    });
}

/// An over-eager skip (the block extrema without their margin, or a rule that skips blocks
/// which can beat the extremum) would change the image: the skipped samples must matter.
/// Checked on the CPU twin of the map: every block's extremum bounds its voxels.
#[test]
fn block_extrema_bound_every_sample() {
    for (class, base) in [("mip", HYDROGEN), ("minip", SPHERE)] {
        let s = scene(base, &[&format!("classification={class}"), "accel.skipping=tf", "accel.skip_block=8"]);
        let prep = Prepared::new(&s).unwrap();
        let e = voltex::render::skip::extrema(&s, &prep);
        let grid = prep.blocks.as_ref().unwrap();
        assert_eq!(e.len(), grid.len());
        for (x, r) in e.iter().zip(&grid.ranges) {
            if class == "mip" {
                assert!(*x > r[1], "{class}: block max {x} does not exceed its voxels' {}", r[1]);
            } else {
                assert!(*x < r[0], "{class}: block min {x} is not below its voxels' {}", r[0]);
            }
        }
    }
}

/// What does not stay exact, or does not apply, is refused by key with the fix; lighting and
/// ERT are inert (a warning naming the key, an error under --strict).
#[test]
fn refusals_and_inert_keys_name_the_key() {
    let refused = |set: &[&str], key: &str, needle: &str| {
        let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let e = parse(HYDROGEN, "mip", None, &o).expect_err(&format!("{set:?} must be refused"));
        assert_eq!(e.key.as_deref(), Some(key), "{set:?}: {e}");
        assert!(e.to_string().contains(needle), "{set:?}: {e}");
    };
    for c in ["mip", "minip"] {
        let c = format!("classification={c}");
        refused(&[&c, "accel.leaping=distance"], "accel.leaping", "accel.leaping = \"off\"");
        refused(&[&c, "technique=oop", "accel.skipping=tf"], "accel.skipping", "ios");
        refused(&[&c, "technique=iom", "precision=rgba8"], "precision", "rgba16f");
        refused(&[&c, "effects=[{kind = \"depth-cue\"}]"], "effects[0]", "classification = \"post\"");
    }
    let o: Vec<String> =
        ["classification=mip", "lighting=true", "accel.ert=0.5"].iter().map(|s| s.to_string()).collect();
    let (s, warnings) = parse_with_warnings(HYDROGEN, "mip", None, &o).unwrap();
    assert!(!s.needs_gradient(), "MIP is never lit: no gradient texture");
    let keys: Vec<&str> = warnings.iter().map(|w| w.key.as_str()).collect();
    assert!(keys.contains(&"lighting") && keys.contains(&"accel.ert"), "{keys:?}");
    assert_eq!(s.effective_ert(), f64::INFINITY);
}

/// The builders create exactly what `voltex check` plans: OOP's extremum target and resolve
/// pass, IOM's resolve pass; MIP compiles no lighting and allocates no gradients.
#[test]
fn resources_and_variants_follow_the_plan() {
    with_gpu(|ctx, sh| {
        for tech in ["oop", "iom", "ios"] {
            let s = scene(HYDROGEN, &[&format!("technique={tech}"), "classification=mip", "lighting=true"]);
            let (resources, fs) = built(ctx, sh, &s);
            let names: Vec<&str> = resources.iter().map(|r| r.name.as_str()).collect();
            assert_eq!(names.contains(&"extremum"), tech == "oop", "{tech}: {names:?}");
            let vol = resources.iter().find(|r| r.name == "volume").unwrap();
            assert!(vol.kind.contains("R16_UNORM"), "{tech}: MIP needs no gradients: {vol:?}");
            let plan = voltex::render::plan(&s);
            assert_eq!(plan.passes.contains(&"resolve"), tech != "ios", "{tech}: {:?}", plan.passes);
            assert!(!fs.is_empty());
            for v in &plan.variants {
                assert!(v.defines.get("LIGHTING").is_none_or(|l| l == "0"), "{tech}: MIP is never lit: {v:?}");
            }
        }
    });
}

/// MIP and MinIP as a study axis: every technique x classification runs, is measured against
/// its converged f64 projection (IOS, float32, more samples, still a projection), and an
/// inapplicable pair is reported as such.
#[test]
fn classification_mip_is_a_study_axis() {
    use voltex::study::sweep;
    let dir = std::env::temp_dir().join(format!("voltex-mip-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let text = "[study]\nname = \"m\"\nframes = 1\nwarmup = 0\nmax_load = 1000.0\nconverged_samples = 128\n\
                [base]\ntf = \"hydrogen\"\n[base.dataset]\nkind = \"hydrogen\"\nsize = 16\n\
                [base.viewport]\nwidth = 32\nheight = 32\n\
                [axes]\ntechnique = [\"ios\", \"oop\", \"iom\"]\nclassification = [\"post\", \"mip\", \"minip\"]\n\
                \"accel.skipping\" = [\"off\", \"tf\"]\n";
    let study = sweep::Study::parse(text, "m.toml", None).unwrap();
    assert_eq!(study.configurations().len(), 18);
    let outcome = with_gpu(|ctx, sh| sweep::run(ctx, sh, &study, &dir, true, |_, _, _| {}).unwrap());
    for r in &outcome.rows {
        let skipping = r.config.iter().any(|c| c.starts_with("accel.skipping") && c.contains("tf"));
        // IOM culls passes with TF skipping for post (not for a projection); OOP never skips.
        let applicable = r.technique == "ios" || !skipping || (r.technique == "iom" && r.classification == "post");
        assert_eq!(r.frame_ms.is_some(), applicable, "{} {} {:?}: {}", r.technique, r.classification, r.config, r.note);
        if r.technique == "iom" && skipping && applicable {
            // Its culled passes are not in the reference's sampling model: no samples claimed.
            assert!(r.samples_per_ray_mean.is_none() && r.msamples_per_s.is_none(), "{:?}", r.config);
            assert!(r.note.contains("not counted"), "{}", r.note);
        }
        if applicable && r.classification != "post" {
            let rmse = r.rmse.unwrap();
            assert!(
                rmse.is_finite() && rmse < 0.05,
                "{} {}: RMSE {rmse} against the converged projection",
                r.technique,
                r.classification
            );
        }
    }
    assert!(outcome.rows.iter().any(|r| r.classification == "minip" && r.frame_ms.is_some()));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The other routes a projection takes: perspective rays (the eye inside the box too), IOM's
/// conditional stop and short passes, IOS jittering, 8-bit and float volumes.
#[test]
fn perspective_conditional_stop_jitter_and_volume_precisions() {
    with_gpu(|ctx, sh| {
        let persp = ["camera.projection=perspective", "camera.yaw=-40", "camera.pitch=35"];
        let inside = ["camera.projection=perspective", "camera.distance=0.3", "camera.fov=70"];
        for tech in ["ios", "iom", "oop"] {
            for class in ["mip", "minip"] {
                for route in [&persp[..], &inside[..]] {
                    let (t, c) = (format!("technique={tech}"), format!("classification={class}"));
                    let mut set = vec![t.as_str(), c.as_str()];
                    set.extend_from_slice(route);
                    let s = scene(SPHERE, &set);
                    eprint!("{tech} {class} {route:?} ");
                    check_against_reference(ctx, sh, &s, tolerance(&s), 0.1);
                }
            }
        }
        for (base, set) in [
            (HYDROGEN, &["technique=iom", "classification=mip", "iom.stop=conditional", "iom.steps=3"][..]),
            (SPHERE, &["technique=iom", "classification=minip", "iom.steps=1", "iom.query_every=4"]),
            (HYDROGEN, &["technique=ios", "classification=mip", "accel.jitter=true"]),
            (SPHERE, &["technique=ios", "classification=minip", "accel.jitter=true", "accel.skipping=tf"]),
            (HYDROGEN, &["technique=ios", "classification=mip", "volume_precision=unorm8"]),
            (HYDROGEN, &["technique=oop", "classification=mip", "volume_precision=float32", "oop.clip=none"]),
            (SPHERE, &["technique=oop", "classification=minip", "oop.clip=planes"]),
        ] {
            let s = scene(base, set);
            eprint!("{set:?} ");
            check_against_reference(ctx, sh, &s, tolerance(&s), 0.1);
        }
    });
}
