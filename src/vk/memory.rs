//! Buffers and images through gpu-allocator, staging uploads and image readback.
//!
//! Resources are destroyed explicitly with `destroy(ctx)`: the Vulkan way, and the
//! validation layer reports anything forgotten when the device is destroyed. Builders hold
//! them in a `Guard` (src/vk/guard.rs) until they have an owner, so that an error part-way
//! through releases what was made; a failed `new` releases its own partial work.

use super::{Context, VkError};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use std::ops::Range;

pub struct Buffer {
    pub raw: vk::Buffer,
    pub size: u64,
    allocation: Option<Allocation>,
}

impl Buffer {
    pub fn new(
        ctx: &Context,
        name: &str,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
    ) -> Result<Self, VkError> {
        let info = vk::BufferCreateInfo::default().size(size.max(4)).usage(usage);
        // SAFETY: valid device and create info; memory is bound before any use.
        unsafe {
            let raw = ctx.device.create_buffer(&info, None)?;
            let requirements = ctx.device.get_buffer_memory_requirements(raw);
            let allocation = ctx.allocator.lock().unwrap().allocate(&AllocationCreateDesc {
                name,
                requirements,
                location,
                linear: true,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            });
            let allocation = match allocation {
                Ok(a) => a,
                Err(e) => {
                    ctx.device.destroy_buffer(raw, None);
                    return Err(VkError::Memory(format!("{name}: {e}")));
                }
            };
            let (memory, offset) = (allocation.memory(), allocation.offset());
            let buffer = Self { raw, size, allocation: Some(allocation) };
            if let Err(e) = ctx.device.bind_buffer_memory(raw, memory, offset) {
                buffer.destroy(ctx);
                return Err(e.into());
            }
            Ok(buffer)
        }
    }

    /// Host-visible bytes (only for CpuToGpu / GpuToCpu buffers).
    pub fn mapped(&self) -> &[u8] {
        let a = self.allocation.as_ref().unwrap();
        &a.mapped_slice().expect("buffer is not host visible")[..self.size as usize]
    }

    pub fn mapped_mut(&mut self) -> &mut [u8] {
        let size = self.size as usize;
        let a = self.allocation.as_mut().unwrap();
        &mut a.mapped_slice_mut().expect("buffer is not host visible")[..size]
    }

    pub fn write(&mut self, bytes: &[u8]) {
        self.mapped_mut()[..bytes.len()].copy_from_slice(bytes);
    }

    pub fn destroy(mut self, ctx: &Context) {
        if let Some(a) = self.allocation.take() {
            let _ = ctx.allocator.lock().unwrap().free(a);
        }
        // SAFETY: the caller guarantees the GPU no longer uses the buffer.
        unsafe { ctx.device.destroy_buffer(self.raw, None) };
    }
}

/// A 1D, 2D or 3D image with one mip level and one layer, and a view of it.
pub struct Image {
    pub raw: vk::Image,
    pub view: vk::ImageView,
    pub format: vk::Format,
    pub extent: vk::Extent3D,
    pub ty: vk::ImageType,
    pub bytes: u64,
    allocation: Option<Allocation>,
}

/// Bytes per texel of the formats voltex uses.
pub fn texel_size(format: vk::Format) -> u64 {
    match format {
        vk::Format::R8_UNORM => 1,
        vk::Format::R16_UNORM | vk::Format::R16_SFLOAT => 2,
        vk::Format::R32_SFLOAT | vk::Format::R32_UINT | vk::Format::R8G8B8A8_UNORM | vk::Format::D32_SFLOAT => 4,
        vk::Format::R16G16B16A16_UNORM | vk::Format::R16G16B16A16_SFLOAT | vk::Format::R32G32_SFLOAT => 8,
        vk::Format::R32G32B32A32_SFLOAT => 16,
        other => panic!("texel_size: format {other:?} is not used by voltex"),
    }
}

