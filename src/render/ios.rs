//! IOS: the image-order single-pass ray-casting command-buffer builder (thesis Sect. 3.4.9).
//!
//! One pass: the volume's bounding box is rasterised (front faces culled, so each covered
//! pixel gets exactly one fragment, also with the camera inside), and glsl/ios.frag marches
//! the whole ray in the fragment shader. The pass is bracketed by timestamps, a pipeline
//! statistics query (fragment invocations) and a precise occlusion query, and renders with
//! dynamic rendering into an RGBA32F target: blending happens in the shader in float32
//! (thesis Table 3.5: BP 32 for IOS).

use super::{FrameResult, Resource};
use crate::classify::tf::TF_SIZE;
use crate::frame::RgbaImage;
use crate::scene::{effects, Classification, MultiIsoLookup, Prepared, Scene};
use crate::vk::memory::{barrier, record_readback};
use crate::vk::{Buffer, Context, Image, PassQueries, ShaderCompiler, Stage, Variant, VkError};
use crate::volume::texture::{self, Precision};
use ash::vk;
use gpu_allocator::MemoryLocation;

/// The RGBA32F target: IOS composites in the shader, so the target only stores the result.
pub const TARGET_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;
/// The 256-entry transfer function: non-associated RGBA in float32.
pub const TF_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// std140 mirror of `Params` in glsl/lib/params.glsl.
#[repr(C)]
#[derive(Clone, Copy, Default)]
struct Params {
    eye: [f32; 4],
    right: [f32; 4],
    up: [f32; 4],
    forward: [f32; 4],
    box_min: [f32; 4],
    box_max: [f32; 4],
    light_dir: [f32; 4],
    light_color: [f32; 4],
    material: [f32; 4],
    iso: [f32; 4],
    counts: [u32; 4],
    iso_values: [[f32; 4]; 2],
    iso_front: [[f32; 4]; MAX_ISOS],
    iso_back: [[f32; 4]; MAX_ISOS],
}

fn volume_format(p: Precision, gradient: bool) -> vk::Format {
    match (p, gradient) {
        (Precision::Unorm8, false) => vk::Format::R8_UNORM,
        (Precision::Unorm16, false) => vk::Format::R16_UNORM,
        (Precision::Float32, false) => vk::Format::R32_SFLOAT,
        (Precision::Unorm8, true) => vk::Format::R8G8B8A8_UNORM,
        (Precision::Unorm16, true) => vk::Format::R16G16B16A16_UNORM,
        (Precision::Float32, true) => vk::Format::R32G32B32A32_SFLOAT,
    }
}

/// The shader variants a scene needs: only the features it uses are compiled in.
pub fn variants(scene: &Scene) -> (Variant, Variant) {
    let enc = scene.encoding();
    let vs = Variant::new("proxy_box.vert", Stage::Vertex);
    let mut fs = Variant::new("ios.frag", Stage::Fragment)
        .define("VOLUME_GRADIENT", enc.gradient as u32)
        .define("VOLUME_REMAPPED", (enc.gradient && enc.precision.remapped()) as u32);
    fs = match scene.classification {
        Classification::Post => fs.define("CLASSIFY_POST", 1).define("LIGHTING", scene.lighting as u32),
        Classification::Iso => fs.define("CLASSIFY_ISO", 1),
        Classification::Pre => fs.define("CLASSIFY_PRE", 1).define("LIGHTING", scene.lighting as u32),
        Classification::MultiIso => {
            fs.define("CLASSIFY_MULTI_ISO", 1).define("ISO_TABLES", (scene.multi_iso == MultiIsoLookup::Table) as u32)
        }
    };
    if let Some(list) = effects::effects_define(scene) {
        fs = fs.define("EFFECTS", list);
    }
    (vs, fs)
}

/// What IOS compiles, allocates and runs for a scene, computed without a device: the
/// builder creates exactly this (tests compare it with what was created), and `voltex
/// check` prints it.
pub struct Plan {
    pub variants: Vec<Variant>,
    pub resources: Vec<Resource>,
    pub passes: Vec<&'static str>,
}

