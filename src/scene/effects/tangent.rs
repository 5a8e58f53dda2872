//! Tangent frames from the gradient normal (thesis Sect. 5.2, Eq 5.12-5.15), the f64 twin
//! of glsl/lib/tangent.glsl: the normal's point on the unit sphere gives the azimuth
//! theta = atan2(Nx, -Nz) and colatitude phi = acos(Ny) (Eq 5.13, with atan2 and a clamped
//! acos where the letter has atan(x / z) and an unclamped acos), the binormal is the
//! sphere's derivative in phi, B = (-cos phi sin theta, sin phi, cos phi cos theta) (Eq
//! 5.14), and T = B x N, so that N = T x B as Eq 5.12 states (the letter's T = N x B gives
//! -N). B is unit length and normal to N for every theta and phi, the poles included
//! (there atan2(0, 0) = 0 picks one of the frames), so no fallback axis is needed; a zero
//! gradient takes the frame of +y.

use glam::DVec3;

/// (T, B, N): an orthonormal, right-handed frame (N = T x B) around the direction of `n`.
pub fn tangent_frame(n: DVec3) -> (DVec3, DVec3, DVec3) {
    let len = n.length();
    let n = if len > 1e-12 && len.is_finite() { n / len } else { DVec3::Y };
    let theta = n.x.atan2(-n.z);
    let phi = n.y.clamp(-1.0, 1.0).acos();
    let b = DVec3::new(-phi.cos() * theta.sin(), phi.sin(), phi.cos() * theta.cos());
    // Remove rounding's component along n (B is normal to N in exact arithmetic).
    let b = (b - n * b.dot(n)).normalize();
    (b.cross(n), b, n)
}

/// Eq 5.14's frame about the pole `axis` ("x", "y", "z") of a 2D mapping's intermediate
/// surface: the frame of `n` seen in the mapping's (around, along, across) order, rotated
/// back (twin of `tangent_frame_axis` in glsl/lib/tangent.glsl). For an outward normal T
/// points toward +u and B toward -v of the sphere or cylinder mapping about the same axis.
pub fn tangent_frame_axis(n: DVec3, axis: &str) -> (DVec3, DVec3, DVec3) {
    use super::texture_2d::{from_mapping, to_mapping};
    let (t, b, n) = tangent_frame(to_mapping(n, axis));
    (from_mapping(t, axis), from_mapping(b, axis), from_mapping(n, axis))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::effects::texture_2d::intermediate_uv;

    #[test]
    fn the_axis_frame_is_orthonormal_and_follows_u_and_minus_v() {
        for axis in ["x", "y", "z"] {
            for cylinder in [false, true] {
                for k in 0..50 {
                    let a = k as f64 * 0.77 + 0.1;
                    let n = DVec3::new(a.sin() * (1.3 * a).cos(), (0.9 * a).cos(), a.cos() * (1.3 * a).sin() + 0.2)
                        .normalize();
                    let (t, b, m) = tangent_frame_axis(n, axis);
                    assert!((m - n).length() < 1e-12);
                    for (x, y) in [(t, b), (t, m), (b, m)] {
                        assert!(x.dot(y).abs() < 1e-9, "{axis}: not orthogonal");
                    }
                    assert!((t.cross(b) - m).length() < 1e-9, "{axis}: not right-handed");
                    // Radial normal of a sphere (or, for the cylinder, of its axis).
                    let e = 1e-6;
                    let uv = |d: DVec3| intermediate_uv(d, axis, cylinder);
                    let [u0, v0] = uv(n);
                    let [ut, _] = uv(n + t * e);
                    let [_, vb] = uv(n + b * e);
                    let du = (ut - u0 + 0.5).rem_euclid(1.0) - 0.5;
                    assert!(du > 0.0, "{axis} {cylinder}: T against u at {n}");
                    assert!(vb - v0 <= 1e-9, "{axis} {cylinder}: B along +v at {n}");
                }
            }
        }
    }
}
