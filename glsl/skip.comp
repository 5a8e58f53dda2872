#version 450
// TF-driven empty-space skipping, built on the GPU (beyond the thesis, as VkVolume does;
// the thesis's min-max octree, Sect. 3.4.6, is its one-level ancestor).
//   pass 0: each block of the min-max grid (src/volume/blocks.rs) is occupied (0) when a
//           sample inside it can contribute under the scene's classification, else CAP;
//           for MIP (rule 3) / MinIP (rule 4) it writes the block's maximum + margin
//           (minimum - margin) as float bits instead, and is the only pass;
//   passes 1-3: the Chebyshev distance to the nearest occupied block, separably along x,
//           then y, then z: d_k(p) = min over q on p's line along axis k of
//           max(|p_k - q_k|, d_{k-1}(q)), which is exact for the max norm. Pass 3 also
//           writes, above the distance of an occupied block (0), which of its eight
//           half-edge sub-blocks (src/volume/blocks.rs SubGrid) may contribute: bit
//           SUB_SHIFT + x + 2y + 4z for sub-block (x, y, z) of the block, all eight set where
//           the block has none (an odd edge, or 2) or the sub-block lies outside the volume.
// Rebuilt whenever the classification changes; src/render/skip.rs times it.
layout(local_size_x = 64) in;

layout(push_constant) uniform Push {
    uvec4 grid;    // xyz grid size in blocks; w: pass (0 occupancy, 1..3 axis x, y, z)
    vec4 rule;     // x: 0 TF opacity, 1 first-hit iso, 2 iso crossings, 3 MIP, 4 MinIP;
                   // y: scalar margin;
                   // z: iso-value; w: iso count
    vec4 isos[2];  // iso crossings: the iso-values
    uvec4 sub;     // xyz the sub-block grid's size; w: 1 when it exists (an even edge >= 4)
} C;

layout(std430, set = 0, binding = 0) readonly buffer Ranges { vec2 ranges[]; };
// For each TF entry k, the first entry j >= k whose opacity is above 0 (256 where none is):
// a scalar range reads a visible entry exactly when the first at or after its lowest is at
// or before its highest, one read where a loop over the entries made every lane wait for
// the widest range (src/render/skip.rs `next_visible`).
layout(std430, set = 0, binding = 1) readonly buffer NextVisible { uint tf_next[256]; };
layout(std430, set = 0, binding = 2) readonly buffer Src { uint src[]; };
layout(std430, set = 0, binding = 3) writeonly buffer Dst { uint dst[]; };
// The sub-blocks' ranges (a one-cell stand-in, never read, where there are none).
layout(std430, set = 0, binding = 4) readonly buffer SubRanges { vec2 sub_ranges[]; };

const uint CAP = 255u;
const uint SUB_SHIFT = 8u;

bool occupied(vec2 range) {
    // The margin covers texel quantisation and the table's bilinear footprint.
    float lo = range.x - C.rule.y;
    float hi = range.y + C.rule.y;
    uint rule = uint(C.rule.x);
    if (rule == 0u) {
        // The TF is linear between its 256 entries: a scalar in [lo, hi] reads entries
        // floor(lo * 255) ..= ceil(hi * 255).
        int a = clamp(int(floor(lo * 255.0)), 0, 255);
        int b = clamp(int(ceil(hi * 255.0)), 0, 255);
        return int(tf_next[a]) <= b;
    }
    if (rule == 1u) return hi >= C.rule.z;
    for (uint k = 0u; k < uint(C.rule.w); ++k) {
        float v = C.isos[k / 4u][k % 4u];
        if (v >= lo && v <= hi) return true;
    }
    return false;
}

// Which of block p's eight sub-blocks may contribute (bit x + 2y + 4z).
uint sub_mask(uvec3 p) {
    if (C.sub.w == 0u) return 255u;
    uint mask = 0u;
    for (uint k = 0u; k < 8u; ++k) {
        uvec3 q = 2u * p + uvec3(k & 1u, (k >> 1u) & 1u, k >> 2u);
        bool outside = any(greaterThanEqual(q, C.sub.xyz));
        if (outside || occupied(sub_ranges[q.x + C.sub.x * (q.y + C.sub.y * q.z)])) mask |= 1u << k;
    }
    return mask;
}

void main() {
    uint id = gl_GlobalInvocationID.x;
    uvec3 g = C.grid.xyz;
    if (id >= g.x * g.y * g.z) return;
    if (C.grid.w == 0u) {
        uint rule = uint(C.rule.x);
        if (rule >= 3u) {
            vec2 r = ranges[id];
            dst[id] = floatBitsToUint(rule == 3u ? r.y + C.rule.y : r.x - C.rule.y);
            return;
        }
        dst[id] = occupied(ranges[id]) ? 0u : CAP;
        return;
    }
    uint axis = C.grid.w - 1u;
    uvec3 p = uvec3(id % g.x, (id / g.x) % g.y, id / (g.x * g.y));
    uint stride = axis == 0u ? 1u : (axis == 1u ? g.x : g.x * g.y);
    uint base = id - p[axis] * stride;
    // The minimum over the line, searched outward from p: a block r away gives at least r,
    // so the search ends once r reaches the best found. The same minimum as the whole line's,
    // in time proportional to the distance found (idle, on a 256^3 volume's 64^3 grid of 4^3
    // blocks: 115-181 ms against the full scan's 373-402; assets/evidence/where-the-time-goes.md).
    uint best = CAP;
    int pa = int(p[axis]);
    int n = int(g[axis]);
    for (int r = 0; r < n && uint(r) < best; ++r) {
        int lo = pa - r;
        int hi = pa + r;
        if (lo < 0 && hi >= n) break;
        if (lo >= 0) best = min(best, max(uint(r), src[base + uint(lo) * stride]));
        if (hi < n) best = min(best, max(uint(r), src[base + uint(hi) * stride]));
    }
    if (axis == 2u && best == 0u) {
        best = sub_mask(p) << SUB_SHIFT;
    }
    dst[id] = best;
}
