//! The effect mechanism (thesis chapters 4 and 5). An effect is a scene keyword with
//! typed parameters (`params.rs`), the hook stages it provides, the textures it owns
//! (`texture.rs`), one GLSL include that defines its stage functions, and an f64 twin of
//! those stages for the reference renderer. The builders never name an effect: they compile
//! the generated `generated/effects.glsl` (`glsl.rs`) into the variant, upload the packed
//! uniforms into one block and the declared textures at the bindings that follow from the
//! declarations. A scene without effects has no effect code in its SPIR-V and no effect
//! resources.
//!
//! The stages, each placed once in the shared per-sample library glsl/lib/sample.glsl, so
//! they run alike in OOP, IOM and IOS (the same order in `crate::reference`):
//!   `position`  `vec3 <prefix>_position(vec3 p)`: before every fetch (displacement);
//!   `density`   `float <prefix>_density(float s, vec3 p)`: after the fetch, before the TF,
//!               the iso test or the slab lookup (hypertexture);
//!   `albedo`    `vec4 <prefix>_albedo(vec4 c, Sample x)`: the colour before lighting
//!               (solid and 2D textures);
//!   `normal`    `vec3 <prefix>_normal(vec3 n, Sample x)`: between the gradient normal and
//!               lighting (bump mapping);
//!   `shade`     `vec4 <prefix>_shade(vec4 c, Sample x)`: after lighting (depth cue).
//! Colour convention, GPU and twin alike: `albedo` and `shade` see and return
//! non-associated RGBA (for a pre-integrated slab, its colour divided by its opacity, at the
//! slab centre); the library associates before compositing. `Sample` (and `SampleCtx`)
//! carry the object-space position, texture coordinate, scalar, stored gradient, view and
//! light vectors; `P.time` (and `SampleCtx::time`) the scene time in seconds.
//!
//! Animation (thesis Sect. 4.4): besides the time every stage reads, an effect's uniform
//! parameters may be key-framed (`keyframes.rs`); `active` resolves them at the scene time,
//! for the uniform block and the twin alike.

pub mod bump;
pub mod bump_2d;
pub mod depth_cue;
pub mod displacement;
pub mod distance;
mod error;
pub mod glsl;
pub mod hypertexture;
pub mod keyframes;
pub mod params;
pub mod solid_texture;
pub mod tangent;
pub mod texture;
pub mod texture_2d;
pub mod user_glsl;

use super::{Classification, Invalid, Leaping, Scene, Skipping, Technique};
pub use error::{DefineError, EffectError, Forbidden, Hint, ImageWhy, Number, SourceWhy, ValueError, When};
use glam::DVec3;
pub use params::{ParamDef, ParamKind, Value, Values};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;
pub use texture::{TextureData, TextureDecl};

/// `[[effects]]` in a scene: `kind` plus the effect's parameters, and `[[effects.keys]]`
/// key frames of its uniform parameters (`keyframes.rs`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EffectSpec {
    pub kind: String,
    #[serde(flatten)]
    pub params: BTreeMap<String, toml::Value>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub keys: Vec<keyframes::Key>,
}

impl EffectSpec {
    /// The effect `kind` with every parameter at its default and no keys.
    pub fn new(kind: &str) -> Self {
        Self { kind: kind.into(), params: BTreeMap::new(), keys: Vec::new() }
    }
}

/// A hook stage of the per-sample library.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    Position,
    Density,
    Albedo,
    Normal,
    Shade,
}

impl Stage {
    pub const ALL: [Stage; 5] = [Stage::Position, Stage::Density, Stage::Albedo, Stage::Normal, Stage::Shade];

    pub fn name(self) -> &'static str {
        match self {
            Stage::Position => "position",
            Stage::Density => "density",
            Stage::Albedo => "albedo",
            Stage::Normal => "normal",
            Stage::Shade => "shade",
        }
    }

    /// Whether the stage changes what is sampled, so that an acceleration built from the
    /// stored volume (distance-field leaping, TF skipping) no longer bounds it.
    pub fn changes_sampling(self) -> bool {
        matches!(self, Stage::Position | Stage::Density)
    }
}

