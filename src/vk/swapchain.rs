//! A window surface and its swapchain, for the demo: the techniques render into their own
//! offscreen target (the same path as `voltex render`), and presenting is one blit of that
//! target into the acquired swapchain image, letterboxed to keep the aspect ratio.
//!
//! An overlay (the demo's panel) can be drawn over the blitted image before it is presented:
//! `present` then begins dynamic rendering on the swapchain image (load, store; no render
//! pass) and hands the command buffer to the caller's recorder.
//!
//! Recreated on resize (the caller says so) and whenever acquire or present reports it
//! out of date; a minimised window (zero extent) presents nothing until it is restored.

use super::memory::{barrier, color_layers, color_range, record_host_read};
use super::{Buffer, Context, Image, VkError};
use ash::vk;
use gpu_allocator::MemoryLocation;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};

/// What one `present` did.
pub enum Presented {
    /// Shown; with the presented pixels as RGBA8 rows when a capture was asked for.
    Shown { capture: Option<(u32, u32, Vec<u8>)> },
    /// Nothing shown: minimised, or the swapchain was out of date and has been recreated.
    Skipped,
}

pub struct Presenter {
    surface_fn: ash::khr::surface::Instance,
    swapchain_fn: ash::khr::swapchain::Device,
    surface: vk::SurfaceKHR,
    swapchain: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    /// One colour view per swapchain image, for the overlay (empty when the surface's
    /// images cannot be colour attachments).
    views: Vec<vk::ImageView>,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    can_capture: bool,
    /// Signalled by acquire, waited by the blit submission. One frame is in flight at a
    /// time (the fence below), so one semaphore suffices.
    acquired: vk::Semaphore,
    /// One per swapchain image: signalled by the blit, waited by the present of that image.
    blitted: Vec<vk::Semaphore>,
    fence: vk::Fence,
    cmd: vk::CommandBuffer,
    /// The window size the caller last reported.
    wanted: vk::Extent2D,
    stale: bool,
}

type State = (vk::PipelineStageFlags2, vk::AccessFlags2, vk::ImageLayout);
const CLEARED: State =
    (vk::PipelineStageFlags2::CLEAR, vk::AccessFlags2::TRANSFER_WRITE, vk::ImageLayout::TRANSFER_DST_OPTIMAL);
const BLITTED: State =
    (vk::PipelineStageFlags2::BLIT, vk::AccessFlags2::TRANSFER_WRITE, vk::ImageLayout::TRANSFER_DST_OPTIMAL);
