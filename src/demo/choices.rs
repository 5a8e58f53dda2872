//! The scene choices the panel offers, as data: each a scene key, a widget kind and a typed
//! getter and setter through one number (an option's index, 0/1 for a switch). The panel
//! draws whatever this table holds, so a new choice is one row here and no panel code;
//! effects and their parameters come from the effect registry (`effects::REGISTRY`'s
//! `ParamDef`s) in the same way. Plain logic.

use crate::scene::{
    Classification, GradientEstimator, GradientPrecision, GradientStorage, Leaping, PreintLighting, Reconstruction,
    Scene, Skipping, Technique,
};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Widget {
    /// One of these options (the value is the index).
    Options(&'static [&'static str]),
    /// An integer in [min, max]; on a log scale when `log`.
    Int { min: f64, max: f64, log: bool },
    /// A number in [min, max]; on a log scale when `log`.
    Float { min: f64, max: f64, log: bool },
    /// On (1) or off (0).
    Switch,
}

pub struct Choice {
    /// The scene key (what the status line and `--set` call it).
    pub key: &'static str,
    /// Which group of the panel it sits in.
    pub group: &'static str,
    pub widget: Widget,
    pub get: fn(&Scene) -> f64,
    pub set: fn(&mut Scene, f64),
    /// Whether changing it switches the technique or classification, so that options only
    /// the old one had are turned off (as the keys `1`-`3` and `c` do).
    pub switching: bool,
}

fn idx<T: PartialEq + Copy>(all: &[T], v: T) -> f64 {
    all.iter().position(|x| *x == v).unwrap_or(0) as f64
}

fn pick<T: Copy>(all: &[T], v: f64) -> T {
    all[(v.max(0.0) as usize).min(all.len() - 1)]
}

const TECHNIQUES: [Technique; 3] = [Technique::Ios, Technique::Oop, Technique::Iom];
const CLASSIFICATIONS: [Classification; 6] = [
    Classification::Post,
    Classification::Pre,
    Classification::Iso,
    Classification::MultiIso,
    Classification::Mip,
    Classification::Minip,
];
/// Multi-iso surface k's value, the single iso-value where the scene has no surface k.
fn iso_value(s: &Scene, k: usize) -> f64 {
    s.isos.get(k).map(|i| i.value).unwrap_or(s.iso)
}

/// Set multi-iso surface k's value, adding surfaces up to k where the scene has fewer (each
/// a copy of the last, or of the single iso-surface's colour, half opaque).
fn set_iso_value(s: &mut Scene, k: usize, v: f64) {
    while s.isos.len() <= k {
        let next = s.isos.last().cloned().unwrap_or(crate::classify::iso::IsoSurface {
            value: s.iso,
            front: s.iso_color,
            back: None,
            opacity: 0.5,
        });
        s.isos.push(next);
    }
    s.isos[k].value = v.clamp(0.0, 1.0);
}

/// The light's direction (view space) as azimuth about the view's up axis and elevation
/// above the view plane, degrees: (0, 0) is the headlight.
fn light_angles(s: &Scene) -> (f64, f64) {
    let [x, y, z] = s.light.direction;
    let len = (x * x + y * y + z * z).sqrt().max(1e-12);
    (x.atan2(z).to_degrees(), (y / len).clamp(-1.0, 1.0).asin().to_degrees())
}

fn set_light_angles(s: &mut Scene, azimuth: f64, elevation: f64) {
    let (a, e) = (azimuth.to_radians(), elevation.to_radians());
    s.light.direction = [e.cos() * a.sin(), e.sin(), e.cos() * a.cos()];
}

const RECONSTRUCTIONS: [Reconstruction; 3] =
    [Reconstruction::Nearest, Reconstruction::Trilinear, Reconstruction::Tricubic];
const GRADIENT_STORAGE: [GradientStorage; 3] =
    [GradientStorage::Auto, GradientStorage::Interleaved, GradientStorage::Separate];
const GRADIENT_PRECISION: [GradientPrecision; 4] =
    [GradientPrecision::Auto, GradientPrecision::Unorm8, GradientPrecision::Unorm16, GradientPrecision::Float32];
const GRADIENTS: [GradientEstimator; 3] =
    [GradientEstimator::Central, GradientEstimator::Sobel, GradientEstimator::OnTheFly];
const PREINT_LIGHTING: [PreintLighting; 2] = [PreintLighting::Centre, PreintLighting::Weighted];
const LEAPING: [Leaping; 2] = [Leaping::Off, Leaping::Distance];
const SKIPPING: [Skipping; 2] = [Skipping::Off, Skipping::Tf];

fn on(v: f64) -> bool {
    v >= 0.5
}

