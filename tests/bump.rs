//! 3D bump mapping (thesis Sect. 5.3.1, Eq 5.19) through the `normal` stage: every technique
//! and lit classification against the f64 twin, pre-computed and local noise; the bump
//! changes the image, and a bump of the opposite sign in the twin fails the comparison.

mod common;
use common::*;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

fn scene(technique: &str, class: &str, effect: &str) -> Scene {
    let text = format!(
        "technique = \"{technique}\"\nclassification = \"{class}\"\nsamples = 96\niso = 0.4\ntf = \"bucky\"\n\
         [dataset]\nkind = \"bucky\"\nsize = 32\n[viewport]\nwidth = 64\nheight = 64\n\
         [camera]\nyaw = 30\npitch = 20\n\
         [[isos]]\nvalue = 0.4\nfront = [0.8, 0.8, 0.8]\nopacity = 0.7\n\
         [[effects]]\nkind = \"bump-3d\"\n{effect}\n"
    );
    parse(&text, "bump test", None, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// Iso classifications carry the whole-pixel silhouette flips of `ISO_TOL`; a bumped normal
/// moves the specular highlight by whole pixels where float32 and f64 round apart.
fn tolerance(class: &str) -> Tolerance {
    match class {
        "iso" | "multi-iso" => Tolerance { rmse: 0.02, max_abs: f64::INFINITY, pct_over: 2.5 },
        _ => Tolerance { rmse: 4e-3, max_abs: 0.1, pct_over: 2.0 },
    }
}

const ROUTES: &[&str] = &["noise = \"precomputed\"", "noise = \"local\"\noctaves = 2"];

#[test]
fn every_technique_and_lit_classification_matches_the_twin() {
    with_gpu(|ctx, sh| {
        for technique in ["ios", "oop", "iom"] {
            for class in ["iso", "multi-iso", "post", "pre"] {
                for r in ROUTES {
                    let s = scene(technique, class, r);
                    eprintln!("{technique} {class} {}", r.replace('\n', " "));
                    check_against_reference(ctx, sh, &s, tolerance(class), 0.05);
                }
            }
        }
    });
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
            assert!(e.rmse > tolerance("iso").rmse, "the bump must change the image ({r}): {e}");
            let mut dents = s.clone();
            dents.effects[0].params.insert("strength".into(), toml::Value::Float(-0.8));
            let e = gpu.image.error(&reference(&dents, &Prepared::new(&dents).unwrap()), VISIBLE);
            let tol = tolerance("iso");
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
        check_against_reference(ctx, sh, &s, tolerance("multi-iso"), 0.05);
    });
}