const COPY_SOURCE: State =
    (vk::PipelineStageFlags2::COPY, vk::AccessFlags2::TRANSFER_READ, vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
const DRAWN: State = (
    vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
    vk::AccessFlags2::from_raw(
        vk::AccessFlags2::COLOR_ATTACHMENT_WRITE.as_raw() | vk::AccessFlags2::COLOR_ATTACHMENT_READ.as_raw(),
    ),
    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
);
const PRESENTABLE: State = (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE, vk::ImageLayout::PRESENT_SRC_KHR);

/// Swapchain formats the blit can write without an sRGB re-encoding, so the window shows
/// the same 8-bit values as the PNG `voltex render` writes.
const FORMATS: [vk::Format; 2] = [vk::Format::B8G8R8A8_UNORM, vk::Format::R8G8B8A8_UNORM];

impl Presenter {
    pub fn new(
        ctx: &Context,
        display: RawDisplayHandle,
        window: RawWindowHandle,
        size: [u32; 2],
    ) -> Result<Self, VkError> {
        let surface_fn = ash::khr::surface::Instance::new(&ctx.entry, &ctx.instance);
        let swapchain_fn = ash::khr::swapchain::Device::new(&ctx.instance, &ctx.device);
        // SAFETY: the handles come from a live winit window that outlives the presenter
        // (the demo destroys the presenter before the window).
        let surface = unsafe { ash_window::create_surface(&ctx.entry, &ctx.instance, display, window, None) }
            .map_err(|e| VkError::Setup(format!("vkCreate*SurfaceKHR failed: {e}")))?;
        // SAFETY: valid physical device, family and surface.
        let supported = unsafe {
            surface_fn.get_physical_device_surface_support(ctx.physical, ctx.queue_family, surface).unwrap_or(false)
        };
        // SAFETY: valid device; these are destroyed in `destroy` (or just below on failure).
        let made = unsafe {
            (|| -> Result<_, vk::Result> {
                // Guarded, so that a failure part-way releases what was made.
                let acquired = ctx.guard(ctx.device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None)?);
                let fence = ctx.guard(
                    ctx.device
                        .create_fence(&vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED), None)?,
                );
                let alloc = vk::CommandBufferAllocateInfo::default()
                    .command_pool(ctx.command_pool)
                    .level(vk::CommandBufferLevel::PRIMARY)
                    .command_buffer_count(1);
                let cmd = ctx.device.allocate_command_buffers(&alloc)?[0];
                Ok((acquired.into_inner(), fence.into_inner(), cmd))
            })()
        };
        let (acquired, fence, cmd) = match (supported, made) {
            (true, Ok(m)) => m,
            (s, m) => {
                // SAFETY: nothing uses the surface yet.
                unsafe { surface_fn.destroy_surface(surface, None) };
                return Err(match m {
                    Err(e) => VkError::Api(e),
                    Ok(_) => VkError::Setup(format!(
                        "{} cannot present to this window from queue family {} (supported: {s})",
                        ctx.info.name, ctx.queue_family
                    )),
                });
            }
        };
        let wanted = vk::Extent2D { width: size[0], height: size[1] };
        let mut p = Self {
            surface_fn,
            swapchain_fn,
            surface,
            swapchain: vk::SwapchainKHR::null(),
            images: Vec::new(),
            views: Vec::new(),
            format: vk::Format::UNDEFINED,
            extent: vk::Extent2D::default(),
            can_capture: false,
            acquired,
            blitted: Vec::new(),
            fence,
            cmd,
            wanted,
            stale: true,
        };
        p.recreate(ctx)?;
        Ok(p)
    }

    /// Wait until the last blit has finished reading its source (before a renderer writes
    /// that target again).
    pub fn wait(&self, ctx: &Context) -> Result<(), VkError> {
        // SAFETY: the fence is live.
        unsafe { ctx.device.wait_for_fences(&[self.fence], true, u64::MAX)? };
        Ok(())
    }

    /// The window's new inner size: the swapchain is recreated before the next present.
    pub fn resize(&mut self, size: [u32; 2]) {
        self.wanted = vk::Extent2D { width: size[0], height: size[1] };
        self.stale = true;
    }

    fn recreate(&mut self, ctx: &Context) -> Result<(), VkError> {
        // SAFETY: valid handles; the device is idle before the old swapchain is retired.
        unsafe {
            ctx.device.device_wait_idle()?;
            let caps = self.surface_fn.get_physical_device_surface_capabilities(ctx.physical, self.surface)?;
            let extent = if caps.current_extent.width != u32::MAX {
                caps.current_extent
            } else {
                vk::Extent2D {
                    width: self.wanted.width.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                    height: self.wanted.height.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
                }
            };
            if extent.width == 0 || extent.height == 0 {
                // Minimised: keep the old swapchain (if any) and present nothing.
                self.extent = extent;
                return Ok(());
            }
            let formats = self.surface_fn.get_physical_device_surface_formats(ctx.physical, self.surface)?;
            let chosen = FORMATS
                .iter()
                .find_map(|f| formats.iter().find(|s| s.format == *f))
                .or(formats.first())
                .copied()
                .ok_or_else(|| VkError::Setup("the surface offers no formats".into()))?;
            let needed = vk::ImageUsageFlags::TRANSFER_DST;
            if !caps.supported_usage_flags.contains(needed) {
                return Err(VkError::Setup("the surface's images cannot be blitted to (no TRANSFER_DST)".into()));
            }
            self.can_capture = caps.supported_usage_flags.contains(vk::ImageUsageFlags::TRANSFER_SRC);
            let mut usage = if self.can_capture { needed | vk::ImageUsageFlags::TRANSFER_SRC } else { needed };
            let can_draw = caps.supported_usage_flags.contains(vk::ImageUsageFlags::COLOR_ATTACHMENT);
            if can_draw {
                usage |= vk::ImageUsageFlags::COLOR_ATTACHMENT;
            }
            let mut count = caps.min_image_count + 1;
            if caps.max_image_count > 0 {
                count = count.min(caps.max_image_count);
            }
            let old = self.swapchain;
            let info = vk::SwapchainCreateInfoKHR::default()
                .surface(self.surface)
                .min_image_count(count)
                .image_format(chosen.format)
                .image_color_space(chosen.color_space)
                .image_extent(extent)
                .image_array_layers(1)
                .image_usage(usage)
                .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
                .pre_transform(caps.current_transform)
                .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
                // FIFO is the one mode every implementation has.
                .present_mode(vk::PresentModeKHR::FIFO)
                .clipped(true)
                .old_swapchain(old);
            self.swapchain = self.swapchain_fn.create_swapchain(&info, None)?;
            if old != vk::SwapchainKHR::null() {
                self.swapchain_fn.destroy_swapchain(old, None);
            }
            self.images = self.swapchain_fn.get_swapchain_images(self.swapchain)?;
            for v in self.views.drain(..) {
                ctx.device.destroy_image_view(v, None);
            }
            if can_draw {
                for &image in &self.images {
                    let info = vk::ImageViewCreateInfo::default()
                        .image(image)
                        .view_type(vk::ImageViewType::TYPE_2D)
                        .format(chosen.format)
                        .subresource_range(color_range());
                    self.views.push(ctx.device.create_image_view(&info, None)?);
                }
            }
            for s in self.blitted.drain(..) {
                ctx.device.destroy_semaphore(s, None);
            }
            for _ in &self.images {
                self.blitted.push(ctx.device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None)?);
            }
            self.format = chosen.format;
            self.extent = extent;
            self.stale = false;
        }
        Ok(())
    }

    /// Whether `present` can draw an overlay (the swapchain images are colour attachments).
    pub fn can_overlay(&self) -> bool {
        !self.views.is_empty()
    }

    /// Blit `source` (in `layout`, left there afterwards) into the next swapchain image,
    /// letterboxed over `background`, draw `overlay` over it (if any, inside dynamic
    /// rendering on the swapchain image, given the command buffer and the image's extent),
    /// and present it. With `capture`, the presented image (overlay included) is copied back
    /// and returned as RGBA8 (waits for the blit).
    pub fn present(
        &mut self,
        ctx: &Context,
        source: &Image,
        layout: vk::ImageLayout,
        background: [f32; 3],
        capture: bool,
        overlay: Option<&mut dyn FnMut(vk::CommandBuffer, vk::Extent2D) -> Result<(), VkError>>,
    ) -> Result<Presented, VkError> {
        if self.stale {
            self.recreate(ctx)?;
        }
        if self.extent.width == 0 || self.extent.height == 0 || self.swapchain == vk::SwapchainKHR::null() {
            return Ok(Presented::Skipped);
        }
        // SAFETY: the fence guards the one command buffer and the acquire semaphore; all
        // handles are live; the image index comes from acquire.
        unsafe {
            ctx.device.wait_for_fences(&[self.fence], true, u64::MAX)?;
            let index = match self.swapchain_fn.acquire_next_image(
                self.swapchain,
                u64::MAX,
                self.acquired,
                vk::Fence::null(),
            ) {
                Ok((i, suboptimal)) => {
                    self.stale |= suboptimal;
                    i
                }
                Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                    self.recreate(ctx)?;
                    return Ok(Presented::Skipped);
                }
                Err(e) => return Err(e.into()),
            };
            ctx.device.reset_fences(&[self.fence])?;
            let image = self.images[index as usize];
            let cmd = self.cmd;
            ctx.device.reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())?;
            ctx.device.begin_command_buffer(
                cmd,
                &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )?;
            let dst = (vk::PipelineStageFlags2::ALL_TRANSFER, vk::AccessFlags2::TRANSFER_WRITE);
            barrier(
                ctx,
                cmd,
                image,
                (vk::PipelineStageFlags2::ALL_TRANSFER, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
                (dst.0, dst.1, vk::ImageLayout::TRANSFER_DST_OPTIMAL),
            );
            // The renderer's own submission wrote the source and was waited for; this orders
            // the blit's reads after it.
            barrier(
                ctx,
                cmd,
                source.raw,
                (vk::PipelineStageFlags2::ALL_COMMANDS, vk::AccessFlags2::MEMORY_WRITE, layout),
                (vk::PipelineStageFlags2::BLIT, vk::AccessFlags2::TRANSFER_READ, vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
            );
            let bg = vk::ClearColorValue { float32: [background[0], background[1], background[2], 1.0] };
            ctx.device.cmd_clear_color_image(cmd, image, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &bg, &[color_range()]);
            barrier(ctx, cmd, image, CLEARED, BLITTED);
            let (sw, sh) = (source.extent.width, source.extent.height);
            let [x0, y0, x1, y1] = letterbox([sw, sh], [self.extent.width, self.extent.height]);
            let layers = color_layers();
            let blit = vk::ImageBlit {
                src_subresource: layers,
                src_offsets: [vk::Offset3D::default(), vk::Offset3D { x: sw as i32, y: sh as i32, z: 1 }],
                dst_subresource: layers,
                dst_offsets: [vk::Offset3D { x: x0, y: y0, z: 0 }, vk::Offset3D { x: x1, y: y1, z: 1 }],
            };
            let same_size = (x1 - x0) as u32 == sw && (y1 - y0) as u32 == sh;
            let linear =
                ctx.format_features(source.format).contains(vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR);
            let filter = if linear && !same_size { vk::Filter::LINEAR } else { vk::Filter::NEAREST };
            ctx.device.cmd_blit_image(
                cmd,
                source.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                image,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                &[blit],
                filter,
            );
            barrier(
                ctx,
                cmd,
                source.raw,
                (vk::PipelineStageFlags2::BLIT, vk::AccessFlags2::NONE, vk::ImageLayout::TRANSFER_SRC_OPTIMAL),
                (vk::PipelineStageFlags2::ALL_COMMANDS, vk::AccessFlags2::NONE, layout),
            );
            let (w, h) = (self.extent.width, self.extent.height);
            let mut drawn = BLITTED;
            if let (Some(record), Some(&view)) = (overlay, self.views.get(index as usize)) {
                barrier(ctx, cmd, image, BLITTED, DRAWN);
                let attachments = [vk::RenderingAttachmentInfo::default()
                    .image_view(view)
                    .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                    .load_op(vk::AttachmentLoadOp::LOAD)
                    .store_op(vk::AttachmentStoreOp::STORE)];
                let info = vk::RenderingInfo::default()
                    .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent: self.extent })
                    .layer_count(1)
                    .color_attachments(&attachments);
                ctx.device.cmd_begin_rendering(cmd, &info);
                let recorded = record(cmd, self.extent);
                ctx.device.cmd_end_rendering(cmd);
                if let Err(e) = recorded {
                    // Nothing was submitted: the command buffer is re-begun at the next present.
                    let _ = ctx.device.end_command_buffer(cmd);
                    return Err(e);
                }
                drawn = DRAWN;
            }
            let mut readback = None;
            if capture && self.can_capture {
                barrier(ctx, cmd, image, drawn, COPY_SOURCE);
                // Guarded: an error before the submission completes releases it.
                let buf = ctx.guard(Buffer::new(
                    ctx,
                    "screenshot",
                    w as u64 * h as u64 * 4,
                    vk::BufferUsageFlags::TRANSFER_DST,
                    MemoryLocation::GpuToCpu,
                )?);
                let region = vk::BufferImageCopy {
                    image_subresource: layers,
                    image_extent: vk::Extent3D { width: w, height: h, depth: 1 },
                    ..Default::default()
                };
                ctx.device.cmd_copy_image_to_buffer(
                    cmd,
                    image,
                    vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                    buf.raw,
                    &[region],
                );
                record_host_read(ctx, cmd, &buf);
                barrier(ctx, cmd, image, (COPY_SOURCE.0, vk::AccessFlags2::NONE, COPY_SOURCE.2), PRESENTABLE);
                readback = Some(buf);
            } else {
                barrier(ctx, cmd, image, drawn, PRESENTABLE);
            }
            ctx.device.end_command_buffer(cmd)?;
            let waits = [vk::SemaphoreSubmitInfo::default()
                .semaphore(self.acquired)
                .stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)];
            let signals = [vk::SemaphoreSubmitInfo::default()
                .semaphore(self.blitted[index as usize])
                .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
            let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
            let submit = [vk::SubmitInfo2::default()
                .wait_semaphore_infos(&waits)
                .command_buffer_infos(&cmds)
                .signal_semaphore_infos(&signals)];
            ctx.device.queue_submit2(ctx.queue, &submit, self.fence)?;
            let wait = [self.blitted[index as usize]];
            let swapchains = [self.swapchain];
            let indices = [index];
            let info =
                vk::PresentInfoKHR::default().wait_semaphores(&wait).swapchains(&swapchains).image_indices(&indices);
            match self.swapchain_fn.queue_present(ctx.queue, &info) {
                Ok(suboptimal) => self.stale |= suboptimal,
                Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.stale = true,
                Err(e) => {
                    if readback.is_some() {
                        // The blit may still write it: wait before its guard destroys it.
                        let _ = ctx.device.device_wait_idle();
                    }
                    return Err(e.into());
                }
            }
            let capture = match readback {
                Some(buf) => {
                    let waited = ctx.device.wait_for_fences(&[self.fence], true, u64::MAX);
                    if waited.is_err() {
                        // Device loss: make sure the GPU is done before the guard frees it.
                        let _ = ctx.device.device_wait_idle();
                    }
                    waited?;
                    Some((w, h, to_rgba8(self.format, buf.mapped())))
                }
                None => None,
            };
            Ok(Presented::Shown { capture })
        }
    }

    pub fn destroy(self, ctx: &Context) {
        // SAFETY: the device is idle; every handle belongs to this presenter.
        unsafe {
            let _ = ctx.device.device_wait_idle();
            for v in self.views {
                ctx.device.destroy_image_view(v, None);
            }
            for s in self.blitted {
                ctx.device.destroy_semaphore(s, None);
            }
            ctx.device.destroy_semaphore(self.acquired, None);
            ctx.device.destroy_fence(self.fence, None);
            ctx.device.free_command_buffers(ctx.command_pool, &[self.cmd]);
            if self.swapchain != vk::SwapchainKHR::null() {
                self.swapchain_fn.destroy_swapchain(self.swapchain, None);
            }
            self.surface_fn.destroy_surface(self.surface, None);
        }
    }
}

