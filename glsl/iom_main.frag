#version 450
// IOM main pass (thesis Figs 3.35-3.38): march PASS.steps samples of every live ray,
// compositing front to back in float32 onto the previous pass's result (ping-pong: it reads
// acc_tex and writes the other target). Early fragment tests are forced, so rays the
// intermediate pass has finished are culled before this shader runs; it never writes
// depth. Slab classifications refetch the sample before the pass's first (one extra fetch
// per pass; within a pass the back sample is reused). BACK_TO_FRONT (iso, multi-iso): the
// thesis's order within a pass, Figs 3.37 and 3.38.
layout(early_fragment_tests) in;
#include "lib/params.glsl"
#include "lib/volume.glsl"
#include "lib/classify.glsl"
#include "lib/effect_hook.glsl"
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
    vec3 e = entry.w > 0.5 ? entry.xyz : P.eye.xyz;
    uint n = ray_samples(ray);
    uint i0 = PASS.index * PASS.steps;
    uint i1 = min(i0 + PASS.steps, n);
    vec3 ext = P.box_max.xyz - P.box_min.xyz;
    vec3 tc0 = (e - P.box_min.xyz) / ext;
    vec3 dtc = ray.xyz / ext;
    vec3 step_world = ray.xyz;
    vec3 view = length(step_world) > 0.0 ? -normalize(step_world) : -P.forward.xyz;

#if CLASSIFY_POST
    for (uint i = i0; i < i1; ++i) {
        vec4 v = texture(volume_tex, tc0 + float(i) * dtc);
        vec4 c = tf_lookup(SCALAR(v));
        float a = correct_opacity(c.a, P.material.w);
        if (a <= 0.0) continue;
#if LIGHTING
        c.rgb = blinn_phong(c.rgb, surface_normal(v, view), P.light_dir.xyz, view);
#endif
        c.a = a;
        EFFECT_SHADE(c, e + float(i) * step_world);
        float w = (1.0 - acc.a) * c.a;
        acc.rgb += w * c.rgb;
        acc.a += w;
        if (acc.a > P.material.z) break;
    }
#elif CLASSIFY_ISO && BACK_TO_FRONT
    // Thesis Fig 3.37: the pass's samples back to front with no branch out of the loop; the
    // last hit recorded is the first along the ray, and only it is shaded (local deferred
    // shading).
    bool hit = false;
    vec4 hit_texel = vec4(0.0);
    uint hit_i = 0u;
    for (uint k = i1; k > i0; --k) {
        uint i = k - 1u;
        vec4 v = texture(volume_tex, tc0 + float(i) * dtc);
        if (SCALAR(v) >= P.iso.w) {
            hit = true;
            hit_texel = v;
            hit_i = i;
        }
    }
    if (hit) {
        vec4 c = vec4(blinn_phong(P.iso.rgb, surface_normal(hit_texel, view), P.light_dir.xyz, view), 1.0);
        EFFECT_SHADE(c, e + float(hit_i) * step_world);
        acc = vec4(c.rgb, 1.0);
    }
#elif CLASSIFY_MULTI_ISO && BACK_TO_FRONT
    // Thesis Fig 3.38 for several semi-transparent surfaces: the pass's slabs back to front,
    // each crossing composited under the pass's local result ("over" from behind), which is
    // then composited front to back onto the ray's result. No early termination inside a
    // pass (the intermediate pass does it).
    uint first = max(i0, 1u);
    vec4 local = vec4(0.0);
    if (i1 > first) {
        vec4 vb = texture(volume_tex, tc0 + float(i1 - 1u) * dtc);
        for (uint k = i1 - 1u; k >= first; --k) {
            vec4 vf = texture(volume_tex, tc0 + float(k - 1u) * dtc);
            float sf = SCALAR(vf);
            float sb = SCALAR(vb);
            float ds = sb - sf;
            int j = slab_iso(sf, sb);
            if (j >= 0 && ds != 0.0) {
                float w = clamp((iso_value(j) - sf) / ds, 0.0, 1.0);
                vec4 face = slab_face(j, sf, sb);
                vec3 nrm = oriented_normal(mix(vf, vb, w), view, ds > 0.0 ? 1.0 : -1.0);
                vec4 c = vec4(blinn_phong(face.rgb, nrm, P.light_dir.xyz, view), face.a);
                EFFECT_SHADE(c, e + (float(k) - 1.0 + w) * step_world);
                local.rgb = c.a * c.rgb + (1.0 - c.a) * local.rgb;
                local.a = c.a + (1.0 - c.a) * local.a;
            }
            vb = vf;
            if (k == first) break;
        }
    }
    acc += (1.0 - acc.a) * local;
#elif CLASSIFY_ISO
    for (uint i = i0; i < i1; ++i) {
        vec4 v = texture(volume_tex, tc0 + float(i) * dtc);
        if (SCALAR(v) >= P.iso.w) {
            // Local deferred shading: only the hit is lit.
            vec4 c = vec4(blinn_phong(P.iso.rgb, surface_normal(v, view), P.light_dir.xyz, view), 1.0);
            EFFECT_SHADE(c, e + float(i) * step_world);
            acc = vec4(c.rgb, 1.0);
            break;
        }
    }
#elif CLASSIFY_PRE || CLASSIFY_MULTI_ISO
    uint first = max(i0, 1u);
    vec4 vf = texture(volume_tex, tc0 + float(first - 1u) * dtc);
    for (uint i = first; i < i1; ++i) {
        vec4 vb = texture(volume_tex, tc0 + float(i) * dtc);
#if CLASSIFY_PRE
        vec4 c = texture(preint_tex, preint_uv(SCALAR(vf), SCALAR(vb)));
        if (c.a > 0.0) {
#if LIGHTING
            c.rgb = blinn_phong_associated(c, surface_normal(mix(vf, vb, 0.5), view), P.light_dir.xyz, view);
#endif
            EFFECT_SHADE(c, e + (float(i) - 0.5) * step_world);
            acc += (1.0 - acc.a) * c;
            if (acc.a > P.material.z) break;
        }
#else
        float sf = SCALAR(vf);
        float sb = SCALAR(vb);
        float ds = sb - sf;
        int k = slab_iso(sf, sb);
        if (k >= 0 && ds != 0.0) {
            float w = clamp((iso_value(k) - sf) / ds, 0.0, 1.0);
            vec4 face = slab_face(k, sf, sb);
            vec3 nrm = oriented_normal(mix(vf, vb, w), view, ds > 0.0 ? 1.0 : -1.0);
            vec4 c = vec4(blinn_phong(face.rgb, nrm, P.light_dir.xyz, view), face.a);
            EFFECT_SHADE(c, e + (float(i) - 1.0 + w) * step_world);
            float a = (1.0 - acc.a) * c.a;
            acc.rgb += a * c.rgb;
            acc.a += a;
            if (acc.a > P.material.z) break;
        }
#endif
        vf = vb;
    }
#else
#error "iom_main.frag needs a CLASSIFY_ define"
#endif
    out_acc = acc;
}
