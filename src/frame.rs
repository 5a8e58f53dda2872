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

/// Error of one image against another, over all four premultiplied channels.
#[derive(Clone, Copy, Debug)]
pub struct ImageError {
    pub rmse: f64,
    pub max_abs: f64,
    pub psnr_db: f64,
    /// Percentage of pixels whose largest channel error exceeds `threshold`.
    pub pct_over: f64,
    pub threshold: f64,
}

impl std::fmt::Display for ImageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "RMSE {:.5}, max {:.4}, PSNR {:.1} dB, {:.2}% of pixels over {}",
            self.rmse, self.max_abs, self.psnr_db, self.pct_over, self.threshold
        )
    }
}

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
        self.data.iter().filter(|p| p[3] > 1.0 / 255.0).count() as f64 / self.data.len().max(1) as f64
    }

    /// Error against `reference` (same size); `threshold` is the visible-difference level.
    pub fn error(&self, reference: &RgbaImage, threshold: f64) -> ImageError {
        assert_eq!((self.width, self.height), (reference.width, reference.height), "image sizes differ");
        let mut sum = 0.0;
        let mut max_abs: f64 = 0.0;
        let mut over = 0usize;
        for (a, b) in self.data.iter().zip(&reference.data) {
            let mut pix_max: f64 = 0.0;
            for c in 0..4 {
                let d = (a[c] as f64 - b[c] as f64).abs();
                let d = if d.is_nan() { f64::INFINITY } else { d };
                sum += d * d;
                pix_max = pix_max.max(d);
            }
            max_abs = max_abs.max(pix_max);
            if pix_max > threshold {
                over += 1;
            }
        }
        let n = self.data.len().max(1) as f64;
        let rmse = (sum / (4.0 * n)).sqrt();
        ImageError {
            rmse,
            max_abs,
            psnr_db: if rmse > 0.0 { 20.0 * (1.0 / rmse).log10() } else { f64::INFINITY },
            pct_over: 100.0 * over as f64 / n,
            threshold,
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
