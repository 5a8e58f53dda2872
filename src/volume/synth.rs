//! Generators for the thesis's synthetic datasets (Table 1.1). Sizes are parameters so that
//! tests can use small ones; the defaults are the thesis sizes.

use super::{Volume, Voxels};

/// The 60 vertices of a truncated icosahedron (a C60 "bucky ball"): the even permutations of
/// (0, ±1, ±3φ), (±1, ±(2+φ), ±2φ) and (±φ, ±2, ±(2φ+1)).
pub fn truncated_icosahedron() -> Vec<[f64; 3]> {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let bases = [[0.0, 1.0, 3.0 * phi], [1.0, 2.0 + phi, 2.0 * phi], [phi, 2.0, 2.0 * phi + 1.0]];
    let mut out: Vec<[f64; 3]> = Vec::new();
    for b in bases {
        // The three cyclic (even) permutations.
        for r in 0..3 {
            let p = [b[r % 3], b[(r + 1) % 3], b[(r + 2) % 3]];
            for signs in 0..8 {
                let q = [0, 1, 2].map(|a| if signs & (1 << a) != 0 { -p[a] } else { p[a] });
                if !out.iter().any(|o| (0..3).all(|a| (o[a] - q[a]).abs() < 1e-9)) {
                    out.push(q);
                }
            }
        }
    }
    out
}

/// BuckyBall-like: a Gaussian blob at each of the 60 atoms, 8-bit (thesis: 32^3, 8 bit).
pub fn bucky_ball(n: usize) -> Volume {
    let atoms = truncated_icosahedron();
    let radius = (9.0 * ((1.0 + 5f64.sqrt()) / 2.0f64).powi(2) + 1.0).sqrt();
    let scale = 0.36 * n as f64 / radius;
    let sigma = 0.04 * n as f64;
    let c = n as f64 / 2.0;
    let centres: Vec<[f64; 3]> = atoms.iter().map(|a| a.map(|v| c + v * scale)).collect();
    let mut v = Vec::with_capacity(n * n * n);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let p = [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5];
                let d: f64 = centres
                    .iter()
                    .map(|q| {
                        let r2 = (0..3).map(|a| (p[a] - q[a]).powi(2)).sum::<f64>();
                        (-r2 / (2.0 * sigma * sigma)).exp()
                    })
                    .sum();
                v.push((d.min(1.0) * 255.0).round() as u8);
            }
        }
    }
    Volume { name: "bucky".into(), dims: [n; 3], spacing: [1.0; 3], voxels: Voxels::U8(v) }
}

/// Hydrogen-orbital-like: the probability density |psi_320|^2 of the 3d_z2 orbital,
/// proportional to r^4 e^(-2r/3) (3 cos^2 theta - 1)^2 (Bohr radii), over [-16, 16]^3,
/// square-root compressed to 8 bits (thesis AvsHydrogen: 64^3, 8 bit).
pub fn hydrogen(n: usize) -> Volume {
    let half = 16.0;
    let density = |p: [f64; 3]| {
        let r2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        let r = r2.sqrt();
        let ang = if r2 > 0.0 { 3.0 * p[2] * p[2] / r2 - 1.0 } else { 0.0 };
        r2 * r2 * (-2.0 * r / 3.0).exp() * ang * ang
    };
    // Maximum on the z axis at r = 6: 6^4 e^-4 * 4.
    let max = 6f64.powi(4) * (-4f64).exp() * 4.0;
    let mut v = Vec::with_capacity(n * n * n);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let p = [x, y, z].map(|i| ((i as f64 + 0.5) / n as f64 * 2.0 - 1.0) * half);
                v.push(((density(p) / max).clamp(0.0, 1.0).sqrt() * 255.0).round() as u8);
            }
        }
    }
    Volume { name: "hydrogen".into(), dims: [n; 3], spacing: [1.0; 3], voxels: Voxels::U8(v) }
}

