//! Renderers of one prepared volume share its textures (src/render/volume_textures.rs), so
//! that the demo's interactive levels hold one copy of the volume on the device. A renderer
//! at a smaller viewport and fewer samples that shares a full-quality renderer's textures
//! renders its own renderer's image bit for bit, for each technique, with the gradient in
//! the volume's texel or in a texture of its own, and with TF skipping; it goes on rendering
//! after the renderer it shared with is destroyed; at a camera for which `volume_layout =
//! "auto"` would pick the other layout it reads the base's; and a renderer of another
//! prepared volume or another encoding uploads its own. Validation is on and any error fails (with_gpu).

mod common;
use common::*;
use std::sync::Arc;
use voltex::render::Renderer;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

const BASE: &str = "tf = \"spiky\"\nsamples = 128\n[dataset]\nkind = \"hydrogen\"\nsize = 32\n[viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 30.0\npitch = 20.0\n";

fn scene(set: &[&str]) -> Scene {
    let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    parse(BASE, "sharing", None, &o).unwrap_or_else(|e| panic!("{e}"))
}

/// The demo's interactive level: half the viewport, half the samples, the same prepared volume.
fn level(full: &Scene) -> Scene {
    let mut s = full.clone();
    s.viewport.width /= 2;
    s.viewport.height /= 2;
    s.samples /= 2;
    s
}

fn same_textures(a: &Renderer, b: &Renderer) -> bool {
    Arc::ptr_eq(a.shared().volume_textures(), b.shared().volume_textures())
}

#[test]
fn a_level_shares_the_volume_and_renders_as_with_its_own() {
    with_gpu(|ctx, sh| {
        for set in [
            vec![],
            vec!["lighting=false"],
            vec!["gradient_storage=separate"],
            vec!["accel.skipping=tf"],
            vec!["technique=oop"],
            vec!["technique=iom"],
        ] {
            let full = scene(&set);
            let small = level(&full);
            let prep = Prepared::new(&full).unwrap();
            let base = Renderer::new(ctx, sh, &full, &prep).unwrap();
            let mut shared = Renderer::new_sharing(ctx, sh, &small, &prep, &base).unwrap();
            assert!(same_textures(&base, &shared), "{set:?}: the level uploaded its own volume");
            let mut own = Renderer::new(ctx, sh, &small, &prep).unwrap();
            assert!(!same_textures(&base, &own));
            assert_eq!(shared.resources(), own.resources(), "{set:?}: the level lists what it uses");
            let expected = own.render(ctx, &small).unwrap().image;
            own.destroy(ctx);
            // The level outlives the renderer it shared with: the textures stay until the last
            // holder goes.
            base.destroy(ctx);
            let got = shared.render(ctx, &small).unwrap().image;
            shared.destroy(ctx);
            assert!(got.first_non_finite().is_none(), "{set:?}");
            assert!(expected.coverage() > 0.05, "{set:?}: the view shows too little to test");
            let e = got.error(&expected, 1.0 / 255.0);
            assert!(e.max_abs == 0.0, "{set:?}: the shared textures changed the image: {e}");
        }
    });
}

/// The camera moved between the base's build and the level's, so that `volume_layout =
/// "auto"` now picks the other axis order (x and z exchanged where the view is mainly along
/// z): the level reads the base's layout and still renders its own renderer's image.
#[test]
fn a_level_at_another_camera_reads_the_base_layout() {
    with_gpu(|ctx, sh| {
        let full = scene(&[]);
        let moved = level(&scene(&["camera.yaw=90"]));
        assert_ne!(full.volume_axes(), moved.volume_axes(), "the views must want different layouts");
        let prep = Prepared::new(&full).unwrap();
        let base = Renderer::new(ctx, sh, &full, &prep).unwrap();
        let mut shared = Renderer::new_sharing(ctx, sh, &moved, &prep, &base).unwrap();
        assert!(same_textures(&base, &shared), "a camera move made the level upload its own volume");
        let mut own = Renderer::new(ctx, sh, &moved, &prep).unwrap();
        let (got, expected) = (shared.render(ctx, &moved).unwrap().image, own.render(ctx, &moved).unwrap().image);
        for r in [base, shared, own] {
            r.destroy(ctx);
        }
        assert!(expected.coverage() > 0.05);
        // The two layouts compute the texture coordinate in another order: float rounding
        // apart (measured: max 1e-7), far below an 8-bit step.
        let e = got.error(&expected, 1.0 / 255.0);
        assert!(e.max_abs < 1e-5, "the base's layout changed the image: {e}");
    });
}

#[test]
fn another_volume_or_encoding_gets_its_own_textures() {
    with_gpu(|ctx, sh| {
        let full = scene(&[]);
        let prep = Prepared::new(&full).unwrap();
        let base = Renderer::new(ctx, sh, &full, &prep).unwrap();
        // The same scene prepared again: equal values, but not the storage the textures came
        // from (a dataset derived again, other gradients), so never taken on trust.
        let again = Prepared::new(&full).unwrap();
        let r = Renderer::new_sharing(ctx, sh, &level(&full), &again, &base).unwrap();
        assert!(!same_textures(&base, &r), "another Prepared took the base's textures");
        r.destroy(ctx);
        for set in [vec!["volume_precision=unorm8"], vec!["lighting=false"], vec!["gradient_storage=separate"]] {
            let other = scene(&set);
            let r = Renderer::new_sharing(ctx, sh, &other, &prep, &base).unwrap();
            assert!(!same_textures(&base, &r), "{set:?}: another encoding took the base's textures");
            r.destroy(ctx);
        }
        base.destroy(ctx);
    });
}
