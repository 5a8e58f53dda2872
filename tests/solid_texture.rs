//! Solid textures (thesis Sect. 4.2) through the `albedo` stage, on every technique and
//! classification the effect declares, with pre-computed (Sect. 4.1.1) and locally
//! evaluated (4.1.2) noise, against the f64 twin; a shifted noise lattice must fail the same
//! comparison; only what a scene calls for is compiled and allocated.

mod common;
use common::*;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

/// The shared effect scene with a solid texture (its common parameters, then `effect`).
fn scene(technique: &str, class: &str, effect: &str) -> Scene {
    let effect = format!(
        "[[effects]]\nkind = \"solid-texture\"\nscale = 3.0\ncolor_a = [0.95, 0.9, 0.8]\ncolor_b = [0.1, 0.2, 0.6]\n{effect}"
    );
    parse(&effect_scene_text(technique, class, &effect), "solid-texture test", None, &[])
        .unwrap_or_else(|e| panic!("{e}"))
}

const NOISES: &[&str] = &[
    "pattern = \"marble\"\nnoise = \"precomputed\"\nblock = \"octaves4\"",
    "pattern = \"marble\"\nnoise = \"local\"\noctaves = 4",
];

#[test]
fn every_technique_and_classification_matches_the_twin() {
    effect_everywhere(NOISES, scene);
}

#[test]
fn every_pattern_and_noise_route_matches_the_twin() {
    let routes = [
        "pattern = \"wood\"\nnoise = \"precomputed\"\nblock = \"noise\"",
        "pattern = \"wood\"\nnoise = \"local\"",
        "pattern = \"bozo\"\nnoise = \"precomputed\"\nblock = \"octaves4\"",
        "pattern = \"turbulence\"\nnoise = \"precomputed\"\nblock = \"noise\"\noctaves = 4",
        "pattern = \"turbulence\"\nnoise = \"precomputed\"\nblock = \"turbulence\"\noctaves = 8",
        "pattern = \"turbulence\"\nnoise = \"local\"\noctaves = 8",
        "pattern = \"marble\"\nnoise = \"local\"\ndomain = \"4d\"",
    ];
    with_gpu(|ctx, sh| {
        for r in routes {
            let mut s = scene("ios", "iso", r);
            s.time = 1.75;
            eprintln!("{}", r.replace('\n', " "));
            check_against_reference(ctx, sh, &s, effect_tolerance("iso"), 0.05);
        }
    });
}

/// The same comparison with the twin's noise lattice shifted by half a cell must fail:
/// the tolerance sees the texture, not only the surface under it.
#[test]
fn a_shifted_noise_lattice_fails() {
    with_gpu(|ctx, sh| {
        for noise in NOISES {
            let s = scene("ios", "iso", noise);
            let prep = Prepared::new(&s).unwrap();
            let gpu = gpu_render(ctx, sh, &s, &prep);
            let mut shifted = s.clone();
            shifted.effects[0].params.insert("offset".into(), toml::Value::try_from([0.5, 0.5, 0.0]).unwrap());
            let prep_shifted = Prepared::new(&shifted).unwrap();
            let wrong = reference(&shifted, &prep_shifted);
            let err = gpu.image.error(&wrong, VISIBLE);
            let tol = effect_tolerance("iso");
            assert!(
                err.rmse > tol.rmse || err.pct_over > tol.pct_over,
                "a half-cell lattice shift passed the tolerance ({noise}): {err}"
            );
            let right = reference(&s, &prep);
            let ok = gpu.image.error(&right, VISIBLE);
            assert!(ok.rmse < err.rmse / 2.0, "the unshifted twin must be much closer: {ok} vs {err}");
        }
    });
}

/// (resource "name kind", fragment SPIR-V) as built, checked against the plan.
fn built(ctx: &voltex::vk::Context, sh: &voltex::vk::ShaderCompiler, s: &Scene) -> (Vec<String>, Vec<u32>) {
    let (resources, spirv) = common::built(ctx, sh, s);
    (resources.iter().map(|x| format!("{} {}", x.name, x.kind)).collect(), spirv)
}

