//! The raw loader's error cases: every one is a clear error naming the file and the field,
//! never a panic.

use std::path::PathBuf;
use voltex::volume::raw::{load, Endian, RawSpec};
use voltex::volume::{VoxelType, Voxels};

fn tmp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("voltex-raw-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn spec(dims: [usize; 3], ty: VoxelType) -> RawSpec {
    RawSpec { dims, ty, endian: Endian::Little, spacing: [1.0; 3] }
}

#[test]
fn size_mismatch_names_file_expected_and_actual() {
    let p = tmp("short.raw", &[0u8; 100]);
    let e = load(&p, &spec([4, 4, 4], VoxelType::U16)).unwrap_err().to_string();
    assert!(e.contains("short.raw") && e.contains("size") && e.contains("100") && e.contains("128"), "{e}");
    assert!(e.contains("50 u16 voxels"), "the hint says what the file holds: {e}");
    // The fix names the scene keys as a scene file writes them.
    assert!(e.contains("check dataset.dims and dataset.type") && !e.contains("--"), "{e}");
}

#[test]
fn zero_dimension_is_rejected() {
    let p = tmp("zero.raw", &[]);
    let e = load(&p, &spec([4, 0, 4], VoxelType::U8)).unwrap_err();
    assert_eq!(e.field, "dims");
    assert!(e.message.contains("dataset.dims = [64, 64, 64]") && !e.message.contains("--"), "{e}");
}

#[test]
fn overflowing_dimensions_are_rejected_not_panicking() {
    let p = tmp("huge.raw", &[0u8; 8]);
    let e = load(&p, &spec([usize::MAX / 2, 3, 2], VoxelType::F32)).unwrap_err();
    assert_eq!(e.field, "dims");
}

#[test]
fn bad_spacing_is_rejected() {
    let p = tmp("sp.raw", &[0u8; 8]);
    let mut s = spec([2, 2, 2], VoxelType::U8);
    s.spacing = [1.0, f64::NAN, 1.0];
    assert_eq!(load(&p, &s).unwrap_err().field, "spacing");
    s.spacing = [1.0, 1.0, -2.0];
    assert_eq!(load(&p, &s).unwrap_err().field, "spacing");
}

#[test]
fn missing_file_and_directory() {
    let e = load(&PathBuf::from("/nonexistent/volume.raw"), &spec([2, 2, 2], VoxelType::U8)).unwrap_err();
    assert_eq!(e.field, "file");
    assert!(e.to_string().contains("/nonexistent/volume.raw"));
    let e = load(&std::env::temp_dir(), &spec([2, 2, 2], VoxelType::U8)).unwrap_err();
    assert_eq!(e.field, "file");
}

#[test]
fn nan_voxels_are_rejected_with_their_position() {
    let mut bytes = Vec::new();
    for i in 0..8 {
        let v = if i == 5 { f32::NAN } else { i as f32 };
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    let p = tmp("nan.raw", &bytes);
    let e = load(&p, &spec([2, 2, 2], VoxelType::F32)).unwrap_err();
    assert_eq!(e.field, "voxels");
    assert!(e.message.contains("(1, 0, 1)"), "{e}");
    assert!(e.message.contains("wrong dataset.type or dataset.endian?") && !e.message.contains("--"), "{e}");
}

#[test]
fn endianness_and_types_decode() {
    let vals: [i16; 8] = [-32768, -1, 0, 1, 2, 300, 32767, -1024];
    let be: Vec<u8> = vals.iter().flat_map(|v| v.to_be_bytes()).collect();
    let p = tmp("be.raw", &be);
    let mut s = spec([2, 2, 2], VoxelType::I16);
    s.endian = Endian::Big;
    let v = load(&p, &s).unwrap();
    assert_eq!(v.voxels, Voxels::I16(vals.to_vec()));
    let le: Vec<u8> = [1u16, 65535, 2, 3, 4, 5, 6, 7].iter().flat_map(|v| v.to_le_bytes()).collect();
    let p = tmp("le.raw", &le);
    let v = load(&p, &spec([2, 2, 2], VoxelType::U16)).unwrap();
    assert_eq!(v.voxels, Voxels::U16(vec![1, 65535, 2, 3, 4, 5, 6, 7]));
    // The i16 full range normalises to exactly [0, 1].
    let p = tmp("be2.raw", &be);
    let f = load(&p, &s).unwrap().to_field(voltex::volume::Window::Auto);
    assert_eq!(f.values[0], 0.0);
    assert_eq!(f.values[6], 1.0);
}