/// What an effect's f64 twin sees of a sample (the twin of GLSL `Sample` plus the frame).
#[derive(Clone, Copy, Debug)]
pub struct SampleCtx {
    /// Object-space (world) position of the sample.
    pub p: DVec3,
    /// Volume texture coordinate.
    pub tc: DVec3,
    /// Scalar after the density stage.
    pub s: f64,
    /// Interpolated stored gradient (zero without gradients).
    pub g: DVec3,
    /// Unit vectors toward the viewer and the light.
    pub v: DVec3,
    pub l: DVec3,
    pub eye: DVec3,
    pub forward: DVec3,
    /// Scene time, seconds.
    pub time: f64,
}

/// The f64 twin of an effect's stages; a stage the effect does not provide is the identity.
pub trait Twin: Send + Sync {
    fn position(&self, p: DVec3, _time: f64) -> DVec3 {
        p
    }
    /// `field` reads the stored scalar (trilinear, before any density stage) at a world
    /// position: what a DMF that looks the volume up again (melt, Perlin's fire, fur's
    /// projection) samples, the twin of `texture(volume_tex, ...)` in its GLSL.
    fn density(&self, s: f64, _p: DVec3, _time: f64, _field: &dyn Fn(DVec3) -> f64) -> f64 {
        s
    }
    fn albedo(&self, c: [f64; 4], _x: &SampleCtx) -> [f64; 4] {
        c
    }
    fn normal(&self, n: DVec3, _x: &SampleCtx) -> DVec3 {
        n
    }
    /// The normal stage where it reads the stored field (`density`'s `field`): what the
    /// reference calls; by default the normal stage, which does not.
    fn normal_in_field(&self, n: DVec3, x: &SampleCtx, _field: &dyn Fn(DVec3) -> f64) -> DVec3 {
        self.normal(n, x)
    }
    fn shade(&self, c: [f64; 4], _x: &SampleCtx) -> [f64; 4] {
        c
    }
    /// A density stage that marks a solid interior (GLSL `DENSITY_SOLID`: it returns
    /// SOLID + the stored scalar there): the stored scalar of its surface and the colour the
    /// library lights it in. None: no solid.
    fn solid(&self) -> Option<(f64, [f64; 3])> {
        None
    }
    /// Why this twin cannot stand for the GPU (user GLSL has no f64 twin): the reference
    /// then says so instead of comparing. None: it is exact.
    fn missing(&self) -> Option<String> {
        None
    }
}

/// What a density stage adds to the stored scalar where it marks its solid interior (GLSL
/// DENSITY_SOLID): above any density the TF sees.
pub const SOLID: f64 = 2.0;