fn image_resource(name: &str, ty: vk::ImageType, format: vk::Format, extent: [u32; 3]) -> Resource {
    Resource {
        name: name.into(),
        kind: format!("{ty:?} {}x{}x{} {format:?}", extent[0], extent[1], extent[2]),
        bytes: extent.iter().map(|&e| e as u64).product::<u64>() * crate::vk::memory::texel_size(format),
    }
}

/// At most this many iso-surfaces (the `iso_values` uniform holds eight).
pub const MAX_ISOS: usize = 8;

/// A classification table the scene's variant samples.
pub struct TableSpec {
    pub name: &'static str,
    pub binding: u32,
    pub ty: vk::ImageType,
    pub format: vk::Format,
    pub extent: [u32; 3],
    pub filter: vk::Filter,
}

/// The tables each classification needs (thesis Table 3.5: Pst a 1D TF, Pre a 2D
/// pre-integration table, Int a weight table and a colour table; Iso none).
pub fn table_specs(scene: &Scene) -> Vec<TableSpec> {
    let n = TF_SIZE as u32;
    let t = |name, binding, ty, format, extent, filter| TableSpec { name, binding, ty, format, extent, filter };
    match scene.classification {
        Classification::Post => {
            vec![t("transfer function", 2, vk::ImageType::TYPE_1D, TF_FORMAT, [n, 1, 1], vk::Filter::LINEAR)]
        }
        Classification::Pre => vec![t(
            "pre-integration table",
            2,
            vk::ImageType::TYPE_2D,
            vk::Format::R32G32B32A32_SFLOAT,
            [n, n, 1],
            vk::Filter::LINEAR,
        )],
        Classification::MultiIso if scene.multi_iso == MultiIsoLookup::Exact => vec![],
        Classification::MultiIso => vec![
            t("iso weight table", 2, vk::ImageType::TYPE_2D, vk::Format::R32G32_SFLOAT, [n, n, 1], vk::Filter::NEAREST),
            t(
                "iso colour table",
                4,
                vk::ImageType::TYPE_2D,
                vk::Format::R32G32B32A32_SFLOAT,
                [n, n, 1],
                vk::Filter::NEAREST,
            ),
        ],
        Classification::Iso => vec![],
    }
}

fn table_texels(name: &str, prep: &Prepared) -> Vec<u8> {
    match name {
        "transfer function" => prep.tf.texels(),
        "pre-integration table" => prep.preint.as_ref().expect("Prepared builds it for pre").texels(),
        "iso weight table" => prep.iso_tables.as_ref().expect("Prepared builds it for multi-iso").weight_texels(),
        "iso colour table" => prep.iso_tables.as_ref().expect("Prepared builds it for multi-iso").color_texels(),
        other => unreachable!("no texels for table {other}"),
    }
}

pub fn plan(scene: &Scene) -> Plan {
    let enc = scene.encoding();
    let [nx, ny, nz] = scene.dataset.dims();
    let (vs, fs) = variants(scene);
    let mut resources = vec![image_resource(
        "volume",
        vk::ImageType::TYPE_3D,
        volume_format(enc.precision, enc.gradient),
        [nx as u32, ny as u32, nz as u32],
    )];
    for t in table_specs(scene) {
        resources.push(image_resource(t.name, t.ty, t.format, t.extent));
    }
    resources.push(Resource::buffer("params (uniform)", std::mem::size_of::<Params>() as u64));
    let effect_params = effects::gpu_params(scene);
    if !effect_params.is_empty() {
        resources.push(Resource::buffer("effect params (uniform)", 16 * effect_params.len() as u64));
    }
    resources.push(image_resource("target", vk::ImageType::TYPE_2D, TARGET_FORMAT, [scene.width(), scene.height(), 1]));
    resources.push(Resource::buffer("readback", scene.width() as u64 * scene.height() as u64 * 16));
    Plan { variants: vec![vs, fs], resources, passes: vec!["raycast"] }
}

