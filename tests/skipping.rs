//! TF-driven empty-space skipping (IOS): the GPU's distance map equals a brute-force CPU
//! one; with skipping on, images equal the images without it (skips land on the same sample
//! grid and pass only samples that contribute nothing) on thin features in value space,
//! grazing views, anisotropic volumes and iso-values at voxel values, for every
//! classification; the GPU's samples-per-ray counts agree with the reference's model, with
//! and without skipping (and with leaping), and fall with skipping; and an over-eager skip
//! map is caught.

mod common;
use common::*;
use voltex::render::{skip, Renderer};
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};
use voltex::volume::blocks::chebyshev_brute;

fn scene(base: &str, set: &[&str]) -> Scene {
    let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    parse(base, "skip", None, &o).unwrap_or_else(|e| panic!("{e}"))
}

/// Hydrogen under the spiky TF: three narrow opaque shells, empty space between them.
const SPIKY: &str = "tf = \"spiky\"\nsamples = 192\n[dataset]\nkind = \"hydrogen\"\nsize = 48\n[viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 30.0\npitch = 20.0\n";
const BUCKY: &str =
    "tf = \"bucky\"\nsamples = 160\n[dataset]\nkind = \"bucky\"\nsize = 32\n[viewport]\nwidth = 64\nheight = 64\n";
/// Anisotropic 1:1:2, odd sizes, plateaus whose values are voxel values.
const STEPS: &str = "tf = \"spiky\"\nsamples = 160\n[dataset]\nkind = \"steps\"\ndims = [24, 20, 13]\nlevels = 4\nspacing = [1.0, 1.0, 2.0]\n[viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 60.0\npitch = 20.0\n";

/// The fireball hypertexture on SphereDist (assets/scenes/sphere-dist-fireball.toml, small):
/// post-classification leaping toward the effect's soft region (Sect. 4.3.6).
const FIREBALL: &str = "technique = \"ios\"\nclassification = \"post\"\nsamples = 160\ntf = \"fire\"\nvolume_precision = \"float32\"\n[accel]\nleaping = \"distance\"\n[dataset]\nkind = \"sphere-dist\"\nsize = 48\ninvert = true\n[viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 20.0\npitch = 15.0\n[[effects]]\nkind = \"hypertexture\"\ndmf = \"fireball\"\nr_i = 0.59\nr_o = 0.42\nbias = 0.3\nfrequency = 4.0\noctaves = 6\n";

fn render_counts(ctx: &voltex::vk::Context, sh: &voltex::vk::ShaderCompiler, s: &Scene) -> voltex::render::FrameResult {
    let mut s = s.clone();
    s.count_samples = true;
    let p = Prepared::new(&s).unwrap();
    gpu_render(ctx, sh, &s, &p)
}

/// With and without skipping: identical images. Returns the mean samples per ray of both.
fn same_with_and_without(
    ctx: &voltex::vk::Context,
    sh: &voltex::vk::ShaderCompiler,
    base: &str,
    set: &[&str],
) -> (f64, f64) {
    let (a, b) = scene_pair(base, "skip", set, "accel.skipping=tf");
    let (fa, fb) = (render_counts(ctx, sh, &a), render_counts(ctx, sh, &b));
    assert!(fb.image.first_non_finite().is_none());
    let e = fb.image.error(&fa.image, VISIBLE);
    assert!(e.max_abs == 0.0, "{set:?}: skipping changed the image: {e}");
    assert!(fa.image.coverage() > 0.01, "{set:?}: the view shows too little to test");
    let mean = |f: &voltex::render::FrameResult| {
        voltex::frame::sample_count_stats(f.sample_counts.as_ref().unwrap(), f.passes[0].occlusion_samples).0
    };
    (mean(&fa), mean(&fb))
}

