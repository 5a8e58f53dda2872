// The classification resources and helpers shared by the builders' fragment shaders: the
// 1D TF (post), the 2D pre-integration table (pre), the iso tables or the exact crossing
// search (multi-iso), and lighting where a variant lights.
// Texel centre of table entry s * 255 in a 256-entry axis.
vec2 table_uv(float sf, float sb) {
    return vec2(sf, sb) * (255.0 / 256.0) + 0.5 / 256.0;
}

// Distance-field leaping's textures and leap rule.
#include "lib/leap.glsl"

#if CLASSIFY_POST || CLASSIFY_MIP
#include "lib/opacity.glsl"
layout(set = 0, binding = B_TABLE) uniform sampler1D tf_tex;

// The TF at scalar s: linear between the 256 entries, entry k at s = k / 255 (a linear
// sampler addressed at texel centres). A filtered fetch: on lavapipe it measured faster
// than interpolating the entries from a uniform buffer.
vec4 tf_lookup(float s) {
    return texture(tf_tex, s * (255.0 / 256.0) + 0.5 / 256.0);
}
#endif
#if CLASSIFY_PRE
layout(set = 0, binding = B_TABLE) uniform sampler2D preint_tex;  // x: front scalar, y: back

#if PREINT_WEIGHTED
// Lum et al.'s weighted lighting: the back's share of each slab's opacity (r).
layout(set = 0, binding = B_ISO_COLOR) uniform sampler2D preint_weight_tex;
#endif

// Texel centre of entry s * (n - 1) of the n x n pre-integration table.
vec2 preint_uv(float sf, float sb) {
    return vec2(sf, sb) * ((PREINT_SIZE - 1.0) / PREINT_SIZE) + 0.5 / PREINT_SIZE;
}
#endif
#if CLASSIFY_MULTI_ISO && ISO_TABLES
layout(set = 0, binding = B_TABLE) uniform sampler2D iso_weight_tex;  // r: weight, g: iso index
layout(set = 0, binding = B_ISO_COLOR) uniform sampler2D iso_color_tex;   // rgb: face colour, a: opacity
#endif
#if CLASSIFY_MULTI_ISO
float iso_value(int k) {
    return P.iso_values[k / 4][k % 4];
}

// The first iso-surface crossed in the slab sf -> sb (src/classify/iso.rs): going up the
// smallest value in (sf, sb], going down the largest in [sb, sf). Returns its index or -1.
int first_crossing(float sf, float sb) {
    int count = int(P.iso_count);
    if (sb > sf) {
        for (int k = 0; k < count; ++k) {
            float v = iso_value(k);
            if (v > sf && v <= sb) return k;
        }
    } else if (sb < sf) {
        for (int k = count - 1; k >= 0; --k) {
            float v = iso_value(k);
            if (v >= sb && v < sf) return k;
        }
    }
    return -1;
}

// The surface crossed in a slab: named by the thesis's weight table (Fig 3.15, nearest
// filtered) or found exactly; -1 when none.
int slab_iso(float sf, float sb) {
#if ISO_TABLES
    float table_k = texture(iso_weight_tex, table_uv(sf, sb)).g;
    return table_k < 0.0 ? -1 : int(table_k + 0.5);
#else
    return first_crossing(sf, sb);
#endif
}

// Its face colour (front going up in scalar, back going down) and opacity.
vec4 slab_face(int k, float sf, float sb) {
#if ISO_TABLES
    return texture(iso_color_tex, table_uv(sf, sb));
#else
    return sb > sf ? P.iso_front[k] : P.iso_back[k];
#endif
}
#endif
// Lighting is always in scope (the per-sample library names the half vector everywhere);
// only the variants that light call it, so the others compile none of it.
#include "lib/lighting.glsl"

