//! OOP: the object-order proxy-slice command-buffer builder (thesis Sects. 3.2.1, 3.4.1-3.4.4).
//!
//! View-aligned slices, one step apart, cover the volume's bounding sphere and are drawn
//! back to front; the hardware over operator (Eq 2.18) composites associated colours with
//! ONE, ONE_MINUS_SRC_ALPHA blending into a target of the scene's blend precision
//! (R8G8B8A8_UNORM as in the thesis, R16G16B16A16_SFLOAT, or R32G32B32A32_SFLOAT where the
//! device can blend it). Slices are kept inside the volume by CPU polygon clipping, by six
//! hardware clip planes on slices the size of the bounding sphere (the thesis's 75%
//! oversize), or not at all (fragments outside discarded), so that the study can count what
//! clipping saves. No early ray termination: back-to-front blending cannot stop a ray.
//! MIP / MinIP (Eq 2.21, src/render/mip.rs): the slices blend the scalar with
//! VK_BLEND_OP_MAX (MIN) into an extremum target of the blend precision, in any order, and a
//! full-screen `resolve` pass applies the TF to it, so the TF colours the extremum.

use super::pipeline::PipelineDesc;
use super::shared::{self, Shared};
use super::single_pass::SinglePass;
use super::variants::classification_defines;
use super::volume_textures::VolumeTextures;
use super::{FrameResult, Plan, Resource};
use crate::scene::camera::{Frame, SlicePlanes};
use crate::scene::{BlendPrecision, Classification, OopClip, OopIsoTest, Prepared, Scene};
use crate::vk::{Buffer, Context, Destroy, Image, ShaderCompiler, Stage, Variant, VkError};
use ash::vk;
use glam::DVec3;
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

pub fn target_format(p: BlendPrecision) -> vk::Format {
    match p {
        BlendPrecision::Rgba8 => vk::Format::R8G8B8A8_UNORM,
        BlendPrecision::Rgba16f => vk::Format::R16G16B16A16_SFLOAT,
        BlendPrecision::Rgba32f => vk::Format::R32G32B32A32_SFLOAT,
    }
}

pub fn variants(scene: &Scene) -> (Variant, Variant) {
    let vs =
        Variant::new("oop_slice.vert", Stage::Vertex).define("CLIP_PLANES", (scene.oop.clip == OopClip::Planes) as u32);
    let mut fs =
        Variant::new("oop.frag", Stage::Fragment).define("CLIP_NONE", (scene.oop.clip == OopClip::None) as u32);
    if scene.classification == Classification::Iso {
        fs = fs.define("ISO_ALPHA_TEST", (scene.oop.iso_test == OopIsoTest::Alpha) as u32);
    }
    (vs, classification_defines(fs, scene))
}

/// Vertices per slice: a clipped polygon has at most 6 corners (4 triangles); an unclipped
/// slice is one quad (2 triangles).
fn vertices_per_slice(clip: OopClip) -> u64 {
    match clip {
        OopClip::Cpu => 12,
        OopClip::Planes | OopClip::None => 6,
    }
}

fn slice_count(scene: &Scene, box_half: DVec3) -> u64 {
    let planes = SlicePlanes::new(&scene.camera.frame(scene.width(), scene.height()), box_half.length(), scene.step());
    (2 * planes.k_max + 1) as u64
}

fn box_half_of(scene: &Scene) -> DVec3 {
    let d = scene.dataset.dims();
    let e = [0, 1, 2].map(|a| d[a] as f64 * scene.dataset.spacing[a]);
    let m = e[0].max(e[1]).max(e[2]);
    DVec3::new(e[0], e[1], e[2]) / m * 0.5
}

/// MIP / MinIP: the resolve pass over the whole viewport, reading the extremum target at
/// set 1, binding 0 (src/render/mip.rs).
pub fn resolve_variants(scene: &Scene) -> Option<(Variant, Variant)> {
    super::mip::resolve_variants(scene, Variant::new("fullscreen.vert", Stage::Vertex), 0)
}

/// Every variant the builder compiles: the slices', then the resolve pass's (MIP / MinIP).
fn all_variants(scene: &Scene) -> Vec<Variant> {
    let (vs, fs) = variants(scene);
    let mut v = vec![vs, fs];
    if let Some((rv, rf)) = resolve_variants(scene) {
        v.extend([rv, rf]);
    }
    v
}

