//! 3D bump mapping (thesis Sect. 5.3.1, Eq 5.19) through the `normal` stage: every technique
//! and lit classification against the f64 twin, pre-computed and local noise; the bump
//! changes the image, and a bump of the opposite sign in the twin fails the comparison.

mod common;
use common::*;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

fn scene(technique: &str, class: &str, effect: &str) -> Scene {
    let effect = format!("[[effects]]\nkind = \"bump-3d\"\n{effect}");
    parse(&effect_scene_text(technique, class, &effect), "bump test", None, &[]).unwrap_or_else(|e| panic!("{e}"))
}

const ROUTES: &[&str] = &["noise = \"precomputed\"", "noise = \"local\"\noctaves = 2"];

#[test]
fn every_technique_and_lit_classification_matches_the_twin() {
    effect_everywhere(ROUTES, scene);
}

#[test]
fn the_bump_shows_and_its_sign_matters() {
    with_gpu(|ctx, sh| {
        for r in ROUTES {
            let s = scene("ios", "iso", &format!("{r}\nstrength = 0.8"));
            let prep = Prepared::new(&s).unwrap();
            let gpu = gpu_render(ctx, sh, &s, &prep);
            let flat = Scene { effects: vec![], ..s.clone() };
            let e = gpu.image.error(&reference(&flat, &Prepared::new(&flat).unwrap()), VISIBLE);
            assert!(e.rmse > effect_tolerance("iso").rmse, "the bump must change the image ({r}): {e}");
            let mut dents = s.clone();
            dents.effects[0].params.insert("strength".into(), toml::Value::Float(-0.8));
            let e = gpu.image.error(&reference(&dents, &Prepared::new(&dents).unwrap()), VISIBLE);
            let tol = effect_tolerance("iso");
            assert!(e.rmse > tol.rmse || e.pct_over > tol.pct_over, "a flipped bump passed ({r}): {e}");
        }
    });
}

/// Two effects with local noise share one noise library in the shader.
#[test]
fn bump_and_solid_texture_together() {
    with_gpu(|ctx, sh| {
        let mut s = scene("ios", "multi-iso", "noise = \"local\"");
        let tex = parse(
            "[[effects]]\nkind = \"solid-texture\"\npattern = \"marble\"\nnoise = \"local\"\nscale = 9.0\n",
            "t",
            None,
            &[],
        )
        .unwrap();
        s.effects.extend(tex.effects);
        check_against_reference(ctx, sh, &s, effect_tolerance("multi-iso"), 0.05);
    });
}
