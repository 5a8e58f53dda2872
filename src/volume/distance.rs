//! Exact Euclidean distance transform of a binary mask with anisotropic spacing
//! (Felzenszwalb and Huttenlocher's separable lower envelope of parabolas, one pass per
//! axis, each line independent). Distances are physical (spacing units). This is how a
//! CTHeadDist-like field is made from any scalar volume, and what empty-space leaping reads
//! (thesis Sects. 2.7, 3.2.4).

/// Squared distance transform of one line: `f` holds squared distances (or INF), sampled
/// every `w` units; returns the lower envelope min_q f(q) + (w (p - q))^2.
fn line(f: &[f64], w: f64, out: &mut [f64], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    let w2 = w * w;
    let mut k = 0usize;
    v[0] = 0;
    z[0] = f64::NEG_INFINITY;
    z[1] = f64::INFINITY;
    let finite = |x: f64| x.is_finite();
    let mut started = finite(f[0]);
    if !started {
        // Skip leading infinite entries: the envelope starts at the first finite one.
        match f.iter().position(|x| finite(*x)) {
            None => {
                out.iter_mut().for_each(|o| *o = f64::INFINITY);
                return;
            }
            Some(q) => {
                v[0] = q;
                started = true;
            }
        }
    }
    debug_assert!(started);
    for q in v[0] + 1..n {
        if !finite(f[q]) {
            continue;
        }
        loop {
            let p = v[k];
            // Intersection of the parabolas rooted at p and q.
            let s = ((f[q] + w2 * (q * q) as f64) - (f[p] + w2 * (p * p) as f64)) / (2.0 * w2 * (q as f64 - p as f64));
            if s <= z[k] && k > 0 {
                k -= 1;
                continue;
            }
            if s <= z[k] {
                // k == 0 and the new parabola dominates from -inf: replace.
                v[0] = q;
                z[0] = f64::NEG_INFINITY;
                z[1] = f64::INFINITY;
                break;
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
            break;
        }
    }
    let mut k = 0;
    for (p, o) in out.iter_mut().enumerate() {
        while z[k + 1] < p as f64 {
            k += 1;
        }
        let d = w * (p as f64 - v[k] as f64);
        *o = f[v[k]] + d * d;
    }
}

/// Distance from every voxel centre to the nearest voxel with `mask` set (0 on those), in
/// physical units; INFINITY everywhere when the mask is empty.
pub fn distance_to(mask: &[bool], dims: [usize; 3], spacing: [f64; 3]) -> Vec<f32> {
    distance_to_with(mask, dims, spacing, &mut |_| {})
}

/// `distance_to`, reporting progress as a fraction in [0, 1] after each slab of lines.
pub fn distance_to_with(mask: &[bool], dims: [usize; 3], spacing: [f64; 3], progress: &mut dyn FnMut(f64)) -> Vec<f32> {
    let [nx, ny, nz] = dims;
    assert_eq!(mask.len(), nx * ny * nz);
    let mut g: Vec<f64> = mask.iter().map(|&m| if m { 0.0 } else { f64::INFINITY }).collect();
    let idx = |x: usize, y: usize, z: usize| x + nx * (y + ny * z);
    for axis in 0..3 {
        let n = dims[axis];
        let mut f = vec![0.0; n];
        let mut out = vec![0.0; n];
        let mut v = vec![0usize; n];
        let mut zz = vec![0.0; n + 1];
        let (a, b) = match axis {
            0 => (ny, nz),
            1 => (nx, nz),
            _ => (nx, ny),
        };
        for j in 0..b {
            progress((axis as f64 + j as f64 / b as f64) / 3.0);
            for i in 0..a {
                let at = |t: usize| match axis {
                    0 => idx(t, i, j),
                    1 => idx(i, t, j),
                    _ => idx(i, j, t),
                };
                for t in 0..n {
                    f[t] = g[at(t)];
                }
                line(&f, spacing[axis], &mut out, &mut v, &mut zz);
                for t in 0..n {
                    g[at(t)] = out[t];
                }
            }
        }
    }
    progress(1.0);
    g.into_iter().map(|d| d.sqrt() as f32).collect()
}

/// Signed distance to the mask boundary: positive outside (distance to the nearest inside
/// voxel), negative inside (minus the distance to the nearest outside voxel).
pub fn signed_distance(mask: &[bool], dims: [usize; 3], spacing: [f64; 3]) -> Vec<f32> {
    signed_distance_with(mask, dims, spacing, &mut |_| {})
}

/// `signed_distance`, reporting progress as a fraction in [0, 1].
pub fn signed_distance_with(
    mask: &[bool],
    dims: [usize; 3],
    spacing: [f64; 3],
    progress: &mut dyn FnMut(f64),
) -> Vec<f32> {
    let outside = distance_to_with(mask, dims, spacing, &mut |f| progress(0.5 * f));
    let inv: Vec<bool> = mask.iter().map(|m| !m).collect();
    let inside = distance_to_with(&inv, dims, spacing, &mut |f| progress(0.5 + 0.5 * f));
    outside.iter().zip(&inside).zip(mask).map(|((o, i), &m)| if m { -*i } else { *o }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(mask: &[bool], dims: [usize; 3], s: [f64; 3]) -> Vec<f32> {
        let [nx, ny, nz] = dims;
        let mut out = vec![f32::INFINITY; mask.len()];
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let mut best = f64::INFINITY;
                    for (k, &m) in mask.iter().enumerate() {
                        if m {
                            let (qx, qy, qz) = (k % nx, (k / nx) % ny, k / (nx * ny));
                            let d = ((x as f64 - qx as f64) * s[0]).powi(2)
                                + ((y as f64 - qy as f64) * s[1]).powi(2)
                                + ((z as f64 - qz as f64) * s[2]).powi(2);
                            best = best.min(d);
                        }
                    }
                    out[x + nx * (y + ny * z)] = best.sqrt() as f32;
                }
            }
        }
        out
    }

    #[test]
    fn matches_brute_force_with_anisotropic_spacing() {
        let dims = [9, 7, 5];
        let mut seed = 12345u32;
        for spacing in [[1.0, 1.0, 1.0], [1.0, 1.0, 2.0], [0.5, 3.0, 1.5]] {
            for density in [2u32, 10, 40] {
                let mask: Vec<bool> = (0..dims[0] * dims[1] * dims[2])
                    .map(|_| {
                        seed = seed.wrapping_mul(1664525).wrapping_add(1013904223);
                        (seed >> 16) % 100 < density
                    })
                    .collect();
                let a = distance_to(&mask, dims, spacing);
                let b = brute(&mask, dims, spacing);
                for (x, y) in a.iter().zip(&b) {
                    assert!((x - y).abs() < 1e-5 || (x.is_infinite() && y.is_infinite()), "{x} vs {y} at {spacing:?}");
                }
            }
        }
    }

    #[test]
    fn progress_rises_to_one_and_changes_nothing() {
        let dims = [7, 5, 4];
        let mask: Vec<bool> = (0..140).map(|i| i % 11 == 0).collect();
        let mut seen = Vec::new();
        let d = signed_distance_with(&mask, dims, [1.0, 2.0, 0.5], &mut |f| seen.push(f));
        assert_eq!(d, signed_distance(&mask, dims, [1.0, 2.0, 0.5]));
        assert!(seen.windows(2).all(|w| w[0] <= w[1]), "{seen:?}");
        assert_eq!(seen.last(), Some(&1.0));
    }

    #[test]
    fn empty_and_full_masks() {
        let d = distance_to(&[false; 8], [2, 2, 2], [1.0; 3]);
        assert!(d.iter().all(|v| v.is_infinite()));
        let d = signed_distance(&[true; 8], [2, 2, 2], [1.0; 3]);
        assert!(d.iter().all(|v| v.is_infinite() && *v < 0.0));
    }
}
