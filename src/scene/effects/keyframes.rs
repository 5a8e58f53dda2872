//! Key-framed effect parameters (thesis Sect. 4.4.3: "varying parameters to the hypertexture
//! DMF function at precise intervals ... analogous to key-frame animation"). An effect's
//! `[[effects.keys]]` entries each give a `time` (seconds of scene time, strictly increasing)
//! and values of some of its uniform parameters (float, vec3, colour), reached from the
//! previous key that names the same parameter by `interpolation = "linear"` (the default) or
//! `"smooth"` (smoothstep). Before a parameter's first key and after its last, its end values
//! hold; a parameter no key names keeps its base value. Compile-time parameters (int, bool,
//! enum: they select code), files and the parameters a texture builder reads are refused in a
//! key by name: the renderer is built once and only its uniforms change between frames.
//!
//! `at` gives the values at a scene time; `crate::scene::effects::active` hands them to the
//! GPU uniforms and to the f64 twin alike, so the reference stays exact at every frame.

use super::params::{ParamDef, ParamKind, Value, Values};
use super::{EffectDef, EffectError, Hint, When};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// How a key is reached from the previous key of the same parameter.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Interpolation {
    /// Constant rate: v = (1 - u) a + u b.
    #[default]
    Linear,
    /// Smoothstep, 3u^2 - 2u^3: zero rate at both keys (an ease in and out).
    Smooth,
}

impl Interpolation {
    /// The weight of the later key at the fraction `u` in [0, 1] of the way between the two.
    pub fn weight(self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        match self {
            Interpolation::Linear => u,
            Interpolation::Smooth => u * u * (3.0 - 2.0 * u),
        }
    }
}

/// One `[[effects.keys]]` entry as written: its time, how it is reached, and values of some of
/// the effect's parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Key {
    pub time: f64,
    #[serde(default)]
    pub interpolation: Interpolation,
    #[serde(flatten)]
    pub params: BTreeMap<String, toml::Value>,
}

/// A key with its values checked against the parameters' kinds and ranges.
#[derive(Clone, Debug, PartialEq)]
pub struct Resolved {
    pub time: f64,
    pub interpolation: Interpolation,
    pub values: Vec<(&'static str, Value)>,
}

impl Resolved {
    fn get(&self, name: &str) -> Option<&Value> {
        self.values.iter().find(|(n, _)| *n == name).map(|(_, v)| v)
    }
}

/// The scene times a key may have (the scene's own `time` range).
pub const MAX_TIME: f64 = 1e6;

/// Interior times at which the cross-parameter check is also evaluated between two keys:
/// parameters reached by different interpolations (or keyed at different times) need not
/// keep a relation that holds at both keys.
const CHECKS_BETWEEN_KEYS: usize = 64;

/// Why a key may not name `p` (what the parameter is), or None when it may (a uniform no
/// texture builder reads).
fn refusal(def: &EffectDef, p: &ParamDef) -> Option<&'static str> {
    Some(match p.kind {
        ParamKind::Int { .. } => "an integer parameter, which selects code (a #define of the shader variant)",
        ParamKind::Bool { .. } => "a true/false parameter, which selects code (a #define of the shader variant)",
        ParamKind::Enum { .. } => "a choice, which selects code (a #define of the shader variant)",
        ParamKind::Path { .. } => "a file, read once when the renderer is built",
        _ if super::texture_params(def).contains(&p.name) => {
            "read by the effect's texture builder, and the textures are built once with the renderer"
        }
        _ if def.rates.contains(&p.name) => {
            "a rate the effect multiplies by the scene time (keyed, rate(t) * t would jump): key the offset, \
             rotation or phase it drives instead"
        }
        _ => return None,
    })
}

