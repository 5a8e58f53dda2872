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

/// A folder with a 24^3 NIfTI volume (the hydrogen generator's), the bump texture of
/// `noise = "file"`, next to which the scenes are written.
fn texture_folder() -> std::path::PathBuf {
    static DIR: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("voltex-bump3d-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let v = voltex::volume::synth::hydrogen(24);
        std::fs::write(d.join("orbital.nii"), voltex::volume::io::nifti_bytes(&v)).unwrap();
        d
    })
    .clone()
}

fn file_scene(technique: &str, class: &str, effect: &str) -> Scene {
    let text = effect_scene_text(technique, class, &format!("[[effects]]\nkind = \"bump-3d\"\n{effect}"));
    let n = effect.len() + technique.len() * 7 + class.len() * 13;
    let path = texture_folder().join(format!("{technique}-{class}-{n}.toml"));
    std::fs::write(&path, text).unwrap();
    voltex::scene::file::load(&path, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// Any 3D texture as the bump field: a volume file's gradient through the pre-computed route.
#[test]
fn a_volume_file_bumps_like_any_3d_texture() {
    with_gpu(|ctx, sh| {
        let tol = effect_tolerance("iso");
        for (technique, class) in [("ios", "iso"), ("oop", "multi-iso"), ("iom", "post")] {
            let s =
                file_scene(technique, class, "noise = \"file\"\npath = \"orbital.nii\"\nstrength = 0.8\ncells = 2.0");
            check_against_reference(ctx, sh, &s, effect_tolerance(class), 0.05);
        }
        let s = file_scene("ios", "iso", "noise = \"file\"\npath = \"orbital.nii\"\nstrength = 0.8\ncells = 2.0");
        let gpu = gpu_render(ctx, sh, &s, &Prepared::new(&s).unwrap());
        let flat = Scene { effects: vec![], ..s.clone() };
        let e = gpu.image.error(&reference(&flat, &Prepared::new(&flat).unwrap()), VISIBLE);
        assert!(e.rmse > tol.rmse, "the file's bump must change the image: {e}");
        let plan = voltex::render::plan(&s);
        assert!(
            plan.resources.iter().any(|r| r.name.starts_with("effect texture") && r.kind.contains("24x24x24")),
            "the block is planned at the file's size: {:?}",
            plan.resources
        );
    });
    let bad = |effect: &str| {
        let text = format!("classification = \"iso\"\n[dataset]\nkind = \"bucky\"\nsize = 16\n[[effects]]\nkind = \"bump-3d\"\n{effect}\n");
        let p = texture_folder().join(format!("bad-{}.toml", effect.len()));
        std::fs::write(&p, text).unwrap();
        voltex::scene::file::load(&p, &[]).unwrap_err().to_string()
    };
    let e = bad("noise = \"file\"");
    assert!(e.contains("effects[0].path") && e.contains("needs `path`"), "{e}");
    let e = bad("noise = \"file\"\npath = \"missing.nii\"");
    assert!(e.contains("effects[0].path") && e.contains("missing.nii"), "{e}");
    let e = bad("path = \"orbital.nii\"");
    assert!(e.contains("effects[0].path") && e.contains("noise = \"file\""), "{e}");
}