#[test]
fn only_what_the_scene_calls_for_is_built() {
    with_gpu(|ctx, sh| {
        let plain = Scene { effects: vec![], ..scene("ios", "iso", "") };
        let (names, spirv) = built(ctx, sh, &plain);
        assert!(!names.iter().any(|n| n.contains("effect")), "{names:?}");
        assert!(!spirv_contains(&spirv, "noise_grad3") && !spirv_contains(&spirv, "solid_texture"));

        let (names, spirv) = built(ctx, sh, &scene("ios", "iso", NOISES[0]));
        let tex: Vec<_> = names.iter().filter(|n| n.starts_with("effect texture")).collect();
        assert_eq!(tex.len(), 1, "{names:?}");
        assert!(tex[0].contains("TYPE_3D 64x64x64 R32G32B32A32_SFLOAT"), "{tex:?}");
        assert!(spirv_contains(&spirv, "solid_texture_albedo"));
        assert!(!spirv_contains(&spirv, "noise_grad3"), "pre-computed noise compiles no local noise");

        let (names, spirv) = built(ctx, sh, &scene("oop", "post", NOISES[1]));
        let tex: Vec<_> = names.iter().filter(|n| n.starts_with("effect texture")).collect();
        assert_eq!(tex.len(), 1, "local noise owns only its permutation table: {names:?}");
        assert!(tex[0].contains("solid_texture_perm TYPE_1D 256x1x1 R32_SFLOAT"), "{tex:?}");
        assert!(spirv_contains(&spirv, "noise_grad3"), "local noise is compiled in");

        let (names, _) =
            built(ctx, sh, &scene("iom", "pre", "noise = \"precomputed\"\nblock = \"noise\"\nblock_size = 32"));
        assert!(names.iter().any(|n| n.contains("TYPE_3D 32x32x32 R32_SFLOAT")), "{names:?}");
    });
}

/// An `albedo` stage does not change what is sampled, so distance-field leaping and TF
/// skipping stay exact: identical images with and without them.
#[test]
fn leaping_and_skipping_stay_exact_under_a_solid_texture() {
    with_gpu(|ctx, sh| {
        let base = "technique = \"ios\"\nclassification = \"iso\"\niso = 0.59\nsamples = 128\nvolume_precision = \"float32\"\n\
                    [dataset]\nkind = \"sphere-dist\"\nsize = 48\ninvert = true\n[viewport]\nwidth = 64\nheight = 64\n\
                    [[effects]]\nkind = \"solid-texture\"\npattern = \"wood\"\nnoise = \"local\"\n";
        for extra in ["accel.leaping=\"distance\"", "accel.skipping=\"tf\""] {
            let (plain, fast) = scene_pair(base, "leap test", &[], extra);
            let (a, b) = (Prepared::new(&plain).unwrap(), Prepared::new(&fast).unwrap());
            let (ia, ib) = (gpu_render(ctx, sh, &plain, &a), gpu_render(ctx, sh, &fast, &b));
            let e = ia.image.error(&ib.image, 0.0);
            assert_eq!(e.max_abs, 0.0, "{extra} changed a solid-textured image: {e}");
            assert!(ia.image.coverage() > 0.1);
        }
    });
}

#[test]
fn bad_parameters_are_refused_by_name() {
    let bad = |effect: &str| {
        let text = format!(
            "classification = \"iso\"\n[dataset]\nkind = \"bucky\"\nsize = 16\n[[effects]]\nkind = \"solid-texture\"\n{effect}\n"
        );
        parse(&text, "bad.toml", None, &[]).unwrap_err().to_string()
    };
    let e = bad("pattern = \"marbel\"");
    assert!(e.contains("effects[0].pattern") && e.contains("did you mean `marble`"), "{e}");
    let e = bad("pattern = \"wood\"\nblock = \"turbulence\"");
    assert!(e.contains("effects[0].block") && e.contains("plain noise"), "{e}");
    let e = bad("octaves = 6");
    assert!(e.contains("effects[0].octaves") && e.contains("octaves4"), "{e}");
    let e = bad("domain = \"4d\"");
    assert!(e.contains("effects[0].domain") && e.contains("local"), "{e}");
    let e = bad("scale = \"big\"");
    assert!(e.contains("effects[0].scale") && e.contains("expected a number"), "{e}");
    let e = bad("color_a = [1, 2, 0]");
    assert!(e.contains("effects[0].color_a") && e.contains("outside"), "{e}");
}

/// `voltex effects` is generated from the registry: every effect, stage and parameter.
#[test]
fn voltex_effects_lists_every_registered_parameter() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_voltex")).arg("effects").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for d in voltex::scene::effects::REGISTRY {
        assert!(text.contains(&format!("kind = \"{}\"", d.kind)), "{text}");
        for p in d.params {
            assert!(
                text.contains(&format!("  {} ", p.name)) || text.contains(&format!("  {} =", p.name)),
                "{}",
                p.name
            );
        }
    }
}
