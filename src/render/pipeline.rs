//! Graphics pipelines over the shared set (`PipelineDesc`, `pipeline_for`, `pipeline_with`)
//! and the start of dynamic rendering into a builder's targets.

use crate::vk::{Context, Image, VkError};
use ash::vk;

/// How a builder's graphics pipeline differs from the others.
pub struct PipelineDesc {
    pub cull: vk::CullModeFlags,
    /// Hardware blending: Some((src, dst)) factors for colour and alpha alike.
    pub blend: Option<(vk::BlendFactor, vk::BlendFactor)>,
    /// The blend equations for colour and alpha (ADD when None); MAX and MIN ignore the
    /// factors (OOP's MIP / MinIP, src/render/mip.rs).
    pub blend_ops: Option<(vk::BlendOp, vk::BlendOp)>,
    /// A vertex buffer of `vec3` positions with this stride, or none (gl_VertexIndex).
    pub vertex_stride: Option<u32>,
    /// The colour attachment's format; UNDEFINED for a pipeline with no colour attachment
    /// (a depth-tested count draw, IOM's live-ray count).
    pub format: vk::Format,
    /// A D32_SFLOAT depth attachment: (compare op, depth writes).
    pub depth: Option<(vk::CompareOp, bool)>,
    /// Fragment specialisation constant 0 (glsl/lib/opacity.glsl): the step equals the
    /// reference step, so opacity correction (Eq 2.20) is the identity and is compiled out.
    pub opacity_identity: bool,
    /// Fragment specialisation constant 1 (glsl/lib/lighting.glsl): the specular exponent
    /// where it is compiled in (`Shared::shininess_whole`), 0 where it stays a uniform.
    pub shininess_whole: u32,
}

/// A graphics pipeline for dynamic rendering into one colour attachment, viewport and
/// scissor dynamic. Triangles are counter-clockwise when front-facing.
///
/// # Safety
/// `layout`, `vs` and `fs` must be valid handles of `ctx.device`.
pub unsafe fn build_pipeline(
    ctx: &Context,
    layout: vk::PipelineLayout,
    vs: vk::ShaderModule,
    fs: vk::ShaderModule,
    desc: &PipelineDesc,
) -> Result<vk::Pipeline, VkError> {
    let constants = [desc.opacity_identity as u32, desc.shininess_whole];
    let entries = [
        vk::SpecializationMapEntry { constant_id: 0, offset: 0, size: 4 },
        vk::SpecializationMapEntry { constant_id: 1, offset: 4, size: 4 },
    ];
    let spec = vk::SpecializationInfo::default().map_entries(&entries).data(bytes_of_u32(&constants));
    let stages = [
        vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::VERTEX).module(vs).name(c"main"),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(fs)
            .name(c"main")
            .specialization_info(&spec),
    ];
    let bindings: Vec<vk::VertexInputBindingDescription> = desc
        .vertex_stride
        .map(|stride| vk::VertexInputBindingDescription { binding: 0, stride, input_rate: vk::VertexInputRate::VERTEX })
        .into_iter()
        .collect();
    let attributes: Vec<vk::VertexInputAttributeDescription> = desc
        .vertex_stride
        .map(|_| vk::VertexInputAttributeDescription {
            location: 0,
            binding: 0,
            format: vk::Format::R32G32B32_SFLOAT,
            offset: 0,
        })
        .into_iter()
        .collect();
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
        .vertex_binding_descriptions(&bindings)
        .vertex_attribute_descriptions(&attributes);
    let input_assembly =
        vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(desc.cull)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    let multisample =
        vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let mut attachment =
        vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA);
    if let Some((src, dst)) = desc.blend {
        let (color_op, alpha_op) = desc.blend_ops.unwrap_or((vk::BlendOp::ADD, vk::BlendOp::ADD));
        attachment = attachment
            .blend_enable(true)
            .src_color_blend_factor(src)
            .dst_color_blend_factor(dst)
            .color_blend_op(color_op)
            .src_alpha_blend_factor(src)
            .dst_alpha_blend_factor(dst)
            .alpha_blend_op(alpha_op);
    }
    let colorless = desc.format == vk::Format::UNDEFINED;
    let attachments: &[vk::PipelineColorBlendAttachmentState] = if colorless { &[] } else { &[attachment] };
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(attachments);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let formats: &[vk::Format] = if colorless { &[] } else { &[desc.format] };
    let mut rendering = vk::PipelineRenderingCreateInfo::default().color_attachment_formats(formats);
    let depth_state = match desc.depth {
        Some((op, write)) => {
            rendering = rendering.depth_attachment_format(vk::Format::D32_SFLOAT);
            vk::PipelineDepthStencilStateCreateInfo::default()
                .depth_test_enable(true)
                .depth_write_enable(write)
                .depth_compare_op(op)
        }
        None => vk::PipelineDepthStencilStateCreateInfo::default(),
    };
    let info = vk::GraphicsPipelineCreateInfo::default()
        .depth_stencil_state(&depth_state)
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&input_assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout)
        .push_next(&mut rendering);
    ctx.device
        .create_graphics_pipelines(vk::PipelineCache::null(), &[info], None)
        .map(|p| p[0])
        .map_err(|(_, e)| VkError::Api(e))
}

