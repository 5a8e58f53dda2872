//! Raw volume loader: explicit dimensions, voxel type and endianness, no header.
//! The file size must match exactly; every failure names the file, the field and the fix.

use super::{Volume, VoxelType, Voxels};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Endian {
    #[default]
    Little,
    Big,
}

impl Endian {
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "little" | "le" => Some(Endian::Little),
            "big" | "be" => Some(Endian::Big),
            _ => None,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct RawSpec {
    pub dims: [usize; 3],
    pub ty: VoxelType,
    pub endian: Endian,
    pub spacing: [f64; 3],
}

/// A loader error: which file, which field, what to do.
#[derive(Debug)]
pub struct LoadError {
    pub file: PathBuf,
    pub field: &'static str,
    pub message: String,
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}: {}", self.file.display(), self.field, self.message)
    }
}

impl std::error::Error for LoadError {}

fn err(file: &Path, field: &'static str, message: String) -> LoadError {
    LoadError { file: file.to_path_buf(), field, message }
}

/// Validate a spec against a byte count; returns the voxel count.
pub fn check(file: &Path, spec: &RawSpec, bytes: u64) -> Result<usize, LoadError> {
    if spec.dims.contains(&0) {
        return Err(err(
            file,
            "dims",
            format!("{:?} has a zero axis; give three positive sizes, e.g. dataset.dims = [64, 64, 64]", spec.dims),
        ));
    }
    if let Some(a) = spec.spacing.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(err(
            file,
            "spacing",
            format!("axis {a} is {}; spacing must be finite and positive", spec.spacing[a]),
        ));
    }
    let count = spec.dims.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d));
    let expected = count.and_then(|c| c.checked_mul(spec.ty.size())).map(|b| b as u64);
    let (Some(count), Some(expected)) = (count, expected) else {
        return Err(err(file, "dims", format!("{:?} overflows the address space", spec.dims)));
    };
    if bytes != expected {
        let [x, y, z] = spec.dims;
        let hint = if bytes % spec.ty.size() as u64 == 0 {
            format!("; the file holds {} {} voxels", bytes / spec.ty.size() as u64, spec.ty)
        } else {
            String::new()
        };
        return Err(err(
            file,
            "size",
            format!(
                "is {bytes} bytes but {x}x{y}x{z} {} voxels need {expected}{hint}; check dataset.dims and dataset.type",
                spec.ty
            ),
        ));
    }
    Ok(count)
}

/// Decode raw bytes (already size-checked) into a volume.
pub fn decode(file: &Path, spec: &RawSpec, bytes: &[u8]) -> Result<Volume, LoadError> {
    decode_with_hint(file, spec, bytes, "")
}

/// `decode`, with `hint` appended to a non-finite-voxel error: what to check in the scene when
/// the spec came from its keys (a header's loader passes none).
fn decode_with_hint(file: &Path, spec: &RawSpec, bytes: &[u8], hint: &str) -> Result<Volume, LoadError> {
    check(file, spec, bytes.len() as u64)?;
    let big = spec.endian == Endian::Big;
    let voxels = match spec.ty {
        VoxelType::U8 => Voxels::U8(bytes.to_vec()),
        VoxelType::U16 => Voxels::U16(
            bytes
                .chunks_exact(2)
                .map(|c| if big { u16::from_be_bytes([c[0], c[1]]) } else { u16::from_le_bytes([c[0], c[1]]) })
                .collect(),
        ),
        VoxelType::I16 => Voxels::I16(
            bytes
                .chunks_exact(2)
                .map(|c| if big { i16::from_be_bytes([c[0], c[1]]) } else { i16::from_le_bytes([c[0], c[1]]) })
                .collect(),
        ),
        VoxelType::F32 => {
            let v: Vec<f32> = bytes
                .chunks_exact(4)
                .map(|c| {
                    let b = [c[0], c[1], c[2], c[3]];
                    if big {
                        f32::from_be_bytes(b)
                    } else {
                        f32::from_le_bytes(b)
                    }
                })
                .collect();
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                let [nx, ny, _] = spec.dims;
                let nan = v.iter().filter(|x| x.is_nan()).count();
                let inf = v.iter().filter(|x| x.is_infinite()).count();
                return Err(err(
                    file,
                    "voxels",
                    format!(
                        "{} of {} voxels are not finite ({nan} NaN, {inf} Inf), the first ({}, {}, {}) is {}; \
                         NaN and Inf are not volume data{hint}",
                        nan + inf,
                        v.len(),
                        i % nx,
                        (i / nx) % ny,
                        i / (nx * ny),
                        v[i]
                    ),
                ));
            }
            Voxels::F32(v)
        }
    };
    let name = file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    Ok(Volume { name, dims: spec.dims, spacing: spec.spacing, voxels })
}

/// Load a raw file; the size is checked before the file is read.
pub fn load(file: &Path, spec: &RawSpec) -> Result<Volume, LoadError> {
    let meta = std::fs::metadata(file).map_err(|e| err(file, "file", format!("cannot be opened: {e}")))?;
    if !meta.is_file() {
        return Err(err(file, "file", "is not a regular file".into()));
    }
    check(file, spec, meta.len())?;
    let bytes = std::fs::read(file).map_err(|e| err(file, "file", format!("cannot be read: {e}")))?;
    decode_with_hint(file, spec, &bytes, " (wrong dataset.type or dataset.endian?)")
}