#[test]
fn skipping_never_changes_the_image() {
    with_gpu(|ctx, sh| {
        for class in ["post", "pre", "iso", "multi-iso"] {
            let c = format!("classification={class}");
            let isos =
                "isos=[{value = 0.3, front = [1, 0.5, 0.2], opacity = 0.5}, {value = 0.5, front = [0.3, 0.6, 1]}]";
            let mut set = vec![c.as_str(), "iso=0.5"];
            if class == "multi-iso" {
                set.push(isos);
            }
            let (without, with) = same_with_and_without(ctx, sh, SPIKY, &set);
            eprintln!("{class}: samples per ray {without:.1} -> {with:.1}");
            assert!(with < 0.9 * without, "{class}: skipping must save samples on a sparse TF: {without} -> {with}");
            // Grazing, nearly axis-aligned views.
            let mut g = set.clone();
            g.extend(["camera.pitch=89", "camera.yaw=0.5"]);
            same_with_and_without(ctx, sh, SPIKY, &g);
            // Anisotropic 1:1:2 spacing, odd sizes, iso-values equal to voxel values (1/3).
            let mut st = set.clone();
            st.push("iso=0.33333333333333331");
            if class == "multi-iso" {
                st.push("isos=[{value = 0.33333333333333331, front = [1, 1, 1]}]");
            }
            same_with_and_without(ctx, sh, STEPS, &st);
            // Perspective from close by, smaller blocks.
            let mut p = set.clone();
            p.extend(["camera.projection=perspective", "camera.distance=1.3", "accel.skip_block=4"]);
            same_with_and_without(ctx, sh, BUCKY, &p);
        }
        // ERT off, 8-bit texels, 2-voxel blocks.
        same_with_and_without(ctx, sh, SPIKY, &["accel.ert=1", "volume_precision=unorm8", "accel.skip_block=2"]);
        // A skipped scene still matches the f64 reference.
        check_against_reference(
            ctx,
            sh,
            &scene(BUCKY, &["accel.skipping=tf"]),
            Tolerance { rmse: 0.01, max_abs: 0.1, pct_over: 2.0 },
            0.05,
        );
    });
}

/// The compute shader's occupancy and Chebyshev map equal the CPU twin and brute force.
#[test]
fn distance_map_matches_brute_force() {
    with_gpu(|ctx, sh| {
        for set in [
            vec!["accel.skipping=tf"],
            vec!["accel.skipping=tf", "classification=pre", "preint_size=64"],
            vec!["accel.skipping=tf", "classification=iso", "iso=0.6", "accel.skip_block=4"],
            vec!["accel.skipping=tf", "classification=multi-iso", "isos=[{value = 0.7, front = [1, 1, 1]}]"],
            vec!["accel.skipping=tf", "tf=ct-bone", "accel.skip_block=3"],
            vec!["accel.skipping=tf", "accel.skip_block=2"],
        ] {
            let mut useful = false;
            for base in [SPIKY, STEPS] {
                let s = scene(base, &set);
                let p = Prepared::new(&s).unwrap();
                let r = Renderer::new(ctx, sh, &s, &p).unwrap();
                let m = r.shared().skip.as_ref().expect("a skip map");
                let occ = skip::occupancy(&s, &p);
                let masks = skip::sub_masks(&s, &p);
                let want = cpu_map(&s, &p);
                let partial = masks.iter().zip(&occ).filter(|(&m, &o)| o && m != 0xff).count();
                let got = m.host.clone();
                let occupied = m.occupied();
                assert!(m.build_gpu_ms.is_finite() && m.build_gpu_ms >= 0.0);
                r.destroy(ctx);
                assert_eq!(got, want, "{set:?}: GPU distance map differs from brute force");
                eprintln!("{set:?}: {occupied} of {} blocks occupied, {partial} with an empty sub-block", got.len());
                useful |= occupied > 0 && occupied < got.len();
            }
            assert!(useful, "{set:?}: no base scene has both empty and occupied blocks");
        }
    });
}

