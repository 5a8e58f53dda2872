//! Rendered images: premultiplied RGBA in float, error metrics against the reference, the
//! NaN/Inf check, and PNG output.

use std::path::Path;

/// Premultiplied RGBA, row-major from the top-left pixel.
#[derive(Clone, Debug)]
pub struct RgbaImage {
    pub width: u32,
    pub height: u32,
    pub data: Vec<[f32; 4]>,
}

/// Error of one image against another, over all four premultiplied channels: over the whole
/// frame, and over the covered pixels only (those either image covers, alpha above 1/255),
/// where a small object's error is not diluted by the empty background around it.
#[derive(Clone, Copy, Debug)]
pub struct ImageError {
    pub rmse: f64,
    pub max_abs: f64,
    pub psnr_db: f64,
    /// Percentage of pixels whose largest channel error exceeds `threshold`.
    pub pct_over: f64,
    pub threshold: f64,
    /// Pixels covered by either image (alpha above 1/255), of `pixels`.
    pub covered: usize,
    pub pixels: usize,
    /// RMSE over the covered pixels (0 when none is covered).
    pub rmse_covered: f64,
    /// Percentage of the covered pixels over `threshold` (0 when none is covered).
    pub pct_over_covered: f64,
}

impl std::fmt::Display for ImageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "RMSE {:.5} (covered {:.5}), max {:.4}, PSNR {:.1} dB, {:.2}% of pixels over {} ({:.2}% of the {} covered)",
            self.rmse,
            self.rmse_covered,
            self.max_abs,
            self.psnr_db,
            self.pct_over,
            self.threshold,
            self.pct_over_covered,
            self.covered
        )
    }
}

/// Tolerances for one comparison. RMSE and the share of pixels over the visible level bind
/// over the whole frame and over the covered pixels alike, so "1% of pixels" means 1% of the
/// object, however small it is in the frame.
#[derive(Clone, Copy, Debug)]
pub struct Tolerance {
    pub rmse: f64,
    pub max_abs: f64,
    /// Largest share of pixels (percent) allowed over the visible level.
    pub pct_over: f64,
}

impl Tolerance {
    /// None when `e` is within every bound; else the bounds it exceeds.
    pub fn violations(&self, e: &ImageError) -> Option<String> {
        // False for NaN: a NaN error is outside every bound.
        let within = |x: f64, bound: f64| x <= bound;
        let mut v = Vec::new();
        if !within(e.rmse, self.rmse) {
            v.push(format!("RMSE {:.5} > {}", e.rmse, self.rmse));
        }
        if !within(e.rmse_covered, self.rmse) {
            v.push(format!("covered RMSE {:.5} > {}", e.rmse_covered, self.rmse));
        }
        if !within(e.max_abs, self.max_abs) {
            v.push(format!("max {:.4} > {}", e.max_abs, self.max_abs));
        }
        if !within(e.pct_over, self.pct_over) {
            v.push(format!("{:.2}% of pixels over > {}%", e.pct_over, self.pct_over));
        }
        if !within(e.pct_over_covered, self.pct_over) {
            v.push(format!("{:.2}% of covered pixels over > {}%", e.pct_over_covered, self.pct_over));
        }
        (!v.is_empty()).then(|| v.join(", "))
    }

    pub fn admits(&self, e: &ImageError) -> bool {
        self.violations(e).is_none()
    }
}

/// A pixel is covered when its alpha exceeds this (1/255: visible in an 8-bit image).
pub const COVERED_ALPHA: f32 = 1.0 / 255.0;

impl RgbaImage {
    pub fn from_f64(width: u32, height: u32, px: &[[f64; 4]]) -> Self {
        Self { width, height, data: px.iter().map(|p| p.map(|v| v as f32)).collect() }
    }

    /// The first pixel holding a NaN or an infinity, as (x, y).
    pub fn first_non_finite(&self) -> Option<(u32, u32)> {
        self.data
            .iter()
            .position(|p| p.iter().any(|v| !v.is_finite()))
            .map(|i| (i as u32 % self.width, i as u32 / self.width))
    }

