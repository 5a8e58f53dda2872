#version 450
// IOM ray set-up (thesis Fig 3.32, Eq 3.10).
//   ENTRY: pass 1, the box's front faces: the entry point of every ray.
//   EXIT:  pass 2, the back faces: reads the entry point and writes the ray direction times
//          the step, and the ray length. Where no front face was drawn (a perspective eye
//          inside the box) the ray starts at the eye. Jittering (accel.jitter) starts the
//          ray a hashed fraction of a step in, as IOS does: the length loses it here, the
//          main pass moves the entry point by it.
#include "lib/params.glsl"
#include "lib/ray.glsl"

layout(location = 0) in vec3 v_world;
layout(location = 0) out vec4 out_value;

#if EXIT
layout(set = 1, binding = 0) uniform sampler2D entry_tex;
#endif

void main() {
#if ENTRY
    out_value = vec4(v_world, 1.0);
#elif EXIT
    vec4 entry = texelFetch(entry_tex, ivec2(gl_FragCoord.xy), 0);
    vec3 f = entry.w > 0.5 ? entry.xyz : P.eye;
    vec3 b = v_world;
    float len = length(b - f);
    // dir(f, b, s) = (b - f) s for a unit direction; length(f, b) = |b - f|.
    vec3 dir = len > 0.0 ? (b - f) / len : P.forward;
    out_value = vec4(dir * P.step, len - P.jitter * pixel_jitter(uvec2(gl_FragCoord.xy)) * P.step);
#else
#error "iom_setup.frag needs ENTRY or EXIT"
#endif
}
