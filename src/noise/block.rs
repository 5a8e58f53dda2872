//! Pre-computed noise blocks (thesis Sect. 4.1.1): noise, four octaves in four channels, or
//! turbulence, evaluated on the CPU in f64 over a finite domain and uploaded as a 3D texture
//! (around 64^3, "a good approximation of an original noise implementation"), so that one
//! texture fetch replaces the local evaluation of Sect. 4.1.2.

use super::perlin::perlin3;
use super::turbulence::turbulence3;

/// What a block holds at each texel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BlockKind {
    /// One channel: [`perlin3`] (thesis Eq 4.1), signed.
    Noise,
    /// Four channels (RGBA), channel c = perlin3(2^c x), signed: the thesis's "differing
    /// frequencies of noise ... encoded in each separate colour channel", so that four-octave
    /// turbulence (Eq 4.2) costs one fetch: sum_c |ch_c| / 2^c.
    Octaves4,
    /// One channel: [`turbulence3`] with this many octaves (thesis Eq 4.2), Fig 4.1(e).
    Turbulence(u32),
}

impl BlockKind {
    pub fn channels(self) -> usize {
        match self {
            BlockKind::Octaves4 => 4,
            BlockKind::Noise | BlockKind::Turbulence(_) => 1,
        }
    }
}

/// A size^3 block covering `cells` lattice units per axis. Texel (i, j, k) holds the value at
/// the texel centre ((i + 0.5) / size * cells, (j + 0.5) / size * cells, (k + 0.5) / size *
/// cells); layout x fastest, then y, then z, with the channels interleaved: texel
/// (i, j, k) channel c is `texels[((k * size + j) * size + i) * channels + c]`.
#[derive(Clone, Debug, PartialEq)]
pub struct NoiseBlock {
    pub size: usize,
    pub channels: usize,
    pub cells: f64,
    pub texels: Vec<f32>,
}

/// The texel-centre coordinate of index i, in lattice units.
#[inline]
pub(crate) fn centre(i: usize, size: usize, cells: f64) -> f64 {
    (i as f64 + 0.5) / size as f64 * cells
}

fn fill(kind: BlockKind, size: usize, cells: f64, z0: usize, out: &mut [f32]) {
    let ch = kind.channels();
    let row = size * ch;
    for (dz, slice) in out.chunks_mut(size * row).enumerate() {
        let z = centre(z0 + dz, size, cells);
        for (j, line) in slice.chunks_mut(row).enumerate() {
            let y = centre(j, size, cells);
            for (i, t) in line.chunks_mut(ch).enumerate() {
                let p = [centre(i, size, cells), y, z];
                match kind {
                    BlockKind::Noise => t[0] = perlin3(p) as f32,
                    BlockKind::Turbulence(n) => t[0] = turbulence3(p, n) as f32,
                    BlockKind::Octaves4 => {
                        for (c, v) in t.iter_mut().enumerate() {
                            let s = (1u32 << c) as f64;
                            *v = perlin3([p[0] * s, p[1] * s, p[2] * s]) as f32;
                        }
                    }
                }
            }
        }
    }
}

impl NoiseBlock {
    /// Evaluate a block in f64 (rounded to f32 per texel), z slices spread over the available
    /// cores with `std::thread::scope`. A 64^3 Octaves4 block is about a million noise
    /// evaluations.
    pub fn build(kind: BlockKind, size: usize, cells: f64) -> NoiseBlock {
        let channels = kind.channels();
        let slice = size * size * channels;
        let mut texels = vec![0f32; slice * size];
        if size > 0 {
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(size);
            let per = size.div_ceil(threads);
            std::thread::scope(|s| {
                for (n, chunk) in texels.chunks_mut(per * slice).enumerate() {
                    s.spawn(move || fill(kind, size, cells, n * per, chunk));
                }
            });
        }
        NoiseBlock { size, channels, cells, texels }
    }

    /// The texels as little-endian f32 bytes, for upload as R32_SFLOAT (1 channel) or
    /// R32G32B32A32_SFLOAT (4 channels).
    pub fn bytes(&self) -> Vec<u8> {
        self.texels.iter().flat_map(|v| v.to_le_bytes()).collect()
    }

    /// Texel (i, j, k) channel c (indices already in range).
    #[inline]
    pub fn texel(&self, i: usize, j: usize, k: usize, c: usize) -> f32 {
        self.texels[((k * self.size + j) * self.size + i) * self.channels + c]
    }
}

