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
