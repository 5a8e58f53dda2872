//! Perlin's improved gradient noise in 3D and 4D: thesis Eq 4.1, `noise(p)` = a repeatable
//! pseudo-random scalar in about [-1, 1] (Sect. 4.1: repeatable, known range, band-limited),
//! evaluated locally as in Sect. 4.1.2 from a permutation table and a gradient set.
//!
//! The model is Ken Perlin's "Improving Noise" (SIGGRAPH 2002): the doubled 256-entry
//! permutation, the quintic fade, and gradients picked by `hash & 15` from the 12 directions to
//! the edge midpoints of a cube (four repeated to make 16). The 4D version (time as the fourth
//! axis, for the animation of Sect. 4.4) picks one of the 32 directions to the edge midpoints of
//! a tesseract by `hash & 31`: (0, ±1, ±1, ±1) and its permutations.

use super::lattice::{fade, lerp, split, P};

/// Gradient dot offset for 3D: `hash & 15` selects one of the 12 cube-edge directions
/// (1,1,0), (-1,1,0), ..., (0,-1,-1), with (1,1,0), (-1,1,0), (0,-1,1), (0,-1,-1) repeated
/// (Perlin 2002), dotted with the offset (x, y, z) from the corner.
#[inline]
fn grad3(hash: u8, x: f64, y: f64, z: f64) -> f64 {
    let h = hash & 15;
    let u = if h < 8 { x } else { y };
    let v = if h < 4 {
        y
    } else if h == 12 || h == 14 {
        x
    } else {
        z
    };
    (if h & 1 == 0 { u } else { -u }) + (if h & 2 == 0 { v } else { -v })
}

/// Gradient dot offset for 4D: `hash & 31` selects one of the 32 tesseract-edge directions.
/// Bits 3-4 name the axis whose component is 0 (x, y, z, w); bits 2, 1, 0 the signs of the
/// remaining three components in order.
#[inline]
fn grad4(hash: u8, x: f64, y: f64, z: f64, w: f64) -> f64 {
    let h = hash & 31;
    let (a, b, c) = match h >> 3 {
        0 => (y, z, w),
        1 => (x, z, w),
        2 => (x, y, w),
        _ => (x, y, z),
    };
    (if h & 4 == 0 { a } else { -a }) + (if h & 2 == 0 { b } else { -b }) + (if h & 1 == 0 { c } else { -c })
}

/// 3D improved noise (thesis Eq 4.1). Range about [-1, 1], exactly 0 at lattice points,
/// period 256 in every axis, C2-continuous. Any finite input gives a finite value: the cell
/// index is reduced modulo 256 in f64, so coordinates up to f64::MAX hash correctly; past
/// 2^52 a coordinate is an integer and lies on the lattice in its axis. A non-finite input
/// gives 0.
pub fn perlin3(p: [f64; 3]) -> f64 {
    if !p.iter().all(|c| c.is_finite()) {
        return 0.0;
    }
    let (xi, x) = split(p[0]);
    let (yi, y) = split(p[1]);
    let (zi, z) = split(p[2]);
    let (u, v, w) = (fade(x), fade(y), fade(z));
    // Hash the eight corners (Perlin 2002): P[P[P[X] + Y] + Z], every index below 512.
    let a = P[xi] as usize + yi;
    let aa = P[a] as usize + zi;
    let ab = P[a + 1] as usize + zi;
    let b = P[xi + 1] as usize + yi;
    let ba = P[b] as usize + zi;
    let bb = P[b + 1] as usize + zi;
    lerp(
        w,
        lerp(
            v,
            lerp(u, grad3(P[aa], x, y, z), grad3(P[ba], x - 1.0, y, z)),
            lerp(u, grad3(P[ab], x, y - 1.0, z), grad3(P[bb], x - 1.0, y - 1.0, z)),
        ),
        lerp(
            v,
            lerp(u, grad3(P[aa + 1], x, y, z - 1.0), grad3(P[ba + 1], x - 1.0, y, z - 1.0)),
            lerp(u, grad3(P[ab + 1], x, y - 1.0, z - 1.0), grad3(P[bb + 1], x - 1.0, y - 1.0, z - 1.0)),
        ),
    )
}

