// Displacement mapping of a distance field (thesis Sect. 5.4, Figs 5.25-5.32): Eq 5.20
// segments the field (high inside) into the object (at or above r_i), the outside (at or
// below r_o) and the displacement region between, where h = (r_i - s) / (r_i - r_o). 2D
// displacement (Eq 5.21): the height map T at uv(p'), p' the sample's projection onto r_i
// along the field's gradient (lib/distance.glsl), uv through the sphere or cylinder
// intermediate surface (lib/intermediate.glsl); the density 0.5 + 0.5 clamp(k (T - h), -1, 1)
// crosses the iso-value 0.5 where T = h. Volume displacement (Eq 5.22, map = meso): the
// mesostructure's density T(uv(p'), h). A `density` and a `normal` stage; twin of
// Displacement in src/scene/effects/displacement.rs.
#include "lib/distance.glsl"
#include "lib/intermediate.glsl"

#if DISPLACEMENT_MAPPING_CYLINDER
#define DISPLACEMENT_CYLINDER true
#else
#define DISPLACEMENT_CYLINDER false
#endif
// The axis option's index (x, y, z: 0, 1, 2), from the generated defines.
const int DISPLACEMENT_AXIS = DISPLACEMENT_AXIS_INDEX;

// Central-difference step of the normal stage's height derivatives, world units (the
// twin's NORMAL_STEP).
const float DISP_NORMAL_STEP = 1.0 / 256.0;

vec2 disp_uv(vec3 p) {
    return intermediate_uv(p - E.displacement.centre, DISPLACEMENT_AXIS, DISPLACEMENT_CYLINDER);
}

vec2 disp_tiles() {
    return vec2(E.displacement.tiles_u, E.displacement.tiles_v);
}

// T(uv): `height` times the 2D map (Eq 5.21's T).
float disp_height(vec2 uv) {
#if DISPLACEMENT_MAP_IMAGE
    float m = textureLod(displacement_height, uv * disp_tiles(), 0.0).r;
#elif DISPLACEMENT_MAP_CHECKER
    float m = intermediate_checker(uv, E.displacement.tiles_u);
#else
    float m = intermediate_bumps(uv * disp_tiles());
#endif
    return E.displacement.height * m;
}

float displacement_density(float s, vec3 p) {
    float ri = E.displacement.r_i;
    float ro = E.displacement.r_o;
    if (s >= ri) return 1.0;
    if (s <= ro) return 0.0;
    // Eq 5.20's normalised height in the region, Eq 5.21's p' and uv(p').
    float h = (ri - s) / (ri - ro);
    vec2 uv = disp_uv(dist_project(p, s, ri));
#if DISPLACEMENT_MAP_MESO
    // Eq 5.22: the mesostructure's density at (uv, h), no binary test.
    return textureLod(displacement_meso, vec3(uv * disp_tiles(), h), 0.0).r;
#else
    return 0.5 + 0.5 * clamp(E.displacement.sharpness * (disp_height(uv) - h), -1.0, 1.0);
#endif
}

// Lighting. 2D maps: the tangent-space normal map of Figs 5.26, 5.27 by central differences,
// N perturbed in its frame (T, B, N) (Eq 5.12-5.15) by the height's derivatives along T and
// B at the lit point's projection p' onto r_i (Eq 5.21's p', where the map is read).
// Volume displacement (Eq 5.22): the outward normal of the mesostructure's density itself.
vec3 displacement_normal(vec3 n, Sample x) {
#if DISPLACEMENT_MAP_MESO
    return DIST_DENSITY_NORMAL(displacement_density, x.p, n);
#else
    mat3 f = tangent_frame(n);
    vec3 q = dist_project(x.p, dist_field(x.p), E.displacement.r_i);
    float e = DISP_NORMAL_STEP;
    float dt = (disp_height(disp_uv(q + f[0] * e)) - disp_height(disp_uv(q - f[0] * e))) / (2.0 * e);
    float db = (disp_height(disp_uv(q + f[1] * e)) - disp_height(disp_uv(q - f[1] * e))) / (2.0 * e);
    vec3 m = f[2] - E.displacement.bump * (dt * f[0] + db * f[1]);
    return dot(m, m) > 1e-24 ? normalize(m) : n;
#endif
}
