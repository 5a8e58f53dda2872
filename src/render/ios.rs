//! IOS: the image-order single-pass ray-casting command-buffer builder (thesis Sect. 3.4.9).
//!
//! One pass: the volume's bounding box is rasterised (front faces culled, so each covered
//! pixel gets exactly one fragment, also with the camera inside), and glsl/ios.frag marches
//! the whole ray in the fragment shader. The pass is bracketed by timestamps, a pipeline
//! statistics query (fragment invocations) and a precise occlusion query, and renders with
//! dynamic rendering into an RGBA32F target: blending happens in the shader in float32
//! (thesis Table 3.5: BP 32 for IOS).

use super::pipeline::PipelineDesc;
use super::shared::{self, Shared};
use super::single_pass::SinglePass;
use super::variants::classification_defines;
use super::volume_textures::VolumeTextures;
use super::{FrameResult, Plan, Resource};
use crate::scene::{Prepared, Scene};
use crate::vk::{Context, Destroy, ShaderCompiler, Stage, Variant, VkError};
use ash::vk;
use std::sync::Arc;

/// The RGBA32F target: IOS composites in the shader, so the target only stores the result.
pub const TARGET_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// The shader variants a scene needs: only the features it uses are compiled in.
pub fn variants(scene: &Scene) -> (Variant, Variant) {
    let (vs, fs) = template_defines(
        Variant::new("proxy_box.vert", Stage::Vertex),
        Variant::new("ios.frag", Stage::Fragment),
        scene,
    );
    let fs = classification_defines(fs, scene)
        .define("SKIPPING", (scene.accel.skipping == crate::scene::Skipping::Tf) as u32)
        .define("SAMPLE_COUNT", scene.count_samples as u32)
        .define("SAMPLE_GROUPS", scene.count_samples as u32)
        .define("SAMPLE_LOOKUPS", super::shared::counts_lookups(scene) as u32);
    (vs, fs)
}

/// Forward mapping's template (src/scene/template.rs): a full-viewport triangle in place of
/// the box, and the rays cast from the intermediate surface (1 sphere, 2 cylinder).
fn template_defines(vs: Variant, fs: Variant, scene: &Scene) -> (Variant, Variant) {
    let Some(t) = &scene.camera.template else { return (vs, fs) };
    let kind = 1 + (t.mapping == crate::scene::template::Mapping::Cylinder) as u32;
    (vs.define("CAMERA_TEMPLATE", kind), fs.define("CAMERA_TEMPLATE", kind).define("TEMPLATE_AXIS", t.axis.index()))
}

pub fn plan(scene: &Scene) -> Plan {
    let (vs, fs) = variants(scene);
    let mut resources = shared::planned_resources(scene);
    resources.push(shared::image_resource(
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
    /// The builder, with the volume's textures of another renderer of `prep` where they serve
    /// (`share`; src/render/volume_textures.rs).
    pub fn new(
        ctx: &Context,
        shaders: &ShaderCompiler,
        scene: &Scene,
        prep: &Prepared,
        share: Option<&Arc<VolumeTextures>>,
    ) -> Result<Self, VkError> {
        Self::build(ctx, shaders, scene, prep, share, false)
    }

    /// The fetch-throughput micro-benchmark's renderer (src/study/ceiling.rs): the scene's
    /// volume, view and samples, marched with no classification (the `FETCH_CEILING` variant).
    pub fn new_fetch_ceiling(
        ctx: &Context,
        shaders: &ShaderCompiler,
        scene: &Scene,
        prep: &Prepared,
    ) -> Result<Self, VkError> {
        Self::build(ctx, shaders, scene, prep, None, true)
    }

    fn build(
        ctx: &Context,
        shaders: &ShaderCompiler,
        scene: &Scene,
        prep: &Prepared,
        share: Option<&Arc<VolumeTextures>>,
        fetch_ceiling: bool,
    ) -> Result<Self, VkError> {
        let shared = ctx.guard(Shared::new(ctx, shaders, scene, prep, share)?);
        let mut resources = shared.resources.clone();
        let mut variants = variants(scene);
        // The SIMD groups' counts where the device has fragment subgroup arithmetic (what the
        // plan assumes); the rays' own counts alone where it does not.
        if !shared.sample_groups() {
            variants.1 = variants.1.define("SAMPLE_GROUPS", 0);
        }
        if fetch_ceiling {
            variants.1 = variants.1.define("FETCH_CEILING", 1);
        }
        // Front faces (wound counter-clockwise from outside) are culled: the back faces
        // cover the box's footprint exactly once, whether the eye is outside or inside.
        let desc = PipelineDesc {
            cull: vk::CullModeFlags::FRONT,
            blend: None,
            blend_ops: None,
            vertex_stride: None,
            format: TARGET_FORMAT,
            depth: None,
            opacity_identity: shared.opacity_identity(),
            shininess_whole: shared.shininess_whole(),
        };
        let pass = SinglePass::new(ctx, shaders, scene, shared, &mut resources, "ios target", &variants, &desc)?;
        Ok(Self { variants, pass, resources })
    }

    pub fn shared(&self) -> &Shared {
        &self.pass.shared
    }

    pub fn shared_mut(&mut self) -> &mut Shared {
        &mut self.pass.shared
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
