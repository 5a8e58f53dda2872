//! What every builder binds the same way: the frame parameters (glsl/lib/params.glsl), the
//! volume texture, the classification's tables, the effect parameters, and one descriptor
//! set over them; plus the target readback. The builders own their pipelines, passes and
//! targets; this owns only shared bindings.

use super::{bindings, Resource};
use crate::classify::tf::TF_SIZE;
use crate::frame::RgbaImage;
use crate::scene::effects::{self, texture as effect_texture};
use crate::scene::{Classification, MultiIsoLookup, Prepared, Scene};
use crate::vk::memory::{barrier, record_readback};
use crate::vk::{Buffer, Context, Destroy, Guard, Image, VkError};
use crate::volume::texture::{self, Precision};
use ash::vk;
use gpu_allocator::MemoryLocation;

/// At most this many iso-surfaces (the `iso_values` uniform holds eight).
pub const MAX_ISOS: usize = 8;
/// The 256-entry transfer function: non-associated RGBA in float32.
pub const TF_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// std140 mirror of `Params` in glsl/lib/params.glsl.
#[repr(C)]
#[derive(Clone, Copy, Default)]
pub struct Params {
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
    leap: [f32; 4],
    vol_dims: [f32; 4],
    skip: [f32; 4],
    time: f32,
    _pad: [f32; 3],
}

pub fn volume_format(p: Precision, gradient: bool) -> vk::Format {
    match (p, gradient) {
        (Precision::Unorm8, false) => vk::Format::R8_UNORM,
        (Precision::Unorm16, false) => vk::Format::R16_UNORM,
        (Precision::Float32, false) => vk::Format::R32_SFLOAT,
        (Precision::Unorm8, true) => vk::Format::R8G8B8A8_UNORM,
        (Precision::Unorm16, true) => vk::Format::R16G16B16A16_UNORM,
        (Precision::Float32, true) => vk::Format::R32G32B32A32_SFLOAT,
    }
}

pub fn image_resource(name: &str, ty: vk::ImageType, format: vk::Format, extent: [u32; 3]) -> Resource {
    Resource {
        name: name.into(),
        kind: format!("{ty:?} {}x{}x{} {format:?}", extent[0], extent[1], extent[2]),
        bytes: extent.iter().map(|&e| e as u64).product::<u64>() * crate::vk::memory::texel_size(format),
    }
}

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
            vec![t(
                "transfer function",
                bindings::TABLE,
                vk::ImageType::TYPE_1D,
                TF_FORMAT,
                [n, 1, 1],
                vk::Filter::LINEAR,
            )]
        }
        Classification::Pre => vec![t(
            "pre-integration table",
            bindings::TABLE,
            vk::ImageType::TYPE_2D,
            vk::Format::R32G32B32A32_SFLOAT,
            [scene.preint_size, scene.preint_size, 1],
            vk::Filter::LINEAR,
        )],
        Classification::MultiIso if scene.multi_iso == MultiIsoLookup::Exact => vec![],
        Classification::MultiIso => vec![
            t(
                "iso weight table",
                bindings::TABLE,
                vk::ImageType::TYPE_2D,
                vk::Format::R32G32_SFLOAT,
                [n, n, 1],
                vk::Filter::NEAREST,
            ),
            t(
                "iso colour table",
                bindings::ISO_COLOR,
                vk::ImageType::TYPE_2D,
                vk::Format::R32G32B32A32_SFLOAT,
                [n, n, 1],
                vk::Filter::NEAREST,
            ),
        ],
        Classification::Iso if scene.accel.leaping == crate::scene::Leaping::Distance => {
            let [x, y, z] = scene.dataset.dims();
            let mut v = vec![t(
                "leap distance",
                bindings::LEAP_DISTANCE,
                vk::ImageType::TYPE_3D,
                vk::Format::R32_SFLOAT,
                [x as u32, y as u32, z as u32],
                vk::Filter::LINEAR,
            )];
            if scene.accel.leap_lut {
                let n = crate::scene::LEAP_LUT_SIZE as u32;
                v.push(t(
                    "leap table",
                    bindings::LEAP_LUT,
                    vk::ImageType::TYPE_1D,
                    vk::Format::R32_SFLOAT,
                    [n, 1, 1],
                    vk::Filter::NEAREST,
                ));
            }
            v
        }
        Classification::Iso => vec![],
    }
}

