//! Scene keys that have no effect on the frame a scene describes: options of a technique or a
//! classification the scene does not use (`iom.*` under IOS, `accel.ert` for a first-hit
//! iso-surface, `accel.leap_rule` with leaping off, `lighting` for iso-surfaces, ...). Such a
//! key is valid, but a user who wrote it expected it to do something: `voltex render` and
//! `voltex check` warn about each one the user wrote (in the file or with --set), and
//! `--strict` makes that an error. See `file::parse_with_warnings`.

use super::{Classification, DatasetKind, IomStop, Leaping, Projection, Scene, Skipping, Technique};
use crate::volume::VoxelType;

/// A key, or a table (`iom` covers every `iom.*` key), with no effect on `scene`'s frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Inert {
    pub key: &'static str,
    pub reason: String,
}

fn tech(t: Technique) -> &'static str {
    match t {
        Technique::Ios => "IOS",
        Technique::Oop => "OOP",
        Technique::Iom => "IOM",
    }
}

fn class(c: Classification) -> &'static str {
    match c {
        Classification::Post => "post",
        Classification::Pre => "pre",
        Classification::Iso => "iso",
        Classification::MultiIso => "multi-iso",
        Classification::Mip => "mip",
        Classification::Minip => "minip",
    }
}

/// Every key or table of `scene` that cannot change its frame, with the reason. Only the keys
/// a user wrote are reported to them (see `file::parse_with_warnings`).
pub fn inert_keys(scene: &Scene) -> Vec<Inert> {
    let (t, c) = (scene.technique, scene.classification);
    let mut v = Vec::new();
    let mut add = |key: &'static str, reason: String| v.push(Inert { key, reason });
    let is_iso = matches!(c, Classification::Iso | Classification::MultiIso);

    // Technique options.
    if t != Technique::Iom {
        add("iom", format!("the [iom] options are for technique = \"iom\"; this scene is {}", tech(t)));
    } else {
        if scene.iom.stop == IomStop::Conditional {
            add(
                "iom.query_every",
                "with iom.stop = \"conditional\" every pass up to the cap is recorded in one submission; \
                 no occlusion query is read on the host"
                    .into(),
            );
        }
        if !is_iso {
            add(
                "iom.order",
                format!("the order within a pass is a choice for iso and multi-iso only, not {}", class(c)),
            );
        }
    }
    if t != Technique::Oop {
        add("oop", format!("the [oop] options are for technique = \"oop\"; this scene is {}", tech(t)));
    } else if c != Classification::Iso {
        add("oop.iso_test", format!("OOP's iso test is for classification = \"iso\", not {}", class(c)));
    }
    if t == Technique::Ios {
        add(
            "precision",
            "IOS blends in float32 inside the shader and has no blend target; precision is OOP's and IOM's".into(),
        );
    }

    // Accelerations.
    if t == Technique::Oop {
        add("accel.ert", "OOP composites back to front in fixed-function blending and has no early termination".into());
    } else if c == Classification::Iso {
        add("accel.ert", format!("a first-hit iso-surface ray ({}) ends at its hit whatever the threshold", tech(t)));
    } else if c.is_projection() {
        add(
            "accel.ert",
            format!(
                "{} accumulates no opacity and must consider every sample (Eq 2.21): no early termination",
                class(c)
            ),
        );
    }
    let leaps =
        (t == Technique::Ios && scene.leap_level().is_some()) || (t == Technique::Iom && c == Classification::Iso);
    if !leaps && t == Technique::Ios && c == Classification::Post && super::effects::density_effect(scene).is_some() {
        add(
            "accel.leaping",
            "the effect's density here has no level below which it is 0 (it looks the volume up again), so \
             distance leaping is off"
                .into(),
        );
    } else if !leaps {
        add(
            "accel.leaping",
            format!(
                "distance leaping is for IOS and IOM iso-surfaces or an effect's post-classified density (IOS), \
                 not {} {}",
                tech(t),
                class(c)
            ),
        );
    }
    if scene.accel.leaping == Leaping::Off {
        for key in ["accel.leap_rule", "accel.leap_lut", "accel.leap_cell"] {
            add(key, "distance leaping is off (accel.leaping = \"off\")".into());
        }
    }
    if t == Technique::Oop {
        add("accel.skipping", format!("TF skipping is built for ray casting (IOS, IOM), not {}", tech(t)));
    }
    if scene.accel.skipping == Skipping::Off {
        add("accel.skip_block", "TF skipping is off (accel.skipping = \"off\")".into());
    }
    if t != Technique::Ios {
        add("count_samples", format!("samples per ray are counted by IOS, not {}", tech(t)));
    }

    // Reconstruction options.
    if scene.reconstruction != super::Reconstruction::Tricubic {
        for key in ["cubic_b", "cubic_c"] {
            add(key, "Mitchell-Netravali's B and C shape the tricubic filter (reconstruction = \"tricubic\")".into());
        }
    }
    if !scene.needs_gradient() {
        add("gradient", "this scene lights nothing (lighting = false, no effect reads the gradient)".into());
    }
    if !scene.stores_gradient() {
        for key in ["gradient_storage", "gradient_precision"] {
            add(
                key,
                "no gradient is stored (nothing is lit, or gradient = \"on-the-fly\" computes it in the shader)".into(),
            );
        }
    } else if !scene.gradient_separate() {
        add(
            "gradient_precision",
            "only a separate gradient texture has a precision of its own (gradient_storage = \"separate\", \
             which auto picks for IOS first-hit iso); an interleaved gradient shares volume_precision"
                .into(),
        );
    }

    // Classification options.
    if c.is_projection() {
        for key in ["lighting", "light"] {
            add(key, format!("{} colours the ray's extremum with the TF and is never lit (Eq 2.21)", class(c)));
        }
    } else if is_iso {
        add("lighting", format!("{} surfaces are always lit", class(c)));
        for key in ["tf", "tf_opacity"] {
            add(key, format!("{} surfaces take their colours from iso_color / [[isos]], not the TF", class(c)));
        }
    } else if !scene.lighting {
        add("light", format!("lighting = false: {} samples are not lit", class(c)));
    }
    if c != Classification::Iso {
        for key in ["iso", "iso_color"] {
            add(key, format!("the single iso-surface is classification = \"iso\"'s, not {}", class(c)));
        }
    }
    if c != Classification::MultiIso {
        for key in ["isos", "multi_iso"] {
            add(key, format!("multi-iso surfaces are classification = \"multi-iso\"'s, not {}", class(c)));
        }
    }
    if c != Classification::Pre {
        for key in ["preintegration", "preint_size", "preint_lighting"] {
            add(key, format!("the pre-integration table is classification = \"pre\"'s, not {}", class(c)));
        }
    }

    if c == Classification::Pre && !scene.lighting {
        add("preint_lighting", "lighting = false: pre-integrated slabs are not lit".into());
    }

    // Camera and dataset.
    if scene.camera.projection == Projection::Orthographic {
        for key in ["camera.fov", "camera.distance"] {
            add(key, "the camera is orthographic (camera.projection = \"perspective\" uses it)".into());
        }
    }
    let d = &scene.dataset;
    if d.kind != DatasetKind::Raw {
        add(
            "dataset.endian",
            "only a raw dataset takes its byte order from the scene (a header or generator decides it)".into(),
        );
    } else if d.voxel_type == Some(VoxelType::U8) {
        add("dataset.endian", "u8 voxels have no byte order".into());
    }
    // The scene time reaches the effect stages only.
    if scene.effects.is_empty() {
        add("time", "the scene time is read by effects, and this scene has none".into());
    }
    v
}

