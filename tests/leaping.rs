//! Distance-field empty-space leaping (IOS iso): with leaping on, images equal the images
//! without it, on thin features, grazing views, anisotropic volumes and iso-values at voxel
//! values; both step rules; fewer samples; and an over-eager leap is caught.

mod common;
use common::*;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

fn scene(base: &str, set: &[&str]) -> Scene {
    let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    parse(base, "leap", None, &o).unwrap_or_else(|e| panic!("{e}"))
}

const SPHERES: &str = "classification = \"iso\"\niso = 0.54\nsamples = 256\nvolume_precision = \"float32\"\n[dataset]\nkind = \"sphere-meso\"\ndims = [64, 64, 8]\ninvert = true\n[viewport]\nwidth = 64\nheight = 64\n[camera]\npitch = 50.0\nzoom = 1.3\n";
const BUCKY: &str = "classification = \"iso\"\niso = 0.4\nsamples = 192\n[dataset]\nkind = \"bucky\"\nsize = 32\n[viewport]\nwidth = 64\nheight = 64\n";
const STEPS: &str = "classification = \"iso\"\niso = 0.33333333333333331\nsamples = 160\n[dataset]\nkind = \"steps\"\ndims = [24, 20, 13]\nlevels = 4\nspacing = [1.0, 1.0, 2.0]\n[viewport]\nwidth = 64\nheight = 64\n";

/// Render with and without leaping; the images must be identical (leaps land on the same
/// sample grid and never skip the first hit).
fn same_with_and_without(
    ctx: &voltex::vk::Context,
    sh: &voltex::vk::ShaderCompiler,
    base: &str,
    set: &[&str],
) -> (f64, f64) {
    let (a, b) = scene_pair(base, "leap", set, "accel.leaping=distance");
    let (pa, pb) = (Prepared::new(&a).unwrap(), Prepared::new(&b).unwrap());
    let (ia, ib) = (gpu_render(ctx, sh, &a, &pa).image, gpu_render(ctx, sh, &b, &pb).image);
    let e = ib.error(&ia, VISIBLE);
    assert!(e.max_abs == 0.0, "{set:?}: leaping changed the image: {e}");
    check_against_reference(ctx, sh, &b, ISO_TOL, 0.01);
    let mean = |s: &Scene, p: &Prepared| {
        let r = voltex::reference::render(s, p);
        r.samples.iter().map(|&n| n as f64).sum::<f64>() / r.samples.iter().filter(|&&n| n > 0).count().max(1) as f64
    };
    (mean(&a, &pa), mean(&b, &pb))
}

#[test]
fn leaping_never_changes_the_image() {
    with_gpu(|ctx, sh| {
        for rule in ["max", "threshold"] {
            let r = format!("accel.leap_rule={rule}");
            // Thin features: small spheres in a thin slab.
            same_with_and_without(ctx, sh, SPHERES, &[&r]);
            // Empty space around the atoms: leaping saves samples.
            let (without, with) = same_with_and_without(ctx, sh, BUCKY, &[&r, "camera.yaw=20"]);
            eprintln!("{rule}: samples per ray {without:.1} -> {with:.1}");
            assert!(with < 0.8 * without, "leaping must save samples: {without} -> {with}");
            // Grazing views: nearly edge-on.
            same_with_and_without(ctx, sh, SPHERES, &[&r, "camera.pitch=88", "camera.yaw=3"]);
            same_with_and_without(ctx, sh, BUCKY, &[&r, "camera.yaw=45", "camera.pitch=35.26"]);
            // Anisotropic 1:1:2 spacing, odd sizes, an iso-value equal to a voxel value.
            same_with_and_without(ctx, sh, STEPS, &[&r, "camera.yaw=60", "camera.pitch=20"]);
            // Perspective from close by.
            same_with_and_without(ctx, sh, BUCKY, &[&r, "camera.projection=perspective", "camera.distance=1.2"]);
        }
    });
}

/// The thesis's precomputed 1D leap table in place of in-shader arithmetic: images still
/// equal the images without leaping, and it leaps nearly as far (it is conservative by up to
/// one distance bin).
#[test]
fn leap_table_never_changes_the_image() {
    with_gpu(|ctx, sh| {
        for rule in ["max", "threshold"] {
            let r = format!("accel.leap_rule={rule}");
            same_with_and_without(ctx, sh, SPHERES, &[&r, "accel.leap_lut=true"]);
            same_with_and_without(ctx, sh, STEPS, &[&r, "accel.leap_lut=true", "camera.yaw=60", "camera.pitch=20"]);
            let (_, arithmetic) = same_with_and_without(ctx, sh, BUCKY, &[&r, "camera.yaw=20"]);
            let (without, table) = same_with_and_without(ctx, sh, BUCKY, &[&r, "camera.yaw=20", "accel.leap_lut=true"]);
            eprintln!("{rule}: samples per ray {without:.1}, arithmetic {arithmetic:.1}, table {table:.1}");
            assert!(table < 0.8 * without, "the table must leap: {without} -> {table}");
        }
        // The GPU's own counter: the table takes as many samples as the arithmetic, within
        // 10%, and never fewer but where the two round differently: the table holds the leap
        // of each bin's lower end in f64, the shader's arithmetic rounds in f32, so where a
        // free distance lies within f32 rounding of a whole number of steps the table's ceil
        // may pass one sample more (8 of 41064 samples here; both images equal the image
        // without leaping, above).
        let count = |set: &[&str]| {
            let mut s = scene(BUCKY, set);
            s.count_samples = true;
            let p = Prepared::new(&s).unwrap();
            let f = gpu_render(ctx, sh, &s, &p);
            voxel_sum(f.sample_counts.as_ref().unwrap())
        };
        let a = count(&["camera.yaw=20", "accel.leaping=distance"]);
        let t = count(&["camera.yaw=20", "accel.leaping=distance", "accel.leap_lut=true"]);
        assert!(t as f64 >= 0.999 * a as f64 && (t as f64) < 1.1 * a as f64, "arithmetic {a} samples, table {t}");
    });
}

