// Distance-field leaping (thesis Sect. 3.2.4): the distance texture, the thesis's leap table,
// and the samples known free from a sample. Shared by IOS (in the ray loop, glsl/ios.frag)
// and IOM (in the intermediate pass, Sects 3.4.5 and 3.4.7: a main pass whose samples all lie
// within the free distance is turned off by depth). Needs lib/params.glsl.
#ifndef LEAP_GLSL
#define LEAP_GLSL
#include "lib/count.glsl"
#if LEAPING
layout(set = 0, binding = B_LEAP_DISTANCE) uniform sampler3D leap_tex;  // world distance to the iso-surface's voxels
#endif
#if LEAP_LUT
// The thesis's precomputed leap: whole samples to leap per distance bin (src/scene/prepare.rs
// leap_table); P.leap_lut_bins bins per world unit.
layout(set = 0, binding = B_LEAP_LUT) uniform sampler1D leap_lut;
#endif

#if LEAPING
// A ray in the distance texture's voxel units, made once a ray (leap_ray): sample i lies at
// voxel position v0 + i dv (the voxel nearest to it is floor of that, Eq 2.3's nearest
// neighbour), and the margin, the step and Eq 3.4's voxel are turned into samples, so that
// a look-up takes one multiply-add, one texel read and two more multiply-adds: hoisting
// them out of the look-up took 0.75-0.91x the time on the CT distance field and 0.86-0.90x
// on SphereDist (where-the-time-goes.md, section 14).
struct LeapRay {
    vec3 v0;
    vec3 dv;
    float inv_dt;     // samples per world unit
    float margin;     // the margin in samples
    float voxel;      // Eq 3.4's voxel in samples (P.leap_threshold)
};

// The ray whose sample i lies at texture coordinate tc0 + i * dtc, P.step apart.
LeapRay leap_ray(vec3 tc0, vec3 dtc) {
    LeapRay r;
    r.v0 = tc0 * P.vol_dims;
    r.dv = dtc * P.vol_dims;
    r.inv_dt = 1.0 / P.step;
    r.margin = P.leap_margin * r.inv_dt;
    r.voxel = P.leap_voxel * r.inv_dt;
    return r;
}

#ifndef LEAP_CELL_SHIFT
#define LEAP_CELL_SHIFT 0
#endif

// A lower bound of the world distance at the voxel nearest to sample i: src/scene/mod.rs
// leap_margin covers the half voxel diagonal from the sample to that voxel's centre. On
// llvmpipe one texel costs less than the trilinear filter's eight, for the same leaps. The
// texture holds one distance per leap cell (accel.leap_cell = 1 << LEAP_CELL_SHIFT voxels a
// side), the smallest of its voxels' (src/scene/prepare.rs leap_cells), as a float16 rounded
// down: never more than the nearest voxel's own distance, so the margin holds. At cells of 2
// that is a sixteenth of per-voxel float32's bytes; on the CT distance field the cells took
// 0.59-0.97x the time and the halves 0.87-0.96x again (where-the-time-goes.md, section 15).
// The field's size P.vol_dims clamps the voxel index: a textureSize query at every look-up
// measured a fifth of the frame (section 14). It is stored in the volume texture's axis
// order (VOLUME_AXES_ZYX: voxel (x, y, z) at texel (z, y, x)), so that a ray marching along
// z walks its rows.
float leap_distance(uint i, LeapRay r) {
    ivec3 v = clamp(ivec3(r.v0 + float(i) * r.dv), ivec3(0), ivec3(P.vol_dims) - 1) >> LEAP_CELL_SHIFT;
#if VOLUME_AXES_ZYX
    v = v.zyx;
#endif
    return texelFetch(leap_tex, v, 0).r;
}

// The samples known free from sample i (Fig 3.9's leap): every point closer to it than the
// free distance (the stored distance less the safety margin, src/scene/mod.rs leap_margin)
// holds no hit, so a result k says that the samples i .. i + k - 1 (sample i + j at j dt <
// free) hold none, and the ray goes on at sample i + k, on the same grid as without
// leaping. k = ceil(free / dt), less a guard for f32 rounding (Scene::leap_ceil); 0 where
// no sample is known free. Fig 3.9 rounds the leap down instead, to the last sample
// inside the free distance, and samples it although it is free; rounding up lands on the
// first sample the free distance does not cover, and a sample within a step of the surface
// is passed without a volume fetch when the free distance covers it: on the CT distance
// field 40% fewer fetches, 0.70-0.88x the time (where-the-time-goes.md, section 14). Eq 3.3
// takes the larger of leap and step (any k >= 1); Eq 3.4 (P.leap_threshold) leaps only
// where more than a voxel is free. The distance is to the iso-surface, or to a
// hypertexture's soft region (Sect. 4.3.6: leap up to r_o, never into it).
uint leap_at(uint i, LeapRay r) {
    COUNT_LOOKUP();
#if LEAP_LUT
    // The same rule precomputed per distance bin, looked up at the bin below.
    float d_ = leap_distance(i, r);
    return uint(texelFetch(leap_lut, clamp(int(d_ * P.leap_lut_bins), 0, int(P.leap_lut_last)), 0).r);
#else
    // The free distance in samples, and the samples it covers less the guard for f32
    // rounding (src/scene/mod.rs Scene::leap_ceil: 1e-4 steps and a millionth of f).
    float f = leap_distance(i, r) * r.inv_dt - r.margin;
    float k = ceil(f * (1.0 - 1e-6) - 1e-4);
    bool leap = k >= 1.0 && (P.leap_threshold < 0.5 || f > r.voxel);
    return leap ? uint(k) : 0u;
#endif
}
#endif
#endif
