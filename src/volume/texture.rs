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
use std::ops::Range;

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

/// The memory order of the texture's axes. Zyx exchanges x and z: texel (i, j, k) of the
/// texture holds voxel (k, j, i), so the texture is nz x ny x nx, its x fastest.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axes {
    Xyz,
    Zyx,
}

impl Axes {
    /// The texture's extent for a volume of `dims` voxels (x, y, z).
    pub fn extent(self, [x, y, z]: [usize; 3]) -> [usize; 3] {
        match self {
            Axes::Xyz => [x, y, z],
            Axes::Zyx => [z, y, x],
        }
    }

    /// The voxel indices (x fastest in the volume) in the texture's memory order.
    fn order(self, [nx, ny, nz]: [usize; 3]) -> Box<dyn Iterator<Item = usize>> {
        match self {
            Axes::Xyz => Box::new(0..nx * ny * nz),
            // Texture x runs over voxel z, texture z over voxel x.
            Axes::Zyx => Box::new(
                (0..nx).flat_map(move |x| (0..ny).flat_map(move |y| (0..nz).map(move |z| x + nx * (y + ny * z)))),
            ),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Encoding {
    pub precision: Precision,
    pub gradient: bool,
    pub axes: Axes,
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

/// One channel's value at precision `p` into the first bytes of `out`.
#[inline(always)]
fn put(out: &mut [u8], p: Precision, v: f32) {
    match p {
        Precision::Unorm8 => out[0] = round_unorm(v, 255.0) as u8,
        Precision::Unorm16 => out[..2].copy_from_slice(&(round_unorm(v, 65535.0) as u16).to_le_bytes()),
        Precision::Float32 => out[..4].copy_from_slice(&v.to_le_bytes()),
    }
}

/// `(v.clamp(0, 1) * max).round()`, exactly (half away from zero; NaN to 0), without the
/// libm call `round` is on x86-64's baseline: a truncation, and the fraction left, which
/// is exact for a non-negative x (below 1 the integer part is 0; from 1 on, x and its
/// integer part are within a factor of two).
#[inline(always)]
fn round_unorm(v: f32, max: f32) -> u32 {
    let x = v.clamp(0.0, 1.0) * max;
    let t = x as u32;
    t + (x - t as f32 >= 0.5) as u32
}

/// What a texel holds, from voxel-ordered (x fastest) arrays.
#[derive(Clone, Copy)]
enum Texels<'a> {
    /// The scalar alone (one channel).
    Scalar(&'a [f32]),
    /// The thesis layout: the normal in RGB (remapped in UNORM), the scalar in A.
    NormalScalar(&'a [[f32; 3]], &'a [f32]),
    /// The separate gradient texture: the normal in RGB, A unused (0).
    NormalZero(&'a [[f32; 3]]),
}

impl Texels<'_> {
    fn channels(self) -> usize {
        match self {
            Texels::Scalar(_) => 1,
            _ => 4,
        }
    }

    /// Voxel v's texel into `out` (exactly one texel's bytes).
    #[inline(always)]
    fn write(self, v: usize, p: Precision, out: &mut [u8]) {
        let b = p.bytes();
        let normal = |out: &mut [u8], n: [f32; 3]| {
            for (c, x) in n.into_iter().enumerate() {
                put(&mut out[c * b..], p, if p.remapped() { x * 0.5 + 0.5 } else { x });
            }
        };
        match self {
            Texels::Scalar(s) => put(out, p, s[v]),
            Texels::NormalScalar(n, s) => {
                normal(out, n[v]);
                put(&mut out[3 * b..], p, s[v]);
            }
            Texels::NormalZero(n) => {
                normal(out, n[v]);
                put(&mut out[3 * b..], p, 0.0);
            }
        }
    }
}

/// The texture's depth slices `slices` (its z, in `axes` order) of `texels`, tightly packed
/// into `out`, x fastest, on the host's threads (src/volume/par.rs).
fn pack_slices(texels: Texels, dims: [usize; 3], p: Precision, axes: Axes, slices: Range<usize>, out: &mut [u8]) {
    let [nx, ny, _] = dims;
    let [tx, ty, _] = axes.extent(dims);
    let texel = texels.channels() * p.bytes();
    let slice = tx * ty * texel;
    assert_eq!(out.len(), slices.len() * slice, "pack_slices: output size does not match the slices");
    // A run of slices from texture slice k0 into `out`.
    let run = |k0: usize, out: &mut [u8]| match axes {
        Axes::Xyz => {
            for (s, slice) in out.chunks_exact_mut(slice).enumerate() {
                let base = nx * ny * (k0 + s);
                for (t, texel) in slice.chunks_exact_mut(texel).enumerate() {
                    texels.write(base + t, p, texel);
                }
            }
        }
        // Texel (i, j, k) holds voxel (k, j, i), so that along a texture row the voxels are a
        // slice apart, and neighbouring slices hold neighbouring voxels: GROUP slices are made
        // together, each voxel row read once, where one slice at a time read a cache line (and
        // a page) for every texel.
        Axes::Zyx => {
            const GROUP: usize = 64;
            let n = out.len() / slice;
            for g in (0..n).step_by(GROUP) {
                let m = GROUP.min(n - g);
                for j in 0..ty {
                    for i in 0..tx {
                        let v = k0 + g + nx * (j + ny * i);
                        for kk in 0..m {
                            let at = (g + kk) * slice + (j * tx + i) * texel;
                            texels.write(v + kk, p, &mut out[at..at + texel]);
                        }
                    }
                }
            }
        }
    };
    super::par::for_each_run(out, slice, slices.start, run);
}

/// The texels of texture slices `slices` (`enc.axes` order, along the texture's z) into
/// `out`, tightly packed, x fastest: what `pack` holds for those slices. `normals` must be
/// given when `enc.gradient`; a normal keeps its world components in either order.
pub fn pack_into(field: &Field, normals: Option<&[[f32; 3]]>, enc: Encoding, slices: Range<usize>, out: &mut [u8]) {
    let texels = if enc.gradient {
        Texels::NormalScalar(normals.expect("gradient encoding needs normals"), &field.values)
    } else {
        Texels::Scalar(&field.values)
    };
    pack_slices(texels, field.dims, enc.precision, enc.axes, slices, out);
}

/// Tightly packed texels in `enc.axes` order, the texture's x fastest (`pack_into` for every
/// slice, into one whole `Vec`: the renderers upload through `pack_into` slab by slab).
pub fn pack(field: &Field, normals: Option<&[[f32; 3]]>, enc: Encoding) -> Vec<u8> {
    let mut out = vec![0; field.values.len() * enc.texel_bytes()];
    pack_into(field, normals, enc, 0..enc.axes.extent(field.dims)[2], &mut out);
    out
}

/// The bits of the largest float16 at or below `v` (0 for `v` at or below 0 or NaN, the
/// largest finite half above its range): a distance stored so is never longer than the one
/// given. Exact for values that are halves already.
pub fn f16_bits_down(v: f32) -> u16 {
    if v.is_nan() || v <= 0.0 {
        return 0;
    }
    let bits = v.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 127 + 15;
    if e >= 31 {
        return 0x7bff;
    }
    if e >= 1 {
        // A normal half: the mantissa truncated, which rounds a positive value down.
        return ((e as u16) << 10) | ((bits >> 13) & 0x3ff) as u16;
    }
    // A subnormal half, m 2^-24 with m < 1024 (the product by a power of two is exact).
    (v * 16_777_216.0).floor() as u16
}

/// The value of the float16 `bits` (finite halves only, as `f16_bits_down` gives).
pub fn f16_value(bits: u16) -> f32 {
    let (e, m) = (((bits >> 10) & 0x1f) as i32, (bits & 0x3ff) as f32);
    let sign = if bits & 0x8000 != 0 { -1.0 } else { 1.0 };
    sign * if e == 0 { m / 16_777_216.0 } else { (1.0 + m / 1024.0) * 2f32.powi(e - 15) }
}

/// `v` rounded down to a float16, as an f32 (what an R16_SFLOAT texel of `f16_bits_down`
/// returns to a shader).
pub fn f16_down(v: f32) -> f32 {
    f16_value(f16_bits_down(v))
}

/// One R16_SFLOAT texel per cell of `cell`^3 voxels (the last cells along an axis cut by
/// the edge), in `axes` order: the smallest value of the cell's voxels, rounded down to a
/// half (`f16_bits_down`). For the leap cells, whose voxels all hold their cell's smallest
/// distance in a half already (src/scene/prepare.rs leap_cells), that is exactly what each
/// voxel holds; for any other field it is still never above a voxel's own value.
pub fn pack_cells_f16(values: &[f32], dims: [usize; 3], cell: usize, axes: Axes) -> Vec<u8> {
    let min = cell_minima(values, dims, cell);
    axes.order(cell_grid(dims, cell)).flat_map(|i| f16_bits_down(min[i]).to_le_bytes()).collect()
}

/// The grid of cells of `cell`^3 voxels over a field of `dims` (the last cells along an axis
/// cut by the edge).
pub fn cell_grid(dims: [usize; 3], cell: usize) -> [usize; 3] {
    dims.map(|n| n.div_ceil(cell.max(1)))
}

/// The cell (x fastest, in `cell_grid`) holding voxel `i` (x fastest) of a field of `dims`.
pub fn cell_of(i: usize, [nx, ny, _]: [usize; 3], cell: usize) -> usize {
    let cell = cell.max(1);
    let (cx, cy) = (nx.div_ceil(cell), ny.div_ceil(cell));
    i % nx / cell + cx * (i / nx % ny / cell + cy * (i / (nx * ny) / cell))
}

/// The smallest value of each cell's voxels, cells x fastest.
pub fn cell_minima(values: &[f32], dims: [usize; 3], cell: usize) -> Vec<f32> {
    let [cx, cy, cz] = cell_grid(dims, cell);
    let mut min = vec![f32::INFINITY; cx * cy * cz];
    for (i, &v) in values.iter().enumerate() {
        let k = cell_of(i, dims, cell);
        min[k] = min[k].min(v);
    }
    min
}

/// The gradient texture of `gradient_storage = "separate"`: RGBA texels, the normal as the
/// interleaved layout stores it (remapped in UNORM), A unused (0), in `axes` order.
pub fn pack_gradient(normals: &[[f32; 3]], dims: [usize; 3], p: Precision, axes: Axes) -> Vec<u8> {
    let mut out = vec![0; normals.len() * 4 * p.bytes()];
    pack_gradient_into(normals, dims, p, axes, 0..axes.extent(dims)[2], &mut out);
    out
}

/// `pack_gradient`'s texels of texture slices `slices` into `out` (as `pack_into`).
pub fn pack_gradient_into(
    normals: &[[f32; 3]],
    dims: [usize; 3],
    p: Precision,
    axes: Axes,
    slices: Range<usize>,
    out: &mut [u8],
) {
    pack_slices(Texels::NormalZero(normals), dims, p, axes, slices, out);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Rounded down to a half: never above the value, and the next half up is above it;
    /// halves are kept exactly, subnormal ones included.
    #[test]
    fn f16_down_is_the_largest_half_at_or_below() {
        let mut v = 1e-9f32;
        while v < 70000.0 {
            for x in [v, v * 1.000_37, v * 1.5 + 1e-7] {
                let b = f16_bits_down(x);
                let d = f16_value(b);
                assert!(d <= x, "{x}: {d} above it");
                if b < 0x7bff {
                    assert!(f16_value(b + 1) > x, "{x}: {d} is not the largest half below it");
                }
                assert_eq!(f16_bits_down(d), b, "{x}: the half {d} is not kept exactly");
            }
            v *= 1.37;
        }
        assert_eq!(f16_bits_down(0.0), 0);
        assert_eq!(f16_bits_down(-1.0), 0);
        assert_eq!(f16_bits_down(f32::NAN), 0);
        assert_eq!(f16_value(0x3c00), 1.0);
        assert_eq!(f16_value(0x0001), 2f32.powi(-24));
        assert_eq!(f16_value(0x7bff), 65504.0);
    }

    /// A 3 x 2 x 4 field whose voxel (x, y, z) holds x + 10 y + 100 z (over 1000, to fit
    /// unorm), its normal (x, y, z) / 8.
    fn field() -> (Field, Vec<[f32; 3]>) {
        let dims = [3, 2, 4];
        let mut values = Vec::new();
        let mut normals = Vec::new();
        for z in 0..4 {
            for y in 0..2 {
                for x in 0..3 {
                    values.push((x + 10 * y + 100 * z) as f32 / 1000.0);
                    normals.push([x as f32 / 8.0, y as f32 / 8.0, z as f32 / 8.0]);
                }
            }
        }
        (Field { dims, spacing: [1.0; 3], values }, normals)
    }

    fn floats(bytes: &[u8]) -> Vec<f32> {
        bytes.chunks(4).map(|c| f32::from_le_bytes(c.try_into().unwrap())).collect()
    }

    #[test]
    fn zyx_puts_voxel_x_y_z_at_texel_z_y_x_and_keeps_the_normal_world_ordered() {
        let (f, n) = field();
        assert_eq!(Axes::Zyx.extent(f.dims), [4, 2, 3]);
        let enc = Encoding { precision: Precision::Float32, gradient: true, axes: Axes::Zyx };
        let t = floats(&pack(&f, Some(&n), enc));
        // Texel (i, j, k) of the 4 x 2 x 3 texture, i fastest.
        for k in 0..3 {
            for j in 0..2 {
                for i in 0..4 {
                    let texel = &t[4 * (i + 4 * (j + 2 * k))..][..4];
                    let (x, y, z) = (k, j, i);
                    assert_eq!(texel[3], (x + 10 * y + 100 * z) as f32 / 1000.0, "texel {i} {j} {k}");
                    assert_eq!(&texel[..3], &[x as f32 / 8.0, y as f32 / 8.0, z as f32 / 8.0]);
                }
            }
        }
        let g = floats(&pack_gradient(&n, f.dims, Precision::Float32, Axes::Zyx));
        assert_eq!(&g[4 * (1 + 4 * (1 + 2 * 2))..][..4], &[2.0 / 8.0, 1.0 / 8.0, 1.0 / 8.0, 0.0]);
    }

    /// The packing as it was before slabs and threads: one voxel at a time in the texture's
    /// memory order (`Axes::order`), each channel rounded by `f32::round`. The twin that
    /// `pack_into` is held to.
    fn pack_twin(
        values: &[f32],
        normals: Option<&[[f32; 3]]>,
        zero_a: bool,
        dims: [usize; 3],
        p: Precision,
        axes: Axes,
    ) -> Vec<u8> {
        let mut out = Vec::new();
        let mut push = |v: f32| match p {
            Precision::Unorm8 => out.push((v.clamp(0.0, 1.0) * 255.0).round() as u8),
            Precision::Unorm16 => out.extend_from_slice(&((v.clamp(0.0, 1.0) * 65535.0).round() as u16).to_le_bytes()),
            Precision::Float32 => out.extend_from_slice(&v.to_le_bytes()),
        };
        for i in axes.order(dims) {
            if let Some(n) = normals {
                for c in n[i] {
                    push(if p.remapped() { c * 0.5 + 0.5 } else { c });
                }
                push(if zero_a { 0.0 } else { values[i] });
            } else {
                push(values[i]);
            }
        }
        out
    }

    /// `pack_into` and `pack_gradient_into`, over slabs of uneven depth and over the whole
    /// (on more than one thread: the largest case is over 1 MiB), give the twin's bytes at every
    /// precision, in both axis orders, for values and normals outside [0, 1] and ties of the
    /// rounding.
    #[test]
    fn slabs_and_threads_pack_the_twins_bytes() {
        let dims = [70, 33, 61];
        let count = dims[0] * dims[1] * dims[2];
        // Scalars from -0.2 to 1.2 with exact ties (k + 0.5) / 65535 and (k + 0.5) / 255 among them.
        let values: Vec<f32> = (0..count)
            .map(|i| match i % 5 {
                0 => ((i % 65535) as f32 + 0.5) / 65535.0,
                1 => ((i % 255) as f32 + 0.5) / 255.0,
                2 => 0.5 - 2f32.powi(-25),
                _ => (i as f32 * 0.618_034).fract() * 1.4 - 0.2,
            })
            .collect();
        let normals: Vec<[f32; 3]> =
            (0..count).map(|i| [((i * 7) % 13) as f32 / 6.0 - 1.0, -(values[i]), values[(i * 31) % count]]).collect();
        let field = Field { dims, spacing: [1.0; 3], values: values.clone() };
        for p in [Precision::Unorm8, Precision::Unorm16, Precision::Float32] {
            for axes in [Axes::Xyz, Axes::Zyx] {
                let depth = axes.extent(dims)[2];
                for gradient in [false, true] {
                    let enc = Encoding { precision: p, gradient, axes };
                    let twin = pack_twin(&values, gradient.then_some(&normals[..]), false, dims, p, axes);
                    assert_eq!(pack(&field, Some(&normals), enc), twin, "{enc:?}");
                    let slice = twin.len() / depth;
                    let mut z = 0;
                    for (k, deep) in [1, 7, 2, 30, 5, 100].into_iter().cycle().enumerate() {
                        let end = (z + deep).min(depth);
                        let mut out = vec![0xa5; (end - z) * slice];
                        pack_into(&field, Some(&normals), enc, z..end, &mut out);
                        assert!(out == twin[z * slice..end * slice], "{enc:?}: slab {k}, slices {z}..{end}");
                        z = end;
                        if z == depth {
                            break;
                        }
                    }
                }
                let twin = pack_twin(&values, Some(&normals), true, dims, p, axes);
                assert_eq!(pack_gradient(&normals, dims, p, axes), twin, "gradient {p:?} {axes:?}");
                let slice = twin.len() / depth;
                let mut out = vec![0; 3 * slice];
                pack_gradient_into(&normals, dims, p, axes, 4..7, &mut out);
                assert!(out == twin[4 * slice..7 * slice], "gradient {p:?} {axes:?}, slices 4..7");
            }
        }
    }

    /// The truncate-and-compare rounding is `f32::round` (half away from zero) on [0, 1] and
    /// beyond: every tie, the float just below a half, NaN, and a sweep.
    #[test]
    fn unorm_rounding_is_rounds() {
        let reference = |v: f32, m: f32| (v.clamp(0.0, 1.0) * m).round() as u32;
        for m in [255.0f32, 65535.0] {
            for k in 0..m as u32 {
                for v in [(k as f32 + 0.5) / m, k as f32 / m, f32::from_bits(((k as f32 + 0.5) / m).to_bits() - 1)] {
                    assert_eq!(round_unorm(v, m), reference(v, m), "{v} at {m}");
                }
            }
            for v in [f32::NAN, -1.0, 2.0, 0.5 - 2f32.powi(-25), 1.0 - f32::EPSILON, f32::MIN_POSITIVE] {
                assert_eq!(round_unorm(v, m), reference(v, m), "{v} at {m}");
            }
            let mut v = -0.1f32;
            while v < 1.1 {
                assert_eq!(round_unorm(v, m), reference(v, m), "{v} at {m}");
                v += 1.0 / 77_777.0;
            }
        }
    }

    #[test]
    fn xyz_is_the_stored_order() {
        let (f, _) = field();
        let enc = Encoding { precision: Precision::Float32, gradient: false, axes: Axes::Xyz };
        assert_eq!(floats(&pack(&f, None, enc)), f.values);
    }
}