/// Thesis Eq 4.16: 4D noise as `blocks` 3D blocks stacked along z in one 3D texture, block k
/// holding noise4(x, y, z, k) at its texel centres over `cells` lattice units a side (one
/// lattice unit of the fourth axis per block): `size` x `size` x (`size` * `blocks`) texels,
/// x fastest, one channel.
pub fn stacked4(size: usize, blocks: usize, cells: f64) -> Vec<f32> {
    let c = |i: usize| (i as f64 + 0.5) / size as f64 * cells;
    let mut out = Vec::with_capacity(size * size * size * blocks);
    for k in 0..blocks {
        for l in 0..size {
            for j in 0..size {
                for i in 0..size {
                    out.push(crate::noise::perlin4([c(i), c(j), c(l), k as f64]) as f32);
                }
            }
        }
    }
    out
}

/// Four-octave turbulence (thesis Eq 4.2) from one fetch of an [`BlockKind::Octaves4`] block,
/// whose channel c holds noise(2^c p): `sum_c |t_c| / 2^c`. The GLSL twin is
/// `octaves4_turbulence` in glsl/lib/noise.glsl.
pub fn octaves4_turbulence(t: [f64; 4]) -> f64 {
    t[0].abs() + t[1].abs() / 2.0 + t[2].abs() / 4.0 + t[3].abs() / 8.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texels_hold_the_value_at_their_centre() {
        // An awkward size (not a multiple of the thread count) and a non-integer domain.
        let (size, cells) = (13, 3.7);
        for kind in [BlockKind::Noise, BlockKind::Octaves4, BlockKind::Turbulence(5)] {
            let b = NoiseBlock::build(kind, size, cells);
            assert_eq!((b.size, b.channels, b.cells), (size, kind.channels(), cells));
            assert_eq!(b.texels.len(), size * size * size * kind.channels());
            for k in 0..size {
                for j in 0..size {
                    for i in 0..size {
                        let p = [centre(i, size, cells), centre(j, size, cells), centre(k, size, cells)];
                        for c in 0..b.channels {
                            let s = (1u32 << c) as f64;
                            let expect = match kind {
                                BlockKind::Noise => perlin3(p),
                                BlockKind::Turbulence(n) => turbulence3(p, n),
                                BlockKind::Octaves4 => perlin3([p[0] * s, p[1] * s, p[2] * s]),
                            };
                            let got = b.texels[((k * size + j) * size + i) * b.channels + c];
                            assert_eq!(got, expect as f32, "{kind:?} ({i},{j},{k}) ch {c}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn one_octaves4_texel_gives_four_octave_turbulence() {
        // Catches channels holding the wrong frequencies (e.g. c * x for 2^c x).
        let (size, cells) = (6, 2.3);
        let b = NoiseBlock::build(BlockKind::Octaves4, size, cells);
        for (i, j, k) in [(0, 0, 0), (1, 4, 2), (5, 5, 5), (3, 0, 4)] {
            let t = [0, 1, 2, 3].map(|c| b.texel(i, j, k, c) as f64);
            let p = [centre(i, size, cells), centre(j, size, cells), centre(k, size, cells)];
            assert!((octaves4_turbulence(t) - turbulence3(p, 4)).abs() < 1e-6);
        }
    }

    #[test]
    fn centres_are_half_a_texel_in() {
        assert_eq!(centre(0, 64, 4.0), 4.0 / 128.0);
        assert_eq!(centre(63, 64, 4.0), 4.0 - 4.0 / 128.0);
    }

    #[test]
    fn bytes_are_little_endian_f32_in_texel_order() {
        let b = NoiseBlock::build(BlockKind::Octaves4, 4, 2.0);
        let bytes = b.bytes();
        assert_eq!(bytes.len(), b.texels.len() * 4);
        for (n, v) in b.texels.iter().enumerate() {
            let w = f32::from_le_bytes(bytes[4 * n..4 * n + 4].try_into().unwrap());
            assert_eq!(w.to_bits(), v.to_bits());
        }
        assert!(b.texels.iter().any(|v| *v != 0.0));
    }

    #[test]
    fn default_block_is_finite_and_empty_block_is_empty() {
        let b = NoiseBlock::build(BlockKind::Octaves4, 64, 8.0);
        assert_eq!(b.texels.len(), 64 * 64 * 64 * 4);
        assert!(b.texels.iter().all(|v| v.is_finite() && v.abs() <= 1.1));
        let e = NoiseBlock::build(BlockKind::Noise, 0, 1.0);
        assert!(e.texels.is_empty() && e.bytes().is_empty());
    }
}
