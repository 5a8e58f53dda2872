//! TF-driven empty-space skipping: the compute passes of glsl/skip.comp over the CPU block
//! grid of scalar ranges (src/volume/blocks.rs). Pass 0 marks the blocks the classification
//! can make visible, passes 1-3 build their Chebyshev distance map separably into a storage
//! buffer (pass 3 writing, above an occupied block's distance 0, which of its half-edge
//! sub-blocks may contribute, from the sub-blocks' own ranges), which is then copied into a
//! 3D R32_UINT texture that the ray caster reads with texelFetch (glsl/lib/skip.glsl): on
//! lavapipe a storage-buffer read at a per-lane index cost
//! a quarter of a skipping frame, a texel fetch a small part of that
//! (assets/evidence/where-the-time-goes.md, section 11). Built with the renderer, and again
//! into the same buffer and texture when the TF alone changes (`SkipMap::rebuild`, the demo's
//! TF editor); the build is timed with timestamps.

use super::Resource;
use crate::scene::{Classification, Prepared, Scene};
use crate::vk::memory::record_host_read;
use crate::vk::{Buffer, Context, Destroy, Image, ShaderCompiler, Stage, Variant, VkError};
use ash::vk;
use gpu_allocator::MemoryLocation;

/// The distance a block with no occupied block in reach holds (glsl/skip.comp `CAP`).
pub const CAP: u32 = 255;
pub use crate::volume::blocks::{DISTANCE_BITS, SUB_SHIFT};

/// What the build made and how long it took.
pub struct SkipMap {
    /// Chebyshev distances in blocks, x fastest, as the passes wrote them; an occupied
    /// block's entry holds its sub-block mask above `DISTANCE_BITS`.
    pub distances: Buffer,
    /// The same distances in a 3D R32_UINT texture of the grid's size, which the ray caster
    /// reads (binding 6 of the shared set, with `sampler`).
    pub texture: Image,
    pub sampler: vk::Sampler,
    pub grid: [u32; 3],
    pub block: u32,
    /// The same distances, read back once after the build (reports and tests).
    pub host: Vec<u32>,
    /// GPU time of the four passes, from timestamps (the copies after them, into the
    /// readback and the texture, are not in it; `build_cpu_ms` covers them).
    pub build_gpu_ms: f64,
    /// CPU time from submit to fence for the build.
    pub build_cpu_ms: f64,
    /// What the passes read and run, made with the map and kept for `rebuild`.
    passes: Passes,
}

/// The compute passes' inputs, temporaries and pipeline. The block and sub-block ranges
/// depend on the field alone, so a TF edit rewrites only the TF's next-visible table: on
/// SphereDist 512^3 an edit that uploaded them again (150 MB into fresh memory) and made the
/// pipeline again took 500-535 ms, one that does not 211-342 ms
/// (assets/evidence/where-the-time-goes.md, section 18). Held while the map lives: 1.25 bytes
/// a voxel at blocks of 4.
struct Passes {
    ranges: Buffer,
    sub_ranges: Buffer,
    next_visible: Buffer,
    scratch: Buffer,
    readback: Buffer,
    set_layout: vk::DescriptorSetLayout,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
    pool: vk::DescriptorPool,
    /// Set 0 reads `distances` and writes `scratch`; set 1 the other way round.
    sets: [vk::DescriptorSet; 2],
    timestamps: vk::QueryPool,
}

impl Destroy for Passes {
    fn destroy(self, ctx: &Context) {
        // The sets go with their pool.
        self.timestamps.destroy(ctx);
        self.pool.destroy(ctx);
        self.pipeline.destroy(ctx);
        self.layout.destroy(ctx);
        self.set_layout.destroy(ctx);
        self.readback.destroy(ctx);
        self.scratch.destroy(ctx);
        self.next_visible.destroy(ctx);
        self.sub_ranges.destroy(ctx);
        self.ranges.destroy(ctx);
    }
}