pub fn plan(scene: &Scene) -> Plan {
    let mut resources = shared::planned_resources(scene);
    let verts = slice_count(scene, box_half_of(scene)) * vertices_per_slice(scene.oop.clip);
    resources.push(Resource::buffer("slice vertices", verts * 12));
    let format = target_format(scene.precision);
    let projection = scene.classification.is_projection();
    if projection {
        resources.push(shared::image_resource(
            "extremum",
            vk::ImageType::TYPE_2D,
            format,
            [scene.width(), scene.height(), 1],
        ));
    }
    resources.push(shared::image_resource(
        "target",
        vk::ImageType::TYPE_2D,
        format,
        [scene.width(), scene.height(), 1],
    ));
    let texel = crate::vk::memory::texel_size(format);
    resources.push(Resource::buffer("readback", scene.width() as u64 * scene.height() as u64 * texel));
    let passes = if projection { vec!["slices", "resolve"] } else { vec!["slices"] };
    Plan { variants: all_variants(scene), resources, passes }
}

/// The polygon where the plane dot(p, n) = c meets the box, ordered around its centroid
/// in the (right, up) basis; empty when they do not meet.
fn clip_plane_to_box(n: DVec3, c: f64, half: DVec3, right: DVec3, up: DVec3) -> Vec<DVec3> {
    let corner = |i: usize| {
        DVec3::new(
            if i & 1 != 0 { half.x } else { -half.x },
            if i & 2 != 0 { half.y } else { -half.y },
            if i & 4 != 0 { half.z } else { -half.z },
        )
    };
    let mut pts: Vec<DVec3> = Vec::new();
    for a in 0..8usize {
        for bit in [1usize, 2, 4] {
            let b = a | bit;
            if b == a {
                continue;
            }
            let (pa, pb) = (corner(a), corner(b));
            let (da, db) = (n.dot(pa) - c, n.dot(pb) - c);
            if (da <= 0.0 && db >= 0.0) || (da >= 0.0 && db <= 0.0) {
                if da == db {
                    continue; // edge lies in the plane; its corners come from other edges
                }
                let p = pa + (pb - pa) * (da / (da - db));
                if !pts.iter().any(|q| (*q - p).length_squared() < 1e-24) {
                    pts.push(p);
                }
            }
        }
    }
    if pts.len() < 3 {
        return Vec::new();
    }
    let centroid = pts.iter().copied().sum::<DVec3>() / pts.len() as f64;
    pts.sort_by(|a, b| {
        let (ra, rb) = (*a - centroid, *b - centroid);
        ra.dot(up).atan2(ra.dot(right)).total_cmp(&rb.dot(up).atan2(rb.dot(right)))
    });
    pts
}

/// The slices of one frame, back to front, as triangle-list positions (padded with
/// degenerate triangles to a fixed count per slice).
fn slice_vertices(frame: &Frame, half: DVec3, step: f64, clip: OopClip) -> Vec<[f32; 3]> {
    let planes = SlicePlanes::new(frame, half.length(), step);
    let radius = half.length();
    let per = vertices_per_slice(clip) as usize;
    let mut out = Vec::with_capacity(per * (2 * planes.k_max as usize + 1));
    let f32s = |p: DVec3| [p.x as f32, p.y as f32, p.z as f32];
    let eye_along = frame.eye.dot(frame.forward);
    for k in (-planes.k_max..=planes.k_max).rev() {
        // The plane dot(p - eye, forward) = depth, i.e. dot(p, forward) = depth + eye.forward.
        let c = planes.depth(k) + eye_along;
        let mut tri = Vec::with_capacity(per);
        match clip {
            OopClip::Cpu => {
                let poly = clip_plane_to_box(frame.forward, c, half, frame.right, frame.up);
                for i in 1..poly.len().saturating_sub(1) {
                    tri.extend([f32s(poly[0]), f32s(poly[i]), f32s(poly[i + 1])]);
                }
            }
            OopClip::Planes | OopClip::None => {
                let centre = frame.forward * c;
                let (r, u) = (frame.right * radius, frame.up * radius);
                let q = [centre - r - u, centre + r - u, centre + r + u, centre - r + u];
                tri.extend([q[0], q[1], q[2], q[0], q[2], q[3]].map(f32s));
            }
        }
        let pad = tri.last().copied().unwrap_or([0.0; 3]);
        tri.resize(per, pad);
        out.extend(tri);
    }
    out
}

