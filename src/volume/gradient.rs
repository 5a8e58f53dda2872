//! Gradients by central differences (thesis Eq 2.9) and their normalisation (Eq 2.11).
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
    for z in 0..nz {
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

#[cfg(test)]
mod tests {
    use super::*;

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
