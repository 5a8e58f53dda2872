// Volume hypertexture on a distance field (thesis Sect. 4.3): the object density function
// D(p) of Eq 4.6 segments the field into inside, soft region and outside; bias and gain
// (Eq 2.28, 2.29) shape D through the soft region; a density modulation function (DMF,
// Eq 4.7-4.13) turns it into the density the TF then colours (Figs 4.15-4.22: post- or
// pre-classified soft region). A `density` stage; twin of Hypertexture in
// src/scene/effects/hypertexture.rs (same formulas, same lattice).
// Noise is evaluated locally (Sect. 4.1.2) from the permutation table hypertexture_perm.
#ifndef NOISE_PERM_SAMPLER
#define NOISE_PERM_SAMPLER hypertexture_perm
#endif
#include "lib/noise.glsl"
#include "lib/user_prelude.glsl"
#include "lib/distance.glsl"

// The offset between the three noise lattices of curly fur's noise vector (Eq 4.10's sigma).
const vec3 HT_CURL_SIGMA = vec3(31.0, 67.0, 113.0);

// Eq 4.6 on the field's scalar (high inside): 1 at or above r_i, 0 at or below r_o, linear
// between; a zero-width soft region (r_i = r_o) is the binary segmentation.
float ht_object_density(float s) {
    float ri = E.hypertexture.r_i;
    float ro = E.hypertexture.r_o;
    if (s >= ri) return 1.0;
    if (s <= ro) return 0.0;
    return (s - ro) / (ri - ro);
}

#if HYPERTEXTURE_SHAPING_TABLE
// The thesis's bias and gain tables (Fig 4.13): texel (i, j) holds the curve of parameter
// j / (M - 1) at input i / (N - 1); sampled at texel centres, bilinear.
float ht_table(sampler2D t, float b, float x) {
    vec2 n = vec2(textureSize(t, 0));
    return texture(t, (vec2(clamp(x, 0.0, 1.0), b) * (n - 1.0) + 0.5) / n).r;
}
#endif

// D(p) shaped by the scene's bias and gain.
float ht_shaped(float s) {
#if HYPERTEXTURE_SHAPING_TABLE
    float b = ht_table(hypertexture_bias_lut, E.hypertexture.bias, ht_object_density(s));
    return ht_table(hypertexture_gain_lut, E.hypertexture.gain, b);
#else
    return gain(E.hypertexture.gain, bias(E.hypertexture.bias, ht_object_density(s)));
#endif
}

// Rodrigues' rotation of v about rotation_axis by `rotation` degrees (the angle at the scene
// time, reduced on the CPU); none about a zero axis.
vec3 ht_rotate(vec3 v) {
    float a = radians(E.hypertexture.rotation);
    vec3 k = E.hypertexture.rotation_axis;
    float len = length(k);
    if (len < 1e-12 || a == 0.0) return v;
    k /= len;
    return v * cos(a) + cross(k, v) * sin(a) + k * dot(k, v) * (1.0 - cos(a));
}

// The noise domain (Eq 4.15): p turned, scaled to lattice units and moved by the offset
// (with its motion over time, reduced by the noise's period on the CPU).
vec3 ht_domain(vec3 p) {
    return ht_rotate(p * E.hypertexture.frequency) + E.hypertexture.offset;
}

#if HYPERTEXTURE_NOISE_STACKED
// Eq 4.16: 4D noise from the stack of 3D blocks hypertexture_stack (block k: noise4 at w = k).
// The block is the frame floor(w), mirrored over the stack's length; within it x and y
// mirror through the sampler, z mirrors here and stays a half texel inside the block so that
// filtering never blends two frames. Twin: stack_sample.
float ht_stack(vec3 q) {
    vec3 size = vec3(textureSize(hypertexture_stack, 0));
    float blocks = size.z / size.x;
    float k = mod(floor(E.hypertexture.phase), 2.0 * blocks);
    k = k >= blocks ? 2.0 * blocks - 1.0 - k : k;
    float z = 1.0 - abs(mod(q.z / E.hypertexture.cells, 2.0) - 1.0);
    z = clamp(z, 0.5 / size.x, 1.0 - 0.5 / size.x);
    return texture(hypertexture_stack, vec3(q.xy / E.hypertexture.cells, (k + z) / blocks)).r;
}
#endif

// Noise and turbulence at a domain point: 3D, 4D with the time axis (Sect. 4.4.2; the
// fourth coordinate phase + speed * time, reduced on the CPU), or the stacked blocks.
float ht_noise(vec3 q) {
#if HYPERTEXTURE_NOISE_STACKED
    return ht_stack(q);
#elif HYPERTEXTURE_DOMAIN_4D
    return noise4(vec4(q, E.hypertexture.phase));
#else
    return noise3(q);
#endif
}

float ht_turbulence(vec3 q) {
#if HYPERTEXTURE_NOISE_STACKED
    float sum = 0.0;
    float scale = 1.0;
    for (int i = 0; i < HYPERTEXTURE_OCTAVES; ++i) {
        sum += abs(ht_stack(q * scale)) / scale;
        scale *= 2.0;
    }
    return sum;
#elif HYPERTEXTURE_DOMAIN_4D
    return turbulence4(vec4(q, E.hypertexture.phase), HYPERTEXTURE_OCTAVES);
#else
    return turbulence3(q, HYPERTEXTURE_OCTAVES);
#endif
}

