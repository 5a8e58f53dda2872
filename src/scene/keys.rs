//! Every scene key, for `voltex render --help`: the list is generated from the scene schema
//! (a scene with every optional key present, serialised), each key's default from
//! `Scene::default()`, and each key's text from `KEY_DOCS`. A unit test holds the docs and
//! the schema equal, so a key added to the scene cannot be missing from --help.

use super::effects::keyframes::{Interpolation, Key};
use super::effects::REGISTRY;
use super::{
    Accel, Classification, DatasetDesc, DatasetKind, DistanceOptions, IomOptions, Light, MultiIsoLookup, OopOptions,
    PreintLighting, Scene, Technique, Viewport,
};
use crate::classify::iso::IsoSurface;
use crate::classify::preint;
use crate::scene::BlendPrecision;
use crate::volume::raw::Endian;
use crate::volume::texture::Precision;
use crate::volume::VoxelType;
use std::path::PathBuf;

/// The text of each key path; `isos[].value` is a field of every `[[isos]]` entry. Effect
/// parameters come from the effect registry.
pub const KEY_DOCS: &[(&str, &str)] = &[
    ("technique", "ios | oop | iom"),
    ("classification", "post | pre | iso | multi-iso | mip | minip (Eq 2.21)"),
    ("tf", "preset (bucky, hydrogen, ramp, spiky, ct-skin, ct-bone, ct-skin-bone, mri) or .tf path (post, pre)"),
    ("tf_opacity", "opacity scale of the TF (alpha * k, clamped to 1)"),
    ("iso", "iso-value, normalised [0, 1] (iso)"),
    ("iso_color", "colour of the iso-surface (iso)"),
    ("isos", "multi-iso surfaces, up to 8 `[[isos]]` entries (multi-iso)"),
    ("isos[].value", "iso-value, normalised [0, 1]"),
    ("isos[].front", "colour where the ray enters the surface going up in scalar"),
    ("isos[].back", "colour where it leaves it (default: front)"),
    ("isos[].opacity", "opacity of the surface (default 1)"),
    ("preintegration", "pre table builder: brute | engel | lum | incremental (pre)"),
    ("preint_size", "pre-integration table size n (n x n; pre)"),
    ("preint_lighting", "lit pre slabs: centre (one lighting at the slab centre) | weighted (Lum's front and back)"),
    ("multi_iso", "multi-iso crossing: exact (shader) | table (Fig 3.15)"),
    ("lighting", "Blinn-Phong (thesis Eq 3.9) for post and pre; iso-surfaces are always lit, mip / minip never"),
    ("samples", "samples across the largest axis: the step is 1/samples"),
    ("precision", "blend target: rgba8 | rgba16f | rgba32f (OOP; IOM: rgba16f | rgba32f; IOS: rgba32f only)"),
    ("volume_precision", "volume texels: unorm8 | unorm16 | float32"),
    (
        "reconstruction",
        "filter of every volume read: nearest (Eq 2.3) | trilinear (Eq 2.4) | tricubic (Mitchell-Netravali, Eq 2.5)",
    ),
    ("cubic_b", "Mitchell-Netravali B of tricubic, [0, 1] (B = 1, C = 0: the B-spline from 8 trilinear fetches)"),
    ("cubic_c", "Mitchell-Netravali C of tricubic, [0, 1]"),
    (
        "gradient",
        "lighting's gradient: central (6 neighbours, Eq 2.9) | sobel (26, Eq 2.10), both stored | on-the-fly \
         (from the reconstruction in the shader, no gradient texture)",
    ),
    (
        "gradient_storage",
        "auto (separate for IOS first-hit iso with trilinear and a stored gradient: only the hit is lit; \
         interleaved elsewhere) | interleaved (normal RGB + scalar A, every channel fetched at every sample) | \
         separate (a scalar texture, and the gradient's own texture fetched only where a sample is lit; \
         trilinear only)",
    ),
    (
        "gradient_precision",
        "texels of the separate gradient texture: auto (the volume's precision, at most 16 bits: a float32 \
         volume's normals in unorm16) | unorm8 | unorm16 | float32",
    ),
    (
        "volume_layout",
        "memory order of the volume texture's axes: auto (zyx where the camera looks mainly along z) | xyz | zyx; \
         the image is the same",
    ),
    (
        "count_samples",
        "IOS: count samples per ray (voltex render --samples-out), and where the scene skips or leaps the look-ups \
         of the skip map and the leap distance",
    ),
    ("background", "colour the PNG is composited over"),
    ("time", "scene time, seconds: every effect stage reads it (animation, 4D noise)"),
    ("effects", "effects applied in order, `[[effects]]` entries (`voltex effects` lists them)"),
    ("effects[].kind", "the effect (see its parameters below)"),
    (
        "effects[].keys",
        "key frames of the effect's float, vec3 and colour parameters, `[[effects.keys]]` entries (thesis 4.4.3)",
    ),
    ("effects[].keys[].time", "scene time of the key, seconds; strictly increasing from key to key"),
    (
        "effects[].keys[].interpolation",
        "linear (default) | smooth (smoothstep): how the key's values are reached from the previous key's",
    ),
    ("dataset", "the volume"),
    ("dataset.kind", "bucky | hydrogen | sphere-dist | sphere-meso | raw | file | steps"),
    ("dataset.size", "edge length of a synthetic volume (default: the thesis size)"),
    ("dataset.dims", "[x, y, z]: raw, steps and sphere-meso"),
    ("dataset.path", "volume file, relative to the scene file: raw data, or NIfTI-1 / NRRD (file)"),
    ("dataset.type", "u8 | u16 | i16 | f32: raw and steps"),
    ("dataset.endian", "little | big: raw"),
    ("dataset.spacing", "voxel spacing [x, y, z] (file: overrides the header's)"),
    ("dataset.levels", "steps (hard cases): number of plateaus (1: constant)"),
    ("dataset.offset", "steps as f32: value = offset + scale * level"),
    ("dataset.scale", "steps as f32: value = offset + scale * level"),
    ("dataset.window", "[lo, hi] raw values mapped to [0, 1] (default: type range, or data range for i16/f32)"),
    ("dataset.invert", "map v to 1 - v (distance fields: inside high)"),
    ("dataset.allow_external_data", "let a detached NRRD data file lie outside its header's folder"),
    ("dataset.distance", "replace the field by a signed distance field (CTHeadDist-like; cached on disk)"),
    ("dataset.distance.threshold", "the region at or above this windowed scalar is the solid"),
    ("dataset.distance.range", "voxels mapped to [0, 1] either side of the surface (default 32)"),
    ("viewport", "the image"),
    ("viewport.width", "pixels"),
    ("viewport.height", "pixels"),
    ("camera", "an orbit around the volume's centre"),
    ("camera.projection", "orthographic | perspective"),
    ("camera.yaw", "rotation about the vertical axis, degrees"),
    ("camera.pitch", "rotation about the horizontal axis, degrees"),
    ("camera.zoom", "magnification"),
    ("camera.fov", "vertical field of view, degrees (perspective)"),
    ("camera.distance", "eye distance from the centre (perspective; divided by zoom)"),
    ("camera.pan", "[x, y] view-space eye shift, world units"),
    (
        "camera.template",
        "forward mapping (IOS): rays of texture space cast from an intermediate surface, a template image",
    ),
    ("camera.template.mapping", "sphere | cylinder"),
    ("camera.template.axis", "x | y | z: the sphere's pole or the cylinder's axis"),
    ("camera.template.centre", "[x, y, z] the surface's centre, object space"),
    ("light", "Blinn-Phong light and material (Eq 3.9)"),
    ("light.direction", "toward the light, view space (x right, y up, z toward the viewer)"),
    ("light.color", "light colour"),
    ("light.ambient", "ambient coefficient"),
    ("light.diffuse", "diffuse coefficient"),
    ("light.specular", "specular coefficient"),
    ("light.shininess", "specular exponent"),
    ("accel", "accelerations"),
    ("accel.ert", "early ray termination threshold (1 disables; OOP, mip and minip have none)"),
    (
        "accel.leaping",
        "off | distance (distance-field leaping: IOS iso in the ray loop; IOM iso culls the main passes whose \
         samples are all free)",
    ),
    ("accel.leap_rule", "max (Eq 3.3) | threshold (Eq 3.4)"),
    ("accel.leap_lut", "the thesis's precomputed 1D leap table instead of shader arithmetic"),
    (
        "accel.leap_cell",
        "voxels per edge of a leap cell, 1 | 2 | 4 | 8: the distance texture holds each cell's smallest distance",
    ),
    (
        "accel.skipping",
        "off | tf (TF-driven empty-space skipping: IOS jumps over empty blocks, mip / minip over blocks that \
         cannot beat the running extremum; IOM culls the main passes whose samples are all empty, not for mip / \
         minip)",
    ),
    ("accel.skip_block", "voxels per block edge of the skipping grid"),
    ("accel.jitter", "start each pixel's ray a hashed fraction of a step in (OOP: each slice sample moves it behind its slice); rings become noise"),
    ("oop", "object-order proxy slices"),
    ("oop.clip", "cpu | planes | none"),
    ("oop.iso_test", "discard | alpha (iso)"),
    ("iom", "multi-pass ray casting"),
    ("iom.steps", "samples per main pass"),
    ("iom.query_every", "read the occlusion query every this many passes (stop = host)"),
    ("iom.reuse_setup", "skip the ray set-up passes while the view is unchanged"),
    ("iom.stop", "host | conditional (occlusion read on the CPU, or conditional rendering)"),
    ("iom.order", "front-to-back | back-to-front within a pass (iso, multi-iso: Figs 3.37, 3.38)"),
];