/// Every scene choice the panel shows, in order.
pub const CHOICES: &[Choice] = &[
    Choice {
        key: "technique",
        group: "rendering",
        widget: Widget::Options(&["ios", "oop", "iom"]),
        get: |s| idx(&TECHNIQUES, s.technique),
        set: |s, v| s.technique = pick(&TECHNIQUES, v),
        switching: true,
    },
    Choice {
        key: "classification",
        group: "rendering",
        widget: Widget::Options(&["post", "pre", "iso", "multi-iso", "mip", "minip"]),
        get: |s| idx(&CLASSIFICATIONS, s.classification),
        set: |s, v| s.classification = pick(&CLASSIFICATIONS, v),
        switching: true,
    },
    Choice {
        key: "isos.0.value",
        group: "rendering",
        widget: Widget::Float { min: 0.0, max: 1.0, log: false },
        get: |s| iso_value(s, 0),
        set: |s, v| set_iso_value(s, 0, v),
        switching: false,
    },
    Choice {
        key: "isos.1.value",
        group: "rendering",
        widget: Widget::Float { min: 0.0, max: 1.0, log: false },
        get: |s| iso_value(s, 1),
        set: |s, v| set_iso_value(s, 1, v),
        switching: false,
    },
    Choice {
        key: "isos.2.value",
        group: "rendering",
        widget: Widget::Float { min: 0.0, max: 1.0, log: false },
        get: |s| iso_value(s, 2),
        set: |s, v| set_iso_value(s, 2, v),
        switching: false,
    },
    Choice {
        key: "isos.3.value",
        group: "rendering",
        widget: Widget::Float { min: 0.0, max: 1.0, log: false },
        get: |s| iso_value(s, 3),
        set: |s, v| set_iso_value(s, 3, v),
        switching: false,
    },
    Choice {
        key: "reconstruction",
        group: "rendering",
        widget: Widget::Options(&["nearest", "trilinear", "tricubic"]),
        get: |s| idx(&RECONSTRUCTIONS, s.reconstruction),
        set: |s, v| s.reconstruction = pick(&RECONSTRUCTIONS, v),
        switching: false,
    },
    Choice {
        key: "gradient",
        group: "rendering",
        widget: Widget::Options(&["central", "sobel", "on-the-fly"]),
        get: |s| idx(&GRADIENTS, s.gradient),
        set: |s, v| s.gradient = pick(&GRADIENTS, v),
        switching: false,
    },
    Choice {
        key: "gradient_storage",
        group: "rendering",
        widget: Widget::Options(&["auto", "interleaved", "separate"]),
        get: |s| idx(&GRADIENT_STORAGE, s.gradient_storage),
        set: |s, v| s.gradient_storage = pick(&GRADIENT_STORAGE, v),
        switching: false,
    },
    Choice {
        key: "gradient_precision",
        group: "rendering",
        widget: Widget::Options(&["auto", "unorm8", "unorm16", "float32"]),
        get: |s| idx(&GRADIENT_PRECISION, s.gradient_precision),
        set: |s, v| s.gradient_precision = pick(&GRADIENT_PRECISION, v),
        switching: false,
    },
    Choice {
        key: "preint_lighting",
        group: "rendering",
        widget: Widget::Options(&["centre", "weighted"]),
        get: |s| idx(&PREINT_LIGHTING, s.preint_lighting),
        set: |s, v| s.preint_lighting = pick(&PREINT_LIGHTING, v),
        switching: false,
    },
    Choice {
        key: "samples",
        group: "rendering",
        widget: Widget::Int { min: 8.0, max: 2048.0, log: true },
        get: |s| s.samples as f64,
        set: |s, v| s.samples = v.round().clamp(8.0, 65536.0) as u32,
        switching: false,
    },
    Choice {
        key: "iso",
        group: "rendering",
        widget: Widget::Float { min: 0.0, max: 1.0, log: false },
        get: |s| s.iso,
        set: |s, v| s.iso = (v.clamp(0.0, 1.0) * 1000.0).round() / 1000.0,
        switching: false,
    },
    Choice {
        key: "tf_opacity",
        group: "rendering",
        widget: Widget::Float { min: 0.05, max: 20.0, log: true },
        get: |s| s.tf_opacity,
        set: |s, v| s.tf_opacity = (v.clamp(1e-4, 64.0) * 1e4).round() / 1e4,
        switching: false,
    },
    Choice {
        key: "lighting",
        group: "rendering",
        widget: Widget::Switch,
        get: |s| s.lighting as u8 as f64,
        set: |s, v| s.lighting = on(v),
        switching: false,
    },
    Choice {
        key: "accel.ert",
        group: "accelerations",
        widget: Widget::Float { min: 0.5, max: 1.0, log: false },
        get: |s| s.accel.ert.min(1.0),
        set: |s, v| s.accel.ert = (v.clamp(0.0, 1.0) * 1000.0).round() / 1000.0,
        switching: false,
    },
    Choice {
        key: "accel.leaping",
        group: "accelerations",
        widget: Widget::Options(&["off", "distance"]),
        get: |s| idx(&LEAPING, s.accel.leaping),
        set: |s, v| s.accel.leaping = pick(&LEAPING, v),
        switching: false,
    },
    Choice {
        key: "accel.skipping",
        group: "accelerations",
        widget: Widget::Options(&["off", "tf"]),
        get: |s| idx(&SKIPPING, s.accel.skipping),
        set: |s, v| s.accel.skipping = pick(&SKIPPING, v),
        switching: false,
    },
    Choice {
        key: "accel.jitter",
        group: "accelerations",
        widget: Widget::Switch,
        get: |s| s.accel.jitter as u8 as f64,
        set: |s, v| s.accel.jitter = on(v),
        switching: false,
    },
    Choice {
        key: "count_samples",
        group: "accelerations",
        widget: Widget::Switch,
        get: |s| s.count_samples as u8 as f64,
        set: |s, v| s.count_samples = on(v),
        switching: false,
    },
    Choice {
        key: "light.azimuth",
        group: "light",
        widget: Widget::Float { min: -180.0, max: 180.0, log: false },
        get: |s| light_angles(s).0,
        set: |s, v| set_light_angles(s, v.clamp(-180.0, 180.0), light_angles(s).1),
        switching: false,
    },
    Choice {
        key: "light.elevation",
        group: "light",
        widget: Widget::Float { min: -90.0, max: 90.0, log: false },
        get: |s| light_angles(s).1,
        set: |s, v| set_light_angles(s, light_angles(s).0, v.clamp(-90.0, 90.0)),
        switching: false,
    },
    Choice {
        key: "light.ambient",
        group: "light",
        widget: Widget::Float { min: 0.0, max: 1.0, log: false },
        get: |s| s.light.ambient,
        set: |s, v| s.light.ambient = v.clamp(0.0, 1.0),
        switching: false,
    },
    Choice {
        key: "light.diffuse",
        group: "light",
        widget: Widget::Float { min: 0.0, max: 1.0, log: false },
        get: |s| s.light.diffuse,
        set: |s, v| s.light.diffuse = v.clamp(0.0, 1.0),
        switching: false,
    },
    Choice {
        key: "light.specular",
        group: "light",
        widget: Widget::Float { min: 0.0, max: 1.0, log: false },
        get: |s| s.light.specular,
        set: |s, v| s.light.specular = v.clamp(0.0, 1.0),
        switching: false,
    },
    Choice {
        key: "light.shininess",
        group: "light",
        widget: Widget::Float { min: 1.0, max: 256.0, log: true },
        get: |s| s.light.shininess,
        set: |s, v| s.light.shininess = v.clamp(1.0, 1024.0),
        switching: false,
    },
];

