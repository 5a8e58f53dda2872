//! Gradients by central differences (thesis Eq 2.9), the 26-neighbour Sobel-weighted
//! estimator (Eq 2.10), and their normalisation (Eq 2.11).
//!
//! Differences are taken in physical units (divided by the voxel spacing), so the gradient
//! is already in world space for an anisotropic volume and needs no inverse-transpose
//! texture matrix. On the border one-sided differences are used. A zero gradient (flat
//! region, plateau of a distance field) stays the zero vector: it is never normalised.

use super::Field;

/// Un-normalised world-space gradient at every voxel.
pub fn central_differences(field: &Field) -> Vec<[f32; 3]> {
    let [nx, ny, nz] = field.dims;
    let mut out = vec![[0f32; 3]; field.values.len()];
    let n = [nx, ny, nz];
    // Slice z of the output, on the host's threads.
    super::par::for_each_slice(&mut out, nx * ny, 0, |z, slice| {
        for y in 0..ny {
            for x in 0..nx {
                let p = [x, y, z];
                let mut g = [0f32; 3];
                for a in 0..3 {
                    if n[a] < 2 {
                        continue;
                    }
                    let mut lo = p;
                    let mut hi = p;
                    lo[a] = p[a].saturating_sub(1);
                    hi[a] = (p[a] + 1).min(n[a] - 1);
                    let d = (hi[a] - lo[a]) as f64 * field.spacing[a];
                    let diff = field.at(hi[0], hi[1], hi[2]) as f64 - field.at(lo[0], lo[1], lo[2]) as f64;
                    g[a] = (diff / d) as f32;
                }
                slice[x + nx * y] = g;
            }
        }
    });
    out
}

/// Un-normalised world-space gradient at every voxel from the 26 neighbours (thesis Eq 2.10):
/// the difference across the voxel on each axis, summed over the 3 x 3 neighbourhood of the
/// other two axes with Sobel's 1-2-1 weights (Eq 2.10 as printed sums them unweighted; the
/// weights favour the central row, which keeps the estimator closer to the 6-neighbour one
/// on smooth data) and divided by their sum, 16. Where the neighbourhood leaves the volume
/// (a border voxel) the 6-neighbour central differences are used, as the thesis prescribes
/// ("this 26 connected method will not correctly process a volume dataset's borders").
pub fn sobel(field: &Field) -> Vec<[f32; 3]> {
    let n = field.dims;
    let mut out = central_differences(field);
    if n.iter().any(|&k| k < 3) {
        return out;
    }
    const W: [f64; 3] = [1.0, 2.0, 1.0];
    for z in 1..n[2] - 1 {
        for y in 1..n[1] - 1 {
            for x in 1..n[0] - 1 {
                let p = [x, y, z];
                let mut g = [0f32; 3];
                for (a, ga) in g.iter_mut().enumerate() {
                    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
                    let mut sum = 0.0;
                    for (j, wj) in W.iter().enumerate() {
                        for (k, wk) in W.iter().enumerate() {
                            let mut hi = p;
                            hi[b] = p[b] + j - 1;
                            hi[c] = p[c] + k - 1;
                            let mut lo = hi;
                            hi[a] += 1;
                            lo[a] -= 1;
                            let diff = field.at(hi[0], hi[1], hi[2]) as f64 - field.at(lo[0], lo[1], lo[2]) as f64;
                            sum += wj * wk * diff;
                        }
                    }
                    *ga = (sum / (16.0 * 2.0 * field.spacing[a])) as f32;
                }
                out[field.index(x, y, z)] = g;
            }
        }
    }
    out
}

/// Unit normal of a gradient, or zero when its length is below `1e-12` (Eq 2.11 guarded).
pub fn normalize(g: [f32; 3]) -> [f32; 3] {
    let l = ((g[0] as f64).powi(2) + (g[1] as f64).powi(2) + (g[2] as f64).powi(2)).sqrt();
    if l < 1e-12 || !l.is_finite() {
        [0.0; 3]
    } else {
        g.map(|c| (c as f64 / l) as f32)
    }
}

/// Unit (or zero) gradient normals of a field.
pub fn normals(field: &Field) -> Vec<[f32; 3]> {
    central_differences(field).into_iter().map(normalize).collect()
}

/// Unit (or zero) Sobel gradient normals of a field (`sobel`).
pub fn normals_sobel(field: &Field) -> Vec<[f32; 3]> {
    sobel(field).into_iter().map(normalize).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sobel_is_exact_on_a_linear_ramp_and_differs_from_central_on_a_diagonal_kink() {
        let dims = [5, 4, 3];
        let spacing = [1.0, 2.0, 0.5];
        let ramp = |x: usize, y: usize, z: usize| 0.1 * x as f32 + 0.1 * y as f32 + 0.01 * z as f32;
        let values = (0..60).map(|i| ramp(i % 5, (i / 5) % 4, i / 20)).collect();
        let f = Field { dims, spacing, values };
        for g in sobel(&f) {
            assert!((g[0] - 0.1).abs() < 1e-5 && (g[1] - 0.05).abs() < 1e-5 && (g[2] - 0.02).abs() < 1e-5, "{g:?}");
        }
        // One hot voxel: at its x neighbour's y neighbour, central differences see nothing
        // on x, the 26-neighbour estimator does.
        let mut values = vec![0f32; 125];
        values[2 + 5 * (2 + 5 * 2)] = 1.0;
        let f = Field { dims: [5; 3], spacing: [1.0; 3], values };
        let i = f.index(1, 1, 2);
        assert_eq!(central_differences(&f)[i], [0.0; 3]);
        let s = sobel(&f)[i];
        assert!(s[0] > 0.0 && s[1] > 0.0 && s[2] == 0.0, "{s:?}");
    }

    #[test]
    fn linear_ramp_has_exact_gradient_with_spacing() {
        let dims = [5, 4, 3];
        let spacing = [1.0, 2.0, 0.5];
        let mut values = vec![0f32; 60];
        for z in 0..3 {
            for y in 0..4 {
                for x in 0..5 {
                    values[x + 5 * (y + 4 * z)] = 0.1 * x as f32 + 0.05 * (y as f32 * 2.0) + 0.02 * (z as f32 * 0.5);
                }
            }
        }
        let f = Field { dims, spacing, values };
        for g in central_differences(&f) {
            assert!((g[0] - 0.1).abs() < 1e-5 && (g[1] - 0.05).abs() < 1e-5 && (g[2] - 0.02).abs() < 1e-5, "{g:?}");
        }
    }

    #[test]
    fn constant_field_gives_zero_normals_not_nan() {
        let f = Field { dims: [3, 3, 1], spacing: [1.0; 3], values: vec![0.5; 9] };
        for n in normals(&f) {
            assert_eq!(n, [0.0; 3]);
        }
    }
}
