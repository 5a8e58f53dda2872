//! The min-max block grid behind transfer-function-driven empty-space skipping (beyond the
//! thesis, as VkVolume does; thesis Sect. 3.2.4 motivates skipping, 3.4.6 the octree).
//!
//! Block (bx, by, bz) owns the sample positions in voxel space [b B, (b + 1) B) per axis
//! (voxel k's centre at k + 0.5). A trilinear sample at u reads voxels floor(u - 0.5) and
//! floor(u - 0.5) + 1, so the samples of block b read voxels b B - 1 ..= (b + 1) B: its min
//! and max are taken over that range (clamped to the volume), one voxel of overlap on each
//! side. Whether a block is empty depends on the classification and is decided on the GPU
//! (glsl/skip.comp); this grid depends only on the field.
//!
//! For an even block edge of 4 or more the grid also keeps the ranges of the block's eight
//! half-edge sub-blocks (`SubGrid`), each over its own voxels with the same one-voxel overlap. The
//! block's range is their union: sub-blocks 2b and 2b + 1 read voxels 2bh - 1 ..= 2bh + h and
//! (2b + 1)h - 1 ..= (2b + 2)h (h = B / 2), together exactly the block's b B - 1 ..= (b + 1) B.
//! The skip map marks which sub-blocks of an occupied block the classification may show, so
//! that a ray samples a quarter-volume less of a block's margin (glsl/lib/skip.glsl).

use super::Field;

/// A skip-map entry's distance bits (glsl/skip.comp, glsl/lib/skip.glsl): an occupied block's
/// entry (distance 0) holds its sub-block mask above them, from bit `SUB_SHIFT`, bit
/// x + 2y + 4z for sub-block (x, y, z) of the block.
pub const DISTANCE_BITS: u32 = 0xff;
pub const SUB_SHIFT: u32 = 8;

/// Per-block scalar range, x fastest.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockGrid {
    /// Voxels per block edge.
    pub block: usize,
    pub dims: [usize; 3],
    /// [min, max] per block.
    pub ranges: Vec<[f32; 2]>,
    /// The half-edge sub-blocks' ranges, for an even `block` of 4 or more (None otherwise).
    pub sub: Option<SubGrid>,
}

/// The ranges of blocks of half the edge, x fastest: sub-block 2b + (0 or 1) per axis lies in
/// block b. Along an axis where the volume ends inside a block's first half, the grid has no
/// second sub-block there (`dims` is ceil(n / h), which may be odd).
#[derive(Clone, Debug, PartialEq)]
pub struct SubGrid {
    pub dims: [usize; 3],
    pub ranges: Vec<[f32; 2]>,
}

impl BlockGrid {
    pub fn new(field: &Field, block: usize) -> Self {
        let block = block.max(1);
        // Sub-blocks of one voxel (blocks of 2) would be a range per voxel, 8 bytes each
        // (1 GiB at 512^3) and a storage buffer past the guaranteed range; blocks of 2 were
        // slower with them as well (where-the-time-goes.md section 17), so they have none.
        if has_sub_blocks(block) {
            let sub = Self::direct(field, block / 2);
            let dims = field.dims.map(|n| n.div_ceil(block));
            let ranges = union_of_halves(&sub.ranges, sub.dims, dims);
            return Self { block, dims, ranges, sub: Some(SubGrid { dims: sub.dims, ranges: sub.ranges }) };
        }
        Self::direct(field, block)
    }

    /// The grid reduced straight from the voxels, with no sub-blocks.
    fn direct(field: &Field, block: usize) -> Self {
        // Separable: each voxel is the range [v, v]; reduce along x (straight from the
        // voxels, so that no range array of the volume's size is made), then y, then z, each over
        // the block's voxel range with its one-voxel overlap.
        let (mut ranges, mut dims) = reduce_axis(&field.values, |v| [v, v], field.dims, 0, block);
        for axis in 1..3 {
            (ranges, dims) = reduce_axis(&ranges, |r| r, dims, axis, block);
        }
        Self { block, dims, ranges, sub: None }
    }

    pub fn len(&self) -> usize {
        self.ranges.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ranges.is_empty()
    }
}

/// Whether blocks of `block` voxels a side keep half-edge sub-blocks: an even edge of 4 or
/// more (`BlockGrid::new`; the skip map's plan counts their ranges by the same rule).
pub fn has_sub_blocks(block: usize) -> bool {
    block % 2 == 0 && block >= 4
}

/// Merge the ranges (`range` of each cell of `src`) of `dims` (x fastest) along `axis` into
/// blocks of `block` cells with one cell of overlap on each side: the new grid has
/// ceil(n / block) cells on that axis.
fn reduce_axis<T: Copy + Sync>(
    src: &[T],
    range: impl Fn(T) -> [f32; 2] + Sync,
    dims: [usize; 3],
    axis: usize,
    block: usize,
) -> (Vec<[f32; 2]>, [usize; 3]) {
    let n = dims[axis];
    let mut out_dims = dims;
    out_dims[axis] = n.div_ceil(block);
    let s_in = [1, dims[0], dims[0] * dims[1]][axis];
    let [ox, oy, oz] = out_dims;
    let mut out = vec![[f32::INFINITY, f32::NEG_INFINITY]; ox * oy * oz];
    // Slice z of the output, on the host's threads.
    super::par::for_each_slice(&mut out, ox * oy, 0, |z, slice| {
        for y in 0..oy {
            for x in 0..ox {
                let p = [x, y, z];
                // The same cell in the source grid with the blocked coordinate at 0.
                let mut base = [x, y, z];
                base[axis] = 0;
                let b = base[0] + dims[0] * (base[1] + dims[1] * base[2]);
                let r = &mut slice[x + ox * y];
                for t in (p[axis] * block).saturating_sub(1)..((p[axis] + 1) * block + 1).min(n) {
                    let v = range(src[b + t * s_in]);
                    r[0] = r[0].min(v[0]);
                    r[1] = r[1].max(v[1]);
                }
            }
        }
    });
    (out, out_dims)
}

