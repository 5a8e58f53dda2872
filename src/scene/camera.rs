//! The camera model shared, formula for formula, by the GPU shaders (glsl/lib/ray.glsl) and
//! the f64 reference: an orbit around the volume's centre, orthographic or perspective.
//!
//! Pixel (px, py) maps to ndc = ((px + 0.5) / w * 2 - 1, 1 - (py + 0.5) / h * 2). An
//! orthographic ray starts at eye + right * ndc.x * sx + up * ndc.y * sy and runs along
//! forward; a perspective ray starts at the eye, along forward + right * ndc.x * sx + up *
//! ndc.y * sy (normalised). sx, sy are the half extents (orthographic) or the tangents of the
//! half field of view (perspective).

use glam::{DMat3, DVec3};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Projection {
    #[serde(alias = "ortho")]
    Orthographic,
    Perspective,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Camera {
    pub projection: Projection,
    /// Rotation about the vertical axis, degrees.
    pub yaw: f64,
    /// Rotation about the horizontal axis, degrees.
    pub pitch: f64,
    /// Magnification: halves the visible extent at 2.
    pub zoom: f64,
    /// Vertical field of view of the perspective camera, degrees.
    #[serde(rename = "fov")]
    pub fov_y: f64,
    /// Eye distance from the volume centre (perspective; divided by zoom).
    pub distance: f64,
    /// Shift of the eye in view space (x right, y up), in world units: pans the view.
    pub pan: [f64; 2],
    /// `[camera.template]`: a template image cast from an intermediate surface (forward
    /// mapping, thesis Sect. 5.1.1) in place of the orbit camera; IOS only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub template: Option<super::template::Template>,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            projection: Projection::Orthographic,
            yaw: 0.0,
            pitch: 0.0,
            zoom: 1.0,
            fov_y: 40.0,
            distance: 2.6,
            pan: [0.0; 2],
            template: None,
        }
    }
}

/// The world-space frame a camera resolves to for one viewport.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    pub eye: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    pub forward: DVec3,
    pub sx: f64,
    pub sy: f64,
    pub perspective: bool,
    /// Forward mapping's template rays replace the camera's (`Camera::template`).
    pub template: Option<super::template::Template>,
}

/// Half the height the orthographic camera shows at zoom 1: just over the half-diagonal of
/// the unit box, so a rotated volume stays in view.
pub const ORTHO_HALF_HEIGHT: f64 = 0.9;

impl Camera {
    pub fn frame(&self, width: u32, height: u32) -> Frame {
        let aspect = width as f64 / height as f64;
        let rot = DMat3::from_rotation_y(self.yaw.to_radians()) * DMat3::from_rotation_x(-self.pitch.to_radians());
        let right = rot * DVec3::X;
        let up = rot * DVec3::Y;
        let back = rot * DVec3::Z;
        let zoom = if self.zoom > 0.0 { self.zoom } else { 1.0 };
        let pan = right * self.pan[0] + up * self.pan[1];
        match self.projection {
            Projection::Orthographic => {
                let sy = ORTHO_HALF_HEIGHT / zoom;
                Frame {
                    eye: back * 4.0 + pan,
                    right,
                    up,
                    forward: -back,
                    sx: sy * aspect,
                    sy,
                    perspective: false,
                    template: self.template,
                }
            }
            Projection::Perspective => {
                let sy = (self.fov_y.to_radians() / 2.0).tan();
                Frame {
                    eye: back * (self.distance / zoom) + pan,
                    right,
                    up,
                    forward: -back,
                    sx: sy * aspect,
                    sy,
                    perspective: true,
                    template: self.template,
                }
            }
        }
    }
}

impl Frame {
    /// Ray origin and unit direction through the centre of pixel (px, py).
    pub fn ray(&self, px: u32, py: u32, width: u32, height: u32) -> (DVec3, DVec3) {
        if let Some(t) = &self.template {
            return t.ray(px, py, width, height);
        }
        let nx = (px as f64 + 0.5) / width as f64 * 2.0 - 1.0;
        let ny = 1.0 - (py as f64 + 0.5) / height as f64 * 2.0;
        if self.perspective {
            let d = self.forward + self.right * (nx * self.sx) + self.up * (ny * self.sy);
            (self.eye, d.normalize())
        } else {
            (self.eye + self.right * (nx * self.sx) + self.up * (ny * self.sy), self.forward)
        }
    }

    /// Where a ray ends: a template's at the intermediate surface's centre or axis (its
    /// radius, as float32 holds it; glsl/lib/ray.glsl camera_ray_end), else nowhere.
    pub fn ray_end(&self) -> f64 {
        match &self.template {
            Some(t) => t.radius() as f32 as f64,
            None => f64::INFINITY,
        }
    }

    /// A view-space direction (x right, y up, z toward the viewer) in world space.
    pub fn view_to_world(&self, v: [f64; 3]) -> DVec3 {
        (self.right * v[0] + self.up * v[1] - self.forward * v[2]).normalize_or_zero()
    }
}

/// The perspective near plane (depth from the eye) of glsl/lib/project.glsl.
pub const PERSPECTIVE_NEAR: f64 = 1e-5;