/// Check every key of an effect: times finite, within the scene's range and strictly
/// increasing; each named parameter known, keyable and in range. Err: its `param()` is the
/// key path below the effect, e.g. `keys[1].octaves`.
pub fn resolve(def: &EffectDef, keys: &[Key]) -> Result<Vec<Resolved>, EffectError> {
    let mut out: Vec<Resolved> = Vec::with_capacity(keys.len());
    for (k, key) in keys.iter().enumerate() {
        let at = |p: &str| format!("keys[{k}].{p}");
        if !(key.time.is_finite() && key.time.abs() <= MAX_TIME) {
            return Err(EffectError::KeyTime { param: at("time"), time: key.time });
        }
        if let Some(prev) = out.last() {
            if key.time <= prev.time {
                return Err(EffectError::KeyOrder {
                    param: at("time"),
                    time: key.time,
                    previous: k - 1,
                    previous_time: prev.time,
                });
            }
        }
        if key.params.is_empty() {
            return Err(EffectError::EmptyKey { param: format!("keys[{k}]"), time: key.time });
        }
        let mut values = Vec::new();
        for (name, v) in &key.params {
            let Some(p) = def.params.iter().find(|p| p.name == name) else {
                let mut known: Vec<&str> = def.params.iter().map(|p| p.name).collect();
                known.extend(["time", "interpolation"]);
                let hint = super::suggest(name, known.iter().copied()).map(Hint::Suggest).unwrap_or(Hint::None);
                return Err(EffectError::UnknownParam { param: at(name), kind: def.kind, name: name.clone(), hint });
            };
            if let Some(what) = refusal(def, p) {
                return Err(EffectError::NotKeyable { param: at(name), name: p.name, what });
            }
            values.push((p.name, p.parse(v).map_err(|why| EffectError::Value { param: at(name), why })?));
        }
        out.push(Resolved { time: key.time, interpolation: key.interpolation, values });
    }
    Ok(out)
}

/// `a` to `b` by the weight `w` of `b`, exact at both ends and never outside [a, b].
fn mix(a: f64, b: f64, w: f64) -> f64 {
    ((1.0 - w) * a + w * b).clamp(a.min(b), a.max(b))
}

fn mix_value(a: &Value, b: &Value, w: f64) -> Value {
    match (a, b) {
        (Value::Float(a), Value::Float(b)) => Value::Float(mix(*a, *b, w)),
        (Value::Vec3(a), Value::Vec3(b)) => Value::Vec3([0, 1, 2].map(|i| mix(a[i], b[i], w))),
        (a, b) => unreachable!("keys hold uniforms only: {a:?} {b:?}"),
    }
}

/// One parameter at time `t` over its keys (those that name it, in time order).
fn track_at(track: &[(f64, Interpolation, &Value)], t: f64) -> Value {
    let (first, last) = (track[0], track[track.len() - 1]);
    if t <= first.0 {
        return first.2.clone();
    }
    if t >= last.0 {
        return last.2.clone();
    }
    let i = track.partition_point(|(time, _, _)| *time <= t);
    let ((t0, _, a), (t1, mode, b)) = (track[i - 1], track[i]);
    mix_value(a, b, mode.weight((t - t0) / (t1 - t0)))
}

/// The values at scene time `t`: each keyed parameter interpolated between its own keys
/// (holding the end values outside them), every other one its base value.
pub fn at(base: &Values, keys: &[Resolved], t: f64) -> Values {
    Values(
        base.0
            .iter()
            .map(|(name, v)| {
                let track: Vec<(f64, Interpolation, &Value)> =
                    keys.iter().filter_map(|k| k.get(name).map(|v| (k.time, k.interpolation, v))).collect();
                (*name, if track.is_empty() { v.clone() } else { track_at(&track, t) })
            })
            .collect(),
    )
}

/// The times at which `check` must hold for an animation: every key's, and between each two
/// keys `CHECKS_BETWEEN_KEYS` evenly spaced ones; each with the index of the key it is at or
/// leads to, and whether it is the key's own time.
fn check_times(keys: &[Resolved]) -> Vec<(usize, bool, f64)> {
    let mut out: Vec<(usize, bool, f64)> = keys.iter().enumerate().map(|(k, key)| (k, true, key.time)).collect();
    for (k, pair) in keys.windows(2).enumerate() {
        let (a, b) = (pair[0].time, pair[1].time);
        out.extend(
            (1..CHECKS_BETWEEN_KEYS).map(|j| (k + 1, false, a + (b - a) * j as f64 / CHECKS_BETWEEN_KEYS as f64)),
        );
    }
    out
}