/// How --help names the parameter values a key gives (`effects[].keys[].r_o`, ...).
pub const KEYED_PARAMETER: &str = "effects[].keys[].<parameter>";

/// A scene with every key present: each optional key set, one `[[isos]]` entry with every
/// field, one `[[effects]]` entry per registered effect. Struct literals without `..`, so a
/// field added to the scene must be added here (and then documented).
pub fn full_scene() -> Scene {
    let dataset = DatasetDesc {
        kind: DatasetKind::Steps,
        size: Some(32),
        dims: Some([32, 32, 32]),
        path: Some(PathBuf::from("volume.raw")),
        voxel_type: Some(VoxelType::F32),
        endian: Endian::Little,
        spacing: [1.0; 3],
        levels: Some(4),
        offset: Some(0.0),
        scale: Some(1.0),
        window: Some([0.0, 1.0]),
        invert: false,
        distance: Some(DistanceOptions { threshold: 0.5, range: 32.0 }),
        allow_external_data: true,
    };
    let d = Scene::default();
    Scene {
        technique: Technique::Ios,
        classification: Classification::Post,
        tf: d.tf,
        tf_opacity: d.tf_opacity,
        iso: d.iso,
        iso_color: d.iso_color,
        isos: vec![IsoSurface { value: 0.5, front: [1.0; 3], back: Some([1.0; 3]), opacity: 1.0 }],
        preintegration: preint::Builder::Lum,
        preint_size: d.preint_size,
        preint_lighting: PreintLighting::Weighted,
        multi_iso: MultiIsoLookup::Exact,
        lighting: d.lighting,
        samples: d.samples,
        precision: BlendPrecision::Rgba32f,
        volume_precision: Precision::Unorm16,
        reconstruction: d.reconstruction,
        cubic_b: d.cubic_b,
        cubic_c: d.cubic_c,
        gradient: d.gradient,
        gradient_storage: d.gradient_storage,
        gradient_precision: d.gradient_precision,
        volume_layout: d.volume_layout,
        count_samples: d.count_samples,
        background: d.background,
        dataset,
        viewport: Viewport::default(),
        camera: crate::scene::camera::Camera { template: Some(Default::default()), ..d.camera },
        light: Light::default(),
        accel: Accel::default(),
        oop: OopOptions::default(),
        iom: IomOptions::default(),
        effects: REGISTRY
            .iter()
            .map(|e| super::EffectSpec {
                keys: vec![Key { time: 0.0, interpolation: Interpolation::Smooth, params: Default::default() }],
                kind: e.kind.into(),
                params: e
                    .params
                    .iter()
                    .map(|p| {
                        let v = p.default_value().to_toml().unwrap_or_else(|| toml::Value::String("file".into()));
                        (p.name.to_string(), v)
                    })
                    .collect(),
            })
            .collect(),
        time: d.time,
    }
}

