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
// Sample i lies at entry + i * step, computed from the integer i and never accumulated, so
// long rays do not drift (the thesis's `rayPos += direction` is the letter we depart from).
// SKIPPING jumps over empty blocks to a later index on the same grid (lib/skip.glsl), so
// the samples that are taken are exactly those taken without it; SAMPLE_COUNT records how
// many each ray evaluated (Fig 3.11).
#include "lib/params.glsl"
#include "lib/ray.glsl"
#include "lib/volume.glsl"
#include "lib/classify.glsl"
#include "lib/effect_hook.glsl"
#include "lib/skip.glsl"

#if SKIPPING
// Sample i is in an empty box: continue the loop at the first sample that may leave it.
#define SKIP_SAMPLE(i) { uint j_ = skip_to(i, tc0, dtc); if (j_ != i) { i = j_ - 1u; continue; } }
// Slab i (samples i - 1, i) and those after it lie in an empty box: continue at the first
// slab whose back sample may leave it, re-fetching its front sample.
#define SKIP_SLAB(i) { uint j_ = skip_to(i - 1u, tc0, dtc); if (j_ > i) { i = j_ - 1u; refetch = true; continue; } \
    if (refetch) { vf = texture(volume_tex, tc0 + float(i - 1u) * dtc); COUNT_SAMPLE(); refetch = false; } }
#else
#define SKIP_SAMPLE(i)
#define SKIP_SLAB(i)
#endif

layout(location = 0) out vec4 out_color;