    /// Fraction of pixels with alpha above 1/255.
    pub fn coverage(&self) -> f64 {
        self.data.iter().filter(|p| p[3] > COVERED_ALPHA).count() as f64 / self.data.len().max(1) as f64
    }

    /// Error against `reference` (same size); `threshold` is the visible-difference level.
    pub fn error(&self, reference: &RgbaImage, threshold: f64) -> ImageError {
        assert_eq!((self.width, self.height), (reference.width, reference.height), "image sizes differ");
        let mut sum = 0.0;
        let mut sum_covered = 0.0;
        let mut max_abs: f64 = 0.0;
        let mut over = 0usize;
        let mut over_covered = 0usize;
        let mut covered = 0usize;
        for (a, b) in self.data.iter().zip(&reference.data) {
            // A NaN alpha counts as covered: it is an error to show, not background.
            let is_covered = !(a[3] <= COVERED_ALPHA && b[3] <= COVERED_ALPHA);
            let mut pix_sq = 0.0;
            let mut pix_max: f64 = 0.0;
            for c in 0..4 {
                let d = (a[c] as f64 - b[c] as f64).abs();
                let d = if d.is_nan() { f64::INFINITY } else { d };
                pix_sq += d * d;
                pix_max = pix_max.max(d);
            }
            sum += pix_sq;
            max_abs = max_abs.max(pix_max);
            if pix_max > threshold {
                over += 1;
            }
            if is_covered {
                covered += 1;
                sum_covered += pix_sq;
                if pix_max > threshold {
                    over_covered += 1;
                }
            }
        }
        let n = self.data.len().max(1) as f64;
        let rmse = (sum / (4.0 * n)).sqrt();
        let nc = covered.max(1) as f64;
        ImageError {
            rmse,
            max_abs,
            psnr_db: if rmse > 0.0 { 20.0 * (1.0 / rmse).log10() } else { f64::INFINITY },
            pct_over: 100.0 * over as f64 / n,
            threshold,
            covered,
            pixels: self.data.len(),
            rmse_covered: (sum_covered / (4.0 * nc)).sqrt(),
            pct_over_covered: 100.0 * over_covered as f64 / nc,
        }
    }

    /// 8-bit RGB composited over `background` (premultiplied over: c + (1 - a) * bg).
    pub fn to_rgb8(&self, background: [f64; 3]) -> Vec<u8> {
        self.data
            .iter()
            .flat_map(|p| {
                let a = p[3].clamp(0.0, 1.0) as f64;
                [0, 1, 2].map(|c| {
                    let v = p[c] as f64 + (1.0 - a) * background[c];
                    (v.clamp(0.0, 1.0) * 255.0).round() as u8
                })
            })
            .collect()
    }

    /// Write the PNG whole or not at all (see `fsio::write_atomic`): an existing file is
    /// replaced only once the new one is complete.
    pub fn save_png(&self, path: &Path, background: [f64; 3]) -> Result<(), crate::fsio::FileError> {
        write_rgb_png(path, &self.to_rgb8(background), self.width, self.height)
    }
}

/// Samples per ray (thesis Fig 3.11): the mean over `rays` (the rays that entered the
/// volume, e.g. the pass's occlusion count; by default those that took any sample) and the
/// maximum.
pub fn sample_count_stats(counts: &[u32], rays: Option<u64>) -> (f64, u32) {
    let sum: u64 = counts.iter().map(|&c| c as u64).sum();
    let rays = rays.unwrap_or_else(|| counts.iter().filter(|&&c| c > 0).count() as u64);
    (if rays == 0 { 0.0 } else { sum as f64 / rays as f64 }, counts.iter().copied().max().unwrap_or(0))
}