fn table_texels(name: &str, prep: &Prepared) -> Vec<u8> {
    match name {
        "transfer function" => prep.tf.texels(),
        "pre-integration table" => prep.preint.as_ref().expect("Prepared builds it for pre").texels(),
        "iso weight table" => prep.iso_tables.as_ref().expect("Prepared builds it for table multi-iso").weight_texels(),
        "iso colour table" => prep.iso_tables.as_ref().expect("Prepared builds it for table multi-iso").color_texels(),
        "leap table" => prep
            .leap_lut
            .as_ref()
            .expect("Prepared builds it for leap_lut")
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect(),
        "leap distance" => prep
            .leap_distance
            .as_ref()
            .expect("Prepared builds it for leaping")
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect(),
        other => unreachable!("no texels for table {other}"),
    }
}

/// The shared resources of a scene, as `voltex check` lists them (in creation order).
pub fn planned_resources(scene: &Scene) -> Vec<Resource> {
    let enc = scene.encoding();
    let [nx, ny, nz] = scene.dataset.dims();
    let mut out = vec![image_resource(
        "volume",
        vk::ImageType::TYPE_3D,
        volume_format(enc.precision, enc.gradient),
        [nx as u32, ny as u32, nz as u32],
    )];
    for t in table_specs(scene) {
        out.push(image_resource(t.name, t.ty, t.format, t.extent));
    }
    out.push(Resource::buffer("params (uniform)", std::mem::size_of::<Params>() as u64));
    let effect_params = effects::gpu_params(scene);
    if !effect_params.is_empty() {
        out.push(Resource::buffer("effect params (uniform)", effect_params.len() as u64));
    }
    for d in effect_textures(scene) {
        out.push(effect_texture_resource(&d));
    }
    if scene.accel.skipping == crate::scene::Skipping::Tf {
        out.extend(super::skip::resources(scene));
    }
    if scene.count_samples {
        out.push(Resource::buffer("sample counts (storage)", sample_count_bytes(scene)));
    }
    out
}

/// The textures the scene's effects own, in binding order from
/// `bindings::FIRST_EFFECT_TEXTURE`: read back from the variant's EFFECTS define, as the
/// generated GLSL declares them.
pub fn effect_textures(scene: &Scene) -> Vec<effects::TextureDecl> {
    effects::effects_define(scene)
        .map(|d| effects::parse_define(&d).expect("a validated scene's define parses"))
        .unwrap_or_default()
        .iter()
        .flat_map(|a| a.textures())
        .collect()
}

fn effect_texture_type(d: &effects::TextureDecl) -> (vk::ImageType, vk::Format) {
    let ty = match d.dim {
        effect_texture::Dim::D1 => vk::ImageType::TYPE_1D,
        effect_texture::Dim::D2 => vk::ImageType::TYPE_2D,
        effect_texture::Dim::D3 => vk::ImageType::TYPE_3D,
    };
    let format = if d.channels == 4 { vk::Format::R32G32B32A32_SFLOAT } else { vk::Format::R32_SFLOAT };
    (ty, format)
}

fn effect_texture_resource(d: &effects::TextureDecl) -> Resource {
    let (ty, format) = effect_texture_type(d);
    image_resource(&format!("effect texture {}", d.name), ty, format, d.extent)
}

fn sample_count_bytes(scene: &Scene) -> u64 {
    4 * scene.width() as u64 * scene.height() as u64
}

