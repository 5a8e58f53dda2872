//! Empty-space skipping benchmark (not a test): `cargo bench --bench skipping`. Issue 7's
//! evidence, every ratio measured in one run on one device:
//!
//! 1. IOS on the CT-derived distance field (assets/scenes/ct-dist.toml), 512^2, 256 samples:
//!    plain first-hit iso vs distance-field leaping (Eq 3.3), TF (iso-rule) skipping, both;
//!    last, leaping with one distance a voxel (`accel.leap_cell = 1`) against the default cells.
//!    (Deferred shading is always on in the iso variant; ERT is inherent in first-hit iso.)
//!    1b. The same plain-against-leaping rows on SphereDist 256^3, a second dataset, and TF
//!    skipping alone and with leaping.
//! 2. TF skipping on a sparse fuzzy TF: the CT under ct-bone, lit post-classification.
//! 3. The performance bar: a 256^3 float volume with about half its voxels transparent under
//!    the TF, lit composite, 512^2, 256 samples; plain, ERT, ERT + TF skipping.
//! 4. Plain IOS against the fetch-throughput ceiling (the study's micro-benchmark) at the same
//!    sample count, in rounds that alternate the two.
//! 5. A TF edit with skipping on (the demo's TF editor): `Prepared::with_tf` and
//!    `Renderer::update_tf`, wall time, on SphereDist 256^3 and 512^3 and the CT.
//!
//! GPU time: median, min, max of 7 frames after a warm-up (timestamp queries); with each,
//! fragment invocations and samples per ray (mean over the rays that entered the volume,
//! max) from the ray caster's own counter, and beside them what each ray's SIMD group ran
//! (the mean of its subgroup's longest count, `frame::group_sample_stats`): the count the
//! time follows when rays diverge; where a row skips or leaps, the look-ups of the skip map
//! and the leap distance a ray made, and its group's most: the acceleration's own work.

use std::path::Path;
use voltex::frame::{group_sample_stats, lookup_stats, sample_count_stats};
use voltex::render::Renderer;
use voltex::scene::file::{load, parse};
use voltex::scene::{Prepared, Scene};
use voltex::vk::{Context, ContextOptions, ShaderCompiler, Sources, Validation};

const FRAMES: usize = 7;
/// Section 4's rounds of the ceiling and the march, in alternating order.
const ROUNDS: usize = 3;

struct Row {
    median: f64,
    min: f64,
    max: f64,
    fragments: u64,
    mean_samples: f64,
    max_samples: u32,
    /// None where the device lacks fragment subgroup arithmetic.
    group_samples: Option<f64>,
    /// Look-ups a ray made and its group's most: None without skipping or leaping (the
    /// group's also where the device lacks subgroup arithmetic).
    lookups: Option<(f64, Option<f64>)>,
    image: voltex::frame::RgbaImage,
}

fn measure(ctx: &Context, sh: &ShaderCompiler, scene: &Scene, prep: &Prepared) -> Row {
    let mut s = scene.clone();
    s.count_samples = true;
    let prep = prep.rederive(&s).expect("prepare");
    let mut r = Renderer::new(ctx, sh, &s, &prep).expect("renderer");
    if let Some(m) = &r.shared().skip {
        println!(
            "    (skip map: {}x{}x{} blocks, {} occupied, built in {:.2} ms GPU)",
            m.grid[0],
            m.grid[1],
            m.grid[2],
            m.occupied(),
            m.build_gpu_ms
        );
    }
    let _ = r.render(ctx, &s).expect("warm-up");
    let mut frames: Vec<_> = (0..FRAMES).map(|_| r.render(ctx, &s).expect("render")).collect();
    r.destroy(ctx);
    let mut ms: Vec<f64> = frames.iter().map(|f| f.gpu_ms()).collect();
    ms.sort_by(f64::total_cmp);
    let f = frames.pop().unwrap();
    let (mean_samples, max_samples) =
        sample_count_stats(f.sample_counts.as_ref().unwrap(), f.passes[0].occlusion_samples);
    let rays = f.passes[0].occlusion_samples;
    let group_samples =
        f.group_sample_counts.as_ref().map(|g| group_sample_stats(f.sample_counts.as_ref().unwrap(), g, rays).0);
    let lookups = f.lookup_counts.as_ref().map(|l| {
        let (mean, _, group) =
            lookup_stats(f.sample_counts.as_ref().unwrap(), l, f.group_lookup_counts.as_deref(), rays);
        (mean, group)
    });
    Row {
        median: ms[FRAMES / 2],
        min: ms[0],
        max: ms[FRAMES - 1],
        fragments: f.passes[0].fragment_invocations.unwrap_or(0),
        mean_samples,
        max_samples,
        group_samples,
        lookups,
        image: f.image,
    }
}

