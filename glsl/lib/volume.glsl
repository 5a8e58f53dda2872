// Volume texture access. Layout (src/volume/texture.rs): with VOLUME_GRADIENT the thesis
// layout, gradient normal in RGB and scalar in A; without it a single-channel scalar.
// VOLUME_REMAPPED: the normal was stored as n * 0.5 + 0.5 in a UNORM texture.
layout(set = 0, binding = B_VOLUME) uniform sampler3D volume_tex;

#if VOLUME_GRADIENT
#define SCALAR(v) ((v).a)
#else
#define SCALAR(v) ((v).r)
#endif

#if VOLUME_GRADIENT
#define SET_SCALAR(v, s) (v).a = (s)
#else
#define SET_SCALAR(v, s) (v).r = (s)
#endif

// The interpolated gradient as stored (zero without gradients).
vec3 stored_gradient(vec4 texel) {
#if VOLUME_GRADIENT && VOLUME_REMAPPED
    return texel.rgb * 2.0 - 1.0;
#elif VOLUME_GRADIENT
    return texel.rgb;
#else
    return vec3(0.0);
#endif
}

#if VOLUME_GRADIENT
// Outward surface normal from a fetched texel: minus the interpolated gradient normal
// (the thesis's `voxel.xyz * 2.0 - 1.0`), or the view vector where the gradient vanishes,
// so that flat regions never normalise a zero vector.
// `side` -1 flips the normal for back faces (thesis Sect. 3.3.3: "back face rendering must
// firstly reverse the gradient"); the zero-gradient fallback is the view vector either way.
vec3 oriented_normal(vec4 texel, vec3 view, float side) {
    vec3 g = stored_gradient(texel);
    float len = length(g);
    return len < P.normal_epsilon ? view : -side * g / len;
}

vec3 surface_normal(vec4 texel, vec3 view) {
    return oriented_normal(texel, view, 1.0);
}
#endif
