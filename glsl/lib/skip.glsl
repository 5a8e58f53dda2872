// TF-driven empty-space skipping in the ray caster, and the samples-per-ray counter
// (thesis Fig 3.11). Needs lib/params.glsl.
#ifndef SKIPPING
#define SKIPPING 0
#endif
#ifndef SAMPLE_COUNT
#define SAMPLE_COUNT 0
#endif

#if SKIPPING
// Chebyshev distance, in blocks, from each block to the nearest occupied one (glsl/skip.comp).
layout(std430, set = 0, binding = B_SKIP_DISTANCE) readonly buffer SkipDistance { uint skip_dist[]; };

// The first sample index >= i that may lie outside the empty box around sample i: i itself
// when sample i's block is occupied. With distance d, every block within d - 1 of sample i's
// block is empty, so the ray may jump to where it leaves that box, rounded to the sample grid
// (never past it: the jump lands at or before the first sample outside).
uint skip_to(uint i, vec3 tc0, vec3 dtc) {
    vec3 u = (tc0 + float(i) * dtc) * P.vol_dims;
    float edge = P.skip_block;
    uvec3 g = uvec3(P.skip_grid);
    uvec3 b = min(uvec3(max(floor(u / edge), vec3(0.0))), g - 1u);
    uint d = skip_dist[b.x + g.x * (b.y + g.y * b.z)];
    if (d == 0u) return i;
    vec3 lo = (vec3(b) - float(d - 1u)) * edge / P.vol_dims;
    vec3 hi = (vec3(b) + float(d)) * edge / P.vol_dims;
    vec3 safe = mix(dtc, vec3(1e-20), lessThan(abs(dtc), vec3(1e-20)));
    vec3 t_exit = max((lo - tc0) / safe, (hi - tc0) / safe);
    float exit_i = min(min(t_exit.x, t_exit.y), t_exit.z);
    return uint(max(ceil(exit_i - 0.01), float(i + 1u)));
}

// The first sample index >= i that may be occupied, or n or more when the ray leaves through
// empty boxes only: skip_to followed from box to box. Each turn moves i forward by at least
// one sample, so it ends. A ray caster calls it in a loop of its own before it samples, so
// that on SIMD hardware (llvmpipe's 8 lanes) a lane crossing empty boxes does not hold the
// group's sampling back one box at a time: every lane arrives at an occupied sample, then
// all sample together. back = 1 for slabs (pre-integration, multi-iso): slab i joins
// samples i - 1 and i (i >= 1), and the box is the one around its front sample.
uint skip_empty(uint i, uint n, uint back, vec3 tc0, vec3 dtc) {
    while (i < n) {
        uint j = skip_to(i - back, tc0, dtc);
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
uint skip_extremum(uint i, vec3 tc0, vec3 dtc, float d) {
    vec3 u = (tc0 + float(i) * dtc) * P.vol_dims;
    float edge = P.skip_block;
    uvec3 g = uvec3(P.skip_grid);
    uvec3 b = min(uvec3(max(floor(u / edge), vec3(0.0))), g - 1u);
    float e = uintBitsToFloat(skip_dist[b.x + g.x * (b.y + g.y * b.z)]);
#if MIP_MIN
    if (e < d) return i;
#else
    if (e > d) return i;
#endif
    vec3 lo = vec3(b) * edge / P.vol_dims;
    vec3 hi = (vec3(b) + 1.0) * edge / P.vol_dims;
    vec3 safe = mix(dtc, vec3(1e-20), lessThan(abs(dtc), vec3(1e-20)));
    vec3 t_exit = max((lo - tc0) / safe, (hi - tc0) / safe);
    float exit_i = min(min(t_exit.x, t_exit.y), t_exit.z);
    return uint(max(ceil(exit_i - 0.01), float(i + 1u)));
}
#endif
#endif

#if SAMPLE_COUNT
layout(std430, set = 0, binding = B_SAMPLE_COUNTS) writeonly buffer SampleCounts { uint sample_counts[]; };
uint samples_taken = 0u;
#define COUNT_SAMPLE() samples_taken += 1u
#define COUNT_SAMPLES(k) samples_taken += (k)
#define STORE_SAMPLE_COUNT() \
    sample_counts[uint(gl_FragCoord.y) * P.width + uint(gl_FragCoord.x)] = samples_taken
#else
#define COUNT_SAMPLE()
#define COUNT_SAMPLES(k)
#define STORE_SAMPLE_COUNT()
#endif
