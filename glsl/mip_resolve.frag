#version 450
// The resolve pass of a projection (Eq 2.21) whose running extremum lives in a render
// target rather than a register: OOP's MAX / MIN blend and IOM's ping-pong targets. The
// target holds the extremum in r and coverage in a (1 where the ray took a sample, 0 where
// none did); this pass applies the TF to the extremum (lib/mip.glsl), so the TF colours the
// maximum rather than the blend taking the maximum of colours. RESOLVE_BINDING: where set 1
// holds the target (IOM's accumulation binding 2, OOP's binding 0).
#include "lib/params.glsl"
#include "lib/classify.glsl"
#include "lib/mip.glsl"

layout(set = 1, binding = RESOLVE_BINDING) uniform sampler2D extremum_tex;
layout(location = 0) out vec4 out_color;

void main() {
    vec4 e = texelFetch(extremum_tex, ivec2(gl_FragCoord.xy), 0);
    out_color = e.a > 0.5 ? classify_extremum(e.r) : vec4(0.0);
}