void main() {
    vec2 viewport = vec2(P.counts.y, P.counts.z);
    vec3 o, d;
    camera_ray(gl_FragCoord.xy, viewport, o, d);
    vec2 t = intersect_box(o, d, P.box_min.xyz, P.box_max.xyz);
    t.x = max(t.x, 0.0);
    out_color = vec4(0.0);
    if (t.x >= t.y) return;

    float dt = P.box_max.w;
    uint n = min(uint(floor((t.y - t.x) / dt)) + 1u, P.counts.x);
    vec3 ext = P.box_max.xyz - P.box_min.xyz;
    vec3 tc0 = (o + d * t.x - P.box_min.xyz) / ext;
    vec3 dtc = d * dt / ext;
    vec3 view = -d;

#if FETCH_CEILING
    // The study's throughput ceiling: a plain march of every sample with no classification
    // (the sum keeps the fetches from being optimised away; it never reaches the image).
    float sum = 0.0;
    for (uint i = 0u; i < n; ++i) {
        sum += SCALAR(texture(volume_tex, tc0 + float(i) * dtc));
    }
    out_color = vec4(sum * 1e-30, 0.0, 0.0, 0.0);
#elif CLASSIFY_POST
    vec4 acc = vec4(0.0);
#if LIGHTING
    vec3 half_vec = half_vector(P.light_dir.xyz, view);
#endif
    for (uint i = 0u; i < n; ++i) {
        SKIP_SAMPLE(i)
        vec4 v = texture(volume_tex, tc0 + float(i) * dtc);
        COUNT_SAMPLE();
        // 256 texels: scalar s addresses texel centre s * 255 (linear between entries).
        vec4 c = tf_lookup(SCALAR(v));
        float a = correct_opacity(c.a, P.material.w);
        if (a <= 0.0) continue;
#if LIGHTING
        c.rgb = blinn_phong_h(c.rgb, surface_normal(v, view), P.light_dir.xyz, half_vec);
#endif
        c.a = a;
        EFFECT_SHADE(c, o + d * (t.x + float(i) * dt));
        float w = (1.0 - acc.a) * c.a;
        acc.rgb += w * c.rgb;
        acc.a += w;
        if (acc.a > P.material.z) break;
    }
    out_color = acc;
#elif CLASSIFY_ISO
    bool hit = false;
    vec4 texel = vec4(0.0);
    uint i = 0u;
    while (i < n) {
#if SKIPPING
        uint j_ = skip_to(i, tc0, dtc);
        if (j_ != i) {
            i = j_;
            continue;
        }
#endif
        vec3 tc = tc0 + float(i) * dtc;
        texel = texture(volume_tex, tc);
        COUNT_SAMPLE();
        if (SCALAR(texel) >= P.iso.w) {
            hit = true;
            break;
        }
#if LEAPING
        // Distance-field leaping (thesis Sect. 3.2.4): the free distance (less the safety
        // margin) rounded down to whole samples (Fig 3.9), so the samples that are taken lie
        // on the same grid as without leaping. Eq 3.3 takes the larger of leap and step;
        // Eq 3.4 (P.leap.z) leaps only where more than a voxel is free.
#if LEAP_LUT
        // The same rule precomputed per distance bin, looked up at the bin below.
        float d_ = texture(leap_tex, tc).r;
        i += uint(texelFetch(leap_lut, clamp(int(d_ * P.leap.w), 0, textureSize(leap_lut, 0) - 1), 0).r);
#else
        float free_dist = texture(leap_tex, tc).r - P.leap.x;
        float k = floor(free_dist / dt);
        bool leap = k > 1.0 && (P.leap.z < 0.5 || free_dist > P.leap.y);
        i += leap ? uint(k) : 1u;
#endif
#else
        i += 1u;
#endif
    }
    if (hit) {
        vec4 c = vec4(blinn_phong(P.iso.rgb, surface_normal(texel, view), P.light_dir.xyz, view), 1.0);
        EFFECT_SHADE(c, o + d * (t.x + float(i) * dt));
        out_color = vec4(c.rgb, 1.0);
    }
#elif CLASSIFY_PRE
    vec4 acc = vec4(0.0);
    vec4 vf = texture(volume_tex, tc0);
    COUNT_SAMPLE();
    bool refetch = false;
    for (uint i = 1u; i < n; ++i) {
        SKIP_SLAB(i)
        vec4 vb = texture(volume_tex, tc0 + float(i) * dtc);
        COUNT_SAMPLE();
        vec4 c = texture(preint_tex, preint_uv(SCALAR(vf), SCALAR(vb)));
        if (c.a > 0.0) {
#if LIGHTING
            c.rgb = blinn_phong_associated(c, surface_normal(mix(vf, vb, 0.5), view), P.light_dir.xyz, view);
#endif
            // Effects see the slab's associated colour at the slab centre.
            EFFECT_SHADE(c, o + d * (t.x + (float(i) - 0.5) * dt));
            acc += (1.0 - acc.a) * c;
            if (acc.a > P.material.z) break;
        }
        vf = vb;
    }
    out_color = acc;
#elif CLASSIFY_MULTI_ISO
    vec4 acc = vec4(0.0);
    vec4 vf = texture(volume_tex, tc0);
    COUNT_SAMPLE();
    bool refetch = false;
    for (uint i = 1u; i < n; ++i) {
        SKIP_SLAB(i)
        vec4 vb = texture(volume_tex, tc0 + float(i) * dtc);
        COUNT_SAMPLE();
        float sf = SCALAR(vf);
        float sb = SCALAR(vb);
        float ds = sb - sf;
        int k = slab_iso(sf, sb);
        if (k >= 0 && ds != 0.0) {
            // Eq 3.7 with the exact iso-value: the hit lands on the surface.
            float w = clamp((iso_value(k) - sf) / ds, 0.0, 1.0);
            vec4 face = slab_face(k, sf, sb);
            vec3 nrm = oriented_normal(mix(vf, vb, w), view, ds > 0.0 ? 1.0 : -1.0);
            vec4 c = vec4(blinn_phong(face.rgb, nrm, P.light_dir.xyz, view), face.a);
            EFFECT_SHADE(c, o + d * (t.x + (float(i) - 1.0 + w) * dt));
            float a = (1.0 - acc.a) * c.a;
            acc.rgb += a * c.rgb;
            acc.a += a;
            if (acc.a > P.material.z) break;
        }
        vf = vb;
    }
    out_color = acc;
#else
#error "ios.frag needs one of CLASSIFY_POST, CLASSIFY_ISO, CLASSIFY_PRE, CLASSIFY_MULTI_ISO"
#endif
    STORE_SAMPLE_COUNT();
}
