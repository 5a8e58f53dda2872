// Frame parameters shared by the IOS stages (std140). Filled by src/render/ios.rs from the
// scene; the camera fields follow src/scene/camera.rs.
#include "generated/bindings.glsl"
layout(set = 0, binding = B_PARAMS, std140) uniform Params {
    vec4 eye;         // xyz eye position; w: 1 perspective, 0 orthographic
    vec4 right;       // xyz; w: sx (half width, or tan of the half field of view times aspect)
    vec4 up;          // xyz; w: sy
    vec4 forward;     // xyz; w: normal epsilon (below it a gradient counts as zero)
    vec4 box_min;     // xyz volume box; w: unused
    vec4 box_max;     // xyz; w: step between samples (world units)
    vec4 light_dir;   // xyz toward the light (world); w: specular power m
    vec4 light_color; // rgb; w: ambient coefficient
    vec4 material;    // x: diffuse, y: specular, z: ERT threshold, w: opacity-correction ratio dt/ds
    vec4 iso;         // rgb iso-surface colour; w: iso-value
    uvec4 counts;     // x: maximum samples per ray; y, z: viewport width, height; w: iso count
    vec4 iso_values[2]; // multi-iso: the iso-values in ascending order (at most 8)
    vec4 iso_front[8];  // multi-iso, per iso-value: front-face rgb, opacity
    vec4 iso_back[8];   // back-face rgb, opacity
    vec4 leap;          // leaping: x safety margin, y one voxel (world units), z 1 for Eq 3.4
    vec4 vol_dims;      // xyz voxels per axis
    vec4 skip;          // TF skipping: xyz block grid size; w voxels per block edge
    float time;         // scene time, seconds (every effect stage reads it)
} P;
