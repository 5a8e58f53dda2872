//! IOM benchmark (not a test): `cargo bench --bench iom`. Thesis Table 3.7's
//! configurations this machine can run in reasonable time: BuckyBall (32^3) and, when
//! tools/fetch-data.sh has fetched it, the real head CT (256x256x108, the thesis's CTHead),
//! at 512^2 with 128-1024 samples and 1024^2 with 128, for Pst, Pre, Iso and Int, m = 8
//! samples per main pass, no rotation (as the thesis measured). Per configuration: passes,
//! GPU time per pass kind (median of 3 frames after a warm-up), live rays per main pass,
//! and, at 512^2 up to 256 samples, the error against the f64 reference.
//!
//! Then the stop trade-off on one configuration: the occlusion query read on the host every
//! pass, every 4 passes, or conditional rendering (one submission, passes predicated off).

use std::collections::BTreeMap;
use std::path::Path;
use voltex::frame::RgbaImage;
use voltex::render::{FrameResult, Renderer};
use voltex::scene::file::{load, parse, to_toml};
use voltex::scene::{Prepared, Scene};
use voltex::vk::{Context, ContextOptions, ShaderCompiler, Sources, Validation};

const FRAMES: usize = 3;

fn with(s: &Scene, set: &[String]) -> Scene {
    parse(&to_toml(s), "bench", None, set).unwrap_or_else(|e| panic!("{e}"))
}

/// Median frame time, median time per pass kind, the last frame.
fn measure(
    ctx: &Context,
    sh: &ShaderCompiler,
    s: &Scene,
    prep: &Prepared,
) -> (f64, f64, BTreeMap<String, f64>, FrameResult) {
    let mut r = Renderer::new(ctx, sh, s, prep).expect("renderer");
    let _ = r.render(ctx, s).expect("warm-up");
    let frames: Vec<FrameResult> = (0..FRAMES).map(|_| r.render(ctx, s).expect("render")).collect();
    r.destroy(ctx);
    let med = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let gpu = med(frames.iter().map(|f| f.gpu_ms()).collect());
    let cpu = med(frames.iter().map(|f| f.cpu_submit_ms).collect());
    let mut kinds: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for f in &frames {
        let mut per: BTreeMap<String, f64> = BTreeMap::new();
        for p in &f.passes {
            let k = p.name.split(' ').next().unwrap_or("").to_string();
            *per.entry(k).or_default() += p.gpu_ms;
        }
        for (k, v) in per {
            kinds.entry(k).or_default().push(v);
        }
    }
    (gpu, cpu, kinds.into_iter().map(|(k, v)| (k, med(v))).collect(), frames.into_iter().last().unwrap())
}

/// Live rays at the start of main passes 0, 1, 2, 4, 8, ... and the last.
fn live(f: &FrameResult) -> String {
    let v: Vec<u64> = f
        .passes
        .iter()
        .filter(|p| p.name.starts_with("main") && !p.name.ends_with("(predicated off)"))
        .map(|p| p.occlusion_samples.unwrap_or(0))
        .collect();
    let mut out = Vec::new();
    let mut k = 0;
    while k < v.len() {
        out.push(format!("{k}:{}", v[k]));
        k = if k == 0 { 1 } else { 2 * k };
    }
    if let Some(l) = v.last() {
        out.push(format!("{}:{l}", v.len() - 1));
    }
    out.join(" ")
}

