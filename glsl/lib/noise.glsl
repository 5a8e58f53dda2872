// Noise primitives evaluated locally in the fragment shader: thesis Sect. 4.1.2 ("Local
// Evaluation"). noise3 / noise4 are Perlin's improved noise (Eq 4.1; Perlin, "Improving
// Noise", 2002), turbulence3 / turbulence4 are Eq 4.2: sum over i < octaves of
// |noise(2^i p)| / 2^i. The f64 twin is src/noise (perlin3, perlin4, turbulence3,
// turbulence4); both use the same permutation table, gradients and fade, and agree to about
// 1e-5 for |p| < 256.
//
// The thesis had to put the permutation and gradient tables into 1D textures because 2006
// fragment shaders could not index arrays dynamically. Vulkan-era GPUs can, so the table is
// a constant array by default and the gradients are picked with integer bit tests; an
// includer may define NOISE_PERM_SAMPLER to read the table from a 1D texture instead (see
// noise_perm: on lavapipe that compiles far faster).
//
// Float32 hazards and how they are met:
// - The lattice hash is integer arithmetic only (index & 255): no `mod 289` or
//   `fract(sin(x) * 43758.5)`, which break down far from the origin.
// - The cell is floor(p) reduced modulo 256 while still a float (exact for every finite
//   float: integer-valued, scaled by powers of two), then converted: int() never sees a
//   value outside [0, 256), so no conversion overflows at 1e30.
// - Past 2^24 a float32 is an integer and its fractional part is 0; near 1e6 positions are
//   quantised to 1/16. Keep shader coordinates small: the noise has period 256 in every
//   axis, so the CPU reduces offsets modulo 256 (src/noise: reduce_offset) before upload.
// - Non-finite input gives 0 (no NaN); turbulence stops after NOISE_MAX_OCTAVES octaves.
//
// Pure functions, no bindings: include into any stage.
#ifndef NOISE_GLSL
#define NOISE_GLSL

// Ken Perlin's standard permutation of 0..255 (src/noise/lattice.rs PERMUTATION; the
// test tests/noise_glsl.rs checks the two agree). Indexed with & 255, which is the
// reference's doubled table.
const int NOISE_PERM[256] = int[256](
    151, 160, 137, 91, 90, 15, 131, 13, 201, 95, 96, 53, 194, 233, 7, 225,
    140, 36, 103, 30, 69, 142, 8, 99, 37, 240, 21, 10, 23, 190, 6, 148,
    247, 120, 234, 75, 0, 26, 197, 62, 94, 252, 219, 203, 117, 35, 11, 32,
    57, 177, 33, 88, 237, 149, 56, 87, 174, 20, 125, 136, 171, 168, 68, 175,
    74, 165, 71, 134, 139, 48, 27, 166, 77, 146, 158, 231, 83, 111, 229, 122,
    60, 211, 133, 230, 220, 105, 92, 41, 55, 46, 245, 40, 244, 102, 143, 54,
    65, 25, 63, 161, 1, 216, 80, 73, 209, 76, 132, 187, 208, 89, 18, 169,
    200, 196, 135, 130, 116, 188, 159, 86, 164, 100, 109, 198, 173, 186, 3, 64,
    52, 217, 226, 250, 124, 123, 5, 202, 38, 147, 118, 126, 255, 82, 85, 212,
    207, 206, 59, 227, 47, 16, 58, 17, 182, 189, 28, 42, 223, 183, 170, 213,
    119, 248, 152, 2, 44, 154, 163, 70, 221, 153, 101, 155, 167, 43, 172, 9,
    129, 22, 39, 253, 19, 98, 108, 110, 79, 113, 224, 232, 178, 185, 112, 104,
    218, 246, 97, 228, 251, 34, 242, 193, 238, 210, 144, 12, 191, 179, 162, 241,
    81, 51, 145, 235, 249, 14, 239, 107, 49, 192, 214, 31, 181, 199, 106, 157,
    184, 84, 204, 176, 115, 121, 50, 45, 127, 4, 150, 254, 138, 236, 205, 93,
    222, 114, 67, 29, 24, 72, 243, 141, 128, 195, 78, 66, 215, 61, 156, 180
);

