//! 3D bump mapping (thesis Sect. 5.3.1, Eq 5.19, Figs 5.12-5.15): before lighting, the
//! sample's normal N is perturbed by the gradient normal V of a solid noise texture,
//! bump(N, V, k) = k N + V, normalised. A `normal` stage, so lighting (specular included)
//! sees the bumped normal on every technique and lit classification. V is the outward
//! normal of the noise field (minus its gradient), times `strength`: from a pre-computed
//! block holding the noise gradient in RGB (built by central differences in f64 at the texel
//! centres, mirrored repeat, trilinear, each component's sign flipped in the tiles that
//! mirror its axis) or from central differences of local noise in the
//! shader; or any 3D texture (`noise = "file"`: a NIfTI or NRRD volume at `path`, normalised
//! to [0, 1] over its range, its gradient by central differences per lattice unit, read
//! through the same pre-computed route: `cells` lattice cells over the file's extent,
//! mirrored beyond). GLSL: glsl/effects/bump.glsl.

use super::{texture, EffectDef, ParamDef, ParamKind, SampleCtx, Stage, TextureData, TextureDecl, Twin, Values};
use crate::noise;
use glam::DVec3;
use std::sync::Arc;

/// Central-difference step of the local route, lattice units (GPU and twin alike).
pub const H: f64 = 1.0 / 64.0;

const PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "noise",
        kind: ParamKind::Enum { default: "precomputed", options: &["precomputed", "local", "file"] },
        doc: "a pre-computed gradient block (Sect. 5.3.1), central differences of local noise, or any 3D \
              texture: the volume file at `path`",
    },
    ParamDef {
        name: "path",
        kind: ParamKind::Path { extensions: &["nii", "gz", "nrrd", "nhdr"] },
        doc: "noise = \"file\": a NIfTI or NRRD volume (relative to the scene) whose gradient bumps the surface",
    },
    ParamDef {
        name: "octaves",
        kind: ParamKind::Int { default: 1, min: 1, max: 4 },
        doc: "octaves of noise summed into the bump field (each at twice the frequency, half the amplitude)",
    },
    ParamDef {
        name: "block_size",
        kind: ParamKind::Int { default: 64, min: 8, max: 256 },
        doc: "edge of the pre-computed gradient block in texels",
    },
    ParamDef {
        name: "k",
        kind: ParamKind::Float { default: 1.0, min: 0.0, max: 100.0 },
        doc: "weight of the surface normal in k N + V (Eq 5.19): larger is smoother",
    },
    ParamDef {
        name: "strength",
        kind: ParamKind::Float { default: 0.6, min: -10.0, max: 10.0 },
        doc: "scale of the noise normal V (negative: dents for bumps)",
    },
    ParamDef {
        name: "scale",
        kind: ParamKind::Float { default: 8.0, min: 1e-3, max: 1e3 },
        doc: "noise lattice cells per world unit",
    },
    ParamDef {
        name: "cells",
        kind: ParamKind::Float { default: 4.0, min: 0.25, max: 64.0 },
        doc: "lattice cells the pre-computed block covers per axis (mirrored beyond)",
    },
];

/// Whether the shader reads a pre-computed gradient block (of noise, or of a file).
fn precomputed(v: &Values) -> bool {
    v.choice("noise") != "local"
}

/// Largest 3D texture file accepted: its RGBA32F block is 16 bytes a voxel (64 MiB here),
/// and at most MAX_FILE_EDGE texels an axis (within every device's 3D image limit that
/// voltex meets elsewhere).
pub const MAX_FILE_VOXELS: usize = 1 << 22;
pub const MAX_FILE_EDGE: usize = 1024;

const BLOCK: &str = "bump_block";
const PERM: &str = "bump_perm";

/// The uniform parameters `build_texture` reads (`super::texture_params`): keys may not
/// change them, the block being built once with the renderer.
pub const TEXTURE_PARAMS: &[&str] = &["cells"];

/// The file's dimensions from its header ([1, 1, 1] where it cannot be read: `check`
/// refuses that first).
fn file_dims(v: &Values) -> [u32; 3] {
    v.path("path")
        .and_then(|p| crate::volume::io::probe_file(p).ok())
        .map(|(d, _)| d.map(|n| n as u32))
        .unwrap_or([1; 3])
}

fn textures(v: &Values) -> Vec<TextureDecl> {
    let n = v.int("block_size") as u32;
    let extent = if v.choice("noise") == "file" { file_dims(v) } else { [n; 3] };
    vec![if precomputed(v) {
        TextureDecl {
            name: BLOCK.into(),
            dim: texture::Dim::D3,
            extent,
            channels: 4,
            filter: texture::Filter::Linear,
            wrap: texture::Wrap::MirroredRepeat,
        }
    } else {
        super::noise_perm_decl(PERM)
    }]
}