impl SkipMap {
    pub fn occupied(&self) -> usize {
        self.host.iter().filter(|&&d| d & DISTANCE_BITS == 0).count()
    }
}

impl Destroy for SkipMap {
    fn destroy(self, ctx: &Context) {
        self.passes.destroy(ctx);
        self.sampler.destroy(ctx);
        self.texture.destroy(ctx);
        self.distances.destroy(ctx);
    }
}

/// The push constants of glsl/skip.comp.
#[repr(C)]
#[derive(Clone, Copy, Default)]
struct Push {
    grid: [u32; 4],
    rule: [f32; 4],
    isos: [[f32; 4]; 2],
    sub: [u32; 4],
}

/// The emptiness rule for a scene: (rule, scalar margin). The margin covers 8-bit texel
/// quantisation and filtering (one TF entry, 1/255) and, for pre-integration, the table's
/// bilinear footprint (one table cell).
pub fn rule(scene: &Scene) -> (u32, f32) {
    let quantum = 1.0 / 255.0;
    match scene.classification {
        Classification::Post => (0, quantum),
        Classification::Pre => (0, quantum.max(1.0 / (scene.preint_size as f32 - 1.0))),
        Classification::Iso => (1, quantum),
        Classification::MultiIso => (2, quantum),
        // MIP / MinIP: no block is empty for every ray; the map holds each block's maximum
        // (minimum) widened by the margin, and a ray skips a block that cannot beat its
        // running extremum (glsl/lib/skip.glsl `skip_extremum`).
        Classification::Mip => (3, quantum),
        Classification::Minip => (4, quantum),
    }
}

/// The block extrema a MIP / MinIP map holds (CPU twin of glsl/skip.comp's rules 3 and 4):
/// each block's maximum plus the margin (MIP) or minimum less it (MinIP), in float32.
pub fn extrema(scene: &Scene, prep: &Prepared) -> Vec<f32> {
    let grid = prep.blocks.as_ref().expect("Prepared builds the block grid for skipping");
    let (_, margin) = rule(scene);
    let min = scene.classification == Classification::Minip;
    grid.ranges.iter().map(|r| if min { r[0] - margin } else { r[1] + margin }).collect()
}

/// The CPU twin of glsl/skip.comp's pass 0, in the shader's float32 arithmetic: which
/// blocks may contribute.
pub fn occupancy(scene: &Scene, prep: &Prepared) -> Vec<bool> {
    let grid = prep.blocks.as_ref().expect("Prepared builds the block grid for skipping");
    let occupied = occupied_rule(scene, prep);
    grid.ranges.iter().map(occupied).collect()
}

/// The CPU twin of glsl/skip.comp's `sub_mask`: for each block, which of its eight sub-blocks
/// may contribute (bit x + 2y + 4z), all eight where the block has no sub-blocks (an odd
/// edge, or 2) or a sub-block lies outside the volume. Only an occupied block's entry carries it.
pub fn sub_masks(scene: &Scene, prep: &Prepared) -> Vec<u32> {
    let grid = prep.blocks.as_ref().expect("Prepared builds the block grid for skipping");
    let Some(sub) = &grid.sub else { return vec![0xff; grid.len()] };
    let occupied = occupied_rule(scene, prep);
    let [gx, gy, gz] = grid.dims;
    let [sx, sy, sz] = sub.dims;
    let mut masks = Vec::with_capacity(grid.len());
    for z in 0..gz {
        for y in 0..gy {
            for x in 0..gx {
                let mut mask = 0;
                for k in 0..8 {
                    let q = [2 * x + (k & 1), 2 * y + ((k >> 1) & 1), 2 * z + (k >> 2)];
                    if q[0] >= sx || q[1] >= sy || q[2] >= sz || occupied(&sub.ranges[q[0] + sx * (q[1] + sy * q[2])]) {
                        mask |= 1 << k;
                    }
                }
                masks.push(mask);
            }
        }
    }
    masks
}