// Scale of noise4 so its range is about [-1, 1] (src/noise/perlin.rs NOISE4_SCALE).
const float NOISE4_SCALE = 0.75;
// Octaves past this add below 2^-64 (src/noise/turbulence.rs MAX_OCTAVES).
const int NOISE_MAX_OCTAVES = 64;

// With NOISE_PERM_SAMPLER defined (a 256-texel 1D texture of the same table, nearest
// filtered), the table is read from it as the thesis does: lavapipe's LLVM takes minutes
// to compile the dynamically indexed constant array of several turbulence octaves, and a
// texture fetch compiles in a moment.
int noise_perm(int i) {
#ifdef NOISE_PERM_SAMPLER
    return int(texelFetch(NOISE_PERM_SAMPLER, i & 255, 0).r);
#else
    return NOISE_PERM[i & 255];
#endif
}

// 6t^5 - 15t^4 + 10t^3: zero first and second derivatives at the lattice.
vec3 noise_fade(vec3 t) {
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}
vec4 noise_fade(vec4 t) {
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

// Cell index modulo 256 of the integer-valued floor(p), exact for any finite float.
ivec3 noise_cell(vec3 fl) {
    return ivec3(fl - 256.0 * floor(fl * (1.0 / 256.0))) & 255;
}
ivec4 noise_cell(vec4 fl) {
    return ivec4(fl - 256.0 * floor(fl * (1.0 / 256.0))) & 255;
}

// hash & 15 picks one of the 12 cube-edge directions (four repeated), dotted with the
// offset f from the corner (Perlin 2002).
float noise_grad3(int hash, vec3 f) {
    int h = hash & 15;
    float u = h < 8 ? f.x : f.y;
    float v = h < 4 ? f.y : ((h == 12 || h == 14) ? f.x : f.z);
    return ((h & 1) == 0 ? u : -u) + ((h & 2) == 0 ? v : -v);
}

// hash & 31 picks one of the 32 tesseract-edge directions: bits 3-4 name the zero axis
// (x, y, z, w), bits 2, 1, 0 the signs of the other three in order.
float noise_grad4(int hash, vec4 f) {
    int h = hash & 31;
    int zero = h >> 3;
    vec3 a = zero == 0 ? f.yzw : (zero == 1 ? f.xzw : (zero == 2 ? f.xyw : f.xyz));
    return ((h & 4) == 0 ? a.x : -a.x) + ((h & 2) == 0 ? a.y : -a.y) + ((h & 1) == 0 ? a.z : -a.z);
}

// Eq 4.1 in 3D: improved noise, about [-1, 1], 0 at lattice points, period 256.
float noise3(vec3 p) {
    if (any(isinf(p)) || any(isnan(p))) {
        return 0.0;
    }
    vec3 fl = floor(p);
    vec3 f = p - fl;
    ivec3 c = noise_cell(fl);
    vec3 u = noise_fade(f);
    int A = noise_perm(c.x) + c.y;
    int AA = noise_perm(A) + c.z;
    int AB = noise_perm(A + 1) + c.z;
    int B = noise_perm(c.x + 1) + c.y;
    int BA = noise_perm(B) + c.z;
    int BB = noise_perm(B + 1) + c.z;
    float x0 = mix(mix(noise_grad3(noise_perm(AA), f),
                       noise_grad3(noise_perm(BA), f - vec3(1.0, 0.0, 0.0)), u.x),
                   mix(noise_grad3(noise_perm(AB), f - vec3(0.0, 1.0, 0.0)),
                       noise_grad3(noise_perm(BB), f - vec3(1.0, 1.0, 0.0)), u.x), u.y);
    float x1 = mix(mix(noise_grad3(noise_perm(AA + 1), f - vec3(0.0, 0.0, 1.0)),
                       noise_grad3(noise_perm(BA + 1), f - vec3(1.0, 0.0, 1.0)), u.x),
                   mix(noise_grad3(noise_perm(AB + 1), f - vec3(0.0, 1.0, 1.0)),
                       noise_grad3(noise_perm(BB + 1), f - vec3(1.0, 1.0, 1.0)), u.x), u.y);
    return mix(x0, x1, u.z);
}

// Eq 4.1 in 4D (w is time for animation): about [-1, 1], 0 at lattice points, period 256.
// Corner n has offsets (n & 1, n >> 1 & 1, n >> 2 & 1, n >> 3) and hash
// P[P[P[P[X+dx] + Y+dy] + Z+dz] + W+dw], shared level by level (30 table reads).
float noise4(vec4 p) {
    if (any(isinf(p)) || any(isnan(p))) {
        return 0.0;
    }
    vec4 fl = floor(p);
    vec4 f = p - fl;
    ivec4 c = noise_cell(fl);
    int hx[2];
    for (int n = 0; n < 2; ++n) {
        hx[n] = noise_perm(c.x + n);
    }
    int hy[4];
    for (int n = 0; n < 4; ++n) {
        hy[n] = noise_perm(hx[n & 1] + c.y + (n >> 1));
    }
    int hz[8];
    for (int n = 0; n < 8; ++n) {
        hz[n] = noise_perm(hy[n & 3] + c.z + (n >> 2));
    }
    float g[16];
    for (int n = 0; n < 16; ++n) {
        vec4 d = vec4(float(n & 1), float((n >> 1) & 1), float((n >> 2) & 1), float(n >> 3));
        g[n] = noise_grad4(noise_perm(hz[n & 7] + c.w + (n >> 3)), f - d);
    }
    vec4 u = noise_fade(f);
    for (int k = 0; k < 8; ++k) {
        g[k] = mix(g[2 * k], g[2 * k + 1], u.x);
    }
    for (int k = 0; k < 4; ++k) {
        g[k] = mix(g[2 * k], g[2 * k + 1], u.y);
    }
    for (int k = 0; k < 2; ++k) {
        g[k] = mix(g[2 * k], g[2 * k + 1], u.z);
    }
    return NOISE4_SCALE * mix(g[0], g[1], u.w);
}

// Eq 4.2: sum over i < octaves of |noise3(2^i p)| / 2^i (scaling by 2^i is exact).
float turbulence3(vec3 p, int octaves) {
    float sum = 0.0;
    float scale = 1.0;
    int n = clamp(octaves, 0, NOISE_MAX_OCTAVES);
    for (int i = 0; i < n; ++i) {
        sum += abs(noise3(p * scale)) / scale;
        scale *= 2.0;
    }
    return sum;
}

// Eq 4.2 over noise4 (all four axes, time included, are scaled).
float turbulence4(vec4 p, int octaves) {
    float sum = 0.0;
    float scale = 1.0;
    int n = clamp(octaves, 0, NOISE_MAX_OCTAVES);
    for (int i = 0; i < n; ++i) {
        sum += abs(noise4(p * scale)) / scale;
        scale *= 2.0;
    }
    return sum;
}

// A pre-computed block (thesis Sect. 4.1.1, src/noise/block.rs) covering `cells` lattice
// units per axis, p in lattice units: one fetch. Sample it with LINEAR filtering and
// MIRRORED_REPEAT addressing (src/noise/sample.rs sample_block is the f64 twin).
vec4 block_fetch(sampler3D s, vec3 p, float cells) {
    return texture(s, p / cells);
}

// Four-octave turbulence (Eq 4.2) from one texel of an Octaves4 block, whose channel c holds
// noise(2^c p): sum |ch_c| / 2^c (src/noise/block.rs octaves4_turbulence).
float octaves4_turbulence(vec4 texel) {
    return dot(abs(texel), vec4(1.0, 0.5, 0.25, 0.125));
}

#endif // NOISE_GLSL