fn bytes_of_u32(v: &[u32]) -> &[u8] {
    // SAFETY: u32 has no padding; the slice covers exactly the values' bytes.
    unsafe { std::slice::from_raw_parts(v.as_ptr() as *const u8, std::mem::size_of_val(v)) }
}

/// Compile the two stages and build the pipeline and its layout over the shared set.
pub fn pipeline_for(
    ctx: &Context,
    shaders: &crate::vk::ShaderCompiler,
    variants: &(crate::vk::Variant, crate::vk::Variant),
    set_layout: vk::DescriptorSetLayout,
    desc: &PipelineDesc,
) -> Result<(vk::PipelineLayout, vk::Pipeline), VkError> {
    pipeline_with(ctx, shaders, variants, &[set_layout], 0, desc)
}

/// `pipeline_for` with several descriptor set layouts and `push_bytes` of fragment push
/// constants.
pub fn pipeline_with(
    ctx: &Context,
    shaders: &crate::vk::ShaderCompiler,
    variants: &(crate::vk::Variant, crate::vk::Variant),
    set_layouts: &[vk::DescriptorSetLayout],
    push_bytes: u32,
    desc: &PipelineDesc,
) -> Result<(vk::PipelineLayout, vk::Pipeline), VkError> {
    // The modules are guarded and destroyed on return, once the pipeline holds them.
    let vs = ctx.guard(shaders.module(&ctx.device, &variants.0)?);
    let fs = ctx.guard(shaders.module(&ctx.device, &variants.1)?);
    // SAFETY: valid handles; the layout is guarded until the pipeline is made.
    unsafe {
        let ranges =
            [vk::PushConstantRange { stage_flags: vk::ShaderStageFlags::FRAGMENT, offset: 0, size: push_bytes }];
        let mut info = vk::PipelineLayoutCreateInfo::default().set_layouts(set_layouts);
        if push_bytes > 0 {
            info = info.push_constant_ranges(&ranges);
        }
        let layout = ctx.guard(ctx.device.create_pipeline_layout(&info, None)?);
        let pipeline = build_pipeline(ctx, *layout, *vs, *fs, desc)?;
        Ok((layout.into_inner(), pipeline))
    }
}

/// Begin dynamic rendering into `target` (cleared to 0), with viewport and scissor set.
pub fn begin_rendering(ctx: &Context, cmd: vk::CommandBuffer, target: &Image) {
    begin_rendering_with(ctx, cmd, target, true, None)
}

