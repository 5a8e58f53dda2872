#version 450
// IOS: image-order single-pass ray casting (thesis Sect. 3.4.9-3.4.11).
//   CLASSIFY_POST: post-classification with a 1D TF, front-to-back compositing (Eq 2.19),
//                  early ray termination (Fig 3.39); LIGHTING adds Blinn-Phong (Eq 3.9).
//   CLASSIFY_ISO:  the first sample at or above the iso-value, shaded once after the loop
//                  (deferred shading, Fig 3.41).
// Sample i lies at entry + i * step, computed from the integer i and never accumulated, so
// long rays do not drift (the thesis's `rayPos += direction` is the letter we depart from).
#include "lib/params.glsl"
#include "lib/ray.glsl"
#include "lib/volume.glsl"
#if CLASSIFY_POST
#include "lib/opacity.glsl"
layout(set = 0, binding = 2) uniform sampler1D tf_tex;
#endif
#if LIGHTING || CLASSIFY_ISO
#include "lib/lighting.glsl"
#endif
// Effects plug in here: src/scene/effects.rs generates the include from the EFFECTS define
// (the scene's effect list). Without effects no effect code is compiled.
#ifdef EFFECTS
#include "generated/effects.glsl"
#define EFFECT_SHADE(c, p) c = effect_shade(c, p)
#else
#define EFFECT_SHADE(c, p)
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

#if CLASSIFY_POST
    vec4 acc = vec4(0.0);
    for (uint i = 0u; i < n; ++i) {
        vec4 v = texture(volume_tex, tc0 + float(i) * dtc);
        // 256 texels: scalar s addresses texel centre s * 255 (linear between entries).
        vec4 c = texture(tf_tex, SCALAR(v) * (255.0 / 256.0) + 0.5 / 256.0);
        float a = correct_opacity(c.a, P.material.w);
        if (a <= 0.0) continue;
#if LIGHTING
        c.rgb = blinn_phong(c.rgb, surface_normal(v, view), P.light_dir.xyz, view);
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
    for (; i < n; ++i) {
        texel = texture(volume_tex, tc0 + float(i) * dtc);
        if (SCALAR(texel) >= P.iso.w) {
            hit = true;
            break;
        }
    }
    if (hit) {
        vec4 c = vec4(blinn_phong(P.iso.rgb, surface_normal(texel, view), P.light_dir.xyz, view), 1.0);
        EFFECT_SHADE(c, o + d * (t.x + float(i) * dt));
        out_color = vec4(c.rgb, 1.0);
    }
#else
#error "ios.frag needs CLASSIFY_POST or CLASSIFY_ISO"
#endif
}