/// The largest rectangle of the source's aspect ratio centred in the destination:
/// [x0, y0, x1, y1].
pub fn letterbox(src: [u32; 2], dst: [u32; 2]) -> [i32; 4] {
    let scale = (dst[0] as f64 / src[0] as f64).min(dst[1] as f64 / src[1] as f64);
    let w = ((src[0] as f64 * scale).round() as u32).clamp(1, dst[0]);
    let h = ((src[1] as f64 * scale).round() as u32).clamp(1, dst[1]);
    let x0 = (dst[0] - w) / 2;
    let y0 = (dst[1] - h) / 2;
    [x0 as i32, y0 as i32, (x0 + w) as i32, (y0 + h) as i32]
}

/// Swapchain texels to RGBA8.
fn to_rgba8(format: vk::Format, bytes: &[u8]) -> Vec<u8> {
    let bgra = matches!(format, vk::Format::B8G8R8A8_UNORM | vk::Format::B8G8R8A8_SRGB);
    bytes.chunks_exact(4).flat_map(|c| if bgra { [c[2], c[1], c[0], c[3]] } else { [c[0], c[1], c[2], c[3]] }).collect()
}

#[cfg(test)]
mod tests {
    use super::letterbox;

    #[test]
    fn letterbox_keeps_aspect_and_centres() {
        assert_eq!(letterbox([512, 512], [512, 512]), [0, 0, 512, 512]);
        assert_eq!(letterbox([512, 512], [1024, 512]), [256, 0, 768, 512]);
        assert_eq!(letterbox([200, 100], [100, 100]), [0, 25, 100, 75]);
        assert_eq!(letterbox([64, 64], [1, 1]), [0, 0, 1, 1]);
    }
}
