//! Depth cueing (thesis Sect. 2.4): intensity falls off with depth from the image plane,
//! linearly across the volume's bounding sphere: rgb *= 1 - strength * depth01. A `shade`
//! stage; GLSL in glsl/effects/depth_cue.glsl.

use super::{
    no_check, no_texture_data, no_textures, same_uniforms, EffectDef, ParamDef, ParamKind, SampleCtx, Stage, Twin,
    Values,
};

struct DepthCue {
    strength: f64,
}

impl Twin for DepthCue {
    fn shade(&self, c: [f64; 4], x: &SampleCtx) -> [f64; 4] {
        let centre = -x.eye.dot(x.forward);
        let r = 3f64.sqrt() / 2.0;
        let depth = (x.p - x.eye).dot(x.forward);
        let f = ((depth - (centre - r)) / (2.0 * r)).clamp(0.0, 1.0);
        let k = 1.0 - self.strength * f;
        [c[0] * k, c[1] * k, c[2] * k, c[3]]
    }
}

fn twin(v: &Values, _: &[std::sync::Arc<super::TextureData>]) -> Box<dyn Twin> {
    Box::new(DepthCue { strength: v.float("strength") })
}

pub const DEF: EffectDef = EffectDef {
    kind: "depth-cue",
    summary: "darken with depth from the image plane (thesis Sect. 2.4)",
    glsl: "effects/depth_cue.glsl",
    prefix: "depth_cue",
    stages: &[Stage::Shade],
    params: &[ParamDef {
        name: "strength",
        kind: ParamKind::Float { default: 0.6, min: 0.0, max: 1.0 },
        doc: "fraction of intensity lost at the far side of the volume",
    }],
    techniques: super::ALL_TECHNIQUES,
    classifications: super::ALL_CLASSIFICATIONS,
    textures: no_textures,
    build_texture: no_texture_data,
    check: no_check,
    uniforms: same_uniforms,
    leap_level: super::no_leap_level,
    gradient: super::no_gradient,
    transfer: super::no_transfer,
    prepared: &[],
    rates: &[],
    converged: &[],
    twin,
};
