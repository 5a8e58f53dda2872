//! The fetch ceiling: how many trilinear volume samples per second the device fetches when
//! nothing else is done with them (IOS's `FETCH_CEILING` variant), the bound the study sets
//! the techniques' throughput against.

use crate::render::ios::IosRenderer;
use crate::scene::{Prepared, Scene};
use crate::vk::{Context, ShaderCompiler, VkError};

/// The fetch-throughput micro-benchmark (the study's ceiling): the scene's volume, view and
/// samples, marched by IOS with no classification. Returns trilinear samples per second (median of
/// `frames` after one warm-up) and the samples per frame.
pub fn fetch_ceiling(
    ctx: &Context,
    shaders: &ShaderCompiler,
    scene: &Scene,
    prep: &Prepared,
    frames: u32,
) -> Result<(f64, u64), VkError> {
    // The scene's own volume texture: auto resolved for its technique, not for IOS.
    let ios = Scene {
        technique: crate::scene::Technique::Ios,
        gradient_storage: scene.resolved_gradient_storage(),
        ..scene.clone()
    };
    let mut r = IosRenderer::new_fetch_ceiling(ctx, shaders, &ios, prep)?;
    let mut ms = Vec::new();
    let mut result = Ok(());
    for i in 0..=frames.max(1) {
        match r.render(ctx, &ios) {
            Ok(f) if i > 0 => ms.push(f.gpu_ms()),
            Ok(_) => {}
            Err(e) => {
                result = Err(e);
                break;
            }
        }
    }
    r.destroy(ctx);
    result?;
    ms.sort_by(f64::total_cmp);
    let samples: u64 = crate::reference::full_ray_samples(&ios, prep).iter().map(|&n| n as u64).sum();
    let median = ms[ms.len() / 2].max(1e-6);
    Ok((samples as f64 / (median * 1e-3), samples))
}
