// Effects plug in here: src/scene/effects.rs generates the include from the EFFECTS define
// (the scene's effect list). Without effects no effect code is compiled.
#ifdef EFFECTS
#include "generated/effects.glsl"
#define EFFECT_SHADE(c, p) c = effect_shade(c, p)
#else
#define EFFECT_SHADE(c, p)
#endif