/// The skip map from the CPU twins alone: the brute-force Chebyshev distances, an occupied
/// block's entry carrying its sub-block mask above the distance.
fn cpu_map(s: &Scene, p: &Prepared) -> Vec<u32> {
    let occ = skip::occupancy(s, p);
    chebyshev_brute(p.blocks.as_ref().unwrap().dims, &occ, skip::CAP)
        .into_iter()
        .zip(skip::sub_masks(s, p))
        .map(|(d, mask)| if d == 0 { mask << skip::SUB_SHIFT } else { d })
        .collect()
}

/// Without a GPU: the reference's model of the skipping march on the CPU twins' map takes
/// fewer samples and draws exactly the image of the reference without skipping, with
/// sub-blocks (blocks of 4 and 6, the steps volume's uneven grid) and without (3). With the
/// sub-blocks' ranges taken without their one-voxel overlap, the same model's image changes:
/// the masks are what it reads.
#[test]
fn the_reference_skip_model_on_the_cpu_map_is_exact() {
    let reference = |s: &Scene, p: &Prepared| {
        let map = cpu_map(s, p);
        let g = p.blocks.as_ref().unwrap();
        let boxes = voltex::reference::SkipBoxes { dist: &map, grid: g.dims.map(|v| v as u32), edge: g.block as f64 };
        voltex::reference::render_skipping(s, p, boxes)
    };
    for (base, block) in [(SPIKY, 4), (STEPS, 4), (STEPS, 6), (SPIKY, 3)] {
        let set = format!("accel.skip_block={block}");
        let s = scene(base, &["accel.skipping=tf", &set]);
        let p = Prepared::new(&s).unwrap();
        let (with, without) = (reference(&s, &p), voltex::reference::render(&s, &p));
        let taken = |i: &voltex::reference::Image| i.samples.iter().map(|&n| n as u64).sum::<u64>();
        eprintln!("block {block}: {} samples skipping, {} without", taken(&with), taken(&without));
        assert!(taken(&with) < taken(&without), "block {block}: skipping took no fewer samples");
        assert!(with.rgba == without.rgba, "block {block}: the skip model changed the image");
        if block % 2 == 0 {
            let mut over = Prepared::new(&s).unwrap();
            sub_ranges_without_overlap(&mut over);
            let broken = reference(&s, &over);
            let off = broken.rgba.iter().zip(&without.rgba).filter(|(a, b)| a != b).count();
            eprintln!("block {block}: {off} pixels changed by over-eager sub-blocks");
            assert!(off > 0, "block {block}: over-eager sub-blocks must change the image");
        }
    }
}

