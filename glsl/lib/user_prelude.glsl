// What user-written GLSL (a hypertexture's dmf = "file") finds in scope, and what the
// built-in DMFs share: Perlin's improved noise (lib/noise.glsl: noise3, noise4, turbulence3,
// turbulence4; reading the permutation texture generated/user_functions.glsl declares),
// and bias and gain (Eq 2.28, 2.29). Nothing here declares a binding or a uniform.
#ifndef USER_PRELUDE_GLSL
#define USER_PRELUDE_GLSL
#include "lib/noise.glsl"

// Eq 2.28: bias_b(x) = x^(ln b / ln 1/2), x in [0, 1].
float bias(float b, float x) {
    return pow(clamp(x, 0.0, 1.0), log(b) / log(0.5));
}

// Eq 2.29, gain_g built from two bias curves.
float gain(float g, float x) {
    return x < 0.5 ? 0.5 * bias(1.0 - g, 2.0 * x) : 1.0 - 0.5 * bias(1.0 - g, 2.0 - 2.0 * x);
}
#endif