/// Scale of the 4D noise so that its range is about [-1, 1] like the 3D one: the 4D
/// gradients have length sqrt(3) against the 3D ones' sqrt(2), and the raw 4D sum peaks
/// near 1.27 (found by hill-climbing from the largest of 2e6 random samples; the 3D one
/// peaks near 1.0), so the scaled 4D noise peaks near 0.96. 0.75 is exact in f32. The GLSL
/// twin uses the same constant (`NOISE4_SCALE`).
pub const NOISE4_SCALE: f64 = 0.75;

/// 4D improved noise (thesis Eq 4.1 in four dimensions; the fourth axis is time for the
/// animated textures of Sect. 4.4). Range about [-1, 1], 0 at lattice points, period 256 in
/// every axis; the same large-coordinate and non-finite rules as [`perlin3`].
pub fn perlin4(p: [f64; 4]) -> f64 {
    if !p.iter().all(|c| c.is_finite()) {
        return 0.0;
    }
    let (xi, x) = split(p[0]);
    let (yi, y) = split(p[1]);
    let (zi, z) = split(p[2]);
    let (wi, w) = split(p[3]);
    // Corner (dx, dy, dz, dw) hashes to P[P[P[P[X+dx] + Y+dy] + Z+dz] + W+dw]; corner index
    // bit 0 is dx, bit 1 dy, bit 2 dz, bit 3 dw.
    let mut g = [0.0; 16];
    for (n, gn) in g.iter_mut().enumerate() {
        let (dx, dy, dz, dw) = (n & 1, (n >> 1) & 1, (n >> 2) & 1, (n >> 3) & 1);
        let h = P[P[P[P[xi + dx] as usize + yi + dy] as usize + zi + dz] as usize + wi + dw];
        *gn = grad4(h, x - dx as f64, y - dy as f64, z - dz as f64, w - dw as f64);
    }
    let (fx, fy, fz, fw) = (fade(x), fade(y), fade(z), fade(w));
    // Interpolate along x, then y, z, w, halving the corner set each time.
    let mut m = 16;
    for t in [fx, fy, fz, fw] {
        m /= 2;
        for k in 0..m {
            g[k] = lerp(t, g[2 * k], g[2 * k + 1]);
        }
    }
    NOISE4_SCALE * g[0]
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A small deterministic generator (xorshift64*) for test points, no crate needed.
    pub(crate) struct Rng(u64);
    impl Rng {
        pub(crate) fn new(seed: u64) -> Self {
            Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
        }
        pub(crate) fn unit(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
        pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
            lo + (hi - lo) * self.unit()
        }
    }

    fn p3(r: &mut Rng, lo: f64, hi: f64) -> [f64; 3] {
        [r.range(lo, hi), r.range(lo, hi), r.range(lo, hi)]
    }
    fn p4(r: &mut Rng, lo: f64, hi: f64) -> [f64; 4] {
        [r.range(lo, hi), r.range(lo, hi), r.range(lo, hi), r.range(lo, hi)]
    }

    #[test]
    #[allow(clippy::approx_constant)] // 3.14 is the reference's input, not pi.
    fn matches_perlins_reference_value() {
        // The value Perlin's Java ImprovedNoise gives at (3.14, 42, 7), quoted by its ports:
        // catches a wrong table entry, gradient or corner order.
        let n = perlin3([3.14, 42.0, 7.0]);
        assert!((n - 0.136_919_958_784).abs() < 1e-9, "{n}");
    }

    #[test]
    fn zero_at_lattice_points() {
        let mut r = Rng::new(1);
        for _ in 0..2000 {
            let i = [r.range(-600.0, 600.0).floor(), r.range(-600.0, 600.0).floor(), r.range(-600.0, 600.0).floor()];
            assert_eq!(perlin3(i), 0.0, "{i:?}");
            let w = r.range(-600.0, 600.0).floor();
            assert_eq!(perlin4([i[0], i[1], i[2], w]), 0.0);
        }
        for big in [1e6, -1e6, 2f64.powi(53), -(2f64.powi(60)), 1e30, f64::MAX] {
            assert_eq!(perlin3([big, big, big]), 0.0);
            assert_eq!(perlin4([big, 3.0, big, -7.0]), 0.0);
        }
    }

    #[test]
    fn range_is_about_minus_one_to_one() {
        let mut r = Rng::new(2);
        let (mut lo3, mut hi3, mut lo4, mut hi4, mut sum3) = (0f64, 0f64, 0f64, 0f64, 0.0);
        let n = 200_000;
        for _ in 0..n {
            let a = perlin3(p3(&mut r, -300.0, 300.0));
            let b = perlin4(p4(&mut r, -300.0, 300.0));
            assert!(a.abs() <= 1.1 && b.abs() <= 1.1, "{a} {b}");
            (lo3, hi3, lo4, hi4) = (lo3.min(a), hi3.max(a), lo4.min(b), hi4.max(b));
            sum3 += a;
        }
        // Not degenerate: the range is used, and the mean is near 0.
        assert!(lo3 < -0.7 && hi3 > 0.7, "3D range [{lo3}, {hi3}]");
        assert!(lo4 < -0.6 && hi4 > 0.6, "4D range [{lo4}, {hi4}]");
        assert!((sum3 / n as f64).abs() < 0.02);
    }

    /// |n(p + e d) - n(p)| <= K e along random unit-axis and diagonal steps, also across
    /// lattice planes and far from the origin.
    fn check_lipschitz(centre_lo: f64, centre_hi: f64, seed: u64) {
        const K: f64 = 8.0;
        let e = 1e-6;
        let mut r = Rng::new(seed);
        for s in 0..20_000 {
            let mut p = p3(&mut r, centre_lo, centre_hi);
            let mut q = p4(&mut r, centre_lo, centre_hi);
            if s % 4 == 0 {
                // Straddle a lattice plane.
                p[s % 3] = p[s % 3].round() - e / 2.0;
                q[s % 4] = q[s % 4].round() - e / 2.0;
            }
            let d: [f64; 4] = [r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0), r.range(-1.0, 1.0)];
            let p2 = [p[0] + e * d[0], p[1] + e * d[1], p[2] + e * d[2]];
            let q2 = [q[0] + e * d[0], q[1] + e * d[1], q[2] + e * d[2], q[3] + e * d[3]];
            let (a, b) = (perlin3(p), perlin3(p2));
            assert!((a - b).abs() <= K * 2.0 * e, "3D jump at {p:?}: {a} vs {b}");
            let (a, b) = (perlin4(q), perlin4(q2));
            assert!((a - b).abs() <= K * 2.0 * e, "4D jump at {q:?}: {a} vs {b}");
        }
    }

    #[test]
    fn continuous_near_the_origin() {
        check_lipschitz(-10.0, 10.0, 3);
    }

    #[test]
    fn continuous_near_one_million() {
        check_lipschitz(1e6 - 10.0, 1e6 + 10.0, 4);
        check_lipschitz(-1e6 - 10.0, -1e6 + 10.0, 5);
    }

    #[test]
    fn deterministic() {
        let mut r = Rng::new(6);
        for _ in 0..1000 {
            let p = p3(&mut r, -50.0, 50.0);
            assert_eq!(perlin3(p).to_bits(), perlin3(p).to_bits());
            let q = p4(&mut r, -50.0, 50.0);
            assert_eq!(perlin4(q).to_bits(), perlin4(q).to_bits());
        }
    }

    #[test]
    fn period_is_256_in_every_axis() {
        let mut r = Rng::new(7);
        for _ in 0..5000 {
            let p = p3(&mut r, -300.0, 300.0);
            let q = p4(&mut r, -300.0, 300.0);
            let n3 = perlin3(p);
            let n4 = perlin4(q);
            for axis in 0..4 {
                for k in [1.0, -1.0, 3906.0] {
                    if axis < 3 {
                        let mut p2 = p;
                        p2[axis] += 256.0 * k;
                        assert!((perlin3(p2) - n3).abs() < 1e-9, "{p:?} axis {axis} k {k}");
                    }
                    let mut q2 = q;
                    q2[axis] += 256.0 * k;
                    assert!((perlin4(q2) - n4).abs() < 1e-9, "{q:?} axis {axis} k {k}");
                }
            }
            let all = [p[0] + 256.0, p[1] + 256.0, p[2] + 256.0];
            assert!((perlin3(all) - n3).abs() < 1e-9);
        }
    }

    #[test]
    fn every_axis_matters_and_no_shorter_period() {
        // A hash that ignored an axis, or wrapped early (e.g. & 127), would pass the period
        // test; this one would not.
        let mut r = Rng::new(8);
        for shift in [1.0, 64.0, 128.0] {
            for axis in 0..4 {
                let mut differs3 = 0;
                let mut differs4 = 0;
                for _ in 0..200 {
                    let p = p3(&mut r, 0.0, 256.0);
                    let q = p4(&mut r, 0.0, 256.0);
                    if axis < 3 {
                        let mut p2 = p;
                        p2[axis] += shift;
                        differs3 += ((perlin3(p2) - perlin3(p)).abs() > 1e-6) as u32;
                    }
                    let mut q2 = q;
                    q2[axis] += shift;
                    differs4 += ((perlin4(q2) - perlin4(q)).abs() > 1e-6) as u32;
                }
                assert!(axis == 3 || differs3 > 150, "3D axis {axis} shift {shift}: {differs3}");
                assert!(differs4 > 150, "4D axis {axis} shift {shift}: {differs4}");
            }
        }
    }

    #[test]
    fn reduce_offset_gives_the_same_noise() {
        use super::super::lattice::reduce_offset;
        let o = 1e6 + 0.3;
        let ro = reduce_offset(o);
        assert!(ro < 256.0 && (ro - 64.3).abs() < 1e-6);
        let mut r = Rng::new(9);
        for _ in 0..2000 {
            let p = p3(&mut r, -5.0, 5.0);
            let far = perlin3([p[0] + o, p[1] + o, p[2] + o]);
            let near = perlin3([p[0] + ro, p[1] + ro, p[2] + ro]);
            assert!((far - near).abs() < 1e-9, "{p:?}: {far} vs {near}");
            let q = p4(&mut r, -5.0, 5.0);
            let far = perlin4([q[0] + o, q[1], q[2] - o, q[3] + o]);
            let near = perlin4([q[0] + ro, q[1], q[2] - ro, q[3] + ro]);
            assert!((far - near).abs() < 1e-9);
        }
    }

    #[test]
    fn finite_for_extreme_inputs() {
        let vals = [0.0, 0.5, 1e6 + 0.25, -1e6 - 0.25, 1e6, -1e6, 1e30, -1e30, 2f64.powi(52) + 0.5, f64::MAX, f64::MIN];
        for &a in &vals {
            for &b in &vals {
                for &c in &vals {
                    assert!(perlin3([a, b, c]).is_finite(), "{a} {b} {c}");
                    assert!(perlin4([a, b, c, a]).is_finite());
                    assert!(perlin4([c, a, b, 0.3]).is_finite());
                }
            }
        }
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(perlin3([0.5, bad, 0.5]), 0.0);
            assert_eq!(perlin4([0.5, 0.5, 0.5, bad]), 0.0);
        }
    }
}
