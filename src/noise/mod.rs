//! Noise primitives (thesis Sect. 4.1, "GPU Procedural Texture Primitives"): Perlin's
//! improved noise in 3D and 4D (Eq 4.1), turbulence (Eq 4.2), pre-computed noise blocks
//! (Sect. 4.1.1) and the f64 twin of their GPU fetch. The GPU's local evaluation
//! (Sect. 4.1.2) is glsl/lib/noise.glsl, which implements the same functions in float32 from
//! the same permutation table.
//!
//! Ground floor: this module imports nothing from the rest of the crate.
//!
//! - [`lattice`]: the permutation, the cell/fraction split, the fade curve, [`reduce_offset`].
//! - [`perlin`]: [`perlin3`], [`perlin4`] (Eq 4.1).
//! - [`turbulence`]: [`turbulence3`], [`turbulence4`] (Eq 4.2).
//! - [`block`]: [`BlockKind`], [`NoiseBlock`] (Sect. 4.1.1).
//! - [`sample`]: [`sample_block`], LINEAR + MIRRORED_REPEAT fetch of a block.
//!
//! Precision. These functions evaluate in f64; the GLSL twin evaluates in f32, and agrees to
//! about 1e-5 (relative to the [-1, 1] range) for |p| < 256. Every function has period 256 in
//! every axis, so far-away coordinates are brought near the origin with [`reduce_offset`]
//! before they reach the GPU: float32 holds integers only up to 2^24 and has 1/16 resolution
//! near 1e6, where the shader would see the right lattice cells (its hash is exact integer
//! arithmetic on `floor(p)` wrapped to 0..255) but positions within them quantised to 1/16.
//!
//! Robustness. Every function returns a finite value for every finite input (coordinates
//! beyond 2^52 are integers and lie on the lattice in their axis); non-finite inputs give 0.

pub mod block;
pub mod lattice;
pub mod perlin;
pub mod sample;
pub mod turbulence;

pub use block::{octaves4_turbulence, stacked4, BlockKind, NoiseBlock};
pub use lattice::{reduce_offset, PERIOD, PERMUTATION};
pub use perlin::{perlin3, perlin4, NOISE4_SCALE};
pub use sample::sample_block;
pub use turbulence::{turbulence3, turbulence4, MAX_OCTAVES};