/// For each of the TF's 256 entries k, the first entry j >= k whose opacity is above 0, or
/// 256 (glsl/skip.comp's `tf_next`): a range of entries a ..= b holds a visible one exactly
/// when next[a] <= b.
pub fn next_visible(entries: &[[f32; 4]]) -> Vec<u32> {
    let mut next = vec![256u32; entries.len()];
    let mut first = 256u32;
    for k in (0..entries.len()).rev() {
        if entries[k][3] > 0.0 {
            first = k as u32;
        }
        next[k] = first;
    }
    next
}

/// The twin of glsl/skip.comp's `occupied`, written as a scan of the TF's entries where the
/// shader reads `next_visible`: whether a block of this scalar range may contribute.
fn occupied_rule<'a>(scene: &'a Scene, prep: &'a Prepared) -> impl Fn(&[f32; 2]) -> bool + 'a {
    let (code, margin) = rule(scene);
    let isos: Vec<f32> = scene.sorted_isos().iter().take(8).map(|s| s.value as f32).collect();
    move |r| {
        let (lo, hi) = (r[0] - margin, r[1] + margin);
        match code {
            0 => {
                let a = ((lo * 255.0).floor() as i32).clamp(0, 255) as usize;
                let b = ((hi * 255.0).ceil() as i32).clamp(0, 255) as usize;
                prep.tf.entries[a..=b].iter().any(|e| e[3] > 0.0)
            }
            1 => hi >= scene.iso as f32,
            // Projections: whether a block is skipped depends on the ray (`extrema`).
            3 | 4 => true,
            _ => isos.iter().any(|&v| v >= lo && v <= hi),
        }
    }
}

/// The map's texel format: one distance (or a projection's extremum, as float bits) a block.
pub const FORMAT: vk::Format = vk::Format::R32_UINT;

pub fn resources(scene: &Scene) -> Vec<Resource> {
    let block = scene.accel.skip_block as usize;
    let [x, y, z] = scene.dataset.dims().map(|n| n.div_ceil(block) as u32);
    let cells = x as u64 * y as u64 * z as u64;
    // The half-edge sub-blocks (src/volume/blocks.rs), else the one-cell stand-in.
    let sub_cells = if crate::volume::blocks::has_sub_blocks(block) {
        scene.dataset.dims().iter().map(|&n| n.div_ceil(block / 2) as u64).product()
    } else {
        1
    };
    let mut out = vec![
        Resource::buffer("skip distances (storage)", 4 * cells),
        super::shared::image_resource("skip distances", vk::ImageType::TYPE_3D, FORMAT, [x, y, z]),
    ];
    out.extend(passes_resources(cells, sub_cells));
    out
}

/// The buffers `Passes` holds for a grid of `cells` blocks and `sub_cells` sub-blocks, as
/// `passes` makes them.
fn passes_resources(cells: u64, sub_cells: u64) -> Vec<Resource> {
    vec![
        Resource::buffer("skip ranges (storage)", 8 * cells),
        Resource::buffer("skip sub-block ranges (storage)", 8 * sub_cells),
        Resource::buffer("skip tf next visible (storage)", 4 * 256),
        Resource::buffer("skip scratch (storage)", 4 * cells),
        Resource::buffer("skip readback", 4 * cells),
    ]
}

