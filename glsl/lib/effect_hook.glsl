// Effects plug in here: src/scene/effects/glsl.rs generates the include from the EFFECTS
// define (the scene's effect list): the uniform block, the effects' textures and includes,
// and one dispatcher per stage they provide, with HAS_STAGE_<STAGE> defined for each.
// Without effects no effect code is compiled. Needs the `Sample` struct (lib/sample.glsl).
#ifdef EFFECTS
#include "generated/effects.glsl"
#endif
#ifndef HAS_STAGE_POSITION
#define HAS_STAGE_POSITION 0
#endif
#ifndef HAS_STAGE_DENSITY
#define HAS_STAGE_DENSITY 0
#endif
#ifndef HAS_STAGE_ALBEDO
#define HAS_STAGE_ALBEDO 0
#endif
#ifndef HAS_STAGE_NORMAL
#define HAS_STAGE_NORMAL 0
#endif
#ifndef HAS_STAGE_SHADE
#define HAS_STAGE_SHADE 0
#endif
#define HAS_SURFACE_STAGE (HAS_STAGE_ALBEDO || HAS_STAGE_NORMAL || HAS_STAGE_SHADE)
