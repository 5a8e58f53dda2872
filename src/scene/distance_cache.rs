//! The on-disk cache of derived distance fields (`[dataset] distance`).

use super::progress::TransformProgress;
use super::*;

/// The distance field of `DistanceOptions`, read from the on-disk cache when the same inputs
/// made it before (`$XDG_CACHE_HOME/voltex` or `~/.cache/voltex`, a NIfTI file named by a
/// hash of the dataset description, the field's size and the source file's length and
/// modification time).
pub(super) fn distance_field_cached(desc: &DatasetDesc, field: &Field, opts: &DistanceOptions) -> Vec<f32> {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    format!("{desc:?}|{:?}|{:?}|v1", field.dims, field.spacing).hash(&mut h);
    if let Some(p) = &desc.path {
        if let Ok(m) = std::fs::metadata(p) {
            m.len().hash(&mut h);
            m.modified().ok().hash(&mut h);
        }
    }
    let dir = std::env::var_os("XDG_CACHE_HOME")
        .map(std::path::PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|d| std::path::PathBuf::from(d).join(".cache")))
        .unwrap_or_else(std::env::temp_dir)
        .join("voltex");
    let path = dir.join(format!("distance-{:016x}.nii", h.finish()));
    if let Ok(v) = crate::volume::io::load_nifti(&path) {
        if v.dims == field.dims {
            if let crate::volume::Voxels::F32(d) = v.voxels {
                return d;
            }
        }
    }
    let mask: Vec<bool> = field.values.iter().map(|v| *v as f64 >= opts.threshold).collect();
    let voxel = field.spacing.iter().copied().fold(f64::INFINITY, f64::min);
    let mut bar = TransformProgress::new("distance field", mask.len());
    let values: Vec<f32> =
        crate::volume::distance::signed_distance_with(&mask, field.dims, field.spacing, &mut |f| bar.set(f))
            .into_iter()
            .map(|d| ((d as f64 / voxel) / (2.0 * opts.range) + 0.5).clamp(0.0, 1.0) as f32)
            .collect();
    let vol = Volume {
        name: "distance".into(),
        dims: field.dims,
        spacing: field.spacing,
        voxels: crate::volume::Voxels::F32(values.clone()),
    };
    // The cache is an optimisation: failing to write it is not an error.
    let _ = std::fs::create_dir_all(&dir).and_then(|_| std::fs::write(&path, crate::volume::io::nifti_bytes(&vol)));
    values
}
