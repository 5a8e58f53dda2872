//! The GPU techniques, each its own command-buffer builder (thesis Chapter 3): `ios`
//! (image-order single-pass ray casting), `oop` (object-order proxy slices) and `iom`
//! (image-order multi-pass ray casting). What they share: `bindings` (the numbers of set 0),
//! `shared` (that set's resources), `uniforms` (the frame parameters), `variants` (the
//! shader defines), `pipeline` (pipelines and dynamic rendering), `single_pass` (the
//! single-pass frame, targets and readback) and `skip` (TF skipping's distance map).

pub mod bindings;
pub mod iom;
pub mod ios;
pub mod mip;
pub mod oop;
pub mod params_block;
pub mod pipeline;
pub mod shared;
pub mod single_pass;
pub mod skip;
pub mod uniforms;
pub mod variants;
pub mod volume_textures;

use crate::frame::RgbaImage;
use crate::scene::effects;
use crate::scene::{Prepared, Scene, Technique};
use crate::vk::{Context, PassResult, ShaderCompiler, Sources, Variant, VkError};
use std::sync::Arc;

/// The shader compiler with the generators of `generated/bindings.glsl` and
/// `generated/effects.glsl` installed: the one place where the binding numbers and the
/// effect registry reach the shaders.
pub fn shader_compiler(sources: Sources) -> Result<ShaderCompiler, VkError> {
    Ok(ShaderCompiler::new(sources)?.with_generator(Arc::new(|name: &str, variant: &Variant| match name {
        "generated/bindings.glsl" => Some(Ok(bindings::glsl())),
        "generated/params.glsl" => Some(Ok(uniforms::Params::glsl("Params", "B_PARAMS", "P"))),
        "generated/effects.glsl" => Some(
            effects::glsl::generated_glsl(
                variant.defines.get("EFFECTS").map(String::as_str).unwrap_or(""),
                bindings::EFFECT_PARAMS,
                bindings::FIRST_EFFECT_TEXTURE,
            )
            .map_err(Into::into),
        ),
        "generated/user_functions.glsl" => {
            let get = |k: &str| variant.defines.get(k).map(String::as_str).unwrap_or("");
            Some(
                effects::glsl::user_noise_perm(get("EFFECTS"), bindings::FIRST_EFFECT_TEXTURE)
                    .and_then(|perm| effects::user_glsl::generated(get("USER_SOURCES"), perm))
                    .map_err(Into::into),
            )
        }
        _ => None,
    })))
}

/// What a technique compiles, allocates and runs for a scene, computed without a device:
/// the builder creates exactly this (tests compare it with what was created), and `voltex
/// check` prints it.
pub struct Plan {
    pub variants: Vec<Variant>,
    pub resources: Vec<Resource>,
    pub passes: Vec<&'static str>,
}

/// What a technique compiles, allocates and runs for a scene, without a device. It cannot
/// fail: every technique has a builder, and what a scene may not ask for its validation has
/// already refused.
pub fn plan(scene: &Scene) -> Plan {
    match scene.technique {
        Technique::Ios => ios::plan(scene),
        Technique::Oop => oop::plan(scene),
        Technique::Iom => iom::plan(scene),
    }
}

/// One rendered frame: the float image as read back, and per-pass GPU numbers.
#[derive(Clone, Debug)]
pub struct FrameResult {
    pub image: RgbaImage,
    pub passes: Vec<PassResult>,
    /// CPU wall time from queue submit to fence signal, ms.
    pub cpu_submit_ms: f64,
    /// Samples each ray evaluated, row-major (IOS with `count_samples`; Fig 3.11).
    pub sample_counts: Option<Vec<u32>>,
    /// Beside each ray's count, the largest count in its SIMD group (`subgroupMax` over the
    /// device's subgroup): what the group's lanes paid for, since a loop runs until its
    /// longest lane ends. 0 where the ray missed the volume; a ray that entered and took no
    /// sample holds its group's count. None where the device lacks fragment subgroup
    /// arithmetic (glsl/lib/count.glsl SAMPLE_GROUPS).
    pub group_sample_counts: Option<Vec<u32>>,
    /// Where the counting scene skips or leaps, the look-ups of the skip map and the leap
    /// distance each ray made (glsl/lib/count.glsl SAMPLE_LOOKUPS): the acceleration's own
    /// work, which the samples leave out.
    pub lookup_counts: Option<Vec<u32>>,
    /// Beside each ray's look-ups, the most any ray of its SIMD group made (as
    /// `group_sample_counts`).
    pub group_lookup_counts: Option<Vec<u32>>,
}

impl FrameResult {
    pub fn gpu_ms(&self) -> f64 {
        self.passes.iter().map(|p| p.gpu_ms).sum()
    }
}

/// A GPU resource a renderer created: what `voltex check` lists and tests inspect.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Resource {
    pub name: String,
    pub kind: String,
    pub bytes: u64,
}

impl Resource {
    pub fn image(name: &str, img: &crate::vk::Image) -> Self {
        let e = img.extent;
        Self {
            name: name.into(),
            kind: format!("{:?} {}x{}x{} {:?}", img.ty, e.width, e.height, e.depth, img.format),
            bytes: img.bytes,
        }
    }
    pub fn buffer(name: &str, bytes: u64) -> Self {
        Self { name: name.into(), kind: "buffer".into(), bytes }
    }
}

/// The technique a scene names, built for that scene.
pub enum Renderer {
    Ios(ios::IosRenderer),
    Oop(oop::OopRenderer),
    Iom(Box<iom::IomRenderer>),
}