fn header() {
    println!("| configuration | GPU ms (median, min-max) | speed-up | fragment invocations | samples/ray mean | max | SIMD group's mean | look-ups/ray mean (group's) | image vs first row |");
    println!("|---|---|---|---|---|---|---|---|---|");
}

fn table(ctx: &Context, sh: &ShaderCompiler, rows: &[(&str, Scene)]) -> Vec<Row> {
    header();
    let prep = Prepared::new(&rows[0].1).expect("prepare");
    let mut out: Vec<Row> = Vec::new();
    for (name, s) in rows {
        let r = measure(ctx, sh, s, &prep);
        let base = out.first().map(|b| b.median).unwrap_or(r.median);
        let diff = out.first().map(|b| format!("max diff {:.1e}", r.image.error(&b.image, 2.0 / 255.0).max_abs));
        println!(
            "| {name} | {:.1} ({:.1}-{:.1}) | {:.2}x | {} | {:.1} | {} | {} | {} | {} |",
            r.median,
            r.min,
            r.max,
            base / r.median,
            r.fragments,
            r.mean_samples,
            r.max_samples,
            r.group_samples.map_or("-".into(), |g| format!("{g:.1}")),
            match r.lookups {
                Some((l, Some(g))) => format!("{l:.1} ({g:.1})"),
                Some((l, None)) => format!("{l:.1}"),
                None => "-".into(),
            },
            diff.unwrap_or_else(|| "-".into())
        );
        out.push(r);
    }
    println!();
    out
}

/// Issue 21's leaping goal, the thesis's figure: distance leaping (the table's second row) at
/// least 3x faster than plain IOS iso (its first), in medians of the same run.
fn leap_verdict(data: &str, rows: &[Row]) {
    let x = rows[0].median / rows[1].median;
    println!(
        "leaping on {data}: {x:.2}x over plain IOS iso (goal >= 3x): {}\n",
        if x >= 3.0 { "met" } else { "NOT met" }
    );
}

fn with(s: &Scene, set: &[&str]) -> Scene {
    let text = voltex::scene::file::to_toml(s);
    let o: Vec<String> = set.iter().map(|x| x.to_string()).collect();
    parse(&text, "bench", None, &o).unwrap_or_else(|e| panic!("{e}"))
}