/// A clamp-to-edge sampler with the given filter (LINEAR for the volume, the TF and the
/// pre-integration table; NEAREST for the iso tables, whose entries must not blend).
pub fn sampler(ctx: &Context, filter: vk::Filter) -> Result<vk::Sampler, VkError> {
    sampler_with(ctx, filter, vk::SamplerAddressMode::CLAMP_TO_EDGE)
}

/// A sampler with the given filter and address mode on every axis, level 0 only.
pub fn sampler_with(ctx: &Context, filter: vk::Filter, wrap: vk::SamplerAddressMode) -> Result<vk::Sampler, VkError> {
    let info = vk::SamplerCreateInfo::default()
        .mag_filter(filter)
        .min_filter(filter)
        .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
        .address_mode_u(wrap)
        .address_mode_v(wrap)
        .address_mode_w(wrap)
        .max_lod(0.0);
    // SAFETY: valid device and create info.
    Ok(unsafe { ctx.device.create_sampler(&info, None) }?)
}

/// A sampled image of the shared set at its binding: a classification table or an effect
/// texture.
struct Table {
    binding: u32,
    image: Image,
    sampler: vk::Sampler,
}

impl Destroy for Table {
    fn destroy(self, ctx: &Context) {
        self.sampler.destroy(ctx);
        self.image.destroy(ctx);
    }
}

/// The descriptor set every builder's shaders read: binding 0 params, 1 volume, 2 and 4 the
/// classification tables, 3 the effect parameters.
pub struct Shared {
    pub set_layout: vk::DescriptorSetLayout,
    pub set: vk::DescriptorSet,
    descriptor_pool: vk::DescriptorPool,
    volume: Image,
    volume_sampler: vk::Sampler,
    tables: Vec<Table>,
    ubo: Buffer,
    effect_ubo: Option<Buffer>,
    /// The opacity-correction ratio the tables were built for.
    table_ratio: f64,
    box_half: [f64; 3],
    reference_step: f64,
    /// Leaping: safety margin, one voxel (world units), rule (0: Eq 3.3, 1: Eq 3.4).
    leap: [f32; 4],
    vol_dims: [f32; 4],
    /// TF skipping: the distance map (binding 6) and its build times.
    pub skip: Option<super::skip::SkipMap>,
    /// Samples per ray (binding 7), host-visible, cleared every frame.
    pub sample_counts: Option<Buffer>,
    /// What was created, in order.
    pub resources: Vec<Resource>,
}