/// Beside each ray's count, the counter records the most any ray of its SIMD group took
/// (`subgroupMax`): at least the ray's own, never more than the frame's longest ray, and with
/// skipping's diverging rays more than the rays took in all. On lavapipe, whose 8-lane
/// subgroups shade 4x2-pixel blocks (x from a multiple of 4, y from a multiple of 2: read back
/// from gl_SubgroupInvocationID and subgroupMin/Max of gl_FragCoord), it is the longest count
/// of the block's rays, or less where the block is split between two of the proxy's triangles.
#[test]
fn group_counts_are_the_longest_ray_of_each_simd_group() {
    with_gpu(|ctx, sh| {
        for set in [vec!["accel.skipping=tf"], vec!["accel.skipping=tf", "classification=iso"], vec![]] {
            let s = scene(SPIKY, &set);
            let f = render_counts(ctx, sh, &s);
            let c = f.sample_counts.as_ref().unwrap();
            // A device without fragment subgroup arithmetic counts the rays alone.
            assert_eq!(f.group_sample_counts.is_some(), ctx.has_fragment_subgroup_max, "{set:?}");
            let Some(g) = f.group_sample_counts.as_ref() else { continue };
            assert_eq!(c.len(), g.len());
            let rays = f.passes[0].occlusion_samples;
            for (p, (&c, &g)) in c.iter().zip(g).enumerate() {
                assert!(g >= c, "{set:?}: pixel {p}: its group ran {g} samples, fewer than its own {c}");
            }
            assert_eq!(g.iter().max(), c.iter().max(), "{set:?}: the longest group is the longest ray's");
            let (paid, used) = voltex::frame::group_sample_stats(c, g, rays);
            let (mean, _) = voltex::frame::sample_count_stats(c, rays);
            eprintln!("{set:?}: samples per ray {mean:.2}, its group's {paid:.2} ({:.0}% used)", 100.0 * used);
            assert!(paid >= mean && used <= 1.0, "{set:?}: {paid} {used}");
            if !set.is_empty() && ctx.subgroup_size > 1 {
                assert!(used < 0.95, "{set:?}: skipping's rays diverge, yet the groups ran only what they took");
            }
            if ctx.info.device_type == "CPU" && ctx.subgroup_size == 8 {
                // A block on the edge between two of the proxy's triangles is shaded in two
                // groups, one each triangle: each ran at most the block's longest ray. A block
                // whose eight entries agree ran exactly its longest.
                let w = s.width() as usize;
                let (mut covered, mut whole) = (0, 0);
                for by in (0..s.height() as usize).step_by(2) {
                    for bx in (0..w).step_by(4) {
                        let px: Vec<usize> = (0..8).map(|k| (by + k / 4) * w + bx + k % 4).collect();
                        let longest = px.iter().map(|&p| c[p]).max().unwrap();
                        for &p in &px {
                            assert!(
                                g[p] <= longest,
                                "{set:?}: pixel {p}: group {} past its block's longest {longest}",
                                g[p]
                            );
                        }
                        if px.iter().any(|&p| g[p] == 0) {
                            continue;
                        }
                        covered += 1;
                        if px.iter().all(|&p| g[p] == g[px[0]]) {
                            assert_eq!(g[px[0]], longest, "{set:?}: block at ({bx}, {by})");
                            whole += 1;
                        }
                    }
                }
                eprintln!("{set:?}: {whole} of {covered} covered blocks ran as one group");
                assert!(covered > 30 && whole * 2 >= covered, "{set:?}: {whole} of {covered} blocks whole");
            }
        }
    });
}

/// On a device without subgroup arithmetic in fragment shaders the counter compiles without
/// the group maximum (SAMPLE_GROUPS 0) and counts the rays alone, the same counts.
#[test]
fn without_fragment_subgroups_the_rays_are_counted_alone() {
    let s = scene(SPIKY, &["accel.skipping=tf"]);
    let with = with_gpu(|ctx, sh| render_counts(ctx, sh, &s));
    let groups_define = |ctx: &voltex::vk::Context, sh: &voltex::vk::ShaderCompiler| {
        let mut c = s.clone();
        c.count_samples = true;
        let r = Renderer::new(ctx, sh, &c, &Prepared::new(&c).unwrap()).unwrap();
        let d = r.variants().last().unwrap().defines.get("SAMPLE_GROUPS").cloned();
        r.destroy(ctx);
        d
    };
    let without = with_gpu_lacking(
        |ctx| ctx.has_fragment_subgroup_max = false,
        |ctx, sh| {
            assert_eq!(groups_define(ctx, sh).as_deref(), Some("0"), "the group maximum compiled in");
            render_counts(ctx, sh, &s)
        },
    );
    assert_eq!(with_gpu(groups_define).as_deref(), Some("1"));
    assert!(with.group_sample_counts.is_some() && without.group_sample_counts.is_none());
    assert_eq!(with.sample_counts, without.sample_counts);
    assert_eq!(with.image.error(&without.image, VISIBLE).max_abs, 0.0);
}

/// The GPU's samples-per-ray image (Fig 3.11) agrees with the reference's model of the same
/// sampling, without skipping.
#[test]
fn sample_counts_agree_with_the_reference() {
    with_gpu(|ctx, sh| {
        for set in [vec![], vec!["classification=iso"], vec!["classification=pre", "accel.ert=1"]] {
            let mut s = scene(SPIKY, &set);
            s.count_samples = true;
            let p = Prepared::new(&s).unwrap();
            let f = gpu_render(ctx, sh, &s, &p);
            let r = voltex::reference::render(&s, &p);
            assert_counts_agree(&format!("{set:?} samples"), &f.sample_counts.unwrap(), &r.samples);
            assert!(f.lookup_counts.is_none(), "{set:?}: look-ups counted where nothing is looked up");
        }
    });
}