fn main() {
    std::env::set_var("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()));
    let ctx = Context::new(&ContextOptions { validation: Validation::Off, ..Default::default() }).expect("vulkan");
    let sh = voltex::render::shader_compiler(Sources::Embedded).expect("shaderc");
    println!("device: {}", ctx.info);
    println!("GPU ms: median of {FRAMES} frames after a warm-up; lavapipe timestamps are CPU clock readings\n");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let isos = "isos=[{value = 0.3, front = [1.0, 0.5, 0.3], opacity = 0.4}, {value = 0.55, front = [0.9, 0.9, 0.8]}]";
    let bucky = parse(
        "technique = \"iom\"\ntf = \"bucky\"\niso = 0.4\n[dataset]\nkind = \"bucky\"\nsize = 32\n",
        "bench",
        None,
        &[],
    )
    .unwrap();
    let mut datasets = vec![("BuckyBall 32^3", bucky)];
    if root.join("data/cranium.raw").exists() {
        let ct = load(&root.join("assets/scenes/ct-skin-bone.toml"), &["technique=\"iom\"".into(), "iso=0.42".into()])
            .expect("ct-skin-bone.toml");
        datasets.push(("CTHead 256x256x108", ct));
    } else {
        println!("(the CT rows need the real CT: run `make data`)\n");
    }
    println!("| dataset | viewport | samples | class | GPU ms | submit-to-fence ms | entry+exit | main | intermediate | passes | live rays per main pass | RMSE vs f64 |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, base) in &datasets {
        let base = with(base, &["camera.yaw=0".into(), "camera.pitch=0".into(), isos.into()]);
        let prep_base = Prepared::new(&base).expect("prepare");
        for (size, samples) in [(512, 128), (512, 256), (512, 512), (512, 1024), (1024, 128)] {
            for class in ["post", "pre", "iso", "multi-iso"] {
                let s = with(
                    &base,
                    &[
                        format!("viewport.width={size}"),
                        format!("viewport.height={size}"),
                        format!("samples={samples}"),
                        format!("classification={class}"),
                    ],
                );
                let prep = prep_base.rederive(&s).expect("prepare");
                let (gpu, cpu, kinds, f) = measure(&ctx, &sh, &s, &prep);
                let error = if size == 512 && samples <= 256 {
                    let r = voltex::reference::render(&s, &prep);
                    format!("{:.2e}", f.image.error(&RgbaImage::from_f64(r.width, r.height, &r.rgba), 2.0 / 255.0).rmse)
                } else {
                    "-".into()
                };
                let k = |n: &str| kinds.get(n).copied().unwrap_or(0.0);
                println!(
                    "| {name} | {size}^2 | {samples} | {class} | {gpu:.1} | {cpu:.1} | {:.1} | {:.1} | {:.1} | {} | {} | {error} |",
                    k("entry") + k("exit"),
                    k("main"),
                    k("intermediate"),
                    f.passes.len(),
                    live(&f)
                );
            }
        }
    }

    println!("\n## Stopping: host reads vs conditional rendering (BuckyBall, 512^2, 256 samples, yaw 30, pitch 20)\n");
    println!("(on lavapipe, per-pass timestamps inside one multi-pass submission are not a reliable");
    println!("clock; submit-to-fence is. \"predicated off\" counts main and intermediate passes.)\n");
    println!("| class | stop | GPU ms (sum of passes) | submit-to-fence ms | submissions | main passes recorded | predicated off |");
    println!("|---|---|---|---|---|---|---|");
    let (_, b) = &datasets[0];
    for class in ["post", "iso"] {
        for (stop, every) in [("host", 1), ("host", 4), ("conditional", 1)] {
            let s = with(
                b,
                &[
                    "viewport.width=512".into(),
                    "viewport.height=512".into(),
                    "samples=256".into(),
                    format!("classification={class}"),
                    format!("iom.stop=\"{stop}\""),
                    format!("iom.query_every={every}"),
                    isos.into(),
                ],
            );
            let prep = Prepared::new(&s).unwrap();
            let (gpu, cpu, _, f) = measure(&ctx, &sh, &s, &prep);
            let mains = f.passes.iter().filter(|p| p.name.starts_with("main")).count();
            let off = f.passes.iter().filter(|p| p.name.ends_with("(predicated off)")).count();
            let submissions = if stop == "conditional" { 2 } else { mains.div_ceil(every) + 1 };
            println!("| {class} | {stop} (every {every}) | {gpu:.1} | {cpu:.1} | {submissions} | {mains} | {off} |");
        }
    }
}