/// What the rays' SIMD groups paid for, from `FrameResult::group_sample_counts` (each ray's
/// group maximum) beside the rays' own counts: the mean group maximum over `rays` (the rays
/// that entered the volume, e.g. the pass's occlusion count; by default those whose group took
/// any sample, since a ray that took none still waited for its group), and the lanes' use,
/// the rays' own samples over their groups' (1 when every lane took as many as the longest of
/// its group). A loop on SIMD hardware runs until its longest lane ends, so time follows the
/// group's count, not the ray's: a fall in mean samples per ray overstates a saving when rays
/// diverge.
pub fn group_sample_stats(counts: &[u32], groups: &[u32], rays: Option<u64>) -> (f64, f64) {
    let own: u64 = counts.iter().map(|&c| c as u64).sum();
    let paid: u64 = groups.iter().map(|&c| c as u64).sum();
    let rays = rays.unwrap_or_else(|| groups.iter().filter(|&&c| c > 0).count() as u64);
    (if rays == 0 { 0.0 } else { paid as f64 / rays as f64 }, if paid == 0 { 1.0 } else { own as f64 / paid as f64 })
}

/// The look-ups of the acceleration maps the rays made (`FrameResult::lookup_counts`), beside
/// their samples: the mean over `rays` (the rays that entered the volume, e.g. the pass's
/// occlusion count; by default those that took a sample or made a look-up, since a ray that
/// skipped all the way took no sample), the maximum, and with the groups' counts the mean of
/// each ray's group maximum over the same rays.
pub fn lookup_stats(
    samples: &[u32],
    lookups: &[u32],
    groups: Option<&[u32]>,
    rays: Option<u64>,
) -> (f64, u32, Option<f64>) {
    let rays = rays.unwrap_or_else(|| samples.iter().zip(lookups).filter(|(s, l)| **s > 0 || **l > 0).count() as u64);
    let (mean, max) = sample_count_stats(lookups, Some(rays));
    (mean, max, groups.map(|g| group_sample_stats(lookups, g, Some(rays)).0))
}

/// An RGB8 PNG written through a temporary file in the same folder.
pub fn write_rgb_png(path: &Path, rgb: &[u8], width: u32, height: u32) -> Result<(), crate::fsio::FileError> {
    crate::fsio::write_atomic(path, |w| {
        image::write_buffer_with_format(w, rgb, width, height, image::ExtendedColorType::Rgb8, image::ImageFormat::Png)
    })
}