/// The effect's cross-parameter check (`EffectDef::check`) at every key and between keys.
/// Err: `EffectError::KeyedCheck`, its `param` `keys[k].PARAM` where key k names the parameter
/// at fault, `keys[k]` otherwise, its `when` at which key (or between which keys).
pub fn check(def: &EffectDef, base: &Values, keys: &[Resolved]) -> Result<(), EffectError> {
    for (k, own, t) in check_times(keys) {
        let Err((p, message)) = (def.check)(&at(base, keys, t)) else { continue };
        let key = &keys[k];
        let param = if own && key.get(p).is_some() { format!("keys[{k}].{p}") } else { format!("keys[{k}]") };
        let when = if own {
            When::AtKey { key: k, time: t }
        } else {
            When::Between { key: k, from: keys[k - 1].time, to: key.time, time: t }
        };
        return Err(EffectError::KeyedCheck { param, when, message });
    }
    Ok(())
}

/// The keys with their values written as the parameters' kinds hold them (what
/// `--print-scene` prints, so that a scene and its print compare equal).
pub fn canonical(keys: &[Resolved]) -> Vec<Key> {
    keys.iter()
        .map(|k| Key {
            time: k.time,
            interpolation: k.interpolation,
            params: k.values.iter().filter_map(|(n, v)| Some((n.to_string(), v.to_toml()?))).collect(),
        })
        .collect()
}

/// The times of the keys, in order: where an extreme of a parameter over the animation lies.
pub fn times(keys: &[Resolved]) -> Vec<f64> {
    keys.iter().map(|k| k.time).collect()
}

#[cfg(test)]
mod tests {
    use super::super::{find, hypertexture, solid_texture};
    use super::*;

    fn key(time: f64, interpolation: Interpolation, params: &[(&str, toml::Value)]) -> Key {
        Key { time, interpolation, params: params.iter().map(|(n, v)| (n.to_string(), v.clone())).collect() }
    }

    fn f(x: f64) -> toml::Value {
        toml::Value::Float(x)
    }

    fn base() -> Values {
        Values(hypertexture::DEF.params.iter().map(|p| (p.name, p.default_value())).collect())
    }

    /// (the key path, the message) of an error.
    fn pair(e: EffectError) -> (String, String) {
        (e.param().expect("a key error names its key").to_string(), e.to_string())
    }

    fn resolved(keys: &[Key]) -> Vec<Resolved> {
        resolve(&hypertexture::DEF, keys).unwrap_or_else(|e| panic!("{e:?}"))
    }

    #[test]
    fn linear_keys_interpolate_at_a_constant_rate_and_hit_the_keys_exactly() {
        let keys = resolved(&[
            key(0.0, Interpolation::Linear, &[("r_o", f(0.55))]),
            key(2.0, Interpolation::Linear, &[("r_o", f(0.35))]),
        ]);
        let r_o = |t: f64| at(&base(), &keys, t).float("r_o");
        assert_eq!(r_o(0.0), 0.55);
        assert_eq!(r_o(2.0), 0.35);
        assert!((r_o(1.0) - 0.45).abs() < 1e-15, "{}", r_o(1.0));
        assert!((r_o(0.5) - 0.50).abs() < 1e-15, "{}", r_o(0.5));
        assert!((r_o(1.5) - 0.40).abs() < 1e-15, "{}", r_o(1.5));
    }

    #[test]
    fn smooth_keys_follow_smoothstep() {
        assert_eq!(Interpolation::Smooth.weight(0.0), 0.0);
        assert_eq!(Interpolation::Smooth.weight(1.0), 1.0);
        assert_eq!(Interpolation::Smooth.weight(0.5), 0.5);
        assert!((Interpolation::Smooth.weight(0.25) - 0.15625).abs() < 1e-15);
        let keys = resolved(&[
            key(1.0, Interpolation::Linear, &[("bias", f(0.2))]),
            key(3.0, Interpolation::Smooth, &[("bias", f(0.6))]),
        ]);
        let bias = |t: f64| at(&base(), &keys, t).float("bias");
        // u = 0.25 of the way: smoothstep 0.15625.
        assert!((bias(1.5) - (0.2 + 0.4 * 0.15625)).abs() < 1e-15, "{}", bias(1.5));
        assert!((bias(2.0) - 0.4).abs() < 1e-15);
        // Zero rate at the keys: nearly the key's value just after it, unlike linear.
        assert!((bias(1.01) - 0.2).abs() < 1e-4);
        // The later key's interpolation is how it is reached: linear from 3 onward has no
        // further key, so the end value holds.
        assert_eq!(bias(5.0), 0.6);
    }