pub struct EffectDef {
    pub kind: &'static str,
    pub summary: &'static str,
    /// The include under glsl/ that defines `<prefix>_<stage>` for each stage.
    pub glsl: &'static str,
    /// GLSL prefix: stage functions, the `E.<prefix>` uniform member, define names.
    pub prefix: &'static str,
    pub stages: &'static [Stage],
    pub params: &'static [ParamDef],
    pub techniques: &'static [Technique],
    pub classifications: &'static [Classification],
    /// The textures the effect owns. Reads compile-time parameters only (the generated
    /// GLSL declares them from the variant's defines).
    pub textures: fn(&Values) -> Vec<TextureDecl>,
    /// The texels of one declared texture (may read every parameter).
    pub build_texture: fn(&TextureDecl, &Values) -> TextureData,
    /// Checks across parameters beyond each one's range: Err((parameter, message)).
    pub check: fn(&Values) -> Result<(), (&'static str, String)>,
    /// The values the uniform block gets at scene time `time` (e.g. a domain offset, moved
    /// by the time, reduced by the noise's period in f64, so float32 holds it); the twin
    /// sees the values as written.
    pub uniforms: fn(&Values, f64) -> Values,
    /// For an effect with a `density` stage: the stored scalar at or below which its
    /// density is 0 whatever the other inputs (hypertexture: the soft region's outer
    /// boundary r_o), so distance leaping toward the region where the field reaches it
    /// skips only transparent samples and stays exact. None: the effect refuses leaping.
    pub leap_level: fn(&Values) -> Option<f64>,
    /// Whether the effect needs the stored gradient even where the scene does not light (it
    /// lights a surface of its own: hypertexture's mixed mode).
    pub gradient: fn(&Values) -> bool,
    /// A change the effect makes to the scene's TF when the scene is prepared (lumpy fire's
    /// post-DMF alpha, thesis Eq 4.14): pre-integration tables and the twin see it alike.
    pub transfer: fn(&Values, &mut crate::classify::TransferFunction),
    /// The uniform parameters read when the scene is prepared (by `build_texture` or
    /// `transfer`): keys may not change them, since nothing prepared changes per frame.
    pub prepared: &'static [&'static str],
    /// The uniform parameters that are rates the effect multiplies by the scene time (a
    /// velocity, a spin): keys may not change them, since rate(t) * t would jump where the
    /// integral would not; key the quantity they drive instead.
    pub rates: &'static [&'static str],
    /// Parameter values of the converged render the study measures error against: the
    /// exact form an approximation stands for (a pre-computed noise block -> local noise).
    pub converged: &'static [(&'static str, &'static str)],
    /// The f64 twin for these values and the textures `build_texture` made.
    pub twin: fn(&Values, &[Arc<TextureData>]) -> Box<dyn Twin>,
}

impl EffectDef {
    /// `E.<prefix>`'s struct type in the generated GLSL.
    pub fn struct_name(&self) -> String {
        let mut s: String = self
            .prefix
            .split('_')
            .map(|w| {
                let mut c = w.chars();
                c.next().map(|f| f.to_ascii_uppercase().to_string() + c.as_str()).unwrap_or_default()
            })
            .collect();
        s.push_str("Params");
        s
    }
}

/// Every technique and every classification: what an effect that works everywhere declares.
pub const ALL_TECHNIQUES: &[Technique] = &[Technique::Ios, Technique::Oop, Technique::Iom];
pub const ALL_CLASSIFICATIONS: &[Classification] =
    &[Classification::Post, Classification::Pre, Classification::Iso, Classification::MultiIso];

/// The permutation table of locally evaluated noise as a 256-texel 1D texture (thesis Sect.
/// 4.1.2; glsl/lib/noise.glsl reads it through NOISE_PERM_SAMPLER), named `name`.
pub fn noise_perm_decl(name: &str) -> TextureDecl {
    TextureDecl {
        name: name.into(),
        dim: texture::Dim::D1,
        extent: [256, 1, 1],
        channels: 1,
        filter: texture::Filter::Nearest,
        wrap: texture::Wrap::Repeat,
    }
}

/// Its texels.
pub fn noise_perm_data(decl: &TextureDecl) -> TextureData {
    TextureData { decl: decl.clone(), texels: crate::noise::PERMUTATION.iter().map(|&p| p as f32).collect() }
}

pub fn no_textures(_: &Values) -> Vec<TextureDecl> {
    Vec::new()
}

pub fn no_texture_data(d: &TextureDecl, _: &Values) -> TextureData {
    unreachable!("texture {} was never declared", d.name)
}

pub fn same_uniforms(v: &Values, _time: f64) -> Values {
    v.clone()
}

pub fn no_leap_level(_: &Values) -> Option<f64> {
    None
}

pub fn no_gradient(_: &Values) -> bool {
    false
}

/// Whether an effect of the scene needs the stored gradient (`EffectDef::gradient`).
pub fn needs_gradient(scene: &Scene) -> bool {
    active(scene).iter().any(|a| (a.def.gradient)(&a.values))
}

pub fn no_check(_: &Values) -> Result<(), (&'static str, String)> {
    Ok(())
}

pub const REGISTRY: &[EffectDef] = &[
    depth_cue::DEF,
    solid_texture::DEF,
    bump::DEF,
    bump_2d::DEF,
    texture_2d::DEF,
    hypertexture::DEF,
    displacement::DEF,
];

