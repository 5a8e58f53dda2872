//! IOM: the image-order multi-pass ray-casting command-buffer builder (thesis Sect. 3.4.5,
//! after Krueger-Westermann and Roettger et al., Figs 3.32-3.38, Eq 3.10).
//!
//! Every stage is recorded here, in order:
//! 1. `entry`: the box's front faces into a float target of entry points;
//! 2. `exit`: the back faces, reading the entry points, write direction * step and ray
//!    length (Eq 3.10). Both are skipped when `iom.reuse_setup` is on and the view did not
//!    change since the last frame.
//! 3. `main k`: each live ray marches `iom.steps` samples, compositing onto the previous
//!    pass's result read from the other ping-pong target (a target cannot be read and
//!    written in one pass). Early fragment tests are forced; the pass never writes depth.
//! 4. `intermediate k`: writes depth 0 (and copies the result into the other target) for
//!    every finished ray: opacity past the ERT threshold, out of samples, or an iso-surface
//!    hit. The main passes test depth LESS against the box's depth (> 0), so the early-z
//!    test culls finished rays from then on; depth is cleared once per frame.
//! 5. `resolve` (MIP / MinIP only, src/render/mip.rs): the main passes carried each ray's
//!    running extremum (Eq 2.21) instead of a colour; this pass reads it from the result
//!    target and writes the TF's colour into the other one, which becomes the result.
//!
//! Empty-space culling (`accel.skipping = "tf"`, `accel.leaping = "distance"`; thesis Sects
//! 3.4.5, 3.4.7: "empty space leaping ... by adapting the intermediate passes", "turning off
//! the main passes by setting the z buffer accordingly with the intermediate pass shader"):
//! the intermediate pass also culls a live ray from the next main pass when every sample that
//! pass would take lies in empty space (glsl/iom_intermediate.frag), so the image is the one
//! without culling. Depth then holds three states, rewritten at every intermediate pass
//! (compare ALWAYS; the thesis: the decision "must be continually computed"): DEPTH_DONE
//! (finished), DEPTH_CULLED (skip the next pass) and DEPTH_RUN. The main passes draw at the
//! constant depth DEPTH_MAIN (viewport depth range [z, z]; DEPTH_CULLED <= DEPTH_MAIN <
//! DEPTH_RUN) and keep their early-z test. A main pass's occlusion count then misses the
//! culled rays, so a `live k` draw after each intermediate pass (depth-only, DEPTH_LIVE
//! between DEPTH_DONE and DEPTH_CULLED, test LESS, no writes, glsl/iom_live.frag) counts the
//! unfinished rays, and that count stops the frame instead. Without culling nothing of this
//! is recorded: plain IOM's passes are today's.
//!
//! A precise occlusion query around each main pass counts the rays still alive. With
//! `iom.stop = "host"` reading it stalls the CPU, so it is read every `iom.query_every`
//! passes (one submission each); the frame stops at the first main pass with no live ray, or
//! at a hard cap of ceil(max samples / steps) + 1 passes. With `iom.stop = "conditional"`
//! the whole frame up to the cap is one submission: after each main pass the query result is
//! copied into a predicate buffer, and the next main and intermediate passes are recorded
//! inside vkCmdBeginConditionalRenderingEXT on it, so the device discards their draws once no
//! ray is alive (their barriers, load and store still run: the measured trade-off). Barriers
//! between the ping-pong targets are synchronization2 image barriers.

use super::pipeline::{self, PipelineDesc};
use super::shared::{self, Shared};
use super::single_pass::decode_target;
use super::variants::classification_defines;
use super::volume_textures::VolumeTextures;
use super::{FrameResult, Plan, Resource};
use crate::scene::{BlendPrecision, Camera, IomStop, Prepared, Scene, Viewport};
use crate::vk::memory::{barrier, barrier_range, depth_range};
use crate::vk::{Buffer, Context, Destroy, Image, PassQueries, ShaderCompiler, Stage, Variant, VkError};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

const RAY_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

/// Empty-space culling's depth states (see the module docs): each is exact in D32 and the
/// comparisons between them (LESS) have a wide margin.
const DEPTH_DONE: f32 = 0.0;
const DEPTH_LIVE: f32 = 0.25;
const DEPTH_CULLED: f32 = 0.5;
const DEPTH_MAIN: f32 = 0.75;
/// The depth target's clear value (the first main pass clears it).
const DEPTH_RUN: f32 = 1.0;

/// Empty-space culling in the intermediate passes: TF skipping or distance leaping on IOM.
pub fn culls(scene: &Scene) -> bool {
    scene.technique == crate::scene::Technique::Iom
        && (scene.accel.skipping == crate::scene::Skipping::Tf
            || scene.accel.leaping == crate::scene::Leaping::Distance)
}

