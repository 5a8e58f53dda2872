// Volume texture access. Layout (src/volume/texture.rs): with VOLUME_GRADIENT the thesis
// layout, gradient normal in RGB and scalar in A; without it a single-channel scalar.
// VOLUME_REMAPPED: the normal was stored as n * 0.5 + 0.5 in a UNORM texture.
// RECONSTRUCTION (thesis Sect. 2.2; absent: trilinear) picks the filter of `reconstruct`,
// every volume read of every technique; GRADIENT_ON_THE_FLY computes the gradient from it
// where a sample is lit, with no gradient stored (Sect. 2.4.1); GRADIENT_SEPARATE reads a
// stored gradient from its own texture where a sample is lit, the volume texture holding the
// scalar alone (gradient_storage = "separate": fewer channels fetched per sample). Twin:
// src/volume/filter.rs and the reference's `Setup::scalar` / `Setup::gradient`.
layout(set = 0, binding = B_VOLUME) uniform sampler3D volume_tex;

// VOLUME_AXES_ZYX (volume_layout, src/volume/texture.rs Axes): the texture holds voxel
// (x, y, z) at texel (z, y, x), so that a ray marching along z walks along texel rows.
// VTC maps a volume coordinate, index or size to the texture's and back (its own inverse);
// every read below goes through it, so callers speak volume coordinates only.
#if VOLUME_AXES_ZYX
#define VTC(c) ((c).zyx)
#else
#define VTC(c) (c)
#endif
#if GRADIENT_SEPARATE
layout(set = 0, binding = B_GRADIENT) uniform sampler3D gradient_tex;  // rgb: the normal (remapped in UNORM)
#endif

#define RECON_NEAREST 0
#define RECON_TRILINEAR 1
#define RECON_TRICUBIC 2
#define RECON_BSPLINE 3
#ifndef RECONSTRUCTION
#define RECONSTRUCTION RECON_TRILINEAR
#endif

#if RECONSTRUCTION == RECON_TRICUBIC
// Mitchell-Netravali's BC-spline kernel k_{B,C}(t) (Eq 2.5), CUBIC_B and CUBIC_C compile-time
// constants. The thesis prints the inner |t|^2 coefficient as (18 + 12B + 6C); [MN88]'s
// (-18 + 12B + 6C) is meant (the kernel is continuous only with it).
float mn_kernel(float t) {
    float x = abs(t);
    const float B = CUBIC_B;
    const float C = CUBIC_C;
    float k = x < 1.0 ? ((12.0 - 9.0 * B - 6.0 * C) * x + (-18.0 + 12.0 * B + 6.0 * C)) * x * x + (6.0 - 2.0 * B)
            : x < 2.0 ? (((-B - 6.0 * C) * x + (6.0 * B + 30.0 * C)) * x + (-12.0 * B - 48.0 * C)) * x + (8.0 * B + 24.0 * C)
                      : 0.0;
    return k / 6.0;
}
#endif

// The texel at texture coordinate tc through the scene's reconstruction filter, every
// channel alike (a stored gradient is filtered with the scalar), clamp-to-edge addressing.
vec4 reconstruct(vec3 tc_volume) {
    // From here on, the texture's own coordinates (VTC).
    vec3 tc = VTC(tc_volume);
#if RECONSTRUCTION == RECON_NEAREST
    // Eq 2.3: the nearest voxel, V(floor(x + 0.5)) in voxel coordinates x = tc n - 0.5.
    ivec3 n = textureSize(volume_tex, 0);
    return texelFetch(volume_tex, clamp(ivec3(floor(tc * vec3(n))), ivec3(0), n - 1), 0);
#elif RECONSTRUCTION == RECON_TRICUBIC
    // Eq 2.5's 64-voxel sum, the voxels clamped to the edge.
    ivec3 n = textureSize(volume_tex, 0);
    vec3 u = tc * vec3(n) - 0.5;
    vec3 i = floor(u);
    vec3 f = u - i;
    ivec3 base = ivec3(i) - 1;
    float wx[4], wy[4], wz[4];
    for (int l = 0; l < 4; ++l) {
        wx[l] = mn_kernel(float(l - 1) - f.x);
        wy[l] = mn_kernel(float(l - 1) - f.y);
        wz[l] = mn_kernel(float(l - 1) - f.z);
    }
    vec4 acc = vec4(0.0);
    for (int z = 0; z < 4; ++z) {
        for (int y = 0; y < 4; ++y) {
            vec4 row = vec4(0.0);
            for (int x = 0; x < 4; ++x) {
                row += wx[x] * texelFetch(volume_tex, clamp(base + ivec3(x, y, z), ivec3(0), n - 1), 0);
            }
            acc += wy[y] * wz[z] * row;
        }
    }
    return acc;
#elif RECONSTRUCTION == RECON_BSPLINE
    // The cubic B-spline (Eq 2.5, B = 1, C = 0) from eight trilinear fetches (Sigg and
    // Hadwiger, GPU Gems 2 ch. 20): its weights are non-negative, so each pair of taps is one
    // linear fetch placed between them at w_{l+1} / (w_l + w_{l+1}). The sampler's
    // clamp-to-edge clamps the voxels as the 64-tap sum does.
    vec3 n = vec3(textureSize(volume_tex, 0));
    vec3 u = tc * n - 0.5;
    vec3 i = floor(u);
    vec3 f = u - i;
    vec3 g = 1.0 - f;
    vec3 w0 = g * g * g / 6.0;
    vec3 w1 = (4.0 - 6.0 * f * f + 3.0 * f * f * f) / 6.0;
    vec3 w3 = f * f * f / 6.0;
    vec3 w2 = 1.0 - w0 - w1 - w3;
    vec3 s0 = w0 + w1;
    vec3 s1 = w2 + w3;
    // Texture coordinates of the two linear fetches per axis (voxel centres at (k + 0.5) / n).
    vec3 t0 = (i - 1.0 + w1 / s0 + 0.5) / n;
    vec3 t1 = (i + 1.0 + w3 / s1 + 0.5) / n;
    vec4 z0 = s0.y * (s0.x * texture(volume_tex, vec3(t0.x, t0.y, t0.z)) + s1.x * texture(volume_tex, vec3(t1.x, t0.y, t0.z)))
            + s1.y * (s0.x * texture(volume_tex, vec3(t0.x, t1.y, t0.z)) + s1.x * texture(volume_tex, vec3(t1.x, t1.y, t0.z)));
    vec4 z1 = s0.y * (s0.x * texture(volume_tex, vec3(t0.x, t0.y, t1.z)) + s1.x * texture(volume_tex, vec3(t1.x, t0.y, t1.z)))
            + s1.y * (s0.x * texture(volume_tex, vec3(t0.x, t1.y, t1.z)) + s1.x * texture(volume_tex, vec3(t1.x, t1.y, t1.z)));
    return s0.z * z0 + s1.z * z1;
#else
    // Eq 2.4: the sampler's trilinear filter.
    return texture(volume_tex, tc);
#endif
}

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