fn main() {
    std::env::set_var("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()));
    let ctx = Context::new(&ContextOptions { validation: Validation::Off, ..Default::default() }).expect("vulkan");
    let sh = voltex::render::shader_compiler(Sources::Embedded).expect("shaderc");
    println!("device: {}", ctx.info);
    println!("host: {} logical CPUs; timestamps on a CPU device are CPU clock readings after a flush\n", {
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(0)
    });
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let full = ["viewport.width=512", "viewport.height=512", "samples=256"];
    // `cargo bench --bench skipping -- 3 5` runs sections 3 and 5 alone (cargo adds `--bench`).
    let only: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let run = |k: &str| only.is_empty() || only.iter().any(|o| o == k);

    if !root.join("data/cranium.raw").exists() {
        println!("(sections 1, 2 and 5's CT row need the real CT: run `make data`)\n");
    }
    if run("1") && root.join("data/cranium.raw").exists() {
        println!("## 1. CT distance field (CTHeadDist-like), first-hit iso, 512^2, 256 samples\n");
        let dist = load(&root.join("assets/scenes/ct-dist.toml"), &[]).expect("ct-dist.toml");
        let plain = with(&dist, &[&full[..], &["accel.leaping=off"]].concat());
        let rows = table(
            &ctx,
            &sh,
            &[
                ("plain IOS iso", plain.clone()),
                ("+ leaping (Eq 3.3)", with(&plain, &["accel.leaping=distance"])),
                ("+ leaping (Eq 3.4)", with(&plain, &["accel.leaping=distance", "accel.leap_rule=threshold"])),
                ("+ TF skipping (iso rule)", with(&plain, &["accel.skipping=tf"])),
                ("+ leaping + TF skipping", with(&plain, &["accel.leaping=distance", "accel.skipping=tf"])),
                (
                    "+ leaping, a distance a voxel (leap_cell 1)",
                    with(&plain, &["accel.leaping=distance", "accel.leap_cell=1"]),
                ),
            ],
        );
        leap_verdict("the CT distance field", &rows);
    }
    if run("2") && root.join("data/cranium.raw").exists() {
        println!("## 2. CT, sparse fuzzy TF (ct-bone), lit post-classification, 512^2, 256 samples\n");
        let ct = load(&root.join("assets/scenes/ct-skin-bone.toml"), &[]).expect("ct-skin-bone.toml");
        let bone = with(&ct, &[&full[..], &["tf=\"ct-bone\"", "lighting=true"]].concat());
        table(
            &ctx,
            &sh,
            &[
                ("no ERT, no skipping", with(&bone, &["accel.ert=1"])),
                ("no ERT, TF skipping", with(&bone, &["accel.ert=1", "accel.skipping=tf"])),
                ("ERT 0.98", bone.clone()),
                ("ERT 0.98 + TF skipping", with(&bone, &["accel.skipping=tf"])),
            ],
        );
    }

    // SphereDist 256^3 (float), the thesis's synthetic distance field.
    let sd = parse("[dataset]\nkind = \"sphere-dist\"\nsize = 256\n", "bench", None, &[]).unwrap();

    // Leaping on a second dataset: a bar met on the data it was tuned for is not met.
    let sd_iso = with(
        &sd,
        &[
            "viewport.width=512",
            "viewport.height=512",
            "samples=512",
            "classification=iso",
            "iso=0.59",
            "dataset.invert=true",
            "volume_precision=float32",
            "camera.yaw=30",
            "camera.pitch=20",
        ],
    );
    if run("1b") {
        println!("## 1b. SphereDist 256^3 (inverted), first-hit iso 0.59, 512^2, 512 samples\n");
        let rows = table(
            &ctx,
            &sh,
            &[
                ("plain IOS iso", sd_iso.clone()),
                ("+ leaping (Eq 3.3)", with(&sd_iso, &["accel.leaping=distance"])),
                ("+ leaping (Eq 3.4)", with(&sd_iso, &["accel.leaping=distance", "accel.leap_rule=threshold"])),
                (
                    "+ leaping, a distance a voxel (leap_cell 1)",
                    with(&sd_iso, &["accel.leaping=distance", "accel.leap_cell=1"]),
                ),
                // Whether the pair beats each alone on a second dataset (on the CT distance
                // field it did not: evidence section 20).
                ("+ TF skipping (iso rule)", with(&sd_iso, &["accel.skipping=tf"])),
                ("+ leaping + TF skipping", with(&sd_iso, &["accel.leaping=distance", "accel.skipping=tf"])),
            ],
        );
        leap_verdict("SphereDist", &rows);
    }

    // SphereDist again: a TF transparent below the field's median and rising to a
    // semi-transparent 0.35 above it, so about half the voxels are transparent.
    let field = Prepared::new(&with(&sd, &["classification=iso"])).expect("sphere-dist").field;
    let mut v = field.values.clone();
    v.sort_by(f32::total_cmp);
    let median = v[v.len() / 2] as f64;
    let tf_path = std::env::temp_dir().join("voltex-bench-half.tf");
    std::fs::write(
        &tf_path,
        format!("0 0 0 0 0\n{median:.4} 0.9 0.6 0.3 0\n{:.4} 1 0.9 0.6 0.35\n1 1 1 1 0.35\n", (median + 0.1).min(1.0)),
    )
    .unwrap();
    let tf = format!("tf={:?}", tf_path.to_str().unwrap());
    let bar = with(
        &sd,
        &[&full[..], &[tf.as_str(), "volume_precision=float32", "lighting=true", "camera.yaw=30", "camera.pitch=20"]]
            .concat(),
    );
    if run("3") {
        println!("## 3. Performance bar: 256^3 float, half transparent, lit composite, 512^2, 256 samples\n");
        let p = Prepared::new(&bar).unwrap();
        let transparent = p.field.values.iter().filter(|&&s| p.tf.lookup(s as f64)[3] == 0.0).count();
        println!(
            "{}^3 float32 voxels, {:.1}% transparent under the TF (median scalar {median:.3})\n",
            p.field.dims[0],
            100.0 * transparent as f64 / p.field.values.len() as f64
        );
        let rows = table(
            &ctx,
            &sh,
            &[
                ("plain (no ERT, no skipping)", with(&bar, &["accel.ert=1"])),
                ("ERT 0.98", bar.clone()),
                ("ERT 0.98 + TF skipping (8^3 blocks)", with(&bar, &["accel.skipping=tf", "accel.skip_block=8"])),
                ("ERT 0.98 + TF skipping (4^3 blocks, the default)", with(&bar, &["accel.skipping=tf"])),
                ("ERT 0.98 + TF skipping (16^3 blocks)", with(&bar, &["accel.skipping=tf", "accel.skip_block=16"])),
            ],
        );
        let best = rows.iter().map(|r| r.median).fold(f64::INFINITY, f64::min);
        println!("performance bar (<= 150 ms): best {best:.1} ms: {}\n", if best <= 150.0 { "met" } else { "NOT met" });
    }

    if run("4") {
        println!("## 4. Plain IOS against the fetch-throughput ceiling, same scene and samples\n");
        println!("The ceiling marches every sample of the same volume texture (R32F unlit, RGBA32F gradient");
        println!("layout lit) with no classification; plain IOS adds the TF fetch, opacity correction,");
        println!("compositing and, lit, the gradient normal and Blinn-Phong. {ROUNDS} rounds, the ceiling and");
        println!("the march in alternating order, each a median of {FRAMES} frames: a load that comes and goes");
        println!("between the two measurements moves one round's ratio, not the median's.\n");
        println!("| configuration | GPU ms median of rounds (min-max) | ceiling ms (M samples/s) | ratio median (min-max) | samples/ray mean | max |");
        println!("|---|---|---|---|---|---|");
        for (name, s) in [
            ("plain IOS post, unlit", with(&bar, &["accel.ert=1", "lighting=false"])),
            ("plain IOS post, lit", with(&bar, &["accel.ert=1"])),
        ] {
            let prep = Prepared::new(&s).unwrap();
            let (mut march, mut ceiling, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
            let mut last = None;
            for round in 0..ROUNDS {
                let ceiling_first = round % 2 == 0;
                let fetch = || {
                    let (rate, samples) =
                        voltex::study::ceiling::fetch_ceiling(&ctx, &sh, &s, &prep, FRAMES as u32).unwrap();
                    (rate, samples as f64 / rate * 1e3)
                };
                let c = if ceiling_first { Some(fetch()) } else { None };
                let r = measure(&ctx, &sh, &s, &prep);
                let (rate, c_ms) = c.unwrap_or_else(fetch);
                march.push(r.median);
                ceiling.push((c_ms, rate));
                ratio.push(r.median / c_ms);
                last = Some(r);
            }
            let r = last.expect("at least one round");
            let median = |v: &mut Vec<f64>| {
                v.sort_by(f64::total_cmp);
                (v[v.len() / 2], v[0], v[v.len() - 1])
            };
            let (m, m_lo, m_hi) = median(&mut march);
            let (q, q_lo, q_hi) = median(&mut ratio);
            ceiling.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (c_ms, rate) = ceiling[ceiling.len() / 2];
            println!(
                "| {name} | {m:.1} ({m_lo:.1}-{m_hi:.1}) | {c_ms:.1} ({:.1}) | {q:.2}x ({q_lo:.2}-{q_hi:.2}) | {:.1} | {} |",
                rate * 1e-6,
                r.mean_samples,
                r.max_samples
            );
        }
        println!("\n(target: plain IOS within 1.3x of the ceiling)\n");
    }

    if !run("5") {
        return;
    }
    println!("## 5. A TF edit with TF skipping on: the distance map rebuilt in place\n");
    println!("What the demo's TF editor pays for each edit (`Prepared::with_tf`, then");
    println!("`Renderer::update_tf`): wall time of each, alternating two TFs, {EDITS} edits after one;");
    println!("each column the median (min-max) over the edits.\n");
    println!("| volume | with_tf ms | update_tf ms | map passes GPU ms | map submit-to-fence ms |");
    println!("|---|---|---|---|---|");
    let mut edits = vec![
        ("SphereDist 256^3 float32", with(&bar, &["accel.skipping=tf"]), "hydrogen"),
        ("SphereDist 512^3 float32", with(&bar, &["accel.skipping=tf", "dataset.size=512"]), "hydrogen"),
    ];
    if root.join("data/cranium.raw").exists() {
        let ct = load(&root.join("assets/scenes/ct-skin-bone.toml"), &[]).expect("ct-skin-bone.toml");
        edits.push(("head CT 256x256x108", with(&ct, &[&full[..], &["accel.skipping=tf"]].concat()), "ct-bone"));
    }
    for (name, s, other) in edits {
        tf_edits(&ctx, &sh, name, &s, other);
    }
}

const EDITS: usize = 7;

/// Section 5's row: `EDITS` TF edits in place, alternating the scene's TF and `other`.
fn tf_edits(ctx: &Context, sh: &ShaderCompiler, name: &str, scene: &Scene, other: &str) {
    use std::time::Instant;
    let mut prep = Prepared::new(scene).expect("prepare");
    let mut r = Renderer::new(ctx, sh, scene, &prep).expect("renderer");
    let tfs = [scene.tf.clone(), other.to_string()];
    let (mut prep_ms, mut update_ms, mut gpu_ms, mut fence_ms) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for k in 0..=EDITS {
        let mut s = scene.clone();
        s.tf = tfs[(k + 1) % 2].clone();
        let t0 = Instant::now();
        let tf = voltex::classify::TransferFunction::load(&s.tf).expect("tf");
        prep.with_tf(&s, tf).expect("with_tf");
        let t1 = Instant::now();
        r.update_tf(ctx, &s, &prep).expect("update_tf");
        let t2 = Instant::now();
        // The first edit is not counted: it may fill caches.
        if k > 0 {
            prep_ms.push((t1 - t0).as_secs_f64() * 1e3);
            update_ms.push((t2 - t1).as_secs_f64() * 1e3);
            let m = r.shared().skip.as_ref().expect("a skip map");
            gpu_ms.push(m.build_gpu_ms);
            fence_ms.push(m.build_cpu_ms);
        }
    }
    r.destroy(ctx);
    let stats = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        format!("{:.1} ({:.1}-{:.1})", v[v.len() / 2], v[0], v[v.len() - 1])
    };
    println!("| {name} | {} | {} | {} | {} |", stats(prep_ms), stats(update_ms), stats(gpu_ms), stats(fence_ms));
}
