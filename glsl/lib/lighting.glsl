// Blinn-Phong, thesis Eq 3.9: I = Ia + Id Il (N.L) + Il (N.H)^m, the material colour c
// scaling the ambient and diffuse terms, specular white. Twin of reference::blinn_phong.

// The half vector of light l and view v (zero where they cancel).
vec3 half_vector(vec3 l, vec3 v) {
    vec3 hs = l + v;
    return dot(hs, hs) > 1e-24 ? normalize(hs) : vec3(0.0);
}

// (N.L, specular term) for normal n, light l and half vector h.
vec2 blinn_phong_terms_h(vec3 n, vec3 l, vec3 h) {
    float nl = max(dot(n, l), 0.0);
    float nh = max(dot(n, h), 0.0);
    return vec2(nl, nh > 0.0 ? P.specular * pow(nh, P.shininess) : 0.0);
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