impl Image {
    pub fn new(
        ctx: &Context,
        name: &str,
        ty: vk::ImageType,
        format: vk::Format,
        extent: vk::Extent3D,
        usage: vk::ImageUsageFlags,
    ) -> Result<Self, VkError> {
        let info = vk::ImageCreateInfo::default()
            .image_type(ty)
            .format(format)
            .extent(extent)
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        let view_type = match ty {
            vk::ImageType::TYPE_1D => vk::ImageViewType::TYPE_1D,
            vk::ImageType::TYPE_2D => vk::ImageViewType::TYPE_2D,
            _ => vk::ImageViewType::TYPE_3D,
        };
        // SAFETY: valid device and create infos; memory is bound before the view is made.
        unsafe {
            let raw = ctx
                .device
                .create_image(&info, None)
                .map_err(|e| VkError::Memory(format!("{name}: vkCreateImage {format:?} {extent:?} failed: {e}")))?;
            let requirements = ctx.device.get_image_memory_requirements(raw);
            let allocation = match ctx.allocator.lock().unwrap().allocate(&AllocationCreateDesc {
                name,
                requirements,
                location: MemoryLocation::GpuOnly,
                linear: false,
                allocation_scheme: AllocationScheme::GpuAllocatorManaged,
            }) {
                Ok(a) => a,
                Err(e) => {
                    ctx.device.destroy_image(raw, None);
                    return Err(VkError::Memory(format!("{name}: {e}")));
                }
            };
            let (memory, offset) = (allocation.memory(), allocation.offset());
            let bytes = extent.width as u64 * extent.height as u64 * extent.depth as u64 * texel_size(format);
            // The view stays null until made; destroying a null view is a no-op.
            let mut image =
                Self { raw, view: vk::ImageView::null(), format, extent, ty, bytes, allocation: Some(allocation) };
            if let Err(e) = ctx.device.bind_image_memory(raw, memory, offset) {
                image.destroy(ctx);
                return Err(e.into());
            }
            let range = if format == vk::Format::D32_SFLOAT { depth_range() } else { color_range() };
            let view_info = vk::ImageViewCreateInfo::default()
                .image(raw)
                .view_type(view_type)
                .format(format)
                .subresource_range(range);
            match ctx.device.create_image_view(&view_info, None) {
                Ok(view) => image.view = view,
                Err(e) => {
                    image.destroy(ctx);
                    return Err(e.into());
                }
            }
            Ok(image)
        }
    }

    pub fn destroy(mut self, ctx: &Context) {
        // SAFETY: the caller guarantees the GPU no longer uses the image.
        unsafe {
            ctx.device.destroy_image_view(self.view, None);
            ctx.device.destroy_image(self.raw, None);
        }
        if let Some(a) = self.allocation.take() {
            let _ = ctx.allocator.lock().unwrap().free(a);
        }
    }

    /// Record: discard the image's contents (UNDEFINED -> TRANSFER_DST), copy tightly packed
    /// texels from `src` into it, and leave it in SHADER_READ_ONLY_OPTIMAL for the fragment
    /// and compute shaders' sampled reads.
    pub fn record_copy_from(&self, ctx: &Context, cmd: vk::CommandBuffer, src: vk::Buffer) {
        self.record_copy_slices(ctx, cmd, src, 0..self.extent.depth);
    }

