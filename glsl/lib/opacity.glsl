// Opacity correction, thesis Eq 2.20, alpha' = 1 - (1 - alpha)^(dt/ds), evaluated as
// -expm1(r * log1p(-alpha)) with short series where the plain formula loses its digits.
// Twin of src/classify/opacity.rs.

// log(1 - a) for a in (0, 1).
float log1m(float a) {
    if (a < 1e-3) return -a * (1.0 + a * (0.5 + a * (1.0 / 3.0 + a * 0.25)));
    return log(1.0 - a);
}

// 1 - exp(y) for y <= 0.
float one_minus_exp(float y) {
    if (y > -1e-3) return -y * (1.0 + y * (0.5 + y * (1.0 / 6.0 + y / 24.0)));
    return 1.0 - exp(y);
}

// Specialisation constant 0, set by the builders (src/render/pipeline.rs PipelineDesc): the
// step equals the reference step, dt/ds = 1, where Eq 2.20 is the identity; the driver then
// compiles the correction out instead of evaluating log and exp for every sample.
layout(constant_id = 0) const bool OPACITY_IDENTITY = false;

float correct_opacity(float a, float r) {
    if (OPACITY_IDENTITY) return clamp(a, 0.0, 1.0);
    if (!(a > 0.0) || !(r > 0.0)) return 0.0;
    if (a >= 1.0) return 1.0;
    return clamp(one_minus_exp(r * log1m(a)), 0.0, 1.0);
}
