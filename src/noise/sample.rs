//! The f64 twin of fetching a pre-computed noise block on the GPU (thesis Sect. 4.1.1):
//! `texture(block, p / cells)` with LINEAR filtering and MIRRORED_REPEAT addressing, the
//! thesis's "mirrored repeat texture mode" (Fig 4.1(d)) for addresses outside the block.

use super::block::NoiseBlock;

/// Vulkan's MIRRORED_REPEAT wrap of an integer texel index, given as an integer-valued f64
/// so that any finite coordinate wraps exactly: t = i mod 2 size (euclidean), then t if
/// t < size else 2 size - 1 - t.
#[inline]
fn mirror(i: f64, size: usize) -> usize {
    let t = i.rem_euclid(2.0 * size as f64) as usize;
    // rem_euclid of a tiny negative can round to exactly 2 size.
    let t = t % (2 * size);
    if t < size {
        t
    } else {
        2 * size - 1 - t
    }
}

/// Vulkan's LINEAR filter setup along one axis for a normalised coordinate s: u = s size -
/// 0.5, i0 = floor(u), frac = u - i0; returns the two wrapped texel indices and the weight
/// of the second.
#[inline]
fn axis(s: f64, size: usize) -> (usize, usize, f64) {
    let mut u = s * size as f64 - 0.5;
    if !u.is_finite() {
        // |p / cells| past f64::MAX / size: every such double is an integer multiple of 2
        // blocks, so reduce by the mirrored period (2 in normalised units) first.
        u = s.rem_euclid(2.0) * size as f64 - 0.5;
    }
    let i0 = u.floor();
    (mirror(i0, size), mirror(i0 + 1.0, size), u - i0)
}

