// Depth cueing (thesis Sect. 2.4): intensity falls off linearly with depth from the image
// plane across the volume's bounding sphere. A `shade` stage; twin of DepthCue in
// src/scene/effects/depth_cue.rs.
vec4 depth_cue_shade(vec4 c, Sample x) {
    float centre = -dot(P.eye, P.forward);
    const float R = 0.8660254037844386;
    float depth = dot(x.p - P.eye, P.forward);
    float f = clamp((depth - (centre - R)) / (2.0 * R), 0.0, 1.0);
    return vec4(c.rgb * (1.0 - E.depth_cue.strength * f), c.a);
}
