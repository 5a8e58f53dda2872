// TF-driven empty-space skipping in the ray caster (beyond the thesis, whose Sect. 3.4.6
// leaps through an octree; here the TF's occupied blocks, as a distance map). Needs
// lib/params.glsl; each look-up of the map is counted by lib/count.glsl.
#include "lib/count.glsl"
#ifndef SKIPPING
#define SKIPPING 0
#endif

#if SKIPPING
// Chebyshev distance, in blocks, from each block to the nearest occupied one (glsl/skip.comp),
// texel (x, y, z) for block (x, y, z), read by texelFetch. A texture and not the storage buffer
// the passes write: on lavapipe a storage-buffer read at a per-lane index took a quarter of a
// skipping frame (assets/evidence/where-the-time-goes.md, section 11).
layout(set = 0, binding = B_SKIP_DISTANCE) uniform usampler3D skip_tex;

// A ray in the map's block units: sample i lies at b0 + i * db, inv is the reciprocal step per
// axis (a huge positive value along an axis the ray runs parallel to), side 1 along an axis
// the ray runs up, 0 down. Made once a ray (skip_ray), so that a look-up and a box's exit
// take no division: on llvmpipe every branch of a look-up is executed for the whole SIMD
// group, the exit of an occupied sample's box included.
struct SkipRay {
    vec3 b0;
    vec3 db;
    vec3 inv;
    vec3 side;
};

// The ray whose sample i lies at texture coordinate tc0 + i * dtc.
SkipRay skip_ray(vec3 tc0, vec3 dtc) {
    vec3 scale = P.vol_dims / P.skip_block;
    SkipRay r;
    r.b0 = tc0 * scale;
    r.db = dtc * scale;
    bvec3 parallel = lessThan(abs(r.db), vec3(1e-20));
    r.inv = mix(1.0 / r.db, vec3(1e30), parallel);
    r.side = max(vec3(greaterThanEqual(r.db, vec3(0.0))), vec3(parallel));
    return r;
}

// Sample k's position in block units, and the block holding a position (clamped to the grid).
vec3 skip_pos(uint k, SkipRay r) {
    return r.b0 + float(int(k)) * r.db;
}

ivec3 skip_block(vec3 u) {
    return clamp(ivec3(floor(u)), ivec3(0), ivec3(P.skip_grid) - 1);
}

uint skip_entry(ivec3 b) {
    return texelFetch(skip_tex, b, 0).r;
}

// An entry's distance, in blocks, to the nearest occupied block (glsl/skip.comp); an occupied
// block's entry holds, from bit SKIP_SUB_SHIFT, which of its eight half-edge sub-blocks may
// contribute.
const uint SKIP_DISTANCE_BITS = 255u;
const uint SKIP_SUB_SHIFT = 8u;

// The first sample index after k that may lie outside the box lo .. hi (block units) which
// holds sample k: where the ray leaves the box through the face it runs toward, rounded to
// the sample grid, never past it (the 0.01 absorbs float rounding: the jump lands at or
// before the first sample outside).
uint exit_box(uint k, SkipRay r, vec3 lo, vec3 hi) {
    vec3 face = mix(lo, hi, r.side);
    vec3 t = (face - r.b0) * r.inv;
    float exit_k = min(min(t.x, t.y), t.z);
    // Capped where float32 still counts samples exactly (a huge exit along a near-parallel
    // axis would overflow the signed conversion, one instruction where the unsigned is many).
    return uint(int(max(min(ceil(exit_k - 0.01), 16777216.0), float(int(k + 1u)))));
}

// The same for the box of blocks b - radius .. b + radius per axis.
uint box_exit(uint k, SkipRay r, ivec3 b, float radius) {
    return exit_box(k, r, vec3(b) - radius, vec3(b) + (radius + 1.0));
}

// The first sample index >= i that may lie outside the empty box around sample i: i itself
// when sample i's sub-block may contribute. With distance d > 0, every block within d - 1 of
// sample i's block is empty, so the ray may jump to where it leaves that box; in an occupied
// block (d = 0) whose sub-block holding sample i is empty, to where it leaves the sub-block.
// The sub-blocks cut the samples a ray takes in an occupied block's transparent margin (a block
// of 4 reads 6 voxels a side, its sub-blocks 4). Both boxes are one exit: on llvmpipe both
// sides of a branch are executed, so the sub-block costs a few selects a look-up and no second
// exit (where-the-time-goes.md, section 17).
uint skip_to(uint i, SkipRay r) {
    COUNT_LOOKUP();
    vec3 u = skip_pos(i, r);
    ivec3 b = skip_block(u);
    uint e = skip_entry(b);
    uint d = e & SKIP_DISTANCE_BITS;
    // The sub-block of sample i in b, 0 or 1 per axis: the upper half where u - b >= 0.5
    // (u - b is exact in float32 for u in [b, b + 1); a sample past the grid's far face, held
    // in the last block by the clamp, counts as the upper half).
    vec3 s = vec3(greaterThanEqual(u - vec3(b), vec3(0.5)));
    uint bit = uint(dot(s, vec3(1.0, 2.0, 4.0))) + SKIP_SUB_SHIFT;
    if (d == 0u && ((e >> bit) & 1u) != 0u) return i;
    vec3 lo = d == 0u ? vec3(b) + 0.5 * s : vec3(b) - float(d - 1u);
    vec3 hi = d == 0u ? lo + 0.5 : vec3(b) + float(d);
    return exit_box(i, r, lo, hi);
}

// The first sample index >= i that may be occupied, or n or more when the ray leaves through
// empty boxes only: skip_to followed from box to box. Each turn moves i forward by at least
// one sample, so it ends. A ray caster calls it in a loop of its own before it samples, so
// that on SIMD hardware (llvmpipe's 8 lanes) a lane crossing empty boxes does not hold the
// group's sampling back one box at a time: every lane arrives at an occupied sample, then
// all sample together. back = 1 for slabs (pre-integration, multi-iso): slab i joins
// samples i - 1 and i (i >= 1), and the box is the one around its front sample.
uint skip_empty(uint i, uint n, uint back, SkipRay r) {
    while (i < n) {
        uint j = skip_to(i - back, r);
        if (j <= i) break;
        i = j;
    }
    return i;
}

#if CLASSIFY_MIP
// MIP / MinIP (lib/mip.glsl): the map holds each block's maximum + margin (minimum - margin
// for MIP_MIN) as float bits. Where that cannot beat the running extremum d, no sample in
// the block can change d (Eq 2.21), so the ray continues at the first sample that may leave
// the block: the samples that can change d are exactly those taken without skipping.
uint skip_extremum(uint i, SkipRay r, float d) {
    COUNT_LOOKUP();
    ivec3 b = skip_block(skip_pos(i, r));
    float e = uintBitsToFloat(skip_entry(b));
#if MIP_MIN
    if (e < d) return i;
#else
    if (e > d) return i;
#endif
    return box_exit(i, r, b, 0.0);
}
#endif
#endif
