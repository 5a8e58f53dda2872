//! OOP benchmark (not a test): `cargo bench --bench oop`. The thesis Table 3.6
//! configurations this machine can run: 512^2, 128/256/512 slices, clipping on (CPU
//! polygons, hardware planes) and off, each blend precision. Reports the GPU time (median,
//! min, max of 5 frames after 1 warm-up), fragment invocations and error against the f64
//! reference (post-classified BuckyBall, unlit, the thesis's Pst column).

use voltex::frame::RgbaImage;
use voltex::render::Renderer;
use voltex::scene::file::parse;
use voltex::scene::Prepared;
use voltex::vk::{Context, ContextOptions, Sources, Validation};

fn main() {
    std::env::set_var("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()));
    let ctx = Context::new(&ContextOptions { validation: Validation::Off, ..Default::default() }).expect("vulkan");
    let sh = voltex::render::shader_compiler(Sources::Embedded).expect("shaderc");
    println!("device: {}\n", ctx.info);
    println!("| slices | clip | precision | GPU ms (median, min-max) | fragment invocations | RMSE vs f64 | max |");
    println!("|---|---|---|---|---|---|---|");
    for samples in [128, 256, 512] {
        let base = format!(
            "technique = \"oop\"\ntf = \"bucky\"\nlighting = false\nsamples = {samples}\n[dataset]\nkind = \"bucky\"\nsize = 32\n[viewport]\nwidth = 512\nheight = 512\n[camera]\nyaw = 30\npitch = 20\n"
        );
        let s0 = parse(&base, "bench", None, &[]).unwrap();
        let prep = Prepared::new(&s0).unwrap();
        let r = voltex::reference::render(&s0, &prep);
        let reference = RgbaImage::from_f64(r.width, r.height, &r.rgba);
        for clip in ["cpu", "planes", "none"] {
            for precision in ["rgba8", "rgba16f", "rgba32f"] {
                let s = parse(&base, "bench", None, &[format!("oop.clip={clip}"), format!("precision={precision}")])
                    .unwrap();
                let mut rd = Renderer::new(&ctx, &sh, &s, &prep).expect("renderer");
                let _ = rd.render(&ctx, &s).expect("warm-up");
                let mut ms = Vec::new();
                let mut last = None;
                for _ in 0..5 {
                    let f = rd.render(&ctx, &s).expect("render");
                    ms.push(f.gpu_ms());
                    last = Some(f);
                }
                rd.destroy(&ctx);
                ms.sort_by(f64::total_cmp);
                let f = last.unwrap();
                let e = f.image.error(&reference, 2.0 / 255.0);
                println!(
                    "| {samples} | {clip} | {precision} | {:.1} ({:.1}-{:.1}) | {} | {:.5} | {:.3} |",
                    ms[2],
                    ms[0],
                    ms[4],
                    f.passes[0].fragment_invocations.unwrap_or(0),
                    e.rmse,
                    e.max_abs
                );
            }
        }
    }
}
