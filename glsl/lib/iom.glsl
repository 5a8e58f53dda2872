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