/// The GPU's per-ray counts against the reference's: at least 98% of the rays exact, and at
/// most one in 200 off by more than one (a sample or skip on a float boundary may land one
/// index apart).
fn assert_counts_agree(what: &str, gpu: &[u32], reference: &[u32]) {
    assert_eq!(gpu.len(), reference.len(), "{what}");
    let off: Vec<i64> = gpu.iter().zip(reference).map(|(&g, &c)| g as i64 - c as i64).collect();
    let exact = off.iter().filter(|d| **d == 0).count() as f64 / off.len() as f64;
    let far = off.iter().filter(|d| d.abs() > 1).count();
    let total: u64 = gpu.iter().map(|&n| n as u64).sum();
    eprintln!("{what}: {:.2}% of rays exact, {total} in all", 100.0 * exact);
    assert!(total > 0, "{what}: none counted");
    assert!(exact > 0.98 && far <= off.len() / 200, "{what}: {:.2}% exact, {far} off by more than 1", 100.0 * exact);
}

/// With skipping (and leaping: first-hit iso, and post-classification toward a
/// hypertexture's soft region): the GPU's counts agree with the
/// reference's model of the samples a skipping ray caster takes, box to box (`SkipBoxes` on
/// the GPU's own map). The images cannot show a skip or leap that lands a sample late inside
/// the margins of the boxes and distances (that sample is transparent, or holds no hit), so
/// the counts are what pin the landing. So do the look-ups of the skip map and the leap
/// distance, which the samples leave out: each ray's count agrees with the reference's walk
/// through the same boxes and distances, and its SIMD group's is never below its own.
#[test]
fn skipping_sample_counts_agree_with_the_reference() {
    with_gpu(|ctx, sh| {
        let cases: [(&str, Vec<&str>); 11] = [
            (SPIKY, vec![]),
            // Sub-blocks of 3 voxels, and the uneven grid of the steps volume.
            (SPIKY, vec!["accel.skip_block=6"]),
            (STEPS, vec!["accel.skip_block=6", "camera.yaw=35"]),
            (SPIKY, vec!["classification=mip"]),
            (SPIKY, vec!["classification=minip", "camera.yaw=75"]),
            (SPIKY, vec!["classification=iso", "iso=0.5"]),
            (SPIKY, vec!["classification=pre", "accel.ert=1"]),
            (STEPS, vec!["classification=multi-iso", "isos=[{value = 0.33333333333333331, front = [1, 1, 1]}]"]),
            (BUCKY, vec!["classification=iso", "iso=0.4", "accel.leaping=distance", "camera.yaw=20"]),
            (BUCKY, vec!["classification=iso", "iso=0.4", "accel.leaping=distance", "accel.skipping=off"]),
            // Post-classification leaping toward a hypertexture's soft region.
            (FIREBALL, vec!["accel.skipping=off"]),
        ];
        for (base, set) in cases {
            let mut set = set.clone();
            if !set.contains(&"accel.skipping=off") {
                set.push("accel.skipping=tf");
            }
            let mut s = scene(base, &set);
            s.count_samples = true;
            let p = Prepared::new(&s).unwrap();
            let f = gpu_render(ctx, sh, &s, &p);
            let r = match s.accel.skipping {
                voltex::scene::Skipping::Tf => {
                    let rd = Renderer::new(ctx, sh, &s, &p).unwrap();
                    let m = rd.shared().skip.as_ref().expect("a skip map");
                    let (host, grid, edge) = (m.host.clone(), m.grid, m.block as f64);
                    rd.destroy(ctx);
                    let boxes = voltex::reference::SkipBoxes { dist: &host, grid, edge };
                    voltex::reference::render_skipping(&s, &p, boxes)
                }
                _ => voltex::reference::render(&s, &p),
            };
            assert_counts_agree(&format!("{set:?} samples"), f.sample_counts.as_ref().unwrap(), &r.samples);
            let looks = f.lookup_counts.as_ref().expect("look-ups are counted where the scene skips or leaps");
            assert_counts_agree(&format!("{set:?} look-ups"), looks, &r.lookups);
            assert_eq!(f.group_lookup_counts.is_some(), ctx.has_fragment_subgroup_max, "{set:?}");
            if let Some(g) = &f.group_lookup_counts {
                assert!(g.iter().zip(looks).all(|(g, l)| g >= l), "{set:?}: a group made fewer look-ups than its ray");
            }
        }
    });
}

