#version 450
// IOM main pass (thesis Figs 3.35-3.38): march PASS.steps samples of every live ray,
// compositing front to back in float32 onto the previous pass's result (ping-pong: it reads
// acc_tex and writes the other target). Early fragment tests are forced, so rays the
// intermediate pass has finished are culled before this shader runs; it never writes
// depth. Slab classifications refetch the sample before the pass's first (one extra fetch
// per pass; within a pass the back sample is reused). BACK_TO_FRONT (iso, multi-iso): the
// thesis's order within a pass, Figs 3.37 and 3.38. CLASSIFY_MIP carries the running
// extremum instead of a colour (resolved by glsl/mip_resolve.frag). With TF skipping or
// distance leaping (src/render/iom.rs) this shader is unchanged: the intermediate pass turns
// it off by depth for a ray whose next pass has only empty samples (Sect. 3.4.5's "empty space
// leaping ... by adapting the intermediate passes", Sect. 3.4.7's "turning off the main
// passes by setting the z buffer"), and the early-z test culls it.
layout(early_fragment_tests) in;
#include "lib/params.glsl"
#include "lib/ray.glsl"
#include "lib/volume.glsl"
#include "lib/classify.glsl"
#include "lib/sample.glsl"
#include "lib/iom.glsl"

#ifndef BACK_TO_FRONT
#define BACK_TO_FRONT 0
#endif

layout(location = 0) out vec4 out_acc;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 entry = texelFetch(entry_tex, px, 0);
    vec4 ray = texelFetch(ray_tex, px, 0);
    vec4 acc = PASS.index == 0u ? vec4(0.0) : texelFetch(acc_tex, px, 0);
    uint n = ray_samples(ray);
    uint i0 = PASS.index * PASS.steps;
    uint i1 = min(i0 + PASS.steps, n);
    vec3 tc0, dtc;
    iom_sample_grid(entry, ray, uvec2(gl_FragCoord.xy), tc0, dtc);
    vec3 view = length(ray.xyz) > 0.0 ? -normalize(ray.xyz) : -P.forward;

#if CLASSIFY_POST
    vec3 half_vec = half_vector(P.light_dir, view);
    for (uint i = i0; i < i1; ++i) {
        vec3 tc = tc0 + float(i) * dtc;
        vec4 c = classify_sample(fetch(tc), tc, view, half_vec);
        if (c.a <= 0.0) continue;
        float w = (1.0 - acc.a) * c.a;
        acc.rgb += w * c.rgb;
        acc.a += w;
        if (acc.a > P.ert) break;
    }
#elif CLASSIFY_ISO && BACK_TO_FRONT
    // Thesis Fig 3.37: the pass's samples back to front with no branch out of the loop; the
    // last hit recorded is the first along the ray, and only it is shaded (local deferred
    // shading).
    bool hit = false;
    vec4 hit_texel = vec4(0.0);
    vec3 hit_tc = vec3(0.0);
    for (uint k = i1; k > i0; --k) {
        vec3 tc = tc0 + float(k - 1u) * dtc;
        vec4 v = fetch(tc);
        if (iso_hit(v)) {
            hit = true;
            hit_texel = v;
            hit_tc = tc;
        }
    }
    if (hit) {
        acc = vec4(shade_iso(hit_texel, hit_tc, view).rgb, 1.0);
    }
#elif CLASSIFY_MULTI_ISO && BACK_TO_FRONT
    // Thesis Fig 3.38 for several semi-transparent surfaces: the pass's slabs back to front,
    // each crossing composited under the pass's local result ("over" from behind), which is
    // then composited front to back onto the ray's result. No early termination inside a
    // pass (the intermediate pass does it).
    uint first = max(i0, 1u);
    vec4 local = vec4(0.0);
    if (i1 > first) {
        vec3 tcb = tc0 + float(i1 - 1u) * dtc;
        vec4 vb = fetch(tcb);
        for (uint k = i1 - 1u; k >= first; --k) {
            vec3 tcf = tc0 + float(k - 1u) * dtc;
            vec4 vf = fetch(tcf);
            float w_;
            vec4 c = classify_slab_iso(vf, vb, tcf, tcb, view, w_);
            local.rgb = c.a * c.rgb + (1.0 - c.a) * local.rgb;
            local.a = c.a + (1.0 - c.a) * local.a;
            vb = vf;
            tcb = tcf;
            if (k == first) break;
        }
    }
    acc += (1.0 - acc.a) * local;
#elif CLASSIFY_ISO
    for (uint i = i0; i < i1; ++i) {
        vec3 tc = tc0 + float(i) * dtc;
        vec4 v = fetch(tc);
        if (iso_hit(v)) {
            // Local deferred shading: only the hit is lit.
            acc = vec4(shade_iso(v, tc, view).rgb, 1.0);
            break;
        }
    }
#elif CLASSIFY_PRE || CLASSIFY_MULTI_ISO
    // The slab before the pass's first sample is re-fetched (one extra fetch a pass); within
    // the pass the back sample becomes the next front sample.
    uint first = max(i0, 1u);
    vec4 vf = fetch(tc0 + float(first - 1u) * dtc);
    for (uint i = first; i < i1; ++i) {
        vec3 tcf = tc0 + float(i - 1u) * dtc;
        vec3 tcb = tc0 + float(i) * dtc;
        vec4 vb = fetch(tcb);
        composite_slab(acc, vf, vb, tcf, tcb, view);
        if (acc.a > P.ert) break;
        vf = vb;
    }
#elif CLASSIFY_MIP
    // MIP / MinIP (Eq 2.21, lib/mip.glsl) across passes: the running extremum travels in r
    // from pass to pass through the ping-pong targets (at their precision), a = 1 once the
    // ray has a sample; the resolve pass applies the TF after the last pass.
    bool first = acc.a < 0.5;
    float m = acc.r;
    for (uint i = i0; i < i1; ++i) {
        float s = SCALAR(fetch(tc0 + float(i) * dtc));
        m = first ? s : extremum(m, s);
        first = false;
    }
    if (!first) acc = vec4(m, m, m, 1.0);
#else
#error "iom_main.frag needs a CLASSIFY_ define"
#endif
    out_acc = acc;
}