/// The uniform parameters an effect's texture builder reads (`EffectDef::build_texture`):
/// textures are built once with the renderer, so keys may not change them. A unit test
/// holds this list complete (every other uniform leaves every texture unchanged).
pub fn texture_params(def: &EffectDef) -> &'static [&'static str] {
    def.prepared
}

pub fn no_transfer(_: &Values, _: &mut crate::classify::TransferFunction) {}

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

fn did_you_mean(word: &str, candidates: Vec<&'static str>) -> Hint {
    match suggest(word, candidates.iter().copied()) {
        Some(s) => Hint::Suggest(s),
        None => Hint::Known(candidates),
    }
}

/// Every parameter resolved, defaults filled in, and the keys checked: the base values (what
/// a parameter that no key names has at every time). The first bad one as Err, whose
/// `param()` is the path below the effect (`r_o`, `keys[1].octaves`).
pub fn resolve(def: &EffectDef, spec: &EffectSpec) -> Result<Values, EffectError> {
    resolve_keyed(def, spec).map(|(base, _)| base)
}

/// The values at scene time `t`: the keys interpolated (`keyframes::at`) over the base.
pub fn resolve_at(def: &EffectDef, spec: &EffectSpec, t: f64) -> Result<Values, EffectError> {
    let (base, keys) = resolve_keyed(def, spec)?;
    Ok(keyframes::at(&base, &keys, t))
}

/// The base values and the checked keys. The effect's cross-parameter check holds for the
/// base without keys, and with keys at every key and between them (`keyframes::check`): a
/// keyed parameter's base value is never used.
pub fn resolve_keyed(def: &EffectDef, spec: &EffectSpec) -> Result<(Values, Vec<keyframes::Resolved>), EffectError> {
    for name in spec.params.keys() {
        if !def.params.iter().any(|p| p.name == name) {
            let hint = did_you_mean(name, def.params.iter().map(|p| p.name).collect());
            return Err(EffectError::UnknownParam { param: name.clone(), kind: def.kind, name: name.clone(), hint });
        }
    }
    let mut out = Vec::new();
    for p in def.params {
        let v = match spec.params.get(p.name) {
            Some(v) => p.parse(v).map_err(|why| EffectError::Value { param: p.name.to_string(), why })?,
            None => p.default_value(),
        };
        out.push((p.name, v));
    }
    let values = Values(out);
    let keys = keyframes::resolve(def, &spec.keys)?;
    if keys.is_empty() {
        (def.check)(&values).map_err(|(p, message)| EffectError::Check { param: p.to_string(), message })?;
    } else {
        keyframes::check(def, &values, &keys)?;
    }
    Ok((values, keys))
}

/// Every parameter resolved without the effect's cross-parameter check: what the shader
/// generator needs from a variant's define, which carries the compile-time values only.
fn resolve_unchecked(def: &EffectDef, spec: &EffectSpec) -> Result<Values, EffectError> {
    resolve(&EffectDef { check: no_check, ..*def }, spec)
}