/// A samples-per-ray image as a PNG: black for no samples, then dark blue through red to
/// yellow up to `scale` samples (values above it saturate).
pub fn save_counts_png(
    path: &Path,
    width: u32,
    height: u32,
    counts: &[u32],
    scale: u32,
) -> Result<(), crate::fsio::FileError> {
    let ramp = |t: f64| -> [u8; 3] {
        let stops = [[0.05, 0.05, 0.35], [0.1, 0.4, 0.9], [0.9, 0.2, 0.2], [1.0, 0.95, 0.3]];
        let x = t.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
        let i = (x.floor() as usize).min(stops.len() - 2);
        let f = x - i as f64;
        [0, 1, 2].map(|c| ((stops[i][c] * (1.0 - f) + stops[i + 1][c] * f) * 255.0).round() as u8)
    };
    let px: Vec<u8> =
        counts.iter().flat_map(|&c| if c == 0 { [0, 0, 0] } else { ramp(c as f64 / scale.max(1) as f64) }).collect();
    write_rgb_png(path, &px, width, height)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Four rays, one missing the volume, the other three in one group whose longest took 5:
    /// the group paid 5 a ray (15), the rays took 3 + 5 + 1 = 9 of it.
    #[test]
    fn group_samples_are_what_the_longest_lane_took() {
        let (counts, groups) = ([3, 0, 5, 1], [5, 0, 5, 5]);
        assert_eq!(group_sample_stats(&counts, &groups, Some(3)), (5.0, 0.6));
        assert_eq!(group_sample_stats(&counts, &groups, None), (5.0, 0.6), "the rays whose group sampled, by default");
        // A ray that took no sample waited for its group's 4: it counts, and halves the use.
        assert_eq!(group_sample_stats(&[0, 4], &[4, 4], None), (4.0, 0.5));
        assert_eq!(group_sample_stats(&[0, 0], &[0, 0], None), (0.0, 1.0), "nothing taken, nothing wasted");
    }

    /// Look-ups over the rays that sampled or looked up: the second ray skipped all the way
    /// (3 look-ups, no sample) and counts; the last missed the volume.
    #[test]
    fn lookups_count_over_the_rays_that_sampled_or_looked_up() {
        let (samples, lookups, groups) = ([4, 0, 2, 0], [1, 3, 2, 0], [3, 3, 2, 0]);
        assert_eq!(lookup_stats(&samples, &lookups, Some(&groups), None), (2.0, 3, Some(8.0 / 3.0)));
        assert_eq!(lookup_stats(&samples, &lookups, None, Some(4)), (1.5, 3, None), "over the rays given");
    }

    fn image(w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 4]) -> RgbaImage {
        RgbaImage { width: w, height: h, data: (0..w * h).map(|i| f(i % w, i / w)).collect() }
    }

    /// A 2x2 object in a 20x20 frame with one pixel of four wrong: 0.25% of the frame but 25%
    /// of the object. The covered metrics see the 25%, and a 1% tolerance refuses it.
    #[test]
    fn covered_metrics_are_not_diluted_by_the_background() {
        let object = |x: u32, y: u32| x < 2 && y < 2;
        let a = image(20, 20, |x, y| if object(x, y) { [0.5, 0.5, 0.5, 1.0] } else { [0.0; 4] });
        let b = image(20, 20, |x, y| match (x, y) {
            (0, 0) => [0.0, 0.5, 0.5, 1.0],
            _ if object(x, y) => [0.5, 0.5, 0.5, 1.0],
            _ => [0.0; 4],
        });
        let e = a.error(&b, 2.0 / 255.0);
        assert_eq!((e.covered, e.pixels), (4, 400));
        assert!((e.pct_over - 0.25).abs() < 1e-12, "{e}");
        assert!((e.pct_over_covered - 25.0).abs() < 1e-12, "{e}");
        // One channel off by 0.5: whole-frame RMSE sqrt(0.25 / 1600), covered sqrt(0.25 / 16).
        assert!((e.rmse - (0.25f64 / 1600.0).sqrt()).abs() < 1e-12, "{e}");
        assert!((e.rmse_covered - (0.25f64 / 16.0).sqrt()).abs() < 1e-12, "{e}");
        let tol = Tolerance { rmse: 0.02, max_abs: 1.0, pct_over: 1.0 };
        let v = tol.violations(&e).expect("25% of the object is over a 1% tolerance");
        assert!(v.contains("covered RMSE") && v.contains("of covered pixels"), "{v}");
        assert!(!v.contains("% of pixels over"), "the whole-frame share passes: {v}");
    }

    /// A pixel one image covers and the other misses counts as covered; empty frames give 0.
    #[test]
    fn coverage_is_the_union_and_empty_frames_are_zero() {
        let empty = image(4, 4, |_, _| [0.0; 4]);
        let one = image(4, 4, |x, y| if (x, y) == (1, 1) { [0.3, 0.3, 0.3, 0.3] } else { [0.0; 4] });
        let e = empty.error(&one, 2.0 / 255.0);
        assert_eq!(e.covered, 1);
        assert_eq!(e.pct_over_covered, 100.0);
        let e = empty.error(&empty, 2.0 / 255.0);
        assert_eq!((e.covered, e.rmse_covered, e.pct_over_covered), (0, 0.0, 0.0));
        assert!(Tolerance { rmse: 0.0, max_abs: 0.0, pct_over: 0.0 }.admits(&e));
    }
}
