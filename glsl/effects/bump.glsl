// 3D bump mapping (thesis Sect. 5.3.1, Eq 5.19, Figs 5.12-5.15): the normal perturbed by
// the outward normal V of a noise field before lighting, bump(N, V, k) = k N + V,
// normalised; the field's gradient may also come from any 3D texture file (noise = "file",
// its block built like the noise's). A `normal` stage; twin of Bump in src/scene/effects/bump.rs (same block
// texels, same central-difference step).
#if BUMP_NOISE_LOCAL
#ifndef NOISE_PERM_SAMPLER
#define NOISE_PERM_SAMPLER bump_perm
#endif
#include "lib/noise.glsl"

// The bump field: BUMP_OCTAVES of noise, each at twice the frequency and half the amplitude.
float bump_field(vec3 q) {
    float s = 0.0;
    float f = 1.0;
    for (int i = 0; i < BUMP_OCTAVES; ++i) {
        s += noise3(q * f) / f;
        f *= 2.0;
    }
    return s;
}
#endif

// The field's gradient at q: from the pre-computed block (RGB) or central differences.
vec3 bump_gradient(vec3 q) {
#if BUMP_NOISE_PRECOMPUTED || BUMP_NOISE_FILE
    // MIRRORED_REPEAT reads the block reflected in odd tiles, f(2k - u): there the gradient's
    // component along that axis changes sign (texture::mirrored_sign in the twin).
    vec3 u = q / E.bump.cells;
    vec3 odd = mod(floor(u), 2.0);
    return texture(bump_block, u).rgb * (1.0 - 2.0 * odd);
#else
    const float H = 1.0 / 64.0;
    vec3 e = vec3(H, 0.0, 0.0);
    return vec3(bump_field(q + e.xyy) - bump_field(q - e.xyy),
                bump_field(q + e.yxy) - bump_field(q - e.yxy),
                bump_field(q + e.yyx) - bump_field(q - e.yyx)) / (2.0 * H);
#endif
}

vec3 bump_normal(vec3 n, Sample x) {
    vec3 b = E.bump.k * n - E.bump.strength * bump_gradient(x.p * E.bump.scale);
    return dot(b, b) > 1e-24 ? normalize(b) : n;
}
