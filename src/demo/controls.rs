//! The demo's controls as plain functions of the scene, so that the keyboard, the scripted
//! `--keys` and the tests drive one code path. The thesis's test environment (Sect. 3.4,
//! Fig 3.18) had trackball rotation and live changes of the TF, the sample frequency, the
//! lighting and the iso-value; these are those, plus technique, classification, effects,
//! ERT and leaping.

use crate::classify::iso::IsoSurface;
use crate::classify::tf::PRESETS;
use crate::render::shared::shininess_needs_new_pipelines;
use crate::scene::camera::Projection;
use crate::scene::{effects, Classification, EffectSpec, Leaping, Scene, Technique};

/// The controls, in the form `--help` and the README print.
pub const CONTROLS: &str = "\
Controls:
  left drag            rotate (orbit trackball: yaw and pitch)
  right drag           pan
  wheel                zoom
  1 / 2 / 3            technique: IOS / OOP / IOM
  c                    classification: post -> pre -> iso -> multi-iso -> mip -> minip -> post
  e                    effects: none -> each registered effect in turn -> none
  [ / ]                samples / 2, * 2
  , / .                iso-value - 0.02, + 0.02
  arrow keys           light direction (15 degrees a press)
  t                    next TF preset
  - / =                TF opacity scale / 1.25, * 1.25
  r                    toggle early ray termination (0.98 <-> off)
  l                    toggle distance-field leaping (IOS, IOM iso)
  v                    toggle orthographic / perspective
  0                    reset the view (camera and light of the scene as loaded)
  space / k            pause / resume the scene time (a scene with effects plays it, thesis 4.4)
  f                    pause and step the scene time one frame (1/30 s)
  s                    save a screenshot of the presented image (voltex-demo-N.png)
  p                    print the current scene as TOML (reproduce with `voltex render`)
  g                    show / hide the panel (TF editor, scene choices, cost plots)
  h                    print these controls
  q / Escape           quit";

/// What a key asks for beyond a scene change.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Pause or resume the scene clock (`super::clock`).
    PlayPause,
    /// Pause the scene clock and step it one frame.
    Step,
    Screenshot,
    PrintScene,
    /// Show or hide the panel.
    TogglePanel,
    Help,
    Quit,
}

/// What a key did.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Not a control.
    Ignored,
    /// The scene changed to this (already validated); `describe` says how.
    Scene(Box<Scene>, String),
    /// The change would make an invalid scene: the scene is kept, this says why.
    Refused(String),
    Command(Command),
}

