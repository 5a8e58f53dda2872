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
// many each ray evaluated (Fig 3.11; with LEAPING, iso counts the volume fetches: a
// landing passed on the distance texture alone is not a sample; SAMPLE_LOOKUPS counts those
// look-ups, and the skip map's, apart: lib/count.glsl). A ray crosses all the
// empty boxes ahead of it, and first-hit iso with LEAPING all its leaps, in an inner loop
// of look-ups before its next sample: on llvmpipe the lanes of a SIMD group then sample
// together, where one box or leap a loop trip held every lane's sampling back
// (assets/evidence/where-the-time-goes.md, section 10).
// Trips of TRIP samples (post and first-hit iso, see IN_TRIPS below): the plain
// march takes four samples a trip and tests for the ray's end once a trip. On llvmpipe that
// takes 0.79-0.97x the time (assets/evidence/where-the-time-goes.md, section 9). The bare
// fetch march (FETCH_CEILING) does not gain from it, so the saving is not the loop test
// alone: four independent fetch-and-classify chains per trip, and a guard in place of the
// per-sample `continue`, are what changed. The samples, their order and the image are
// those of one sample a trip; a trip's samples past the ray's end (n, early termination,
// the hit) are fetched and discarded, never composited or counted. Leaping and skipping
// keep one sample a trip: a trip reaching into empty space classifies samples they would
// pass over, which measured slower on the peers volume.
#include "lib/params.glsl"
#include "lib/ray.glsl"
#include "lib/volume.glsl"
#include "lib/classify.glsl"
#include "lib/sample.glsl"
#include "lib/skip.glsl"

#if SKIPPING
// Sample i is in an empty box: continue at the first sample that may be occupied, crossing
// every empty box on the way before the next sample (lib/skip.glsl skip_empty).
#define SKIP_SAMPLE(i) { i = skip_empty(i, n, 0u, sray); if (i >= n) break; }
#else
#define SKIP_SAMPLE(i)
#endif

layout(location = 0) out vec4 out_color;

// Which marches go in trips: a sample heavy enough to be costly to write out four times
// (effect stages, the on-the-fly gradient, the cubic filters) keeps one sample a trip. Four
// copies of it more than double lavapipe's compile time (a hypertexture, tricubic, with the
// on-the-fly gradient: 3.7 s to 8.5 s); what trips would save there was not measured.
// First-hit iso lights its hit once, after the loop: the gradient and the surface stages
// are not in its samples, so only what changes the fetch keeps it out of trips (with the
// on-the-fly gradient, trips took 0.83-0.97x the time on the peers volume,
// where-the-time-goes.md section 15).
#if LEAPING || SKIPPING || HAS_STAGE_POSITION || HAS_STAGE_DENSITY || \
    RECONSTRUCTION == RECON_TRICUBIC || RECONSTRUCTION == RECON_BSPLINE || \
    (!CLASSIFY_ISO && (HAS_SURFACE_STAGE || GRADIENT_ON_THE_FLY))
#define IN_TRIPS 0
#else
#define IN_TRIPS 1
#endif

// The samples of a trip: the taps below are written out four times, once per sample.
#define TRIP 4u

// LEAPING: leap_ray, leap_at (lib/leap.glsl, included by lib/classify.glsl).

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
#if SKIPPING
    SkipRay sray = skip_ray(tc0, dtc);
#endif
#if LEAPING
    LeapRay lray = leap_ray(tc0, dtc);
#endif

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
#if !IN_TRIPS
    for (uint i = 0u; i < n; ++i) {
        SKIP_SAMPLE(i)
        vec3 tc = tc0 + float(i) * dtc;
        vec4 c = classify_sample(fetch(tc), tc, view, half_vec);
        COUNT_SAMPLE();
#if LEAPING
        // A transparent sample outside the soft region: leap toward it (the loop adds one).
        if (c.a <= 0.0) {
            i += max(leap_at(i, lray), 1u) - 1u;
            continue;
        }
#endif
        if (c.a <= 0.0) continue;
        float w = (1.0 - acc.a) * c.a;
        acc.rgb += w * c.rgb;
        acc.a += w;
        if (acc.a > P.ert) break;
    }
#else
    // Sample i + k of a trip, composited front to back (Eq 2.19) while the ray lives: the
    // sample that takes the opacity past P.ert is the last composited (Fig 3.39).
#define POST_TAP(k) { \
        uint ik = i + (k); \
        vec3 tc = tc0 + float(ik) * dtc; \
        vec4 c = classify_sample(fetch(tc), tc, view, half_vec); \
        if (ik < n && acc.a <= P.ert) { \
            COUNT_SAMPLE(); \
            if (c.a > 0.0) { \
                float w = (1.0 - acc.a) * c.a; \
                acc.rgb += w * c.rgb; \
                acc.a += w; \
            } \
        } }
    for (uint i = 0u; i < n; i += TRIP) {
        POST_TAP(0u) POST_TAP(1u) POST_TAP(2u) POST_TAP(3u)
        if (acc.a > P.ert) break;
    }