/// OOP's MIP / MinIP (Eq 2.21, src/render/mip.rs): the extremum target the slices blend
/// into with MAX (MIN), the slices' pipeline, and set 1, through which the resolve pass (the
/// single pass's own pipeline) reads the target and applies the TF.
struct MipSlices {
    extremum: Image,
    clear: [f32; 4],
    sampler: vk::Sampler,
    set_layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
    layout: vk::PipelineLayout,
    pipeline: vk::Pipeline,
}

impl Destroy for MipSlices {
    fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
        self.layout.destroy(ctx);
        self.pool.destroy(ctx);
        self.set_layout.destroy(ctx);
        self.sampler.destroy(ctx);
        self.extremum.destroy(ctx);
    }
}

impl MipSlices {
    fn new(
        ctx: &Context,
        shaders: &ShaderCompiler,
        scene: &Scene,
        shared: &Shared,
        slices: &(Variant, Variant),
        resources: &mut Vec<Resource>,
    ) -> Result<Self, VkError> {
        let format = target_format(scene.precision);
        let extent = vk::Extent3D { width: scene.width(), height: scene.height(), depth: 1 };
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED;
        let extremum = ctx.guard(Image::new(ctx, "extremum", vk::ImageType::TYPE_2D, format, extent, usage)?);
        resources.push(Resource::image("extremum", &extremum));
        let sampler = ctx.guard(shared::sampler(ctx, vk::Filter::NEAREST)?);
        // SAFETY: the create infos live across their calls; the handles are guarded until
        // `Self` owns them (the set is freed with the pool).
        let (set_layout, pool, set) = unsafe {
            let bindings = [vk::DescriptorSetLayoutBinding::default()
                .binding(0)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .descriptor_count(1)
                .stage_flags(vk::ShaderStageFlags::FRAGMENT)];
            let set_layout = ctx.guard(ctx.device.create_descriptor_set_layout(
                &vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings),
                None,
            )?);
            let sizes =
                [vk::DescriptorPoolSize { ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER, descriptor_count: 1 }];
            let pool = ctx.guard(ctx.device.create_descriptor_pool(
                &vk::DescriptorPoolCreateInfo::default().max_sets(1).pool_sizes(&sizes),
                None,
            )?);
            let layouts = [*set_layout];
            let set = ctx.device.allocate_descriptor_sets(
                &vk::DescriptorSetAllocateInfo::default().descriptor_pool(*pool).set_layouts(&layouts),
            )?[0];
            let info = [vk::DescriptorImageInfo {
                sampler: *sampler,
                image_view: extremum.view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }];
            let write = vk::WriteDescriptorSet::default()
                .dst_set(set)
                .dst_binding(0)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&info);
            ctx.device.update_descriptor_sets(&[write], &[]);
            (set_layout, pool, set)
        };
        // The blend carries the extremum: MAX (MIN) on the scalar in rgb, MAX on coverage
        // in alpha; the factors are ignored by MAX and MIN.
        let desc = PipelineDesc {
            cull: vk::CullModeFlags::NONE,
            blend: Some((vk::BlendFactor::ONE, vk::BlendFactor::ONE)),
            blend_ops: Some(super::mip::blend_ops(scene.classification)),
            vertex_stride: Some(12),
            format,
            depth: None,
            opacity_identity: shared.opacity_identity(),
            shininess_whole: shared.shininess_whole(),
        };
        let (layout, pipeline) = super::pipeline::pipeline_for(ctx, shaders, slices, shared.set_layout, &desc)?;
        Ok(Self {
            clear: super::mip::clear_value(scene.classification, format),
            extremum: extremum.into_inner(),
            sampler: sampler.into_inner(),
            set_layout: set_layout.into_inner(),
            pool: pool.into_inner(),
            set,
            layout,
            pipeline,
        })
    }
}

pub struct OopRenderer {
    pub variants: Vec<Variant>,
    pass: SinglePass,
    mip: Option<Box<MipSlices>>,
    vertices: Buffer,
    vertex_count: u32,
    pub resources: Vec<Resource>,
}

