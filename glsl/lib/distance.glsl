// Distance-field helpers shared by the effects that segment a field high inside (thesis
// Sect. 4.3 hypertexture, Sect. 5.4 displacement): the stored scalar at a world position,
// its central-difference gradient, and the projection of a point onto a level surface along
// that gradient (one Newton step: Eq 4.9's filament root, Eq 5.21's p' = p - N d). Twin:
// src/reference/distance.rs. Needs lib/params.glsl and lib/volume.glsl.
#ifndef DISTANCE_GLSL
#define DISTANCE_GLSL

// Central-difference step of the field gradient, world units (the twin's GRADIENT_STEP).
const float DIST_GRADIENT_STEP = 1.0 / 512.0;

// The stored scalar at world position p, through the scene's reconstruction filter.
float dist_field(vec3 p) {
    return SCALAR(reconstruct((p - P.box_min) / (P.box_max - P.box_min)));
}

// The field's gradient at p by central differences (scalar per world unit).
vec3 dist_gradient(vec3 p) {
    float h = DIST_GRADIENT_STEP;
    return vec3(dist_field(p + vec3(h, 0, 0)) - dist_field(p - vec3(h, 0, 0)),
                dist_field(p + vec3(0, h, 0)) - dist_field(p - vec3(0, h, 0)),
                dist_field(p + vec3(0, 0, h)) - dist_field(p - vec3(0, 0, h))) / (2.0 * h);
}

// p (stored scalar s) projected along the field's gradient onto the level surface `level`
// (one Newton step on the distance field, the step clamped to one world unit).
vec3 dist_project(vec3 p, float s, float level) {
    vec3 g = dist_gradient(p);
    float m = length(g);
    if (m < 1e-6) return p;
    return p + g / m * clamp((level - s) / m, -1.0, 1.0);
}

// Minus g normalised, or n where g vanishes.
vec3 dist_outward(vec3 g, vec3 n) {
    return length(g) > 1e-9 ? -normalize(g) : n;
}

// The outward normal of an effect's density f(stored scalar, p), high inside: minus its
// central differences at p (step DIST_GRADIENT_STEP), normalised, or n where they vanish.
// A macro, as GLSL passes no functions. Twin: density_normal.
#define DIST_DENSITY_DIFF(f, p, e) (f(dist_field((p) + (e)), (p) + (e)) - f(dist_field((p) - (e)), (p) - (e)))
#define DIST_DENSITY_NORMAL(f, p, n) dist_outward(vec3( \
    DIST_DENSITY_DIFF(f, p, vec3(DIST_GRADIENT_STEP, 0.0, 0.0)), \
    DIST_DENSITY_DIFF(f, p, vec3(0.0, DIST_GRADIENT_STEP, 0.0)), \
    DIST_DENSITY_DIFF(f, p, vec3(0.0, 0.0, DIST_GRADIENT_STEP))), n)
#endif
