//! IOM's empty-space culling in the intermediate passes (thesis Sects 3.4.5, 3.4.7): TF
//! skipping and distance leaping turn off the main pass for a ray whose next pass has only
//! empty samples. The images equal IOM's without them (bit for bit) for every classification
//! they apply to, on sparse and dense volumes, with both stops; the culled passes are real (the
//! main passes draw fewer rays, and some draw none while rays are still alive: a stop on the
//! main-pass count would end those frames early); an over-eager skip map or distance field is
//! caught; and the combinations that would not be exact are refused by name.

mod common;
use common::*;
use voltex::render::FrameResult;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

fn scene(base: &str, set: &[&str]) -> Scene {
    let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    parse(base, "iom-culling", None, &o).unwrap_or_else(|e| panic!("{e}"))
}

/// Hydrogen under the spiky TF: three narrow opaque shells, empty space between them and in
/// the box's corners, so whole passes of many rays are empty.
const SPIKY: &str = "technique = \"iom\"\ntf = \"spiky\"\nsamples = 192\niso = 0.5\n[dataset]\nkind = \"hydrogen\"\nsize = 48\n[viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 30.0\npitch = 20.0\n";
/// The BuckyBall: 60 atoms in empty space (a sparse volume).
const BUCKY: &str = "technique = \"iom\"\ntf = \"bucky\"\nsamples = 160\niso = 0.4\n[dataset]\nkind = \"bucky\"\nsize = 32\n[viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 20.0\n";
/// Anisotropic 1:1:2, odd sizes, plateaus whose values are voxel values.
const STEPS: &str = "technique = \"iom\"\ntf = \"spiky\"\nsamples = 160\niso = 0.33333333333333331\n[dataset]\nkind = \"steps\"\ndims = [24, 20, 13]\nlevels = 4\nspacing = [1.0, 1.0, 2.0]\n[viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 60.0\npitch = 20.0\n";
const ISOS: &str = "isos=[{value = 0.3, front = [1, 0.5, 0.2], opacity = 0.5}, {value = 0.5, front = [0.3, 0.6, 1]}]";

