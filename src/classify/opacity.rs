//! Opacity correction for the sample distance, thesis Eq 2.20:
//! alpha' = 1 - (1 - alpha)^(dt / ds).
//!
//! Evaluated as -expm1(r * log1p(-alpha)), which keeps its digits for tiny alpha (1e-6) and
//! tiny or huge ratios r, and is defined at the ends: alpha <= 0 gives 0, alpha >= 1 gives 1
//! (the letter of 2.20 would raise 0 to the power r, and pow of a negative base is undefined).
//! The GLSL twin is `correct_opacity` in glsl/lib/opacity.glsl.

/// Corrected opacity for step ratio `r = dt / ds` (r >= 0).
pub fn correct_opacity(alpha: f64, r: f64) -> f64 {
    if alpha.is_nan() || r.is_nan() {
        return 0.0;
    }
    if alpha <= 0.0 || r <= 0.0 {
        return 0.0;
    }
    if alpha >= 1.0 {
        return 1.0;
    }
    (-(r * (-alpha).ln_1p()).exp_m1()).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_letter_of_eq_2_20_where_that_is_exact() {
        for &a in &[0.01, 0.1, 0.5, 0.9] {
            for &r in &[0.25, 0.5, 1.0, 2.0, 8.0] {
                let letter = 1.0 - (1.0f64 - a).powf(r);
                assert!((correct_opacity(a, r) - letter).abs() < 1e-14);
            }
        }
    }

    #[test]
    fn extreme_inputs_stay_in_range_and_keep_digits() {
        // Tiny alpha, tiny ratio: first-order term alpha * r, relative error tiny.
        let v = correct_opacity(1e-6, 1.0 / 64.0);
        assert!((v / (1e-6 / 64.0) - 1.0).abs() < 1e-5, "{v}");
        // The naive float32 formula loses this completely.
        let naive32 = 1.0f32 - (1.0f32 - 1e-6f32).powf(1.0 / 64.0);
        assert!((naive32 as f64 / (1e-6 / 64.0) - 1.0).abs() > 1e-3);
        assert_eq!(correct_opacity(1.0, 1e-9), 1.0);
        assert_eq!(correct_opacity(0.0, 1e9), 0.0);
        assert_eq!(correct_opacity(-0.5, 2.0), 0.0);
        assert_eq!(correct_opacity(1.5, 2.0), 1.0);
        assert!(correct_opacity(0.999999, 1e6) <= 1.0);
    }

    #[test]
    fn monotone_in_alpha_and_ratio() {
        let mut prev = 0.0;
        for i in 0..=1000 {
            let v = correct_opacity(i as f64 / 1000.0, 0.3);
            assert!(v >= prev);
            prev = v;
        }
        let mut prev = 0.0;
        for i in 0..=1000 {
            let v = correct_opacity(0.2, i as f64 / 100.0);
            assert!(v >= prev);
            prev = v;
        }
    }
}
