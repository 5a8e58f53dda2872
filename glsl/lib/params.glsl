// The frame parameters every shader reads, `P`: the block is generated from the Rust mirror
// (src/render/uniforms.rs, params_block.rs), fields by name. Filled by Params::fill from the
// scene; the camera fields follow src/scene/camera.rs.
#ifdef USER_SOURCES
// Effects' user-written GLSL (src/scene/effects/user_glsl.rs), compiled first of all, before
// any binding or uniform block is declared: it can read only the values it is called with.
#include "generated/user_functions.glsl"
#endif
#include "generated/bindings.glsl"
#include "generated/params.glsl"
