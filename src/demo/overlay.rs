//! The demo's Vulkan glue for its panel, in this one file: egui's meshes drawn by
//! egui-ash-renderer into the swapchain image after the blit (dynamic rendering, no render
//! pass; `Presenter::present` begins and ends it). The only file of `demo/` that names ash.
//!
//! egui-ash-renderer allocates through its own small gpu-allocator (blocks of 4 MiB: a font
//! atlas and a few vertex buffers), so the renderer's allocator stays as it is. The egui
//! renderer frees its Vulkan objects when dropped; `Overlay::destroy` drops it, then the
//! allocator, while the device lives (the caller has waited for the device).

use crate::vk::{raw as vk, Context, VkError};
use egui_ash_renderer::{DynamicRendering, Options, RenderMode, Renderer};
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use gpu_allocator::AllocationSizes;
use std::sync::{Arc, Mutex};

/// What the panel's Vulkan side can fail with.
#[derive(Debug, thiserror::Error)]
pub enum OverlayError {
    #[error("the panel's GPU memory allocator")]
    Allocator(#[source] gpu_allocator::AllocationError),
    #[error("the panel's renderer (egui-ash-renderer)")]
    Renderer(#[source] egui_ash_renderer::RendererError),
    #[error("this window's swapchain images cannot be drawn into (no COLOR_ATTACHMENT usage): no panel")]
    NotDrawable,
}

pub struct Overlay {
    renderer: Option<Renderer<egui_ash_renderer::allocator::GpuAllocator>>,
    allocator: Option<Arc<Mutex<Allocator>>>,
    /// Textures egui freed in the last frame, released after the next wait for the device.
    to_free: Vec<egui::TextureId>,
}

impl Overlay {
    pub fn new(ctx: &Context, format: vk::Format) -> Result<Self, OverlayError> {
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: ctx.instance.clone(),
            device: ctx.device.clone(),
            physical_device: ctx.physical,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: AllocationSizes::new(4 << 20, 4 << 20),
        })
        .map_err(OverlayError::Allocator)?;
        let allocator = Arc::new(Mutex::new(allocator));
        let mode = RenderMode::DynamicRendering(DynamicRendering {
            color_attachment_format: format,
            depth_attachment_format: None,
            stencil_attachment_format: None,
        });
        // One frame in flight, as the presenter; a UNORM swapchain, so egui's shader writes
        // sRGB-encoded colours itself.
        let options = Options { in_flight_frames: 1, srgb_framebuffer: false, ..Default::default() };
        let renderer = Renderer::with_gpu_allocator(allocator.clone(), ctx.device.clone(), mode, options)
            .map_err(OverlayError::Renderer)?;
        Ok(Self { renderer: Some(renderer), allocator: Some(allocator), to_free: Vec::new() })
    }

    /// Upload egui's texture changes (the font atlas, mostly) before the frame is recorded,
    /// taking them out of `delta` (egui asserts that none is left unapplied); frees what the
    /// previous frame released (the presenter's fence was waited for).
    pub fn upload(&mut self, ctx: &Context, delta: &mut egui::TexturesDelta) -> Result<(), OverlayError> {
        let result = self.apply(ctx, delta);
        delta.clear();
        result
    }

    fn apply(&mut self, ctx: &Context, delta: &mut egui::TexturesDelta) -> Result<(), OverlayError> {
        let Some(r) = self.renderer.as_mut() else { return Ok(()) };
        for id in std::mem::take(&mut self.to_free) {
            r.free_texture(id).map_err(OverlayError::Renderer)?;
        }
        for (id, deltas) in delta.set.drain() {
            for d in deltas {
                r.set_texture(ctx.queue, ctx.command_pool, id, &d).map_err(OverlayError::Renderer)?;
            }
        }
        self.to_free.extend(delta.free.drain());
        Ok(())
    }

    /// Record the panel's draw into `cmd` (inside the presenter's dynamic rendering).
    pub fn record(
        &mut self,
        cmd: vk::CommandBuffer,
        extent: vk::Extent2D,
        pixels_per_point: f32,
        primitives: &[egui::ClippedPrimitive],
    ) -> Result<(), VkError> {
        let Some(r) = self.renderer.as_mut() else { return Ok(()) };
        r.cmd_draw(cmd, extent, pixels_per_point, primitives).map_err(|e| match e {
            egui_ash_renderer::RendererError::Vulkan(v) => VkError::Api(v),
            other => VkError::Memory(format!("the panel's draw: {other}")),
        })
    }

    /// Release everything; the caller has waited for the device.
    pub fn destroy(mut self) {
        drop(self.renderer.take());
        drop(self.allocator.take());
    }
}

impl Drop for Overlay {
    fn drop(&mut self) {
        // The renderer before the allocator it allocated from.
        drop(self.renderer.take());
        drop(self.allocator.take());
    }
}
