//! The frame parameters: `Params`, the std140 mirror of glsl/lib/params.glsl, and its fill
//! from a scene and the constants of the volume the renderer was built for.

use crate::scene::Scene;

/// At most this many iso-surfaces (the `iso_values` uniform holds eight).
pub const MAX_ISOS: usize = 8;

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

/// What the fill takes from the built renderer rather than the scene.
pub struct FrameConstants {
    /// Half the volume's box (the box is centred on the origin).
    pub box_half: [f64; 3],
    pub reference_step: f64,
    /// Leaping: safety margin, one voxel (world units), rule (0: Eq 3.3, 1: Eq 3.4), LUT scale.
    pub leap: [f32; 4],
    pub vol_dims: [f32; 4],
    /// TF skipping: the distance map's grid and block size, zero without it.
    pub skip: [f32; 4],
}

impl Params {
    /// This frame's parameters.
    pub fn fill(scene: &Scene, c: &FrameConstants) -> Self {
        let f = scene.camera.frame(scene.width(), scene.height());
        let v3 = |v: glam::DVec3, w: f64| [v.x as f32, v.y as f32, v.z as f32, w as f32];
        let l = f.view_to_world(scene.light.direction);
        let lc = scene.light.color;
        let h = c.box_half;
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
                (scene.step() / c.reference_step) as f32,
            ],
            iso: [scene.iso_color[0] as f32, scene.iso_color[1] as f32, scene.iso_color[2] as f32, scene.iso as f32],
            counts: [scene.max_samples_per_ray(), scene.width(), scene.height(), isos.len().min(MAX_ISOS) as u32],
            leap: c.leap,
            vol_dims: c.vol_dims,
            skip: c.skip,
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

    /// The bytes the uniform buffer holds.
    pub fn as_bytes(&self) -> &[u8] {
        // SAFETY: Params is plain old data (repr(C), 16-byte fields, no padding).
        unsafe { std::slice::from_raw_parts(self as *const Params as *const u8, std::mem::size_of::<Params>()) }
    }
}