impl Shared {
    pub fn new(
        ctx: &Context,
        shaders: &crate::vk::ShaderCompiler,
        scene: &Scene,
        prep: &Prepared,
    ) -> Result<Self, VkError> {
        let enc = scene.encoding();
        let mut resources = Vec::new();
        // Volume texture: the thesis layout (gradient RGB + scalar A) or scalar only.
        let [nx, ny, nz] = prep.field.dims;
        let max_dim = ctx.limits.max_image_dimension3_d as usize;
        if nx.max(ny).max(nz) > max_dim {
            return Err(VkError::Memory(format!(
                "volume {nx}x{ny}x{nz} exceeds this device's maxImageDimension3D {max_dim}"
            )));
        }
        // Every object is guarded until `Self` owns it: an error on the way releases them.
        let volume = ctx.guard(Image::new(
            ctx,
            "volume",
            vk::ImageType::TYPE_3D,
            volume_format(enc.precision, enc.gradient),
            vk::Extent3D { width: nx as u32, height: ny as u32, depth: nz as u32 },
            vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
        )?);
        volume.upload(ctx, &texture::pack(&prep.field, prep.normals.as_deref(), enc))?;
        resources.push(Resource::image("volume", &volume));
        let volume_sampler = ctx.guard(sampler(ctx, vk::Filter::LINEAR)?);

        // The classification's tables, and only those.
        let mut tables = ctx.guard(Vec::new());
        for spec in table_specs(scene) {
            let [w, h, d] = spec.extent;
            let img = ctx.guard(Image::new(
                ctx,
                spec.name,
                spec.ty,
                spec.format,
                vk::Extent3D { width: w, height: h, depth: d },
                vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            )?);
            img.upload(ctx, &table_texels(spec.name, prep))?;
            resources.push(Resource::image(spec.name, &img));
            let sampler = sampler(ctx, spec.filter)?;
            tables.push(Table { binding: spec.binding, image: img.into_inner(), sampler });
        }

        let ubo = ctx.guard(Buffer::new(
            ctx,
            "params",
            std::mem::size_of::<Params>() as u64,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            MemoryLocation::CpuToGpu,
        )?);
        resources.push(Resource::buffer("params (uniform)", ubo.size));
        // Effect parameters: one block for every effect the scene names, none without.
        let effect_params = effects::gpu_params(scene);
        let effect_ubo = ctx.guard(if effect_params.is_empty() {
            None
        } else {
            let b = Buffer::new(
                ctx,
                "effect params",
                effect_params.len() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                MemoryLocation::CpuToGpu,
            )?;
            resources.push(Resource::buffer("effect params (uniform)", b.size));
            Some(b)
        });
        // The effects' own textures, at the bindings the generated GLSL declares them at.
        let prepared: Vec<_> = prep.effect_textures.iter().flatten().collect();
        let decls = effect_textures(scene);
        if decls.len() != prepared.len() || decls.iter().zip(&prepared).any(|(d, p)| *d != p.decl) {
            return Err(VkError::Setup("the prepared effect textures are not this scene's: prepare it again".into()));
        }
        for (k, data) in prepared.into_iter().enumerate() {
            let d = &data.decl;
            let (ty, format) = effect_texture_type(d);
            let [w, h, depth] = d.extent;
            let name = format!("effect texture {}", d.name);
            let img = ctx.guard(Image::new(
                ctx,
                &name,
                ty,
                format,
                vk::Extent3D { width: w, height: h, depth },
                vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
            )?);
            img.upload(ctx, &data.upload_bytes())?;
            resources.push(Resource::image(&name, &img));
            let filter = match d.filter {
                effect_texture::Filter::Linear => vk::Filter::LINEAR,
                effect_texture::Filter::Nearest => vk::Filter::NEAREST,
            };
            let wrap = match d.wrap {
                effect_texture::Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
                effect_texture::Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
                effect_texture::Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
            };
            let sampler = sampler_with(ctx, filter, wrap)?;
            tables.push(Table { binding: bindings::FIRST_EFFECT_TEXTURE + k as u32, image: img.into_inner(), sampler });
        }
        let skip = ctx.guard(match scene.accel.skipping {
            crate::scene::Skipping::Tf => Some(super::skip::build(ctx, shaders, scene, prep, &mut resources)?),
            crate::scene::Skipping::Off => None,
        });
        let sample_counts = ctx.guard(if scene.count_samples {
            if !ctx.has_fragment_stores {
                return Err(VkError::Setup(format!(
                    "{} lacks fragmentStoresAndAtomics, which count_samples needs",
                    ctx.info.name
                )));
            }
            let b = Buffer::new(
                ctx,
                "sample counts",
                sample_count_bytes(scene),
                vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
            )?;
            resources.push(Resource::buffer("sample counts (storage)", b.size));
            Some(b)
        } else {
            None
        });

        let stage = |s| vk::DescriptorSetLayoutBinding::default().descriptor_count(1).stage_flags(s);
        let mut bindings = vec![
            stage(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT)
                .binding(bindings::PARAMS)
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER),
            stage(vk::ShaderStageFlags::FRAGMENT)
                .binding(bindings::VOLUME)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
        ];
        for t in tables.iter() {
            bindings.push(
                stage(vk::ShaderStageFlags::FRAGMENT)
                    .binding(t.binding)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
            );
        }
        if effect_ubo.is_some() {
            bindings.push(
                stage(vk::ShaderStageFlags::FRAGMENT)
                    .binding(bindings::EFFECT_PARAMS)
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER),
            );
        }

        let storage: Vec<(u32, &Buffer)> = [
            (bindings::SKIP_DISTANCE, skip.as_ref().map(|s| &s.distances)),
            (bindings::SAMPLE_COUNTS, sample_counts.as_ref()),
        ]
        .into_iter()
        .filter_map(|(b, buf)| buf.map(|buf| (b, buf)))
        .collect();
        for (b, _) in &storage {
            bindings.push(
                stage(vk::ShaderStageFlags::FRAGMENT).binding(*b).descriptor_type(vk::DescriptorType::STORAGE_BUFFER),
            );
        }
        // SAFETY: every create info lives across its call; the handles are guarded until
        // Shared owns them (the set is freed with its pool).
        let (set_layout, descriptor_pool, set) = unsafe {
            let set_layout = ctx.guard(ctx.device.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings),
                None,
            )?);
            let sizes = [
                vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_BUFFER, descriptor_count: 2 },
                vk::DescriptorPoolSize {
                    ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                    descriptor_count: 1 + tables.len() as u32,
                },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: 2 },
            ];
            let pool = ctx.guard(ctx.device.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default().max_sets(1).pool_sizes(&sizes),
                None,
            )?);
            let layouts = [*set_layout];
            let set = ctx.device.allocate_descriptor_sets(
                &vk::DescriptorSetAllocateInfo::default().descriptor_pool(*pool).set_layouts(&layouts),
            )?[0];
            let ubo_info = [vk::DescriptorBufferInfo { buffer: ubo.raw, offset: 0, range: ubo.size }];
            let image_info = |sampler, view| {
                [vk::DescriptorImageInfo {
                    sampler,
                    image_view: view,
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                }]
            };
            let vol_info = image_info(*volume_sampler, volume.view);
            let table_infos: Vec<_> = tables.iter().map(|t| image_info(t.sampler, t.image.view)).collect();
            let effect_info =
                effect_ubo.as_ref().map(|b| [vk::DescriptorBufferInfo { buffer: b.raw, offset: 0, range: b.size }]);
            let write =
                |binding, ty| vk::WriteDescriptorSet::default().dst_set(set).dst_binding(binding).descriptor_type(ty);
            let mut writes = vec![
                write(bindings::PARAMS, vk::DescriptorType::UNIFORM_BUFFER).buffer_info(&ubo_info),
                write(bindings::VOLUME, vk::DescriptorType::COMBINED_IMAGE_SAMPLER).image_info(&vol_info),
            ];
            for (t, info) in tables.iter().zip(&table_infos) {
                writes.push(write(t.binding, vk::DescriptorType::COMBINED_IMAGE_SAMPLER).image_info(info));
            }
            if let Some(info) = &effect_info {
                writes.push(write(bindings::EFFECT_PARAMS, vk::DescriptorType::UNIFORM_BUFFER).buffer_info(info));
            }

            let storage_infos: Vec<_> = storage
                .iter()
                .map(|(_, b)| [vk::DescriptorBufferInfo { buffer: b.raw, offset: 0, range: vk::WHOLE_SIZE }])
                .collect();
            for ((binding, _), info) in storage.iter().zip(&storage_infos) {
                writes.push(write(*binding, vk::DescriptorType::STORAGE_BUFFER).buffer_info(info));
            }
            ctx.device.update_descriptor_sets(&writes, &[]);
            (set_layout, pool, set)
        };
        let e = prep.field.box_extent();
        let world = prep.field.physical_extent().iter().copied().fold(0.0, f64::max);
        let voxel = prep.field.spacing.iter().copied().fold(f64::INFINITY, f64::min) / world;
        let [nx, ny, nz] = prep.field.dims;
        Ok(Self {
            vol_dims: [nx as f32, ny as f32, nz as f32, 0.0],
            skip: skip.into_inner(),
            sample_counts: sample_counts.into_inner(),
            leap: [
                scene.leap_margin(&prep.field) as f32,
                voxel as f32,
                (scene.accel.leap_rule == crate::scene::LeapRule::Threshold) as u32 as f32,
                (crate::scene::LEAP_LUT_SIZE as f64 / crate::scene::LEAP_LUT_RANGE) as f32,
            ],
            set_layout: set_layout.into_inner(),
            set,
            descriptor_pool: descriptor_pool.into_inner(),
            volume: volume.into_inner(),
            volume_sampler: volume_sampler.into_inner(),
            tables: tables.into_inner(),
            ubo: ubo.into_inner(),
            effect_ubo: effect_ubo.into_inner(),
            table_ratio: scene.step() / prep.field.reference_step(),
            box_half: e.map(|v| v * 0.5),
            reference_step: prep.field.reference_step(),
            resources,
        })
    }

    /// Whether the step is the reference step, so that Eq 2.20 is the identity.
    pub fn opacity_identity(&self) -> bool {
        (self.table_ratio - 1.0).abs() < 1e-9
    }

    pub fn box_half(&self) -> [f64; 3] {
        self.box_half
    }

    fn params(&self, scene: &Scene) -> Params {
        let f = scene.camera.frame(scene.width(), scene.height());
        let v3 = |v: glam::DVec3, w: f64| [v.x as f32, v.y as f32, v.z as f32, w as f32];
        let l = f.view_to_world(scene.light.direction);
        let lc = scene.light.color;
        let h = self.box_half;
        let isos = scene.sorted_isos();
        let mut p = Params {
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
                scene.effective_ert() as f32,
                (scene.step() / self.reference_step) as f32,
            ],
            iso: [scene.iso_color[0] as f32, scene.iso_color[1] as f32, scene.iso_color[2] as f32, scene.iso as f32],
            counts: [scene.max_samples_per_ray(), scene.width(), scene.height(), isos.len().min(MAX_ISOS) as u32],
            leap: self.leap,
            vol_dims: self.vol_dims,
            skip: match &self.skip {
                Some(m) => [m.grid[0] as f32, m.grid[1] as f32, m.grid[2] as f32, m.block as f32],
                None => [0.0; 4],
            },
            time: scene.time as f32,
            ..Params::default()
        };
        for (k, s) in isos.iter().enumerate().take(MAX_ISOS) {
            p.iso_values[k / 4][k % 4] = s.value as f32;
            p.iso_front[k] = [s.front[0] as f32, s.front[1] as f32, s.front[2] as f32, s.opacity as f32];
            let b = s.back_color();
            p.iso_back[k] = [b[0] as f32, b[1] as f32, b[2] as f32, s.opacity as f32];
        }
        p
    }

    /// Write this frame's parameters. Refuses a step ratio the tables were not built for.
    pub fn update(&mut self, scene: &Scene) -> Result<(), VkError> {
        let ratio = scene.step() / self.reference_step;
        if !self.tables.is_empty() && (ratio - self.table_ratio).abs() > 1e-12 * ratio {
            return Err(VkError::Setup(format!(
                "samples changed from the scene the tables were built for (step ratio {} -> {ratio}): build a new renderer",
                self.table_ratio
            )));
        }
        let params = self.params(scene);
        // SAFETY: Params is plain old data (repr(C), 16-byte fields, no padding).
        let bytes =
            unsafe { std::slice::from_raw_parts(&params as *const Params as *const u8, std::mem::size_of::<Params>()) };
        self.ubo.write(bytes);
        if let Some(b) = &mut self.effect_ubo {
            let packed = effects::gpu_params(scene);
            if packed.len() as u64 != b.size {
                return Err(VkError::Setup("the scene's effects changed: build a new renderer".into()));
            }
            b.write(&packed);
        }
        Ok(())
    }
}

