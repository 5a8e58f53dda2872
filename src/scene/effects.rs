//! The effect plug-in point. An effect is a scene keyword with typed parameters, a GLSL
//! include that defines its hook, and an f64 twin of that hook for the reference renderer.
//! The builders never name an effect: they compile the generated `generated/effects.glsl`
//! (see `generated_glsl`) into the variant, and upload `gpu_params` into one uniform block.
//! A scene without effects has no effect code in its SPIR-V and no effect resources.
//!
//! Hook (the only one so far; chapter 4 and 5 effects add `solidTexture(pos)`,
//! `hypertexture(...)`, `computeUV(p)` the same way):
//!   `vec4 <prefix>_shade(vec4 rgba, vec3 world_pos, uint base)`: applied, in scene order, to
//!   every classified and lit sample before it is associated and composited, and to an
//!   iso-surface hit after shading. `base` indexes the effect's first vec4 of parameters.

use super::{Classification, Invalid, Scene, Technique};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// `[[effects]]` in a scene: `kind` plus the effect's parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EffectSpec {
    pub kind: String,
    #[serde(flatten)]
    pub params: BTreeMap<String, toml::Value>,
}

pub struct ParamDef {
    pub name: &'static str,
    pub default: f64,
    pub min: f64,
    pub max: f64,
    pub doc: &'static str,
}

/// What an effect's f64 twin sees of a sample.
pub struct ShadeInput {
    pub world_pos: DVec3,
    pub eye: DVec3,
    pub forward: DVec3,
}

pub struct EffectDef {
    pub kind: &'static str,
    pub summary: &'static str,
    /// The include under glsl/ that defines `<prefix>_shade`.
    pub glsl: &'static str,
    pub prefix: &'static str,
    pub params: &'static [ParamDef],
    pub techniques: &'static [Technique],
    pub classifications: &'static [Classification],
    /// The f64 twin of the GLSL hook: non-associated RGBA in, RGBA out.
    pub reference: fn(&ShadeInput, [f64; 4], &[f64]) -> [f64; 4],
}

/// Depth cueing (thesis Sect. 2.4): intensity falls off with depth from the image plane,
/// linearly across the volume's bounding sphere: rgb *= 1 - strength * depth01.
fn depth_cue(s: &ShadeInput, c: [f64; 4], p: &[f64]) -> [f64; 4] {
    let centre = -s.eye.dot(s.forward);
    let r = 3f64.sqrt() / 2.0;
    let depth = (s.world_pos - s.eye).dot(s.forward);
    let f = ((depth - (centre - r)) / (2.0 * r)).clamp(0.0, 1.0);
    let k = 1.0 - p[0] * f;
    [c[0] * k, c[1] * k, c[2] * k, c[3]]
}

pub const REGISTRY: &[EffectDef] = &[EffectDef {
    kind: "depth-cue",
    summary: "darken with depth from the image plane (thesis Sect. 2.4)",
    glsl: "effects/depth_cue.glsl",
    prefix: "depth_cue",
    params: &[ParamDef {
        name: "strength",
        default: 0.6,
        min: 0.0,
        max: 1.0,
        doc: "fraction of intensity lost at the far side of the volume",
    }],
    techniques: &[Technique::Ios, Technique::Oop, Technique::Iom],
    classifications: &[Classification::Post, Classification::Pre, Classification::Iso, Classification::MultiIso],
    reference: depth_cue,
}];

pub fn find(kind: &str) -> Option<&'static EffectDef> {
    REGISTRY.iter().find(|d| d.kind == kind)
}

/// Levenshtein distance, for "did you mean" suggestions.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            cur.push((prev[j] + (ca != *cb) as usize).min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The closest candidate within a small edit distance.
pub fn suggest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    candidates
        .into_iter()
        .map(|c| (edit_distance(word, c), c))
        .filter(|(d, c)| *d <= 2.max(c.len() / 3))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

fn did_you_mean(word: &str, candidates: Vec<&str>) -> String {
    match suggest(word, candidates.iter().copied()) {
        Some(s) => format!("; did you mean `{s}`?"),
        None => format!("; known: {}", candidates.join(", ")),
    }
}

/// Parameter values in definition order, defaults filled in. Call after `validate`.
pub fn resolved_params(def: &EffectDef, spec: &EffectSpec) -> Vec<f64> {
    def.params
        .iter()
        .map(|p| match spec.params.get(p.name) {
            Some(toml::Value::Float(f)) => *f,
            Some(toml::Value::Integer(i)) => *i as f64,
            _ => p.default,
        })
        .collect()
}