pub fn build(
    ctx: &Context,
    shaders: &ShaderCompiler,
    scene: &Scene,
    prep: &Prepared,
    resources: &mut Vec<Resource>,
) -> Result<SkipMap, VkError> {
    let grid = prep.blocks.as_ref().expect("Prepared builds the block grid for skipping");
    let cells = grid.len() as u64;
    let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC;
    // Guarded: destroyed on an error of the passes.
    let distances = ctx.guard(Buffer::new(ctx, "skip distances", 4 * cells, usage, MemoryLocation::GpuOnly)?);
    resources.push(Resource::buffer("skip distances (storage)", distances.size));
    let [gx, gy, gz] = grid.dims.map(|v| v as u32);
    let texture = ctx.guard(Image::new(
        ctx,
        "skip distances",
        vk::ImageType::TYPE_3D,
        FORMAT,
        vk::Extent3D { width: gx, height: gy, depth: gz },
        vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
    )?);
    resources.push(Resource::image("skip distances", &texture));
    // Read by texelFetch only; an integer texture is never filtered.
    let sampler = ctx.guard(super::shared::sampler(ctx, vk::Filter::NEAREST)?);
    let mut passes = ctx.guard(passes(ctx, shaders, prep, &distances)?);
    resources.extend(passes_resources(cells, passes.sub_ranges.size / 8));
    let (build_gpu_ms, build_cpu_ms, host) = run(ctx, &mut passes, scene, prep, &distances, &texture)?;
    Ok(SkipMap {
        distances: distances.into_inner(),
        texture: texture.into_inner(),
        sampler: sampler.into_inner(),
        grid: [gx, gy, gz],
        block: grid.block as u32,
        host,
        build_gpu_ms,
        build_cpu_ms,
        passes: passes.into_inner(),
    })
}

impl SkipMap {
    /// The map again for a new TF (`Prepared::with_tf`), into the same buffer and texture, so that the
    /// descriptor sets that bind it stay valid: what a TF edit in the demo does. The passes'
    /// pipeline and the field's ranges are those of the build. The caller has waited for the
    /// frames that read it.
    pub fn rebuild(&mut self, ctx: &Context, scene: &Scene, prep: &Prepared) -> Result<(), VkError> {
        let (gpu_ms, cpu_ms, host) = run(ctx, &mut self.passes, scene, prep, &self.distances, &self.texture)?;
        (self.build_gpu_ms, self.build_cpu_ms, self.host) = (gpu_ms, cpu_ms, host);
        Ok(())
    }
}