pub fn validate(scene: &Scene) -> Result<(), Invalid> {
    let mut seen = Vec::new();
    for (i, spec) in scene.effects.iter().enumerate() {
        let key = format!("effects[{i}]");
        let Some(def) = find(&spec.kind) else {
            let hint = did_you_mean(&spec.kind, REGISTRY.iter().map(|d| d.kind).collect());
            let e = EffectError::UnknownEffect { kind: spec.kind.clone(), hint };
            return Err(Invalid { key: format!("{key}.kind"), message: e.to_string() });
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
        let invalid = |e: EffectError| Invalid {
            key: e.param().map(|p| format!("{key}.{p}")).unwrap_or_else(|| key.clone()),
            message: e.to_string(),
        };
        resolve(def, spec).map_err(invalid)?;
        if !spec.keys.is_empty() {
            // Between keys the check is sampled; the scene's own time is checked exactly.
            let at = resolve_at(def, spec, scene.time).map_err(invalid)?;
            (def.check)(&at).map_err(|(_, m)| Invalid {
                key: format!("{key}.keys"),
                message: format!("at the scene time {}: {m}", scene.time),
            })?;
        }
        check_accelerations(def, scene).map_err(|e| Invalid { key, message: e.to_string() })?;
    }
    Ok(())
}

/// An effect that moves or modulates what is sampled invalidates the accelerations built
/// from the stored volume (distance-field leaping, TF skipping): the pair is refused by
/// name rather than rendered wrongly. Colour and normal stages leave them exact.
/// A density stage that declares a leap level (`EffectDef::leap_level`) keeps distance
/// leaping exact: the leap distances are then built toward that level.
fn check_accelerations(def: &EffectDef, scene: &Scene) -> Result<(), EffectError> {
    let Some(stage) = def.stages.iter().find(|s| s.changes_sampling()) else { return Ok(()) };
    let values = resolve(
        def,
        &scene.effects.iter().find(|e| e.kind == def.kind).cloned().unwrap_or_else(|| EffectSpec::new(def.kind)),
    )
    .ok();
    let leap_exact =
        !def.stages.contains(&Stage::Position) && values.as_ref().and_then(|v| (def.leap_level)(v)).is_some();
    let accel = if scene.accel.leaping != Leaping::Off && !leap_exact {
        "accel.leaping"
    } else if scene.accel.skipping != Skipping::Off {
        "accel.skipping"
    } else {
        return Ok(());
    };
    Err(EffectError::Acceleration { kind: def.kind, stage: stage.name(), accel })
}

/// The scalar level distance leaping leaps toward when the scene's density comes from an
/// effect (one density stage that declares `leap_level`); None otherwise. With keys, the
/// lowest level over the animation (the level at each key: a leap level follows one keyed
/// parameter, whose extremes lie at its keys), so that the leap distances, built once, stay
/// exact at every scene time (a lower level only leaps less).
pub fn leap_level(scene: &Scene) -> Option<f64> {
    let active = active(scene);
    let mut density = active.iter().filter(|a| a.def.stages.contains(&Stage::Density));
    match (density.next(), density.next()) {
        (Some(a), None) if !active.iter().any(|a| a.def.stages.contains(&Stage::Position)) => {
            let levels: Option<Vec<f64>> = if a.keys.is_empty() {
                vec![(a.def.leap_level)(&a.base)].into_iter().collect()
            } else {
                keyframes::times(&a.keys)
                    .into_iter()
                    .map(|t| (a.def.leap_level)(&keyframes::at(&a.base, &a.keys, t)))
                    .collect()
            };
            levels.map(|l| l.into_iter().fold(f64::INFINITY, f64::min))
        }
        _ => None,
    }
}

/// The `USER_SOURCES` define of a scene: every user GLSL file its effects name
/// (`ParamDef::is_source`), with a hash of its text; None without any.
pub fn user_sources_define(scene: &Scene) -> Option<String> {
    let entries: Vec<String> = active(scene)
        .iter()
        .flat_map(|a| {
            a.def
                .params
                .iter()
                .filter(|p| p.is_source())
                .filter_map(|p| a.values.path(p.name).map(|f| user_glsl::entry(f)))
        })
        .collect();
    (!entries.is_empty()).then(|| entries.join(&user_glsl::SEPARATOR.to_string()))
}

/// The kind of the scene's first effect with a `density` stage.
pub fn density_effect(scene: &Scene) -> Option<&'static str> {
    active(scene).iter().find(|a| a.def.stages.contains(&Stage::Density)).map(|a| a.def.kind)
}

/// An effect of a scene, resolved.
pub struct Active {
    pub def: &'static EffectDef,
    /// The values at the scene's time: what the uniform block and the twin get.
    pub values: Values,
    /// The values as written, without keys: what the textures are built from (no keyed
    /// parameter reaches a texture builder, `texture_params`).
    pub base: Values,
    pub keys: Vec<keyframes::Resolved>,
}

impl Active {
    pub fn textures(&self) -> Vec<TextureDecl> {
        (self.def.textures)(&self.base)
    }

