//! Volumes: dimensions, anisotropic spacing, voxel types, and the normalised scalar field
//! that both the GPU textures and the f64 reference are built from (thesis Sect. 2.1-2.2).

pub mod blocks;
pub mod distance;
pub mod filter;
pub mod gradient;
pub mod io;
pub mod par;
pub mod raw;
pub mod synth;
pub mod texture;

use serde::{Deserialize, Serialize};
use std::fmt;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VoxelType {
    U8,
    U16,
    I16,
    F32,
}

impl VoxelType {
    pub fn size(self) -> usize {
        match self {
            VoxelType::U8 => 1,
            VoxelType::U16 | VoxelType::I16 => 2,
            VoxelType::F32 => 4,
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "u8" | "uint8" => Some(VoxelType::U8),
            "u16" | "uint16" => Some(VoxelType::U16),
            "i16" | "int16" => Some(VoxelType::I16),
            "f32" | "float" | "float32" => Some(VoxelType::F32),
            _ => None,
        }
    }
}

impl fmt::Display for VoxelType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            VoxelType::U8 => "u8",
            VoxelType::U16 => "u16",
            VoxelType::I16 => "i16",
            VoxelType::F32 => "f32",
        })
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum Voxels {
    U8(Vec<u8>),
    U16(Vec<u16>),
    I16(Vec<i16>),
    F32(Vec<f32>),
}

impl Voxels {
    pub fn len(&self) -> usize {
        match self {
            Voxels::U8(v) => v.len(),
            Voxels::U16(v) => v.len(),
            Voxels::I16(v) => v.len(),
            Voxels::F32(v) => v.len(),
        }
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    pub fn ty(&self) -> VoxelType {
        match self {
            Voxels::U8(_) => VoxelType::U8,
            Voxels::U16(_) => VoxelType::U16,
            Voxels::I16(_) => VoxelType::I16,
            Voxels::F32(_) => VoxelType::F32,
        }
    }
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Voxels::U8(v) => v[i] as f64,
            Voxels::U16(v) => v[i] as f64,
            Voxels::I16(v) => v[i] as f64,
            Voxels::F32(v) => v[i] as f64,
        }
    }
}

/// A volume as loaded or generated: x fastest, then y, then z.
#[derive(Clone, Debug)]
pub struct Volume {
    pub name: String,
    pub dims: [usize; 3],
    /// Physical voxel spacing per axis (e.g. 1:1:2 for CTHead).
    pub spacing: [f64; 3],
    pub voxels: Voxels,
}

/// How raw values map to the [0, 1] scalar the transfer function is indexed with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Window {
    /// u8 and u16: the full type range. i16 and f32: the data's min and max.
    Auto,
    /// Explicit [lo, hi], clamped (e.g. a Hounsfield window).
    Range(f64, f64),
}

impl Volume {
    pub fn voxel_count(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }

    /// Min and max of the raw values.
    pub fn range(&self) -> (f64, f64) {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for i in 0..self.voxels.len() {
            let v = self.voxels.get(i);
            lo = lo.min(v);
            hi = hi.max(v);
        }
        (lo, hi)
    }

    /// The window `Auto` resolves to.
    pub fn auto_window(&self) -> (f64, f64) {
        match self.voxels.ty() {
            VoxelType::U8 => (0.0, 255.0),
            VoxelType::U16 => (0.0, 65535.0),
            VoxelType::I16 | VoxelType::F32 => self.range(),
        }
    }

    /// Normalise to a [0, 1] field. A constant volume (lo == hi) maps to 0.
    pub fn to_field(&self, window: Window) -> Field {
        let (lo, hi) = match window {
            Window::Auto => self.auto_window(),
            Window::Range(lo, hi) => (lo, hi),
        };
        let scale = if hi > lo { 1.0 / (hi - lo) } else { 0.0 };
        let values =
            (0..self.voxels.len()).map(|i| (((self.voxels.get(i) - lo) * scale).clamp(0.0, 1.0)) as f32).collect();
        Field { dims: self.dims, spacing: self.spacing, values }
    }
}

/// A normalised scalar field in [0, 1], the common input of every renderer.
#[derive(Clone, Debug)]
pub struct Field {
    pub dims: [usize; 3],
    pub spacing: [f64; 3],
    pub values: Vec<f32>,
}

impl Field {
    #[inline]
    pub fn index(&self, x: usize, y: usize, z: usize) -> usize {
        x + self.dims[0] * (y + self.dims[1] * z)
    }

    #[inline]
    pub fn at(&self, x: usize, y: usize, z: usize) -> f32 {
        self.values[self.index(x, y, z)]
    }

    /// Physical size per axis (dims x spacing).
    pub fn physical_extent(&self) -> [f64; 3] {
        [0, 1, 2].map(|a| self.dims[a] as f64 * self.spacing[a])
    }

    /// World-space box size (centred on the origin): the physical extent scaled so that its
    /// largest axis has length 1.
    pub fn box_extent(&self) -> [f64; 3] {
        let e = self.physical_extent();
        let m = e[0].max(e[1]).max(e[2]);
        e.map(|v| v / m)
    }

