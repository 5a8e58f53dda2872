//! The descriptor set every builder binds the same way (set 0, src/render/bindings.rs): the
//! frame parameters, the volume texture, the classification's tables, the effect parameters
//! and textures, TF skipping's distance map and the sample counters; and the resources it
//! plans for `voltex check`. The builders own their pipelines, passes and targets.

use super::uniforms::{FrameConstants, Params};
use super::volume_textures::VolumeTextures;
use super::{bindings, Resource};
use crate::classify::tf::TF_SIZE;
use crate::scene::effects::{self, texture as effect_texture};
use crate::scene::{Classification, MultiIsoLookup, Prepared, Scene};
use crate::vk::{Buffer, Context, Destroy, Image, VkError};
use crate::volume::texture::{self, Precision};
use ash::vk;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// The 256-entry transfer function: non-associated RGBA in float32.
pub const TF_FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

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

/// The gradient texture of `gradient_storage = "separate"`: RGBA at `gradient_precision`.
fn gradient_resource(p: Precision, extent: [u32; 3]) -> Resource {
    image_resource("gradient", vk::ImageType::TYPE_3D, volume_format(p, true), extent)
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
    let mut specs = match scene.classification {
        // MIP / MinIP colour the extremum with the same 1D TF.
        Classification::Post | Classification::Mip | Classification::Minip => {
            vec![t(
                "transfer function",
                bindings::TABLE,
                vk::ImageType::TYPE_1D,
                TF_FORMAT,
                [n, 1, 1],
                vk::Filter::LINEAR,
            )]
        }
        Classification::Pre => {
            let n = scene.preint_size;
            let mut v = vec![t(
                "pre-integration table",
                bindings::TABLE,
                vk::ImageType::TYPE_2D,
                vk::Format::R32G32B32A32_SFLOAT,
                [n, n, 1],
                vk::Filter::LINEAR,
            )];
            if scene.preint_weighted() {
                v.push(t(
                    "pre-integration weights",
                    bindings::ISO_COLOR,
                    vk::ImageType::TYPE_2D,
                    vk::Format::R32_SFLOAT,
                    [n, n, 1],
                    vk::Filter::LINEAR,
                ));
            }
            v
        }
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
        Classification::Iso => vec![],
    };
    // Distance-field leaping (an iso-surface, or a post-classified effect density).
    if scene.accel.leaping == crate::scene::Leaping::Distance {
        // In the volume texture's axis order (`volume_layout`; lib/leap.glsl leap_distance).
        // One texel a leap cell (`accel.leap_cell` voxels a side).
        let cell = scene.accel.leap_cell as usize;
        let [x, y, z] = scene.encoding().axes.extent(texture::cell_grid(scene.dataset.dims(), cell));
        specs.push(t(
            "leap distance",
            bindings::LEAP_DISTANCE,
            vk::ImageType::TYPE_3D,
            // Rounded down to halves (Prepared::leap_distance): half the texels' bytes.
            vk::Format::R16_SFLOAT,
            [x as u32, y as u32, z as u32],
            // Read by texelFetch at the nearest voxel (lib/leap.glsl leap_distance).
            vk::Filter::NEAREST,
        ));
        if scene.accel.leap_lut {
            let n = crate::scene::LEAP_LUT_SIZE as u32;
            specs.push(t(
                "leap table",
                bindings::LEAP_LUT,
                vk::ImageType::TYPE_1D,
                vk::Format::R32_SFLOAT,
                [n, 1, 1],
                vk::Filter::NEAREST,
            ));
        }
    }
    specs
}

fn table_texels(name: &str, scene: &Scene, prep: &Prepared) -> Vec<u8> {
    let axes = scene.encoding().axes;
    match name {
        "transfer function" => prep.tf.texels(),
        "pre-integration table" => prep.preint.as_ref().expect("Prepared builds it for pre").texels(),
        "pre-integration weights" => prep
            .preint_weights
            .as_ref()
            .expect("Prepared builds them for weighted lighting")
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect(),
        "iso weight table" => prep.iso_tables.as_ref().expect("Prepared builds it for table multi-iso").weight_texels(),
        "iso colour table" => prep.iso_tables.as_ref().expect("Prepared builds it for table multi-iso").color_texels(),
        "leap table" => prep
            .leap_lut
            .as_ref()
            .expect("Prepared builds it for leap_lut")
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect(),
        "leap distance" => crate::volume::texture::pack_cells_f16(
            prep.leap_distance.as_ref().expect("Prepared builds it for leaping"),
            prep.field.dims,
            scene.accel.leap_cell as usize,
            axes,
        ),
        other => unreachable!("no texels for table {other}"),
    }
}

