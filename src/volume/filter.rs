//! The reconstruction filters of thesis Sect. 2.2 in f64, with the GPU's addressing: texel
//! centres at (i + 0.5) / n and clamp-to-edge. Twins of `reconstruct` in glsl/lib/volume.glsl;
//! the trilinear filter is `super::trilinear_lerp`.

/// A reconstruction kernel, resolved from a scene (`reconstruction`, `cubic_b`, `cubic_c`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kernel {
    /// Eq 2.3.
    Nearest,
    /// Eq 2.4.
    Trilinear,
    /// Mitchell-Netravali's BC cubic (Eq 2.5) over 4 x 4 x 4 voxels.
    Cubic { b: f64, c: f64 },
}

/// Mitchell-Netravali's BC-spline kernel k_{B,C}(t) (thesis Eq 2.5, [MN88]). The thesis
/// prints the |t|^2 coefficient of the inner piece as (18 + 12B + 6C); [MN88] has
/// (-18 + 12B + 6C), without which the kernel is not continuous at |t| = 1: we follow [MN88].
pub fn mitchell_netravali(b: f64, c: f64, t: f64) -> f64 {
    let x = t.abs();
    let k = if x < 1.0 {
        (12.0 - 9.0 * b - 6.0 * c) * x * x * x + (-18.0 + 12.0 * b + 6.0 * c) * x * x + (6.0 - 2.0 * b)
    } else if x < 2.0 {
        (-b - 6.0 * c) * x * x * x + (6.0 * b + 30.0 * c) * x * x + (-12.0 * b - 48.0 * c) * x + (8.0 * b + 24.0 * c)
    } else {
        0.0
    };
    k / 6.0
}

/// The weights of the four voxels i - 1, i, i + 1, i + 2 at fraction f in [0, 1) past voxel i
/// (the sum of Eq 2.5's l = -1..2 terms along one axis).
pub fn cubic_weights(b: f64, c: f64, f: f64) -> [f64; 4] {
    [-1.0, 0.0, 1.0, 2.0].map(|l| mitchell_netravali(b, c, l - f))
}

/// The voxel index nearest to texture coordinate `tc` on an axis of `n` voxels (Eq 2.3: the
/// voxel coordinate tc n - 0.5 rounded, floor(tc n)), clamped to the edge.
pub fn nearest_index(n: usize, tc: f64) -> usize {
    ((tc * n as f64).floor().max(0.0) as usize).min(n - 1)
}

/// Reconstruct a field of `dims` voxels, read through `fetch` (a linear voxel index), at
/// texture coordinate `tc` with `kernel`.
pub fn reconstruct(kernel: Kernel, dims: [usize; 3], tc: [f64; 3], fetch: impl Fn(usize) -> f64) -> f64 {
    let idx = |x: usize, y: usize, z: usize| x + dims[0] * (y + dims[1] * z);
    match kernel {
        Kernel::Nearest => {
            let [x, y, z] = [0, 1, 2].map(|a| nearest_index(dims[a], tc[a]));
            fetch(idx(x, y, z))
        }
        Kernel::Trilinear => super::trilinear_lerp(dims, tc, fetch),
        Kernel::Cubic { b, c } => {
            // Per axis: the voxel below, the four taps (clamped to the edge) and their weights.
            let mut taps = [[0usize; 4]; 3];
            let mut w = [[0f64; 4]; 3];
            for a in 0..3 {
                let u = tc[a] * dims[a] as f64 - 0.5;
                let i = u.floor();
                w[a] = cubic_weights(b, c, u - i);
                for (l, t) in taps[a].iter_mut().enumerate() {
                    *t = (i as i64 - 1 + l as i64).clamp(0, dims[a] as i64 - 1) as usize;
                }
            }
            let mut sum = 0.0;
            for (kz, z) in taps[2].iter().enumerate() {
                for (ky, y) in taps[1].iter().enumerate() {
                    for (kx, x) in taps[0].iter().enumerate() {
                        sum += w[0][kx] * w[1][ky] * w[2][kz] * fetch(idx(*x, *y, *z));
                    }
                }
            }
            sum
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubic_interpolates_at_c_half_b_zero_and_blurs_as_bspline() {
        // Catmull-Rom (B = 0, C = 0.5) interpolates: weight 1 on the voxel at f = 0.
        assert_eq!(cubic_weights(0.0, 0.5, 0.0), [0.0, 1.0, 0.0, 0.0]);
        // The B-spline (B = 1, C = 0) at f = 0: 1/6, 4/6, 1/6.
        let w = cubic_weights(1.0, 0.0, 0.0);
        assert!((w[0] - 1.0 / 6.0).abs() < 1e-15 && (w[1] - 4.0 / 6.0).abs() < 1e-15 && w[3] == 0.0);
    }

    #[test]
    fn nearest_rounds_to_the_voxel_whose_cell_holds_tc() {
        assert_eq!(nearest_index(4, 0.0), 0);
        assert_eq!(nearest_index(4, 0.2499), 0);
        assert_eq!(nearest_index(4, 0.25), 1);
        assert_eq!(nearest_index(4, 1.0), 3);
    }

    #[test]
    fn every_kernel_is_exact_at_a_constant_and_cubic_clamps_to_the_edge() {
        for k in [Kernel::Nearest, Kernel::Trilinear, Kernel::Cubic { b: 1.0 / 3.0, c: 1.0 / 3.0 }] {
            let v = reconstruct(k, [3, 4, 5], [0.01, 0.5, 0.99], |_| 0.25);
            assert!((v - 0.25).abs() < 1e-15, "{k:?}: {v}");
        }
    }
}