    #[test]
    fn end_values_hold_outside_the_keys_and_unkeyed_parameters_keep_their_base() {
        let keys = resolved(&[
            key(
                1.0,
                Interpolation::Linear,
                &[("r_o", f(0.5)), ("offset", toml::Value::try_from([0.0, 1.0, 0.0]).unwrap())],
            ),
            key(
                2.0,
                Interpolation::Linear,
                &[("r_o", f(0.4)), ("offset", toml::Value::try_from([0.0, 3.0, 2.0]).unwrap())],
            ),
        ]);
        let b = base();
        assert_eq!(at(&b, &keys, -10.0).float("r_o"), 0.5);
        assert_eq!(at(&b, &keys, 1.0).float("r_o"), 0.5);
        assert_eq!(at(&b, &keys, 99.0).float("r_o"), 0.4);
        assert_eq!(at(&b, &keys, 1.5).vec3("offset"), [0.0, 2.0, 1.0]);
        for t in [-1.0, 1.5, 7.0] {
            let v = at(&b, &keys, t);
            assert_eq!(v.float("r_i"), b.float("r_i"), "a parameter no key names keeps its base");
            assert_eq!(v.choice("dmf"), b.choice("dmf"));
        }
        assert_eq!(at(&b, &[], 3.0), b, "no keys: the base values at every time");
    }

    #[test]
    fn a_parameter_interpolates_between_the_keys_that_name_it() {
        // bias is named at 0 and 4 only: at the middle key (2) it is halfway, not held.
        let keys = resolved(&[
            key(0.0, Interpolation::Linear, &[("bias", f(0.2)), ("r_o", f(0.5))]),
            key(2.0, Interpolation::Linear, &[("r_o", f(0.3))]),
            key(4.0, Interpolation::Smooth, &[("bias", f(0.6))]),
        ]);
        let b = base();
        assert!((at(&b, &keys, 2.0).float("bias") - 0.4).abs() < 1e-15);
        // r_o, named at 0 and 2, holds after 2.
        assert_eq!(at(&b, &keys, 3.0).float("r_o"), 0.3);
        // bias reaches 4 by key 4's smoothstep, from 0.
        assert!((at(&b, &keys, 1.0).float("bias") - (0.2 + 0.4 * 0.15625)).abs() < 1e-15);
    }

    #[test]
    fn keys_are_refused_by_name_out_of_order_compile_time_or_out_of_range() {
        let e = resolve(
            &hypertexture::DEF,
            &[key(2.0, Interpolation::Linear, &[("r_o", f(0.5))]), key(1.0, Interpolation::Linear, &[("r_o", f(0.4))])],
        )
        .unwrap_err();
        let e = pair(e);
        assert_eq!(e.0, "keys[1].time");
        assert!(e.1.contains("strictly increasing"), "{}", e.1);
        let e = resolve(
            &hypertexture::DEF,
            &[key(0.0, Interpolation::Linear, &[("r_o", f(0.5))]), key(0.0, Interpolation::Linear, &[("r_o", f(0.4))])],
        )
        .unwrap_err();
        let e = pair(e);
        assert_eq!(e.0, "keys[1].time", "equal times are refused too");
        let e =
            resolve(&hypertexture::DEF, &[key(0.0, Interpolation::Linear, &[("octaves", toml::Value::Integer(3))])])
                .unwrap_err();
        let e = pair(e);
        assert_eq!(e.0, "keys[0].octaves");
        assert!(e.1.contains("selects code"), "{}", e.1);
        let e = resolve(&hypertexture::DEF, &[key(0.0, Interpolation::Linear, &[("dmf", "fur".into())])]).unwrap_err();
        let e = pair(e);
        assert_eq!(e.0, "keys[0].dmf");
        let e = resolve(&hypertexture::DEF, &[key(0.0, Interpolation::Linear, &[("bias", f(1.5))])]).unwrap_err();
        let e = pair(e);
        assert_eq!(e.0, "keys[0].bias");
        assert!(e.1.contains("outside"), "{}", e.1);
        let e = resolve(&hypertexture::DEF, &[key(0.0, Interpolation::Linear, &[("r_oo", f(0.5))])]).unwrap_err();
        let e = pair(e);
        assert_eq!(e.0, "keys[0].r_oo");
        assert!(e.1.contains("did you mean `r_o`"), "{}", e.1);
        let e = resolve(&hypertexture::DEF, &[key(f64::NAN, Interpolation::Linear, &[("r_o", f(0.5))])]).unwrap_err();
        let e = pair(e);
        assert_eq!(e.0, "keys[0].time");
        let e = resolve(&hypertexture::DEF, &[key(1.0, Interpolation::Linear, &[])]).unwrap_err();
        let e = pair(e);
        assert_eq!(e.0, "keys[0]");
        // A uniform the texture builder reads (the pre-computed block's extent in cells).
        let solid = find("solid-texture").unwrap();
        let e = resolve(solid, &[key(0.0, Interpolation::Linear, &[("cells", f(8.0))])]).unwrap_err();
        let e = pair(e);
        assert_eq!(e.0, "keys[0].cells");
        assert!(e.1.contains("texture builder"), "{}", e.1);
        assert!(resolve(&solid_texture::DEF, &[key(0.0, Interpolation::Linear, &[("scale", f(8.0))])]).is_ok());
    }