/// Every key path of a scene as TOML, tables and leaves, in order: `dataset`,
/// `dataset.kind`, ...; an array of tables gives `isos` and `isos[].value`.
pub fn key_paths(t: &toml::Table) -> Vec<String> {
    fn walk(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
        for (k, v) in t {
            let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
            if !out.contains(&key) {
                out.push(key.clone());
            }
            match v {
                toml::Value::Table(sub) => walk(sub, &key, out),
                toml::Value::Array(a) => {
                    for e in a {
                        if let toml::Value::Table(sub) = e {
                            walk(sub, &format!("{key}[]"), out);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    let mut out = Vec::new();
    walk(t, "", &mut out);
    out
}

fn as_table(scene: &Scene) -> toml::Table {
    toml::to_string(scene).expect("a scene serialises").parse().expect("and parses back")
}

/// The value of a key path in a table (`a[].b`: b of a's first entry).
fn lookup<'a>(t: &'a toml::Table, path: &str) -> Option<&'a toml::Value> {
    // `effects[]` is the array's first entry that is a table.
    let step = |t: &'a toml::Table, p: &str| match p.strip_suffix("[]") {
        Some(a) => t.get(a)?.as_array()?.iter().find(|e| e.is_table()),
        None => t.get(p),
    };
    let mut parts = path.split('.');
    let mut v = step(t, parts.next()?)?;
    for p in parts {
        v = step(v.as_table()?, p)?;
    }
    Some(v)
}

/// The scene keys of --help: one line per key of the schema, with its default where the
/// default scene has one.
pub fn help() -> String {
    let full = as_table(&full_scene());
    let defaults = as_table(&Scene::default());
    let mut s = String::from(
        "Scene keys (TOML; every key is optional; `--set KEY=VALUE` takes the same paths, `isos.0.value` \
         for an entry; the value shown is the default, as --print-scene prints it):\n",
    );
    // In KEY_DOCS's order (effect parameters after `effects[].kind`); a schema key without a
    // doc comes last, with none (a unit test refuses that).
    let rank = |k: &str| {
        let k =
            if k.starts_with("effects[].") && !KEY_DOCS.iter().any(|(d, _)| *d == k) { "effects[].kind" } else { k };
        KEY_DOCS.iter().position(|(d, _)| *d == k).unwrap_or(usize::MAX)
    };
    let mut paths = key_paths(&full);
    paths.sort_by_key(|k| rank(k));
    for path in paths {
        let is_table = matches!(lookup(&full, &path), Some(toml::Value::Table(_)));
        let is_array_of_tables =
            matches!(lookup(&full, &path), Some(toml::Value::Array(a)) if a.iter().any(toml::Value::is_table));
        let effect_param = path.strip_prefix("effects[].").filter(|_| !KEY_DOCS.iter().any(|(d, _)| *d == path));
        let doc = match effect_param {
            Some(p) => REGISTRY
                .iter()
                .find_map(|e| {
                    e.params.iter().find(|d| d.name == p).map(|d| {
                        let default = d.default_value().to_toml().map(|t| t.to_string()).unwrap_or("none".into());
                        format!("{} ({}, {}; default {default})", d.doc, e.kind, d.type_name())
                    })
                })
                .unwrap_or_default(),
            None => KEY_DOCS.iter().find(|(k, _)| *k == path).map(|(_, d)| d.to_string()).unwrap_or_default(),
        };
        if is_table {
            s.push_str(&format!("[{path}]  {doc}\n"));
            continue;
        }
        if is_array_of_tables {
            s.push_str(&format!("[[{path}]]  {doc}\n"));
            continue;
        }
        let default = if path == "effects[].kind" {
            Some(REGISTRY.iter().map(|e| format!("{:?}", e.kind)).collect::<Vec<_>>().join(" | "))
        } else {
            lookup(&defaults, &path).map(|v| v.to_string())
        };
        let lhs = match default {
            Some(v) => format!("  {path} = {v}"),
            None => format!("  {path}"),
        };
        s.push_str(&format!("{lhs:<40} {doc}\n"));
        if path == "effects[].keys[].interpolation" {
            let lhs = format!("  {KEYED_PARAMETER}");
            s.push_str(&format!(
                "{lhs:<40} a float, vec3 or colour parameter of the effect at this key's time (int, bool, enum \
                 and file parameters select code and cannot be keyed)\n"
            ));
        }
    }
    s.push_str("Override any key with --set, e.g. --set samples=512 --set camera.yaw=30 --set effects.0.strength=0.3");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The documented keys are exactly the schema's (effect parameters come from the registry).
    #[test]
    fn every_schema_key_is_documented_and_no_doc_is_stale() {
        let schema = key_paths(&as_table(&full_scene()));
        let params: Vec<String> =
            REGISTRY.iter().flat_map(|e| e.params.iter().map(|p| format!("effects[].{}", p.name))).collect();
        for k in &schema {
            assert!(
                params.contains(k) || KEY_DOCS.iter().any(|(d, _)| d == k),
                "scene key `{k}` has no entry in KEY_DOCS (src/scene/keys.rs)"
            );
        }
        for (d, _) in KEY_DOCS {
            assert!(schema.iter().any(|k| k == d), "KEY_DOCS documents `{d}`, which the scene does not have");
        }
        let h = help();
        for k in &schema {
            assert!(h.contains(&format!("  {k} ")) || h.contains(&format!("[{k}]")), "--help lacks {k}:\n{h}");
        }
    }

    /// The full scene's keys include those only optional fields have.
    #[test]
    fn full_scene_has_the_optional_keys() {
        let k = key_paths(&as_table(&full_scene()));
        for key in ["dataset.distance.threshold", "dataset.window", "dataset.path", "isos[].back", "effects[].kind"] {
            assert!(k.iter().any(|x| x == key), "{key}: {k:?}");
        }
    }
}
