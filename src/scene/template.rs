//! Forward mapping (thesis Sect. 5.1.1, Eq 5.1-5.3, Fig 5.1's intermediate-surface-normal
//! strategy, Fig 5.2(a)): a template image of the iso-surface in texture space, for a texture
//! artist to paint on. Pixel (px, py) of a w x h image is the texel (u, v) = ((px + 0.5) / w,
//! (py + 0.5) / h); S(u, v) is its point on the intermediate sphere (Eq 5.6, 5.7) or
//! cylinder (Eq 5.9, 5.10) about `centre` with pole or axis `axis`, and the ray is cast from
//! there along the surface's inward normal, ending at the centre (or the axis: beyond it lies
//! the opposite texel's side), so the first hit O(S(u, v)) = p (Eq 5.3) is where backward mapping (Eq 5.8, 5.11; lib/intermediate.glsl)
//! takes p back to the same (u, v): the template and a texture painted on it line up with
//! `texture-2d`'s mapping of the same surface. `[camera.template]` replaces the orbit camera
//! on IOS (OOP's slices and IOM's rasterised entry and exit need rays from one eye or one
//! direction). Twin of the CAMERA_TEMPLATE branch of glsl/lib/ray.glsl.

use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mapping {
    Sphere,
    Cylinder,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    /// The GLSL index (x, y, z: 0, 1, 2), as the effects' `axis` options.
    pub fn index(self) -> u32 {
        self as u32
    }

    /// An (around, along, across) vector back in x, y, z.
    pub fn from_mapping_space(self, r: DVec3) -> DVec3 {
        crate::scene::effects::texture_2d::from_mapping(r, self.name())
    }

    pub fn name(self) -> &'static str {
        ["x", "y", "z"][self as usize]
    }
}

/// The intermediate surface a template is cast from: the same keys as a mapping effect's
/// `mapping`, `axis` and `centre`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Template {
    pub mapping: Mapping,
    pub axis: Axis,
    pub centre: [f64; 3],
}

impl Default for Template {
    fn default() -> Self {
        Self { mapping: Mapping::Sphere, axis: Axis::Y, centre: [0.0; 3] }
    }
}

impl Template {
    /// The intermediate surface's radius: beyond every point of the unit volume box seen
    /// from the centre (the box's half-diagonal is under 0.9).
    pub fn radius(&self) -> f64 {
        super::camera::ORTHO_HALF_HEIGHT + DVec3::from(self.centre).length()
    }

    /// Ray origin S(u, v) and unit direction (the inward normal) of pixel (px, py), with
    /// the centre and radius as float32 holds them (as the GPU gets them).
    pub fn ray(&self, px: u32, py: u32, width: u32, height: u32) -> (DVec3, DVec3) {
        let centre = DVec3::from(self.centre.map(|c| c as f32 as f64));
        let radius = self.radius() as f32 as f64;
        let u = (px as f64 + 0.5) / width as f64;
        let v = (py as f64 + 0.5) / height as f64;
        // Backward mapping's u = atan2(around, across) / 2 pi + 0.5, inverted.
        let theta = 2.0 * PI * (u - 0.5);
        let (radial, along) = match self.mapping {
            Mapping::Sphere => {
                let phi = PI * v;
                (DVec3::new(phi.sin() * theta.sin(), phi.cos(), phi.sin() * theta.cos()), 0.0)
            }
            Mapping::Cylinder => (DVec3::new(theta.sin(), 0.0, theta.cos()), 0.5 - v),
        };
        let radial = self.axis.from_mapping_space(radial);
        let base = centre + self.axis.from_mapping_space(DVec3::new(0.0, along, 0.0));
        (base + radial * radius, -radial)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::effects::texture_2d::intermediate_uv;

    /// Forward then backward mapping is the identity: every point along a template ray maps
    /// back to its pixel's (u, v), poles and seam included.
    #[test]
    fn forward_then_backward_mapping_is_the_identity() {
        for mapping in [Mapping::Sphere, Mapping::Cylinder] {
            for axis in [Axis::X, Axis::Y, Axis::Z] {
                let t = Template { mapping, axis, centre: [0.1, -0.05, 0.2] };
                let (w, h) = (64, 32);
                for py in 0..h {
                    for px in [0, 1, 31, 32, 62, 63] {
                        let (o, d) = t.ray(px, py, w, h);
                        assert!((d.length() - 1.0).abs() < 1e-12);
                        for s in [0.1, 0.5, 0.85] {
                            let p = o + d * (s * t.radius());
                            let [u, v] =
                                intermediate_uv(p - DVec3::from(t.centre), axis.name(), mapping == Mapping::Cylinder);
                            let (eu, ev) = ((px as f64 + 0.5) / w as f64, (py as f64 + 0.5) / h as f64);
                            assert!(
                                (u - eu).abs() < 1e-6 && (v - ev).abs() < 1e-6,
                                "{mapping:?} {axis:?} ({px}, {py}): ({u}, {v})"
                            );
                        }
                    }
                }
            }
        }
    }
}