/// The choice of scene key `key`.
pub fn find(key: &str) -> Option<&'static Choice> {
    CHOICES.iter().find(|c| c.key == key)
}

/// The text of a choice's value ("oop", "on", "256", "0.98").
pub fn describe(c: &Choice, v: f64) -> String {
    match c.widget {
        Widget::Options(o) => o[(v.max(0.0) as usize).min(o.len() - 1)].to_string(),
        Widget::Switch => if on(v) { "on" } else { "off" }.into(),
        Widget::Int { .. } => format!("{}", v.round()),
        Widget::Float { .. } => format!("{v:.3}"),
    }
}

/// `key` set to `value` (an option's name, on/off, or a number) on a copy of `scene`: what a
/// scripted panel change does. None if there is no such key or value.
pub fn set_by_name(scene: &Scene, key: &str, value: &str) -> Option<Scene> {
    let c = find(key)?;
    let v = match c.widget {
        Widget::Options(o) => o.iter().position(|x| *x == value)? as f64,
        Widget::Switch => match value {
            "on" | "true" => 1.0,
            "off" | "false" => 0.0,
            _ => return None,
        },
        _ => value.parse::<f64>().ok().filter(|v| v.is_finite())?,
    };
    let mut s = scene.clone();
    (c.set)(&mut s, v);
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_choice_reads_back_what_it_sets() {
        let s0 = Scene::default();
        for c in CHOICES {
            let values: Vec<f64> = match c.widget {
                Widget::Options(o) => (0..o.len()).map(|i| i as f64).collect(),
                Widget::Switch => vec![0.0, 1.0],
                Widget::Int { min, max, .. } | Widget::Float { min, max, .. } => vec![min, max],
            };
            for v in values {
                let mut s = s0.clone();
                (c.set)(&mut s, v);
                assert!(((c.get)(&s) - v).abs() < 1e-9, "{}: set {v}, got {}", c.key, (c.get)(&s));
            }
            assert!(find(c.key).is_some());
        }
        let s = set_by_name(&s0, "technique", "oop").unwrap();
        assert_eq!(s.technique, Technique::Oop);
        assert_eq!(describe(find("technique").unwrap(), 1.0), "oop");
        assert!(set_by_name(&s0, "technique", "mip").is_none());
        assert!(set_by_name(&s0, "samples", "NaN").is_none());
        assert!(set_by_name(&s0, "no.such.key", "1").is_none());
        assert!(set_by_name(&s0, "accel.jitter", "on").unwrap().accel.jitter);
    }
}
