// 2D texture mapping through an intermediate surface (thesis Sect. 5.1, Figs 5.4-5.7): the
// sample's object-space position mapped backward onto a sphere (Eq 5.8) or cylinder (Eq
// 5.11) gives (u, v); an image or a smooth checker there replaces the colour before
// lighting. An `albedo` stage; twin of Texture2d in src/scene/effects/texture_2d.rs.
// atan2 (not atan(x / z)), a clamped acos, (0.5, 0.5) at the centre itself; u wraps at the
// seam with REPEAT addressing and the image is read at an explicit level 0, so no mip or
// derivative draws a seam line (lib/intermediate.glsl).
#if TEXTURE_2D_MAPPING_CYLINDER
#define TEXTURE_2D_MAPPING_CYLINDER_B true
#else
#define TEXTURE_2D_MAPPING_CYLINDER_B false
#endif
#include "lib/intermediate.glsl"
// The axis option's index (x, y, z: 0, 1, 2), from the generated defines.
const int TEXTURE_2D_AXIS = TEXTURE_2D_AXIS_INDEX;

vec2 texture_2d_uv(vec3 p) {
    return intermediate_uv(p - E.texture_2d.centre, TEXTURE_2D_AXIS, TEXTURE_2D_MAPPING_CYLINDER_B);
}

vec4 texture_2d_albedo(vec4 c, Sample x) {
    vec2 uv = texture_2d_uv(x.p);
#if TEXTURE_2D_SOURCE_IMAGE
    vec3 tex = textureLod(texture_2d_image, uv * vec2(E.texture_2d.repeat_u, E.texture_2d.repeat_v), 0.0).rgb;
#else
    vec3 tex = mix(E.texture_2d.color_a, E.texture_2d.color_b, intermediate_checker(uv, E.texture_2d.checks));
#endif
    return vec4(mix(c.rgb, tex, E.texture_2d.strength), c.a);
}
