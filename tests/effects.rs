//! The effect plug-in point on the GPU: a scene without an effect has none of its code in
//! the SPIR-V and none of its resources; with it, the effect is compiled, allocated, and
//! agrees with its f64 twin in the reference.

mod common;
use common::*;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

/// A small scene; `extra` is TOML that may start with top-level keys, then tables.
fn scene(extra: &str) -> Scene {
    let text = format!(
        "samples = 96\n{extra}\n[dataset]\nkind = \"hydrogen\"\nsize = 32\n[viewport]\nwidth = 80\nheight = 80\n"
    );
    parse(&text, "test", None, &[]).unwrap()
}

/// (resource names, fragment SPIR-V) as built, checked against the plan.
fn built(ctx: &voltex::vk::Context, sh: &voltex::vk::ShaderCompiler, s: &Scene) -> (Vec<String>, Vec<u32>) {
    let (resources, spirv) = common::built(ctx, sh, s);
    (resources.iter().map(|x| x.name.clone()).collect(), spirv)
}

#[test]
fn unused_effects_are_neither_compiled_nor_allocated() {
    with_gpu(|ctx, sh| {
        let (names, spirv) = built(ctx, sh, &scene(""));
        assert!(!names.iter().any(|n| n.contains("effect")), "{names:?}");
        assert!(!spirv_contains(&spirv, "depth_cue"), "depth-cue code compiled into a scene without it");
        assert!(!spirv_contains(&spirv, "EffectParams"));

        let (names, spirv) = built(ctx, sh, &scene("[[effects]]\nkind = \"depth-cue\"\n"));
        assert!(names.iter().any(|n| n == "effect params (uniform)"), "{names:?}");
        assert!(spirv_contains(&spirv, "EffectParams"), "the effect's uniform block is in the SPIR-V");
        let variants: Vec<String> = sh.compiled_variants().iter().map(|v| v.to_string()).collect();
        assert!(variants.iter().any(|v| v.contains("-DEFFECTS=depth-cue")), "{variants:?}");
        assert!(variants.iter().any(|v| v.contains("ios.frag") && !v.contains("EFFECTS")), "{variants:?}");
    });
}

#[test]
fn depth_cue_matches_its_reference_twin_and_changes_the_image() {
    const TOL: Tolerance = Tolerance { rmse: 5e-4, max_abs: 0.02, pct_over: 0.1 };
    with_gpu(|ctx, sh| {
        for class in ["post", "iso"] {
            let cue = scene(&format!(
                "classification = \"{class}\"\niso = 0.3\n[camera]\nyaw = 50\npitch = 20\n[[effects]]\nkind = \"depth-cue\"\nstrength = 0.8\n"
            ));
            check_against_reference(ctx, sh, &cue, if class == "iso" { common::ISO_TOL } else { TOL }, 0.05);
            let plain = Scene { effects: vec![], ..cue.clone() };
            let prep = Prepared::new(&cue).unwrap();
            let a = gpu_render(ctx, sh, &cue, &prep);
            let b = gpu_render(ctx, sh, &plain, &prep);
            let e = a.image.error(&b.image, VISIBLE);
            assert!(e.rmse > TOL.rmse, "{class}: depth cue at strength 0.8 must change the image: {e}");
        }
    });
}