fn voxel_sum(v: &[u32]) -> u64 {
    v.iter().map(|&c| c as u64).sum()
}

/// Leap cells (`accel.leap_cell`): each voxel holds the smallest distance of its cell, never
/// more than its own; at every cell size the images equal those without leaping, and the
/// GPU's per-ray counts equal the reference's (which reads the same cells per voxel) on more
/// than 98% of the rays, as for per-voxel distances (tests/skipping.rs). On this scene larger
/// cells take no fewer samples (shorter leaps can land better, so that is observed here, not
/// a rule). A texture holding each cell's largest distance instead is caught.
#[test]
fn leap_cells_never_change_the_image() {
    with_gpu(|ctx, sh| {
        let mut last = 0u64;
        for cell in ["1", "2", "4", "8"] {
            let c = format!("accel.leap_cell={cell}");
            same_with_and_without(ctx, sh, STEPS, &[&c, "camera.yaw=60", "camera.pitch=20"]);
            same_with_and_without(ctx, sh, SPHERES, &[&c, "camera.pitch=88", "camera.yaw=3"]);
            let mut s = scene(BUCKY, &["camera.yaw=20", "accel.leaping=distance", &c]);
            same_with_and_without(ctx, sh, BUCKY, &["camera.yaw=20", &c]);
            s.count_samples = true;
            let p = Prepared::new(&s).unwrap();
            let gpu = gpu_render(ctx, sh, &s, &p).sample_counts.unwrap();
            let r = voltex::reference::render(&s, &p);
            let exact = gpu.iter().zip(&r.samples).filter(|(g, c)| **g == **c).count();
            assert!(exact as f64 > 0.98 * gpu.len() as f64, "cell {cell}: {exact} of {} rays exact", gpu.len());
            let taken = voxel_sum(&gpu);
            eprintln!("leap cell {cell}: {taken} samples");
            assert!(taken >= last, "cell {cell}: {taken} samples, fewer than the smaller cell's {last}");
            last = taken;
        }
        // The break: each voxel given its cell's largest distance, at cells of 8.
        let b = scene(BUCKY, &["camera.yaw=30", "accel.leaping=distance", "accel.leap_cell=8"]);
        let a = scene(BUCKY, &["camera.yaw=30"]);
        let voxels = scene(BUCKY, &["camera.yaw=30", "accel.leaping=distance", "accel.leap_cell=1"]);
        let own = Prepared::new(&voxels).unwrap().leap_distance.unwrap();
        let mut pb = Prepared::new(&b).unwrap();
        let cells = pb.leap_distance.as_ref().unwrap();
        assert!(cells.iter().zip(&own).all(|(c, v)| c <= v), "a cell's distance above a voxel's own");
        let negated: Vec<f32> = own.iter().map(|d| -d).collect();
        let max: Vec<f32> = voltex::scene::leap_cells(&negated, pb.field.dims, 8).iter().map(|d| -d).collect();
        pb.leap_distance = Some(max);
        let e = gpu_render(ctx, sh, &b, &pb)
            .image
            .error(&gpu_render(ctx, sh, &a, &Prepared::new(&a).unwrap()).image, VISIBLE);
        assert!(e.max_abs > 0.1, "cells holding their largest distance must break the image: {e}");
    });
}

/// The equality check catches an over-eager leap: a distance field that claims four times
/// the free space steps over surfaces.
#[test]
fn an_over_eager_leap_is_caught() {
    with_gpu(|ctx, sh| {
        let a = scene(BUCKY, &["camera.yaw=30"]);
        let b = scene(BUCKY, &["camera.yaw=30", "accel.leaping=distance"]);
        let pa = Prepared::new(&a).unwrap();
        let mut pb = Prepared::new(&b).unwrap();
        pb.leap_distance.as_mut().unwrap().iter_mut().for_each(|d| *d *= 4.0);
        let e = gpu_render(ctx, sh, &b, &pb).image.error(&gpu_render(ctx, sh, &a, &pa).image, VISIBLE);
        assert!(e.max_abs > 0.1, "a 4x overestimated distance field must break the image: {e}");
    });
}

#[test]
fn leaping_is_validated_and_planned() {
    let e = parse(BUCKY, "s", None, &["classification=post".into(), "accel.leaping=distance".into()]).unwrap_err();
    assert!(e.to_string().contains("accel.leaping"), "{e}");
    let s = scene(BUCKY, &["accel.leaping=distance"]);
    let plan = voltex::render::plan(&s);
    assert!(plan.resources.iter().any(|r| r.name == "leap distance"));
    assert!(plan.variants[1].defines.get("LEAPING").map(String::as_str) == Some("1"));
    let s = scene(BUCKY, &[]);
    assert!(!voltex::render::plan(&s).resources.iter().any(|r| r.name == "leap distance"));
}