impl Renderer {
    pub fn new(ctx: &Context, shaders: &ShaderCompiler, scene: &Scene, prep: &Prepared) -> Result<Self, VkError> {
        Self::build(ctx, shaders, scene, prep, None)
    }

    /// A renderer that takes `base`'s volume textures (one copy on the device, src/render/
    /// volume_textures.rs) where they are what `scene` needs of `prep`: `base` built from this
    /// `prep` (the same storage) with the same encoding. Otherwise, as `new`, its own. With
    /// `volume_layout = "auto"` the scene takes the base's layout, which auto chose for the
    /// camera the base was built at: the layout is a speed choice (the images are the same),
    /// and a second copy of the volume for another camera is not worth it.
    pub fn new_sharing(
        ctx: &Context,
        shaders: &ShaderCompiler,
        scene: &Scene,
        prep: &Prepared,
        base: &Renderer,
    ) -> Result<Self, VkError> {
        let textures = base.shared().volume_textures();
        let pinned = Scene { volume_layout: textures.layout(), ..scene.clone() };
        let scene = if scene.volume_layout == crate::scene::VolumeLayout::Auto && textures.serve(&pinned, prep) {
            &pinned
        } else {
            scene
        };
        Self::build(ctx, shaders, scene, prep, Some(textures))
    }

    fn build(
        ctx: &Context,
        shaders: &ShaderCompiler,
        scene: &Scene,
        prep: &Prepared,
        share: Option<&std::sync::Arc<volume_textures::VolumeTextures>>,
    ) -> Result<Self, VkError> {
        match scene.technique {
            Technique::Ios => Ok(Renderer::Ios(ios::IosRenderer::new(ctx, shaders, scene, prep, share)?)),
            Technique::Oop => Ok(Renderer::Oop(oop::OopRenderer::new(ctx, shaders, scene, prep, share)?)),
            Technique::Iom => Ok(Renderer::Iom(Box::new(iom::IomRenderer::new(ctx, shaders, scene, prep, share)?))),
        }
    }

    /// Submit a frame without waiting for it (IOS, OOP; IOM renders synchronously here): the
    /// CPU is free until `collect`, which waits for it and reads it back. What the demo uses
    /// to read a frame's timestamps only once the device has finished it.
    pub fn submit(&mut self, ctx: &Context, scene: &Scene) -> Result<(), VkError> {
        match self {
            Renderer::Ios(r) => r.submit(ctx, scene),
            Renderer::Oop(r) => r.submit(ctx, scene),
            Renderer::Iom(r) => r.submit(ctx, scene),
        }
    }

    pub fn collect(&mut self, ctx: &Context) -> Result<FrameResult, VkError> {
        match self {
            Renderer::Ios(r) => r.collect(ctx),
            Renderer::Oop(r) => r.collect(ctx),
            Renderer::Iom(r) => r.collect(ctx),
        }
    }

    /// One frame: `submit`, then `collect`.
    pub fn render(&mut self, ctx: &Context, scene: &Scene) -> Result<FrameResult, VkError> {
        self.submit(ctx, scene)?;
        self.collect(ctx)
    }

    /// The offscreen target of the last frame and the layout it was left in: what the demo
    /// presents.
    pub fn output(&self) -> (&crate::vk::Image, crate::vk::raw::ImageLayout) {
        match self {
            Renderer::Ios(r) => r.output(),
            Renderer::Oop(r) => r.output(),
            Renderer::Iom(r) => r.output(),
        }
    }

    /// The bindings every technique shares (the skip map's build report lives there).
    pub fn shared(&self) -> &shared::Shared {
        match self {
            Renderer::Ios(r) => r.shared(),
            Renderer::Oop(r) => r.shared(),
            Renderer::Iom(r) => &r.shared,
        }
    }

    /// Upload a new TF and the tables built from it (`Prepared::with_tf`) into this
    /// renderer's images, keeping every pipeline: what a TF edit in the demo does. Waits for
    /// nothing: the caller has collected the frame in flight. TF skipping's distance map is
    /// rebuilt into its buffer by its compute passes, compiled with the renderer.
    pub fn update_tf(&mut self, ctx: &Context, scene: &Scene, prep: &Prepared) -> Result<(), VkError> {
        match self {
            Renderer::Ios(r) => r.shared_mut().update_tf(ctx, scene, prep),
            Renderer::Oop(r) => r.shared_mut().update_tf(ctx, scene, prep),
            Renderer::Iom(r) => r.shared.update_tf(ctx, scene, prep),
        }
    }

    pub fn resources(&self) -> &[Resource] {
        match self {
            Renderer::Ios(r) => &r.resources,
            Renderer::Oop(r) => &r.resources,
            Renderer::Iom(r) => &r.resources,
        }
    }

    pub fn variants(&self) -> Vec<Variant> {
        match self {
            Renderer::Ios(r) => vec![r.variants.0.clone(), r.variants.1.clone()],
            Renderer::Oop(r) => r.variants.clone(),
            Renderer::Iom(r) => r.variants.clone(),
        }
    }

    pub fn destroy(self, ctx: &Context) {
        match self {
            Renderer::Ios(r) => r.destroy(ctx),
            Renderer::Oop(r) => r.destroy(ctx),
            Renderer::Iom(r) => (*r).destroy(ctx),
        }
    }
}

impl crate::vk::Destroy for Renderer {
    fn destroy(self, ctx: &Context) {
        Renderer::destroy(self, ctx)
    }
}
