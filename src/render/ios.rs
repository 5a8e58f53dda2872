//! IOS: the image-order single-pass ray-casting command-buffer builder (thesis Sect. 3.4.9).
//!
//! One pass: the volume's bounding box is rasterised (front faces culled, so each covered
//! pixel gets exactly one fragment, also with the camera inside), and glsl/ios.frag marches
//! the whole ray in the fragment shader. The pass is bracketed by timestamps, a pipeline
//! statistics query (fragment invocations) and a precise occlusion query, and renders with
//! dynamic rendering into an RGBA32F target: blending happens in the shader in float32
//! (thesis Table 3.5: BP 32 for IOS).

use super::common::{self, PipelineDesc, Shared, SinglePass};
use super::{FrameResult, Plan, Resource};
use crate::scene::{effects, Classification, MultiIsoLookup, Prepared, Scene};
use crate::vk::{Context, Destroy, ShaderCompiler, Stage, Variant, VkError};
use ash::vk;

/// The RGBA32F target: IOS composites in the shader, so the target only stores the result.
pub const TARGET_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// The shader variants a scene needs: only the features it uses are compiled in.
pub fn variants(scene: &Scene) -> (Variant, Variant) {
    let vs = Variant::new("proxy_box.vert", Stage::Vertex);
    let fs = classification_defines(Variant::new("ios.frag", Stage::Fragment), scene)
        .define("SKIPPING", (scene.accel.skipping == crate::scene::Skipping::Tf) as u32)
        .define("SAMPLE_COUNT", scene.count_samples as u32);
    (vs, fs)
}

/// The fetch-throughput micro-benchmark (the study's ceiling): the scene's volume, view and
/// samples, marched with no classification. Returns trilinear samples per second (median of
/// `frames` after one warm-up) and the samples per frame.
pub fn fetch_ceiling(
    ctx: &Context,
    shaders: &ShaderCompiler,
    scene: &Scene,
    prep: &Prepared,
    frames: u32,
) -> Result<(f64, u64), VkError> {
    let ios = Scene { technique: crate::scene::Technique::Ios, ..scene.clone() };
    let mut r = IosRenderer::build(ctx, shaders, &ios, prep, true)?;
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

/// The defines shared by the builders' fragment shaders: volume layout, classification,
/// lighting, effects.
pub fn classification_defines(fs: Variant, scene: &Scene) -> Variant {
    let enc = scene.encoding();
    let mut fs = fs
        .define("VOLUME_GRADIENT", enc.gradient as u32)
        .define("VOLUME_REMAPPED", (enc.gradient && enc.precision.remapped()) as u32);
    fs = match scene.classification {
        Classification::Post => fs.define("CLASSIFY_POST", 1).define("LIGHTING", scene.lighting as u32),
        Classification::Iso => fs
            .define("CLASSIFY_ISO", 1)
            .define("LEAPING", (scene.accel.leaping == crate::scene::Leaping::Distance) as u32)
            .define(
                "LEAP_LUT",
                (scene.accel.leaping == crate::scene::Leaping::Distance && scene.accel.leap_lut) as u32,
            ),
        Classification::Pre => fs
            .define("CLASSIFY_PRE", 1)
            .define("LIGHTING", scene.lighting as u32)
            .define("PREINT_SIZE", format!("{}.0", scene.preint_size)),
        Classification::MultiIso => {
            fs.define("CLASSIFY_MULTI_ISO", 1).define("ISO_TABLES", (scene.multi_iso == MultiIsoLookup::Table) as u32)
        }
    };
    if let Some(list) = effects::effects_define(scene) {
        fs = fs.define("EFFECTS", list);
    }
    fs
}

pub fn plan(scene: &Scene) -> Plan {
    let (vs, fs) = variants(scene);
    let mut resources = common::planned_resources(scene);
    resources.push(common::image_resource(
        "target",
        vk::ImageType::TYPE_2D,
        TARGET_FORMAT,
        [scene.width(), scene.height(), 1],
    ));
    resources.push(Resource::buffer("readback", scene.width() as u64 * scene.height() as u64 * 16));
    Plan { variants: vec![vs, fs], resources, passes: vec!["raycast"] }
}

pub struct IosRenderer {
    pub variants: (Variant, Variant),
    pass: SinglePass,
    /// What was created, for `voltex check` and the tests.
    pub resources: Vec<Resource>,
}

impl IosRenderer {
    pub fn new(ctx: &Context, shaders: &ShaderCompiler, scene: &Scene, prep: &Prepared) -> Result<Self, VkError> {
        Self::build(ctx, shaders, scene, prep, false)
    }

    fn build(
        ctx: &Context,
        shaders: &ShaderCompiler,
        scene: &Scene,
        prep: &Prepared,
        fetch_ceiling: bool,
    ) -> Result<Self, VkError> {
        let shared = ctx.guard(Shared::new(ctx, shaders, scene, prep)?);
        let mut resources = shared.resources.clone();
        let mut variants = variants(scene);
        if fetch_ceiling {
            variants.1 = variants.1.define("FETCH_CEILING", 1);
        }
        // Front faces (wound counter-clockwise from outside) are culled: the back faces
        // cover the box's footprint exactly once, whether the eye is outside or inside.
        let desc = PipelineDesc {
            cull: vk::CullModeFlags::FRONT,
            blend: None,
            vertex_stride: None,
            format: TARGET_FORMAT,
            depth: None,
            opacity_identity: shared.opacity_identity(),
        };
        let pass = SinglePass::new(ctx, shaders, scene, shared, &mut resources, "ios target", &variants, &desc)?;
        Ok(Self { variants, pass, resources })
    }

    pub fn shared(&self) -> &Shared {
        &self.pass.shared
    }

    /// The last frame's target and the layout it was left in.
    pub fn output(&self) -> (&crate::vk::Image, vk::ImageLayout) {
        self.pass.output()
    }

    /// Render one frame of `scene` (camera, light, iso-value and ERT may differ from the
    /// scene the renderer was built for; the dataset, classification, tables and viewport
    /// may not).
    /// Render one frame: `submit`, then `collect`.
    pub fn render(&mut self, ctx: &Context, scene: &Scene) -> Result<FrameResult, VkError> {
        self.submit(ctx, scene)?;
        self.collect(ctx)
    }

    /// Wait for the submitted frame and read it back.
    pub fn collect(&mut self, ctx: &Context) -> Result<FrameResult, VkError> {
        self.pass.collect(ctx)
    }

    /// Submit one frame without waiting for it.
    pub fn submit(&mut self, ctx: &Context, scene: &Scene) -> Result<(), VkError> {
        self.pass.submit(ctx, scene, "raycast", |cmd, pipeline, layout, set| {
            // SAFETY: all bound objects are alive; recording inside the rendering instance.
            unsafe {
                ctx.device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
                ctx.device.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, layout, 0, &[set], &[]);
                // The 12 triangles of the bounding box, from gl_VertexIndex.
                ctx.device.cmd_draw(cmd, 36, 1, 0, 0);
            }
        })
    }

    pub fn destroy(self, ctx: &Context) {
        self.pass.destroy(ctx);
    }
}

impl Destroy for IosRenderer {
    fn destroy(self, ctx: &Context) {
        IosRenderer::destroy(self, ctx)
    }
}
