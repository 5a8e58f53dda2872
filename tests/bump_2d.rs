//! 2D bump mapping (thesis Sect. 5.3.3, Figs 5.19-5.22) through the `normal` stage: height
//! maps (procedural bumps, an image the test makes) in both forms (pre-computed
//! tangent-space normals, Table 5.3's accelerated version, and central differences in the
//! shader) and a normal-map image, sphere and cylinder mappings, on every technique and lit
//! classification against the f64 twin; the bump shows, and a flipped bump or the wrong axis
//! in the twin fails the same comparison; the two forms agree closely with each other.

mod common;
use common::*;
use voltex::scene::{file, Prepared, Scene};

/// A folder with a 64x32 height image (rings in u, a ramp in v) and a 32x32 normal map
/// (a tilt toward +x in one half, +y in the other), made here.
fn folder() -> std::path::PathBuf {
    static DIR: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(make_folder).clone()
}

fn make_folder() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("voltex-bump2d-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    image::GrayImage::from_fn(64, 32, |x, y| {
        let ring = ((x as f64 / 64.0 * 4.0 * std::f64::consts::TAU).sin() * 0.5 + 0.5) * 200.0;
        image::Luma([(ring + y as f64 * 1.5).min(255.0) as u8])
    })
    .save(d.join("rings.png"))
    .unwrap();
    image::RgbImage::from_fn(
        32,
        32,
        |x, _| if x < 16 { image::Rgb([200, 128, 220]) } else { image::Rgb([128, 60, 230]) },
    )
    .save(d.join("normals.png"))
    .unwrap();
    d
}

fn scene(technique: &str, class: &str, effect: &str) -> Scene {
    let text = effect_scene_text(technique, class, &format!("[[effects]]\nkind = \"bump-2d\"\n{effect}"));
    let n = effect.len() + effect.bytes().map(|b| b as usize).sum::<usize>();
    let path = folder().join(format!("{technique}-{class}-{n}.toml"));
    std::fs::write(&path, text).unwrap();
    file::load(&path, &[]).unwrap_or_else(|e| panic!("{e}"))
}

const ROUTES: &[&str] = &[
    "map = \"bumps\"\nstrength = 0.3",
    "map = \"bumps\"\nprecompute = false\nmapping = \"cylinder\"\naxis = \"z\"\nsize = 64\nstrength = 0.3",
    "map = \"image\"\npath = \"rings.png\"\nprecompute = false\ntiles_u = 2.0\ntiles_v = 1.0\nstrength = 0.05",
    "map = \"normal\"\npath = \"normals.png\"\naxis = \"x\"\nstrength = 1.0",
];

#[test]
fn every_technique_and_lit_classification_matches_the_twin() {
    effect_everywhere(ROUTES, scene);
}

#[test]
fn the_bump_shows_and_a_flipped_bump_or_the_wrong_axis_fails() {
    with_gpu(|ctx, sh| {
        let tol = effect_tolerance("iso");
        for r in ROUTES {
            let s = scene("ios", "iso", r);
            let prep = Prepared::new(&s).unwrap();
            let gpu = gpu_render(ctx, sh, &s, &prep);
            let flat = Scene { effects: vec![], ..s.clone() };
            let e = gpu.image.error(&reference(&flat, &Prepared::new(&flat).unwrap()), VISIBLE);
            assert!(e.rmse > tol.rmse, "the bump must change the image ({r}): {e}");
            let mut wrong = s.clone();
            let k = wrong.effects[0].params.get("strength").and_then(|v| v.as_float()).unwrap();
            wrong.effects[0].params.insert("strength".into(), toml::Value::Float(-k));
            let e = gpu.image.error(&reference(&wrong, &Prepared::new(&wrong).unwrap()), VISIBLE);
            assert!(e.rmse > tol.rmse || e.pct_over > tol.pct_over, "a flipped bump passed ({r}): {e}");
            let mut wrong = s.clone();
            let axis = if r.contains("axis = \"x\"") { "y" } else { "x" };
            wrong.effects[0].params.insert("axis".into(), toml::Value::String(axis.into()));
            let e = gpu.image.error(&reference(&wrong, &Prepared::new(&wrong).unwrap()), VISIBLE);
            assert!(e.rmse > tol.rmse || e.pct_over > tol.pct_over, "the wrong axis passed ({r}): {e}");
        }
    });
}

/// Table 5.3's pre-computed form against the shader's central differences on the same
/// height map: for an image the same function (float rounding apart), for the procedural
/// bumps within the normal map's interpolation between texel centres.
#[test]
fn the_precomputed_form_is_close_to_the_shaders_differences() {
    with_gpu(|ctx, sh| {
        for map in
            ["map = \"bumps\"\nsize = 128\nstrength = 0.3", "map = \"image\"\npath = \"rings.png\"\nstrength = 0.05"]
        {
            let pre = scene("ios", "iso", map);
            let local = scene("ios", "iso", &format!("{map}\nprecompute = false"));
            let a = gpu_render(ctx, sh, &pre, &Prepared::new(&pre).unwrap());
            let b = gpu_render(ctx, sh, &local, &Prepared::new(&local).unwrap());
            let e = a.image.error(&b.image, VISIBLE);
            eprintln!("{map}: pre-computed against local {e}");
            assert!(e.rmse < 0.01, "{map}: {e}");
        }
    });
}

#[test]
fn a_missing_or_unread_image_is_refused_by_key() {
    let bad = |effect: &str| {
        let text = format!(
            "classification = \"iso\"\n[dataset]\nkind = \"bucky\"\nsize = 16\n[[effects]]\nkind = \"bump-2d\"\n{effect}\n"
        );
        let p = folder().join(format!("bad-{}.toml", effect.len()));
        std::fs::write(&p, text).unwrap();
        file::load(&p, &[]).unwrap_err().to_string()
    };
    let e = bad("map = \"image\"");
    assert!(e.contains("effects[0].path") && e.contains("map = \"image\" or \"normal\" needs `path`"), "{e}");
    let e = bad("map = \"bumps\"\npath = \"rings.png\"");
    assert!(e.contains("effects[0].path"), "{e}");
}