impl OopRenderer {
    /// The builder, with the volume's textures of another renderer of `prep` where they serve
    /// (`share`; src/render/volume_textures.rs).
    pub fn new(
        ctx: &Context,
        shaders: &ShaderCompiler,
        scene: &Scene,
        prep: &Prepared,
        share: Option<&Arc<VolumeTextures>>,
    ) -> Result<Self, VkError> {
        let format = target_format(scene.precision);
        if !ctx.format_features(format).contains(vk::FormatFeatureFlags::COLOR_ATTACHMENT_BLEND) {
            return Err(VkError::Setup(format!(
                "precision = {:?}: {} cannot blend into {format:?}; choose rgba8 or rgba16f",
                scene.precision, ctx.info.name
            )));
        }
        if scene.oop.clip == OopClip::Planes && !ctx.has_clip_distance {
            return Err(VkError::Setup(format!(
                "oop.clip = \"planes\": {} lacks shaderClipDistance; use \"cpu\" or \"none\"",
                ctx.info.name
            )));
        }
        let shared = ctx.guard(Shared::new(ctx, shaders, scene, prep, share)?);
        let mut resources = shared.resources.clone();
        let half = DVec3::from(shared.box_half());
        let vertex_count = (slice_count(scene, half) * vertices_per_slice(scene.oop.clip)) as u32;
        let vertices = ctx.guard(Buffer::new(
            ctx,
            "slice vertices",
            vertex_count as u64 * 12,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            MemoryLocation::CpuToGpu,
        )?);
        resources.push(Resource::buffer("slice vertices", vertices.size));
        let variants = variants(scene);
        // The over operator on associated colour: dst = src + (1 - src.a) dst, for alpha too.
        // Iso-surfaces are opaque: no blending, the nearest (last drawn) slice wins.
        let blend = (scene.classification != Classification::Iso)
            .then_some((vk::BlendFactor::ONE, vk::BlendFactor::ONE_MINUS_SRC_ALPHA));
        let desc = PipelineDesc {
            cull: vk::CullModeFlags::NONE,
            blend,
            blend_ops: None,
            vertex_stride: Some(12),
            format,
            depth: None,
            opacity_identity: shared.opacity_identity(),
            shininess_whole: shared.shininess_whole(),
        };
        let all = all_variants(scene);
        let (pass, mip) = match resolve_variants(scene) {
            None => {
                let pass =
                    SinglePass::new(ctx, shaders, scene, shared, &mut resources, "oop target", &variants, &desc)?;
                (pass, None)
            }
            Some(resolve) => {
                // MIP / MinIP: the slices blend the scalar into the extremum target; the single
                // pass is the resolve, which writes the TF's colour into the target.
                let mip = ctx.guard(MipSlices::new(ctx, shaders, scene, &shared, &variants, &mut resources)?);
                let desc = PipelineDesc { blend: None, blend_ops: None, vertex_stride: None, ..desc };
                let layouts = [mip.set_layout];
                let pass = SinglePass::new_with_sets(
                    ctx,
                    shaders,
                    scene,
                    shared,
                    &mut resources,
                    "oop target",
                    &resolve,
                    &desc,
                    &layouts,
                )?;
                (pass, Some(Box::new(mip.into_inner())))
            }
        };
        Ok(Self { variants: all, pass, mip, vertices: vertices.into_inner(), vertex_count, resources })
    }

    pub fn shared(&self) -> &Shared {
        &self.pass.shared
    }

    pub fn shared_mut(&mut self) -> &mut Shared {
        &mut self.pass.shared
    }

    /// The last frame's target and the layout it was left in.
    pub fn output(&self) -> (&crate::vk::Image, vk::ImageLayout) {
        self.pass.output()
    }

    /// Wait for the submitted frame and read it back.
    pub fn collect(&mut self, ctx: &Context) -> Result<FrameResult, VkError> {
        self.pass.collect(ctx)
    }

