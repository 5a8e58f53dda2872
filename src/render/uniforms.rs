//! The frame parameters: `Params`, the std140 mirror of `P` (its GLSL block generated from
//! the same field list, src/render/params_block.rs), and its fill from a scene and the
//! constants of the volume the renderer was built for.

use super::params_block::std140_block;
use crate::scene::Scene;

/// At most this many iso-surfaces (the `iso_values` uniform holds eight).
pub const MAX_ISOS: usize = 8;

std140_block! {
    /// The frame parameters, `P` in every shader (glsl/lib/params.glsl includes the
    /// generated block). Filled by `Params::fill` from the scene each frame; the camera
    /// fields follow src/scene/camera.rs.
    pub struct Params {
        /// eye position (world)
        pub eye: [f32; 3] => "vec3",
        /// 1 perspective, 0 orthographic
        pub perspective: f32 => "float",
        /// right axis (world)
        pub right: [f32; 3] => "vec3",
        /// half width of the view, or tan of half the field of view times the aspect
        pub sx: f32 => "float",
        /// up axis (world)
        pub up: [f32; 3] => "vec3",
        /// half height of the view, or tan of half the field of view
        pub sy: f32 => "float",
        /// view direction (world)
        pub forward: [f32; 3] => "vec3",
        /// below this length a gradient counts as zero
        pub normal_epsilon: f32 => "float",
        /// the volume box, world units
        pub box_min: [f32; 3] => "vec3",
        /// unused (keeps box_max on its 16-byte boundary)
        pub pad0: f32 => "float",
        /// the volume box, world units
        pub box_max: [f32; 3] => "vec3",
        /// step between samples, world units
        pub step: f32 => "float",
        /// toward the light (world)
        pub light_dir: [f32; 3] => "vec3",
        /// specular power m (Eq 3.9)
        pub shininess: f32 => "float",
        /// light colour
        pub light_color: [f32; 3] => "vec3",
        /// ambient coefficient
        pub ambient: f32 => "float",
        /// diffuse coefficient
        pub diffuse: f32 => "float",
        /// specular coefficient
        pub specular: f32 => "float",
        /// early ray termination threshold (1 or more: off)
        pub ert: f32 => "float",
        /// opacity-correction ratio dt/ds (Eq 2.20)
        pub opacity_ratio: f32 => "float",
        /// iso-surface colour
        pub iso_color: [f32; 3] => "vec3",
        /// iso-value
        pub iso: f32 => "float",
        /// most samples a ray takes
        pub max_samples: u32 => "uint",
        /// viewport width
        pub width: u32 => "uint",
        /// viewport height
        pub height: u32 => "uint",
        /// multi-iso: how many iso-values
        pub iso_count: u32 => "uint",
        /// multi-iso: the iso-values in ascending order, four to an element (iso_value(k))
        pub iso_values: [[f32; 4]; 2] => "vec4[2]",
        /// multi-iso, per iso-value: front-face colour and opacity
        pub iso_front: [[f32; 4]; 8] => "vec4[8]",
        /// multi-iso, per iso-value: back-face colour and opacity
        pub iso_back: [[f32; 4]; 8] => "vec4[8]",
        /// leaping: safety margin, world units
        pub leap_margin: f32 => "float",
        /// leaping: one voxel of the finest axis, world units
        pub leap_voxel: f32 => "float",
        /// leaping: 1 for Eq 3.4 (leap only where more than a voxel is free), 0 for Eq 3.3
        pub leap_threshold: f32 => "float",
        /// leap table: bins per world unit
        pub leap_lut_bins: f32 => "float",
        /// voxels per axis
        pub vol_dims: [f32; 3] => "vec3",
        /// leap table: the index of its last bin (so no look-up queries the texture's size)
        pub leap_lut_last: f32 => "float",
        /// TF skipping: the block grid
        pub skip_grid: [f32; 3] => "vec3",
        /// TF skipping: voxels per block edge
        pub skip_block: f32 => "float",
        /// scene time, seconds (every effect stage reads it)
        pub time: f32 => "float",
        /// jittering: 1 when each ray starts a hashed fraction of a step in, else 0
        pub jitter: f32 => "float",
    }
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
        let v3 = |v: glam::DVec3| [v.x as f32, v.y as f32, v.z as f32];
        let l = f.view_to_world(scene.light.direction);
        let lc = scene.light.color;
        let h = c.box_half;
        let isos = scene.sorted_isos();
        // Forward mapping's template (glsl/lib/ray.glsl): the surface's centre and radius.
        let (eye, sx) = match &f.template {
            Some(t) => (glam::DVec3::from(t.centre), t.radius()),
            None => (f.eye, f.sx),
        };
        let mut p = Params {
            eye: v3(eye),
            perspective: if f.perspective { 1.0 } else { 0.0 },
            right: v3(f.right),
            sx: sx as f32,
            up: v3(f.up),
            sy: f.sy as f32,
            forward: v3(f.forward),
            normal_epsilon: scene.normal_epsilon() as f32,
            box_min: [-h[0] as f32, -h[1] as f32, -h[2] as f32],
            box_max: [h[0] as f32, h[1] as f32, h[2] as f32],
            step: scene.step() as f32,
            light_dir: v3(l),
            shininess: scene.light.shininess as f32,
            light_color: [lc[0] as f32, lc[1] as f32, lc[2] as f32],
            ambient: scene.light.ambient as f32,
            diffuse: scene.light.diffuse as f32,
            specular: scene.light.specular as f32,
            ert: scene.effective_ert() as f32,
            opacity_ratio: (scene.step() / c.reference_step) as f32,
            iso_color: scene.iso_color.map(|v| v as f32),
            iso: scene.iso as f32,
            max_samples: scene.max_samples_per_ray(),
            width: scene.width(),
            height: scene.height(),
            iso_count: isos.len().min(MAX_ISOS) as u32,
            leap_margin: c.leap[0],
            leap_voxel: c.leap[1],
            leap_threshold: c.leap[2],
            leap_lut_bins: c.leap[3],
            leap_lut_last: (crate::scene::LEAP_LUT_SIZE - 1) as f32,
            vol_dims: [c.vol_dims[0], c.vol_dims[1], c.vol_dims[2]],
            skip_grid: [c.skip[0], c.skip[1], c.skip[2]],
            skip_block: c.skip[3],
            time: scene.time as f32,
            jitter: if scene.accel.jitter { 1.0 } else { 0.0 },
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
        self.bytes()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::params_block::{check_layout, LayoutError};

    #[test]
    fn the_rust_mirror_is_laid_out_as_std140() {
        check_layout(Params::FIELDS, std::mem::size_of::<Params>()).unwrap();
        let g = Params::glsl("Params", "B_PARAMS", "P");
        assert!(g.contains("    float step; // step between samples"), "{g}");
        assert!(g.contains("    vec4 iso_front[8];"), "{g}");
    }

    #[test]
    fn a_misplaced_field_is_caught() {
        // A vec3 right after another vec3 is at 12 in repr(C), 16 in std140.
        let bad = [("a", "vec3", "", 0), ("b", "vec3", "", 12)];
        let e = check_layout(&bad, 24).unwrap_err();
        assert_eq!(e, LayoutError::Offset { field: "b".into(), ty: "vec3".into(), rust: 12, std140: 16 });
        assert_eq!(e.to_string(), "`b` (vec3) is at 12 in Rust, 16 in std140");
        // The block's size is checked too.
        let e = check_layout(&bad[..1], 32).unwrap_err();
        assert_eq!(e, LayoutError::Size { rust: 32, std140: 12 });
    }
}
