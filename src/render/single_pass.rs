//! What the single-pass builders (IOS, OOP) share: `SinglePass` (the shared set, one
//! pipeline, the target, its readback and the pass queries), the single-pass frame, and the
//! decoding of targets read back (also IOM's).

use super::pipeline::{begin_rendering, pipeline_with, PipelineDesc};
use super::shared::Shared;
use super::Resource;
use crate::frame::RgbaImage;
use crate::scene::Scene;
use crate::vk::memory::{barrier, record_readback};
use crate::vk::{Buffer, Context, Destroy, Guard, Image, VkError};
use ash::vk;
use gpu_allocator::MemoryLocation;

pub use crate::vk::memory::{buffer_barrier, record_host_read};

/// What a single-pass builder (IOS, OOP) owns besides its geometry: the shared bindings,
/// one pipeline, the target, its readback and the pass queries.
pub struct SinglePass {
    pub shared: Shared,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    format: vk::Format,
    target: Image,
    readback: Buffer,
    queries: crate::vk::PassQueries,
    /// The submitted frame `collect` waits for.
    pending: Option<crate::vk::Pending>,
}

impl SinglePass {
    /// Create the target and readback (recorded in `resources`) and the pipeline of
    /// `variants` over the shared set.
    /// `shared` is guarded: an error here destroys it with the rest.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        ctx: &Context,
        shaders: &crate::vk::ShaderCompiler,
        scene: &Scene,
        shared: Guard<'_, Shared>,
        resources: &mut Vec<Resource>,
        target_name: &str,
        variants: &(crate::vk::Variant, crate::vk::Variant),
        desc: &PipelineDesc,
    ) -> Result<Self, VkError> {
        Self::new_with_sets(ctx, shaders, scene, shared, resources, target_name, variants, desc, &[])
    }

    /// `new` with descriptor set layouts after the shared set's (sets 1, ...), which the
    /// caller's `draw` binds (OOP's MIP resolve reads its extremum target at set 1).
    #[allow(clippy::too_many_arguments)]
    pub fn new_with_sets(
        ctx: &Context,
        shaders: &crate::vk::ShaderCompiler,
        scene: &Scene,
        shared: Guard<'_, Shared>,
        resources: &mut Vec<Resource>,
        target_name: &str,
        variants: &(crate::vk::Variant, crate::vk::Variant),
        desc: &PipelineDesc,
        extra_sets: &[vk::DescriptorSetLayout],
    ) -> Result<Self, VkError> {
        let target = ctx.guard(target_and_readback(ctx, target_name, desc.format, scene, resources)?);
        let layouts: Vec<vk::DescriptorSetLayout> =
            std::iter::once(shared.set_layout).chain(extra_sets.iter().copied()).collect();
        let pipeline = ctx.guard(pipeline_with(ctx, shaders, variants, &layouts, 0, desc)?);
        // Two passes at most: a pre-pass (OOP's MIP slices) and the pass into the target.
        let queries = crate::vk::PassQueries::new(ctx, 2)?;
        let ((layout, pipeline), (target, readback)) = (pipeline.into_inner(), target.into_inner());
        let shared = shared.into_inner();
        Ok(Self { shared, layout, pipeline, format: desc.format, target, readback, queries, pending: None })
    }

    /// Start a frame: check the viewport, write the parameters, record the pass `name`
    /// around `draw(cmd, pipeline, layout, set)` with the target's readback, and submit it
    /// without waiting. `collect` waits for it and reads the image and the queries back. A
    /// frame still pending is refused (its parameters and queries are in use).
    pub fn submit(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        name: &str,
        draw: impl FnOnce(vk::CommandBuffer, vk::Pipeline, vk::PipelineLayout, vk::DescriptorSet),
    ) -> Result<(), VkError> {
        self.submit_with_prepass(ctx, scene, |_, _| {}, name, draw)
    }

    /// `submit` with `pre(cmd, queries)` recorded first, outside the target's rendering (a
    /// pass of its own into another target, bracketing itself with `queries`).
    pub fn submit_with_prepass(
        &mut self,
        ctx: &Context,
        scene: &Scene,
        pre: impl FnOnce(vk::CommandBuffer, &mut crate::vk::PassQueries),
        name: &str,
        draw: impl FnOnce(vk::CommandBuffer, vk::Pipeline, vk::PipelineLayout, vk::DescriptorSet),
    ) -> Result<(), VkError> {
        if self.pending.is_some() {
            return Err(VkError::Setup("a frame is still pending: collect it before submitting the next".into()));
        }
        if (scene.width(), scene.height()) != (self.target.extent.width, self.target.extent.height) {
            return Err(VkError::Setup("viewport changed: build a new renderer".into()));
        }
        self.shared.update(scene)?;
        let (pipeline, layout, set) = (self.pipeline, self.layout, self.shared.set);
        let counts = self.shared.sample_counts.as_ref();
        let pending =
            single_pass_frame_with(ctx, &mut self.queries, &self.target, &self.readback, counts, pre, name, |cmd| {
                draw(cmd, pipeline, layout, set)
            })?;
        self.pending = Some(pending);
        Ok(())
    }

    /// Whether a submitted frame waits to be collected.
    pub fn is_pending(&self) -> bool {
        self.pending.is_some()
    }

    /// Wait for the submitted frame; its image, sample counts and per-pass queries.
    pub fn collect(&mut self, ctx: &Context) -> Result<super::FrameResult, VkError> {
        let pending = self.pending.take().ok_or_else(|| VkError::Setup("no frame was submitted".into()))?;
        let cpu_submit_ms = pending.wait(ctx)?;
        let passes = self.queries.results(ctx)?;
        let (w, h) = (self.target.extent.width, self.target.extent.height);
        let image = decode_target(self.format, w, h, self.readback.mapped());
        // A frame's worth each: the rays' samples, their groups', then with look-ups counted
        // the rays' look-ups and their groups' (see shared::count_words).
        let (mut sample_counts, mut group_sample_counts, mut lookup_counts, mut group_lookup_counts) =
            (None, None, None, None);
        if let Some(b) = self.shared.sample_counts.as_ref() {
            let all: Vec<u32> =
                b.mapped().chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
            let mut frames = all.chunks_exact((w * h) as usize).map(<[u32]>::to_vec);
            let groups = self.shared.sample_groups();
            sample_counts = frames.next();
            group_sample_counts = frames.next().filter(|_| groups);
            lookup_counts = frames.next();
            group_lookup_counts = frames.next().filter(|_| groups);
        }
        Ok(super::FrameResult {
            image,
            passes,
            cpu_submit_ms,
            sample_counts,
            group_sample_counts,
            lookup_counts,
            group_lookup_counts,
        })
    }

    /// The last frame's target and the layout it was left in.
    pub fn output(&self) -> (&Image, vk::ImageLayout) {
        (&self.target, vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
    }
}

