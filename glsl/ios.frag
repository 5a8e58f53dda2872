#version 450
// IOS: image-order single-pass ray casting (thesis Sect. 3.4.9-3.4.11).
//   CLASSIFY_POST: post-classification with a 1D TF, front-to-back compositing (Eq 2.19),
//                  early ray termination (Fig 3.39); LIGHTING adds Blinn-Phong (Eq 3.9).
//   CLASSIFY_ISO:  the first sample at or above the iso-value, shaded once after the loop
//                  (deferred shading, Fig 3.41).
//   CLASSIFY_PRE:  pre-integrated slabs between consecutive samples (Fig 3.40), one new
//                  volume fetch per step (the back sample becomes the next front sample);
//                  LIGHTING shades with the gradient blended at the slab centre.
//   CLASSIFY_MULTI_ISO: interpolated, multiple, semi-transparent iso-surfaces (Fig 3.42):
//                  the weight table names the first iso-surface crossed in the slab, Eq 3.7
//                  places the hit exactly on it, the colour table gives its front or back
//                  colour and opacity.
//   CLASSIFY_MIP:  maximum (MIP_MIN: minimum) intensity projection, Eq 2.21: the extremum
//                  of the samples' scalars, coloured by the TF after the loop.
// Sample i lies at entry + i * step, computed from the integer i and never accumulated, so
// long rays do not drift (the thesis's `rayPos += direction` is the letter we depart from).
// SKIPPING jumps over empty blocks to a later index on the same grid (lib/skip.glsl), so
// the samples that are taken are exactly those taken without it; SAMPLE_COUNT records how
// many each ray evaluated (Fig 3.11).
#include "lib/params.glsl"
#include "lib/ray.glsl"
#include "lib/volume.glsl"
#include "lib/classify.glsl"
#include "lib/sample.glsl"
#include "lib/skip.glsl"

#if SKIPPING
// Sample i is in an empty box: continue the loop at the first sample that may leave it.
#define SKIP_SAMPLE(i) { uint j_ = skip_to(i, tc0, dtc); if (j_ != i) { i = j_ - 1u; continue; } }
// Slab i (samples i - 1, i) and those after it lie in an empty box: continue at the first
// slab whose back sample may leave it, re-fetching its front sample.
#define SKIP_SLAB(i) { uint j_ = skip_to(i - 1u, tc0, dtc); if (j_ > i) { i = j_ - 1u; refetch = true; continue; } \
    if (refetch) { vf = fetch(tc0 + float(i - 1u) * dtc); COUNT_SAMPLE(); refetch = false; } }
#else
#define SKIP_SAMPLE(i)
#define SKIP_SLAB(i)
#endif

layout(location = 0) out vec4 out_color;

// LEAPING: leap_samples (lib/leap.glsl, included by lib/classify.glsl).

void main() {
    vec2 viewport = vec2(P.width, P.height);
    vec3 o, d;
    camera_ray(gl_FragCoord.xy, viewport, o, d);
    vec2 t = intersect_box(o, d, P.box_min, P.box_max);
    t.x = max(t.x, 0.0);
    t.y = min(t.y, camera_ray_end());
    out_color = vec4(0.0);
    if (t.x >= t.y) return;

    float dt = P.step;
    // Jittering: the ray starts a hashed fraction of a step in (0 without it).
    float t_start = t.x + P.jitter * pixel_jitter(uvec2(gl_FragCoord.xy)) * dt;
    uint n = t_start <= t.y ? min(uint(floor((t.y - t_start) / dt)) + 1u, P.max_samples) : 0u;
    vec3 ext = box_extent();
    vec3 tc0 = (o + d * t_start - P.box_min) / ext;
    vec3 dtc = d * dt / ext;
    vec3 view = -d;

#if FETCH_CEILING
    // The study's throughput ceiling: a plain march of every sample with no classification
    // (the sum keeps the fetches from being optimised away; it never reaches the image).
    float sum = 0.0;
    for (uint i = 0u; i < n; ++i) {
        sum += SCALAR(texture(volume_tex, VTC(tc0 + float(i) * dtc)));
    }
    out_color = vec4(sum * 1e-30, 0.0, 0.0, 0.0);
#elif CLASSIFY_POST
    vec4 acc = vec4(0.0);
    // A ray's view and light are constant: the half vector is hoisted out of the loop.
    vec3 half_vec = half_vector(P.light_dir, view);
    for (uint i = 0u; i < n; ++i) {
        SKIP_SAMPLE(i)
        vec3 tc = tc0 + float(i) * dtc;
        vec4 c = classify_sample(fetch(tc), tc, view, half_vec);
        COUNT_SAMPLE();
#if LEAPING
        // A transparent sample outside the soft region: leap toward it (the loop adds one).
        if (c.a <= 0.0) {
            i += leap_samples(tc, dt) - 1u;
            continue;
        }
#endif
        if (c.a <= 0.0) continue;
        float w = (1.0 - acc.a) * c.a;
        acc.rgb += w * c.rgb;
        acc.a += w;
        if (acc.a > P.ert) break;
    }
    out_color = acc;
#elif CLASSIFY_ISO
    bool hit = false;
    vec4 texel = vec4(0.0);
    vec3 tc = tc0;
    uint i = 0u;
    while (i < n) {
#if SKIPPING
        uint j_ = skip_to(i, tc0, dtc);
        if (j_ != i) {
            i = j_;
            continue;
        }
#endif
        tc = tc0 + float(i) * dtc;
        texel = fetch(tc);
        COUNT_SAMPLE();
        if (iso_hit(texel)) {
            hit = true;
            break;
        }
#if LEAPING
        i += leap_samples(tc, dt);
#else
        i += 1u;
#endif
    }
    if (hit) {
        out_color = vec4(shade_iso(texel, tc, view).rgb, 1.0);
    }
#elif CLASSIFY_PRE || CLASSIFY_MULTI_ISO
    vec4 acc = vec4(0.0);
    vec4 vf = fetch(tc0);
    COUNT_SAMPLE();
    bool refetch = false;
    for (uint i = 1u; i < n; ++i) {
        SKIP_SLAB(i)
        vec3 tcf = tc0 + float(i - 1u) * dtc;
        vec3 tcb = tc0 + float(i) * dtc;
        vec4 vb = fetch(tcb);
        COUNT_SAMPLE();
        composite_slab(acc, vf, vb, tcf, tcb, view);
        if (acc.a > P.ert) break;
        vf = vb;
    }
    out_color = acc;
#elif CLASSIFY_MIP
    // MIP / MinIP (Eq 2.21, lib/mip.glsl): the running extremum of the samples' scalars in a
    // register, the TF applied once after the loop. No early termination (nothing
    // accumulates opacity); SKIPPING jumps over blocks that cannot beat the extremum.
    if (n == 0u) return;
    float m = SCALAR(fetch(tc0));
    COUNT_SAMPLE();
    for (uint i = 1u; i < n; ++i) {
#if SKIPPING
        uint j_ = skip_extremum(i, tc0, dtc, m);
        if (j_ != i) {
            i = j_ - 1u;
            continue;
        }
#endif
        m = extremum(m, SCALAR(fetch(tc0 + float(i) * dtc)));
        COUNT_SAMPLE();
    }
    out_color = classify_extremum(m);
#else
#error "ios.frag needs one of CLASSIFY_POST, CLASSIFY_ISO, CLASSIFY_PRE, CLASSIFY_MULTI_ISO, CLASSIFY_MIP"
#endif
    STORE_SAMPLE_COUNT();
}
