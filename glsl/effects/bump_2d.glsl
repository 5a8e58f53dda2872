// 2D bump mapping (thesis Sect. 5.3.3, Figs 5.19-5.22): a height or normal map laid over the
// iso-surface through the sphere (Eq 5.8) or cylinder (Eq 5.11) intermediate surface, its
// tangent-space normal taken to object space by the gradient's frame about the mapping's
// axis (Eq 5.12-5.15, lib/tangent.glsl). Tangent space: x along +u, y along -v (the image's
// up, the frame's B), z the normal; a height map's normal is (-dH/ds, dH/dt, 1) at tile
// coordinates (s, t), pre-computed into a texture (Table 5.3's accelerated form) or by
// central differences here. A `normal` stage; twin of Bump2d in src/scene/effects/bump_2d.rs.
#include "lib/intermediate.glsl"

#if BUMP_2D_MAPPING_CYLINDER
#define BUMP_2D_CYLINDER true
#else
#define BUMP_2D_CYLINDER false
#endif
const int BUMP_2D_AXIS = BUMP_2D_AXIS_INDEX;
#define BUMP_2D_PRECOMPUTED (BUMP_2D_PRECOMPUTE || BUMP_2D_MAP_NORMAL)

#if !BUMP_2D_PRECOMPUTED
// The height at tile coordinates st and the central differences' step (one texel).
#if BUMP_2D_MAP_IMAGE
float bump_2d_height_at(vec2 st) {
    return textureLod(bump_2d_height, st, 0.0).r;
}
vec2 bump_2d_texel() {
    return 1.0 / vec2(textureSize(bump_2d_height, 0));
}
#else
float bump_2d_height_at(vec2 st) {
    return intermediate_bumps(st);
}
vec2 bump_2d_texel() {
    return vec2(1.0 / float(BUMP_2D_SIZE));
}
#endif
#endif

// The tangent-space normal at tile coordinates st, before `strength`.
vec3 bump_2d_tangent_normal(vec2 st) {
#if BUMP_2D_PRECOMPUTED
    return textureLod(bump_2d_normals, st, 0.0).xyz;
#else
    vec2 e = bump_2d_texel();
    float ds = (bump_2d_height_at(st + vec2(e.x, 0.0)) - bump_2d_height_at(st - vec2(e.x, 0.0))) / (2.0 * e.x);
    float dt = (bump_2d_height_at(st + vec2(0.0, e.y)) - bump_2d_height_at(st - vec2(0.0, e.y))) / (2.0 * e.y);
    return vec3(-ds, dt, 1.0);
#endif
}

vec3 bump_2d_normal(vec3 n, Sample x) {
    vec3 d = x.p - E.bump_2d.centre;
    vec2 uv = intermediate_uv(d, BUMP_2D_AXIS, BUMP_2D_CYLINDER);
    vec3 ts = bump_2d_tangent_normal(uv * vec2(E.bump_2d.tiles_u, E.bump_2d.tiles_v));
    mat3 f = tangent_frame_axis(n, BUMP_2D_AXIS);
    // T follows +u for an outward normal, -u for an inward one (a back face, a field high
    // outside): tangent x is along +u either way.
    float su = dot(f[0], intermediate_u_dir(d, BUMP_2D_AXIS)) < 0.0 ? -1.0 : 1.0;
    vec3 m = f * vec3(E.bump_2d.strength * vec2(su * ts.x, ts.y), ts.z);
    return dot(m, m) > 1e-24 ? normalize(m) : n;
}
