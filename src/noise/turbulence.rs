//! Turbulence, the higher-order noise primitive of thesis Eq 4.2:
//! `turbulence(p) = sum_i abs(noise(2^i p) / 2^i)` over i in 0..octaves.

use super::perlin::{perlin3, perlin4};

/// Octaves past this many are not evaluated: each would add at most 1.1 * 2^-64, far below
/// f32 (and f64) resolution of the sum. Keeps `octaves = u32::MAX` cheap and keeps `2^i p`
/// finite in the GLSL twin, which uses the same cap.
pub const MAX_OCTAVES: u32 = 64;

/// 3D turbulence (thesis Eq 4.2): `sum_{i < octaves} |perlin3(2^i p)| / 2^i`. Non-negative,
/// at most about 1.1 * (2 - 2^(1 - octaves)); 0 octaves give 0.
pub fn turbulence3(p: [f64; 3], octaves: u32) -> f64 {
    let mut sum = 0.0;
    let mut scale = 1.0;
    for _ in 0..octaves.min(MAX_OCTAVES) {
        // Scaling by a power of two is exact in floating point.
        sum += perlin3([p[0] * scale, p[1] * scale, p[2] * scale]).abs() / scale;
        scale *= 2.0;
    }
    sum
}

/// 4D turbulence (thesis Eq 4.2 over [`perlin4`]; all four axes, time included, are scaled).
pub fn turbulence4(p: [f64; 4], octaves: u32) -> f64 {
    let mut sum = 0.0;
    let mut scale = 1.0;
    for _ in 0..octaves.min(MAX_OCTAVES) {
        sum += perlin4([p[0] * scale, p[1] * scale, p[2] * scale, p[3] * scale]).abs() / scale;
        scale *= 2.0;
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::perlin::tests::Rng;

    #[test]
    fn one_octave_is_the_absolute_noise() {
        let mut r = Rng::new(11);
        for _ in 0..2000 {
            let p = [r.range(-20.0, 20.0), r.range(-20.0, 20.0), r.range(-20.0, 20.0)];
            let w = r.range(-20.0, 20.0);
            assert_eq!(turbulence3(p, 1), perlin3(p).abs());
            assert_eq!(turbulence4([p[0], p[1], p[2], w], 1), perlin4([p[0], p[1], p[2], w]).abs());
            assert_eq!(turbulence3(p, 0), 0.0);
            assert_eq!(turbulence4([p[0], p[1], p[2], w], 0), 0.0);
        }
    }

    #[test]
    fn octaves_double_the_frequency_and_halve_the_amplitude() {
        // Catches 1/i for 1/2^i, a missing abs, or frequencies not doubling.
        let p = [0.3, 1.7, -2.2];
        let expect: f64 = (0..3)
            .map(|i| perlin3([p[0] * 2f64.powi(i), p[1] * 2f64.powi(i), p[2] * 2f64.powi(i)]).abs() / 2f64.powi(i))
            .sum();
        assert!((turbulence3(p, 3) - expect).abs() < 1e-15);
        let q = [0.3, 1.7, -2.2, 5.1];
        let expect: f64 = (0..3)
            .map(|i| {
                let s = 2f64.powi(i);
                perlin4([q[0] * s, q[1] * s, q[2] * s, q[3] * s]).abs() / s
            })
            .sum();
        assert!((turbulence4(q, 3) - expect).abs() < 1e-15);
    }

    #[test]
    fn eight_octaves_are_bounded_and_finite() {
        let bound = 1.1 * (2.0 - 2f64.powi(-7));
        let mut r = Rng::new(12);
        let mut hi: f64 = 0.0;
        for _ in 0..20_000 {
            let p = [r.range(-100.0, 100.0), r.range(-100.0, 100.0), r.range(-100.0, 100.0)];
            let t3 = turbulence3(p, 8);
            let t4 = turbulence4([p[0], p[1], p[2], p[0] - p[1]], 8);
            assert!((0.0..=bound).contains(&t3) && (0.0..=bound).contains(&t4), "{t3} {t4}");
            hi = hi.max(t3);
        }
        assert!(hi > 0.5, "turbulence never rises: {hi}");
        for big in [1e6 + 0.1, -1e6 - 0.1, 1e30, -1e30, f64::MAX] {
            assert!(turbulence3([big, 0.3, big], 8).is_finite());
            assert!(turbulence4([big, 0.3, big, 0.7], 8).is_finite());
            assert!(turbulence3([0.3, big, 0.2], u32::MAX).is_finite());
        }
    }
}
