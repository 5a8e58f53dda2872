// STUB (replaced by the noise branch).
#ifndef NOISE_GLSL
#define NOISE_GLSL
float noise3(vec3 p) { return 0.0; }
float noise4(vec4 p) { return 0.0; }
float turbulence3(vec3 p, int octaves) { return 0.0; }
float turbulence4(vec4 p, int octaves) { return 0.0; }
#endif
