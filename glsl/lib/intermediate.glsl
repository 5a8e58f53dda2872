// Backward mapping onto a 2D texturing intermediate surface (thesis Sect. 5.1.2): a point d
// relative to the surface's centre mapped onto a sphere (Eq 5.8) or a cylinder (Eq 5.11)
// whose pole or axis is `axis` (0: x, 1: y, 2: z), giving (u, v). Shared by 2D texture
// mapping (Sect. 5.1) and displacement mapping (Sect. 5.4); twin: intermediate_uv in
// src/scene/effects/texture_2d.rs. atan2 (not atan(x / z)), a clamped acos, (0.5, 0.5) at
// the centre itself; u wraps at the seam (the callers read their images with REPEAT
// addressing at an explicit level 0, so no mip or derivative draws a seam line).
#ifndef INTERMEDIATE_GLSL
#define INTERMEDIATE_GLSL
const float INTERMEDIATE_PI = 3.14159265358979;

// A vector in the mapping's (around, along, across) order for pole `axis`, and back (a
// rotation; twins: to_mapping, from_mapping in src/scene/effects/texture_2d.rs).
vec3 intermediate_to(vec3 d, int axis) {
    return axis == 0 ? d.zxy : (axis == 2 ? d.yzx : d);
}
vec3 intermediate_from(vec3 r, int axis) {
    return axis == 0 ? r.yzx : (axis == 2 ? r.zxy : r);
}

// The direction in which u grows at d (relative to the centre): the azimuth's tangent,
// (across, 0, -around) in mapping order (twin: intermediate_u_dir).
vec3 intermediate_u_dir(vec3 d, int axis) {
    vec3 r = intermediate_to(d, axis);
    return intermediate_from(vec3(r.z, 0.0, -r.x), axis);
}

vec2 intermediate_uv(vec3 d, int axis, bool cylinder) {
    vec3 r = intermediate_to(d, axis);
    float u = atan(r.x, r.z) / (2.0 * INTERMEDIATE_PI) + 0.5;
    if (cylinder) return vec2(u, 0.5 - r.y);
    float len = length(r);
    float v = len > 1e-12 ? acos(clamp(r.y / len, -1.0, 1.0)) / INTERMEDIATE_PI : 0.5;
    return vec2(u, v);
}

// The smooth procedural checker over (u, v): n squares around, n / 2 pole to pole, 0 on
// one colour and 1 on the other with a smooth edge (twin: smooth_checker).
float intermediate_checker(vec2 uv, float n) {
    float s = sin(2.0 * INTERMEDIATE_PI * uv.x * n) * sin(INTERMEDIATE_PI * uv.y * n);
    return smoothstep(-0.2, 0.2, s);
}

// Smooth bumps over tile coordinates t: sin^2 in each, one a tile, 0 between the tiles, 1 at
// their centres (twin: bumps in src/scene/effects/displacement.rs).
float intermediate_bumps(vec2 t) {
    float b = sin(INTERMEDIATE_PI * t.x) * sin(INTERMEDIATE_PI * t.y);
    return b * b;
}
#endif