/// The equality check catches an over-eager skip map: block ranges without the one-voxel
/// overlap that trilinear samples near a block face read.
#[test]
fn an_over_eager_skip_map_is_caught() {
    with_gpu(|ctx, sh| {
        assert_over_eager_skip_map_breaks(
            ctx,
            sh,
            &scene(SPIKY, &[]),
            &scene(SPIKY, &["accel.skipping=tf", "accel.skip_block=4"]),
        );
    });
}

#[test]
fn skipping_is_validated_and_planned() {
    let bad = [
        (vec!["accel.skipping=tf", "technique=oop"], "accel.skipping"),
        (vec!["accel.skipping=tf", "accel.skip_block=1"], "accel.skip_block"),
        (
            vec![
                "accel.skipping=tf",
                "classification=multi-iso",
                "multi_iso=table",
                "isos=[{value = 0.5, front = [1, 1, 1]}]",
            ],
            "accel.skipping",
        ),
        (vec!["count_samples=true", "technique=iom"], "count_samples"),
    ];
    for (set, key) in bad {
        let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        let e = parse(SPIKY, "skip", None, &o).expect_err("must be refused");
        assert!(e.to_string().contains(key), "{set:?}: {e}");
    }
    let s = scene(SPIKY, &["accel.skipping=tf", "count_samples=true"]);
    let plan = voltex::render::plan(&s);
    let names: Vec<&str> = plan.resources.iter().map(|r| r.name.as_str()).collect();
    assert!(names.contains(&"skip distances (storage)") && names.contains(&"sample counts (storage)"), "{names:?}");
    with_gpu(|ctx, sh| {
        let p = Prepared::new(&s).unwrap();
        let r = Renderer::new(ctx, sh, &s, &p).unwrap();
        assert_eq!(r.resources(), &plan.resources[..], "the builder creates what the plan says");
        r.destroy(ctx);
    });
}

/// A TF edit in place (the demo's TF editor: `Prepared::with_tf`, `Renderer::update_tf`)
/// rebuilds the skip map into its buffer and texture: the image is the one a new renderer with the new
/// TF draws, and it differs from the old TF's (the map really changed: a shell the old TF
/// skipped is visible under the new one).
#[test]
fn a_tf_edit_in_place_rebuilds_the_skip_map() {
    with_gpu(|ctx, sh| {
        let old = scene(SPIKY, &["accel.skipping=tf"]);
        let new = scene(SPIKY, &["accel.skipping=tf", "tf=hydrogen"]);
        let mut prep = Prepared::new(&old).unwrap();
        let mut r = Renderer::new(ctx, sh, &old, &prep).unwrap();
        let before = r.render(ctx, &old).unwrap().image;
        prep.with_tf(&new, voltex::classify::TransferFunction::load("hydrogen").unwrap()).unwrap();
        r.update_tf(ctx, &new, &prep).unwrap();
        let after = r.render(ctx, &new).unwrap().image;
        r.destroy(ctx);
        let fresh = gpu_render(ctx, sh, &new, &Prepared::new(&new).unwrap()).image;
        let e = after.error(&fresh, VISIBLE);
        assert!(e.max_abs == 0.0, "the edited renderer differs from a new one: {e}");
        let moved = before.error(&fresh, VISIBLE);
        assert!(moved.rmse > 1e-3, "the TF change must show: {moved}");
    });
}
