#version 450
// OOP proxy geometry: view-aligned slices (thesis Fig 3.19), given in world space by the
// builder, back to front. With CLIP_PLANES the oversized slices are clipped to the volume
// box by six hardware clip planes (thesis Sect. 3.4.1); with CPU clipping they arrive as
// polygons already inside the box.
#include "lib/params.glsl"
#include "lib/project.glsl"

layout(location = 0) in vec3 world_pos;
layout(location = 0) out vec3 v_world;
#if CLIP_PLANES
out float gl_ClipDistance[6];
#endif

void main() {
    v_world = world_pos;
    gl_Position = project(world_pos);
#if CLIP_PLANES
    gl_ClipDistance[0] = world_pos.x - P.box_min.x;
    gl_ClipDistance[1] = P.box_max.x - world_pos.x;
    gl_ClipDistance[2] = world_pos.y - P.box_min.y;
    gl_ClipDistance[3] = P.box_max.y - world_pos.y;
    gl_ClipDistance[4] = world_pos.z - P.box_min.z;
    gl_ClipDistance[5] = P.box_max.z - world_pos.z;
#endif
}
