//! Displacement mapping of a distance field (thesis Sect. 5.4) through the `density` and
//! `normal` stages: the 2D routes (bumps, checker, an image the test makes) through the
//! sphere and cylinder intermediate surfaces and the mesostructure route (Eq 5.22), on every
//! technique and iso classification the effect declares, against the f64 twin; a displacement
//! of the wrong sign and a swapped tangent frame fail the comparison; distance leaping toward
//! r_o leaves the image unchanged with fewer samples; nothing displaced is clipped by the box
//! proxy; what the effect refuses is refused by name.

mod common;
use common::*;
use voltex::frame::RgbaImage;
use voltex::scene::{file, Prepared, Scene};

/// A folder with a 32x16 height image (a ramp of rings), next to which the scenes are
/// written so that `path` resolves against the scene's folder.
fn folder() -> std::path::PathBuf {
    static DIR: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("voltex-disp-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let img = image::RgbaImage::from_fn(32, 16, |x, y| {
            let (dx, dy) = (x as f64 - 15.5, (y as f64 - 7.5) * 2.0);
            let g = (128.0 + 127.0 * ((dx * dx + dy * dy).sqrt() * 0.6).cos()) as u8;
            image::Rgba([g, g, g, 255])
        });
        img.save(d.join("rings.png")).unwrap();
        d
    })
    .clone()
}

/// A 40^3 SphereDist (inverted: high inside, the surface near 0.596) displaced between
/// r_i = 0.59 and r_o = 0.48 (about 0.09 of the box), iso 0.5, 64^2.
fn text(technique: &str, class: &str, effect: &str, extra: &str) -> String {
    let mut defaults = String::new();
    for (k, v) in [("r_i", "0.59"), ("r_o", "0.48")] {
        if !effect.lines().any(|l| l.split('=').next().map(str::trim) == Some(k)) {
            defaults.push_str(&format!("{k} = {v}\n"));
        }
    }
    format!(
        "technique = \"{technique}\"\nclassification = \"{class}\"\nsamples = 96\niso = 0.5\ntf = \"fire\"\n{extra}\n\
         [dataset]\nkind = \"sphere-dist\"\nsize = 40\ninvert = true\n\
         [viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 30\npitch = 20\n\
         [[isos]]\nvalue = 0.5\nfront = [0.85, 0.8, 0.7]\nopacity = 1.0\n\
         [[effects]]\nkind = \"displacement\"\n{defaults}{effect}\n"
    )
}

fn parse_in_folder(text: &str, tag: &str) -> Result<Scene, String> {
    let dir = folder();
    let n = text.len() + text.bytes().map(|b| b as usize).sum::<usize>();
    let path = dir.join(format!("{tag}-{n}.toml"));
    std::fs::write(&path, text).unwrap();
    file::load(&path, &[]).map_err(|e| e.to_string())
}

fn scene(technique: &str, class: &str, effect: &str) -> Scene {
    parse_in_folder(&text(technique, class, effect, ""), "s").unwrap_or_else(|e| panic!("{e}"))
}

/// GPU against twin. Iso classifications may flip a whole pixel where a sample lies within
/// float32 rounding of the displaced surface (the density is steep there) or of a highlight,
/// so no bound on the largest pixel error; RMSE and the share of visibly different pixels bind
/// over the frame and the covered pixels. Measured worst over every technique x
/// iso classification x route below (lavapipe, Mesa 22.3.6): RMSE 3.2e-4 (covered 7.7e-4), max
/// 0.026, 0.02% of the pixels over 2/255 (0.14% of the covered); the bounds leave room for
/// other drivers and still fail the broken twins by an order of magnitude (RMSE >= 0.045).
const TOL: Tolerance = Tolerance { rmse: 3e-3, max_abs: f64::INFINITY, pct_over: 1.0 };

