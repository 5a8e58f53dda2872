// IOM's per-pixel ray state (set 1) and pass constants (thesis Sect. 3.4.5).
layout(set = 1, binding = 0) uniform sampler2D entry_tex;  // xyz: entry point; w: 1 where a front face was drawn
layout(set = 1, binding = 1) uniform sampler2D ray_tex;    // xyz: direction * step (Eq 3.10); w: ray length
layout(set = 1, binding = 2) uniform sampler2D acc_tex;    // the accumulation the previous pass wrote
layout(push_constant) uniform Pass {
    uint index;  // main pass number
    uint steps;  // samples per main pass (m)
} PASS;

// Samples along the ray: entry + i * step for i < n, as IOS and the reference count them;
// none where jittering moved the start past the exit (a negative length).
uint ray_samples(vec4 ray) {
    return ray.a < 0.0 ? 0u : min(uint(floor(ray.a / P.step)) + 1u, P.max_samples);
}

// The pixel's sample grid in volume texture coordinates: sample i lies at tc0 + i * dtc.
// Jittering: the set-up pass shortened the ray by the pixel's fraction of a step, the start
// moves by it here. The main and the intermediate passes both call this, so the samples the
// intermediate pass tests for empty space are the very ones the main pass would take. Needs
// lib/ray.glsl (pixel_jitter).
void iom_sample_grid(vec4 entry, vec4 ray, uvec2 px, out vec3 tc0, out vec3 dtc) {
    vec3 e = (entry.w > 0.5 ? entry.xyz : P.eye) + ray.xyz * (P.jitter * pixel_jitter(px));
    vec3 ext = P.box_max - P.box_min;
    tc0 = (e - P.box_min) / ext;
    dtc = ray.xyz / ext;
}