/// The shared resources of a scene, as `voltex check` lists them (in creation order).
pub fn planned_resources(scene: &Scene) -> Vec<Resource> {
    let enc = scene.encoding();
    let [nx, ny, nz] = enc.axes.extent(scene.dataset.dims());
    let mut out = vec![image_resource(
        "volume",
        vk::ImageType::TYPE_3D,
        volume_format(enc.precision, enc.gradient),
        [nx as u32, ny as u32, nz as u32],
    )];
    if scene.gradient_separate() {
        out.push(gradient_resource(scene.gradient_texture_precision(), [nx as u32, ny as u32, nz as u32]));
    }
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
/// `bindings::FIRST_EFFECT_TEXTURE` (effect after effect, as the generated GLSL declares
/// them from the variant's define: the same names and dimensions; the extents may follow
/// the effect's other values, such as an image file's size).
pub fn effect_textures(scene: &Scene) -> Vec<effects::TextureDecl> {
    effects::active(scene).iter().flat_map(|a| a.textures()).collect()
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

/// Whether the counter also counts the rays' look-ups of an acceleration map (glsl/lib/count.glsl
/// SAMPLE_LOOKUPS): a counting scene that skips empty space or leaps.
pub fn counts_lookups(scene: &Scene) -> bool {
    scene.count_samples
        && (scene.accel.skipping == crate::scene::Skipping::Tf
            || scene.accel.leaping == crate::scene::Leaping::Distance)
}

/// The counter's u32 words a pixel (glsl/lib/count.glsl): the ray's samples, then, a frame's
/// worth later, the most that any ray of its SIMD group (subgroup) took, which the group paid
/// for; where it counts look-ups, the ray's look-ups and its group's most after them.
pub fn count_words(scene: &Scene) -> u64 {
    if counts_lookups(scene) {
        4
    } else {
        2
    }
}

fn sample_count_bytes(scene: &Scene) -> u64 {
    count_words(scene) * 4 * scene.width() as u64 * scene.height() as u64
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
    /// The volume and the separate gradient, perhaps another renderer's too.
    textures: Arc<VolumeTextures>,
    volume_sampler: vk::Sampler,
    gradient_sampler: Option<vk::Sampler>,
    tables: Vec<Table>,
    /// How many of `tables` are the classification's (`table_specs`), which come first.
    spec_tables: usize,
    ubo: Buffer,
    effect_ubo: Option<Buffer>,
    /// The opacity-correction ratio the tables were built for.
    table_ratio: f64,
    /// `shininess_whole` of the scene built for.
    shininess_whole: u32,
    box_half: [f64; 3],
    reference_step: f64,
    /// Leaping: safety margin, one voxel (world units), rule (0: Eq 3.3, 1: Eq 3.4).
    leap: [f32; 4],
    vol_dims: [f32; 4],
    /// TF skipping: the distance map (its texture at binding 6) and its build times.
    pub skip: Option<super::skip::SkipMap>,
    /// Samples per ray (binding 7), host-visible, cleared every frame.
    pub sample_counts: Option<Buffer>,
    /// Whether the counter also records the SIMD groups' counts (the buffer's second half):
    /// where the device has subgroup arithmetic in fragment shaders.
    sample_groups: bool,
    /// What was created, in order.
    pub resources: Vec<Resource>,
}

/// The specular exponent compiled into the pipelines (fragment specialisation constant 1,
/// glsl/lib/lighting.glsl): `shininess` where it is a whole number in 1..=1024, which
/// exponentiation by squaring evaluates in a few multiplications where pow costs two
/// polynomial approximations a sample on llvmpipe; 0 otherwise (pow with the uniform).
pub fn shininess_whole(shininess: f64) -> u32 {
    if shininess.fract() == 0.0 && (1.0..=1024.0).contains(&shininess) {
        shininess as u32
    } else {
        0
    }
}

/// Whether a change of the specular exponent from `from` to `to` wants pipelines of its own:
/// yes unless both are fractional (a renderer with a compiled exponent refuses another one,
/// and one with pow takes a whole exponent only at pow's cost).
pub fn shininess_needs_new_pipelines(from: f64, to: f64) -> bool {
    from != to && (shininess_whole(from) != 0 || shininess_whole(to) != 0)
}

impl Shared {
    pub fn new(
        ctx: &Context,
        shaders: &crate::vk::ShaderCompiler,
        scene: &Scene,
        prep: &Prepared,
        share: Option<&Arc<VolumeTextures>>,
    ) -> Result<Self, VkError> {
        let mut resources = Vec::new();
        // The volume texture (the thesis layout, gradient RGB + scalar A, or scalar only) and
        // the separate gradient: another renderer's where they are what this scene needs of
        // `prep` (src/render/volume_textures.rs), else uploaded now.
        let textures = ctx.guard(match share.filter(|t| t.serve(scene, prep)) {
            Some(t) => Arc::clone(t),
            None => Arc::new(VolumeTextures::new(ctx, scene, prep)?),
        });
        resources.push(Resource::image("volume", &textures.volume));
        if let Some(g) = &textures.gradient {
            resources.push(Resource::image("gradient", g));
        }
        let volume_sampler = ctx.guard(sampler(ctx, vk::Filter::LINEAR)?);
        let gradient_sampler =
            ctx.guard(if textures.gradient.is_some() { Some(sampler(ctx, vk::Filter::LINEAR)?) } else { None });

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
            img.upload(ctx, &table_texels(spec.name, scene, prep))?;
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
            let bytes = sample_count_bytes(scene);
            if bytes > ctx.limits.max_storage_buffer_range as u64 {
                return Err(VkError::Setup(format!(
                    "count_samples at {}x{} needs a {bytes}-byte storage buffer, more than {}'s \
                     maxStorageBufferRange ({}): count at a smaller viewport",
                    scene.width(),
                    scene.height(),
                    ctx.info.name,
                    ctx.limits.max_storage_buffer_range
                )));
            }
            let b = Buffer::new(
                ctx,
                "sample counts",
                bytes,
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
        let sampled = tables.iter().map(|t| t.binding).chain(textures.gradient.as_ref().map(|_| bindings::GRADIENT));
        for binding in sampled {
            bindings.push(
                stage(vk::ShaderStageFlags::FRAGMENT)
                    .binding(binding)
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

        // TF skipping's distance map: a texture the ray caster reads by texelFetch.
        if skip.is_some() {
            bindings.push(
                stage(vk::ShaderStageFlags::FRAGMENT)
                    .binding(bindings::SKIP_DISTANCE)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
            );
        }
        let storage: Vec<(u32, &Buffer)> =
            sample_counts.as_ref().map(|b| (bindings::SAMPLE_COUNTS, b)).into_iter().collect();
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
                    descriptor_count: 1
                        + tables.len() as u32
                        + textures.gradient.is_some() as u32
                        + skip.is_some() as u32,
                },
                vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: 1 },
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
            let vol_info = image_info(*volume_sampler, textures.volume.view);
            let table_infos: Vec<_> = tables
                .iter()
                .map(|t| (t.binding, image_info(t.sampler, t.image.view)))
                .chain(
                    textures
                        .gradient
                        .as_ref()
                        .zip(*gradient_sampler)
                        .map(|(g, s)| (bindings::GRADIENT, image_info(s, g.view))),
                )
                .collect();
            let skip_info = skip.as_ref().map(|s| image_info(s.sampler, s.texture.view));
            let effect_info =
                effect_ubo.as_ref().map(|b| [vk::DescriptorBufferInfo { buffer: b.raw, offset: 0, range: b.size }]);
            let write =
                |binding, ty| vk::WriteDescriptorSet::default().dst_set(set).dst_binding(binding).descriptor_type(ty);
            let mut writes = vec![
                write(bindings::PARAMS, vk::DescriptorType::UNIFORM_BUFFER).buffer_info(&ubo_info),
                write(bindings::VOLUME, vk::DescriptorType::COMBINED_IMAGE_SAMPLER).image_info(&vol_info),
            ];
            for (binding, info) in &table_infos {
                writes.push(write(*binding, vk::DescriptorType::COMBINED_IMAGE_SAMPLER).image_info(info));
            }
            if let Some(info) = &effect_info {
                writes.push(write(bindings::EFFECT_PARAMS, vk::DescriptorType::UNIFORM_BUFFER).buffer_info(info));
            }
            if let Some(info) = &skip_info {
                writes
                    .push(write(bindings::SKIP_DISTANCE, vk::DescriptorType::COMBINED_IMAGE_SAMPLER).image_info(info));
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
            sample_groups: sample_counts.is_some() && ctx.has_fragment_subgroup_max,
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
            textures: textures.into_inner(),
            volume_sampler: volume_sampler.into_inner(),
            gradient_sampler: gradient_sampler.into_inner(),
            spec_tables: table_specs(scene).len(),
            tables: tables.into_inner(),
            ubo: ubo.into_inner(),
            effect_ubo: effect_ubo.into_inner(),
            table_ratio: scene.step() / prep.field.reference_step(),
            shininess_whole: shininess_whole(scene.light.shininess),
            box_half: e.map(|v| v * 0.5),
            reference_step: prep.field.reference_step(),
            resources,
        })
    }

    /// Whether the sample counter records the SIMD groups' counts too (glsl/lib/count.glsl
    /// SAMPLE_GROUPS).
    pub fn sample_groups(&self) -> bool {
        self.sample_groups
    }

    /// The volume's textures, for another renderer of the same prepared volume to share
    /// (`Renderer::new_sharing`).
    pub fn volume_textures(&self) -> &Arc<VolumeTextures> {
        &self.textures
    }

    /// Whether the step is the reference step, so that Eq 2.20 is the identity.
    pub fn opacity_identity(&self) -> bool {
        (self.table_ratio - 1.0).abs() < 1e-9
    }

    /// The specular exponent the pipelines compile in (glsl/lib/lighting.glsl
    /// `specular_power`), or 0 where they read it as a uniform.
    pub fn shininess_whole(&self) -> u32 {
        self.shininess_whole
    }

    pub fn box_half(&self) -> [f64; 3] {
        self.box_half
    }

    /// Re-upload the tables built from the TF (the TF itself, the pre-integration table and
    /// weights) from `prep`, into the images made for `scene`'s classification (same sizes):
    /// no new image, descriptor or pipeline. TF skipping's distance map is built again by its
    /// compute passes (the pipeline and the field's ranges kept from the build), into its own
    /// buffer and texture.
    pub fn update_tf(&mut self, ctx: &Context, scene: &Scene, prep: &Prepared) -> Result<(), VkError> {
        // TF skipping's distance map depends on the TF: its passes again, into its buffer
        // and texture.
        if let Some(skip) = self.skip.as_mut() {
            skip.rebuild(ctx, scene, prep)?;
        }
        // The classification's tables come first; the effects' textures and the gradient
        // texture follow them and do not depend on the TF.
        let specs = table_specs(scene);
        if specs.len() != self.spec_tables {
            return Err(VkError::Setup("the scene's tables changed: build a new renderer".into()));
        }
        for (spec, table) in specs.iter().zip(&self.tables) {
            if matches!(spec.name, "transfer function" | "pre-integration table" | "pre-integration weights") {
                table.image.upload(ctx, &table_texels(spec.name, scene, prep))?;
            }
        }
        Ok(())
    }

    /// Write this frame's parameters. Refuses a step ratio the tables were not built for, and
    /// a specular exponent other than the one compiled into the pipelines.
    pub fn update(&mut self, scene: &Scene) -> Result<(), VkError> {
        if self.shininess_whole != 0 && scene.light.shininess != self.shininess_whole as f64 {
            return Err(VkError::Setup(format!(
                "light.shininess changed from the scene the pipelines were built for ({} -> {}): build a new renderer",
                self.shininess_whole, scene.light.shininess
            )));
        }
        let ratio = scene.step() / self.reference_step;
        if !self.tables.is_empty() && (ratio - self.table_ratio).abs() > 1e-12 * ratio {
            return Err(VkError::Setup(format!(
                "samples changed from the scene the tables were built for (step ratio {} -> {ratio}): build a new renderer",
                self.table_ratio
            )));
        }
        let skip = match &self.skip {
            Some(m) => [m.grid[0] as f32, m.grid[1] as f32, m.grid[2] as f32, m.block as f32],
            None => [0.0; 4],
        };
        let constants = FrameConstants {
            box_half: self.box_half,
            reference_step: self.reference_step,
            leap: self.leap,
            vol_dims: self.vol_dims,
            skip,
        };
        self.ubo.write(Params::fill(scene, &constants).as_bytes());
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
        self.gradient_sampler.destroy(ctx);
        self.tables.destroy(ctx);
        // The last renderer holding the volume's textures releases them.
        self.textures.destroy(ctx);
        self.ubo.destroy(ctx);
        self.skip.destroy(ctx);
        self.sample_counts.destroy(ctx);
        self.effect_ubo.destroy(ctx);
    }
}
