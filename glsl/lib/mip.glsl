// Maximum (minimum) intensity projection, thesis Eq 2.21: d_{i+1} = max(d_i, d_s) over a
// ray's samples (MIP_MIN: min, the minimum intensity projection). Nothing is composited:
// the TF colours the extremum once, after the march. That is the TF of the maximum, not the
// maximum of the TF's colours: the two agree only where the TF is monotone in every channel.
// What OOP, IOM and IOS share; each keeps only how it carries the running extremum (IOS in
// a register, IOM in its ping-pong targets, OOP in a MAX / MIN blend). Twin: `Projection`
// in src/reference/mod.rs. Needs lib/classify.glsl (the TF).
#ifndef MIP_MIN
#define MIP_MIN 0
#endif

// Eq 2.21: the running extremum d after the sample scalar s.
float extremum(float d, float s) {
#if MIP_MIN
    return min(d, s);
#else
    return max(d, s);
#endif
}

// The pixel: the TF at the extremum d as an associated colour (Eq 2.17), with the TF's own
// alpha as the pixel's opacity (as VTK's MIP blend does), not opacity-corrected (Eq 2.20
// scales a sample's opacity by its share of the ray; a projection has one sample).
vec4 classify_extremum(float d) {
    vec4 c = tf_lookup(d);
    return vec4(c.rgb * c.a, c.a);
}