impl Destroy for SinglePass {
    /// Waits for a pending frame first.
    fn destroy(mut self, ctx: &Context) {
        if let Some(p) = self.pending.take() {
            let _ = p.wait(ctx);
        }
        // SAFETY: every submitted frame was waited for; nothing is in flight.
        unsafe {
            let _ = ctx.device.device_wait_idle();
        }
        self.pipeline.destroy(ctx);
        self.layout.destroy(ctx);
        self.shared.destroy(ctx);
        self.target.destroy(ctx);
        self.readback.destroy(ctx);
        self.queries.destroy(ctx);
    }
}

/// The colour target of a single-pass technique and its host-visible readback buffer,
/// recorded in `resources`.
pub fn target_and_readback(
    ctx: &Context,
    name: &str,
    format: vk::Format,
    scene: &Scene,
    resources: &mut Vec<Resource>,
) -> Result<(Image, Buffer), VkError> {
    let target = ctx.guard(Image::new(
        ctx,
        name,
        vk::ImageType::TYPE_2D,
        format,
        vk::Extent3D { width: scene.width(), height: scene.height(), depth: 1 },
        vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
    )?);
    resources.push(Resource::image("target", &target));
    let readback =
        Buffer::new(ctx, "readback", target.bytes, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?;
    resources.push(Resource::buffer("readback", readback.size));
    Ok((target.into_inner(), readback))
}

/// One frame of a single-pass technique: reset the queries, clear the target, bracket the
/// pass `name` with its queries around `draw` (which binds and draws inside the rendering
/// instance), read the target back. Submitted, not waited for.
pub fn single_pass_frame(
    ctx: &Context,
    queries: &mut crate::vk::PassQueries,
    target: &Image,
    readback: &Buffer,
    sample_counts: Option<&Buffer>,
    name: &str,
    draw: impl FnOnce(vk::CommandBuffer),
) -> Result<crate::vk::Pending, VkError> {
    single_pass_frame_with(ctx, queries, target, readback, sample_counts, |_, _| {}, name, draw)
}

/// `single_pass_frame` with `pre(cmd, queries)` recorded after the queries are reset and
/// before the target's pass.
#[allow(clippy::too_many_arguments)]
pub fn single_pass_frame_with(
    ctx: &Context,
    queries: &mut crate::vk::PassQueries,
    target: &Image,
    readback: &Buffer,
    sample_counts: Option<&Buffer>,
    pre: impl FnOnce(vk::CommandBuffer, &mut crate::vk::PassQueries),
    name: &str,
    draw: impl FnOnce(vk::CommandBuffer),
) -> Result<crate::vk::Pending, VkError> {
    ctx.submit(|cmd| {
        queries.reset(ctx, cmd);
        if let Some(b) = sample_counts {
            // Rays that miss the box write nothing: start every frame from zero.
            // SAFETY: recording outside rendering; the buffer has TRANSFER_DST usage.
            unsafe { ctx.device.cmd_fill_buffer(cmd, b.raw, 0, vk::WHOLE_SIZE, 0) };
            buffer_barrier(
                ctx,
                cmd,
                b,
                (vk::PipelineStageFlags2::CLEAR, vk::AccessFlags2::TRANSFER_WRITE),
                (vk::PipelineStageFlags2::FRAGMENT_SHADER, vk::AccessFlags2::SHADER_STORAGE_WRITE),
            );
        }
        pre(cmd, &mut *queries);
        target_to_attachment(ctx, cmd, target);
        let pass = queries.begin(ctx, cmd, name);
        begin_rendering(ctx, cmd, target);
        draw(cmd);
        // SAFETY: matches begin_rendering above.
        unsafe { ctx.device.cmd_end_rendering(cmd) };
        queries.end(ctx, cmd, pass);
        record_target_readback(ctx, cmd, target, readback);
        if let Some(b) = sample_counts {
            buffer_barrier(
                ctx,
                cmd,
                b,
                (vk::PipelineStageFlags2::FRAGMENT_SHADER, vk::AccessFlags2::SHADER_STORAGE_WRITE),
                (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
            );
        }
    })
}

/// Record: target (COLOR_ATTACHMENT_OPTIMAL) -> TRANSFER_SRC, copy into `readback`, make it
/// visible to the host.
pub fn record_target_readback(ctx: &Context, cmd: vk::CommandBuffer, target: &Image, readback: &Buffer) {
    barrier(
        ctx,
        cmd,
        target.raw,
        (
            vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        ),
        (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_READ, vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
    );
    record_readback(ctx, cmd, target, readback);
    record_host_read(ctx, cmd, readback);
}

/// IEEE half to float.
fn half_to_f32(h: u16) -> f32 {
    let sign = ((h >> 15) as u32) << 31;
    let exp = ((h >> 10) & 0x1f) as u32;
    let frac = (h & 0x3ff) as u32;
    let bits = match (exp, frac) {
        (0, 0) => sign,
        (0, f) => {
            // Subnormal: normalise.
            let mut e = 127 - 15 + 1;
            let mut f = f;
            while f & 0x400 == 0 {
                f <<= 1;
                e -= 1;
            }
            sign | (e << 23) | ((f & 0x3ff) << 13)
        }
        (0x1f, f) => sign | 0x7f80_0000 | (f << 13),
        (e, f) => sign | ((e + 127 - 15) << 23) | (f << 13),
    };
    f32::from_bits(bits)
}

/// The target's texels as float RGBA (RGBA8 UNORM, RGBA16F or RGBA32F).
pub fn decode_target(format: vk::Format, width: u32, height: u32, bytes: &[u8]) -> RgbaImage {
    let data = match format {
        vk::Format::R8G8B8A8_UNORM => {
            bytes.chunks_exact(4).map(|c| [0, 1, 2, 3].map(|k| c[k] as f32 / 255.0)).collect()
        }
        vk::Format::R16G16B16A16_SFLOAT => bytes
            .chunks_exact(8)
            .map(|c| [0, 1, 2, 3].map(|k| half_to_f32(u16::from_le_bytes([c[2 * k], c[2 * k + 1]]))))
            .collect(),
        vk::Format::R32G32B32A32_SFLOAT => bytes
            .chunks_exact(16)
            .map(|c| [0, 1, 2, 3].map(|k| f32::from_le_bytes([c[4 * k], c[4 * k + 1], c[4 * k + 2], c[4 * k + 3]])))
            .collect(),
        other => unreachable!("no target format {other:?}"),
    };
    RgbaImage { width, height, data }
}

/// Record: target UNDEFINED -> COLOR_ATTACHMENT_OPTIMAL, after every earlier command that
/// may still read it (the demo's blit of the previous frame, submitted before this one).
pub fn target_to_attachment(ctx: &Context, cmd: vk::CommandBuffer, target: &Image) {
    barrier(
        ctx,
        cmd,
        target.raw,
        (vk::PipelineStageFlags2::ALL_COMMANDS, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
        (
            vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
            vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        ),
    );
}

#[cfg(test)]
mod tests {
    use super::half_to_f32;

    #[test]
    fn half_floats_decode() {
        assert_eq!(half_to_f32(0x3c00), 1.0);
        assert_eq!(half_to_f32(0xc000), -2.0);
        assert_eq!(half_to_f32(0x3555), 0.333_251_95);
        assert_eq!(half_to_f32(0x0001), 5.960_464_5e-8);
        assert!(half_to_f32(0x7e00).is_nan());
        assert_eq!(half_to_f32(0x7c00), f32::INFINITY);
    }
}