/// The mesostructure route lit by its own density's outward normal (central differences one
/// 512th of the box apart): its normal turns within a pixel where the spheres meet (neighbours
/// range 0.22-0.88), and one pixel of the 714 covered differs by 0.23 (covered RMSE 7.1e-3,
/// frame 2.9e-3; measured on lavapipe, Mesa 22.3.6). The covered RMSE allows about two such
/// pixels; the share over 2/255 still binds at 1%.
const MESO_TOL: Tolerance = Tolerance { rmse: 1.2e-2, max_abs: f64::INFINITY, pct_over: 1.0 };

/// The same lighting on the soft edge (post, pre): measured worst RMSE 1.1e-3 (covered
/// 2.6e-3), max 0.091, 0.26% of the covered pixels over 2/255.
const MESO_SOFT_TOL: Tolerance = Tolerance { rmse: 3e-3, max_abs: 0.15, pct_over: 1.0 };

/// The tolerance of a classification and route.
fn tol(class: &str, route: &str) -> Tolerance {
    match (class.contains("iso"), route.contains("meso")) {
        (true, true) => MESO_TOL,
        (true, false) => TOL,
        (false, true) => MESO_SOFT_TOL,
        (false, false) => SOFT_TOL,
    }
}

/// Post-classified and pre-integrated, the TF colours the region's density (its soft edge
/// around the displaced surface): float32 against f64 of the same samples and the 2D
/// pre-integration table read bilinearly. Measured worst over every technique x route
/// (lavapipe, Mesa 22.3.6): RMSE 1.4e-4 (covered 3.3e-4), max 0.0123, 0.02% of the pixels over
/// 2/255 (0.14% of the covered).
const SOFT_TOL: Tolerance = Tolerance { rmse: 2e-3, max_abs: 0.05, pct_over: 1.0 };

/// Every route: the sphere and the cylinder mapping, procedural and image height maps, and the
/// mesostructure (Eq 5.22).
const ROUTES: &[&str] = &[
    "map = \"bumps\"\nmapping = \"sphere\"",
    "map = \"checker\"\nmapping = \"sphere\"\ntiles_u = 6.0\nheight = 0.8",
    "map = \"image\"\npath = \"rings.png\"\nmapping = \"cylinder\"\naxis = \"y\"\ntiles_u = 2.0\ntiles_v = 1.0",
    "map = \"meso\"\nmapping = \"sphere\"\ntiles_u = 2.0\ntiles_v = 1.0",
];

#[test]
fn every_technique_classification_and_route_matches_the_twin() {
    with_gpu(|ctx, sh| {
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        for technique in ["ios", "oop", "iom"] {
            for class in ["iso", "multi-iso", "post", "pre"] {
                for r in ROUTES {
                    eprintln!("{technique} {class} {}", r.replace('\n', " "));
                    let e = check_against_reference(ctx, sh, &scene(technique, class, r), tol(class, r), 0.05);
                    worst = (worst.0.max(e.rmse), worst.1.max(e.rmse_covered), worst.2.max(e.pct_over));
                }
            }
        }
        eprintln!("worst: rmse {:.4}, rmse covered {:.4}, pct over {:.2}", worst.0, worst.1, worst.2);
    });
}

fn gpu_and_twin(ctx: &voltex::vk::Context, sh: &voltex::vk::ShaderCompiler, s: &Scene) -> (RgbaImage, RgbaImage) {
    let prep = Prepared::new(s).unwrap();
    (gpu_render(ctx, sh, s, &prep).image, reference(s, &prep))
}

/// A twin displacing the wrong way (height negated, so the map carves nothing) fails.
#[test]
fn a_displacement_of_the_wrong_sign_fails() {
    with_gpu(|ctx, sh| {
        for r in [ROUTES[0], ROUTES[2]] {
            for class in ["iso", "multi-iso"] {
                let s = scene("ios", class, r);
                let (gpu, right) = gpu_and_twin(ctx, sh, &s);
                let mut wrong = s.clone();
                let h = wrong.effects[0].params.get("height").and_then(|v| v.as_float()).unwrap_or(1.0);
                wrong.effects[0].params.insert("height".into(), toml::Value::Float(-h));
                let bad = gpu.error(&reference(&wrong, &Prepared::new(&wrong).unwrap()), VISIBLE);
                assert!(TOL.violations(&bad).is_some(), "the negated height passed ({class} {r}): {bad}");
                let ok = gpu.error(&right, VISIBLE);
                assert!(ok.rmse < bad.rmse / 2.0, "the right twin must be much closer: {ok} vs {bad}");
            }
        }
    });
}