    /// Submit one frame without waiting for it.
    pub fn submit(&mut self, ctx: &Context, scene: &Scene) -> Result<(), VkError> {
        if self.pass.is_pending() {
            return Err(VkError::Setup("a frame is still pending: collect it before submitting the next".into()));
        }
        // The slices follow the view: rebuilt each frame on the CPU.
        let frame = scene.camera.frame(scene.width(), scene.height());
        let verts = slice_vertices(&frame, DVec3::from(self.pass.shared.box_half()), scene.step(), scene.oop.clip);
        if verts.len() != self.vertex_count as usize {
            return Err(VkError::Setup("samples changed: build a new renderer".into()));
        }
        let bytes: Vec<u8> = verts.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
        self.vertices.write(&bytes);
        let (vbuf, count) = (self.vertices.raw, self.vertex_count);
        if let Some(m) = &self.mip {
            let set0 = [self.pass.shared.set];
            return self.pass.submit_with_prepass(
                ctx,
                scene,
                |cmd, queries| {
                    let attach = (
                        vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT,
                        vk::AccessFlags2::COLOR_ATTACHMENT_READ | vk::AccessFlags2::COLOR_ATTACHMENT_WRITE,
                        vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                    );
                    // After the previous frame's resolve read it.
                    let before =
                        (vk::PipelineStageFlags2::FRAGMENT_SHADER, vk::AccessFlags2::NONE, vk::ImageLayout::UNDEFINED);
                    crate::vk::memory::barrier(ctx, cmd, m.extremum.raw, before, attach);
                    let q = queries.begin(ctx, cmd, "slices");
                    super::pipeline::begin_rendering_cleared(ctx, cmd, &m.extremum, Some(m.clear), None);
                    // SAFETY: all bound objects are alive; recording inside the rendering instance.
                    unsafe {
                        ctx.device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, m.pipeline);
                        ctx.device.cmd_bind_descriptor_sets(
                            cmd,
                            vk::PipelineBindPoint::GRAPHICS,
                            m.layout,
                            0,
                            &set0,
                            &[],
                        );
                        ctx.device.cmd_bind_vertex_buffers(cmd, 0, &[vbuf], &[0]);
                        // Every slice in one draw; MAX / MIN make the order irrelevant.
                        ctx.device.cmd_draw(cmd, count, 1, 0, 0);
                        ctx.device.cmd_end_rendering(cmd);
                    }
                    queries.end(ctx, cmd, q);
                    let read = (
                        vk::PipelineStageFlags2::FRAGMENT_SHADER,
                        vk::AccessFlags2::SHADER_SAMPLED_READ,
                        vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                    );
                    crate::vk::memory::barrier(ctx, cmd, m.extremum.raw, attach, read);
                },
                "resolve",
                |cmd, pipeline, layout, set| {
                    // SAFETY: all bound objects are alive; recording inside the rendering instance.
                    unsafe {
                        ctx.device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
                        let sets = [set, m.set];
                        ctx.device.cmd_bind_descriptor_sets(
                            cmd,
                            vk::PipelineBindPoint::GRAPHICS,
                            layout,
                            0,
                            &sets,
                            &[],
                        );
                        // One triangle over the viewport (glsl/fullscreen.vert).
                        ctx.device.cmd_draw(cmd, 3, 1, 0, 0);
                    }
                },
            );
        }
        self.pass.submit(ctx, scene, "slices", |cmd, pipeline, layout, set| {
            // SAFETY: all bound objects are alive; recording inside the rendering instance.
            unsafe {
                ctx.device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, pipeline);
                ctx.device.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, layout, 0, &[set], &[]);
                ctx.device.cmd_bind_vertex_buffers(cmd, 0, &[vbuf], &[0]);
                // All slices in one draw, back to front: primitive order is blend order.
                ctx.device.cmd_draw(cmd, count, 1, 0, 0);
            }
        })
    }

    pub fn destroy(self, ctx: &Context) {
        self.pass.destroy(ctx);
        self.mip.map(|m| *m).destroy(ctx);
        self.vertices.destroy(ctx);
    }
}

impl Destroy for OopRenderer {
    fn destroy(self, ctx: &Context) {
        OopRenderer::destroy(self, ctx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipped_slices_are_convex_polygons_inside_the_box() {
        let half = DVec3::new(0.5, 0.4, 0.3);
        let (n, r, u) = (DVec3::new(1.0, 1.0, 1.0).normalize(), DVec3::new(1.0, -1.0, 0.0).normalize(), DVec3::ZERO);
        let u = if u == DVec3::ZERO { n.cross(r) } else { u };
        let hex = clip_plane_to_box(n, 0.0, half, r, u);
        assert_eq!(hex.len(), 6, "a plane through the centre along the diagonal cuts a hexagon");
        for p in &hex {
            assert!(p.x.abs() <= 0.5 + 1e-12 && p.y.abs() <= 0.4 + 1e-12 && p.z.abs() <= 0.3 + 1e-12);
            assert!(n.dot(*p).abs() < 1e-12);
        }
        assert!(clip_plane_to_box(n, 5.0, half, r, u).is_empty());
        let sq = clip_plane_to_box(DVec3::Z, 0.1, half, DVec3::X, DVec3::Y);
        assert_eq!(sq.len(), 4);
    }
}
