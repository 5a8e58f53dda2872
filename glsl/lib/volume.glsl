// Volume texture access. Layout (src/volume/texture.rs): with VOLUME_GRADIENT the thesis
// layout, gradient normal in RGB and scalar in A; without it a single-channel scalar.
// VOLUME_REMAPPED: the normal was stored as n * 0.5 + 0.5 in a UNORM texture.
layout(set = 0, binding = 1) uniform sampler3D volume_tex;

#if VOLUME_GRADIENT
#define SCALAR(v) ((v).a)
#else
#define SCALAR(v) ((v).r)
#endif

#if VOLUME_GRADIENT
// Outward surface normal from a fetched texel: minus the interpolated gradient normal
// (the thesis's `voxel.xyz * 2.0 - 1.0`), or the view vector where the gradient vanishes,
// so that flat regions never normalise a zero vector.
vec3 surface_normal(vec4 texel, vec3 view) {
#if VOLUME_REMAPPED
    vec3 g = texel.rgb * 2.0 - 1.0;
#else
    vec3 g = texel.rgb;
#endif
    float len = length(g);
    return len < P.forward.w ? view : -g / len;
}
#endif
