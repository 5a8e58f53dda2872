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
        barrier(
            ctx,
            cmd,
            self.raw,
            (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
            (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_WRITE, vk::ImageLayout::TRANSFER_DST_OPTIMAL),
        );
        let region = vk::BufferImageCopy::default().image_subresource(color_layers()).image_extent(self.extent);
        // SAFETY: the caller's buffer holds the image's texels; both are alive while recorded.
        unsafe {
            ctx.device.cmd_copy_buffer_to_image(cmd, src, self.raw, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &[region])
        };
        barrier(
            ctx,
            cmd,
            self.raw,
            (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_WRITE, vk::ImageLayout::TRANSFER_DST_OPTIMAL),
            (
                vk::PipelineStageFlags2::FRAGMENT_SHADER | vk::PipelineStageFlags2::COMPUTE_SHADER,
                vk::AccessFlags2::SHADER_SAMPLED_READ,
                vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            ),
        );
    }

    /// Upload tightly packed texels and leave the image in SHADER_READ_ONLY_OPTIMAL.
    pub fn upload(&self, ctx: &Context, texels: &[u8]) -> Result<(), VkError> {
        assert_eq!(texels.len() as u64, self.bytes, "upload size does not match the image");
        let mut staging = Buffer::new(
            ctx,
            "staging upload",
            self.bytes,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
        )?;
        staging.write(texels);
        let result = ctx.submit_and_wait(|cmd| self.record_copy_from(ctx, cmd, staging.raw));
        staging.destroy(ctx);
        result.map(|_| ())
    }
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