pub fn acc_format(p: BlendPrecision) -> vk::Format {
    match p {
        BlendPrecision::Rgba16f => vk::Format::R16G16B16A16_SFLOAT,
        _ => vk::Format::R32G32B32A32_SFLOAT,
    }
}

/// The pipelines' shader variants: entry, exit, main, intermediate, and with empty-space
/// culling the live-ray count.
pub fn variants(scene: &Scene) -> Vec<(Variant, Variant)> {
    let vs = Variant::new("proxy_box.vert", Stage::Vertex).define("WORLD_OUT", 1);
    // The marching passes read the ray state by pixel, not the box position.
    let vs_plain = Variant::new("proxy_box.vert", Stage::Vertex);
    let mut main = classification_defines(Variant::new("iom_main.frag", Stage::Fragment), scene);
    if scene.iom.order == crate::scene::IomOrder::BackToFront {
        main = main.define("BACK_TO_FRONT", 1);
    }
    let mut inter = Variant::new("iom_intermediate.frag", Stage::Fragment);
    if scene.classification == crate::scene::Classification::Iso {
        inter = inter.define("CLASSIFY_ISO", 1);
    }
    let culling = culls(scene);
    if culling {
        use crate::scene::Classification::{MultiIso, Pre};
        let f = |z: f32| format!("{z:.2}");
        inter = inter
            .define("IOM_CULL", 1)
            .define("IOM_DEPTH_DONE", f(DEPTH_DONE))
            .define("IOM_DEPTH_CULLED", f(DEPTH_CULLED))
            .define("IOM_DEPTH_RUN", f(DEPTH_RUN))
            .define("SKIPPING", (scene.accel.skipping == crate::scene::Skipping::Tf) as u32);
        if matches!(scene.classification, Pre | MultiIso) {
            inter = inter.define(if scene.classification == Pre { "CLASSIFY_PRE" } else { "CLASSIFY_MULTI_ISO" }, 1);
        }
        if scene.accel.leaping == crate::scene::Leaping::Distance {
            inter = super::variants::leaping_defines(inter, scene)
                .define("VOLUME_AXES_ZYX", (scene.encoding().axes == crate::volume::texture::Axes::Zyx) as u32);
        }
    }
    let mut v = vec![
        (vs.clone(), Variant::new("iom_setup.frag", Stage::Fragment).define("ENTRY", 1)),
        (vs.clone(), Variant::new("iom_setup.frag", Stage::Fragment).define("EXIT", 1)),
        (vs_plain.clone(), main),
        (vs_plain.clone(), inter),
    ];
    if culling {
        v.push((vs_plain, Variant::new("iom_live.frag", Stage::Fragment)));
    }
    v
}

/// The index of the first pass named `prefix` ("main", or with culling "live") that counted
/// no live ray.
fn first_empty(passes: &[crate::vk::PassResult], prefix: &str) -> Option<usize> {
    passes.iter().filter(|p| p.name.starts_with(prefix)).position(|p| p.occlusion_samples == Some(0))
}

/// The passes whose occlusion count stops the frame: the main passes, or with empty-space
/// culling the live-ray counts (a main pass does not see the rays it culled).
fn stop_prefix(culling: bool) -> &'static str {
    if culling {
        "live"
    } else {
        "main"
    }
}

/// The hard cap on main passes.
pub fn max_passes(scene: &Scene) -> u32 {
    scene.max_samples_per_ray().div_ceil(scene.iom.steps) + 1
}

/// MIP / MinIP: the resolve pass that applies the TF to the extremum the main passes carried
/// (src/render/mip.rs), drawn over the box's back faces like the main passes.
pub fn resolve_variants(scene: &Scene) -> Option<(Variant, Variant)> {
    super::mip::resolve_variants(scene, Variant::new("proxy_box.vert", Stage::Vertex), 2)
}

/// Every variant the builder compiles, in order.
fn all_variants(scene: &Scene) -> Vec<Variant> {
    let v = variants(scene);
    let mut variants = vec![v[0].0.clone(), v[2].0.clone()];
    variants.extend(v.iter().map(|p| p.1.clone()));
    variants.extend(resolve_variants(scene).map(|r| r.1));
    variants
}

