//! Hypertexture on a distance field (thesis Sect. 4.3) through the `density` stage: every
//! DMF against its f64 twin, on every technique and soft-region classification it declares;
//! distance leaping up to the soft region leaves the image unchanged; a wrong bias fails the
//! comparison; swapped radii and leaping past a displacing DMF are refused by name.

mod common;
use common::*;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

/// A 40^3 SphereDist (inverted: high inside, the surface near 0.596) with a soft region
/// from r_i = 0.59 out to r_o = 0.45 (about 0.12 of the box), the fire TF, 64^2.
fn text(technique: &str, class: &str, effect: &str, extra: &str) -> String {
    // The shared soft region, for the keys `effect` does not set itself.
    let mut defaults = String::new();
    for (k, v) in [("r_i", "0.59"), ("r_o", "0.45"), ("frequency", "6.0")] {
        if !effect.lines().any(|l| l.split('=').next().map(str::trim) == Some(k)) {
            defaults.push_str(&format!("{k} = {v}\n"));
        }
    }
    format!(
        "technique = \"{technique}\"\nclassification = \"{class}\"\nsamples = 96\ntf = \"fire\"\n{extra}\n\
         [dataset]\nkind = \"sphere-dist\"\nsize = 40\ninvert = true\n\
         [viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 30\npitch = 20\n\
         [[effects]]\nkind = \"hypertexture\"\n{defaults}{effect}\n"
    )
}

/// GPU against twin: the measured worst over these tests is RMSE 8e-5, max 0.009 (lavapipe,
/// Mesa 22.3.6); the bound leaves room for other drivers and still fails a bias of 0.4 for
/// 0.5 (`a_wrong_bias_fails`).
const TOL: Tolerance = Tolerance { rmse: 1e-3, max_abs: 0.03, pct_over: 0.5 };

fn scene(technique: &str, class: &str, effect: &str) -> Scene {
    parse(&text(technique, class, effect, ""), "hypertexture test", None, &[]).unwrap_or_else(|e| panic!("{e}"))
}

const DMFS: &[&str] = &[
    "dmf = \"none\"",
    "dmf = \"fireball\"",
    "dmf = \"fire\"",
    "dmf = \"electric-storm\"",
    "dmf = \"melt\"\nmelt_axis = \"y\"",
    "dmf = \"melt\"\nmelt_axis = \"x\"\nmelt_direction = \"down\"",
    "dmf = \"perlin-fire\"",
    "dmf = \"fur\"\nfrequency = 24.0",
    "dmf = \"curly-fur\"\nfrequency = 24.0\ncurl = 0.05",
];

/// Every DMF on every technique and soft-region classification it declares.
#[test]
fn every_dmf_matches_its_twin() {
    effect_everywhere_of(DMFS);
}

#[test]
fn every_technique_and_soft_region_classification_matches_the_twin() {
    effect_everywhere_of(&["dmf = \"fireball\"\nbias = 0.3\ngain = 0.7", "dmf = \"fur\"\nfrequency = 24.0"]);
}

/// The mixed mode (Sect. 4.3.5): the lit iso-surface at r_i inside the soft region, per
/// sample when post-classified, placed in its slab by Eq 3.7 when pre-integrated.
#[test]
fn the_mixed_mode_matches_the_twin_everywhere() {
    effect_everywhere_of(&[
        "dmf = \"fireball\"\nsurface = true\nr_o = 0.52",
        "dmf = \"fur\"\nfrequency = 24.0\nsurface = true",
    ]);
}

/// Lit soft regions with the correct gradient (Sect. 4.3.2): normals from central
/// differences of the modulated density, against the twin; and they are not the stored
/// field's normals (the twin lit with those must fail the comparison).
#[test]
fn soft_regions_lit_by_the_modulated_density_match_the_twin() {
    effect_everywhere_of(&["dmf = \"fireball\"\nsoft_normal = \"density\"\nfrequency = 4.0"]);
    with_gpu(|ctx, sh| {
        let s = scene("ios", "post", "dmf = \"fireball\"\nsoft_normal = \"density\"\nfrequency = 4.0");
        let prep = Prepared::new(&s).unwrap();
        let gpu = gpu_render(ctx, sh, &s, &prep);
        let mut field = s.clone();
        field.effects[0].params.insert("soft_normal".into(), toml::Value::String("field".into()));
        let pf = Prepared::new(&field).unwrap();
        let err = gpu.image.error(&reference(&field, &pf), VISIBLE);
        assert!(TOL.violations(&err).is_some(), "the field's normals passed for the density's: {err}");
    });
}

