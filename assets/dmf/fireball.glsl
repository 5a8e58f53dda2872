// The thesis's fireball (Eq 4.12), D(p) (1 + turbulence(p)), written as a user would:
// a hypertexture with dmf = "file", path = "fireball.glsl" and frequency 6, octaves 4,
// offset 0 renders the same as the built-in dmf = "fireball" (tests/user_dmf.rs).
//   d: D(p) after bias and gain; p: object-space position; s: the stored scalar;
//   n: the distance field's unit gradient; t: scene time in seconds.
float dmf(float d, vec3 p, float s, vec3 n, float t) {
    return d * (1.0 + turbulence3(p * 6.0, 4));
}