pub fn plan(scene: &Scene) -> Plan {
    let variants = all_variants(scene);
    let mut resources = shared::planned_resources(scene);
    let (w, h) = (scene.width(), scene.height());
    let img = |name, format| shared::image_resource(name, vk::ImageType::TYPE_2D, format, [w, h, 1]);
    let acc = acc_format(scene.precision);
    resources.extend([
        img("entry points", RAY_FORMAT),
        img("ray directions", RAY_FORMAT),
        img("accumulation A", acc),
        img("accumulation B", acc),
        img("depth", DEPTH_FORMAT),
    ]);
    resources.push(Resource::buffer("readback", w as u64 * h as u64 * crate::vk::memory::texel_size(acc)));
    if scene.iom.stop == IomStop::Conditional {
        resources.push(Resource::buffer("live-ray predicates", 4 * max_passes(scene) as u64));
    }
    let mut passes = vec!["entry", "exit", "main k", "intermediate k"];
    if culls(scene) {
        passes.push("live k");
    }
    if scene.classification.is_projection() {
        passes.push("resolve");
    }
    Plan { variants, resources, passes }
}

pub struct IomRenderer {
    pub variants: Vec<Variant>,
    pub shared: Shared,
    layout: vk::PipelineLayout,
    /// Entry, exit, main, intermediate, then the live-ray count (empty-space culling) or the
    /// resolve pass (MIP / MinIP), whose indices follow.
    pipelines: Vec<vk::Pipeline>,
    live_pipeline: Option<usize>,
    resolve_pipeline: Option<usize>,
    set_layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    /// Set 1 for the exit pass (entry points), and for reading accumulation A or B.
    set_exit: vk::DescriptorSet,
    set_read: [vk::DescriptorSet; 2],
    sampler: vk::Sampler,
    entry: Image,
    ray: Image,
    acc: [Image; 2],
    depth: Image,
    readback: Buffer,
    /// Taken out while a frame records (the recording closures borrow the rest of self).
    queries: Option<PassQueries>,
    acc_format: vk::Format,
    /// The view the ray set-up textures hold, for `iom.reuse_setup`: the camera, the
    /// viewport, and the samples and jitter the exit pass bakes into each ray's length.
    setup_view: Option<(Camera, Viewport, u32, bool)>,
    query_every: u32,
    /// The accumulation target the last frame ended in.
    last_out: usize,
    /// `iom.stop = "conditional"`: one 32-bit live-ray count per main pass, the predicates.
    predicates: Option<Buffer>,
    /// A frame `submit` rendered (synchronously: the host-read stop cannot run ahead of the
    /// device), for `collect`.
    done: Option<FrameResult>,
    pub resources: Vec<Resource>,
}

