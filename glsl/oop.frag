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
// Output is associated colour for ONE, ONE_MINUS_SRC_ALPHA blending. CLIP_NONE: the slices
// are oversized and unclipped, so fragments outside the box are discarded here.
#include "lib/params.glsl"
#include "lib/volume.glsl"
#include "lib/classify.glsl"
#include "lib/effect_hook.glsl"

layout(location = 0) in vec3 v_world;
layout(location = 0) out vec4 out_color;

vec3 tex_coord(vec3 p) {
    return (p - P.box_min.xyz) / (P.box_max.xyz - P.box_min.xyz);
}

void main() {
    vec3 tc = tex_coord(v_world);
#if CLIP_NONE
    if (any(lessThan(tc, vec3(0.0))) || any(greaterThan(tc, vec3(1.0)))) discard;
#endif
    // The view vector of the ray through this fragment.
    vec3 view = P.eye.w > 0.5 ? normalize(P.eye.xyz - v_world) : -P.forward.xyz;
    float dt = P.box_max.w;

#if CLASSIFY_POST
    vec4 v = texture(volume_tex, tc);
    vec4 c = tf_lookup(SCALAR(v));
    float a = correct_opacity(c.a, P.material.w);
    if (a <= 0.0) discard;
#if LIGHTING
    c.rgb = blinn_phong(c.rgb, surface_normal(v, view), P.light_dir.xyz, view);
#endif
    c.a = a;
    EFFECT_SHADE(c, v_world);
    out_color = vec4(c.rgb * c.a, c.a);
#elif CLASSIFY_PRE
    vec3 pb = v_world + P.forward.xyz * dt;
    vec4 vf = texture(volume_tex, tc);
    vec4 vb = texture(volume_tex, tex_coord(pb));
    vec4 c = texture(preint_tex, preint_uv(SCALAR(vf), SCALAR(vb)));
    if (c.a <= 0.0) discard;
#if LIGHTING
    c.rgb = blinn_phong_associated(c, surface_normal(mix(vf, vb, 0.5), view), P.light_dir.xyz, view);
#endif
    EFFECT_SHADE(c, 0.5 * (v_world + pb));
    out_color = c;
#elif CLASSIFY_ISO
    vec4 v = texture(volume_tex, tc);
#if ISO_ALPHA_TEST
    vec4 c = vec4(blinn_phong(P.iso.rgb, surface_normal(v, view), P.light_dir.xyz, view), SCALAR(v));
    if (c.a < P.iso.w) discard;
#else
    if (SCALAR(v) < P.iso.w) discard;
    vec4 c = vec4(blinn_phong(P.iso.rgb, surface_normal(v, view), P.light_dir.xyz, view), 1.0);
#endif
    c.a = 1.0;
    EFFECT_SHADE(c, v_world);
    out_color = vec4(c.rgb, 1.0);
#elif CLASSIFY_MULTI_ISO
    vec3 pb = v_world + P.forward.xyz * dt;
    vec4 vf = texture(volume_tex, tc);
    vec4 vb = texture(volume_tex, tex_coord(pb));
    float sf = SCALAR(vf);
    float sb = SCALAR(vb);
    float ds = sb - sf;
    int k = slab_iso(sf, sb);
    if (k < 0 || ds == 0.0) discard;
    float w = clamp((iso_value(k) - sf) / ds, 0.0, 1.0);
    vec4 face = slab_face(k, sf, sb);
    vec3 nrm = oriented_normal(mix(vf, vb, w), view, ds > 0.0 ? 1.0 : -1.0);
    vec4 c = vec4(blinn_phong(face.rgb, nrm, P.light_dir.xyz, view), face.a);
    EFFECT_SHADE(c, mix(v_world, pb, w));
    out_color = vec4(c.rgb * c.a, c.a);
#else
#error "oop.frag needs one of CLASSIFY_POST, CLASSIFY_PRE, CLASSIFY_ISO, CLASSIFY_MULTI_ISO"
#endif
}
