//! Packing a field into the texel layout the shaders sample.
//!
//! The thesis layout (Sect. 3.4): the gradient normal in RGB and the scalar in A, at 8, 16 or
//! 32 bits. voltex's encoding:
//! - `Unorm8` / `Unorm16`: RGBA, normal remapped n * 0.5 + 0.5, scalar in A. The shader
//!   undoes the remap (`* 2.0 - 1.0`).
//! - `Float32`: RGBA32F, the signed normal stored as is, scalar in A.
//! - When a scene needs no gradient (unlit post-classification), only the scalar is stored in
//!   a single-channel texture of the same precision (R8, R16, R32F): a quarter of the memory.
//! - `gradient_storage = "separate"`: the scalar alone as above, and the normals in an RGBA
//!   texture of their own (`pack_gradient`), which the shader reads only where it lights.

use super::Field;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    Unorm8,
    Unorm16,
    Float32,
}

impl Precision {
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "8" | "unorm8" | "rgba8" => Some(Precision::Unorm8),
            "16" | "unorm16" | "rgba16" => Some(Precision::Unorm16),
            "32" | "float32" | "rgba32f" | "f32" => Some(Precision::Float32),
            _ => None,
        }
    }
    pub fn bytes(self) -> usize {
        match self {
            Precision::Unorm8 => 1,
            Precision::Unorm16 => 2,
            Precision::Float32 => 4,
        }
    }
    /// Whether the RGB normal is remapped to [0, 1].
    pub fn remapped(self) -> bool {
        self != Precision::Float32
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Encoding {
    pub precision: Precision,
    pub gradient: bool,
}

impl Encoding {
    pub fn channels(self) -> usize {
        if self.gradient {
            4
        } else {
            1
        }
    }
    pub fn texel_bytes(self) -> usize {
        self.channels() * self.precision.bytes()
    }
}

fn push(out: &mut Vec<u8>, p: Precision, v: f32) {
    match p {
        Precision::Unorm8 => out.push((v.clamp(0.0, 1.0) * 255.0).round() as u8),
        Precision::Unorm16 => out.extend_from_slice(&((v.clamp(0.0, 1.0) * 65535.0).round() as u16).to_le_bytes()),
        Precision::Float32 => out.extend_from_slice(&v.to_le_bytes()),
    }
}

/// Tightly packed texels, x fastest. `normals` must be given when `enc.gradient`.
pub fn pack(field: &Field, normals: Option<&[[f32; 3]]>, enc: Encoding) -> Vec<u8> {
    let mut out = Vec::with_capacity(field.values.len() * enc.texel_bytes());
    let p = enc.precision;
    if enc.gradient {
        let normals = normals.expect("gradient encoding needs normals");
        for (s, n) in field.values.iter().zip(normals) {
            for c in n {
                push(&mut out, p, if p.remapped() { c * 0.5 + 0.5 } else { *c });
            }
            push(&mut out, p, *s);
        }
    } else {
        for s in &field.values {
            push(&mut out, p, *s);
        }
    }
    out
}

/// The gradient texture of `gradient_storage = "separate"`: RGBA texels, the normal as the
/// interleaved layout stores it (remapped in UNORM), A unused (0), x fastest.
pub fn pack_gradient(normals: &[[f32; 3]], p: Precision) -> Vec<u8> {
    let mut out = Vec::with_capacity(normals.len() * 4 * p.bytes());
    for n in normals {
        for c in n {
            push(&mut out, p, if p.remapped() { c * 0.5 + 0.5 } else { *c });
        }
        push(&mut out, p, 0.0);
    }
    out
}

/// The values a sampler returns for the packed texels (for the reference to sample the same
/// quantised data when asked to).
pub fn quantize(v: f32, p: Precision) -> f32 {
    match p {
        Precision::Unorm8 => (v.clamp(0.0, 1.0) * 255.0).round() / 255.0,
        Precision::Unorm16 => (v.clamp(0.0, 1.0) * 65535.0).round() / 65535.0,
        Precision::Float32 => v,
    }
}