    /// Built (or cached) texels of every texture this effect declares: the same at every
    /// scene time.
    pub fn build_textures(&self) -> Vec<Arc<TextureData>> {
        self.textures()
            .into_iter()
            .map(|d| {
                let key = format!("{}:{d:?}:{:?}", self.def.kind, self.base);
                texture::cached(key, || (self.def.build_texture)(&d, &self.base))
            })
            .collect()
    }
}

/// The effects of a validated scene, in scene order, with their values at the scene's time.
/// The scene was validated (`validate` ran every effect's check, at and between its keys):
/// this does not check again, so that what is called every frame (the uniform block) reads
/// no file (a user DMF's) and runs no check between keys.
pub fn active(scene: &Scene) -> Vec<Active> {
    scene
        .effects
        .iter()
        .filter_map(|s| {
            let def = find(&s.kind)?;
            let (base, keys) = resolve_keyed(&EffectDef { check: no_check, ..*def }, s).ok()?;
            Some(Active { def, values: keyframes::at(&base, &keys, scene.time), base, keys })
        })
        .collect()
}

/// Whether the scene changes with its time: every effect stage reads the time (and keys
/// change parameters with it), so any scene with an effect (what the demo plays).
pub fn animated(scene: &Scene) -> bool {
    !scene.effects.is_empty()
}

/// The value of the `EFFECTS` define: what the effects compile into the variant, in scene
/// order: each kind, with its compile-time parameters in parentheses,
/// e.g. `depth-cue,solid-texture(pattern=marble;noise=local;octaves=4)`.
pub fn effects_define(scene: &Scene) -> Option<String> {
    let items: Vec<String> = active(scene)
        .iter()
        .map(|a| {
            let ct: Vec<String> = a
                .def
                .params
                .iter()
                .zip(&a.values.0)
                .filter(|(p, _)| p.compile_time())
                .map(|(p, (_, v))| format!("{}={}", p.name, v.define_text()))
                .collect();
            if ct.is_empty() {
                a.def.kind.to_string()
            } else {
                format!("{}({})", a.def.kind, ct.join(";"))
            }
        })
        .collect();
    (!items.is_empty()).then(|| items.join(","))
}

/// Parse an `EFFECTS` define back: each definition with its compile-time values (uniform
/// parameters at their defaults: they do not reach the generated code).
pub fn parse_define(define: &str) -> Result<Vec<Active>, EffectError> {
    let mut out = Vec::new();
    for item in define.split(',').filter(|k| !k.is_empty()) {
        let (kind, args) = match item.split_once('(') {
            Some((k, rest)) => (k, rest.strip_suffix(')').ok_or_else(|| DefineError::Unclosed { item: item.into() })?),
            None => (item, ""),
        };
        let def = find(kind).ok_or_else(|| DefineError::UnknownEffect { kind: kind.into() })?;
        let mut spec = EffectSpec::new(kind);
        for a in args.split(';').filter(|a| !a.is_empty()) {
            let (k, v) =
                a.split_once('=').ok_or_else(|| DefineError::NotNameValue { arg: a.into(), item: item.into() })?;
            let p = def
                .params
                .iter()
                .find(|p| p.name == k)
                .ok_or_else(|| DefineError::UnknownParam { kind: def.kind, name: k.into() })?;
            let value = match p.kind {
                ParamKind::Int { .. } => toml::Value::Integer(v.parse().map_err(|why| DefineError::NotInteger {
                    name: k.into(),
                    value: v.into(),
                    why,
                })?),
                ParamKind::Bool { .. } => toml::Value::Boolean(v == "1"),
                _ => toml::Value::String(v.into()),
            };
            spec.params.insert(k.into(), value);
        }
        let values =
            resolve_unchecked(def, &spec).map_err(|e| DefineError::Value { kind: def.kind, error: Box::new(e) })?;
        out.push(Active { def, base: values.clone(), values, keys: Vec::new() });
    }
    Ok(out)
}