    /// Record the copy of depth slices `slices` (tightly packed in `src` from its start). The
    /// first slab discards the image's contents (UNDEFINED -> TRANSFER_DST); the last leaves
    /// the image in SHADER_READ_ONLY_OPTIMAL for the fragment and compute shaders' sampled
    /// reads. The slabs between stay in TRANSFER_DST, each in a submission waited for before
    /// the next is recorded.
    fn record_copy_slices(&self, ctx: &Context, cmd: vk::CommandBuffer, src: vk::Buffer, slices: Range<u32>) {
        if slices.start == 0 {
            barrier(
                ctx,
                cmd,
                self.raw,
                (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
                (
                    vk::PipelineStageFlags2::COPY,
                    vk::AccessFlags2::TRANSFER_WRITE,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                ),
            );
        }
        let region = vk::BufferImageCopy::default()
            .image_subresource(color_layers())
            .image_offset(vk::Offset3D { x: 0, y: 0, z: slices.start as i32 })
            .image_extent(vk::Extent3D { depth: slices.end - slices.start, ..self.extent });
        // SAFETY: the caller's buffer holds the slices' texels; both are alive while recorded.
        unsafe {
            ctx.device.cmd_copy_buffer_to_image(cmd, src, self.raw, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &[region])
        };
        if slices.end == self.extent.depth {
            barrier(
                ctx,
                cmd,
                self.raw,
                (
                    vk::PipelineStageFlags2::COPY,
                    vk::AccessFlags2::TRANSFER_WRITE,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                ),
                (
                    vk::PipelineStageFlags2::FRAGMENT_SHADER | vk::PipelineStageFlags2::COMPUTE_SHADER,
                    vk::AccessFlags2::SHADER_SAMPLED_READ,
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                ),
            );
        }
    }

    /// Upload tightly packed texels and leave the image in SHADER_READ_ONLY_OPTIMAL.
    pub fn upload(&self, ctx: &Context, texels: &[u8]) -> Result<(), VkError> {
        assert_eq!(texels.len() as u64, self.bytes, "upload size does not match the image");
        let slice = (self.bytes / self.extent.depth as u64) as usize;
        self.upload_slices(ctx, STAGING_BYTES, |z, dst| dst.copy_from_slice(&texels[z.start * slice..z.end * slice]))
    }

    /// Upload texels made slab by slab, and leave the image in SHADER_READ_ONLY_OPTIMAL:
    /// `fill(z0..z1, dst)` writes depth slices z0..z1, tightly packed, into all of `dst`, which
    /// is mapped staging memory. The staging buffer holds at most `slab_bytes` (and at least
    /// one slice) and serves every slab, so that a volume is packed straight into memory the
    /// copy reads, and never held whole on the host besides the image: at 512^3 RGBA16 that
    /// is 64 MiB of staging where a whole-volume upload allocated and first touched 2 GiB more
    /// (the packed copy and its staging; where-the-time-goes.md, section 18).
    pub fn upload_slices(
        &self,
        ctx: &Context,
        slab_bytes: u64,
        mut fill: impl FnMut(Range<usize>, &mut [u8]),
    ) -> Result<(), VkError> {
        let depth = self.extent.depth as u64;
        let slice = self.bytes / depth;
        let staged = staging_bytes(self.bytes, slice, slab_bytes);
        let per = staged / slice;
        // Guarded: released however the loop ends, a panic in `fill` included.
        let mut staging = ctx.guard(Buffer::new(
            ctx,
            "staging upload",
            staged,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?);
        let mut result = Ok(());
        let mut z0 = 0;
        while z0 < depth && result.is_ok() {
            let z1 = (z0 + per).min(depth);
            fill(z0 as usize..z1 as usize, &mut staging.mapped_mut()[..((z1 - z0) * slice) as usize]);
            let slices = z0 as u32..z1 as u32;
            result = ctx.submit_and_wait(|cmd| self.record_copy_slices(ctx, cmd, staging.raw, slices)).map(|_| ());
            z0 = z1;
        }
        result
    }
}

impl Image {
    /// The texels, tightly packed, of a colour image in SHADER_READ_ONLY_OPTIMAL (as an upload
    /// leaves it, and leaves it so again): what a test reads back to check an upload. The
    /// image must have been made with TRANSFER_SRC usage, which the renderers' textures are
    /// not.
    pub fn download(&self, ctx: &Context) -> Result<Vec<u8>, VkError> {
        let readback = Buffer::new(
            ctx,
            "image download",
            self.bytes,
            vk::BufferUsageFlags::TRANSFER_DST,
            MemoryLocation::GpuToCpu,
        )?;
        let read = (
            vk::PipelineStageFlags2::FRAGMENT_SHADER | vk::PipelineStageFlags2::COMPUTE_SHADER,
            vk::AccessFlags2::SHADER_SAMPLED_READ,
            vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        );
        let src =
            (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_READ, vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
        let result = ctx.submit_and_wait(|cmd| {
            barrier(ctx, cmd, self.raw, read, src);
            let region = vk::BufferImageCopy::default().image_subresource(color_layers()).image_extent(self.extent);
            // SAFETY: the buffer holds the whole image; both are alive while recorded.
            unsafe {
                ctx.device.cmd_copy_image_to_buffer(
                    cmd,
                    self.raw,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    readback.raw,
                    &[region],
                )
            };
            barrier(ctx, cmd, self.raw, src, read);
            record_host_read(ctx, cmd, &readback);
        });
        let bytes = result.map(|_| readback.mapped().to_vec());
        readback.destroy(ctx);
        bytes
    }
}

/// The most staging memory an image upload holds at once (`Image::upload_slices`).
pub const STAGING_BYTES: u64 = 64 << 20;

/// The staging buffer `Image::upload_slices` makes for an image of `total` bytes in slices of
/// `slice` bytes, slabs of at most `slab` bytes: whole slices, at least one, at most all.
/// The memory budget (src/scene/budget.rs) counts the same.
pub fn staging_bytes(total: u64, slice: u64, slab: u64) -> u64 {
    (slab / slice).clamp(1, total / slice) * slice
}

pub fn color_range() -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default().aspect_mask(vk::ImageAspectFlags::COLOR).level_count(1).layer_count(1)
}

pub fn depth_range() -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default().aspect_mask(vk::ImageAspectFlags::DEPTH).level_count(1).layer_count(1)
}

pub fn color_layers() -> vk::ImageSubresourceLayers {
    vk::ImageSubresourceLayers::default().aspect_mask(vk::ImageAspectFlags::COLOR).layer_count(1)
}

/// One synchronization2 image barrier: (stage, access, layout) before and after.
pub fn barrier(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    src: (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
) {
    barrier_range(ctx, cmd, image, color_range(), src, dst)
}

/// `barrier` for a given subresource range (the depth aspect, say).
pub fn barrier_range(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    range: vk::ImageSubresourceRange,
    src: (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout),
) {
    let b = [vk::ImageMemoryBarrier2::default()
        .src_stage_mask(src.0)
        .src_access_mask(src.1)
        .old_layout(src.2)
        .dst_stage_mask(dst.0)
        .dst_access_mask(dst.1)
        .new_layout(dst.2)
        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
        .image(image)
        .subresource_range(range)];
    let dep = vk::DependencyInfo::default().image_memory_barriers(&b);
    // SAFETY: recording into a command buffer in the recording state.
    unsafe { ctx.device.cmd_pipeline_barrier2(cmd, &dep) };
}

/// Copy a 2D image (in TRANSFER_SRC_OPTIMAL) into a host-visible buffer, recorded into `cmd`.
pub fn record_readback(ctx: &Context, cmd: vk::CommandBuffer, image: &Image, dst: &Buffer) {
    let region = vk::BufferImageCopy::default().image_subresource(color_layers()).image_extent(image.extent);
    // SAFETY: the buffer was sized for the image by the caller.
    unsafe {
        ctx.device.cmd_copy_image_to_buffer(cmd, image.raw, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, dst.raw, &[region])
    };
}

/// Record a host-visibility barrier for a readback buffer written by a copy.
pub fn record_host_read(ctx: &Context, cmd: vk::CommandBuffer, readback: &Buffer) {
    buffer_barrier(
        ctx,
        cmd,
        readback,
        (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_WRITE),
        (vk::PipelineStageFlags2::HOST, vk::AccessFlags2::HOST_READ),
    );
}

/// Record a whole-buffer memory barrier from `src` (stage, access) to `dst`.
pub fn buffer_barrier(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    buffer: &Buffer,
    src: (vk::PipelineStageFlags2, vk::AccessFlags2),
    dst: (vk::PipelineStageFlags2, vk::AccessFlags2),
) {
    let b = [vk::BufferMemoryBarrier2::default()
        .src_stage_mask(src.0)
        .src_access_mask(src.1)
        .dst_stage_mask(dst.0)
        .dst_access_mask(dst.1)
        .buffer(buffer.raw)
        .size(vk::WHOLE_SIZE)];
    // SAFETY: recording; the buffer is alive.
    unsafe { ctx.device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().buffer_memory_barriers(&b)) };
}