/// OOP's view-aligned slice planes (thesis Sect. 3.2.1, 3.4.1): planes perpendicular to the
/// view direction at depths `centre + k * step` from the eye, k in -k_max..=k_max, covering
/// the volume's bounding sphere of radius `radius` around the origin. Shared by the OOP
/// builder and the reference, so both sample at the same places.
#[derive(Clone, Copy, Debug)]
pub struct SlicePlanes {
    pub centre: f64,
    pub step: f64,
    pub k_max: i64,
}

impl SlicePlanes {
    pub fn new(frame: &Frame, radius: f64, step: f64) -> Self {
        let centre = -frame.eye.dot(frame.forward);
        Self { centre, step, k_max: (radius / step).ceil() as i64 }
    }

    pub fn depth(&self, k: i64) -> f64 {
        self.centre + k as f64 * self.step
    }

    /// Ray parameters where a ray meets the planes within [t0, t1], front to back.
    pub fn ray_hits(&self, frame: &Frame, o: DVec3, d: DVec3, t0: f64, t1: f64) -> Vec<f64> {
        self.ray_hits_shifted(frame, o, d, t0, t1, 0.0)
    }

    /// OOP's jittered samples (`accel.jitter`): each fragment a slice draws inside the box
    /// samples the parallel plane a fraction `j` of a step behind it along its own ray (twin
    /// of glsl/oop.frag), so every pixel's slice hits move by its own hashed fraction and the
    /// rings where slices cut a surface become noise. A shifted sample outside the box is
    /// dropped; the slice in front of the box draws no fragment, so no sample is gained there.
    pub fn ray_hits_shifted(&self, frame: &Frame, o: DVec3, d: DVec3, t0: f64, t1: f64, j: f64) -> Vec<f64> {
        let cos = d.dot(frame.forward);
        if cos <= 1e-12 {
            return Vec::new();
        }
        let base = (o - frame.eye).dot(frame.forward);
        // A perspective camera does not see slices closer than the near plane of
        // glsl/lib/project.glsl.
        let near = if frame.perspective { PERSPECTIVE_NEAR } else { f64::NEG_INFINITY };
        (-self.k_max..=self.k_max)
            .filter(|&k| self.depth(k) > near)
            .map(|k| (self.depth(k) - base) / cos)
            .filter(|t| *t >= t0 && *t <= t1)
            .map(|t| t + j * self.step / cos)
            .filter(|t| *t <= t1)
            .collect()
    }
}

/// Ray / axis-aligned box intersection (slab method). Returns (t_near, t_far); a miss has
/// t_near >= t_far. Axes the ray runs parallel to constrain nothing when the origin lies
/// within that slab, and miss otherwise, so a zero direction component never divides.
pub fn intersect_box(o: DVec3, d: DVec3, bmin: DVec3, bmax: DVec3) -> (f64, f64) {
    let mut t0 = f64::NEG_INFINITY;
    let mut t1 = f64::INFINITY;
    for a in 0..3 {
        if d[a].abs() < 1e-12 {
            if o[a] < bmin[a] || o[a] > bmax[a] {
                return (1.0, 0.0);
            }
            continue;
        }
        let inv = 1.0 / d[a];
        let (mut ta, mut tb) = ((bmin[a] - o[a]) * inv, (bmax[a] - o[a]) * inv);
        if ta > tb {
            std::mem::swap(&mut ta, &mut tb);
        }
        t0 = t0.max(ta);
        t1 = t1.min(tb);
    }
    (t0, t1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_camera_looks_down_minus_z() {
        let f = Camera::default().frame(64, 64);
        assert!((f.forward - DVec3::NEG_Z).length() < 1e-12);
        let (o, d) = f.ray(32, 32, 64, 64);
        let (t0, t1) = intersect_box(o, d, DVec3::splat(-0.5), DVec3::splat(0.5));
        assert!(t1 > t0 && (t1 - t0 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn parallel_ray_on_a_face_plane_does_not_divide_by_zero() {
        let (t0, t1) = intersect_box(DVec3::new(0.5, 0.0, 2.0), DVec3::NEG_Z, DVec3::splat(-0.5), DVec3::splat(0.5));
        assert!(t0.is_finite() && t1.is_finite() && t1 > t0);
        let (t0, t1) = intersect_box(DVec3::new(0.6, 0.0, 2.0), DVec3::NEG_Z, DVec3::splat(-0.5), DVec3::splat(0.5));
        assert!(t0 >= t1);
    }
}

/// Jittering (`accel.jitter`): the fraction of a step, in [0, 1), by which pixel (px, py)
/// starts its ray, from a PCG hash of the pixel (24 bits: exact in float32). Twin of
/// `pixel_jitter` in glsl/lib/ray.glsl.
pub fn pixel_jitter(px: u32, py: u32) -> f64 {
    let state = px.wrapping_add(py.wrapping_mul(65536)).wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (((word >> 22) ^ word) >> 8) as f64 / 16_777_216.0
}

#[cfg(test)]
mod jitter_tests {
    use super::pixel_jitter;

    #[test]
    fn jitter_is_in_the_unit_interval_and_spread() {
        let v: Vec<f64> = (0..64).flat_map(|y| (0..64).map(move |x| pixel_jitter(x, y))).collect();
        assert!(v.iter().all(|j| (0.0..1.0).contains(j)));
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        assert!((mean - 0.5).abs() < 0.02, "mean {mean}");
        // Neighbours differ: no banding left by the hash itself.
        let same = (1..64).filter(|&x| pixel_jitter(x, 0) == pixel_jitter(x - 1, 0)).count();
        assert_eq!(same, 0);
    }
}