/// The uniform block contents: each effect's std140 struct, in scene order (each struct is
/// 16-aligned and a multiple of 16 long, so concatenation is the block's layout).
pub fn gpu_params(scene: &Scene) -> Vec<u8> {
    active(scene)
        .iter()
        .flat_map(|a| params::pack_std140(a.def.params, &(a.def.uniforms)(&a.values, scene.time)))
        .collect()
}

/// Every registered effect with its stages and typed parameters, as `voltex effects` prints
/// it: generated from the registry, so it cannot drift from what scenes accept.
pub fn help_text() -> String {
    let mut out = String::new();
    for d in REGISTRY {
        let stages: Vec<&str> = d.stages.iter().map(|s| s.name()).collect();
        out.push_str(&format!("[[effects]] kind = \"{}\": {}\n", d.kind, d.summary));
        out.push_str(&format!("  stages: {}; GLSL: glsl/{}\n", stages.join(", "), d.glsl));
        for p in d.params {
            let default = p.default_value().to_toml().map(|t| format!(" = {t}")).unwrap_or_default();
            let role = if p.compile_time() {
                "variant"
            } else if p.uniform() {
                "uniform"
            } else {
                "file"
            };
            out.push_str(&format!("  {}{default}  ({}, {role}): {}\n", p.name, p.type_name(), p.doc));
        }
    }
    out
}

/// The scene's effects in their converged form (`EffectDef::converged`).
pub fn converged(effects: &[EffectSpec]) -> Vec<EffectSpec> {
    effects
        .iter()
        .map(|spec| {
            let mut spec = spec.clone();
            let Some(def) = find(&spec.kind) else { return spec };
            for (k, v) in def.converged {
                // A boolean parameter's converged form is written "true" or "false".
                let is_bool = def.params.iter().any(|p| p.name == *k && matches!(p.kind, ParamKind::Bool { .. }));
                let value =
                    if is_bool { toml::Value::Boolean(*v == "true") } else { toml::Value::String(v.to_string()) };
                spec.params.insert(k.to_string(), value);
            }
            spec
        })
        .collect()
}

/// One effect of a frame in the reference: the twin built over its textures.
pub struct Instance {
    pub def: &'static EffectDef,
    pub twin: Box<dyn Twin>,
}

