// World position to clip space for the camera of src/scene/camera.rs (the twin of
// Frame::ray): orthographic or perspective, y down for Vulkan. Depth is not used; the
// perspective near plane sits at 1e-5 so that geometry just in front of the eye survives.
vec4 project(vec3 p) {
    vec3 rel = p - P.eye;
    float x = dot(rel, P.right) / P.sx;
    float y = -dot(rel, P.up) / P.sy;
    float z = dot(rel, P.forward);
    // Selected without a branch on the uniform, as in lib/ray.glsl (lavapipe recompiles).
    const float NEAR = 1e-5;
    float persp = step(0.5, P.perspective);
    return vec4(x, y, mix(0.5, z - NEAR, persp), mix(1.0, z, persp));
}
