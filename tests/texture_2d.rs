//! 2D texture mapping (thesis Sect. 5.1) through the `albedo` stage: sphere and cylinder
//! intermediate surfaces, an image the test makes (a PNG next to the scene, named relative
//! to it) and the procedural checker, on every technique and classification, against the
//! f64 twin; the wrong axis in the twin fails the same comparison; the image's texture is
//! planned at its size.

mod common;
use common::*;
use voltex::scene::{file, Prepared, Scene};

/// A folder with a 48x32 test image (hue stripes and a ramp, so u and v both show).
fn folder() -> std::path::PathBuf {
    static DIR: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(make_folder).clone()
}

fn make_folder() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("voltex-tex2d-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let img = image::RgbaImage::from_fn(48, 32, |x, y| {
        let stripe = (x / 6) % 3;
        let ramp = (y * 255 / 31) as u8;
        match stripe {
            0 => image::Rgba([230, ramp, 40, 255]),
            1 => image::Rgba([40, 200, ramp, 255]),
            _ => image::Rgba([ramp, 60, 220, 255]),
        }
    });
    img.save(d.join("stripes.png")).unwrap();
    d
}

/// The shared effect scene with a 2D texture, written next to the test image so that
/// `path` resolves against the scene's folder.
fn scene(technique: &str, class: &str, effect: &str) -> Scene {
    let text = effect_scene_text(technique, class, &format!("[[effects]]\nkind = \"texture-2d\"\n{effect}"));
    let dir = folder();
    let n = effect.len() + effect.bytes().map(|b| b as usize).sum::<usize>();
    let path = dir.join(format!("{technique}-{class}-{n}.toml"));
    std::fs::write(&path, text).unwrap();
    file::load(&path, &[]).unwrap_or_else(|e| panic!("{e}"))
}

const ROUTES: &[&str] = &[
    "source = \"checker\"\nmapping = \"sphere\"",
    "source = \"image\"\npath = \"stripes.png\"\nmapping = \"cylinder\"\naxis = \"z\"\nrepeat_u = 2.0",
];

#[test]
fn every_technique_and_classification_matches_the_twin() {
    effect_everywhere(ROUTES, scene);
}

#[test]
fn the_wrong_axis_fails_and_the_image_is_planned_at_its_size() {
    with_gpu(|ctx, sh| {
        for r in ROUTES {
            let s = scene("ios", "iso", r);
            let prep = Prepared::new(&s).unwrap();
            let gpu = gpu_render(ctx, sh, &s, &prep);
            let mut wrong = s.clone();
            wrong.effects[0].params.insert("axis".into(), toml::Value::String("x".into()));
            let e = gpu.image.error(&reference(&wrong, &Prepared::new(&wrong).unwrap()), VISIBLE);
            let tol = effect_tolerance("iso");
            assert!(e.rmse > tol.rmse || e.pct_over > tol.pct_over, "the wrong axis passed ({r}): {e}");
        }
    });
    let s = scene("ios", "iso", ROUTES[1]);
    let plan = voltex::render::plan(&s);
    let tex: Vec<_> = plan.resources.iter().filter(|r| r.name.starts_with("effect texture")).collect();
    assert_eq!(tex.len(), 1);
    assert!(tex[0].kind.contains("TYPE_2D 48x32x1 R32G32B32A32_SFLOAT"), "{tex:?}");
}

#[test]
fn a_missing_or_wrong_image_is_refused_by_name() {
    let dir = folder();
    let bad = |effect: &str| {
        let text = format!(
            "classification = \"iso\"\n[dataset]\nkind = \"bucky\"\nsize = 16\n[[effects]]\nkind = \"texture-2d\"\n{effect}\n"
        );
        let p = dir.join(format!("bad-{}.toml", effect.len()));
        std::fs::write(&p, text).unwrap();
        file::load(&p, &[]).unwrap_err().to_string()
    };
    let e = bad("source = \"image\"");
    assert!(e.contains("effects[0].path") && e.contains("needs `path`"), "{e}");
    let e = bad("source = \"image\"\npath = \"nope.png\"");
    assert!(e.contains("effects[0].path") && e.contains("nope.png"), "{e}");
    std::fs::write(dir.join("junk.png"), b"not a png").unwrap();
    let e = bad("source = \"image\"\npath = \"junk.png\"");
    assert!(e.contains("effects[0].path") && e.contains("junk.png"), "{e}");
    let e = bad("source = \"image\"\npath = \"stripes.tiff\"");
    assert!(e.contains("effects[0].path") && e.contains("png"), "{e}");
}