fn layout_state(
    access: vk::AccessFlags2,
    layout: vk::ImageLayout,
) -> (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout) {
    let stage = match layout {
        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL => vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL => vk::PipelineStageFlags2::FRAGMENT_SHADER,
        vk::ImageLayout::TRANSFER_DST_OPTIMAL => vk::PipelineStageFlags2::CLEAR,
        vk::ImageLayout::TRANSFER_SRC_OPTIMAL => vk::PipelineStageFlags2::COPY,
        _ => vk::PipelineStageFlags2::NONE,
    };
    (stage, access, layout)
}
const ATTACH: (vk::AccessFlags2, vk::ImageLayout) =
    (vk::AccessFlags2::COLOR_ATTACHMENT_WRITE, vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
const READ: (vk::AccessFlags2, vk::ImageLayout) =
    (vk::AccessFlags2::SHADER_SAMPLED_READ, vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL);

fn transition(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    img: &Image,
    from: (vk::AccessFlags2, vk::ImageLayout),
    to: (vk::AccessFlags2, vk::ImageLayout),
) {
    barrier(ctx, cmd, img.raw, layout_state(from.0, from.1), layout_state(to.0, to.1));
}

impl IomRenderer {
    /// The builder, with the volume's textures of another renderer of `prep` where they serve
    /// (`share`; src/render/volume_textures.rs).
    pub fn new(
        ctx: &Context,
        shaders: &ShaderCompiler,
        scene: &Scene,
        prep: &Prepared,
        share: Option<&Arc<VolumeTextures>>,
    ) -> Result<Self, VkError> {
        let acc_format = acc_format(scene.precision);
        // Every object is guarded until `Self` owns it: an error on the way releases them.
        let shared = ctx.guard(Shared::new(ctx, shaders, scene, prep, share)?);
        let mut resources = shared.resources.clone();
        let (w, h) = (scene.width(), scene.height());
        let target = |name: &str, format| {
            let usage = if format == DEPTH_FORMAT {
                vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
            } else {
                vk::ImageUsageFlags::COLOR_ATTACHMENT
                    | vk::ImageUsageFlags::SAMPLED
                    | vk::ImageUsageFlags::TRANSFER_SRC
                    | vk::ImageUsageFlags::TRANSFER_DST
            };
            Image::new(ctx, name, vk::ImageType::TYPE_2D, format, vk::Extent3D { width: w, height: h, depth: 1 }, usage)
                .map(|i| ctx.guard(i))
        };
        let entry = target("entry points", RAY_FORMAT)?;
        let ray = target("ray directions", RAY_FORMAT)?;
        let acc_a = target("accumulation A", acc_format)?;
        let acc = ctx.guard([acc_a.into_inner(), target("accumulation B", acc_format)?.into_inner()]);
        let depth = target("depth", DEPTH_FORMAT)?;
        for (n, i) in [
            ("entry points", &*entry),
            ("ray directions", &*ray),
            ("accumulation A", &acc[0]),
            ("accumulation B", &acc[1]),
            ("depth", &*depth),
        ] {
            resources.push(Resource::image(n, i));
        }
        let readback = ctx.guard(Buffer::new(
            ctx,
            "readback",
            acc[0].bytes,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?);
        resources.push(Resource::buffer("readback", readback.size));
        let predicates = ctx.guard(if scene.iom.stop == IomStop::Conditional {
            if ctx.conditional_rendering.is_none() {
                return Err(VkError::Setup(format!(
                    "{} lacks VK_EXT_conditional_rendering, which iom.stop = \"conditional\" needs; use \"host\"",
                    ctx.info.name
                )));
            }
            let b = Buffer::new(
                ctx,
                "live-ray predicates",
                4 * max_passes(scene) as u64,
                vk::BufferUsageFlags::CONDITIONAL_RENDERING_EXT | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuOnly,
            )?;
            resources.push(Resource::buffer("live-ray predicates", b.size));
            Some(b)
        } else {
            None
        });
        let sampler = ctx.guard(shared::sampler(ctx, vk::Filter::NEAREST)?);

        // SAFETY: create infos live across their calls; the handles are guarded until self
        // owns them (the sets are freed with the pool).
        let (set_layout, pool, sets) = unsafe {
            let b = |i| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT)
            };
            let bindings = [b(0), b(1), b(2)];
            let set_layout = ctx.guard(ctx.device.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings),
                None,
            )?);
            let sizes =
                [vk::DescriptorPoolSize { ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, descriptor_count: 9 }];
            let pool = ctx.guard(ctx.device.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default().max_sets(3).pool_sizes(&sizes),
                None,
            )?);
            let layouts = [*set_layout; 3];
            let sets = ctx.device.allocate_descriptor_sets(
                &vk::DescriptorSetAllocateInfo::default().descriptor_pool(*pool).set_layouts(&layouts),
            )?;
            let info = |img: &Image| {
                [vk::DescriptorImageInfo {
                    sampler: *sampler,
                    image_view: img.view,
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                }]
            };
            // The exit pass reads only the entry points (bindings 1 and 2 are not used there).
            let (entry, ray) = (&*entry, &*ray);
            let contents = [[entry, entry, entry], [entry, ray, &acc[0]], [entry, ray, &acc[1]]];
            let infos: Vec<[[vk::DescriptorImageInfo; 1]; 3]> =
                contents.iter().map(|c| [info(c[0]), info(c[1]), info(c[2])]).collect();
            let mut writes = Vec::new();
            for (s, inf) in sets.iter().zip(&infos) {
                for (k, i) in inf.iter().enumerate() {
                    writes.push(
                        vk::WriteDescriptorSet::default()
                            .dst_set(*s)
                            .dst_binding(k as u32)
                            .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                            .image_info(i),
                    );
                }
            }
            ctx.device.update_descriptor_sets(&writes, &[]);
            (set_layout, pool, sets)
        };

        let v = variants(scene);
        let culling = culls(scene);
        let layouts = [shared.set_layout, *set_layout];
        let (opacity_identity, shininess_whole) = (shared.opacity_identity(), shared.shininess_whole());
        let desc = |cull, format, depth| PipelineDesc {
            cull,
            blend: None,
            blend_ops: None,
            vertex_stride: None,
            format,
            depth,
            opacity_identity,
            shininess_whole,
        };
        let descs = [
            // Pass 1: front faces (back faces culled) -> entry points.
            desc(vk::CullModeFlags::BACK, RAY_FORMAT, None),
            // Pass 2: back faces -> direction * step and length.
            desc(vk::CullModeFlags::FRONT, RAY_FORMAT, None),
            // Main: back faces cover every ray, also with the eye inside; depth tested, not written.
            desc(vk::CullModeFlags::FRONT, acc_format, Some((vk::CompareOp::LESS, false))),
            // Intermediate: depth tested and written (gl_FragDepth = 0 for finished rays). With
            // culling every ray's depth state is rewritten at every pass: ALWAYS.
            desc(
                vk::CullModeFlags::FRONT,
                acc_format,
                Some((if culling { vk::CompareOp::ALWAYS } else { vk::CompareOp::LESS }, true)),
            ),
        ];
        // Culling's live-ray count: depth only, tested LESS at DEPTH_LIVE, nothing written.
        let live_desc = desc(vk::CullModeFlags::FRONT, vk::Format::UNDEFINED, Some((vk::CompareOp::LESS, false)));
        // MIP / MinIP: the resolve pass writes the TF's colour over the box's back faces.
        let resolve = resolve_variants(scene);
        let mut pairs: Vec<(&(Variant, Variant), &PipelineDesc)> = v.iter().zip(&descs).collect();
        let live_pipeline = v.get(4).map(|live| {
            pairs.push((live, &live_desc));
            pairs.len() - 1
        });
        let resolve_desc = desc(vk::CullModeFlags::FRONT, acc_format, None);
        let resolve_pipeline = resolve.as_ref().map(|r| {
            pairs.push((r, &resolve_desc));
            pairs.len() - 1
        });
        let mut pipelines = ctx.guard(Vec::new());
        let mut layout = ctx.guard(vk::PipelineLayout::null());
        for (k, (pair, d)) in pairs.into_iter().enumerate() {
            let (l, p) = pipeline::pipeline_with(ctx, shaders, pair, &layouts, 8, d)?;
            pipelines.push(p);
            if k == 0 {
                *layout = l;
            } else {
                // Identical layouts: keep one.
                l.destroy(ctx);
            }
        }
        let queries = PassQueries::new(ctx, 3 + (2 + culling as u32) * max_passes(scene))?;
        let variants = all_variants(scene);
        Ok(Self {
            variants,
            shared: shared.into_inner(),
            layout: layout.into_inner(),
            pipelines: pipelines.into_inner(),
            live_pipeline,
            resolve_pipeline,
            set_layout: set_layout.into_inner(),
            pool: pool.into_inner(),
            set_exit: sets[0],
            set_read: [sets[1], sets[2]],
            sampler: sampler.into_inner(),
            entry: entry.into_inner(),
            ray: ray.into_inner(),
            acc: acc.into_inner(),
            depth: depth.into_inner(),
            readback: readback.into_inner(),
            queries: Some(queries),
            acc_format,
            setup_view: None,
            query_every: scene.iom.query_every,
            last_out: 0,
            predicates: predicates.into_inner(),
            done: None,
            resources,
        })
    }

    fn draw_box(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        pipeline: usize,
        set1: Option<vk::DescriptorSet>,
        pass: u32,
        steps: u32,
    ) {
        let push: Vec<u8> = [pass, steps].iter().flat_map(|v| v.to_le_bytes()).collect();
        // SAFETY: recording inside a rendering instance; all bound objects are alive.
        unsafe {
            ctx.device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipelines[pipeline]);
            ctx.device.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout,
                0,
                &[self.shared.set],
                &[],
            );
            if let Some(s) = set1 {
                ctx.device.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, self.layout, 1, &[s], &[]);
            }
            ctx.device.cmd_push_constants(cmd, self.layout, vk::ShaderStageFlags::FRAGMENT, 0, &push);
            ctx.device.cmd_draw(cmd, 36, 1, 0, 0);
        }
    }

    /// Dynamic rendering into `color` (LOAD or CLEAR), with the depth target when `depth` is
    /// given (CLEAR to 1 on the first main pass, LOAD after).
    fn begin(&self, ctx: &Context, cmd: vk::CommandBuffer, color: &Image, clear: bool, depth: Option<bool>) {
        pipeline::begin_rendering_with(ctx, cmd, color, clear, depth.map(|c| (&self.depth, c)));
    }

    /// The targets' extent.
    fn extent(&self) -> vk::Extent2D {
        vk::Extent2D { width: self.depth.extent.width, height: self.depth.extent.height }
    }

    fn end(ctx: &Context, cmd: vk::CommandBuffer) {
        // SAFETY: matches `begin`.
        unsafe { ctx.device.cmd_end_rendering(cmd) };
    }

    fn depth_barrier(&self, ctx: &Context, cmd: vk::CommandBuffer, from_undefined: bool) {
        let tests = vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS;
        let rw = vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE;
        let layout = vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL;
        let src = if from_undefined {
            (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED)
        } else {
            (tests, rw, layout)
        };
        barrier_range(ctx, cmd, self.depth.raw, depth_range(), src, (tests, rw, layout));
    }

    /// `render`, keeping the result for `collect` (IOM renders synchronously).
    pub fn submit(&mut self, ctx: &Context, scene: &Scene) -> Result<(), VkError> {
        self.done = Some(self.render(ctx, scene)?);
        Ok(())
    }

    pub fn collect(&mut self, _ctx: &Context) -> Result<FrameResult, VkError> {
        self.done.take().ok_or_else(|| VkError::Setup("no frame was submitted".into()))
    }

    pub fn render(&mut self, ctx: &Context, scene: &Scene) -> Result<FrameResult, VkError> {
        if (scene.width(), scene.height()) != (self.acc[0].extent.width, self.acc[0].extent.height) {
            return Err(VkError::Setup("viewport changed: build a new renderer".into()));
        }
        self.shared.update(scene)?;
        let steps = scene.iom.steps;
        let cap = max_passes(scene);
        let view = (scene.camera.clone(), scene.viewport, scene.samples, scene.accel.jitter);
        let setup = !(scene.iom.reuse_setup && self.setup_view.as_ref() == Some(&view));
        let mut cpu_ms = 0.0;
        let mut pass = 0u32;
        let mut first = true;
        // Which accumulation target the last main pass wrote.
        let mut last_out = 0usize;
        let mut queries = self.queries.take().expect("queries are returned after each frame");
        let outcome =
            self.record_frame(ctx, &mut queries, steps, cap, setup, &mut cpu_ms, &mut pass, &mut first, &mut last_out);
        self.queries = Some(queries);
        outcome?;
        self.setup_view = Some(view);
        self.finish(ctx, last_out, cpu_ms, scene)
    }

    #[allow(clippy::too_many_arguments)]
    fn record_frame(
        &self,
        ctx: &Context,
        queries: &mut PassQueries,
        steps: u32,
        cap: u32,
        setup: bool,
        cpu_ms: &mut f64,
        pass: &mut u32,
        first: &mut bool,
        last_out: &mut usize,
    ) -> Result<(), VkError> {
        let this = self;
        let conditional = self.predicates.as_ref().map(|b| (b.raw, ctx.conditional_rendering.as_ref().unwrap()));
        loop {
            // Conditional rendering: the whole frame, up to the cap, in one submission.
            let batch_end = if conditional.is_some() { cap } else { (*pass + self.query_every).min(cap) };
            let (start, is_first) = (*pass, *first);
            *cpu_ms += ctx.submit_and_wait(|cmd| {
                if is_first {
                    queries.reset(ctx, cmd);
                    // Both accumulation targets start at zero: rays that miss are never drawn.
                    for a in &this.acc {
                        barrier(
                            ctx,
                            cmd,
                            a.raw,
                            (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
                            layout_state(vk::AccessFlags2::TRANSFER_WRITE, vk::ImageLayout::TRANSFER_DST_OPTIMAL),
                        );
                        // SAFETY: the image is in TRANSFER_DST_OPTIMAL.
                        unsafe {
                            ctx.device.cmd_clear_color_image(
                                cmd,
                                a.raw,
                                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                                &vk::ClearColorValue { float32: [0.0; 4] },
                                &[crate::vk::memory::color_range()],
                            )
                        };
                        transition(
                            ctx,
                            cmd,
                            a,
                            (vk::AccessFlags2::TRANSFER_WRITE, vk::ImageLayout::TRANSFER_DST_OPTIMAL),
                            READ,
                        );
                    }
                    this.depth_barrier(ctx, cmd, true);
                    if setup {
                        // Pass 1: entry points.
                        barrier(
                            ctx,
                            cmd,
                            this.entry.raw,
                            (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
                            layout_state(ATTACH.0, ATTACH.1),
                        );
                        let q = queries.begin(ctx, cmd, "entry");
                        this.begin(ctx, cmd, &this.entry, true, None);
                        this.draw_box(ctx, cmd, 0, None, 0, steps);
                        Self::end(ctx, cmd);
                        queries.end(ctx, cmd, q);
                        transition(ctx, cmd, &this.entry, ATTACH, READ);
                        // Pass 2: direction * step and length.
                        barrier(
                            ctx,
                            cmd,
                            this.ray.raw,
                            (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
                            layout_state(ATTACH.0, ATTACH.1),
                        );
                        let q = queries.begin(ctx, cmd, "exit");
                        this.begin(ctx, cmd, &this.ray, true, None);
                        this.draw_box(ctx, cmd, 1, Some(this.set_exit), 0, steps);
                        Self::end(ctx, cmd);
                        queries.end(ctx, cmd, q);
                        transition(ctx, cmd, &this.ray, ATTACH, READ);
                    }
                }
                for p in start..batch_end {
                    let (out, inp) = ((p % 2) as usize, ((p + 1) % 2) as usize);
                    // Conditional stop: main and intermediate pass p draw only if main pass
                    // p - 1 had a live ray (with culling: live-ray count p - 1).
                    let predicated = conditional.filter(|_| p > 0);
                    if let Some((buffer, ext)) = predicated {
                        let info =
                            vk::ConditionalRenderingBeginInfoEXT::default().buffer(buffer).offset(4 * (p as u64 - 1));
                        // SAFETY: recording outside rendering; the predicate was written and
                        // made visible by the barrier after main pass p - 1.
                        unsafe { (ext.fp().cmd_begin_conditional_rendering_ext)(cmd, &info) };
                    }
                    // Main pass p: read acc[inp], write acc[out].
                    transition(ctx, cmd, &this.acc[out], READ, ATTACH);
                    let q_main = queries.begin(ctx, cmd, &format!("main {p}"));
                    let q = q_main;
                    this.begin(ctx, cmd, &this.acc[out], false, Some(p == 0));
                    if this.live_pipeline.is_some() {
                        // Culling: at DEPTH_MAIN, culled by DEPTH_CULLED and DEPTH_DONE.
                        pipeline::set_constant_depth(ctx, cmd, this.extent(), Some(DEPTH_MAIN));
                    }
                    this.draw_box(ctx, cmd, 2, Some(this.set_read[inp]), p, steps);
                    Self::end(ctx, cmd);
                    queries.end(ctx, cmd, q);
                    transition(ctx, cmd, &this.acc[out], ATTACH, READ);
                    this.depth_barrier(ctx, cmd, false);
                    // Intermediate pass p: read acc[out], mark finished rays in depth and copy
                    // their result into acc[inp].
                    transition(ctx, cmd, &this.acc[inp], READ, ATTACH);
                    let q = queries.begin(ctx, cmd, &format!("intermediate {p}"));
                    this.begin(ctx, cmd, &this.acc[inp], false, Some(false));
                    this.draw_box(ctx, cmd, 3, Some(this.set_read[out]), p, steps);
                    Self::end(ctx, cmd);
                    queries.end(ctx, cmd, q);
                    transition(ctx, cmd, &this.acc[inp], ATTACH, READ);
                    this.depth_barrier(ctx, cmd, false);
                    // Culling: count the rays the intermediate pass left unfinished.
                    let q_stop = match this.live_pipeline {
                        Some(live) => {
                            let q = queries.begin(ctx, cmd, &format!("live {p}"));
                            pipeline::begin_depth_only(ctx, cmd, &this.depth);
                            pipeline::set_constant_depth(ctx, cmd, this.extent(), Some(DEPTH_LIVE));
                            this.draw_box(ctx, cmd, live, None, p, steps);
                            Self::end(ctx, cmd);
                            queries.end(ctx, cmd, q);
                            this.depth_barrier(ctx, cmd, false);
                            q
                        }
                        None => q_main,
                    };
                    if let Some((buffer, ext)) = conditional {
                        if predicated.is_some() {
                            // SAFETY: matches the begin above, outside rendering.
                            unsafe { (ext.fp().cmd_end_conditional_rendering_ext)(cmd) };
                        }
                        // Main pass p's live-ray count (with culling: live-ray count p) becomes
                        // pass p + 1's predicate.
                        queries.copy_occlusion(ctx, cmd, q_stop, buffer, 4 * p as u64);
                        let m = [vk::MemoryBarrier2::default()
                            .src_stage_mask(vk::PipelineStageFlags2::COPY)
                            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                            .dst_stage_mask(vk::PipelineStageFlags2::CONDITIONAL_RENDERING_EXT)
                            .dst_access_mask(vk::AccessFlags2::CONDITIONAL_RENDERING_READ_EXT)];
                        // SAFETY: recording outside rendering.
                        unsafe {
                            ctx.device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().memory_barriers(&m))
                        };
                    }
                }
            })?;
            *first = false;
            *last_out = ((batch_end - 1) % 2) as usize;
            *pass = batch_end;
            let results = queries.results(ctx)?;
            let prefix = stop_prefix(self.live_pipeline.is_some());
            if conditional.is_some() {
                // The first main pass with no live ray holds the result (the intermediate pass
                // before it copied every finished ray there); later passes drew nothing. With
                // culling, after live-ray count k = 0 both targets hold every ray's result
                // (intermediate pass k copied each into the other).
                *last_out = first_empty(&results, prefix).unwrap_or(cap as usize - 1) % 2;
                return Ok(());
            }
            // Rays alive at the start of the last main pass of the batch (with culling: after
            // its intermediate pass).
            let alive = results.iter().rev().find(|r| r.name.starts_with(prefix)).and_then(|r| r.occlusion_samples);
            if alive == Some(0) || *pass >= cap {
                return Ok(());
            }
        }
    }

    /// Read the result back, and the queries.
    fn finish(
        &mut self,
        ctx: &Context,
        last_out: usize,
        mut cpu_ms: f64,
        scene: &Scene,
    ) -> Result<FrameResult, VkError> {
        // MIP / MinIP: the resolve pass reads the extremum from the result and writes the TF's
        // colour into the other target, which becomes the result.
        let resolve = self.resolve_pipeline;
        let last_out = if resolve.is_some() { 1 - last_out } else { last_out };
        self.last_out = last_out;
        let (result, readback) = (&self.acc[last_out], &self.readback);
        let mut queries = self.queries.take().expect("queries are returned after each frame");
        let outcome = ctx.submit_and_wait(|cmd| {
            if let Some(resolve) = resolve {
                transition(ctx, cmd, result, READ, ATTACH);
                let q = queries.begin(ctx, cmd, "resolve");
                self.begin(ctx, cmd, result, true, None);
                self.draw_box(ctx, cmd, resolve, Some(self.set_read[1 - last_out]), 0, 0);
                Self::end(ctx, cmd);
                queries.end(ctx, cmd, q);
                transition(ctx, cmd, result, ATTACH, READ);
            }
            transition(
                ctx,
                cmd,
                result,
                READ,
                (vk::AccessFlags2::TRANSFER_READ, vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
            );
            crate::vk::memory::record_readback(ctx, cmd, result, readback);
            crate::vk::memory::record_host_read(ctx, cmd, readback);
            transition(
                ctx,
                cmd,
                result,
                (vk::AccessFlags2::TRANSFER_READ, vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
                READ,
            );
        });
        self.queries = Some(queries);
        cpu_ms += outcome?;
        let mut passes = self.queries.as_ref().expect("returned").results(ctx)?;
        // A pass draws the box once: at most one fragment per pixel plus the helper lanes of
        // 2x2 quads. Lavapipe (Mesa 22.3) returns counts far above that for the second and
        // later passes recorded in one command buffer; such counts are dropped rather than
        // reported. The precise occlusion count (live rays) is unaffected.
        let bound = 4 * scene.width() as u64 * scene.height() as u64;
        for p in &mut passes {
            if p.fragment_invocations.is_some_and(|f| f > bound) {
                p.fragment_invocations = None;
                p.clipping_primitives = None;
            }
        }
        if self.predicates.is_some() {
            // Conditional stop: name the passes whose draws the predicate discarded (their
            // barriers, load and store still ran, and their time is the price of not waiting).
            let q = first_empty(&passes, stop_prefix(self.live_pipeline.is_some())).unwrap_or(usize::MAX);
            for p in &mut passes {
                let index = p.name.rsplit(' ').next().and_then(|n| n.parse::<usize>().ok());
                if index.is_some_and(|i| i > q) {
                    p.name.push_str(" (predicated off)");
                }
            }
        }
        let image = decode_target(self.acc_format, scene.width(), scene.height(), self.readback.mapped());
        Ok(FrameResult {
            image,
            passes,
            cpu_submit_ms: cpu_ms,
            sample_counts: None,
            group_sample_counts: None,
            lookup_counts: None,
            group_lookup_counts: None,
        })
    }

    /// The last frame's result and the layout it was left in.
    pub fn output(&self) -> (&Image, vk::ImageLayout) {
        (&self.acc[self.last_out], vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
    }

    pub fn destroy(self, ctx: &Context) {
        // SAFETY: every submission was waited for; nothing is in flight.
        unsafe {
            let _ = ctx.device.device_wait_idle();
        }
        self.pipelines.destroy(ctx);
        self.layout.destroy(ctx);
        self.pool.destroy(ctx);
        self.set_layout.destroy(ctx);
        self.sampler.destroy(ctx);
        self.shared.destroy(ctx);
        [self.entry, self.ray, self.depth].destroy(ctx);
        self.acc.destroy(ctx);
        self.readback.destroy(ctx);
        self.predicates.destroy(ctx);
        self.queries.destroy(ctx);
    }
}

impl Destroy for IomRenderer {
    fn destroy(self, ctx: &Context) {
        IomRenderer::destroy(self, ctx)
    }
}