    /// The distance the transfer function's opacities are defined for: one voxel along the
    /// finest axis, in world units (the Delta-s of Eq 2.20).
    pub fn reference_step(&self) -> f64 {
        let e = self.box_extent();
        (0..3).map(|a| e[a] / self.dims[a] as f64).fold(f64::INFINITY, f64::min)
    }
}

/// Trilinear reconstruction weights at texture coordinate `tc` in [0,1]^3, with texel
/// centres at (i + 0.5) / n and clamp-to-edge addressing: exactly what a Vulkan sampler with
/// LINEAR filtering and CLAMP_TO_EDGE does (thesis Sect. 2.2.2).
#[inline]
pub fn trilinear(dims: [usize; 3], tc: [f64; 3]) -> ([usize; 8], [f64; 8]) {
    let mut i0 = [0usize; 3];
    let mut i1 = [0usize; 3];
    let mut f = [0f64; 3];
    for a in 0..3 {
        let n = dims[a];
        let u = (tc[a] * n as f64 - 0.5).clamp(0.0, (n - 1) as f64);
        let lo = (u.floor() as usize).min(n.saturating_sub(2));
        i0[a] = lo;
        i1[a] = (lo + 1).min(n - 1);
        f[a] = if n > 1 { u - lo as f64 } else { 0.0 };
    }
    let idx = |x: usize, y: usize, z: usize| x + dims[0] * (y + dims[1] * z);
    let (fx, fy, fz) = (f[0], f[1], f[2]);
    (
        [
            idx(i0[0], i0[1], i0[2]),
            idx(i1[0], i0[1], i0[2]),
            idx(i0[0], i1[1], i0[2]),
            idx(i1[0], i1[1], i0[2]),
            idx(i0[0], i0[1], i1[2]),
            idx(i1[0], i0[1], i1[2]),
            idx(i0[0], i1[1], i1[2]),
            idx(i1[0], i1[1], i1[2]),
        ],
        [
            (1.0 - fx) * (1.0 - fy) * (1.0 - fz),
            fx * (1.0 - fy) * (1.0 - fz),
            (1.0 - fx) * fy * (1.0 - fz),
            fx * fy * (1.0 - fz),
            (1.0 - fx) * (1.0 - fy) * fz,
            fx * (1.0 - fy) * fz,
            (1.0 - fx) * fy * fz,
            fx * fy * fz,
        ],
    )
}

/// Trilinear reconstruction by nested lerps `a + f * (b - a)` (x, then y, then z), with the
/// same addressing as `trilinear`. Exact on constant data, so the plateau of a volume stays
/// exactly at its value (a weighted sum of eight equal values can be off by an ulp, which
/// decides crossings of an iso-value equal to the plateau).
#[inline]
pub fn trilinear_lerp(dims: [usize; 3], tc: [f64; 3], fetch: impl Fn(usize) -> f64) -> f64 {
    let (i, w) = trilinear(dims, tc);
    // Recover the fractions from the weights' structure: w[1] = fx (1 - fy)(1 - fz), etc.
    let f = |a: usize| {
        let u = (tc[a] * dims[a] as f64 - 0.5).clamp(0.0, (dims[a] - 1) as f64);
        if dims[a] > 1 {
            u - (u.floor()).min((dims[a] - 2) as f64)
        } else {
            0.0
        }
    };
    let _ = w;
    let (fx, fy, fz) = (f(0), f(1), f(2));
    let lerp = |a: f64, b: f64, t: f64| if a == b { a } else { a + t * (b - a) };
    let v: Vec<f64> = i.iter().map(|&k| fetch(k)).collect();
    let x00 = lerp(v[0], v[1], fx);
    let x10 = lerp(v[2], v[3], fx);
    let x01 = lerp(v[4], v[5], fx);
    let x11 = lerp(v[6], v[7], fx);
    lerp(lerp(x00, x10, fy), lerp(x01, x11, fy), fz)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trilinear_hits_texel_centres_and_clamps() {
        let dims = [4, 3, 1];
        let f = Field { dims, spacing: [1.0; 3], values: (0..12).map(|i| i as f32).collect() };
        let sample = |tc: [f64; 3]| {
            let (i, w) = trilinear(dims, tc);
            (0..8).map(|k| w[k] * f.values[i[k]] as f64).sum::<f64>()
        };
        // Centre of texel (2, 1, 0) has value 2 + 4*1 = 6.
        assert!((sample([2.5 / 4.0, 1.5 / 3.0, 0.5]) - 6.0).abs() < 1e-12);
        // Half-way between texels 0 and 1 on x.
        assert!((sample([1.0 / 4.0, 0.5 / 3.0, 0.5]) - 0.5).abs() < 1e-12);
        // Outside the texel-centre range clamps to the edge.
        assert!((sample([0.0, 0.0, 0.0]) - 0.0).abs() < 1e-12);
        assert!((sample([1.0, 1.0, 1.0]) - 11.0).abs() < 1e-12);
    }

    #[test]
    fn box_extent_honours_anisotropic_spacing() {
        let f = Field { dims: [256, 256, 113], spacing: [1.0, 1.0, 2.0], values: vec![] };
        let e = f.box_extent();
        assert_eq!(e[0], 1.0);
        assert!((e[2] - 226.0 / 256.0).abs() < 1e-12);
        assert!((f.reference_step() - 1.0 / 256.0).abs() < 1e-12);
    }
}
