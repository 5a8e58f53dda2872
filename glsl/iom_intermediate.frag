#version 450
// IOM intermediate pass (thesis Sect. 3.4.5): after each main pass, a ray is finished when
// its opacity passed the ERT threshold, it ran out of samples, or it hit an iso-surface.
// For a finished ray this pass copies the result into the other ping-pong target (so both
// hold it, whichever the last main pass wrote) and writes depth 0. The main passes test
// depth LESS against geometry at depth > 0, so the early-z test culls finished rays in every
// later main pass; unfinished rays are discarded here and keep the cleared depth 1. Depth is
// cleared once per frame, never between passes.
//
// IOM_CULL (TF skipping, lib/skip.glsl, and distance leaping, lib/leap.glsl): the empty-space
// test of Sects 3.4.5 and 3.4.7, "empty space leaping ... by adapting the intermediate
// passes", "turning off the main passes by setting the z buffer accordingly with the
// intermediate pass shader". For a live ray it looks at the samples the next main pass would
// take, [i0, i1) = [(k + 1) m, min((k + 2) m, n)) (slabs: from i0 - 1, the front sample of the
// pass's first slab); when every one of them lies in empty space the next pass cannot change
// the ray's result (post: each is transparent and skipped by the main loop's `continue`;
// iso: none is a hit; slabs: each slab is empty), so the ray gets depth IOM_DEPTH_CULLED and
// the next main pass (drawn at IOM_DEPTH_MAIN >= it, test LESS) culls it by early-z. Such a
// decision holds for one pass only, so, as the thesis says, it is computed again at every
// intermediate pass: the pipeline's depth test is ALWAYS and every ray's depth is written at
// every pass (IOM_DEPTH_DONE finished, IOM_DEPTH_CULLED, IOM_DEPTH_RUN), never discarded; a
// finished ray is recomputed finished (its result no longer changes, and the pass index only
// grows). Every ray's result is copied into the other target: a culled pass leaves it there
// for the pass after, exactly what the main pass would have written (it composites nothing).
#include "lib/params.glsl"
#include "lib/ray.glsl"
#include "lib/iom.glsl"
#ifndef IOM_CULL
#define IOM_CULL 0
#endif
#if IOM_CULL
#include "lib/skip.glsl"
#include "lib/leap.glsl"
#endif

layout(location = 0) out vec4 out_copy;

#if IOM_CULL
// Lookups of the empty-space structures per ray and pass: the intermediate shader is kept
// simple (Sect. 3.4.7); a pass still unresolved after them runs (never wrong, only slower).
const uint IOM_CULL_LOOKUPS = 4u;

// True when every sample in [j, i1) is empty: each lookup proves samples [j, j') empty (the
// skip map's empty box around sample j, lib/skip.glsl skip_to; the distance field's free
// ball around it, lib/leap.glsl leap_at) and continues at j'.
bool empty_until(uint j, uint i1, vec3 tc0, vec3 dtc) {
#if SKIPPING
    SkipRay sray = skip_ray(tc0, dtc);
#endif
#if LEAPING
    LeapRay lray = leap_ray(tc0, dtc);
#endif
    for (uint k = 0u; k < IOM_CULL_LOOKUPS && j < i1; ++k) {
        uint next = j;
#if SKIPPING
        next = skip_to(j, sray);
#endif
#if LEAPING
        if (next == j) {
            next = j + leap_at(j, lray);
        }
#endif
        if (next == j) return false;
        j = next;
    }
    return j >= i1;
}
#endif

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 acc = texelFetch(acc_tex, px, 0);
    vec4 ray = texelFetch(ray_tex, px, 0);
    uint n = ray_samples(ray);
    bool done = acc.a > P.ert || (PASS.index + 1u) * PASS.steps >= n;
#if CLASSIFY_ISO
    done = done || acc.a >= 1.0;
#endif
#if IOM_CULL
    out_copy = acc;
    if (done) {
        gl_FragDepth = IOM_DEPTH_DONE;
        return;
    }
    uint i0 = (PASS.index + 1u) * PASS.steps;
    uint i1 = min(i0 + PASS.steps, n);
    vec3 tc0, dtc;
    iom_sample_grid(texelFetch(entry_tex, px, 0), ray, uvec2(gl_FragCoord.xy), tc0, dtc);
#if CLASSIFY_PRE || CLASSIFY_MULTI_ISO
    // The pass's slabs i in [i0, i1) read samples i - 1 and i (i0 >= m >= 1 here).
    uint first = i0 - 1u;
#else
    uint first = i0;
#endif
    gl_FragDepth = empty_until(first, i1, tc0, dtc) ? IOM_DEPTH_CULLED : IOM_DEPTH_RUN;
#else
    if (!done) discard;
    out_copy = acc;
    gl_FragDepth = 0.0;
#endif
}