/// The lighting normal is the tangent-space perturbation m = N - bump (dH/dT T + dH/dB B)
/// (Eq 5.12-5.15): the twin's own m re-expressed with T and B swapped fails the comparison.
#[test]
fn a_swapped_tangent_frame_fails() {
    use glam::DVec3;
    use voltex::reference::tangent::tangent_frame;
    use voltex::scene::effects::{self, SampleCtx, Twin};
    struct Swapped(Box<dyn Twin>);
    impl Twin for Swapped {
        fn density(&self, s: f64, p: DVec3, time: f64, field: &dyn Fn(DVec3) -> f64) -> f64 {
            self.0.density(s, p, time, field)
        }
        fn normal(&self, n: DVec3, x: &SampleCtx) -> DVec3 {
            let m = self.0.normal(n, x);
            let (t, b, nn) = tangent_frame(n);
            (t * m.dot(b) + b * m.dot(t) + nn * m.dot(nn)).normalize()
        }
    }
    with_gpu(|ctx, sh| {
        for r in [ROUTES[0], ROUTES[2]] {
            let s = scene("ios", "iso", r);
            let prep = Prepared::new(&s).unwrap();
            let gpu = gpu_render(ctx, sh, &s, &prep).image;
            let swapped: Vec<effects::Instance> = effects::instances(&s, &prep.effect_textures)
                .into_iter()
                .map(|i| effects::Instance { def: i.def, twin: Box::new(Swapped(i.twin)) })
                .collect();
            let w = voltex::reference::render_with(&s, &prep, swapped);
            let bad = gpu.error(&RgbaImage::from_f64(w.width, w.height, &w.rgba), VISIBLE);
            let ok = gpu.error(&reference(&s, &prep), VISIBLE);
            eprintln!("{r}: right {ok}, swapped {bad}");
            assert!(TOL.violations(&bad).is_some(), "swapped T and B passed ({r}): {bad}");
            assert!(ok.rmse < bad.rmse / 2.0, "the right twin must be much closer ({r}): {ok} vs {bad}");
        }
    });
}

/// Distance leaping toward r_o never leaps into the region: images with and without leaping
/// identical (GPU and twin), with fewer samples, iso and post-classified.
#[test]
fn leaping_toward_the_region_leaves_the_image_unchanged() {
    with_gpu(|ctx, sh| {
        for (class, r) in [("iso", ROUTES[0]), ("iso", ROUTES[3]), ("post", ROUTES[0])] {
            let effect = format!("{r}\nr_o = 0.55");
            let plain = scene("ios", class, &effect);
            let leap = parse_in_folder(&text("ios", class, &effect, "[accel]\nleaping = \"distance\""), "leap")
                .unwrap_or_else(|e| panic!("{e}"));
            let (a, b) = (Prepared::new(&plain).unwrap(), Prepared::new(&leap).unwrap());
            let (ga, gb) = (gpu_render(ctx, sh, &plain, &a), gpu_render(ctx, sh, &leap, &b));
            let err = ga.image.error(&gb.image, VISIBLE);
            assert_eq!(err.max_abs, 0.0, "{r}: leaping changed the image: {err}");
            assert_eq!(reference(&plain, &a).error(&reference(&leap, &b), VISIBLE).max_abs, 0.0, "{r}: reference");
            check_against_reference(ctx, sh, &leap, tol(class, r), 0.05);
            let count = |s: &Scene, p: &Prepared| -> u64 {
                let mut s = s.clone();
                s.count_samples = true;
                gpu_render(ctx, sh, &s, p).sample_counts.expect("sample counts").iter().map(|&n| n as u64).sum()
            };
            let (na, nb) = (count(&plain, &a), count(&leap, &b));
            eprintln!("{r}: samples {na} plain, {nb} leaping");
            assert!(nb * 10 < na * 9, "{r}: leaping must save samples: {nb} vs {na}");
        }
    });
}