/// The passes' buffers (the field's block and sub-block ranges written once), pipeline and
/// descriptor sets, for a map written into `distances`.
fn passes(ctx: &Context, shaders: &ShaderCompiler, prep: &Prepared, distances: &Buffer) -> Result<Passes, VkError> {
    let grid = prep.blocks.as_ref().expect("Prepared builds the block grid for skipping");
    let cells = grid.len() as u64;
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    // Every object is guarded until `Passes` owns it: an error on the way releases them.
    let buffer = |name, size, usage, location| Buffer::new(ctx, name, size, usage, location).map(|b| ctx.guard(b));
    let mut ranges = buffer("skip ranges", 8 * cells, storage, MemoryLocation::CpuToGpu)?;
    ranges.write(&grid.ranges.iter().flatten().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>());
    // The sub-blocks' ranges; where there are none the shader reads nothing from them, and a
    // one-cell buffer stands in.
    let sub_cells = grid.sub.as_ref().map_or(1, |s| s.ranges.len() as u64);
    let mut sub_ranges = buffer("skip sub-block ranges", 8 * sub_cells, storage, MemoryLocation::CpuToGpu)?;
    if let Some(sub) = &grid.sub {
        sub_ranges.write(&sub.ranges.iter().flatten().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>());
    }
    let next_visible = buffer("skip tf next visible", 4 * 256, storage, MemoryLocation::CpuToGpu)?;
    let scratch = buffer("skip scratch", 4 * cells, storage, MemoryLocation::GpuOnly)?;
    let readback = buffer("skip readback", 4 * cells, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu)?;
    let module = ctx.guard(shaders.module(&ctx.device, &Variant::new("skip.comp", Stage::Compute))?);
    // SAFETY: every handle below is created on `ctx.device` and guarded until `Passes` owns
    // it (the module until the pipeline is made); the create infos outlive their calls.
    unsafe {
        let binding = |b| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(b)
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::COMPUTE)
        };
        let bindings = [binding(0), binding(1), binding(2), binding(3), binding(4)];
        let set_layout =
            ctx.guard(ctx.device.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings),
                None,
            )?);
        let ranges_push = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::COMPUTE,
            offset: 0,
            size: std::mem::size_of::<Push>() as u32,
        }];
        let layouts = [*set_layout];
        let layout = ctx.guard(ctx.device.create_pipeline_layout(
            &vk::PipelineLayoutCreateInfo::default().set_layouts(&layouts).push_constant_ranges(&ranges_push),
            None,
        )?);
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(*module)
            .name(c"main");
        let pipeline = ctx.guard(
            ctx.device
                .create_compute_pipelines(
                    vk::PipelineCache::null(),
                    &[vk::ComputePipelineCreateInfo::default().stage(stage).layout(*layout)],
                    None,
                )
                .map_err(|(_, e)| VkError::Api(e))?[0],
        );
        let sizes = [vk::DescriptorPoolSize { ty: vk::DescriptorType::STORAGE_BUFFER, descriptor_count: 10 }];
        let pool =
            ctx.guard(ctx.device.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default().max_sets(2).pool_sizes(&sizes),
                None,
            )?);
        let both = [*set_layout, *set_layout];
        let sets = ctx.device.allocate_descriptor_sets(
            &vk::DescriptorSetAllocateInfo::default().descriptor_pool(*pool).set_layouts(&both),
        )?;
        // Set 0 reads `distances` and writes `scratch`; set 1 the other way round. Passes
        // 0-3 alternate them, so pass 3 writes `distances`.
        let info = |b: &Buffer| [vk::DescriptorBufferInfo { buffer: b.raw, offset: 0, range: vk::WHOLE_SIZE }];
        let (ri, ai, di, si) = (info(&ranges), info(&next_visible), info(distances), info(&scratch));
        let ui = info(&sub_ranges);
        let mut writes = Vec::new();
        for (set, src, dst) in [(sets[0], &di, &si), (sets[1], &si, &di)] {
            for (b, i) in [(0, &ri), (1, &ai), (2, src), (3, dst), (4, &ui)] {
                writes.push(
                    vk::WriteDescriptorSet::default()
                        .dst_set(set)
                        .dst_binding(b)
                        .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                        .buffer_info(i),
                );
            }
        }
        ctx.device.update_descriptor_sets(&writes, &[]);
        let timestamps = ctx.guard(ctx.device.create_query_pool(
            &vk::QueryPoolCreateInfo::default().query_type(vk::QueryType::TIMESTAMP).query_count(2),
            None,
        )?);
        Ok(Passes {
            ranges: ranges.into_inner(),
            sub_ranges: sub_ranges.into_inner(),
            next_visible: next_visible.into_inner(),
            scratch: scratch.into_inner(),
            readback: readback.into_inner(),
            set_layout: set_layout.into_inner(),
            layout: layout.into_inner(),
            pipeline: pipeline.into_inner(),
            pool: pool.into_inner(),
            sets: [sets[0], sets[1]],
            timestamps: timestamps.into_inner(),
        })
    }
}

