#version 450
// OOP: object-order view-aligned proxy slices blended back to front by the hardware over
// operator (thesis Eq 2.18, Sect. 3.4.1-3.4.4); one fragment is one sample (or slab).
//   CLASSIFY_POST: post-classification, unlit or lit (Figs 3.21, 3.23);
//   CLASSIFY_PRE:  pre-integrated with two texture coordinate sets, the back one a step
//                  behind along the view direction (Figs 3.22, 3.24);
//   CLASSIFY_ISO:  conditional discard (Fig 3.25) or, with ISO_ALPHA_TEST, light everything
//                  and discard on the scalar carried in alpha (Fig 3.26, Vulkan has no
//                  alpha test); blending off, the nearest slice wins;
//   CLASSIFY_MULTI_ISO: interpolated multiple iso-surfaces in the slab (Fig 3.27).
//   CLASSIFY_MIP: the scalar for a MAX / MIN blend (MIP / MinIP, src/render/mip.rs).
// Output is associated colour for ONE, ONE_MINUS_SRC_ALPHA blending. CLIP_NONE: the slices
// are oversized and unclipped, so fragments outside the box are discarded here.
#include "lib/params.glsl"
#include "lib/volume.glsl"
#include "lib/classify.glsl"
#include "lib/sample.glsl"
#include "lib/ray.glsl"

layout(location = 0) in vec3 v_world;
layout(location = 0) out vec4 out_color;

vec3 tex_coord(vec3 p) {
    return (p - P.box_min) / box_extent();
}

bool outside_box(vec3 tc) {
    return any(lessThan(tc, vec3(0.0))) || any(greaterThan(tc, vec3(1.0)));
}

void main() {
    vec3 tc = tex_coord(v_world);
#if CLIP_NONE
    if (outside_box(tc)) discard;
#endif
    // The view vector of the ray through this fragment.
    // (Selected without a branch on the uniform: see lib/ray.glsl.)
    vec3 view = mix(-P.forward, normalize(P.eye - v_world), step(0.5, P.perspective));
    float dt = P.step;
    // Jittering (accel.jitter): the sample moves along its own ray to the parallel plane a
    // hashed fraction of a step behind the slice, so each pixel's slice hits shift by its own
    // fraction (the rings where slices cut a surface become noise); one pushed out of the box
    // is dropped. Twin: SlicePlanes::ray_hits_shifted in src/scene/camera.rs.
    vec3 p = v_world - view * (P.jitter * pixel_jitter(uvec2(gl_FragCoord.xy)) * dt / dot(-view, P.forward));
    tc = tex_coord(p);
    if (P.jitter > 0.5 && outside_box(tc)) discard;

#if CLASSIFY_POST
    vec4 c = classify_sample(fetch(tc), tc, view, half_vector(P.light_dir, view));
    if (c.a <= 0.0) discard;
    out_color = vec4(c.rgb * c.a, c.a);
#elif CLASSIFY_ISO
    vec4 v = fetch(tc);
#if ISO_ALPHA_TEST
    // Every sample is lit, the scalar carried in alpha, the test after (Fig 3.26).
    vec4 c = vec4(shade_iso(v, tc, view).rgb, SCALAR(v));
    if (c.a < P.iso) discard;
#else
    if (!iso_hit(v)) discard;
    vec4 c = shade_iso(v, tc, view);
#endif
    out_color = vec4(c.rgb, 1.0);
#elif CLASSIFY_PRE || CLASSIFY_MULTI_ISO
    // The slab from this slice to one step behind it along the view direction (the second
    // texture coordinate set of Figs 3.22, 3.27).
    vec3 tcb = tex_coord(p + P.forward * dt);
    vec4 vf = fetch(tc);
    vec4 vb = fetch(tcb);
#if CLASSIFY_PRE
    vec4 c = classify_slab(vf, vb, tc, tcb, view);
    if (c.a <= 0.0) discard;
    out_color = c;
#else
    float w;
    vec4 c = classify_slab_iso(vf, vb, tc, tcb, view, w);
    if (c.a <= 0.0) discard;
    out_color = vec4(c.rgb * c.a, c.a);
#endif
#elif CLASSIFY_MIP
    // MIP / MinIP (Eq 2.21): the sample's scalar, blended by MAX (MIN) into the extremum
    // target in rgb, coverage in alpha; glsl/mip_resolve.frag applies the TF afterwards.
    float s = SCALAR(fetch(tc));
    out_color = vec4(s, s, s, 1.0);
#else
#error "oop.frag needs one of CLASSIFY_POST, CLASSIFY_PRE, CLASSIFY_ISO, CLASSIFY_MULTI_ISO, CLASSIFY_MIP"
#endif
}
