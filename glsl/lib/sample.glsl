// The per-sample pipeline every technique shares (thesis chapters 4 and 5: the volume
// texturing pipeline): position -> fetch -> density -> classification -> albedo -> normal
// -> lighting (Eq 3.9) -> shade. OOP, IOM and IOS call these and keep only their marching
// and compositing; each hook stage is placed once, here, and is compiled in only where a
// scene's effect provides it (lib/effect_hook.glsl). Twin: src/reference/mod.rs, stage for
// stage. Needs lib/params.glsl, lib/volume.glsl and lib/classify.glsl.

// What an effect stage sees of a sample (src/scene/effects SampleCtx).
struct Sample {
    vec3 p;   // object-space position (world units of the volume box)
    vec3 tc;  // volume texture coordinate
    float s;  // scalar after the density stage
    vec3 g;   // interpolated stored gradient, or on the fly (zero without gradients)
    vec3 v;   // toward the viewer
    vec3 l;   // toward the light
};

#include "lib/tangent.glsl"
#include "lib/effect_hook.glsl"

#define SURFACE_LIT (LIGHTING || CLASSIFY_ISO || CLASSIFY_MULTI_ISO)

vec3 box_extent() {
    return P.box_max - P.box_min;
}

// Object-space position of a volume texture coordinate.
vec3 world_of(vec3 tc) {
    return P.box_min + tc * box_extent();
}

// One volume sample at texture coordinate tc: the position stage moves where it is
// fetched, the density stage changes the scalar the classification then sees (written
// back into the texel's scalar channel, so SCALAR() reads it everywhere).
// Where the volume is read for the sample at tc: moved by the position stage.
vec3 read_coord(vec3 tc) {
#if HAS_STAGE_POSITION
    return (effect_position(world_of(tc)) - P.box_min) / box_extent();
#else
    return tc;
#endif
}

// The read goes through the scene's reconstruction filter (lib/volume.glsl `reconstruct`).
vec4 fetch(vec3 tc) {
    vec4 v = reconstruct(read_coord(tc));
#if HAS_STAGE_DENSITY
    SET_SCALAR(v, effect_density(SCALAR(v), world_of(tc)));
#endif
    return v;
}

Sample make_sample(vec4 v, vec3 tc, vec3 view) {
    Sample x;
    x.p = world_of(tc);
    x.tc = tc;
    x.s = SCALAR(v);
    x.g = texel_gradient(v, read_coord(tc));
    x.v = view;
    x.l = P.light_dir;
    return x;
}

#if SURFACE_LIT
#define SURFACE_LIT_B true
#else
#define SURFACE_LIT_B false
#endif

// The surface stages for colour c (non-associated RGBA) of the sample texel v at tc:
// albedo, the normal (`side` -1 on a back face) and its stage, Blinn-Phong with the half
// vector h where `lit` (a compile-time constant at every call), shade.
vec4 surface_stages(vec4 c, vec4 v, vec3 tc, vec3 view, vec3 h, float side, bool lit) {
#if HAS_SURFACE_STAGE
    Sample x = make_sample(v, tc, view);
#endif
#if HAS_STAGE_ALBEDO
    c = effect_albedo(c, x);
#endif
#if SURFACE_LIT || defined(DENSITY_SOLID)
    if (lit) {
        vec3 n = oriented_normal(v, read_coord(tc), view, side);
#if HAS_STAGE_NORMAL
        n = effect_normal(n, x);
#endif
        c.rgb = blinn_phong_h(c.rgb, n, P.light_dir, h);
    }
#endif
#if HAS_STAGE_SHADE
    c = effect_shade(c, x);
#endif
    return c;
}

// The surface stages, lit where the classification lights.
vec4 surface_color(vec4 c, vec4 v, vec3 tc, vec3 view, vec3 h, float side) {
    return surface_stages(c, v, tc, view, h, side, SURFACE_LIT_B);
}

#ifdef DENSITY_SOLID
// An effect's solid interior (hypertexture's mixed mode, thesis Sect. 4.3.5, Figs 4.16,
// 4.18, 4.20, 4.22): its density stage returns DENSITY_SOLID + the stored scalar at or inside
// the surface SOLID_LEVEL; the library draws it as an opaque iso-surface in SOLID_COLOR,
// lit with the stored gradient whatever the classification lights.
bool is_solid(vec4 v) {
    return SCALAR(v) >= DENSITY_SOLID;
}

vec4 solid_sample(vec4 v, vec3 tc, vec3 view, vec3 h) {
    return vec4(surface_stages(vec4(SOLID_COLOR, 1.0), v, tc, view, h, 1.0, true).rgb, 1.0);
}
#endif

#if CLASSIFY_POST
// Post-classification of one sample (Fig 3.39): the TF, opacity correction (Eq 2.20), then
// the surface stages. Non-associated RGB with the corrected opacity; alpha 0 where the TF
// is transparent.
vec4 classify_sample(vec4 v, vec3 tc, vec3 view, vec3 h) {
#ifdef DENSITY_SOLID
    if (is_solid(v)) return solid_sample(v, tc, view, h);
#endif
    vec4 c = tf_lookup(SCALAR(v));
    c.a = correct_opacity(c.a, P.opacity_ratio);
    if (c.a <= 0.0) return vec4(0.0);
    return surface_color(c, v, tc, view, h, 1.0);
}
#endif

