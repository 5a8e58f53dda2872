#version 450
// IOM intermediate pass (thesis Sect. 3.4.5): after each main pass, a ray is finished when
// its opacity passed the ERT threshold, it ran out of samples, or it hit an iso-surface.
// For a finished ray this pass copies the result into the other ping-pong target (so both
// hold it, whichever the last main pass wrote) and writes depth 0. The main passes test
// depth LESS against geometry at depth > 0, so the early-z test culls finished rays in every
// later main pass; unfinished rays are discarded here and keep the cleared depth 1. Depth is
// cleared once per frame, never between passes.
#include "lib/params.glsl"
#include "lib/iom.glsl"

layout(location = 0) out vec4 out_copy;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 acc = texelFetch(acc_tex, px, 0);
    uint n = ray_samples(texelFetch(ray_tex, px, 0));
    bool done = acc.a > P.ert || (PASS.index + 1u) * PASS.steps >= n;
#if CLASSIFY_ISO
    done = done || acc.a >= 1.0;
#endif
    if (!done) discard;
    out_copy = acc;
    gl_FragDepth = 0.0;
}
