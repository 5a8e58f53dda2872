// Camera rays and bounding-box entry/exit, the twins of Frame::ray and intersect_box in
// src/scene/camera.rs.

// Ray through the pixel centre at gl_FragCoord.xy (which already carries the +0.5).
// Perspective or orthographic is selected arithmetically (mix with 0 or 1 is exact), not
// by a branch on the uniform: lavapipe (Mesa 22.3) recompiled a fragment shader with such a
// branch at every submission and kept every copy, 0.75 MB a frame (issue 19).
void camera_ray(vec2 frag, vec2 viewport, out vec3 origin, out vec3 dir) {
    vec2 ndc = vec2(frag.x / viewport.x * 2.0 - 1.0, 1.0 - frag.y / viewport.y * 2.0);
    float persp = step(0.5, P.perspective);
    vec3 offset = P.right * (ndc.x * P.sx) + P.up * (ndc.y * P.sy);
    origin = P.eye + offset * (1.0 - persp);
    dir = mix(P.forward, normalize(P.forward + offset), persp);
}

// Slab test. Returns (t_near, t_far); a miss has t_near >= t_far. An axis the ray runs
// parallel to never divides: it misses when the origin is outside that slab.
vec2 intersect_box(vec3 o, vec3 d, vec3 bmin, vec3 bmax) {
    float t0 = -3.0e38;
    float t1 = 3.0e38;
    for (int a = 0; a < 3; ++a) {
        if (abs(d[a]) < 1e-12) {
            if (o[a] < bmin[a] || o[a] > bmax[a]) return vec2(1.0, 0.0);
            continue;
        }
        float inv = 1.0 / d[a];
        float ta = (bmin[a] - o[a]) * inv;
        float tb = (bmax[a] - o[a]) * inv;
        t0 = max(t0, min(ta, tb));
        t1 = min(t1, max(ta, tb));
    }
    return vec2(t0, t1);
}

// Jittering (accel.jitter, thesis Sect. 3.3.3's sampling artefacts): the fraction of a step,
// in [0, 1), by which pixel (x, y) starts its ray, from a PCG hash of the pixel (24 bits, so
// float32 holds it exactly). Twin: pixel_jitter in src/scene/camera.rs.
float pixel_jitter(uvec2 px) {
    uint state = (px.x + 65536u * px.y) * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return float(((word >> 22u) ^ word) >> 8u) / 16777216.0;
}