/// Whether the written key path `written` (dotted; array entries indexed, `isos.0.value`) lies
/// under the inert key or table `inert`.
pub fn covers(inert: &str, written: &str) -> bool {
    written == inert || written.strip_prefix(inert).is_some_and(|rest| rest.starts_with('.'))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(s: &Scene) -> Vec<&'static str> {
        inert_keys(s).into_iter().map(|i| i.key).collect()
    }

    #[test]
    fn inert_keys_follow_technique_and_classification() {
        let s = Scene::default(); // IOS, lit post, orthographic
        let k = keys(&s);
        for key in ["iom", "oop", "precision", "iso", "isos", "preint_size", "accel.leap_rule", "camera.fov"] {
            assert!(k.contains(&key), "{key} is inert in the default scene: {k:?}");
        }
        for key in ["accel.ert", "lighting", "light", "tf", "accel.skipping", "count_samples"] {
            assert!(!k.contains(&key), "{key} matters in the default scene: {k:?}");
        }
        let iso = Scene { classification: Classification::Iso, ..Scene::default() };
        let k = keys(&iso);
        for key in ["accel.ert", "lighting", "tf", "multi_iso"] {
            assert!(k.contains(&key), "{key} is inert for IOS iso: {k:?}");
        }
        assert!(!k.contains(&"iso") && !k.contains(&"accel.leaping"), "{k:?}");
        let iom = Scene { technique: Technique::Iom, ..Scene::default() };
        let k = keys(&iom);
        assert!(!k.contains(&"iom") && k.contains(&"iom.order") && !k.contains(&"precision"), "{k:?}");
        let unlit = Scene { lighting: false, ..Scene::default() };
        assert!(keys(&unlit).contains(&"light"));
        let oop = Scene { technique: Technique::Oop, ..Scene::default() };
        let k = keys(&oop);
        assert!(k.contains(&"accel.ert") && k.contains(&"oop.iso_test") && !k.contains(&"oop"), "{k:?}");
        assert!(keys(&Scene::default()).contains(&"time"), "no effect reads the time");
        let cue = crate::scene::EffectSpec::new("depth-cue");
        assert!(!keys(&Scene { effects: vec![cue], ..Scene::default() }).contains(&"time"));
    }

    #[test]
    fn projections_are_never_lit_and_never_terminate_early() {
        for c in [Classification::Mip, Classification::Minip] {
            for t in [Technique::Ios, Technique::Iom] {
                let k = keys(&Scene { classification: c, technique: t, ..Scene::default() });
                for key in ["lighting", "light", "accel.ert", "iso", "isos", "preint_size"] {
                    assert!(k.contains(&key), "{key} is inert for {t:?} {c:?}: {k:?}");
                }
                assert!(!k.contains(&"tf") && !k.contains(&"tf_opacity"), "the TF colours the extremum: {k:?}");
            }
        }
    }

    #[test]
    fn tables_cover_their_keys_only() {
        assert!(covers("iom", "iom.steps"));
        assert!(covers("iom", "iom"));
        assert!(covers("isos", "isos.0.value"));
        assert!(!covers("iso", "isos"));
        assert!(!covers("iso", "iso_color"));
        assert!(!covers("light", "lighting"));
    }
}
