//! IOM (multi-pass ray casting with ping-pong targets, early-z termination and occlusion-query
//! stopping) against the f64 reference and against IOS, which samples identically.

mod common;
use common::*;
use voltex::render::FrameResult;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

const POST: Tolerance = Tolerance { rmse: 5e-4, max_abs: 0.02, pct_over: 0.1 };
const PRE: Tolerance = Tolerance { rmse: 1e-3, max_abs: 0.05, pct_over: 0.5 };

fn scene(set: &[&str]) -> Scene {
    let text = "technique = \"iom\"\nsamples = 96\n[dataset]\nkind = \"hydrogen\"\nsize = 32\n[viewport]\nwidth = 64\nheight = 64\n[[isos]]\nvalue = 0.3\nfront = [1.0, 0.3, 0.2]\nback = [0.2, 0.3, 1.0]\nopacity = 0.4\n[[isos]]\nvalue = 0.6\nfront = [0.9, 0.9, 0.7]\n";
    let mut o: Vec<String> = vec!["camera.yaw=30".into(), "camera.pitch=20".into(), "iso=0.4".into()];
    o.extend(set.iter().map(|s| s.to_string()));
    parse(text, "test", None, &o).unwrap_or_else(|e| panic!("{e}"))
}

fn main_passes(f: &FrameResult) -> Vec<u64> {
    f.passes.iter().filter(|p| p.name.starts_with("main")).map(|p| p.occlusion_samples.unwrap()).collect()
}

#[test]
fn every_classification_matches_the_reference() {
    with_gpu(|ctx, sh| {
        for (class, tol) in [("post", POST), ("pre", PRE), ("iso", ISO_TOL), ("multi-iso", ISO_TOL)] {
            for lit in [false, true] {
                let s = scene(&[&format!("classification={class}"), &format!("lighting={lit}")]);
                check_against_reference(ctx, sh, &s, tol, 0.05);
            }
        }
        check_against_reference(
            ctx,
            sh,
            &scene(&["precision=rgba16f"]),
            Tolerance { rmse: 2e-3, max_abs: 0.02, pct_over: 1.0 },
            0.05,
        );
        check_against_reference(ctx, sh, &scene(&["camera.projection=perspective"]), POST, 0.05);
        check_against_reference(
            ctx,
            sh,
            &scene(&["camera.projection=perspective", "camera.distance=0.3", "camera.fov=70"]),
            POST,
            0.2,
        );
    });
}

#[test]
fn iom_and_ios_agree() {
    with_gpu(|ctx, sh| {
        for class in ["post", "pre", "iso", "multi-iso"] {
            let s = scene(&[&format!("classification={class}")]);
            let ios = Scene { technique: voltex::scene::Technique::Ios, ..s.clone() };
            let prep = Prepared::new(&s).unwrap();
            let e = gpu_render(ctx, sh, &s, &prep).image.error(&gpu_render(ctx, sh, &ios, &prep).image, VISIBLE);
            assert!(e.rmse < 1e-4 && e.pct_over <= 0.1, "{class}: IOM vs IOS {e}");
        }
    });
}

/// The occlusion query counts live rays: they fall pass by pass (early-z culls finished
/// rays), reach 0, and the frame ends in about n / m passes when nothing terminates early,
/// far fewer for an opaque iso-surface.
#[test]
fn live_rays_fall_to_zero_and_the_pass_count_follows_the_samples() {
    with_gpu(|ctx, sh| {
        let full = scene(&["accel.ert=1.0", "iom.steps=8"]);
        let prep = Prepared::new(&full).unwrap();
        let f = gpu_render(ctx, sh, &full, &prep);
        let live = main_passes(&f);
        assert!(live.windows(2).all(|w| w[1] <= w[0]), "live rays must not grow: {live:?}");
        assert_eq!(*live.last().unwrap(), 0, "the frame ends when no ray is alive: {live:?}");
        // The longest chord is sqrt(3) of the largest axis: at most ceil(sqrt(3) * 96 / 8) + 1
        // marching passes (+1 that finds no live ray).
        let expected = (3f64.sqrt() * 96.0 / 8.0).ceil() as usize + 2;
        assert!(live.len() <= expected && live.len() >= 96 / 8, "{} passes for {expected} expected", live.len());
        let iso = scene(&["classification=iso", "iso=0.1", "iom.steps=8"]);
        let fi = gpu_render(ctx, sh, &iso, &Prepared::new(&iso).unwrap());
        let li = main_passes(&fi);
        assert!(li.len() < live.len(), "an opaque iso-surface ends sooner: {} vs {} passes", li.len(), live.len());
        eprintln!("live rays per main pass, full traversal: {live:?}\nopaque iso: {li:?}");
    });
}

#[test]
fn a_view_where_every_ray_misses_ends_at_once() {
    with_gpu(|ctx, sh| {
        let s = scene(&["camera.pan=[5.0, 0.0]"]);
        let f = gpu_render(ctx, sh, &s, &Prepared::new(&s).unwrap());
        assert_eq!(main_passes(&f), vec![0]);
        assert!(f.image.data.iter().all(|p| *p == [0.0; 4]));
    });
}

