// The ray caster's counters (thesis Fig 3.11: samples evaluated along each ray), read back by
// `voltex render --samples-out`, the study and the benches; compiled in with SAMPLE_COUNT.
// Needs lib/params.glsl. The storage buffer holds four frames' worth of u32 (pixel p at
// entry k * width * height + p; src/render/shared.rs count_words):
//   k = 0: the samples the ray evaluated (volume fetches, COUNT_SAMPLE);
//   k = 1: with SAMPLE_GROUPS (the device has subgroup arithmetic in fragment shaders), the
//          most samples any ray of its subgroup took: subgroupMax over the lanes still running
//          at the end of main, helper lanes included, lanes whose ray missed the box not. On
//          SIMD hardware a loop runs until its longest lane ends, so that is what each lane of
//          the group paid for (on llvmpipe, 8 lanes: a 4x2-pixel block). Where a device does
//          not reconverge the group's lanes before the store, the maximum covers the lanes
//          that arrive together: never less than the ray's own count;
//   k = 2: with SAMPLE_LOOKUPS (the scene skips or leaps), the ray's look-ups of an
//          acceleration map (COUNT_LOOKUP): skip-map entries (lib/skip.glsl skip_to,
//          skip_extremum) and leaps (lib/leap.glsl leap_at: its distance texel, and with the
//          thesis's leap table that table's entry). A look-up is work a sample's count leaves
//          out: a skipping ray crosses each empty box with one, and a leaping ray passes
//          landings on the distance texture alone (where-the-time-goes.md, sections 13, 16);
//   k = 3: with both, the most look-ups any ray of its subgroup made.
#ifndef COUNT_GLSL
#define COUNT_GLSL
#ifndef SAMPLE_COUNT
#define SAMPLE_COUNT 0
#endif
#ifndef SAMPLE_GROUPS
#define SAMPLE_GROUPS 0
#endif
#ifndef SAMPLE_LOOKUPS
#define SAMPLE_LOOKUPS 0
#endif

#if SAMPLE_COUNT
#if SAMPLE_GROUPS
#extension GL_KHR_shader_subgroup_arithmetic : require
#endif
layout(std430, set = 0, binding = B_SAMPLE_COUNTS) writeonly buffer SampleCounts { uint sample_counts[]; };
uint samples_taken = 0u;
#define COUNT_SAMPLE() samples_taken += 1u
#define COUNT_SAMPLES(k) samples_taken += (k)
#if SAMPLE_LOOKUPS
uint lookups_taken = 0u;
#define COUNT_LOOKUP() lookups_taken += 1u
#else
#define COUNT_LOOKUP()
#endif

// Pixel p's entries, written once at the end of main (subgroupMax where the lanes still
// running meet).
void store_counts() {
    uint frame_ = P.width * P.height;
    uint p_ = uint(gl_FragCoord.y) * P.width + uint(gl_FragCoord.x);
    sample_counts[p_] = samples_taken;
#if SAMPLE_GROUPS
    sample_counts[frame_ + p_] = subgroupMax(samples_taken);
#endif
#if SAMPLE_LOOKUPS
    sample_counts[2u * frame_ + p_] = lookups_taken;
#if SAMPLE_GROUPS
    sample_counts[3u * frame_ + p_] = subgroupMax(lookups_taken);
#endif
#endif
}
#define STORE_SAMPLE_COUNT() store_counts()
#else
#define COUNT_SAMPLE()
#define COUNT_SAMPLES(k)
#define COUNT_LOOKUP()
#define STORE_SAMPLE_COUNT()
#endif
#endif