pub struct IosRenderer {
    pub variants: (Variant, Variant),
    set_layout: vk::DescriptorSetLayout,
    pipeline_layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    descriptor_pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
    volume: Image,
    volume_sampler: vk::Sampler,
    /// Classification tables (TF, pre-integration, iso tables) by binding.
    tables: Vec<(u32, Image, vk::Sampler)>,
    /// The opacity-correction ratio the tables were built for.
    table_ratio: f64,
    ubo: Buffer,
    effect_ubo: Option<Buffer>,
    target: Image,
    readback: Buffer,
    queries: PassQueries,
    box_half: [f64; 3],
    reference_step: f64,
    /// What was created, for `voltex check` and the tests.
    pub resources: Vec<Resource>,
}

impl IosRenderer {
    pub fn new(ctx: &Context, shaders: &ShaderCompiler, scene: &Scene, prep: &Prepared) -> Result<Self, VkError> {
        let enc = scene.encoding();
        let mut resources = Vec::new();

        // Volume texture: the thesis layout (gradient RGB + scalar A) or scalar only.
        let vformat = volume_format(enc.precision, enc.gradient);
        let [nx, ny, nz] = prep.field.dims;
        let max_dim = ctx.limits.max_image_dimension3_d as usize;
        if nx.max(ny).max(nz) > max_dim {
            return Err(VkError::Memory(format!(
                "volume {nx}x{ny}x{nz} exceeds this device's maxImageDimension3D {max_dim}"
            )));
        }
        let volume = Image::new(
            ctx,
            "volume",
            vk::ImageType::TYPE_3D,
            vformat,
            vk::Extent3D { width: nx as u32, height: ny as u32, depth: nz as u32 },
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        )?;
        volume.upload(ctx, &texture::pack(&prep.field, prep.normals.as_deref(), enc))?;
        resources.push(Resource::image("volume", &volume));
        let volume_sampler = sampler(ctx, vk::Filter::LINEAR)?;

        // The classification's tables, and only those (TF, pre-integration, iso tables).
        let mut tables = Vec::new();
        for spec in table_specs(scene) {
            let [w, h, d] = spec.extent;
            let img = Image::new(
                ctx,
                spec.name,
                spec.ty,
                spec.format,
                vk::Extent3D { width: w, height: h, depth: d },
                vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            )?;
            img.upload(ctx, &table_texels(spec.name, prep))?;
            resources.push(Resource::image(spec.name, &img));
            tables.push((spec.binding, img, sampler(ctx, spec.filter)?));
        }

        let ubo = Buffer::new(
            ctx,
            "params",
            std::mem::size_of::<Params>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?;
        resources.push(Resource::buffer("params (uniform)", ubo.size));
        // Effect parameters: one block for every effect the scene names, none without.
        let effect_params = effects::gpu_params(scene);
        let effect_ubo = if effect_params.is_empty() {
            None
        } else {
            let b = Buffer::new(
                ctx,
                "effect params",
                16 * effect_params.len() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                MemoryLocation::CpuToGpu,
            )?;
            resources.push(Resource::buffer("effect params (uniform)", b.size));
            Some(b)
        };

        let target = Image::new(
            ctx,
            "ios target",
            vk::ImageType::TYPE_2D,
            TARGET_FORMAT,
            vk::Extent3D { width: scene.width(), height: scene.height(), depth: 1 },
            vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
        )?;
        resources.push(Resource::image("target", &target));
        let readback =
            Buffer::new(ctx, "readback", target.bytes, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?;
        resources.push(Resource::buffer("readback", readback.size));

        // Descriptors: params, volume, and the TF only where the variant samples it.
        let mut bindings = vec![
            vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT),
            vk::DescriptorSetLayoutBinding::default()
                .binding(1)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT),
        ];
        for (binding, _, _) in &tables {
            bindings.push(
                vk::DescriptorSetLayoutBinding::default()
                    .binding(*binding)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT),
            );
        }
        if effect_ubo.is_some() {
            bindings.push(
                vk::DescriptorSetLayoutBinding::default()
                    .binding(3)
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::FRAGMENT),
            );
        }
        let variants = variants(scene);
        let vs = shaders.module(&ctx.device, &variants.0)?;
        let fs = match shaders.module(&ctx.device, &variants.1) {
            Ok(m) => m,
            Err(e) => {
                // SAFETY: the vertex module was just created and is unused.
                unsafe { ctx.device.destroy_shader_module(vs, None) };
                return Err(e);
            }
        };

        // SAFETY: every create info below lives across its call; handles are owned by self
        // and destroyed in `destroy`.
        unsafe {
            let set_layout = ctx.device.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings),
                None,
            )?;
            let layouts = [set_layout];
            let pipeline_layout = ctx
                .device
                .create_pipeline_layout(&vk::PipelineLayoutCreateInfo::default().set_layouts(&layouts), None)?;
            let sizes = [
                vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_BUFFER, descriptor_count: 2 },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                    descriptor_count: 1 + tables.len() as u32,
                },
            ];
            let descriptor_pool = ctx.device.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default().max_sets(1).pool_sizes(&sizes),
                None,
            )?;
            let set = ctx.device.allocate_descriptor_sets(
                &vk::DescriptorSetAllocateInfo::default().descriptor_pool(descriptor_pool).set_layouts(&layouts),
            )?[0];
            let ubo_info = [vk::DescriptorBufferInfo { buffer: ubo.raw, offset: 0, range: ubo.size }];
            let vol_info = [vk::DescriptorImageInfo {
                sampler: volume_sampler,
                image_view: volume.view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }];
            let mut writes = vec![
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(0)
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                    .buffer_info(&ubo_info),
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(1)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(&vol_info),
            ];
            let table_infos: Vec<[vk::DescriptorImageInfo; 1]> = tables
                .iter()
                .map(|(_, img, sampler)| {
                    [vk::DescriptorImageInfo {
                        sampler: *sampler,
                        image_view: img.view,
                        image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                    }]
                })
                .collect();
            for ((binding, _, _), info) in tables.iter().zip(&table_infos) {
                writes.push(
                    vk::WriteDescriptorSet::default()
                        .dst_set(set)
                        .dst_binding(*binding)
                        .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                        .image_info(info),
                );
            }
            let effect_info =
                effect_ubo.as_ref().map(|b| [vk::DescriptorBufferInfo { buffer: b.raw, offset: 0, range: b.size }]);
            if let Some(info) = &effect_info {
                writes.push(
                    vk::WriteDescriptorSet::default()
                        .dst_set(set)
                        .dst_binding(3)
                        .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                        .buffer_info(info),
                );
            }
            ctx.device.update_descriptor_sets(&writes, &[]);

            let pipeline = build_pipeline(ctx, pipeline_layout, vs, fs);
            ctx.device.destroy_shader_module(vs, None);
            ctx.device.destroy_shader_module(fs, None);
            let pipeline = pipeline?;

            let e = prep.field.box_extent();
            Ok(Self {
                variants,
                set_layout,
                pipeline_layout,
                pipeline,
                descriptor_pool,
                set,
                volume,
                volume_sampler,
                tables,
                table_ratio: scene.step() / prep.field.reference_step(),
                ubo,
                effect_ubo,
                target,
                readback,
                queries: PassQueries::new(ctx, 1)?,
                box_half: e.map(|v| v * 0.5),
                reference_step: prep.field.reference_step(),
                resources,
            })
        }
    }

    fn params(&self, scene: &Scene) -> Params {
        let f = scene.camera.frame(scene.width(), scene.height());
        let v3 = |v: glam::DVec3, w: f64| [v.x as f32, v.y as f32, v.z as f32, w as f32];
        let l = f.view_to_world(scene.light.direction);
        let lc = scene.light.color;
        let h = self.box_half;
        Params {
            eye: v3(f.eye, if f.perspective { 1.0 } else { 0.0 }),
            right: v3(f.right, f.sx),
            up: v3(f.up, f.sy),
            forward: v3(f.forward, scene.normal_epsilon()),
            box_min: [-h[0] as f32, -h[1] as f32, -h[2] as f32, 0.0],
            box_max: [h[0] as f32, h[1] as f32, h[2] as f32, scene.step() as f32],
            light_dir: v3(l, scene.light.shininess),
            light_color: [lc[0] as f32, lc[1] as f32, lc[2] as f32, scene.light.ambient as f32],
            material: [
                scene.light.diffuse as f32,
                scene.light.specular as f32,
                scene.accel.ert as f32,
                (scene.step() / self.reference_step) as f32,
            ],
            iso: [scene.iso_color[0] as f32, scene.iso_color[1] as f32, scene.iso_color[2] as f32, scene.iso as f32],
            counts: [scene.max_samples_per_ray(), scene.width(), scene.height(), scene.isos.len().min(MAX_ISOS) as u32],
            iso_values: {
                let mut v = [[0f32; 4]; 2];
                for (k, s) in scene.sorted_isos().iter().enumerate().take(MAX_ISOS) {
                    v[k / 4][k % 4] = s.value as f32;
                }
                v
            },
            iso_front: {
                let mut v = [[0f32; 4]; MAX_ISOS];
                for (k, s) in scene.sorted_isos().iter().enumerate().take(MAX_ISOS) {
                    v[k] = [s.front[0] as f32, s.front[1] as f32, s.front[2] as f32, s.opacity as f32];
                }
                v
            },
            iso_back: {
                let mut v = [[0f32; 4]; MAX_ISOS];
                for (k, s) in scene.sorted_isos().iter().enumerate().take(MAX_ISOS) {
                    let b = s.back_color();
                    v[k] = [b[0] as f32, b[1] as f32, b[2] as f32, s.opacity as f32];
                }
                v
            },
        }
    }

    /// Render one frame of `scene` (camera, light, samples, iso and ERT may differ from the
    /// scene the renderer was built for; the dataset, classification and viewport may not).
    pub fn render(&mut self, ctx: &Context, scene: &Scene) -> Result<FrameResult, VkError> {
        assert_eq!(
            (scene.width(), scene.height()),
            (self.target.extent.width, self.target.extent.height),
            "viewport changed: build a new renderer"
        );
        let ratio = scene.step() / self.reference_step;
        if !self.tables.is_empty() && (ratio - self.table_ratio).abs() > 1e-12 * ratio {
            return Err(VkError::Setup(format!(
                "samples changed from the scene the tables were built for (step ratio {} -> {ratio}): build a new renderer",
                self.table_ratio
            )));
        }
        let params = self.params(scene);
        // SAFETY: Params is plain old data (repr(C), no padding between 16-byte fields).
        let bytes =
            unsafe { std::slice::from_raw_parts(&params as *const Params as *const u8, std::mem::size_of::<Params>()) };
        self.ubo.write(bytes);
        if let Some(b) = &mut self.effect_ubo {
            let packed: Vec<u8> = effects::gpu_params(scene).iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
            assert_eq!(packed.len() as u64, b.size, "the scene's effects changed: build a new renderer");
            b.write(&packed);
        }
        let extent = vk::Extent2D { width: scene.width(), height: scene.height() };
        let queries = &mut self.queries;
        let (target, readback) = (&self.target, &self.readback);
        let (pipeline, layout, set) = (self.pipeline, self.pipeline_layout, self.set);
        let cpu_ms = ctx.submit_and_wait(|cmd| {
            queries.reset(ctx, cmd);
            barrier(
                ctx,
                cmd,
                target.raw,
                (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED),
                (
                    vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                    vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                    vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                ),
            );
            let pass = queries.begin(ctx, cmd, "raycast");
            let color = [vk::RenderingAttachmentInfo::default()
                .image_view(target.view)
                .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } })];
            let rendering = vk::RenderingInfo::default()
                .render_area(vk::Rect2D { offset: vk::Offset2D::default(), extent })
                .layer_count(1)
                .color_attachments(&color);
            // SAFETY: all bound objects are alive; the command buffer is recording.
            unsafe {
                ctx.device.cmd_begin_rendering(cmd, &rendering);
                ctx.device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
                ctx.device.cmd_set_viewport(
                    cmd,
                    0,
                    &[vk::Viewport {
                        x: 0.0,
                        y: 0.0,
                        width: extent.width as f32,
                        height: extent.height as f32,
                        min_depth: 0.0,
                        max_depth: 1.0,
                    }],
                );
                ctx.device.cmd_set_scissor(cmd, 0, &[vk::Rect2D { offset: vk::Offset2D::default(), extent }]);
                ctx.device.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, layout, 0, &[set], &[]);
                ctx.device.cmd_draw(cmd, 36, 1, 0, 0);
                ctx.device.cmd_end_rendering(cmd);
            }
            queries.end(ctx, cmd, pass);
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
            let host = [vk::BufferMemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COPY)
                .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::HOST)
                .dst_access_mask(vk::AccessFlags2::HOST_READ)
                .buffer(readback.raw)
                .size(vk::WHOLE_SIZE)];
            // SAFETY: recording; the buffer is alive.
            unsafe {
                ctx.device.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().buffer_memory_barriers(&host))
            };
        })?;
        let passes = self.queries.results(ctx)?;
        let data = self
            .readback
            .mapped()
            .chunks_exact(16)
            .map(|c| [0, 1, 2, 3].map(|k| f32::from_le_bytes([c[4 * k], c[4 * k + 1], c[4 * k + 2], c[4 * k + 3]])))
            .collect();
        Ok(FrameResult {
            image: RgbaImage { width: scene.width(), height: scene.height(), data },
            passes,
            cpu_submit_ms: cpu_ms,
        })
    }

    pub fn destroy(self, ctx: &Context) {
        // SAFETY: submit_and_wait waited for every frame; nothing is in flight.
        unsafe {
            let _ = ctx.device.device_wait_idle();
            ctx.device.destroy_pipeline(self.pipeline, None);
            ctx.device.destroy_pipeline_layout(self.pipeline_layout, None);
            ctx.device.destroy_descriptor_pool(self.descriptor_pool, None);
            ctx.device.destroy_descriptor_set_layout(self.set_layout, None);
            ctx.device.destroy_sampler(self.volume_sampler, None);
            for (_, img, sampler) in self.tables {
                ctx.device.destroy_sampler(sampler, None);
                img.destroy(ctx);
            }
        }
        self.volume.destroy(ctx);
        self.ubo.destroy(ctx);
        if let Some(b) = self.effect_ubo {
            b.destroy(ctx);
        }
        self.target.destroy(ctx);
        self.readback.destroy(ctx);
        self.queries.destroy(ctx);
    }
}