#[test]
fn query_interval_and_reused_setup_give_the_same_image() {
    with_gpu(|ctx, sh| {
        let a = scene(&[]);
        let prep = Prepared::new(&a).unwrap();
        let base = gpu_render(ctx, sh, &a, &prep);
        let every4 = scene(&["iom.query_every=4"]);
        let f4 = gpu_render(ctx, sh, &every4, &prep);
        assert_eq!(
            f4.image.data, base.image.data,
            "reading the query every 4 passes changes nothing but the stall count"
        );
        // Fewer host reads cost overshoot passes: at most 3 extra main passes.
        assert!(main_passes(&f4).len() <= main_passes(&base).len() + 3);

        let reuse = scene(&["iom.reuse_setup=true"]);
        let mut r = voltex::render::Renderer::new(ctx, sh, &reuse, &prep).unwrap();
        let first = r.render(ctx, &reuse).unwrap();
        let second = r.render(ctx, &reuse).unwrap();
        r.destroy(ctx);
        assert!(first.passes.iter().any(|p| p.name == "entry"));
        assert!(!second.passes.iter().any(|p| p.name == "entry" || p.name == "exit"), "set-up skipped");
        assert_eq!(second.image.data, base.image.data);
    });
}

/// Conditional rendering instead of host reads: the whole frame is one submission, each pass
/// predicated on the previous main pass's live-ray count. Same image as the host-read stop
/// for every classification, the same live-ray counts, and every pass after the first empty
/// main pass draws nothing (its draws discarded by the predicate).
#[test]
fn conditional_rendering_stop_gives_the_same_frame() {
    with_gpu(|ctx, sh| {
        for class in ["post", "pre", "iso", "multi-iso"] {
            let c = format!("classification={class}");
            let host = scene(&[&c]);
            let cond = scene(&[&c, "iom.stop=conditional"]);
            let prep = Prepared::new(&host).unwrap();
            let (fh, fc) = (gpu_render(ctx, sh, &host, &prep), gpu_render(ctx, sh, &cond, &prep));
            assert_eq!(fc.image.data, fh.image.data, "{class}: conditional stop changed the image");
            let (lh, lc) = (main_passes(&fh), main_passes(&fc));
            assert_eq!(&lc[..lh.len()], &lh[..], "{class}: live rays per main pass");
            assert!(lc[lh.len()..].iter().all(|&n| n == 0), "{class}: {lc:?}");
            let cap = voltex::render::iom::max_passes(&cond) as usize;
            assert_eq!(lc.len(), cap, "{class}: every pass up to the cap is recorded");
            let off: Vec<&str> =
                fc.passes.iter().filter(|p| p.name.ends_with("(predicated off)")).map(|p| p.name.as_str()).collect();
            assert_eq!(off.len(), 2 * (cap - lh.len()), "{class}: {off:?}");
            for p in fc.passes.iter().filter(|p| p.name.ends_with("(predicated off)")) {
                assert_eq!(p.fragment_invocations.unwrap_or(0), 0, "{class}: {} drew", p.name);
            }
        }
        // Every ray misses: the first main pass has none alive, the rest are predicated off.
        let s = scene(&["camera.pan=[5.0, 0.0]", "iom.stop=conditional"]);
        let f = gpu_render(ctx, sh, &s, &Prepared::new(&s).unwrap());
        assert!(main_passes(&f).iter().all(|&n| n == 0));
        assert!(f.image.data.iter().all(|p| *p == [0.0; 4]));
    });
}

/// The thesis's back-to-front order within a pass (Figs 3.37, 3.38): the same first hit for
/// opaque iso-surfaces (an identical image), and for several semi-transparent surfaces the
/// same image to float32 rounding when no ray terminates early inside a pass (with ERT, a
/// pass composites all its samples where front to back stops at 0.98: at most 2% of the
/// light differs).
#[test]
fn back_to_front_within_a_pass_matches_front_to_back() {
    with_gpu(|ctx, sh| {
        let a = scene(&["classification=iso"]);
        let b = scene(&["classification=iso", "iom.order=back-to-front"]);
        let prep = Prepared::new(&a).unwrap();
        assert_eq!(gpu_render(ctx, sh, &b, &prep).image.data, gpu_render(ctx, sh, &a, &prep).image.data);
        for (ert, tol) in [("accel.ert=1", 1e-5), ("accel.ert=0.98", 0.021)] {
            let a = scene(&["classification=multi-iso", ert]);
            let b = scene(&["classification=multi-iso", ert, "iom.order=back-to-front"]);
            let prep = Prepared::new(&a).unwrap();
            let (ia, ib) = (gpu_render(ctx, sh, &a, &prep).image, gpu_render(ctx, sh, &b, &prep).image);
            let e = ib.error(&ia, VISIBLE);
            assert!(e.max_abs <= tol, "{ert}: {e}");
            check_against_reference(ctx, sh, &b, Tolerance { rmse: 0.01, max_abs: f64::INFINITY, pct_over: 1.0 }, 0.05);
        }
        let bad = parse("technique = \"iom\"\n[iom]\norder = \"back-to-front\"\n", "t", None, &[]).unwrap_err();
        assert!(bad.to_string().contains("iom.order"), "{bad}");
    });
}