/// The passes of glsl/skip.comp over the block grid for the scene's TF and rule, into
/// `distances`, copied into `texture` (left in SHADER_READ_ONLY_OPTIMAL): (GPU ms, CPU ms,
/// the distances read back). Only the TF's next-visible table is written here.
fn run(
    ctx: &Context,
    passes: &mut Passes,
    scene: &Scene,
    prep: &Prepared,
    distances: &Buffer,
    texture: &Image,
) -> Result<(f64, f64, Vec<u32>), VkError> {
    let grid = prep.blocks.as_ref().expect("Prepared builds the block grid for skipping");
    let [gx, gy, gz] = grid.dims.map(|v| v as u32);
    let cells = grid.len() as u64;
    // The TF's table: the buffer is host-visible and no submission reads it now (the caller
    // waited for the frames, and the last build was waited for).
    passes
        .next_visible
        .write(&next_visible(&prep.tf.entries).iter().flat_map(|k| k.to_le_bytes()).collect::<Vec<u8>>());
    let (code, margin) = rule(scene);
    let isos = scene.sorted_isos();
    let mut push = Push {
        grid: [gx, gy, gz, 0],
        rule: [code as f32, margin, scene.iso as f32, isos.len().min(8) as f32],
        isos: [[0.0; 4]; 2],
        sub: grid.sub.as_ref().map_or([0; 4], |s| [s.dims[0] as u32, s.dims[1] as u32, s.dims[2] as u32, 1]),
    };
    for (k, s) in isos.iter().take(8).enumerate() {
        push.isos[k / 4][k % 4] = s.value as f32;
    }
    let (timestamps, pipeline, layout, sets, readback) =
        (passes.timestamps, passes.pipeline, passes.layout, passes.sets, &passes.readback);
    // SAFETY: the handles are the map's (or its build's guard's), alive while it is; the
    // submission is waited for.
    unsafe {
        let cpu_ms = ctx.submit_and_wait(|cmd| {
            let d = &ctx.device;
            d.cmd_reset_query_pool(cmd, timestamps, 0, 2);
            d.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::TOP_OF_PIPE, timestamps, 0);
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, pipeline);
            let groups = (gx * gy * gz).div_ceil(64);
            // A projection's map is pass 0 alone (the block extrema), written straight
            // into `distances` through set 1.
            let order: &[u32] = if code >= 3 { &[0] } else { &[0, 1, 2, 3] };
            for &pass in order {
                let set = sets[((pass + (code >= 3) as u32) % 2) as usize];
                d.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::COMPUTE, layout, 0, &[set], &[]);
                let p = Push { grid: [gx, gy, gz, pass], ..push };
                let bytes = std::slice::from_raw_parts(&p as *const Push as *const u8, std::mem::size_of::<Push>());
                d.cmd_push_constants(cmd, layout, vk::ShaderStageFlags::COMPUTE, 0, bytes);
                d.cmd_dispatch(cmd, groups, 1, 1);
                // Each pass reads what the previous one wrote.
                let m = [vk::MemoryBarrier2::default()
                    .src_stage_mask(vk::PipelineStageFlags2::COMPUTE_SHADER)
                    .src_access_mask(vk::AccessFlags2::SHADER_STORAGE_WRITE)
                    .dst_stage_mask(
                        vk::PipelineStageFlags2::COMPUTE_SHADER
                            | vk::PipelineStageFlags2::FRAGMENT_SHADER
                            | vk::PipelineStageFlags2::COPY,
                    )
                    .dst_access_mask(vk::AccessFlags2::SHADER_STORAGE_READ | vk::AccessFlags2::TRANSFER_READ)];
                d.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().memory_barriers(&m));
            }
            d.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::ALL_COMMANDS, timestamps, 1);
            d.cmd_copy_buffer(
                cmd,
                distances.raw,
                readback.raw,
                &[vk::BufferCopy { src_offset: 0, dst_offset: 0, size: 4 * cells }],
            );
            record_host_read(ctx, cmd, readback);
            // The ray caster's copy: the texture's old contents (a rebuild's) are discarded.
            texture.record_copy_from(ctx, cmd, distances.raw);
        })?;
        let mut ts = [0u64; 2];
        ctx.device.get_query_pool_results(
            timestamps,
            0,
            &mut ts,
            vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
        )?;
        let gpu_ms = crate::vk::timestamp_ms(ctx, ts[0], ts[1]);
        let host: Vec<u32> =
            readback.mapped().chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
        Ok((gpu_ms, cpu_ms, host))
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn next_visible_names_the_first_visible_entry_at_or_after_each() {
        let e = |a: f32| [0.0, 0.0, 0.0, a];
        assert_eq!(super::next_visible(&[e(0.0), e(0.0), e(1.0), e(0.0)]), [2, 2, 2, 256]);
        assert_eq!(super::next_visible(&[e(0.5), e(0.0), e(0.2)]), [0, 2, 2]);
        assert_eq!(super::next_visible(&[e(0.0); 3]), [256; 3]);
    }
}
