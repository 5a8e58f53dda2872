//! Classification benchmark (not a test): `cargo bench --bench classification`.
//!
//! 1. Pre-integration table build time for each builder (Brute, Engel, Lum), 256^2.
//! 2. Post vs pre-integrated against a converged render (f64 reference, post-classified,
//!    4096 samples) at 64/128/256/512 samples with the spiky TF: error and GPU time.
//! 3. Int vs Iso at 128 samples on the BuckyBall-like and SphereDist datasets, each next to
//!    the f64 reference: PNGs in out/classification/.
//!
//! Prints the device and driver; on lavapipe the times are CPU clock readings (approximate).

use std::time::Instant;
use voltex::classify::preint::{Builder, PreTable};
use voltex::classify::TransferFunction;
use voltex::frame::RgbaImage;
use voltex::render::Renderer;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};
use voltex::vk::{Context, ContextOptions, Sources, Validation};

fn median(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0], v[v.len() - 1])
}

fn reference(s: &Scene, p: &Prepared) -> RgbaImage {
    let r = voltex::reference::render(s, p);
    RgbaImage::from_f64(r.width, r.height, &r.rgba)
}

fn gpu(ctx: &Context, sh: &voltex::vk::ShaderCompiler, s: &Scene, frames: usize) -> (RgbaImage, (f64, f64, f64)) {
    let p = Prepared::new(s).expect("scene");
    let mut r = Renderer::new(ctx, sh, s, &p).expect("renderer");
    let mut times = Vec::new();
    let mut img = None;
    for _ in 0..frames {
        let f = r.render(ctx, s).expect("render");
        times.push(f.gpu_ms());
        img = Some(f.image);
    }
    r.destroy(ctx);
    (img.unwrap(), median(times))
}

fn side_by_side(a: &RgbaImage, b: &RgbaImage, path: &str) {
    let (w, h) = (a.width, a.height);
    let (pa, pb) = (a.to_rgb8([0.0; 3]), b.to_rgb8([0.0; 3]));
    let mut out = vec![0u8; (2 * w * h * 3) as usize];
    for y in 0..h as usize {
        let row = w as usize * 3;
        out[y * 2 * row..y * 2 * row + row].copy_from_slice(&pa[y * row..(y + 1) * row]);
        out[y * 2 * row + row..(y + 1) * 2 * row].copy_from_slice(&pb[y * row..(y + 1) * row]);
    }
    image::save_buffer(path, &out, 2 * w, h, image::ExtendedColorType::Rgb8).expect("png");
}

fn main() {
    std::env::set_var("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()));
    let ctx = Context::new(&ContextOptions { validation: Validation::Off, ..Default::default() }).expect("vulkan");
    let sh = voltex::render::shader_compiler(Sources::Embedded).expect("shaderc");
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap().trim().to_string())
        })
        .unwrap_or_default();
    println!(
        "device: {}\nCPU: {cpu}, {} threads\n",
        ctx.info,
        std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
    );

    println!("## Pre-integration table build, spiky TF, step ratio 1 (median of 5, min, max)\n");
    println!("| builder | n | ms |\n|---|---|---|");
    let tf = TransferFunction::load("spiky").unwrap();
    // Brute force is the reference (1024^2 takes about a minute here); Lum's sub-range build is
    // O(n^3), its incremental form O(n^2): the larger table shows the difference.
    let builds = [(Builder::Brute, 256), (Builder::Engel, 256), (Builder::Lum, 256), (Builder::Incremental, 256)]
        .into_iter()
        .chain([(Builder::Engel, 1024), (Builder::Lum, 1024), (Builder::Incremental, 1024)]);
    for (b, n) in builds {
        let t: Vec<f64> = (0..5)
            .map(|_| {
                let t0 = Instant::now();
                std::hint::black_box(PreTable::build(&tf, 1.0, b, n));
                t0.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        let (m, lo, hi) = median(t);
        println!("| {b:?} | {n} | {m:.1} ({lo:.1}-{hi:.1}) |");
    }

    println!(
        "\n## Post vs pre-integrated, hydrogen 64^3, spiky TF, unlit, 256^2, vs converged post (4096 samples, f64)\n"
    );
    let base = |class: &str, samples: u32| {
        let text = format!(
            "classification = \"{class}\"\ntf = \"spiky\"\nlighting = false\nsamples = {samples}\n[dataset]\nkind = \"hydrogen\"\nsize = 64\n[viewport]\nwidth = 256\nheight = 256\n[camera]\nyaw = 30\npitch = 20\n"
        );
        parse(&text, "bench", None, &[]).unwrap()
    };
    let conv = base("post", 4096);
    let t0 = Instant::now();
    let truth = reference(&conv, &Prepared::new(&conv).unwrap());
    println!("(converged reference: {:.1} s on the CPU)\n", t0.elapsed().as_secs_f64());
    println!("| samples | post RMSE | post % > 2/255 | pre RMSE | pre % > 2/255 | post GPU ms | pre GPU ms |");
    println!("|---|---|---|---|---|---|---|");
    for samples in [64, 128, 256, 512] {
        let (ip, tp) = gpu(&ctx, &sh, &base("post", samples), 5);
        let (iq, tq) = gpu(&ctx, &sh, &base("pre", samples), 5);
        let (ep, eq) = (ip.error(&truth, 2.0 / 255.0), iq.error(&truth, 2.0 / 255.0));
        println!(
            "| {samples} | {:.5} | {:.2} | {:.5} | {:.2} | {:.1} ({:.1}-{:.1}) | {:.1} ({:.1}-{:.1}) |",
            ep.rmse, ep.pct_over, eq.rmse, eq.pct_over, tp.0, tp.1, tp.2, tq.0, tq.1, tq.2
        );
    }

    std::fs::create_dir_all("out/classification").unwrap();
    println!("\n## Int vs Iso at 128 samples (left GPU, right f64 reference of the same technique)\n");
    println!("| dataset | Iso RMSE vs 2048-sample Int reference | Int RMSE vs it | images |\n|---|---|---|---|");
    for (name, dataset, iso) in [
        ("bucky", "kind = \"bucky\"\nsize = 32", 0.4),
        ("sphere-dist", "kind = \"sphere-dist\"\nsize = 128\ninvert = true", 0.59),
    ] {
        let make = |class: &str, samples: u32| {
            let text = format!(
                "classification = \"{class}\"\niso = {iso}\nsamples = {samples}\nvolume_precision = \"float32\"\n[[isos]]\nvalue = {iso}\nfront = [0.9, 0.85, 0.7]\n[dataset]\n{dataset}\n[viewport]\nwidth = 256\nheight = 256\n[camera]\nyaw = 20\npitch = 30\n"
            );
            parse(&text, "bench", None, &[]).unwrap()
        };
        let conv = make("multi-iso", 2048);
        let truth = reference(&conv, &Prepared::new(&conv).unwrap());
        let mut row = vec![];
        for class in ["iso", "multi-iso"] {
            let s = make(class, 128);
            let (img, _) = gpu(&ctx, &sh, &s, 1);
            let r = reference(&s, &Prepared::new(&s).unwrap());
            let path = format!("out/classification/{name}-{class}-128.png");
            side_by_side(&img, &r, &path);
            row.push((img.error(&truth, 2.0 / 255.0).rmse, path));
        }
        println!("| {name} | {:.4} | {:.4} | {}, {} |", row[0].0, row[1].0, row[0].1, row[1].1);
    }
    drop(sh);
}
