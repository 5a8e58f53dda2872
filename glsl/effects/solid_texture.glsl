// Solid texturing (thesis Sect. 4.2, Figs 4.5-4.8): the sample's object-space position
// looks up a procedural texture whose value, through a two-colour spline, replaces the
// colour before lighting. An `albedo` stage; twin of SolidTexture in
// src/scene/effects/solid_texture.rs (same formulas, same pre-computed texels).
// Noise: the pre-computed block solid_texture_block (Sect. 4.1.1, mirrored repeat,
// trilinear) or local evaluation (Sect. 4.1.2, lib/noise.glsl).
#if SOLID_TEXTURE_NOISE_LOCAL
// The permutation table as a 1D texture (thesis Sect. 4.1.2), see lib/noise.glsl.
#ifndef NOISE_PERM_SAMPLER
#define NOISE_PERM_SAMPLER solid_texture_perm
#endif
#include "lib/noise.glsl"
#endif

#if SOLID_TEXTURE_NOISE_PRECOMPUTED
vec4 solid_texture_fetch(vec3 q) {
    return texture(solid_texture_block, q / E.solid_texture.cells);
}
#endif

// Noise and turbulence at q in the noise domain translated by `offset` (reduced on the
// CPU by the noise's period, so float32 holds it however far it reaches).
float solid_texture_noise(vec3 q, float w) {
    q += E.solid_texture.offset;
#if SOLID_TEXTURE_NOISE_LOCAL && SOLID_TEXTURE_DOMAIN_4D
    return noise4(vec4(q, w));
#elif SOLID_TEXTURE_NOISE_LOCAL
    return noise3(q);
#else
    return solid_texture_fetch(q).r;
#endif
}

// Turbulence, Eq 4.2, by the configured route (the lookups of thesis Table 4.1).
float solid_texture_turbulence(vec3 q, float w) {
    q += E.solid_texture.offset;
#if SOLID_TEXTURE_NOISE_LOCAL && SOLID_TEXTURE_DOMAIN_4D
    return turbulence4(vec4(q, w), SOLID_TEXTURE_OCTAVES);
#elif SOLID_TEXTURE_NOISE_LOCAL
    return turbulence3(q, SOLID_TEXTURE_OCTAVES);
#elif SOLID_TEXTURE_BLOCK_OCTAVES4
    // Four octaves in four channels: one fetch.
    vec4 t = abs(solid_texture_fetch(q));
    float sum = t.r;
    if (SOLID_TEXTURE_OCTAVES > 1) sum += t.g * 0.5;
    if (SOLID_TEXTURE_OCTAVES > 2) sum += t.b * 0.25;
    if (SOLID_TEXTURE_OCTAVES > 3) sum += t.a * 0.125;
    return sum;
#elif SOLID_TEXTURE_BLOCK_NOISE
    // One channel of noise: one fetch an octave.
    float sum = 0.0;
    float f = 1.0;
    for (int i = 0; i < SOLID_TEXTURE_OCTAVES; ++i) {
        sum += abs(solid_texture_fetch(q * f).r) / f;
        f *= 2.0;
    }
    return sum;
#else
    // A pre-computed turbulence block: one fetch.
    return solid_texture_fetch(q).r;
#endif
}

// The pattern value in [0, 1] at texture-domain point q.
float solid_texture_pattern(vec3 q, float w) {
#if SOLID_TEXTURE_PATTERN_MARBLE
    // Eq 4.4: sin(s + turbulence(s, t, r)).
    return 0.5 + 0.5 * sin(q.x + solid_texture_turbulence(q, w));
#elif SOLID_TEXTURE_PATTERN_WOOD
    // Eq 4.5: s^2 + t^2 + noise(4s, 4t, r), rings by a triangle wave.
    float v = q.x * q.x + q.y * q.y + solid_texture_noise(vec3(4.0 * q.x, 4.0 * q.y, q.z), w);
    return 1.0 - abs(2.0 * fract(v) - 1.0);
#elif SOLID_TEXTURE_PATTERN_BOZO
    return smoothstep(-0.15, 0.15, solid_texture_noise(q, w));
#else
    return clamp(solid_texture_turbulence(q, w), 0.0, 1.0);
#endif
}

vec4 solid_texture_albedo(vec4 c, Sample x) {
    vec3 q = x.p * E.solid_texture.scale;
    float t = solid_texture_pattern(q, P.time * E.solid_texture.speed);
    vec3 tex = mix(E.solid_texture.color_a, E.solid_texture.color_b, t);
    return vec4(mix(c.rgb, tex, E.solid_texture.strength), c.a);
}