impl Destroy for Shared {
    /// The caller waited for the GPU; nothing uses these any more.
    fn destroy(self, ctx: &Context) {
        self.descriptor_pool.destroy(ctx);
        self.set_layout.destroy(ctx);
        self.volume_sampler.destroy(ctx);
        self.tables.destroy(ctx);
        self.volume.destroy(ctx);
        self.ubo.destroy(ctx);
        self.skip.destroy(ctx);
        self.sample_counts.destroy(ctx);
        self.effect_ubo.destroy(ctx);
    }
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

/// How a builder's graphics pipeline differs from the others.
pub struct PipelineDesc {
    pub cull: vk::CullModeFlags,
    /// Hardware blending: Some((src, dst)) factors for colour and alpha alike.
    pub blend: Option<(vk::BlendFactor, vk::BlendFactor)>,
    /// A vertex buffer of `vec3` positions with this stride, or none (gl_VertexIndex).
    pub vertex_stride: Option<u32>,
    pub format: vk::Format,
    /// A D32_SFLOAT depth attachment: (compare op, depth writes).
    pub depth: Option<(vk::CompareOp, bool)>,
    /// Fragment specialisation constant 0 (glsl/lib/opacity.glsl): the step equals the
    /// reference step, so opacity correction (Eq 2.20) is the identity and is compiled out.
    pub opacity_identity: bool,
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
    let constants = [desc.opacity_identity as u32];
    let entries = [vk::SpecializationMapEntry { constant_id: 0, offset: 0, size: 4 }];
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
        attachment = attachment
            .blend_enable(true)
            .src_color_blend_factor(src)
            .dst_color_blend_factor(dst)
            .color_blend_op(vk::BlendOp::ADD)
            .src_alpha_blend_factor(src)
            .dst_alpha_blend_factor(dst)
            .alpha_blend_op(vk::BlendOp::ADD);
    }
    let attachments = [attachment];
    let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&attachments);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let formats = [desc.format];
    let mut rendering = vk::PipelineRenderingCreateInfo::default().color_attachment_formats(&formats);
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
    let extent = vk::Extent2D { width: target.extent.width, height: target.extent.height };
    let load = |c: bool| if c { vk::AttachmentLoadOp::CLEAR } else { vk::AttachmentLoadOp::LOAD };
    let color = [vk::RenderingAttachmentInfo::default()
        .image_view(target.view)
        .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
        .load_op(load(clear))
        .store_op(vk::AttachmentStoreOp::STORE)
        .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0; 4] } })];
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
        let target = ctx.guard(target_and_readback(ctx, target_name, desc.format, scene, resources)?);
        let pipeline = ctx.guard(pipeline_for(ctx, shaders, variants, shared.set_layout, desc)?);
        let queries = crate::vk::PassQueries::new(ctx, 1)?;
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
        if self.pending.is_some() {
            return Err(VkError::Setup("a frame is still pending: collect it before submitting the next".into()));
        }
        if (scene.width(), scene.height()) != (self.target.extent.width, self.target.extent.height) {
            return Err(VkError::Setup("viewport changed: build a new renderer".into()));
        }
        self.shared.update(scene)?;
        let (pipeline, layout, set) = (self.pipeline, self.layout, self.shared.set);
        let counts = self.shared.sample_counts.as_ref();
        let pending = single_pass_frame(ctx, &mut self.queries, &self.target, &self.readback, counts, name, |cmd| {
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
        let sample_counts = self
            .shared
            .sample_counts
            .as_ref()
            .map(|b| b.mapped().chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect());
        Ok(super::FrameResult { image, passes, cpu_submit_ms, sample_counts })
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

pub use crate::vk::memory::{buffer_barrier, record_host_read};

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
