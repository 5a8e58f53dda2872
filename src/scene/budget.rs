//! The memory a scene's preparation needs, estimated from its sizes before anything is
//! allocated, so that a scene too large for this machine is refused with the numbers and the
//! fix instead of aborting in the allocator (`memory allocation of N bytes failed`, SIGABRT).

use super::{Classification, DatasetKind, Leaping, Scene};
use crate::vk::memory::{staging_bytes, STAGING_BYTES};
use crate::volume::VoxelType;

/// What the preparation and upload of a scene hold at their peak, in bytes.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    pub dims: [usize; 3],
    /// (what, bytes) of each large allocation.
    pub parts: Vec<(&'static str, u64)>,
}

impl Estimate {
    pub fn total(&self) -> u64 {
        self.parts.iter().map(|p| p.1).sum()
    }
}

/// A scene that does not fit.
#[derive(Debug, thiserror::Error)]
#[error(
    "dataset: {}x{}x{} voxels need about {} of memory to prepare and upload ({}), but {} is available; \
     use a smaller `dataset.size` (or `dims`), `volume_precision = \"unorm8\"`{}",
    estimate.dims[0], estimate.dims[1], estimate.dims[2], gib(estimate.total()), parts(estimate), gib(*available),
    match (*gradient, *separate) {
        (true, true) => ", `gradient_storage = \"interleaved\"` (one texture for the scalar and the gradient), \
                         or `gradient = \"on-the-fly\"` (no stored gradient)",
        (true, false) => ", or `lighting = false` (no gradient normals)",
        _ => "",
    }
)]
pub struct OverBudget {
    pub estimate: Estimate,
    pub available: u64,
    gradient: bool,
    separate: bool,
}

fn gib(b: u64) -> String {
    if b >= 1 << 30 {
        format!("{:.1} GiB", b as f64 / (1u64 << 30) as f64)
    } else {
        format!("{:.1} MiB", b as f64 / (1u64 << 20) as f64)
    }
}

fn parts(e: &Estimate) -> String {
    e.parts.iter().map(|(w, b)| format!("{w} {}", gib(*b))).collect::<Vec<_>>().join(", ")
}

/// The estimate for `scene` whose volume has `dims` voxels of `ty` as loaded.
pub fn estimate(scene: &Scene, dims: [usize; 3], ty: VoxelType) -> Estimate {
    let n = dims.iter().map(|&d| d as u64).product::<u64>();
    let mut parts = vec![("volume as loaded", n * ty.size() as u64), ("normalised field", 4 * n)];
    if scene.dataset.distance.is_some() {
        parts.push(("distance transform", 12 * n));
    }
    if scene.needs_gradient() {
        parts.push(("gradient normals", 12 * n));
    }
    if scene.accel.leaping == Leaping::Distance {
        parts.push(("leap distance", 12 * n));
    }
    // The texture (host memory on a CPU device such as lavapipe) and the staging it is
    // packed into slab by slab: at most STAGING_BYTES, and at least one slice, which the
    // largest face bounds (src/vk/memory.rs Image::upload_slices).
    let mut sorted = dims.map(|d| d as u64);
    sorted.sort_unstable();
    let staged = |bytes: u64, texel: u64| staging_bytes(bytes, sorted[1] * sorted[2] * texel, STAGING_BYTES);
    let texel = scene.encoding().texel_bytes() as u64;
    parts.push(("texture and its staging", n * texel + staged(n * texel, texel)));
    if scene.gradient_separate() {
        let texel = 4 * scene.gradient_texture_precision().bytes() as u64;
        parts.push(("gradient texture and its staging", n * texel + staged(n * texel, texel)));
    }
    if scene.classification == Classification::Pre {
        let t = scene.preint_size as u64;
        parts.push(("pre-integration table", 16 * t * t * 2));
    }
    Estimate { dims, parts }
}

/// Memory this process may use: the kernel's MemAvailable (or, without /proc, 8 GiB).
pub fn available_memory() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
        })
        .map(|kib| kib * 1024)
        .unwrap_or(8 << 30)
}

/// Refuse `scene` when its estimate exceeds the memory available.
pub fn check(scene: &Scene, dims: [usize; 3], ty: VoxelType) -> Result<Estimate, OverBudget> {
    let e = estimate(scene, dims, ty);
    let available = available_memory();
    if e.total() > available {
        return Err(OverBudget {
            estimate: e,
            available,
            gradient: scene.needs_gradient(),
            separate: scene.gradient_separate(),
        });
    }
    Ok(e)
}

/// The voxel type a synthetic or raw dataset is generated or loaded as (files: their header).
pub fn synthetic_type(scene: &Scene) -> VoxelType {
    match scene.dataset.kind {
        DatasetKind::SphereDist | DatasetKind::SphereMeso => VoxelType::F32,
        DatasetKind::Steps | DatasetKind::Raw => scene.dataset.voxel_type.unwrap_or(VoxelType::F32),
        _ => VoxelType::U8,
    }
}

/// Dimensions and voxel type of the scene's volume without loading it (a file's header is
/// read).
pub fn volume_shape(scene: &Scene) -> Result<([usize; 3], VoxelType), crate::volume::raw::LoadError> {
    match scene.dataset.kind {
        DatasetKind::File => crate::volume::io::probe_file(&scene.dataset.path.clone().unwrap_or_default()),
        _ => Ok((scene.dataset.dims(), synthetic_type(scene))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_huge_synthetic_volume_is_refused_with_the_numbers_and_the_fix() {
        let mut s = Scene::default();
        s.dataset.kind = DatasetKind::SphereDist;
        s.dataset.size = Some(1024);
        let e = estimate(&s, [1024; 3], VoxelType::F32);
        // The volume as loaded and its field (4 + 4 GiB), the normals (12), the texture (8) and a slab.
        assert!(e.total() > 28 << 30, "{}", e.total());
        let err = OverBudget { estimate: e, available: 4 << 30, gradient: true, separate: false }.to_string();
        for w in ["1024x1024x1024", "GiB", "4.0 GiB is available", "dataset.size", "volume_precision"] {
            assert!(err.contains(w), "{w}: {err}");
        }
        assert!(check(&Scene::default(), [64; 3], VoxelType::U8).is_ok());
    }

    /// The texture is counted once, with at most STAGING_BYTES of staging beside it (the
    /// upload goes slab by slab), or one whole slice where a slice is larger; a small texture
    /// is staged whole.
    #[test]
    fn the_texture_is_counted_with_its_slab_of_staging() {
        let part = |s: &Scene, dims: [usize; 3]| {
            estimate(s, dims, VoxelType::F32).parts.iter().find(|p| p.0 == "texture and its staging").unwrap().1
        };
        let mut s = Scene::default();
        s.dataset.kind = DatasetKind::SphereDist;
        // Lit post-classification: RGBA16, 8 bytes a texel.
        assert_eq!(part(&s, [512; 3]), 8 * (512u64 * 512 * 512) + STAGING_BYTES);
        assert_eq!(part(&s, [4096, 4096, 2]), 8 * 4096 * 4096 * 2 + 8 * 4096 * 4096);
        assert_eq!(part(&s, [64; 3]), 2 * 8 * 64 * 64 * 64);
    }
}