/// Apply the key named `key` (a character such as "c", or a winit named key such as
/// "ArrowUp", "Escape") to `scene`. `initial` is the scene as loaded (for reset).
pub fn key(scene: &Scene, initial: &Scene, key: &str) -> Outcome {
    let mut s = scene.clone();
    let what: String = match key {
        "1" | "2" | "3" => {
            s.technique = match key {
                "1" => Technique::Ios,
                "2" => Technique::Oop,
                _ => Technique::Iom,
            };
            format!("technique {:?}", s.technique)
        }
        "c" => {
            s.classification = match s.classification {
                Classification::Post => Classification::Pre,
                Classification::Pre => Classification::Iso,
                Classification::Iso => Classification::MultiIso,
                Classification::MultiIso => Classification::Mip,
                Classification::Mip => Classification::Minip,
                Classification::Minip => Classification::Post,
            };
            if s.classification == Classification::MultiIso && s.isos.is_empty() {
                // Two nested surfaces around the iso-value, the outer one translucent.
                let lo = (s.iso - 0.15).clamp(0.0, 1.0);
                s.isos = vec![
                    IsoSurface { value: lo, front: [0.9, 0.6, 0.4], back: None, opacity: 0.4 },
                    IsoSurface { value: s.iso, front: s.iso_color, back: None, opacity: 1.0 },
                ];
            }
            format!("classification {:?}", s.classification)
        }
        "e" => {
            let now = s.effects.first().and_then(|e| effects::REGISTRY.iter().position(|d| d.kind == e.kind));
            let next = match now {
                None => Some(0),
                Some(i) if i + 1 < effects::REGISTRY.len() => Some(i + 1),
                Some(_) => None,
            };
            s.effects = next.map(|i| EffectSpec::new(effects::REGISTRY[i].kind)).into_iter().collect();
            match next {
                Some(i) => format!("effect {}", effects::REGISTRY[i].kind),
                None => "no effects".into(),
            }
        }
        "[" | "]" => {
            let n = if key == "]" { s.samples.saturating_mul(2) } else { s.samples / 2 };
            // The scene's own range (samples = 65536 stays there; it used to drop to 4096).
            s.samples = n.clamp(8, 65536);
            format!("{} samples", s.samples)
        }
        "," | "." => {
            let d = if key == "." { 0.02 } else { -0.02 };
            s.iso = ((s.iso + d) * 1000.0).round().clamp(0.0, 1000.0) / 1000.0;
            format!("iso-value {}", s.iso)
        }
        "ArrowLeft" | "ArrowRight" | "ArrowUp" | "ArrowDown" => {
            let (yaw, pitch) = match key {
                "ArrowLeft" => (-15f64, 0.0),
                "ArrowRight" => (15.0, 0.0),
                "ArrowUp" => (0.0, 15.0),
                _ => (0.0, -15.0),
            };
            s.light.direction = rotate_direction(s.light.direction, yaw, pitch);
            let d = s.light.direction;
            format!("light direction [{:.2}, {:.2}, {:.2}]", d[0], d[1], d[2])
        }
        "t" => {
            let i = PRESETS.iter().position(|p| p.0 == s.tf).map(|i| (i + 1) % PRESETS.len()).unwrap_or(0);
            s.tf = PRESETS[i].0.to_string();
            format!("TF {}", s.tf)
        }
        "-" | "=" => {
            let k = if key == "=" { 1.25 } else { 0.8 };
            s.tf_opacity = ((s.tf_opacity * k) * 1e4).round().clamp(1.0, 64e4) / 1e4;
            format!("TF opacity scale {}", s.tf_opacity)
        }
        "r" => {
            s.accel.ert = if s.accel.ert < 1.0 { 1.0 } else { 0.98 };
            format!("ERT {}", if s.accel.ert < 1.0 { "0.98" } else { "off" })
        }
        "l" => {
            s.accel.leaping = match s.accel.leaping {
                Leaping::Off => Leaping::Distance,
                Leaping::Distance => Leaping::Off,
            };
            format!("leaping {:?}", s.accel.leaping)
        }
        "v" => {
            s.camera.projection = match s.camera.projection {
                Projection::Orthographic => Projection::Perspective,
                Projection::Perspective => Projection::Orthographic,
            };
            format!("projection {:?}", s.camera.projection)
        }
        "0" => {
            s.camera = initial.camera.clone();
            s.light = initial.light.clone();
            "view reset".into()
        }
        "Space" | " " | "k" => return Outcome::Command(Command::PlayPause),
        "f" => return Outcome::Command(Command::Step),
        "s" => return Outcome::Command(Command::Screenshot),
        "p" => return Outcome::Command(Command::PrintScene),
        "g" => return Outcome::Command(Command::TogglePanel),
        "h" => return Outcome::Command(Command::Help),
        "q" | "Escape" => return Outcome::Command(Command::Quit),
        _ => return Outcome::Ignored,
    };
    finish(s, what, matches!(key, "1" | "2" | "3" | "c"))
}

/// A changed scene `s` (by a key or the panel), validated: the scene with `what` it did, or
/// refused with the key at fault. When `switching` technique or classification, the options
/// that only the old one had (leaping, TF skipping, IOM's back-to-front order) are turned
/// off, saying so, rather than refused.
pub fn finish(mut s: Scene, what: String, switching: bool) -> Outcome {
    let mut what = what;
    for _ in 0..4 {
        match s.validate() {
            Ok(()) => return Outcome::Scene(Box::new(s), what),
            Err(e) if switching && ["accel.leaping", "accel.skipping", "iom.order"].contains(&e.key.as_str()) => {
                match e.key.as_str() {
                    "accel.leaping" => s.accel.leaping = Leaping::Off,
                    "accel.skipping" => s.accel.skipping = crate::scene::Skipping::Off,
                    _ => s.iom.order = crate::scene::IomOrder::FrontToBack,
                }
                what = format!("{what} ({} turned off: {})", e.key, e.message);
            }
            Err(e) => return Outcome::Refused(format!("{what}: refused, {}: {}", e.key, e.message)),
        }
    }
    Outcome::Refused(format!("{what}: refused"))
}

/// Rotate a view-space direction by `yaw` degrees about the view's up axis and `pitch`
/// degrees about its right axis, keeping its length.
fn rotate_direction(d: [f64; 3], yaw: f64, pitch: f64) -> [f64; 3] {
    let v = glam::DVec3::from(d);
    let len = v.length().max(1e-9);
    let r = glam::DQuat::from_rotation_y(yaw.to_radians()) * glam::DQuat::from_rotation_x(-pitch.to_radians());
    let out = (r * v).normalize() * len;
    out.to_array()
}