/// The bump field: `octaves` of noise, each at twice the frequency and half the amplitude.
fn field(q: DVec3, octaves: u32) -> f64 {
    (0..octaves)
        .map(|i| {
            let f = (1u32 << i) as f64;
            noise::perlin3([q.x * f, q.y * f, q.z * f]) / f
        })
        .sum()
}

/// Central differences of the bump field at q, step H.
fn gradient(q: DVec3, octaves: u32) -> DVec3 {
    let d = |e: DVec3| (field(q + e * H, octaves) - field(q - e * H, octaves)) / (2.0 * H);
    DVec3::new(d(DVec3::X), d(DVec3::Y), d(DVec3::Z))
}

/// The block of a 3D texture file: its values normalised over their range, and their
/// gradient by central differences (one-sided at the faces) in lattice units, `cells` of
/// them over the file's extent on each axis.
fn file_block(d: &TextureDecl, v: &Values) -> TextureData {
    let path = v.path("path").expect("validated: noise = \"file\" has a path");
    let field = crate::volume::io::load_file(path)
        .map(|vol| vol.to_field(crate::volume::Window::Auto))
        .unwrap_or_else(|_| crate::volume::Field { dims: [1; 3], spacing: [1.0; 3], values: vec![0.0] });
    let [nx, ny, nz] = field.dims;
    let cells = v.float("cells");
    let at = |x: usize, y: usize, z: usize| field.values[x + nx * (y + ny * z)] as f64;
    let mut texels = Vec::with_capacity(nx * ny * nz * 4);
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let p = [x, y, z];
                let mut g = [0.0f64; 3];
                for (a, n) in field.dims.iter().enumerate() {
                    if *n < 2 {
                        continue;
                    }
                    let (mut lo, mut hi) = (p, p);
                    lo[a] = p[a].saturating_sub(1);
                    hi[a] = (p[a] + 1).min(n - 1);
                    let texels_apart = (hi[a] - lo[a]) as f64;
                    // Per lattice unit: n / cells texels a unit.
                    g[a] = (at(hi[0], hi[1], hi[2]) - at(lo[0], lo[1], lo[2])) / texels_apart * (*n as f64 / cells);
                }
                texels.extend_from_slice(&[g[0] as f32, g[1] as f32, g[2] as f32, at(x, y, z) as f32]);
            }
        }
    }
    texels.resize(d.texel_count() * 4, 0.0);
    TextureData { decl: d.clone(), texels }
}

fn build_texture(d: &TextureDecl, v: &Values) -> TextureData {
    if d.name == PERM {
        return super::noise_perm_data(d);
    }
    if v.choice("noise") == "file" {
        return file_block(d, v);
    }
    let n = d.extent[0] as usize;
    let cells = v.float("cells");
    let octaves = v.int("octaves") as u32;
    let mut texels = vec![0.0f32; n * n * n * 4];
    let threads = std::thread::available_parallelism().map(|t| t.get()).unwrap_or(1);
    std::thread::scope(|s| {
        for (t, chunk) in texels.chunks_mut(n * n * 4 * n.div_ceil(threads)).enumerate() {
            s.spawn(move || {
                for (k, px) in chunk.chunks_mut(4).enumerate() {
                    let idx = t * n * n * n.div_ceil(threads) + k;
                    let (x, y, z) = (idx % n, idx / n % n, idx / (n * n));
                    let q = DVec3::new(x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5) * (cells / n as f64);
                    let g = gradient(q, octaves);
                    px.copy_from_slice(&[g.x as f32, g.y as f32, g.z as f32, field(q, octaves) as f32]);
                }
            });
        }
    });
    TextureData { decl: d.clone(), texels }
}

fn check(v: &Values) -> Result<(), (&'static str, String)> {
    let file = v.choice("noise") == "file";
    match (file, v.path("path")) {
        (true, None) => {
            Err(("path", "noise = \"file\" needs `path`, a NIfTI or NRRD volume relative to the scene".into()))
        }
        (false, Some(_)) => {
            Err(("path", "a path is read only with noise = \"file\": remove `path` or set noise = \"file\"".into()))
        }
        (true, Some(p)) => {
            let (dims, _) = crate::volume::io::probe_file(p).map_err(|e| ("path", e.to_string()))?;
            let voxels: usize = dims.iter().product();
            if voxels > MAX_FILE_VOXELS || dims.iter().any(|&n| n > MAX_FILE_EDGE) {
                return Err((
                    "path",
                    format!(
                        "{} is {}x{}x{} voxels; a bump texture may have at most {MAX_FILE_VOXELS}, at most \
                         {MAX_FILE_EDGE} an axis (its block holds 16 bytes a voxel): resample it smaller",
                        p.display(),
                        dims[0],
                        dims[1],
                        dims[2]
                    ),
                ));
            }
            // The header only: check runs at every validation (keys, the demo's panel); the
            // voxels are decoded once, when the block is built.
            Ok(())
        }
        (false, None) => Ok(()),
    }
}