/// A clamp-to-edge sampler with the given filter (LINEAR for the volume, the TF and the
/// pre-integration table; NEAREST for the iso tables, whose entries must not blend).
fn sampler(ctx: &Context, filter: vk::Filter) -> Result<vk::Sampler, VkError> {
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter)
        .min_filter(filter)
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
        .max_lod(0.0);
    // SAFETY: valid device and create info.
    Ok(unsafe { ctx.device.create_sampler(&info, None) }?)
}

/// The graphics pipeline for dynamic rendering into TARGET_FORMAT, culling front faces.
///
/// # Safety
/// `layout`, `vs` and `fs` must be valid handles of `ctx.device`.
unsafe fn build_pipeline(
    ctx: &Context,
    layout: vk::PipelineLayout,
    vs: vk::ShaderModule,
    fs: vk::ShaderModule,
) -> Result<vk::Pipeline, VkError> {
    let stages = [
        vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::VERTEX).module(vs).name(c"main"),
        vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::FRAGMENT).module(fs).name(c"main"),
    ];
    let vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
    let input_assembly =
        vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
    // Front faces (wound counter-clockwise from outside) are culled: the back faces cover
    // the box's footprint exactly once, whether the eye is outside or inside.
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::FRONT)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0);
    let multisample =
        vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let blend_attachment = [vk::PipelineColorBlendAttachmentState::default()
        .blend_enable(false)
        .color_write_mask(vk::ColorComponentFlags::RGBA)];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachment);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let formats = [TARGET_FORMAT];
    let mut rendering = vk::PipelineRenderingCreateInfo::default().color_attachment_formats(&formats);
    let info = vk::GraphicsPipelineCreateInfo::default()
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