// p projected along the field's gradient onto the inner surface r_i (lib/distance.glsl):
// where a hair filament through p grows from (Eq 4.9).
vec3 ht_project(vec3 p, float s) {
    return dist_project(p, s, E.hypertexture.r_i);
}

// Fur's filament density at the surface point below q (Eq 4.9's gain_0.9(bias_0.3(noise))).
float ht_filament(vec3 surface) {
    float n = 0.5 + 0.5 * ht_noise(ht_domain(surface));
    return gain(0.9, bias(0.3, n));
}

#if HYPERTEXTURE_SURFACE
// The mixed mode (Sect. 4.3.5): samples at or inside r_i are the solid, which the shared
// library lights as an opaque iso-surface (lib/sample.glsl, DENSITY_SOLID).
#define DENSITY_SOLID 2.0
#define SOLID_LEVEL E.hypertexture.r_i
#define SOLID_COLOR E.hypertexture.surface_color
#endif

float hypertexture_density(float s, vec3 p) {
#if HYPERTEXTURE_SURFACE
    if (s >= E.hypertexture.r_i) return DENSITY_SOLID + s;
#endif
    float d = ht_shaped(s);
    float h;
#if HYPERTEXTURE_DMF_NONE
    h = d;
#elif HYPERTEXTURE_DMF_FIREBALL
    // Eq 4.12: D(p) (1 + turbulence(p)).
    h = d * (1.0 + ht_turbulence(ht_domain(p)));
#elif HYPERTEXTURE_DMF_FIRE || HYPERTEXTURE_DMF_LUMPY_FIRE
    // Eq 4.13: turbulence(p), in the soft region and inside (lumpy fire, Eq 4.14, changes
    // the TF's opacity on the CPU: EffectDef::transfer).
    h = d > 0.0 ? ht_turbulence(ht_domain(p)) : 0.0;
#elif HYPERTEXTURE_DMF_ELECTRIC_STORM
    // Eq 4.7: sin(turbulence(f p)).
    h = d > 0.0 ? sin(ht_turbulence(ht_domain(p))) : 0.0;
#elif HYPERTEXTURE_DMF_MELT
    // Eq 4.8: D at p with one component scaled by 1 +- noise(p): a second volume lookup.
#if HYPERTEXTURE_MELT_DIRECTION_DOWN
    float m = -ht_noise(ht_domain(p));
#else
    float m = ht_noise(ht_domain(p));
#endif
#if HYPERTEXTURE_MELT_AXIS_X
    vec3 q = vec3(p.x * (1.0 + m), p.yz);
#elif HYPERTEXTURE_MELT_AXIS_Y
    vec3 q = vec3(p.x, p.y * (1.0 + m), p.z);
#else
    vec3 q = vec3(p.xy, p.z * (1.0 + m));
#endif
    h = ht_shaped(dist_field(q));
#elif HYPERTEXTURE_DMF_PERLIN_FIRE
    // Eq 4.11: D(p (1 + turbulence(p))): a second volume lookup.
    h = ht_shaped(dist_field(p * (1.0 + ht_turbulence(ht_domain(p)))));
#elif HYPERTEXTURE_DMF_FUR
    // Eq 4.9: noise at p's projection onto the surface, through the soft region.
    h = d > 0.0 ? ht_filament(ht_project(p, s)) * d : 0.0;
#elif HYPERTEXTURE_DMF_CURLY_FUR
    // Eq 4.10: p offset by a noise vector, more toward the outside, before the projection.
    h = 0.0;
    if (d > 0.0) {
        vec3 q = ht_domain(p);
        vec3 nv = vec3(ht_noise(q - HT_CURL_SIGMA), ht_noise(q), ht_noise(q + HT_CURL_SIGMA));
        vec3 pc = p + gain(0.8, 1.0 - d) * E.hypertexture.curl * nv;
        h = ht_filament(ht_project(pc, dist_field(pc))) * d;
    }
#elif HYPERTEXTURE_DMF_FILE
    // The user's DMF (src/scene/effects/user_glsl.rs): D shaped, the position, the stored
    // scalar, the field's unit gradient (zero where flat) and the scene time, in the soft
    // region and inside.
    h = 0.0;
    if (d > 0.0) {
        vec3 g = dist_gradient(p);
        h = dmf(d, p, s, length(g) > 1e-6 ? normalize(g) : vec3(0.0), P.time);
    }
#endif
    return clamp(h, 0.0, 1.0);
}

// Lit soft regions (soft_normal = "density", Sect. 4.3.2: "each sample computes central
// differences in respect of the hypertexture function"): minus the gradient of the modulated
// density at the sample; the solid and soft_normal = "field" keep the stored gradient's n.
vec3 hypertexture_normal(vec3 n, Sample x) {
#if HYPERTEXTURE_SOFT_NORMAL_DENSITY
#ifdef DENSITY_SOLID
    if (x.s >= DENSITY_SOLID) return n;
#endif
    return DIST_DENSITY_NORMAL(hypertexture_density, x.p, n);
#else
    return n;
#endif
}
