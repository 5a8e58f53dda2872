//! MIP / MinIP (thesis Eq 2.21) on the techniques that carry the running extremum in a
//! render target: OOP blends the scalar with VK_BLEND_OP_MAX (MIN) into its blend-precision
//! target, IOM keeps it in its ping-pong targets from pass to pass. Either way the target
//! holds the extremum in r and coverage in a, and a resolve pass (glsl/mip_resolve.frag)
//! applies the TF, so that the TF colours the extremum: blending TF colours with MAX would
//! give the per-channel maximum of the colours, which is TF(max) only for a TF monotone in
//! every channel. IOS keeps the extremum in a register and needs none of this.

use super::variants::classification_defines;
use crate::scene::{Classification, Scene};
use crate::vk::{Stage, Variant};
use ash::vk;

/// The resolve pass's shaders: `vs` for the geometry, the resolve fragment shader reading
/// the extremum target at set 1, `binding`. None unless the scene is a projection.
pub fn resolve_variants(scene: &Scene, vs: Variant, binding: u32) -> Option<(Variant, Variant)> {
    scene.classification.is_projection().then(|| {
        let fs = classification_defines(Variant::new("mip_resolve.frag", Stage::Fragment), scene)
            .define("RESOLVE_BINDING", binding);
        (vs, fs)
    })
}

/// OOP's blend for a projection: the scalar in rgb with MAX (MIP) or MIN (MinIP), coverage
/// in alpha with MAX.
pub fn blend_ops(c: Classification) -> (vk::BlendOp, vk::BlendOp) {
    let op = if c == Classification::Minip { vk::BlendOp::MIN } else { vk::BlendOp::MAX };
    (op, vk::BlendOp::MAX)
}

/// The value OOP clears its extremum target to: the identity of the blend, no coverage.
/// UNORM targets clamp to [0, 1], where 1 is MIN's identity; float targets start from the
/// largest float so that a density above 1 is kept.
pub fn clear_value(c: Classification, format: vk::Format) -> [f32; 4] {
    let top = if format == vk::Format::R8G8B8A8_UNORM { 1.0 } else { f32::MAX };
    match c {
        Classification::Minip => [top, top, top, 0.0],
        _ if format == vk::Format::R8G8B8A8_UNORM => [0.0; 4],
        _ => [-top, -top, -top, 0.0],
    }
}