pub fn validate(scene: &Scene) -> Result<(), Invalid> {
    let mut seen = Vec::new();
    for (i, spec) in scene.effects.iter().enumerate() {
        let key = format!("effects[{i}]");
        let Some(def) = find(&spec.kind) else {
            return Err(Invalid {
                key: format!("{key}.kind"),
                message: format!(
                    "unknown effect `{}`{}",
                    spec.kind,
                    did_you_mean(&spec.kind, REGISTRY.iter().map(|d| d.kind).collect())
                ),
            });
        };
        if seen.contains(&def.kind) {
            return Err(Invalid { key, message: format!("effect `{}` is listed twice", def.kind) });
        }
        seen.push(def.kind);
        if !def.techniques.contains(&scene.technique) {
            return Err(Invalid {
                key,
                message: format!("effect `{}` is not available with technique {:?}", def.kind, scene.technique),
            });
        }
        if !def.classifications.contains(&scene.classification) {
            return Err(Invalid {
                key,
                message: format!(
                    "effect `{}` is not available with {:?} classification",
                    def.kind, scene.classification
                ),
            });
        }
        for (name, value) in &spec.params {
            let Some(p) = def.params.iter().find(|p| p.name == name) else {
                return Err(Invalid {
                    key: format!("{key}.{name}"),
                    message: format!(
                        "`{}` has no parameter `{name}`{}",
                        def.kind,
                        did_you_mean(name, def.params.iter().map(|p| p.name).collect())
                    ),
                });
            };
            let v = match value {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                other => {
                    return Err(Invalid {
                        key: format!("{key}.{name}"),
                        message: format!("expected a number, found {}", other.type_str()),
                    })
                }
            };
            if !(v >= p.min && v <= p.max) {
                return Err(Invalid {
                    key: format!("{key}.{name}"),
                    message: format!("{v} is outside [{}, {}] ({})", p.min, p.max, p.doc),
                });
            }
        }
    }
    Ok(())
}

/// The effects of a scene, resolved: definition and parameters, in scene order.
pub fn active(scene: &Scene) -> Vec<(&'static EffectDef, Vec<f64>)> {
    scene.effects.iter().filter_map(|s| find(&s.kind).map(|d| (d, resolved_params(d, s)))).collect()
}

/// The value of the `EFFECTS` define: effect kinds in scene order, comma-separated.
pub fn effects_define(scene: &Scene) -> Option<String> {
    let kinds: Vec<&str> = active(scene).iter().map(|(d, _)| d.kind).collect();
    (!kinds.is_empty()).then(|| kinds.join(","))
}

/// Number of vec4 slots each effect takes.
fn slots(def: &EffectDef) -> usize {
    def.params.len().div_ceil(4).max(1)
}

/// The uniform block contents: each effect's parameters packed into its vec4 slots.
pub fn gpu_params(scene: &Scene) -> Vec<[f32; 4]> {
    let mut out = Vec::new();
    for (def, params) in active(scene) {
        let start = out.len();
        out.resize(start + slots(def), [0.0; 4]);
        for (k, v) in params.iter().enumerate() {
            out[start + k / 4][k % 4] = *v as f32;
        }
    }
    out
}

/// The text of `generated/effects.glsl` for an `EFFECTS` define value: the uniform block,
/// each effect's include, and the `effect_shade` dispatcher calling the hooks in order.
pub fn generated_glsl(effects_define: &str) -> Result<String, String> {
    let mut includes = String::new();
    let mut calls = String::new();
    let mut base = 0;
    for kind in effects_define.split(',').filter(|k| !k.is_empty()) {
        let def = find(kind).ok_or_else(|| format!("EFFECTS names unknown effect `{kind}`"))?;
        includes.push_str(&format!("#include \"{}\"\n", def.glsl));
        calls.push_str(&format!("    c = {}_shade(c, p, {base}u);\n", def.prefix));
        base += slots(def);
    }
    Ok(format!(
        "// Generated by src/scene/effects.rs for EFFECTS={effects_define}.\n\
         layout(set = 0, binding = 3, std140) uniform EffectParams {{ vec4 v[{n}]; }} E;\n\
         {includes}\
         vec4 effect_shade(vec4 c, vec3 p) {{\n{calls}    return c;\n}}\n",
        n = base.max(1)
    ))
}

/// Apply the f64 twins in scene order (the reference renderer's side of the hook).
pub fn reference_shade(active: &[(&'static EffectDef, Vec<f64>)], input: &ShadeInput, mut c: [f64; 4]) -> [f64; 4] {
    for (def, params) in active {
        c = (def.reference)(input, c, params);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggestions_find_near_misses_only() {
        assert_eq!(suggest("depth-que", ["depth-cue"]), Some("depth-cue"));
        assert_eq!(suggest("strenght", ["strength"]), Some("strength"));
        assert_eq!(suggest("fireball", ["depth-cue"]), None);
    }

    #[test]
    fn generated_glsl_calls_each_hook_with_its_slot() {
        let g = generated_glsl("depth-cue").unwrap();
        assert!(g.contains("#include \"effects/depth_cue.glsl\""));
        assert!(g.contains("depth_cue_shade(c, p, 0u)"));
        assert!(generated_glsl("nope").is_err());
    }
}