/// SphereDist: float signed distance to a sphere of radius 0.35 n, in voxels, positive
/// outside (thesis: 256^3, 32 bit, generated from the parametric sphere).
pub fn sphere_dist(n: usize) -> Volume {
    let c = n as f64 / 2.0;
    let r = 0.35 * n as f64;
    let mut v = Vec::with_capacity(n * n * n);
    for z in 0..n {
        for y in 0..n {
            for x in 0..n {
                let p = [x, y, z].map(|i| i as f64 + 0.5 - c);
                v.push(((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - r) as f32);
            }
        }
    }
    Volume { name: "sphere-dist".into(), dims: [n; 3], spacing: [1.0; 3], voxels: Voxels::F32(v) }
}

/// SphereMeso: a slab of small spheres on a regular grid, as one float distance field in
/// voxels, positive outside (thesis: 256 x 256 x 16, 32 bit, finite surface detail).
pub fn sphere_meso(nx: usize, ny: usize, nz: usize) -> Volume {
    let radius = 0.4 * nz as f64;
    let pitch = (2.5 * radius).max(2.0);
    let mut v = Vec::with_capacity(nx * ny * nz);
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let p = [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5];
                // On a regular grid the nearest centre is the one of the voxel's own cell.
                let cx = ((p[0] / pitch).floor() + 0.5) * pitch;
                let cy = ((p[1] / pitch).floor() + 0.5) * pitch;
                let cz = nz as f64 / 2.0;
                let d = ((p[0] - cx).powi(2) + (p[1] - cy).powi(2) + (p[2] - cz).powi(2)).sqrt() - radius;
                v.push(d as f32);
            }
        }
    }
    Volume { name: "sphere-meso".into(), dims: [nx, ny, nz], spacing: [1.0; 3], voxels: Voxels::F32(v) }
}

/// A test volume of diagonal plateaus: voxel (x, y, z) holds level
/// floor(levels * (x + y + z) / (nx + ny + nz)) of `levels`, spread over [0, 1], so large
/// regions are exactly constant (s_f = s_b, zero gradients) with sharp steps between them.
/// One level gives a constant volume. Stored as `ty`: u8, u16 or i16 over the type's full
/// range; f32 as offset + scale * v (values around 1e6, or denormals, for the hard cases).
pub fn steps(dims: [usize; 3], levels: u32, ty: super::VoxelType, offset: f64, scale: f64) -> Volume {
    use super::VoxelType;
    let [nx, ny, nz] = dims;
    let total = (nx + ny + nz) as f64;
    let levels = levels.max(1);
    let mut unit = Vec::with_capacity(nx * ny * nz);
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let l = ((levels as f64 * (x + y + z) as f64 / total).floor() as u32).min(levels - 1);
                unit.push(if levels == 1 { 0.5 } else { l as f64 / (levels - 1) as f64 });
            }
        }
    }
    let voxels = match ty {
        VoxelType::U8 => Voxels::U8(unit.iter().map(|v| (v * 255.0).round() as u8).collect()),
        VoxelType::U16 => Voxels::U16(unit.iter().map(|v| (v * 65535.0).round() as u16).collect()),
        VoxelType::I16 => Voxels::I16(unit.iter().map(|v| (-32768.0 + v * 65535.0).round() as i16).collect()),
        VoxelType::F32 => Voxels::F32(unit.iter().map(|v| (offset + scale * v) as f32).collect()),
    };
    Volume { name: "steps".into(), dims, spacing: [1.0; 3], voxels }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn truncated_icosahedron_has_60_equidistant_vertices() {
        let v = truncated_icosahedron();
        assert_eq!(v.len(), 60);
        let r0 = (v[0][0].powi(2) + v[0][1].powi(2) + v[0][2].powi(2)).sqrt();
        for p in &v {
            let r = (p[0].powi(2) + p[1].powi(2) + p[2].powi(2)).sqrt();
            assert!((r - r0).abs() < 1e-9);
            // Every vertex has exactly three nearest neighbours at edge length 2.
            let near = v
                .iter()
                .filter(|q| {
                    let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
                    (d - 2.0).abs() < 1e-9
                })
                .count();
            assert_eq!(near, 3);
        }
    }

    #[test]
    fn sphere_dist_is_a_distance() {
        let v = sphere_dist(16);
        let Voxels::F32(d) = &v.voxels else { panic!() };
        // Centre voxel is about -r; a corner is far outside.
        let c = 8 + 16 * (8 + 16 * 8);
        assert!((d[c] - (0.75f32.sqrt() - 5.6)).abs() < 1e-4);
        assert!(d[0] > 0.0);
    }
}