/// Mouse drag in pixels: rotate by 0.4 degrees a pixel (pitch clamped to +-89).
pub fn orbit(scene: &mut Scene, dx: f64, dy: f64) {
    scene.camera.yaw = (scene.camera.yaw + 0.4 * dx).rem_euclid(360.0);
    scene.camera.pitch = (scene.camera.pitch + 0.4 * dy).clamp(-89.0, 89.0);
}

/// Right drag: pan by the drag in view-space world units (the visible height is about
/// 1.8 / zoom at zoom 1).
pub fn pan(scene: &mut Scene, dx: f64, dy: f64, window_height: u32) {
    let k = 1.8 / scene.camera.zoom / window_height.max(1) as f64;
    let p = &mut scene.camera.pan;
    p[0] = (p[0] - dx * k).clamp(-100.0, 100.0);
    p[1] = (p[1] + dy * k).clamp(-100.0, 100.0);
}

/// Wheel: zoom by 10% a notch, within [0.05, 50].
pub fn zoom(scene: &mut Scene, notches: f64) {
    scene.camera.zoom = (scene.camera.zoom * 1.1f64.powf(notches)).clamp(0.05, 50.0);
}

/// Whether going from `old` to `new` needs a new renderer (tables, shader variants or
/// resources differ), or only new uniforms (camera, light and the scene time, which moves
/// the effects' keys: keys never name what needs a new renderer), except a specular exponent
/// the renderer compiles into its pipelines (`render::shared::shininess_needs_new_pipelines`).
pub fn needs_rebuild(old: &Scene, new: &Scene) -> bool {
    if shininess_needs_new_pipelines(old.light.shininess, new.light.shininess) {
        return true;
    }
    let mut a = old.clone();
    a.camera = new.camera.clone();
    a.light = new.light.clone();
    a.time = new.time;
    uniform_params_of(&mut a, new);
    a != *new
}

/// Whether going from `old` to `new` changes only the TF (`tf`, `tf_opacity`) besides what
/// needs no rebuild: then the TF texture and the tables built from it are rebuilt in the
/// renderer, never its pipelines.
pub fn tf_only(old: &Scene, new: &Scene) -> bool {
    let mut a = new.clone();
    a.tf = old.tf.clone();
    a.tf_opacity = old.tf_opacity;
    !needs_rebuild(old, &a) && (old.tf != new.tf || old.tf_opacity != new.tf_opacity)
}

/// Give `a`'s effects `b`'s values of the parameters the renderer takes as uniforms every
/// frame (float, vec3 and colour, not read at preparation), where both name the same effects:
/// a slider on those needs no new renderer.
fn uniform_params_of(a: &mut Scene, b: &Scene) {
    if a.effects.len() != b.effects.len() {
        return;
    }
    for (ea, eb) in a.effects.iter_mut().zip(&b.effects) {
        let Some(def) = effects::find(&ea.kind) else { continue };
        if ea.kind != eb.kind {
            continue;
        }
        for p in def.params.iter().filter(|p| p.uniform() && !def.prepared.contains(&p.name)) {
            match eb.params.get(p.name) {
                Some(v) => ea.params.insert(p.name.to_string(), v.clone()),
                None => ea.params.remove(p.name),
            };
        }
    }
}

/// Every key `key` acts on (what `--keys` accepts).
pub const KEYS: &[&str] = &[
    "1",
    "2",
    "3",
    "c",
    "e",
    "[",
    "]",
    ",",
    ".",
    "ArrowLeft",
    "ArrowRight",
    "ArrowUp",
    "ArrowDown",
    "t",
    "-",
    "=",
    "r",
    "l",
    "v",
    "0",
    "Space",
    "k",
    "f",
    "s",
    "p",
    "g",
    "h",
    "q",
    "Escape",
];

/// Scripted panel and mouse actions `--keys` accepts beside the keys, as `FRAME:VERB=ARGS`
/// (arguments separated by `/`), with what each does: the same calls the panel and the mouse
/// make, so a scripted session drives the code a user does.
pub const VERBS: &[(&str, &str)] = &[
    ("set", "set=KEY/VALUE: a scene choice of the panel (e.g. set=technique/oop)"),
    ("param", "param=I/NAME/VALUE: effect I's parameter NAME (a number, or r/g/b for a colour)"),
    ("tf-add", "tf-add=S/A: a TF point at scalar S, opacity A"),
    ("tf-move", "tf-move=I/S/A: TF point I dragged to scalar S, opacity A"),
    ("tf-del", "tf-del=I: TF point I deleted"),
    ("preset", "preset=NAME: the TF preset NAME into the editor"),
    ("drag", "drag=DX/DY: a left drag of the view by DX, DY pixels (interactive quality)"),
    ("release", "release: the mouse button released (full quality once the input stops)"),
    ("ui-mouse", "ui-mouse=X/Y/press|move|release: a left-button event at X, Y (egui points) into the panel"),
    ("save-scene", "save-scene: the panel's `save scene` button (--save-scene, or voltex-demo-scene.toml)"),
    ("save-tf", "save-tf: the panel's `save TF` button (beside the saved scene)"),
];

