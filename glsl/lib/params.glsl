// The frame parameters every shader reads, `P`: the block is generated from the Rust mirror
// (src/render/uniforms.rs, params_block.rs), fields by name. Filled by Params::fill from the
// scene; the camera fields follow src/scene/camera.rs.
#include "generated/bindings.glsl"
#include "generated/params.glsl"