/// The proxy is the volume's box and the region lies inside the field: a displacement whose
/// region reaches the box faces (r_o below the field's value there) renders as the twin does,
/// which marches the whole box, and its coverage only grows with the height: displaced points
/// outward of the original surface are drawn, not clipped.
#[test]
fn nothing_displaced_outward_is_clipped_by_the_proxy() {
    with_gpu(|ctx, sh| {
        let effect = |h: f64| format!("map = \"bumps\"\nr_i = 0.59\nr_o = 0.2\nheight = {h}\nsharpness = 8.0");
        let flat = scene("ios", "iso", &effect(0.0));
        let high = scene("ios", "iso", &effect(1.0));
        let prep = Prepared::new(&high).unwrap();
        // The region reaches the box: the field is below r_o only in the box's corners.
        let f = &prep.field;
        let face_centre = f.values[f.dims[0] / 2 + f.dims[0] * (f.dims[1] / 2)];
        assert!(face_centre > 0.2, "the region must reach the box face: field {face_centre} there");
        let (g_flat, r_flat) = gpu_and_twin(ctx, sh, &flat);
        let (g_high, r_high) = gpu_and_twin(ctx, sh, &high);
        let covered = |i: &RgbaImage| i.data.iter().map(|p| p[3] > 0.5).collect::<Vec<bool>>();
        let (cf, ch) = (covered(&g_flat), covered(&g_high));
        assert!(cf.iter().zip(&ch).all(|(f, h)| !f || *h), "every pixel of the flat surface stays covered");
        let grown = ch.iter().filter(|c| **c).count() as i64 - cf.iter().filter(|c| **c).count() as i64;
        assert!(grown > 100, "the displaced silhouette grows outward: {grown} pixels");
        let (rf, rh) = (covered(&r_flat), covered(&r_high));
        let mismatch = |a: &[bool], b: &[bool]| a.iter().zip(b).filter(|(x, y)| x != y).count();
        assert!(mismatch(&ch, &rh) <= 40, "GPU and twin coverage differ in {} pixels", mismatch(&ch, &rh));
        assert!(mismatch(&cf, &rf) <= 40, "GPU and twin coverage differ in {} pixels", mismatch(&cf, &rf));
    });
}

#[test]
fn what_the_effect_refuses_is_refused_by_name() {
    let refuse = |t: &str| parse_in_folder(t, "bad").unwrap_err();
    // Swapped radii.
    let e = refuse(&text("ios", "iso", "r_i = 0.4", ""));
    assert!(e.contains("effects[0].r_i") && e.contains("invert"), "{e}");
    // Leaping over pre-integrated slabs is not exact.
    let e = refuse(&text("ios", "pre", "", "[accel]\nleaping = \"distance\""));
    assert!(e.contains("accel.leaping"), "{e}");
    // TF skipping does not see the density stage.
    let e = refuse(&text("ios", "iso", "", "[accel]\nskipping = \"tf\""));
    assert!(e.contains("accel.skipping") && e.contains("`displacement`"), "{e}");
    // Leaping is for IOS iso only.
    let e = refuse(&text("ios", "multi-iso", "", "[accel]\nleaping = \"distance\""));
    assert!(e.contains("accel.leaping"), "{e}");
    // An image map needs its image.
    let e = refuse(&text("ios", "iso", "map = \"image\"", ""));
    assert!(e.contains("effects[0].path") && e.contains("needs `path`"), "{e}");
    let e = refuse(&text("ios", "iso", "map = \"image\"\npath = \"nope.png\"", ""));
    assert!(e.contains("effects[0].path") && e.contains("nope.png"), "{e}");
}