/// A `--keys` script that does not parse: the pair as written (`pair`) and what is wrong in it.
/// The message includes its cause's text.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ScriptError {
    #[error("--keys: `{pair}` is not FRAME:KEY (e.g. 10:c)")]
    NotFrameKey { pair: String },
    #[error("--keys: `{frame}` in `{pair}` is not a frame number ({source})")]
    BadFrame { frame: String, pair: String, source: std::num::ParseIntError },
    #[error("--keys: `{pair}` names no key")]
    NoKey { pair: String },
    #[error("--keys: `{key}` in `{pair}` is not a control; the keys are {} (see --help)", KEYS.join(" "))]
    UnknownKey { key: String, pair: String },
    #[error("--keys: `{verb}` in `{pair}` is not a scripted action; they are {}", VERBS.iter().map(|v| v.0).collect::<Vec<_>>().join(" "))]
    UnknownVerb { verb: String, pair: String },
}

/// Parse `--keys`: comma-separated `FRAME:KEY` pairs, e.g. "10:2,20:3,30:c".
pub fn parse_script(text: &str) -> Result<Vec<(u64, String)>, ScriptError> {
    text.split(',')
        .filter(|p| !p.trim().is_empty())
        .map(|p| {
            let pair = || p.to_string();
            let (f, k) = p.trim().split_once(':').ok_or_else(|| ScriptError::NotFrameKey { pair: pair() })?;
            let frame = f.parse::<u64>().map_err(|source| ScriptError::BadFrame {
                frame: f.to_string(),
                pair: pair(),
                source,
            })?;
            if k.is_empty() {
                return Err(ScriptError::NoKey { pair: pair() });
            }
            if let Some((verb, _)) = k.split_once('=') {
                if !VERBS.iter().any(|(v, _)| *v == verb) {
                    return Err(ScriptError::UnknownVerb { verb: verb.to_string(), pair: pair() });
                }
            } else if !KEYS.contains(&k) && !VERBS.iter().any(|(v, _)| *v == k) {
                return Err(ScriptError::UnknownKey { key: k.to_string(), pair: pair() });
            }
            Ok((frame, k.to_string()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apply(s: &Scene, k: &str) -> Scene {
        match key(s, s, k) {
            Outcome::Scene(n, _) => *n,
            other => panic!("{k}: {other:?}"),
        }
    }

    #[test]
    fn classification_cycles_through_all_six_and_seeds_valid_isos() {
        let s0 = Scene::default();
        let mut s = s0.clone();
        let mut seen = Vec::new();
        for _ in 0..6 {
            s = apply(&s, "c");
            s.validate().unwrap();
            seen.push(s.classification);
        }
        assert_eq!(
            seen,
            [
                Classification::Pre,
                Classification::Iso,
                Classification::MultiIso,
                Classification::Mip,
                Classification::Minip,
                Classification::Post
            ]
        );
        assert_eq!(s.isos.len(), 2);
    }

    #[test]
    fn camera_and_light_changes_keep_the_renderer_and_the_rest_rebuild_it() {
        let s = Scene::default();
        assert!(!needs_rebuild(&s, &apply(&s, "ArrowUp")));
        assert!(!needs_rebuild(&s, &apply(&s, "v")));
        let mut o = s.clone();
        orbit(&mut o, 30.0, -12.0);
        zoom(&mut o, 2.0);
        pan(&mut o, 5.0, 5.0, 512);
        assert!(!needs_rebuild(&s, &o));
        let later = Scene { time: 2.5, ..s.clone() };
        assert!(!needs_rebuild(&s, &later), "the scene time is a uniform");
        // A whole specular exponent is compiled into the pipelines; fractional ones stay a
        // uniform.
        let with = |m: f64| {
            let mut n = s.clone();
            n.light.shininess = m;
            n
        };
        assert!(needs_rebuild(&with(24.0), &with(30.0)));
        assert!(needs_rebuild(&with(20.5), &with(24.0)));
        assert!(needs_rebuild(&with(24.0), &with(20.5)));
        assert!(!needs_rebuild(&with(20.5), &with(21.25)));
        for k in ["Space", "k"] {
            assert_eq!(key(&s, &s, k), Outcome::Command(Command::PlayPause));
        }
        assert_eq!(key(&s, &s, "f"), Outcome::Command(Command::Step));
        assert_eq!(parse_script("3:k,4:f").unwrap(), vec![(3, "k".into()), (4, "f".into())]);
        for k in ["2", "c", "e", "]", ".", "t", "=", "r"] {
            let n = apply(&s, k);
            assert_ne!(n, s, "{k} changed nothing");
            assert!(needs_rebuild(&s, &n), "{k}");
        }
    }

    #[test]
    fn effects_cycle_back_to_none() {
        let s = Scene::default();
        let mut n = apply(&s, "e");
        assert_eq!(n.effects.len(), 1);
        for _ in 1..effects::REGISTRY.len() {
            n = apply(&n, "e");
        }
        assert!(apply(&n, "e").effects.is_empty());
    }

    #[test]
    fn invalid_changes_are_refused_with_the_key_at_fault() {
        // Leaping needs an iso-surface (post-classification has none).
        let s = Scene::default();
        match key(&s, &s, "l") {
            Outcome::Refused(m) => assert!(m.contains("accel.leaping"), "{m}"),
            other => panic!("{other:?}"),
        }
        assert_eq!(key(&s, &s, "F7"), Outcome::Ignored);
    }

    #[test]
    fn switching_away_turns_off_what_only_the_old_setting_had() {
        let mut s = Scene { classification: Classification::Iso, ..Scene::default() };
        s.accel.leaping = Leaping::Distance;
        s.validate().unwrap();
        let n = match key(&s, &s, "c") {
            Outcome::Scene(n, what) => {
                assert!(what.contains("accel.leaping turned off"), "{what}");
                *n
            }
            o => panic!("{o:?}"),
        };
        assert_eq!((n.classification, n.accel.leaping), (Classification::MultiIso, Leaping::Off));
        s.accel.skipping = crate::scene::Skipping::Tf;
        let n = apply(&s, "2");
        assert_eq!(
            (n.technique, n.accel.leaping, n.accel.skipping),
            (Technique::Oop, Leaping::Off, crate::scene::Skipping::Off)
        );
    }

    #[test]
    fn reset_restores_the_view_and_limits_hold() {
        let s0 = Scene::default();
        let mut s = s0.clone();
        orbit(&mut s, 1e6, 1e6);
        assert!(s.camera.pitch <= 89.0 && (0.0..360.0).contains(&s.camera.yaw));
        zoom(&mut s, 1e6);
        assert!(s.camera.zoom <= 50.0);
        let r = match key(&s, &s0, "0") {
            Outcome::Scene(n, _) => *n,
            o => panic!("{o:?}"),
        };
        assert_eq!(r.camera, s0.camera);
        let mut lo = s0.clone();
        for _ in 0..20 {
            lo = apply(&lo, "[");
        }
        assert_eq!(lo.samples, 8);
        let d = apply(&s0, "ArrowLeft").light.direction;
        let len = |v: [f64; 3]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((len(d) - len(s0.light.direction)).abs() < 1e-12);
    }

    #[test]
    fn scripts_parse_and_bad_ones_say_why() {
        assert_eq!(parse_script("10:2, 20:c").unwrap(), vec![(10, "2".into()), (20, "c".into())]);
        let e = parse_script("10").unwrap_err();
        assert_eq!(e, ScriptError::NotFrameKey { pair: "10".into() });
        assert!(e.to_string().contains("FRAME:KEY"), "{e}");
        let e = parse_script("x:c").unwrap_err();
        assert!(matches!(&e, ScriptError::BadFrame { frame, pair, .. } if frame == "x" && pair == "x:c"), "{e:?}");
        assert!(e.to_string().contains("frame number"), "{e}");
        assert_eq!(parse_script("1:").unwrap_err(), ScriptError::NoKey { pair: "1:".into() });
        let e = parse_script("1:zz").unwrap_err();
        assert_eq!(e, ScriptError::UnknownKey { key: "zz".into(), pair: "1:zz".into() });
        assert!(e.to_string().contains("`zz`"), "{e}");
        let mut s = Scene { samples: 65536, ..Scene::default() };
        s = apply(&s, "]");
        assert_eq!(s.samples, 65536, "] at the top of the range stays there");
    }
}