#endif
    out_color = acc;
#elif CLASSIFY_ISO
    bool hit = false;
    vec4 texel = vec4(0.0);
    vec3 tc = tc0;
    uint i = 0u;
#if !IN_TRIPS
    while (i < n) {
#if SKIPPING || LEAPING
        // Empty boxes and leaps, crossed by look-ups alone before the next sample; with both,
        // until neither moves (a leap may land in an empty box).
        for (;;) {
#if SKIPPING
            i = skip_empty(i, n, 0u, sray);
#endif
#if SKIPPING && LEAPING
            uint i_ = i;
#endif
#if LEAPING
            // Leap from landing to landing on the distance texture alone: where it gives
            // k > 0, sample i holds no hit (lib/leap.glsl), so its volume fetch is not needed.
            for (uint k_ = leap_at(i, lray); k_ > 0u && i < n; k_ = leap_at(i, lray)) {
                i += k_;
            }
#endif
#if SKIPPING && LEAPING
            if (i == i_ || i >= n) break;
#else
            break;
#endif
        }
        if (i >= n) break;
#endif
        tc = tc0 + float(i) * dtc;
        texel = fetch(tc);
        COUNT_SAMPLE();
        if (iso_hit(texel)) {
            hit = true;
            break;
        }
        i += 1u;
    }
#else
    for (; i < n; i += TRIP) {
        // A trip's four samples; the first of them at or above the iso-value is the hit.
        vec4 s0 = fetch(tc0 + float(i) * dtc);
        vec4 s1 = fetch(tc0 + float(i + 1u) * dtc);
        vec4 s2 = fetch(tc0 + float(i + 2u) * dtc);
        vec4 s3 = fetch(tc0 + float(i + 3u) * dtc);
        bvec4 h = bvec4(iso_hit(s0), iso_hit(s1) && i + 1u < n, iso_hit(s2) && i + 2u < n,
                        iso_hit(s3) && i + 3u < n);
        if (any(h)) {
            uint k = h.x ? 0u : h.y ? 1u : h.z ? 2u : 3u;
            texel = h.x ? s0 : h.y ? s1 : h.z ? s2 : s3;
            i += k;
            tc = tc0 + float(i) * dtc;
            hit = true;
            COUNT_SAMPLES(k + 1u);
            break;
        }
        COUNT_SAMPLES(min(TRIP, n - i));
    }
#endif
    if (hit) {
        out_color = vec4(shade_iso(texel, tc, view).rgb, 1.0);
    }
#elif CLASSIFY_PRE || CLASSIFY_MULTI_ISO
    vec4 acc = vec4(0.0);
    vec4 vf = fetch(tc0);
    COUNT_SAMPLE();
#if !SKIPPING
    for (uint i = 1u; i < n; ++i) {
        vec3 tcf = tc0 + float(i - 1u) * dtc;
        vec3 tcb = tc0 + float(i) * dtc;
        vec4 vb = fetch(tcb);
        COUNT_SAMPLE();
        composite_slab(acc, vf, vb, tcf, tcb, view);
        if (acc.a > P.ert) break;
        vf = vb;
    }
#else
    // One volume fetch a loop trip. Where slab i (samples i - 1, i) and those after it lie
    // in empty boxes (lib/skip.glsl skip_empty), the ray continues at the first slab j that
    // may leave them, and the next trip fetches its front sample j - 1 and composites
    // nothing (front false). On llvmpipe a branch is executed for the whole SIMD group
    // whether it is taken or not, so a re-fetch of the front sample inside the trip cost
    // every slab a second fetch (where-the-time-goes.md, section 11).
    bool front = true;  // vf holds sample i - 1
    for (uint i = 1u; i < n;) {
        uint j_ = skip_empty(front ? i : n, n, 1u, sray);
        if (front && j_ != i) {
            if (j_ >= n) break;
            i = j_ - 1u;
            front = false;
        }
        vec3 tcb = tc0 + float(i) * dtc;
        vec4 vb = fetch(tcb);
        COUNT_SAMPLE();
        if (front) {
            composite_slab(acc, vf, vb, tc0 + float(i - 1u) * dtc, tcb, view);
            if (acc.a > P.ert) break;
        }
        vf = vb;
        front = true;
        i += 1u;
    }
#endif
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
        // One block a trip: chained as skip_empty chains boxes, MIP measured 1.05-1.10x
        // slower and MinIP 0.95-0.97x on the CT (where-the-time-goes.md, section 11).
        uint j_ = skip_extremum(i, sray, m);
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