/// Lumpy fire (Eq 4.14) changes the TF's opacity by the fire density and k: on every
/// technique and soft-region classification against the twin (whose TF is the same), and
/// it is not plain fire.
#[test]
fn lumpy_fire_matches_the_twin_and_is_not_fire() {
    // Eq 4.14 keeps opacity only where lut_a(f) > f + k: a TF near-opaque from low densities.
    let dir = std::env::temp_dir().join(format!("voltex-lumpy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let tf = dir.join("lumps.tf");
    std::fs::write(&tf, "0.0 0 0 0 0\n0.02 0.6 0.1 0.0 0.9\n0.5 1.0 0.5 0.1 0.95\n1.0 1.0 0.9 0.6 1.0\n").unwrap();
    let with_tf = |s: Scene| Scene { tf: tf.to_string_lossy().into_owned(), ..s };
    with_gpu(|ctx, sh| {
        for technique in ["ios", "oop", "iom"] {
            for class in ["post", "pre"] {
                let s = with_tf(scene(technique, class, "dmf = \"lumpy-fire\"\nlump = 0.3"));
                check_against_reference(ctx, sh, &s, TOL, 0.05);
            }
        }
        let lumpy = with_tf(scene("ios", "post", "dmf = \"lumpy-fire\"\nlump = 0.3"));
        let fire = with_tf(scene("ios", "post", "dmf = \"fire\""));
        let (pl, pf) = (Prepared::new(&lumpy).unwrap(), Prepared::new(&fire).unwrap());
        let e = gpu_render(ctx, sh, &lumpy, &pl).image.error(&gpu_render(ctx, sh, &fire, &pf).image, VISIBLE);
        assert!(e.rmse > 0.01, "lumpy fire must thin the fire: {e}");
    });
    std::fs::remove_dir_all(&dir).ok();
}

/// The thesis's bias and gain tables (Fig 4.13) against the twin sampling the same texels,
/// and close to the functions they tabulate.
#[test]
fn bias_and_gain_tables_match_the_twin_and_the_functions() {
    effect_everywhere_of(&["dmf = \"fireball\"\nbias = 0.3\ngain = 0.7\nshaping = \"table\""]);
    with_gpu(|ctx, sh| {
        let t = scene("ios", "post", "dmf = \"fireball\"\nbias = 0.3\ngain = 0.7\nshaping = \"table\"");
        let f = scene("ios", "post", "dmf = \"fireball\"\nbias = 0.3\ngain = 0.7");
        let (pt, pf) = (Prepared::new(&t).unwrap(), Prepared::new(&f).unwrap());
        let e = gpu_render(ctx, sh, &t, &pt).image.error(&gpu_render(ctx, sh, &f, &pf).image, VISIBLE);
        eprintln!("table against function: {e}");
        assert!(e.rmse < 0.01, "the tables tabulate the functions: {e}");
    });
}

/// The surface is really there: with it, the centre of the frame is the lit surface colour
/// (opaque), without it the soft region's colour shows through.
#[test]
fn the_mixed_mode_draws_an_opaque_surface() {
    with_gpu(|ctx, sh| {
        let with = scene("ios", "pre", "dmf = \"fur\"\nfrequency = 24.0\nsurface = true");
        let without = scene("ios", "pre", "dmf = \"fur\"\nfrequency = 24.0");
        let (pw, po) = (Prepared::new(&with).unwrap(), Prepared::new(&without).unwrap());
        let (a, b) = (gpu_render(ctx, sh, &with, &pw).image, gpu_render(ctx, sh, &without, &po).image);
        let centre = |img: &voltex::frame::RgbaImage| img.data[(32 * img.width + 32) as usize];
        assert!(centre(&a)[3] > 0.999, "the surface is opaque: {:?}", centre(&a));
        assert!(centre(&b)[3] < 0.999, "fur alone lets light through: {:?}", centre(&b));
    });
}

fn effect_everywhere_of(routes: &[&str]) {
    with_gpu(|ctx, sh| {
        for technique in ["ios", "oop", "iom"] {
            for class in ["post", "pre"] {
                for r in routes {
                    eprintln!("{technique} {class} {}", r.replace('\n', " "));
                    check_against_reference(ctx, sh, &scene(technique, class, r), TOL, 0.05);
                }
            }
        }
    });
}

/// Time moves the noise domain (Eq 4.15): far from 0 the GPU's offset is reduced by the
/// noise's period in f64 and must still agree with the twin, which moves it in full.
#[test]
fn time_far_from_zero_moves_the_domain_as_the_twin_does() {
    with_gpu(|ctx, sh| {
        let mut s = scene("ios", "post", "dmf = \"fireball\"\nvelocity = [0.7, 0.3, -1.1]");
        s.time = 999_999.37;
        check_against_reference(ctx, sh, &s, TOL, 0.05);
    });
}

/// Eq 4.15's rotation (a keyable angle and a spin over time) and 4D noise with time as the
/// fourth axis (Sect. 4.4.2), near t = 0 and far from it, against the twin; and a quarter
/// turn of the domain must fail the comparison with the unturned twin.
#[test]
fn the_domain_turns_and_4d_noise_moves_with_time_as_the_twin_does() {
    with_gpu(|ctx, sh| {
        for (t, dmf) in [
            (1.25, "dmf = \"fireball\"\nrotation_axis = [0.3, 1.0, 0.2]\nrotation = 30.0\nspin = 45.0"),
            (1.25, "dmf = \"fireball\"\ndomain = \"4d\"\nspeed = 0.7"),
            (999_999.37, "dmf = \"fur\"\nfrequency = 24.0\ndomain = \"4d\"\nspin = 12.5\nphase = 3.0"),
            // Eq 4.16: stacked 3D blocks of 4D noise, frame floor(phase + speed t) = 13 of 6
            // blocks (mirrored), and far from 0 (the phase reduced by the stack's period).
            (4.2, "dmf = \"fireball\"\ndomain = \"4d\"\nnoise = \"stacked\"\nblocks = 6\nphase = 10.0\nspeed = 0.8"),
            (999_999.37, "dmf = \"fireball\"\ndomain = \"4d\"\nnoise = \"stacked\"\nblocks = 5\nspeed = 1.3"),
        ] {
            let mut s = scene("ios", "post", dmf);
            s.time = t;
            eprintln!("t = {t}: {}", dmf.replace('\n', " "));
            check_against_reference(ctx, sh, &s, TOL, 0.05);
        }
        // Another frame of the stack must fail the comparison with this one.
        let mut a = scene("ios", "post", "dmf = \"fireball\"\ndomain = \"4d\"\nnoise = \"stacked\"\nphase = 2.0");
        a.time = 0.0;
        let pa = Prepared::new(&a).unwrap();
        let ga = gpu_render(ctx, sh, &a, &pa);
        let mut b = a.clone();
        b.effects[0].params.insert("phase".into(), toml::Value::Float(3.0));
        let pb = Prepared::new(&b).unwrap();
        let err = ga.image.error(&reference(&b, &pb), VISIBLE);
        assert!(TOL.violations(&err).is_some(), "the next frame of the stack passed as this one: {err}");
        let turned = scene("ios", "post", "dmf = \"fireball\"\nrotation = 90.0");
        let prep = Prepared::new(&turned).unwrap();
        let gpu = gpu_render(ctx, sh, &turned, &prep);
        let plain = scene("ios", "post", "dmf = \"fireball\"");
        let pp = Prepared::new(&plain).unwrap();
        let err = gpu.image.error(&reference(&plain, &pp), VISIBLE);
        assert!(TOL.violations(&err).is_some(), "a quarter turn of the domain passed as none: {err}");
    });
}

/// Sect. 4.3.6: leaping over the distance to the soft region's outer boundary r_o never
/// leaps into it: the images with and without leaping are identical, with fewer samples.
#[test]
fn leaping_up_to_the_soft_region_leaves_the_image_unchanged() {
    with_gpu(|ctx, sh| {
        // A thin soft region (out to about 0.37 of the box) leaves room to leap over.
        for dmf in [
            "dmf = \"fireball\"\nr_o = 0.57",
            "dmf = \"fur\"\nfrequency = 24.0\nr_o = 0.57",
            "dmf = \"none\"\nbias = 0.8\nr_o = 0.57",
            "dmf = \"fireball\"\nr_o = 0.57\nsurface = true",
        ] {
            let plain = scene("ios", "post", dmf);
            let leap = parse(
                &text("ios", "post", dmf, "[accel]\nleaping = \"distance\""),
                "hypertexture leaping test",
                None,
                &[],
            )
            .unwrap_or_else(|e| panic!("{e}"));
            let (a, b) = (Prepared::new(&plain).unwrap(), Prepared::new(&leap).unwrap());
            let (ga, gb) = (gpu_render(ctx, sh, &plain, &a), gpu_render(ctx, sh, &leap, &b));
            let err = ga.image.error(&gb.image, VISIBLE);
            assert_eq!(err.max_abs, 0.0, "{dmf}: leaping changed the image: {err}");
            let (ra, rb) = (reference(&plain, &a), reference(&leap, &b));
            assert_eq!(ra.error(&rb, VISIBLE).max_abs, 0.0, "{dmf}: leaping changed the reference");
            check_against_reference(ctx, sh, &leap, TOL, 0.05);
            let count = |s: &Scene, p: &Prepared| -> u64 {
                let mut s = s.clone();
                s.count_samples = true;
                gpu_render(ctx, sh, &s, p).sample_counts.expect("sample counts").iter().map(|&n| n as u64).sum()
            };
            let (na, nb) = (count(&plain, &a), count(&leap, &b));
            eprintln!("{dmf}: samples {na} plain, {nb} leaping");
            assert!(nb * 10 < na * 9, "{dmf}: leaping must save samples: {nb} vs {na}");
        }
    });
}

/// The comparison sees the soft region's shaping: a twin with another bias must fail it.
#[test]
fn a_wrong_bias_fails() {
    with_gpu(|ctx, sh| {
        for dmf in ["dmf = \"fireball\"", "dmf = \"none\""] {
            let s = scene("ios", "post", dmf);
            let prep = Prepared::new(&s).unwrap();
            let gpu = gpu_render(ctx, sh, &s, &prep);
            let mut wrong = s.clone();
            wrong.effects[0].params.insert("bias".into(), toml::Value::Float(0.4));
            let wrong_prep = Prepared::new(&wrong).unwrap();
            let err = gpu.image.error(&reference(&wrong, &wrong_prep), VISIBLE);
            let tol = TOL;
            assert!(tol.violations(&err).is_some(), "bias 0.4 against 0.5 passed the tolerance ({dmf}): {err}");
            let ok = gpu.image.error(&reference(&s, &prep), VISIBLE);
            assert!(ok.rmse < err.rmse / 2.0, "the right twin must be much closer: {ok} vs {err}");
        }
    });
}

#[test]
fn swapped_radii_are_refused_by_name() {
    let e = parse(&text("ios", "post", "r_i = 0.4", ""), "t", None, &[]).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("effects[0].r_i"), "{e}");
    assert!(e.message.contains("r_o") && e.message.contains("invert"), "{e}");
}

#[test]
fn leaping_is_refused_where_it_would_not_be_exact() {
    // Melt and Perlin's fire look the volume up again at a displaced position.
    for dmf in ["dmf = \"melt\"", "dmf = \"perlin-fire\""] {
        let e = parse(&text("ios", "post", dmf, "[accel]\nleaping = \"distance\""), "t", None, &[]).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("accel.leaping"), "{dmf}: {e}");
        assert!(e.message.contains("`hypertexture`") && e.message.contains("off"), "{dmf}: {e}");
    }
    // Pre-integrated slabs and other techniques do not leap.
    let e = parse(&text("oop", "post", "", "[accel]\nleaping = \"distance\""), "t", None, &[]).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("accel.leaping"), "{e}");
    // A TF visible at density 0 would be skipped over: refused when the TF is known.
    let dir = std::env::temp_dir().join(format!("voltex-ht-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let tf = dir.join("fog.tf");
    std::fs::write(&tf, "0.0 0.5 0.5 0.5 0.1\n1.0 1.0 1.0 1.0 1.0\n").unwrap();
    let s = parse(
        &text("ios", "post", "", "[accel]\nleaping = \"distance\""),
        "t",
        None,
        &[format!("tf={}", tf.display())],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let e = Prepared::new(&s).err().expect("a TF visible at 0 must refuse leaping");
    let e = e.to_string();
    assert!(e.contains("accel.leaping") && e.contains("alpha"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn iso_classifications_are_refused_by_name() {
    let e = parse(&text("ios", "iso", "", ""), "t", None, &[]).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("effects[0]"), "{e}");
}