/// Each block's range as the union of its (up to) eight sub-blocks' ranges.
fn union_of_halves(sub: &[[f32; 2]], sdims: [usize; 3], dims: [usize; 3]) -> Vec<[f32; 2]> {
    let [gx, gy, gz] = dims;
    let mut out = vec![[f32::INFINITY, f32::NEG_INFINITY]; gx * gy * gz];
    for z in 0..sdims[2] {
        for y in 0..sdims[1] {
            for x in 0..sdims[0] {
                let v = sub[x + sdims[0] * (y + sdims[1] * z)];
                let r = &mut out[x / 2 + gx * (y / 2 + gy * (z / 2))];
                r[0] = r[0].min(v[0]);
                r[1] = r[1].max(v[1]);
            }
        }
    }
    out
}

/// The Chebyshev distance, in blocks, from every block to the nearest occupied one (0 for an
/// occupied block; `cap` where none is within `cap`): the f64-free CPU twin of the compute
/// shader's three separable passes, by brute force. For tests and small grids.
pub fn chebyshev_brute(dims: [usize; 3], occupied: &[bool], cap: u32) -> Vec<u32> {
    let [gx, gy, gz] = dims;
    let occ: Vec<[usize; 3]> = (0..gz)
        .flat_map(|z| (0..gy).flat_map(move |y| (0..gx).map(move |x| [x, y, z])))
        .filter(|p| occupied[p[0] + gx * (p[1] + gy * p[2])])
        .collect();
    (0..gz)
        .flat_map(|z| (0..gy).flat_map(move |y| (0..gx).map(move |x| [x, y, z])))
        .map(|p| {
            occ.iter().map(|q| (0..3).map(|k| p[k].abs_diff(q[k])).max().unwrap() as u32).min().unwrap_or(cap).min(cap)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_cover_every_voxel_a_sample_of_the_block_reads() {
        // A 10 x 7 x 5 field of distinct values, blocks of 4 (uneven last blocks).
        let dims = [10, 7, 5];
        let values: Vec<f32> = (0..350).map(|i| ((i * 37) % 101) as f32 / 100.0).collect();
        let field = Field { dims, spacing: [1.0; 3], values };
        let g = BlockGrid::new(&field, 4);
        assert_eq!(g.dims, [3, 2, 2]);
        for bz in 0..2 {
            for by in 0..2 {
                for bx in 0..3 {
                    let b = [bx, by, bz];
                    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
                    for z in 0..5 {
                        for y in 0..7 {
                            for x in 0..10 {
                                let p = [x, y, z];
                                // Voxel p is read by a sample of block b when it lies in
                                // b*4 - 1 ..= b*4 + 4 on every axis.
                                if (0..3).all(|k| p[k] + 1 >= b[k] * 4 && p[k] <= b[k] * 4 + 4) {
                                    lo = lo.min(field.at(x, y, z));
                                    hi = hi.max(field.at(x, y, z));
                                }
                            }
                        }
                    }
                    assert_eq!(g.ranges[bx + 3 * (by + 2 * bz)], [lo, hi], "block {b:?}");
                }
            }
        }
    }

    #[test]
    fn even_blocks_are_the_union_of_their_halves() {
        // Uneven last blocks on every axis, and a last block whose second half is outside.
        for dims in [[10, 7, 5], [9, 6, 13], [4, 4, 4]] {
            let n = dims[0] * dims[1] * dims[2];
            let values: Vec<f32> = (0..n).map(|i| ((i * 37) % 101) as f32 / 100.0).collect();
            let field = Field { dims, spacing: [1.0; 3], values };
            for block in [4, 6, 8] {
                let g = BlockGrid::new(&field, block);
                let direct = BlockGrid::direct(&field, block);
                assert_eq!((g.dims, &g.ranges), (direct.dims, &direct.ranges), "{dims:?} block {block}");
                let sub = g.sub.as_ref().expect("an even block has sub-blocks");
                let half = BlockGrid::direct(&field, block / 2);
                assert_eq!((sub.dims, &sub.ranges), (half.dims, &half.ranges));
            }
            assert!(BlockGrid::new(&field, 3).sub.is_none());
            assert!(BlockGrid::new(&field, 2).sub.is_none(), "no sub-blocks of one voxel");
        }
    }

    #[test]
    fn chebyshev_brute_is_the_max_norm() {
        let dims = [5, 4, 3];
        let mut occ = vec![false; 60];
        occ[0] = true; // (0, 0, 0)
        let d = chebyshev_brute(dims, &occ, 255);
        assert_eq!(d[0], 0);
        assert_eq!(d[4 + 5 * (3 + 4 * 2)], 4); // (4, 3, 2)
        assert_eq!(d[1 + 5 * (1 + 4)], 1); // (1, 1, 1)
        assert!(chebyshev_brute(dims, &[false; 60], 7).iter().all(|&v| v == 7));
    }
}