thread_local! {
    /// Set when a main pass drew no ray while rays were alive (all culled from it): a stop on
    /// the main passes' count would have ended that frame early, with a wrong image.
    static PREMATURE: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Rays drawn by the main passes, summed: the ray-passes that ran.
fn main_rays(f: &FrameResult) -> u64 {
    pass_counts(f, "main").iter().sum()
}

/// Render `base` + `set` on IOM without and with `accel` (one override or several, comma
/// separated here as separate entries), under both stops; the images must be identical bit
/// for bit and finite. Returns the ray-passes the main passes ran without and with it (host
/// stop); sets PREMATURE when some main pass drew no ray while rays were alive.
fn same_with_and_without(
    ctx: &voltex::vk::Context,
    sh: &voltex::vk::ShaderCompiler,
    base: &str,
    set: &[&str],
    accel: &[&str],
) -> (u64, u64) {
    let mut out = (0, 0);
    for stop in ["host", "conditional"] {
        let st = format!("iom.stop={stop}");
        let mut plain_set = set.to_vec();
        plain_set.push(&st);
        let mut on_set = plain_set.clone();
        on_set.extend(accel);
        let (a, b) = (scene(base, &plain_set), scene(base, &on_set));
        let (pa, pb) = (Prepared::new(&a).unwrap(), Prepared::new(&b).unwrap());
        let (fa, fb) = (gpu_render(ctx, sh, &a, &pa), gpu_render(ctx, sh, &b, &pb));
        assert!(fb.image.first_non_finite().is_none(), "{on_set:?}: NaN/Inf at {:?}", fb.image.first_non_finite());
        assert!(fa.image.coverage() > 0.01, "{set:?}: the view shows too little to test");
        let e = fb.image.error(&fa.image, VISIBLE);
        assert!(fb.image.data == fa.image.data, "{on_set:?}: culling changed the image: {e}");
        let live = pass_counts(&fb, "live");
        let main = pass_counts(&fb, "main");
        assert!(
            !live.is_empty() && *live.last().unwrap() == 0,
            "{on_set:?}: the frame ends with no live ray: {live:?}"
        );
        // A main pass draws only live rays: never more than the count after the pass before.
        for k in 1..main.len() {
            assert!(main[k] <= live[k - 1], "{on_set:?}: main {k} drew {} of {} live rays", main[k], live[k - 1]);
        }
        let premature = (1..main.len()).any(|k| main[k] == 0 && live[k - 1] > 0);
        if premature {
            PREMATURE.with(|p| p.set(true));
            eprintln!("{on_set:?}: a main pass drew no ray with rays alive: main {main:?}, live {live:?}");
        }
        if stop == "host" {
            out = (main_rays(&fa), main_rays(&fb));
        }
        eprintln!("{on_set:?}: main passes drew {} ray-passes without, {} with", main_rays(&fa), main_rays(&fb));
    }
    out
}

#[test]
fn tf_skipping_never_changes_the_image() {
    with_gpu(|ctx, sh| {
        let skip = ["accel.skipping=tf"];
        for class in ["post", "pre", "iso", "multi-iso"] {
            let c = format!("classification={class}");
            let mut set = vec![c.as_str()];
            if class == "multi-iso" {
                set.push(ISOS);
            }
            let (without, with) = same_with_and_without(ctx, sh, SPIKY, &set, &skip);
            assert!(with < without, "{class}: skipping must cull main passes on a sparse TF: {without} -> {with}");
            let (without, with) = same_with_and_without(ctx, sh, BUCKY, &set, &skip);
            assert!(with < without, "{class}: bucky: {without} -> {with}");
            // Anisotropic, odd sizes, iso-values at voxel values; small blocks, other steps.
            let mut st = set.clone();
            st.extend(["accel.skip_block=4", "iom.steps=5"]);
            same_with_and_without(ctx, sh, STEPS, &st, &skip);
            // Grazing, nearly axis-aligned, lit, perspective from close by.
            let mut g = set.clone();
            g.extend(["camera.pitch=89", "camera.yaw=0.5", "lighting=true"]);
            same_with_and_without(ctx, sh, SPIKY, &g, &skip);
            let mut p = set.clone();
            p.extend(["camera.projection=perspective", "camera.distance=1.3", "iom.steps=16"]);
            same_with_and_without(ctx, sh, BUCKY, &p, &skip);
        }
        // Coarse sampling and 2-voxel blocks: a pass's samples straddle a block face so often
        // that a test dropping any one of them shows.
        for class in ["post", "iso", "pre"] {
            let c = format!("classification={class}");
            for (base, samples) in [(SPIKY, "samples=48"), (STEPS, "samples=24"), (BUCKY, "samples=32")] {
                for steps in ["iom.steps=2", "iom.steps=3"] {
                    same_with_and_without(ctx, sh, base, &[&c, samples, "accel.skip_block=2", steps], &skip);
                }
            }
        }
        // ERT off, half-float ping-pong targets, jittered starts, one sample a pass.
        same_with_and_without(ctx, sh, SPIKY, &["accel.ert=1", "precision=rgba16f", "accel.skip_block=2"], &skip);
        same_with_and_without(ctx, sh, SPIKY, &["accel.jitter=true", "iom.steps=1", "iom.query_every=3"], &skip);
        // The thesis's back-to-front order within a pass.
        same_with_and_without(ctx, sh, BUCKY, &["classification=iso", "iom.order=back-to-front"], &skip);
        same_with_and_without(ctx, sh, SPIKY, &["classification=multi-iso", ISOS, "iom.order=back-to-front"], &skip);
        // Some frame above had a main pass that drew no ray while rays were alive.
        assert!(PREMATURE.with(|p| p.get()), "some main pass must draw no ray while rays are alive");
    });
}

#[test]
fn distance_leaping_never_changes_the_image() {
    with_gpu(|ctx, sh| {
        for rule in ["max", "threshold"] {
            let r = format!("accel.leap_rule={rule}");
            for lut in ["accel.leap_lut=false", "accel.leap_lut=true"] {
                let leap = ["accel.leaping=distance", lut];
                let (without, with) = same_with_and_without(ctx, sh, BUCKY, &["classification=iso", &r], &leap);
                eprintln!("{rule} {lut}: {without} -> {with} ray-passes");
                assert!(with < without, "{rule} {lut}: leaping must cull main passes: {without} -> {with}");
                same_with_and_without(ctx, sh, SPIKY, &["classification=iso", &r, "iom.steps=4"], &leap);
                same_with_and_without(ctx, sh, STEPS, &["classification=iso", &r], &leap);
            }
        }
        // Coarse sampling, short passes: a pass's last sample is often its first hit.
        for steps in ["iom.steps=2", "iom.steps=3", "iom.steps=1"] {
            for (base, samples) in [(BUCKY, "samples=32"), (STEPS, "samples=24")] {
                same_with_and_without(
                    ctx,
                    sh,
                    base,
                    &["classification=iso", samples, steps],
                    &["accel.leaping=distance"],
                );
            }
        }
        // Perspective from close by, back to front, and leaping with skipping.
        let leap = ["accel.leaping=distance"];
        let p = ["classification=iso", "camera.projection=perspective", "camera.distance=1.2"];
        same_with_and_without(ctx, sh, BUCKY, &p, &leap);
        same_with_and_without(ctx, sh, BUCKY, &["classification=iso", "iom.order=back-to-front"], &leap);
        let (_, skip_only) = same_with_and_without(ctx, sh, BUCKY, &["classification=iso"], &["accel.skipping=tf"]);
        let (_, both) = same_with_and_without(
            ctx,
            sh,
            BUCKY,
            &["classification=iso"],
            &["accel.skipping=tf", "accel.leaping=distance"],
        );
        assert!(both <= skip_only, "leaping adds to skipping: {skip_only} -> {both}");
        assert!(PREMATURE.with(|p| p.get()), "some main pass must draw no ray while rays are alive");
    });
}

/// The equality checks catch an over-eager empty-space structure: block ranges without the
/// one-voxel overlap that trilinear samples near a block face read, and a distance field
/// that claims four times the free space.
#[test]
fn an_over_eager_skip_map_or_distance_field_is_caught() {
    with_gpu(|ctx, sh| {
        assert_over_eager_skip_map_breaks(
            ctx,
            sh,
            &scene(SPIKY, &[]),
            &scene(SPIKY, &["accel.skipping=tf", "accel.skip_block=4"]),
        );

        let a = scene(BUCKY, &["classification=iso"]);
        let b = scene(BUCKY, &["classification=iso", "accel.leaping=distance"]);
        let pa = Prepared::new(&a).unwrap();
        let mut pb = Prepared::new(&b).unwrap();
        pb.leap_distance.as_mut().unwrap().iter_mut().for_each(|d| *d *= 4.0);
        let e = gpu_render(ctx, sh, &b, &pb).image.error(&gpu_render(ctx, sh, &a, &pa).image, VISIBLE);
        eprintln!("4x distances: {e}");
        assert!(e.max_abs > 0.1, "a 4x overestimated distance field must break the image: {e}");
    });
}

/// Culling adds the live-ray count passes and its pipeline, and nothing to plain IOM.
#[test]
fn culling_is_planned_and_plain_iom_is_unchanged() {
    let plain = scene(SPIKY, &[]);
    let p = voltex::render::plan(&plain);
    assert_eq!(p.passes, vec!["entry", "exit", "main k", "intermediate k"]);
    assert!(!p.variants.iter().any(|v| v.file == "iom_live.frag"));
    assert!(p.variants.iter().all(|v| !v.defines.contains_key("IOM_CULL")));
    for accel in ["accel.skipping=tf", "accel.leaping=distance"] {
        let s = scene(SPIKY, &["classification=iso", accel]);
        let p = voltex::render::plan(&s);
        assert_eq!(p.passes, vec!["entry", "exit", "main k", "intermediate k", "live k"], "{accel}");
        assert!(p.variants.iter().any(|v| v.file == "iom_live.frag"), "{accel}");
        assert!(p.variants.iter().any(|v| v.defines.get("IOM_CULL").map(String::as_str) == Some("1")), "{accel}");
    }
    with_gpu(|ctx, sh| {
        let f = gpu_render(ctx, sh, &plain, &Prepared::new(&plain).unwrap());
        assert!(!f.passes.iter().any(|p| p.name.starts_with("live")), "plain IOM records no live-ray count");
        let s = scene(SPIKY, &["accel.skipping=tf", "iom.stop=conditional"]);
        let prep = Prepared::new(&s).unwrap();
        let r = voltex::render::Renderer::new(ctx, sh, &s, &prep).unwrap();
        assert_eq!(r.resources(), &voltex::render::plan(&s).resources[..], "the builder creates what the plan says");
        r.destroy(ctx);
        // Conditional stop: every pass after the first empty live-ray count is predicated off.
        let f = gpu_render(ctx, sh, &s, &prep);
        let cap = voltex::render::iom::max_passes(&s) as usize;
        let live = pass_counts(&f, "live");
        let off = f.passes.iter().filter(|p| p.name.ends_with("(predicated off)")).count();
        assert_eq!(off, 3 * (cap - live.len()), "{live:?}");
    });
}

#[test]
fn what_culling_cannot_do_exactly_is_refused() {
    let bad = [
        (vec!["accel.skipping=tf", "classification=mip"], "accel.skipping", "technique = \"ios\""),
        (vec!["accel.skipping=tf", "classification=minip"], "accel.skipping", "technique = \"ios\""),
        (vec!["accel.skipping=tf", "technique=oop"], "accel.skipping", "ray casting"),
        (vec!["accel.skipping=tf", "reconstruction=tricubic"], "accel.skipping", "trilinear"),
        (vec!["accel.leaping=distance", "classification=post"], "accel.leaping", "iom"),
        (vec!["accel.leaping=distance", "classification=pre"], "accel.leaping", "iom"),
        (vec!["accel.skipping=tf", "classification=multi-iso", "multi_iso=table", ISOS], "accel.skipping", "exact"),
    ];
    for (set, key, fix) in bad {
        let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let e = parse(SPIKY, "iom-culling", None, &o).expect_err("must be refused").to_string();
        assert!(e.contains(key) && e.contains(fix), "{set:?}: {e}");
    }
    for set in [
        vec!["accel.skipping=tf"],
        vec!["accel.skipping=tf", "classification=pre"],
        vec!["accel.skipping=tf", "classification=multi-iso", ISOS],
        vec!["accel.leaping=distance", "classification=iso"],
    ] {
        scene(SPIKY, &set);
    }
}

/// A TF edit in place (the demo's TF editor) rebuilds the skip map that IOM's intermediate
/// passes read: the edited renderer draws what a new one does, and the edit shows.
#[test]
fn a_tf_edit_in_place_rebuilds_the_map_the_intermediate_pass_reads() {
    with_gpu(|ctx, sh| {
        let old = scene(SPIKY, &["accel.skipping=tf"]);
        let new = scene(SPIKY, &["accel.skipping=tf", "tf=hydrogen"]);
        let mut prep = Prepared::new(&old).unwrap();
        let mut r = voltex::render::Renderer::new(ctx, sh, &old, &prep).unwrap();
        let before = r.render(ctx, &old).unwrap().image;
        prep.with_tf(&new, voltex::classify::TransferFunction::load("hydrogen").unwrap()).unwrap();
        r.update_tf(ctx, &new, &prep).unwrap();
        let after = r.render(ctx, &new).unwrap().image;
        r.destroy(ctx);
        let fresh = gpu_render(ctx, sh, &new, &Prepared::new(&new).unwrap()).image;
        assert!(
            after.data == fresh.data,
            "the edited renderer differs from a new one: {}",
            after.error(&fresh, VISIBLE)
        );
        let plain = scene(SPIKY, &["tf=hydrogen"]);
        let unculled = gpu_render(ctx, sh, &plain, &Prepared::new(&plain).unwrap()).image;
        assert!(after.data == unculled.data, "and from IOM without skipping");
        assert!(before.error(&fresh, VISIBLE).rmse > 1e-3, "the TF change must show");
    });
}