/// Begin dynamic rendering into `target`, clearing it to 0 or loading it, with an optional
/// D32 depth attachment (cleared to 1 or loaded); viewport and scissor cover the target.
pub fn begin_rendering_with(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    target: &Image,
    clear: bool,
    depth: Option<(&Image, bool)>,
) {
    begin_rendering_cleared(ctx, cmd, target, clear.then_some([0.0; 4]), depth)
}

/// `begin_rendering_with`, clearing the colour target to `clear` where given (loading it
/// otherwise).
pub fn begin_rendering_cleared(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    target: &Image,
    clear_color: Option<[f32; 4]>,
    depth: Option<(&Image, bool)>,
) {
    let clear = clear_color.is_some();
    let extent = vk::Extent2D { width: target.extent.width, height: target.extent.height };
    let load = |c: bool| if c { vk::AttachmentLoadOp::CLEAR } else { vk::AttachmentLoadOp::LOAD };
    let color = [vk::RenderingAttachmentInfo::default()
        .image_view(target.view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(load(clear))
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: clear_color.unwrap_or([0.0; 4]) } })];
    let depth_info = depth.map(|(img, clear_depth)| {
        vk::RenderingAttachmentInfo::default()
            .image_view(img.view)
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(load(clear_depth))
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 1.0, stencil: 0 } })
    });
    let mut rendering = vk::RenderingInfo::default()
        .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent })
        .layer_count(1)
        .color_attachments(&color);
    if let Some(d) = &depth_info {
        rendering = rendering.depth_attachment(d);
    }
    let viewport = vk::Viewport {
        x: 0.0,
        y: 0.0,
        width: extent.width as f32,
        height: extent.height as f32,
        min_depth: 0.0,
        max_depth: 1.0,
    };
    // SAFETY: recording; the attachments are in the layouts named above.
    unsafe {
        ctx.device.cmd_begin_rendering(cmd, &rendering);
        ctx.device.cmd_set_viewport(cmd, 0, &[viewport]);
        ctx.device.cmd_set_scissor(cmd, 0, &[vk::Rect2D { offset: vk::Offset2D::default(), extent }]);
    }
}

/// Begin dynamic rendering into the D32 `depth` target alone (loaded, stored), viewport and
/// scissor covering it: for a draw that only tests depth.
pub fn begin_depth_only(ctx: &Context, cmd: vk::CommandBuffer, depth: &Image) {
    let extent = vk::Extent2D { width: depth.extent.width, height: depth.extent.height };
    let depth_info = vk::RenderingAttachmentInfo::default()
        .image_view(depth.view)
        .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
        .load_op(vk::AttachmentLoadOp::LOAD)
        .store_op(vk::AttachmentStoreOp::STORE);
    let rendering = vk::RenderingInfo::default()
        .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent })
        .layer_count(1)
        .depth_attachment(&depth_info);
    // SAFETY: recording; the depth attachment is in DEPTH_ATTACHMENT_OPTIMAL.
    unsafe {
        ctx.device.cmd_begin_rendering(cmd, &rendering);
        ctx.device.cmd_set_scissor(cmd, 0, &[vk::Rect2D { offset: vk::Offset2D::default(), extent }]);
    }
    set_constant_depth(ctx, cmd, extent, None);
}

/// Set the viewport over `extent`; with `Some(z)` its depth range is [z, z], so every
/// fragment the draws that follow rasterise has depth z exactly (clipping is unchanged: the
/// range maps depth after the clip test).
pub fn set_constant_depth(ctx: &Context, cmd: vk::CommandBuffer, extent: vk::Extent2D, z: Option<f32>) {
    let (min_depth, max_depth) = z.map_or((0.0, 1.0), |z| (z, z));
    let viewport =
        vk::Viewport { x: 0.0, y: 0.0, width: extent.width as f32, height: extent.height as f32, min_depth, max_depth };
    // SAFETY: recording inside a rendering instance; the viewport is dynamic state.
    unsafe { ctx.device.cmd_set_viewport(cmd, 0, &[viewport]) };
}