/// Sample a block at p in lattice units (the units of [`NoiseBlock::build`]'s domain):
/// exactly Vulkan's `texture(block, p / cells)` with LINEAR (trilinear) filtering and
/// MIRRORED_REPEAT addressing, evaluated in f64 from the f32 texels. Channels the block does
/// not have return 0. An empty block or a non-finite p gives zeros.
///
/// GPUs interpolate with a limited sub-texel precision (Vulkan requires at least 4 bits;
/// typical hardware has 8), so a real fetch differs from this by up to about 1/256 of the
/// difference between neighbouring texels.
pub fn sample_block(b: &NoiseBlock, p: [f64; 3]) -> [f64; 4] {
    let mut out = [0.0; 4];
    if b.size == 0 || b.cells == 0.0 || !p.iter().all(|c| c.is_finite()) || !b.cells.is_finite() {
        return out;
    }
    let (x0, x1, fx) = axis(p[0] / b.cells, b.size);
    let (y0, y1, fy) = axis(p[1] / b.cells, b.size);
    let (z0, z1, fz) = axis(p[2] / b.cells, b.size);
    for (c, o) in out.iter_mut().enumerate().take(b.channels.min(4)) {
        let t = |i, j, k| b.texel(i, j, k, c) as f64;
        let lerp = |f: f64, a: f64, b: f64| a + f * (b - a);
        let y0v = lerp(fy, lerp(fx, t(x0, y0, z0), t(x1, y0, z0)), lerp(fx, t(x0, y1, z0), t(x1, y1, z0)));
        let y1v = lerp(fy, lerp(fx, t(x0, y0, z1), t(x1, y0, z1)), lerp(fx, t(x0, y1, z1), t(x1, y1, z1)));
        *o = lerp(fz, y0v, y1v);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::noise::block::{centre, BlockKind};
    use crate::noise::perlin::tests::Rng;

    fn close(a: [f64; 4], b: [f64; 4], tol: f64) -> bool {
        a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= tol)
    }

    #[test]
    fn mirror_follows_vulkan() {
        let s = 4;
        let got: Vec<usize> = (-9..13).map(|i| mirror(i as f64, s)).collect();
        // ... 0 1 2 3 | 3 2 1 0 | 0 1 2 3 | 3 2 1 0 ...
        let want = [0, 0, 1, 2, 3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0, 1, 2, 3, 3];
        assert_eq!(got, want);
        // The spec's own form: (size - 1) - mirror((i mod 2 size) - size), mirror(n) = n >= 0 ?
        // n : -(1 + n).
        for i in -40i64..40 {
            let n = i.rem_euclid(2 * s as i64) - s as i64;
            let m = if n >= 0 { n } else { -(1 + n) };
            assert_eq!(mirror(i as f64, s), (s as i64 - 1 - m) as usize, "{i}");
        }
        assert!(mirror(1e30, s) < s && mirror(-1e30, s) < s && mirror(-1e-300f64.floor(), s) < s);
    }

    #[test]
    fn texel_centre_returns_the_texel_and_unused_channels_are_zero() {
        let (size, cells) = (8, 2.5);
        for kind in [BlockKind::Octaves4, BlockKind::Noise] {
            let b = NoiseBlock::build(kind, size, cells);
            for k in 0..size {
                for j in 0..size {
                    for i in 0..size {
                        let v =
                            sample_block(&b, [centre(i, size, cells), centre(j, size, cells), centre(k, size, cells)]);
                        for (c, got) in v.iter().enumerate() {
                            let want = if c < b.channels { b.texel(i, j, k, c) as f64 } else { 0.0 };
                            assert!((got - want).abs() < 1e-6, "{kind:?} ({i},{j},{k}) ch {c}: {got} vs {want}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn halfway_between_centres_is_the_mean() {
        let (size, cells) = (8, 4.0);
        let b = NoiseBlock::build(BlockKind::Noise, size, cells);
        let h = cells / size as f64;
        let p = [centre(2, size, cells) + h / 2.0, centre(5, size, cells), centre(1, size, cells)];
        let want = (b.texel(2, 5, 1, 0) as f64 + b.texel(3, 5, 1, 0) as f64) / 2.0;
        assert!((sample_block(&b, p)[0] - want).abs() < 1e-9);
        // A quarter of the way along z.
        let p = [centre(2, size, cells), centre(5, size, cells), centre(6, size, cells) + h / 4.0];
        let want = 0.75 * b.texel(2, 5, 6, 0) as f64 + 0.25 * b.texel(2, 5, 7, 0) as f64;
        assert!((sample_block(&b, p)[0] - want).abs() < 1e-9);
    }

    #[test]
    fn mirrored_repeat_is_continuous_and_symmetric_at_the_edges() {
        let (size, cells) = (16, 4.0);
        let b = NoiseBlock::build(BlockKind::Octaves4, size, cells);
        let mut r = Rng::new(21);
        let e = 1e-7;
        // Slope bound of the trilinear interpolant: texel differences (<= 2.2) per texel width.
        let slope = 2.2 * size as f64 / cells;
        for _ in 0..500 {
            let base = [r.range(0.0, cells), r.range(0.0, cells), r.range(0.0, cells)];
            for axis in 0..3 {
                for edge in [0.0, cells, 2.0 * cells, -cells] {
                    let mut a = base;
                    let mut c = base;
                    a[axis] = edge - e;
                    c[axis] = edge + e;
                    assert!(
                        close(sample_block(&b, a), sample_block(&b, c), slope * 2.0 * e),
                        "axis {axis} edge {edge}"
                    );
                    // Symmetric about each block face: value at edge + d equals edge - d.
                    let d = r.range(0.0, 1.5 * cells);
                    a[axis] = edge - d;
                    c[axis] = edge + d;
                    assert!(close(sample_block(&b, a), sample_block(&b, c), 1e-9), "axis {axis} edge {edge} d {d}");
                }
            }
            // Period 2 cells, and continuity anywhere.
            let shifted = [base[0] + 2.0 * cells, base[1] - 2.0 * cells, base[2] + 4.0 * cells];
            assert!(close(sample_block(&b, base), sample_block(&b, shifted), 1e-9));
            let near = [base[0] + e, base[1] - e, base[2] + e];
            assert!(close(sample_block(&b, base), sample_block(&b, near), slope * 3.0 * e));
        }
    }

    #[test]
    fn finite_for_extreme_inputs() {
        let b = NoiseBlock::build(BlockKind::Octaves4, 4, 2.0);
        for v in [1e6, -1e6, 1e6 + 0.3, 1e30, -1e30, f64::MAX, f64::MIN] {
            assert!(sample_block(&b, [v, 0.3, v]).iter().all(|x| x.is_finite()), "{v}");
        }
        assert_eq!(sample_block(&b, [f64::NAN, 0.0, 0.0]), [0.0; 4]);
        let empty = NoiseBlock::build(BlockKind::Noise, 0, 2.0);
        assert_eq!(sample_block(&empty, [0.5; 3]), [0.0; 4]);
    }
}