/// The twins of a scene's effects, over the textures `Prepared` built for them.
pub fn instances(scene: &Scene, textures: &[Vec<Arc<TextureData>>]) -> Vec<Instance> {
    active(scene)
        .into_iter()
        .zip(textures.iter().map(Vec::as_slice).chain(std::iter::repeat(&[][..])))
        .map(|(a, t)| Instance { def: a.def, twin: (a.def.twin)(&a.values, t) })
        .collect()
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
    fn the_define_round_trips_compile_time_values() {
        let spec = EffectSpec {
            kind: "solid-texture".into(),
            params: [
                ("pattern".to_string(), toml::Value::String("wood".into())),
                ("octaves".to_string(), toml::Value::Integer(3)),
                ("scale".to_string(), toml::Value::Float(7.0)),
            ]
            .into_iter()
            .collect(),
            keys: Vec::new(),
        };
        let scene = Scene { effects: vec![spec], classification: Classification::Iso, ..Scene::default() };
        let define = effects_define(&scene).unwrap();
        assert!(
            define.starts_with("solid-texture(") && define.contains("pattern=wood") && define.contains("octaves=3")
        );
        assert!(!define.contains("scale"), "uniforms do not reach the define: {define}");
        let back = parse_define(&define).unwrap();
        let orig = active(&scene);
        assert_eq!(back[0].textures(), orig[0].textures());
        assert_eq!(back[0].values.choice("pattern"), "wood");
        assert!(matches!(parse_define("nope"), Err(EffectError::Define(DefineError::UnknownEffect { .. }))));
    }

    #[test]
    fn stages_that_change_sampling_refuse_leaping_and_skipping_by_name() {
        const MOVER: EffectDef = EffectDef { kind: "mover", stages: &[Stage::Position], ..depth_cue::DEF };
        const THINNER: EffectDef = EffectDef { kind: "thinner", stages: &[Stage::Density], ..depth_cue::DEF };
        let mut scene = Scene { classification: Classification::Iso, ..Scene::default() };
        for def in [&MOVER, &THINNER, &depth_cue::DEF, &solid_texture::DEF] {
            assert!(check_accelerations(def, &scene).is_ok(), "nothing to refuse without accelerations");
        }
        scene.accel.leaping = Leaping::Distance;
        let e = check_accelerations(&MOVER, &scene).unwrap_err().to_string();
        assert!(e.contains("`mover`") && e.contains("position") && e.contains("accel.leaping"), "{e}");
        scene.accel.leaping = Leaping::Off;
        scene.accel.skipping = Skipping::Tf;
        let e = check_accelerations(&THINNER, &scene).unwrap_err().to_string();
        assert!(e.contains("`thinner`") && e.contains("density") && e.contains("accel.skipping"), "{e}");
        // Colour stages keep both exact (tests/solid_texture.rs shows the images identical).
        assert!(check_accelerations(&solid_texture::DEF, &scene).is_ok());
        assert!(check_accelerations(&depth_cue::DEF, &scene).is_ok());
    }

    /// Keys may change every uniform but `texture_params`: perturbing any other leaves every
    /// texture and the TF of every registered effect as they were, and perturbing one of
    /// those changes one.
    #[test]
    fn texture_params_lists_exactly_the_uniforms_texture_builders_read() {
        for def in REGISTRY {
            // Int parameters at their minimum: the smallest blocks, quick to build.
            let base = Values(
                def.params
                    .iter()
                    .map(|p| match p.kind {
                        ParamKind::Int { min, .. } => (p.name, Value::Int(min)),
                        _ => (p.name, p.default_value()),
                    })
                    .collect(),
            );
            // What is prepared from the values: the textures, and the TF the effect changes.
            let build = |v: &Values| -> Vec<Vec<f32>> {
                // Opaque everywhere, so that a change of opacity shows.
                let mut tf = crate::classify::TransferFunction {
                    name: "opaque".into(),
                    entries: vec![[1.0; 4]; crate::classify::tf::TF_SIZE],
                };
                (def.transfer)(v, &mut tf);
                (def.textures)(v)
                    .iter()
                    .map(|d| (def.build_texture)(d, v).texels)
                    .chain(std::iter::once(tf.entries.iter().flatten().copied().collect()))
                    .collect()
            };
            // The defaults, and each enum option on its own (a prepared parameter may matter
            // only under one: lumpy fire's `lump`). Options that need a file path are left out.
            let mut configs = vec![base.clone()];
            for p in def.params {
                if let ParamKind::Enum { options, .. } = p.kind {
                    for o in options.iter().filter(|o| !["file", "image", "normal"].contains(o)) {
                        let mut v = base.clone();
                        v.0.iter_mut().find(|(n, _)| *n == p.name).unwrap().1 = Value::Enum(o);
                        configs.push(v);
                    }
                }
            }
            for p in def.params.iter().filter(|p| p.uniform()) {
                let moved = match (p.kind, &p.default_value()) {
                    (ParamKind::Float { min, max, .. }, Value::Float(f)) => {
                        Value::Float(if *f < 0.5 * (min + max) { (f + (max - f).min(1.0)).min(max) } else { min })
                    }
                    (_, Value::Vec3(v)) => Value::Vec3(v.map(|x| if x < 0.5 { x + 0.5 } else { x - 0.5 })),
                    other => unreachable!("{other:?}"),
                };
                let changed = configs.iter().any(|c| {
                    let mut v = c.clone();
                    v.0.iter_mut().find(|(n, _)| *n == p.name).unwrap().1 = moved.clone();
                    build(&v) != build(c)
                });
                let listed = texture_params(def).contains(&p.name);
                assert_eq!(
                    changed, listed,
                    "`{}`.{}: what is prepared changed = {changed}, listed in `prepared` = {listed}",
                    def.kind, p.name
                );
            }
        }
    }

    #[test]
    fn struct_names_are_camel_case() {
        assert_eq!(depth_cue::DEF.struct_name(), "DepthCueParams");
    }
}
