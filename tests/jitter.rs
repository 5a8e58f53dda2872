//! Jittering (`accel.jitter`): each pixel's ray starts a hashed fraction of a step in (IOS,
//! IOM), or each of its slice samples moves that fraction of a step behind its slice (OOP).
//! The GPU and the f64 reference use the same hash, so they still agree; jitter changes the
//! image (it is not a no-op); against a converged render it trades structured error (the
//! rings of regular sampling) for noise without raising the error much.

mod common;
use common::*;
use voltex::scene::file::parse;
use voltex::scene::Prepared;

/// The hydrogen orbital under-sampled (32 samples).
fn text(jitter: bool, technique: &str, class: &str) -> String {
    spiky(jitter, technique, class).replace("tf = \"spiky\"\n", "")
}

/// The same through the spiky TF (the pre-integration table's hard case, so post only).
fn spiky(jitter: bool, technique: &str, class: &str) -> String {
    format!(
        "technique = \"{technique}\"\nclassification = \"{class}\"\nsamples = 32\niso = 0.4\ntf = \"spiky\"\n\
         [dataset]\nkind = \"hydrogen\"\nsize = 32\n[viewport]\nwidth = 64\nheight = 64\n\
         [camera]\nyaw = 30\npitch = 20\n[accel]\njitter = {jitter}\n"
    )
}

#[test]
fn jittered_rays_match_the_reference_on_every_classification() {
    with_gpu(|ctx, sh| {
        for (technique, class) in
            ["post", "pre", "iso", "multi-iso"].into_iter().flat_map(|c| [("ios", c), ("iom", c), ("oop", c)])
        {
            let mut t = text(true, technique, class);
            if class == "multi-iso" {
                t.push_str("[[isos]]\nvalue = 0.4\nfront = [0.9, 0.8, 0.7]\nopacity = 0.6\n");
            }
            let s = parse(&t, "jitter", None, &[]).unwrap_or_else(|e| panic!("{e}"));
            let tol =
                if class.ends_with("iso") { ISO_TOL } else { Tolerance { rmse: 2e-3, max_abs: 0.05, pct_over: 1.0 } };
            check_against_reference(ctx, sh, &s, tol, 0.05);
        }
    });
}

#[test]
fn jitter_changes_the_image_and_keeps_the_error_to_a_converged_render_close() {
    with_gpu(|ctx, sh| {
        for technique in ["ios", "oop"] {
            // Through the spiky TF, regular sampling leaves rings.
            let plain = parse(&spiky(false, technique, "post"), "plain", None, &[]).unwrap();
            let jit = parse(&spiky(true, technique, "post"), "jitter", None, &[]).unwrap();
            let mut conv = plain.clone();
            conv.samples = 1024;
            conv.technique = voltex::scene::Technique::Ios;
            let (pp, pj, pc) =
                (Prepared::new(&plain).unwrap(), Prepared::new(&jit).unwrap(), Prepared::new(&conv).unwrap());
            let (a, b) = (gpu_render(ctx, sh, &plain, &pp).image, gpu_render(ctx, sh, &jit, &pj).image);
            let moved = a.error(&b, VISIBLE);
            assert!(moved.rmse > 1e-3, "{technique}: jitter must move the samples: {moved}");
            // The reference sees the same hash: against its jittered render the GPU's is exact
            // to float32, against its regular one it is as far as the jitter moved it.
            let (right, wrong) = (b.error(&reference(&jit, &pj), VISIBLE), b.error(&reference(&plain, &pp), VISIBLE));
            assert!(
                right.rmse * 20.0 < wrong.rmse,
                "{technique}: the twin's jitter must be the GPU's: {right} vs {wrong}"
            );
            let converged = reference(&conv, &pc);
            let (ea, eb) = (a.error(&converged, VISIBLE), b.error(&converged, VISIBLE));
            eprintln!("{technique} against 1024 samples: regular {ea}\njittered {eb}");
            assert!(
                eb.rmse < 2.0 * ea.rmse,
                "{technique}: jitter trades structure for noise, not for much more error: {eb} vs {ea}"
            );
        }
    });
}

/// OOP's shifted samples follow each fragment's own ray under perspective (a wide field of
/// view, so that a shift taken along the view direction instead of the ray would show), and
/// every clipping mode drops the samples a shift pushes out of the box alike.
#[test]
fn oop_jitter_in_perspective_and_every_clipping_mode() {
    with_gpu(|ctx, sh| {
        for clip in ["cpu", "planes", "none"] {
            for projection in ["orthographic", "perspective"] {
                let t = spiky(true, "oop", "post").replace(
                    "[camera]\n",
                    &format!("[camera]\nprojection = \"{projection}\"\nfov = 100\ndistance = 1.0\n"),
                ) + &format!("[oop]\nclip = \"{clip}\"\n");
                let s = parse(&t, "oop-jitter", None, &[]).unwrap_or_else(|e| panic!("{e}"));
                check_against_reference(ctx, sh, &s, Tolerance { rmse: 2e-3, max_abs: 0.05, pct_over: 1.0 }, 0.02);
            }
        }
    });
}

/// IOM's passes sample where IOS's single pass does, jittered or not.
#[test]
fn iom_jitters_as_ios_does() {
    with_gpu(|ctx, sh| {
        let ios = parse(&spiky(true, "ios", "post"), "ios", None, &[]).unwrap();
        let iom = parse(&spiky(true, "iom", "post"), "iom", None, &[]).unwrap();
        let a = gpu_render(ctx, sh, &ios, &Prepared::new(&ios).unwrap()).image;
        let b = gpu_render(ctx, sh, &iom, &Prepared::new(&iom).unwrap()).image;
        let e = a.error(&b, VISIBLE);
        eprintln!("jittered IOM against jittered IOS: {e}");
        // Measured RMSE 1e-5, max 4e-4 (lavapipe): float32 rounding of the two set-ups.
        assert!(e.rmse < 1e-4 && e.max_abs < 5e-3, "{e}");
        let plain = parse(&spiky(false, "iom", "post"), "iom", None, &[]).unwrap();
        let c = gpu_render(ctx, sh, &plain, &Prepared::new(&plain).unwrap()).image;
        assert!(b.error(&c, VISIBLE).rmse > 1e-3, "IOM's jitter must move its samples");
    });
}
