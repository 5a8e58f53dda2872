// A DMF of one's own: concentric shells through the soft region, wobbled by noise that
// drifts with time, thinned toward the outside by gain. Uses only what it is given and the
// prelude (noise3, turbulence3, bias, gain).
float dmf(float d, vec3 p, float s, vec3 n, float t) {
    float wobble = 0.15 * noise3(p * 9.0 + vec3(0.0, 0.0, 0.8 * t));
    float shells = 0.5 + 0.5 * sin(70.0 * (length(p) + wobble));
    return gain(0.8, d) * shells * shells;
}