    #[test]
    fn the_cross_parameter_check_holds_at_every_key_and_between_them() {
        let b = base();
        // r_i = 0.59 (base) against r_o keyed up to 0.6 at key 1.
        let keys = resolved(&[
            key(0.0, Interpolation::Linear, &[("r_o", f(0.5))]),
            key(1.0, Interpolation::Linear, &[("r_o", f(0.6))]),
        ]);
        let e = check(&hypertexture::DEF, &b, &keys).unwrap_err();
        let e = pair(e);
        assert_eq!(e.0, "keys[1]");
        assert!(e.1.starts_with("at keys[1] (time 1): r_i = 0.59 is below r_o = 0.6"), "{}", e.1);
        // Key 1 names r_i: the error names it there.
        let keys = resolved(&[
            key(0.0, Interpolation::Linear, &[("r_i", f(0.59)), ("r_o", f(0.3))]),
            key(1.0, Interpolation::Linear, &[("r_i", f(0.2))]),
        ]);
        assert_eq!(pair(check(&hypertexture::DEF, &b, &keys).unwrap_err()).0, "keys[1].r_i");
        // Every key holds r_i >= r_o (at key 1, r_o is 0.295), but r_i falls linearly to key 1
        // while r_o lags by smoothstep toward key 2: between keys 0 and 1 r_o passes r_i.
        let keys = resolved(&[
            key(0.0, Interpolation::Linear, &[("r_i", f(0.6)), ("r_o", f(0.59))]),
            key(1.0, Interpolation::Linear, &[("r_i", f(0.3))]),
            key(2.0, Interpolation::Smooth, &[("r_o", f(0.0))]),
        ]);
        for k in &keys {
            let v = at(&b, &keys, k.time);
            assert!(v.float("r_i") >= v.float("r_o"), "key at {} holds", k.time);
        }
        let e = pair(check(&hypertexture::DEF, &b, &keys).unwrap_err());
        assert!(e.1.starts_with("between keys[0] (time 0) and keys[1] (time 1), at time"), "{}", e.1);
        let ok = resolved(&[
            key(0.0, Interpolation::Linear, &[("r_o", f(0.55))]),
            key(2.0, Interpolation::Smooth, &[("r_o", f(0.35)), ("bias", f(0.7))]),
        ]);
        assert!(check(&hypertexture::DEF, &b, &ok).is_ok());
    }

    #[test]
    fn canonical_keys_write_numbers_as_the_kinds_hold_them() {
        let keys = resolved(&[key(0.0, Interpolation::Smooth, &[("r_o", toml::Value::Integer(0))])]);
        let c = canonical(&keys);
        assert_eq!(c[0].params["r_o"], f(0.0));
        assert_eq!(c[0].interpolation, Interpolation::Smooth);
        assert_eq!(resolved(&c), keys);
        assert_eq!(times(&keys), vec![0.0]);
    }
}
