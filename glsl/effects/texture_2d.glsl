// 2D texture mapping through an intermediate surface (thesis Sect. 5.1, Figs 5.4-5.7): the
// sample's object-space position mapped backward onto a sphere (Eq 5.8) or cylinder (Eq
// 5.11) gives (u, v); an image or a smooth checker there replaces the colour before
// lighting. An `albedo` stage; twin of Texture2d in src/scene/effects/texture_2d.rs.
// atan2 (not atan(x / z)), a clamped acos, (0.5, 0.5) at the centre itself; u wraps at the
// seam with REPEAT addressing and the image is read at an explicit level 0, so no mip or
// derivative draws a seam line.
const float TEXTURE_2D_PI = 3.14159265358979;

vec2 texture_2d_uv(vec3 p) {
    vec3 d = p - E.texture_2d.centre;
#if TEXTURE_2D_AXIS_X
    vec3 r = d.zxy;  // (around, along, across)
#elif TEXTURE_2D_AXIS_Z
    vec3 r = d.yzx;
#else
    vec3 r = d;
#endif
    float u = atan(r.x, r.z) / (2.0 * TEXTURE_2D_PI) + 0.5;
#if TEXTURE_2D_MAPPING_CYLINDER
    float v = 0.5 - r.y;
#else
    float len = length(r);
    float v = len > 1e-12 ? acos(clamp(r.y / len, -1.0, 1.0)) / TEXTURE_2D_PI : 0.5;
#endif
    return vec2(u, v);
}

vec4 texture_2d_albedo(vec4 c, Sample x) {
    vec2 uv = texture_2d_uv(x.p);
#if TEXTURE_2D_SOURCE_IMAGE
    vec3 tex = textureLod(texture_2d_image, uv * vec2(E.texture_2d.repeat_u, E.texture_2d.repeat_v), 0.0).rgb;
#else
    float n = E.texture_2d.checks;
    float s = sin(2.0 * TEXTURE_2D_PI * uv.x * n) * sin(TEXTURE_2D_PI * uv.y * n);
    vec3 tex = mix(E.texture_2d.color_a, E.texture_2d.color_b, smoothstep(-0.2, 0.2, s));
#endif
    return vec4(mix(c.rgb, tex, E.texture_2d.strength), c.a);
}
