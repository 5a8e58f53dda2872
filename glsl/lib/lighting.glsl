// Blinn-Phong, thesis Eq 3.9: I = Ia + Id Il (N.L) + Il (N.H)^m, the material colour c
// scaling the ambient and diffuse terms, specular white. Twin of reference::blinn_phong.

// The half vector of light l and view v (zero where they cancel).
vec3 half_vector(vec3 l, vec3 v) {
    vec3 hs = l + v;
    return dot(hs, hs) > 1e-24 ? normalize(hs) : vec3(0.0);
}

// Fragment specialisation constant 1 (src/render/pipeline.rs): the specular exponent m of
// Eq 3.9 where the renderer compiles it in (a whole number, 1..=1024), else 0 and m is the
// uniform P.shininess.
layout(constant_id = 1) const uint SHININESS_WHOLE = 0u;

// (N.H)^m of Eq 3.9 for nh in [0, 1]. On llvmpipe pow is exp2(m log2 x), two polynomial
// approximations at every lit sample: without them the plain lit march took 0.88x the time,
// the lit rows with ERT and skipping 0.90-0.96x (assets/evidence/where-the-time-goes.md,
// section 12). A whole m known when the pipeline is built is exponentiation by squaring,
// written out bit by bit: every condition is a constant once specialised, so only the
// multiplications m needs remain (five for m = 24), whatever the driver unrolls.
#define SPECULAR_BIT(k) \
    if ((SHININESS_WHOLE & (1u << (k))) != 0u) r *= b; \
    b *= b;
float specular_power(float nh) {
    if (SHININESS_WHOLE == 0u) return nh > 0.0 ? pow(nh, P.shininess) : 0.0;
    float r = 1.0;
    float b = nh;
    SPECULAR_BIT(0) SPECULAR_BIT(1) SPECULAR_BIT(2) SPECULAR_BIT(3) SPECULAR_BIT(4) SPECULAR_BIT(5)
    SPECULAR_BIT(6) SPECULAR_BIT(7) SPECULAR_BIT(8) SPECULAR_BIT(9) SPECULAR_BIT(10)
    return r;
}

// (N.L, specular term) for normal n, light l and half vector h.
vec2 blinn_phong_terms_h(vec3 n, vec3 l, vec3 h) {
    float nl = max(dot(n, l), 0.0);
    float nh = max(dot(n, h), 0.0);
    return vec2(nl, P.specular * specular_power(nh));
}

// (N.L, specular term) for normal n, light l, view v.
vec2 blinn_phong_terms(vec3 n, vec3 l, vec3 v) {
    return blinn_phong_terms_h(n, l, half_vector(l, v));
}

// Eq 3.9 with the half vector precomputed: a ray's view and light are constant, so the ray
// casters hoist it out of the sample loop.
vec3 blinn_phong_h(vec3 c, vec3 n, vec3 l, vec3 h) {
    vec2 t = blinn_phong_terms_h(n, l, h);
    vec3 lc = P.light_color;
    return clamp(c * (P.ambient + P.diffuse * lc * t.x) + lc * t.y, 0.0, 1.0);
}

vec3 blinn_phong(vec3 c, vec3 n, vec3 l, vec3 v) {
    return blinn_phong_h(c, n, l, half_vector(l, v));
}

// Eq 3.9 on an associated colour (c = colour * alpha, as a pre-integrated slab gives): the
// specular term is weighted by the opacity, and the result never exceeds alpha.
vec3 blinn_phong_associated(vec4 c, vec3 n, vec3 l, vec3 v) {
    vec2 t = blinn_phong_terms(n, l, v);
    vec3 lc = P.light_color;
    return clamp(c.rgb * (P.ambient + P.diffuse * lc * t.x) + c.a * lc * t.y, 0.0, c.a);
}
