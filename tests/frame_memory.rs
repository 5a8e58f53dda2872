//! Resident memory stays flat over many frames (issue 19: about 0.75 MB a frame).
//!
//! Cause found on lavapipe (Mesa 22.3): a shader with an `if` on uniforms only (`if
//! (P.eye.w > 0.5)` in glsl/lib/ray.glsl camera_ray, likewise project.glsl) had lavapipe
//! "inline" those uniforms and recompile the shader with LLVM at every submission, never
//! freeing the old one (Mesa 23.1 caches the variants). The shaders now select perspective or
//! orthographic arithmetically; this test fails with the branch back in (tried: 300 MB).

mod common;

use voltex::render::Renderer;
use voltex::scene::{file, Prepared};

fn rss_kib() -> u64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap();
    s.lines().find(|l| l.starts_with("VmRSS:")).and_then(|l| l.split_whitespace().nth(1)).unwrap().parse().unwrap()
}

#[test]
fn resident_memory_stays_flat_over_many_frames() {
    for technique in ["ios", "oop", "iom"] {
        flat_for(technique);
    }
}

fn flat_for(technique: &str) {
    let set: Vec<String> = ["viewport.width=16", "viewport.height=16", "samples=16", "dataset.size=8"]
        .iter()
        .map(|s| s.to_string())
        .chain([format!("technique=\"{technique}\"")])
        .collect();
    let scene = file::default_with(&set).unwrap();
    let prep = Prepared::new(&scene).unwrap();
    common::with_gpu(|ctx, shaders| {
        let mut r = Renderer::new(ctx, shaders, &scene, &prep).unwrap();
        for _ in 0..50 {
            r.render(ctx, &scene).unwrap();
        }
        let warm = rss_kib();
        for _ in 0..400 {
            r.render(ctx, &scene).unwrap();
        }
        let grown = rss_kib().saturating_sub(warm);
        r.destroy(ctx);
        // 0.75 MB a frame would be 300 MB; allow 16 MB of allocator noise.
        assert!(grown < 16 * 1024, "{technique}: resident memory grew {grown} KiB over 400 frames after warm-up");
    })
}