/// The block's gradient at normalised coordinate u: the filtered RGB, each component's sign
/// flipped in the tiles that mirror its axis (the block holds the field reflected there).
fn block_gradient(b: &TextureData, u: DVec3) -> DVec3 {
    let t = b.sample(u.to_array());
    let s = texture::mirrored_sign;
    DVec3::new(t[0] * s(u.x), t[1] * s(u.y), t[2] * s(u.z))
}

struct Bump {
    block: Option<Arc<TextureData>>,
    octaves: u32,
    k: f64,
    strength: f64,
    scale: f64,
    cells: f64,
}

impl Twin for Bump {
    fn normal(&self, n: DVec3, x: &SampleCtx) -> DVec3 {
        let q = x.p * self.scale;
        let g = match &self.block {
            Some(b) => block_gradient(b, q / self.cells),
            None => gradient(q, self.octaves),
        };
        // Eq 5.19 with V the outward noise normal, minus the gradient, scaled.
        let b = self.k * n - self.strength * g;
        if b.length() > 1e-12 {
            b.normalize()
        } else {
            n
        }
    }
}

fn twin(v: &Values, textures: &[Arc<TextureData>]) -> Box<dyn Twin> {
    Box::new(Bump {
        block: textures.iter().find(|t| t.decl.name == BLOCK).cloned(),
        octaves: v.int("octaves") as u32,
        k: v.float("k"),
        strength: v.float("strength"),
        scale: v.float("scale"),
        cells: v.float("cells"),
    })
}

pub const DEF: EffectDef = EffectDef {
    kind: "bump-3d",
    summary: "3D bump mapping: the normal perturbed by a noise field's normal, k N + V (thesis Sect. 5.3.1, Eq 5.19)",
    glsl: "effects/bump.glsl",
    prefix: "bump",
    stages: &[Stage::Normal],
    params: PARAMS,
    techniques: super::ALL_TECHNIQUES,
    classifications: super::ALL_CLASSIFICATIONS,
    textures,
    build_texture,
    check,
    uniforms: super::same_uniforms,
    leap_level: super::no_leap_level,
    gradient: super::no_gradient,
    transfer: super::no_transfer,
    prepared: TEXTURE_PARAMS,
    rates: &[],
    converged: &[("noise", "local")],
    twin,
};

#[cfg(test)]
mod tests {
    use super::super::Value;
    use super::*;

    #[test]
    fn the_block_gradient_is_the_slope_of_the_mirrored_field_in_every_tile() {
        let mut v = Values(PARAMS.iter().map(|p| (p.name, p.default_value())).collect());
        let mut set = |name: &str, value: Value| v.0.iter_mut().find(|(n, _)| *n == name).unwrap().1 = value;
        set("block_size", Value::Int(32));
        set("cells", Value::Float(4.0));
        let decl = &textures(&v)[0];
        let b = build_texture(decl, &v);
        let cells = v.float("cells");
        // The field in the alpha channel, read through the same mirrored sampler: its slope
        // per lattice unit by central differences over a quarter texel.
        let h = 0.25 / 32.0;
        let field = |u: DVec3| b.sample(u.to_array())[3];
        let mut checked = 0;
        for i in 0..27 {
            // A point in each tile of [-1, 2)^3, a third of the way in (off the seams).
            let tile = DVec3::new((i % 3) as f64 - 1.0, (i / 3 % 3) as f64 - 1.0, (i / 9) as f64 - 1.0);
            for f in [0.31, 0.57, 0.78] {
                let u = tile + DVec3::new(f, 1.0 - f, 0.25 + 0.5 * f);
                let slope = DVec3::new(
                    field(u + DVec3::X * h) - field(u - DVec3::X * h),
                    field(u + DVec3::Y * h) - field(u - DVec3::Y * h),
                    field(u + DVec3::Z * h) - field(u - DVec3::Z * h),
                ) / (2.0 * h * cells);
                let g = block_gradient(&b, u);
                if slope.length() < 0.2 {
                    continue;
                }
                checked += 1;
                let cos = g.dot(slope) / (g.length() * slope.length());
                assert!(cos > 0.9, "tile {tile}, u {u}: gradient {g} against the field's slope {slope} (cos {cos})");
            }
        }
        assert!(checked >= 60, "only {checked} points had a slope to compare");
    }
}