#if CLASSIFY_ISO
bool iso_hit(vec4 v) {
    return SCALAR(v) >= P.iso;
}

// A first-hit iso-surface sample (Fig 3.41, deferred shading): opaque, lit.
vec4 shade_iso(vec4 v, vec3 tc, vec3 view) {
    return surface_color(vec4(P.iso_color, 1.0), v, tc, view, half_vector(P.light_dir, view), 1.0);
}
#endif

#if CLASSIFY_PRE
// A pre-integrated slab (Fig 3.40) from texel vf at tcf to vb at tcb: its associated colour.
// Lit with the gradient blended at the slab centre; the surface stages see the slab's
// colour divided by its opacity there, and the result is associated again.
vec4 classify_slab(vec4 vf, vec4 vb, vec3 tcf, vec3 tcb, vec3 view) {
#ifdef DENSITY_SOLID
    // A slab that reaches the solid shows its surface, placed by Eq 3.7 on the stored
    // scalars (the front's is fetched again: the density stage replaced it), and not the
    // soft region, so that the two do not overlap (Sect. 4.3.4, the slab iso-surface method).
    if (is_solid(vf) || is_solid(vb)) {
        float w = 0.0;
        if (!is_solid(vf)) {
            float sf = SCALAR(reconstruct(tcf));
            float sb = SCALAR(vb) - DENSITY_SOLID;
            w = sb > sf ? clamp((SOLID_LEVEL - sf) / (sb - sf), 0.0, 1.0) : 1.0;
        }
        return solid_sample(mix(vf, vb, w), mix(tcf, tcb, w), view, half_vector(P.light_dir, view));
    }
#endif
    vec4 c = texture(preint_tex, preint_uv(SCALAR(vf), SCALAR(vb)));
    if (c.a <= 0.0) return vec4(0.0);
#if PREINT_WEIGHTED
    // Lum et al.'s lit pre-integration (Sect. 3.3.3): each end of the slab lit with its own
    // gradient (and its own surface stages), weighted by the back's share w of the slab's
    // opacity, instead of one lighting at the centre with the blended gradient.
    float w = texture(preint_weight_tex, preint_uv(SCALAR(vf), SCALAR(vb))).r;
    vec4 u0 = vec4(c.rgb / c.a, c.a);
    vec3 h = half_vector(P.light_dir, view);
    vec4 u = mix(surface_color(u0, vf, tcf, view, h, 1.0), surface_color(u0, vb, tcb, view, h, 1.0), w);
    return vec4(u.rgb * u.a, u.a);
#elif HAS_SURFACE_STAGE
    vec4 u = surface_color(vec4(c.rgb / c.a, c.a), mix(vf, vb, 0.5), 0.5 * (tcf + tcb), view,
                           half_vector(P.light_dir, view), 1.0);
    return vec4(u.rgb * u.a, u.a);
#else
#if LIGHTING
    c.rgb = blinn_phong_associated(c, surface_normal(mix(vf, vb, 0.5), read_coord(0.5 * (tcf + tcb)), view), P.light_dir, view);
#endif
    return c;
#endif
}
#endif

#if CLASSIFY_MULTI_ISO
// The iso-surface crossed in a slab (Fig 3.42): Eq 3.7 with the exact iso-value places the
// hit at weight w between the slab's samples; its face colour (front going up in scalar,
// back going down) is lit there. Non-associated RGB and the surface's opacity; alpha 0
// and w = 0 where no surface is crossed.
vec4 classify_slab_iso(vec4 vf, vec4 vb, vec3 tcf, vec3 tcb, vec3 view, out float w) {
    w = 0.0;
    float sf = SCALAR(vf);
    float sb = SCALAR(vb);
    float ds = sb - sf;
    int k = slab_iso(sf, sb);
    if (k < 0 || ds == 0.0) return vec4(0.0);
    w = clamp((iso_value(k) - sf) / ds, 0.0, 1.0);
    vec4 face = slab_face(k, sf, sb);
    return surface_color(face, mix(vf, vb, w), mix(tcf, tcb, w), view, half_vector(P.light_dir, view),
                         ds > 0.0 ? 1.0 : -1.0);
}
#endif

#if CLASSIFY_MIP
#include "lib/mip.glsl"
#endif

#if CLASSIFY_PRE || CLASSIFY_MULTI_ISO
// Front-to-back over (Eq 2.19) of the slab from texel vf at tcf to vb at tcb onto acc: a
// pre-integrated slab's associated colour, or the crossed iso-surface's colour times its
// opacity. What IOS and IOM composite per slab (OOP blends in hardware instead).
void composite_slab(inout vec4 acc, vec4 vf, vec4 vb, vec3 tcf, vec3 tcb, vec3 view) {
#if CLASSIFY_PRE
    acc += (1.0 - acc.a) * classify_slab(vf, vb, tcf, tcb, view);
#else
    float w;
    vec4 c = classify_slab_iso(vf, vb, tcf, tcb, view, w);
    float a = (1.0 - acc.a) * c.a;
    acc.rgb += a * c.rgb;
    acc.a += a;
#endif
}
#endif