#if GRADIENT_ON_THE_FLY
// The gradient of the reconstruction at tc, normalised (Eq 2.11) or zero where it vanishes:
// central differences (Eq 2.9) one voxel either side on each axis, in world units (so
// anisotropic spacing is honoured). Costs six reconstructions; computed only where a sample
// is lit (the hit, for iso-surfaces).
vec3 gradient_on_the_fly(vec3 tc) {
    vec3 n = vec3(VTC(textureSize(volume_tex, 0)));
    vec3 h = 1.0 / n;
#if RECONSTRUCTION == RECON_NEAREST
    // Nearest is piecewise constant: one voxel either side is the neighbouring voxel, taken by
    // index. (tc +- h) n would land exactly on a cell boundary wherever tc does, as the first
    // sample of every ray on the box face does, and float rounding would pick the voxel.
    ivec3 m = VTC(textureSize(volume_tex, 0));
    ivec3 i = clamp(ivec3(floor(tc * n)), ivec3(0), m - 1);
#define NEAREST_AT(o) SCALAR(texelFetch(volume_tex, VTC(clamp(i + (o), ivec3(0), m - 1)), 0))
    vec3 d = vec3(NEAREST_AT(ivec3(1, 0, 0)) - NEAREST_AT(ivec3(-1, 0, 0)),
                  NEAREST_AT(ivec3(0, 1, 0)) - NEAREST_AT(ivec3(0, -1, 0)),
                  NEAREST_AT(ivec3(0, 0, 1)) - NEAREST_AT(ivec3(0, 0, -1)));
#undef NEAREST_AT
#else
    vec3 d = vec3(SCALAR(reconstruct(tc + vec3(h.x, 0.0, 0.0))) - SCALAR(reconstruct(tc - vec3(h.x, 0.0, 0.0))),
                  SCALAR(reconstruct(tc + vec3(0.0, h.y, 0.0))) - SCALAR(reconstruct(tc - vec3(0.0, h.y, 0.0))),
                  SCALAR(reconstruct(tc + vec3(0.0, 0.0, h.z))) - SCALAR(reconstruct(tc - vec3(0.0, 0.0, h.z))));
#endif
    vec3 g = d / (2.0 * (P.box_max - P.box_min) * h);
    float len = length(g);
    return len < 1e-4 ? vec3(0.0) : g / len;
}
#endif

// The gradient of the sample texel v read at tc: as stored (interpolated), or computed on
// the fly from the reconstruction; zero where the scene has none.
vec3 texel_gradient(vec4 v, vec3 tc) {
#if GRADIENT_ON_THE_FLY
    return gradient_on_the_fly(tc);
#elif GRADIENT_SEPARATE && GRADIENT_REMAPPED
    return texture(gradient_tex, VTC(tc)).rgb * 2.0 - 1.0;
#elif GRADIENT_SEPARATE
    return texture(gradient_tex, VTC(tc)).rgb;
#else
    return stored_gradient(v);
#endif
}

#if VOLUME_GRADIENT || GRADIENT_ON_THE_FLY || GRADIENT_SEPARATE
// Outward surface normal from a fetched texel: minus the interpolated gradient normal
// (the thesis's `voxel.xyz * 2.0 - 1.0`), or the view vector where the gradient vanishes,
// so that flat regions never normalise a zero vector.
// `side` -1 flips the normal for back faces (thesis Sect. 3.3.3: "back face rendering must
// firstly reverse the gradient"); the zero-gradient fallback is the view vector either way.
// `tc` is where the texel was read (on-the-fly gradients are computed there).
vec3 oriented_normal(vec4 texel, vec3 tc, vec3 view, float side) {
    vec3 g = texel_gradient(texel, tc);
    float len = length(g);
    return len < P.normal_epsilon ? view : -side * g / len;
}

vec3 surface_normal(vec4 texel, vec3 tc, vec3 view) {
    return oriented_normal(texel, tc, view, 1.0);
}
#endif
