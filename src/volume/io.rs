//! Volume file loaders: NIfTI-1 (.nii, .nii.gz) and NRRD (.nrrd with raw or gzip data).
//! Raw files with explicit dimensions are `raw.rs`. Every loader validates everything and
//! reports one error naming the file, the field and the fix; no input makes it panic.

use super::raw::{Endian, LoadError};
use super::{Volume, VoxelType, Voxels};
use flate2::read::GzDecoder;
use std::io::Read;
use std::path::Path;

fn err(file: &Path, field: &'static str, message: impl Into<String>) -> LoadError {
    LoadError { file: file.to_path_buf(), field, message: message.into() }
}

/// Refuse volumes above this many voxels (2^31): a corrupt header must not allocate
/// gigabytes.
const MAX_VOXELS: usize = 1 << 31;

fn gunzip(file: &Path, bytes: &[u8], limit: usize) -> Result<Vec<u8>, LoadError> {
    let mut out = Vec::new();
    GzDecoder::new(bytes)
        .take(limit as u64 + 1)
        .read_to_end(&mut out)
        .map_err(|e| err(file, "gzip", format!("cannot be decompressed: {e}")))?;
    if out.len() > limit {
        return Err(err(file, "gzip", format!("decompresses to more than {limit} bytes")));
    }
    Ok(out)
}

/// Convert `bytes` of `count` voxels of `ty` (after `scale * v + inter` for NIfTI) into a
/// volume; NaN or Inf voxels are an error.
#[allow(clippy::too_many_arguments)]
fn decode(
    file: &Path,
    bytes: &[u8],
    ty: VoxelType,
    endian: Endian,
    dims: [usize; 3],
    spacing: [f64; 3],
    scale: Option<(f64, f64)>,
) -> Result<Volume, LoadError> {
    let count = dims[0] * dims[1] * dims[2];
    let need = count * ty.size();
    if bytes.len() < need {
        return Err(err(
            file,
            "data",
            format!("holds {} bytes; {}x{}x{} {ty} voxels need {need}", bytes.len(), dims[0], dims[1], dims[2]),
        ));
    }
    let spec = super::raw::RawSpec { dims, ty, endian, spacing };
    let mut v = super::raw::decode(file, &spec, &bytes[..need])?;
    // NIfTI scl_slope / scl_inter: stored value * slope + inter; integer data becomes f32.
    if let Some((slope, inter)) = scale {
        if slope != 1.0 || inter != 0.0 {
            let vals: Vec<f32> = (0..v.voxels.len()).map(|i| (v.voxels.get(i) * slope + inter) as f32).collect();
            if let Some(i) = vals.iter().position(|x| !x.is_finite()) {
                return Err(err(file, "scl_slope", format!("scaling makes voxel {i} non-finite")));
            }
            v.voxels = Voxels::F32(vals);
        }
    }
    Ok(v)
}

/// NIfTI-1 (.nii single file, optionally gzip-compressed): dim, pixdim (voxel spacing),
/// datatype (uint8, int16, uint16, float32), vox_offset, scl_slope / scl_inter, either
/// byte order (detected from sizeof_hdr).
pub fn load_nifti(file: &Path) -> Result<Volume, LoadError> {
    let raw = std::fs::read(file).map_err(|e| err(file, "file", format!("cannot be read: {e}")))?;
    decode_nifti(file, &raw)
}

/// The bytes of a .nii or .nii.gz file (gzip recognised by its magic, inflated within the
/// volume size limit): what `load_nifti` does after reading, and what the fuzzer drives.
pub fn decode_nifti(file: &Path, raw: &[u8]) -> Result<Volume, LoadError> {
    if raw.starts_with(&[0x1f, 0x8b]) {
        parse_nifti(file, &gunzip(file, raw, MAX_VOXELS * 4 + (1 << 20))?)
    } else {
        parse_nifti(file, raw)
    }
}

pub fn parse_nifti(file: &Path, b: &[u8]) -> Result<Volume, LoadError> {
    if b.len() < 348 {
        return Err(err(file, "header", format!("is {} bytes; a NIfTI-1 header has 348", b.len())));
    }
    let le = i32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    let be = i32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    let endian = match (le, be) {
        (348, _) => Endian::Little,
        (_, 348) => Endian::Big,
        _ => {
            return Err(err(
                file,
                "sizeof_hdr",
                format!("is {le}, not 348: not a NIfTI-1 file (NIfTI-2 is not supported)"),
            ))
        }
    };
    let i16_at = |o: usize| {
        if endian == Endian::Little {
            i16::from_le_bytes([b[o], b[o + 1]])
        } else {
            i16::from_be_bytes([b[o], b[o + 1]])
        }
    };
    let f32_at = |o: usize| {
        let a = [b[o], b[o + 1], b[o + 2], b[o + 3]];
        if endian == Endian::Little {
            f32::from_le_bytes(a)
        } else {
            f32::from_be_bytes(a)
        }
    };
    let magic = &b[344..348];
    if magic != b"n+1\0" {
        return Err(err(file, "magic", format!("is {magic:?}; only single-file NIfTI-1 (\"n+1\") is supported")));
    }
    let ndim = i16_at(40);
    if !(3..=7).contains(&ndim) {
        return Err(err(file, "dim[0]", format!("is {ndim}; a volume needs 3 dimensions")));
    }
    let mut dims = [0usize; 3];
    for (a, d) in dims.iter_mut().enumerate() {
        let v = i16_at(42 + 2 * a);
        if v <= 0 {
            return Err(err(file, "dim", format!("dim[{}] is {v}; sizes must be positive", a + 1)));
        }
        *d = v as usize;
    }
    for a in 3..ndim as usize {
        let v = i16_at(42 + 2 * a);
        if v > 1 {
            return Err(err(file, "dim", format!("dim[{}] is {v}: time series and vectors are not supported", a + 1)));
        }
    }
    let datatype = i16_at(70);
    let ty = match datatype {
        2 => VoxelType::U8,
        4 => VoxelType::I16,
        512 => VoxelType::U16,
        16 => VoxelType::F32,
        other => {
            return Err(err(
                file,
                "datatype",
                format!("{other} is not supported; use uint8 (2), int16 (4), uint16 (512) or float32 (16)"),
            ))
        }
    };
    check_bitpix(file, datatype, ty, i16_at(72))?;
    let mut spacing = [1.0f64; 3];
    for (a, s) in spacing.iter_mut().enumerate() {
        let p = f32_at(80 + 4 * a).abs() as f64;
        if !(p.is_finite() && p > 0.0) {
            return Err(err(file, "pixdim", format!("pixdim[{}] is {p}; voxel spacing must be positive", a + 1)));
        }
        *s = p;
    }
    let vox_offset = f32_at(108);
    if !(vox_offset.is_finite() && vox_offset >= 348.0) {
        return Err(err(file, "vox_offset", format!("is {vox_offset}; data starts at byte 352 or later")));
    }
    let (slope, inter) = (f32_at(112) as f64, f32_at(116) as f64);
    if !slope.is_finite() || !inter.is_finite() {
        return Err(err(file, "scl_slope", "scl_slope or scl_inter is not finite"));
    }
    // slope 0 means "no scaling" in NIfTI.
    let scale = if slope == 0.0 { None } else { Some((slope, inter)) };
    let count = dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).filter(|&c| c <= MAX_VOXELS);
    let Some(_) = count else {
        return Err(err(file, "dim", format!("{dims:?} is too large")));
    };
    let off = vox_offset as usize;
    let data = b
        .get(off..)
        .ok_or_else(|| err(file, "vox_offset", format!("{off} is past the end of the file ({} bytes)", b.len())))?;
    let mut v = decode(file, data, ty, endian, dims, spacing, scale)?;
    v.name = file.file_stem().map(|s| s.to_string_lossy().trim_end_matches(".nii").to_string()).unwrap_or_default();
    Ok(v)
}

/// NIfTI-1's bitpix (bits per voxel, header offset 72) must agree with its datatype: a header
/// that disagrees is corrupt or hand-made wrong, and which of the two to believe is a guess.
fn check_bitpix(file: &Path, datatype: i16, ty: VoxelType, bitpix: i16) -> Result<(), LoadError> {
    let bits = 8 * ty.size() as i16;
    if bitpix != bits {
        return Err(err(
            file,
            "bitpix",
            format!("is {bitpix} but datatype {datatype} ({ty}) has {bits} bits per voxel; the header disagrees with itself"),
        ));
    }
    Ok(())
}

/// NRRD (.nrrd with attached data, or .nhdr naming a data file): type, dimension 3, sizes,
/// endian, encoding raw or gzip, spacings or space directions.
pub fn load_nrrd(file: &Path) -> Result<Volume, LoadError> {
    let raw = std::fs::read(file).map_err(|e| err(file, "file", format!("cannot be read: {e}")))?;
    parse_nrrd(file, &raw)
}

pub fn parse_nrrd(file: &Path, raw: &[u8]) -> Result<Volume, LoadError> {
    if !raw.starts_with(b"NRRD000") {
        return Err(err(file, "magic", "does not start with NRRD000x: not a NRRD file"));
    }
    // The header ends at the first empty line.
    let end = raw.windows(2).position(|w| w == b"\n\n").map(|p| p + 2);
    let (header, data) = match end {
        Some(e) => (&raw[..e], &raw[e..]),
        None => (raw, &raw[raw.len()..]),
    };
    let header = std::str::from_utf8(header).map_err(|_| err(file, "header", "is not text"))?;
    let mut fields = std::collections::HashMap::new();
    for line in header.lines().skip(1) {
        if line.starts_with('#') || line.is_empty() {
            continue;
        }
        if let Some((k, v)) = line.split_once(": ") {
            fields.insert(k.trim().to_ascii_lowercase(), v.trim().to_string());
        } else if !line.contains(":=") {
            return Err(err(file, "header", format!("line `{line}` is not `field: value`")));
        }
    }
    let get = |k: &'static str| fields.get(k).ok_or_else(|| err(file, "header", format!("lacks the `{k}` field")));
    let ty = match get("type")?.as_str() {
        "uchar" | "unsigned char" | "uint8" | "uint8_t" => VoxelType::U8,
        "short" | "short int" | "signed short" | "int16" | "int16_t" => VoxelType::I16,
        "ushort" | "unsigned short" | "uint16" | "uint16_t" => VoxelType::U16,
        "float" => VoxelType::F32,
        other => {
            return Err(err(file, "type", format!("`{other}` is not supported; use uchar, short, ushort or float")))
        }
    };
    if get("dimension")? != "3" {
        return Err(err(file, "dimension", "must be 3"));
    }
    let sizes: Vec<usize> = get("sizes")?.split_whitespace().map(|s| s.parse().unwrap_or(0)).collect();
    if sizes.len() != 3 || sizes.contains(&0) {
        return Err(err(file, "sizes", "needs three positive sizes"));
    }
    if sizes.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).is_none_or(|c| c > MAX_VOXELS) {
        return Err(err(file, "sizes", format!("{sizes:?} is too large")));
    }
    let endian = match fields.get("endian").map(String::as_str) {
        None | Some("little") => Endian::Little,
        Some("big") => Endian::Big,
        Some(o) => return Err(err(file, "endian", format!("`{o}` is not little or big"))),
    };
    let spacing = if let Some(s) = fields.get("spacings") {
        let v: Vec<f64> = s.split_whitespace().map(|x| x.parse().unwrap_or(f64::NAN)).collect();
        if v.len() != 3 || v.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(err(file, "spacings", format!("`{s}` must be three positive numbers")));
        }
        [v[0], v[1], v[2]]
    } else if let Some(s) = fields.get("space directions") {
        // "(a,b,c) (d,e,f) (g,h,i)": the spacing is each vector's length.
        let vecs: Vec<f64> = s
            .split(')')
            .filter(|p| p.contains('('))
            .map(|p| {
                p.trim()
                    .trim_start_matches('(')
                    .split(',')
                    .map(|x| x.trim().parse::<f64>().unwrap_or(f64::NAN))
                    .map(|x| x * x)
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        if vecs.len() != 3 || vecs.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(err(file, "space directions", format!("`{s}` must be three non-zero vectors")));
        }
        [vecs[0], vecs[1], vecs[2]]
    } else {
        [1.0; 3]
    };
    let bytes_needed = sizes[0] * sizes[1] * sizes[2] * ty.size();
    let payload: Vec<u8> = if let Some(df) = fields.get("data file").or(fields.get("datafile")) {
        let p = file.parent().unwrap_or(Path::new(".")).join(df);
        read_bounded(&p, bytes_needed).map_err(|m| err(file, "data file", format!("{}: {m}", p.display())))?
    } else {
        data.to_vec()
    };
    let payload = match get("encoding")?.as_str() {
        "raw" => payload,
        "gzip" | "gz" => gunzip(file, &payload, bytes_needed + 16)?,
        other => return Err(err(file, "encoding", format!("`{other}` is not supported; use raw or gzip"))),
    };
    let mut v = decode(file, &payload, ty, endian, [sizes[0], sizes[1], sizes[2]], spacing, None)?;
    v.name = file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    Ok(v)
}

/// A detached data file: a regular file only (never a device or a FIFO, which could block or
/// never end), and at most what a payload of `bytes_needed` can take (raw, or gzip of it).
fn read_bounded(p: &Path, bytes_needed: usize) -> Result<Vec<u8>, String> {
    use std::io::Read;
    let meta = std::fs::metadata(p).map_err(|e| e.to_string())?;
    if !meta.is_file() {
        return Err("is not a regular file".into());
    }
    // Deflate never grows data by more than about 0.1% plus a few bytes a block.
    let limit = bytes_needed as u64 + bytes_needed as u64 / 8 + (1 << 16);
    if meta.len() > limit {
        return Err(format!("is {} bytes, more than the {bytes_needed} bytes the header's sizes need", meta.len()));
    }
    let mut out = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(p).and_then(|f| f.take(limit).read_to_end(&mut out)).map_err(|e| e.to_string())?;
    Ok(out)
}

/// A volume file by extension: .nii / .nii.gz (NIfTI-1), .nrrd / .nhdr (NRRD).
pub fn load_file(file: &Path) -> Result<Volume, LoadError> {
    let name = file.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if name.ends_with(".nii") || name.ends_with(".nii.gz") {
        load_nifti(file)
    } else if name.ends_with(".nrrd") || name.ends_with(".nhdr") {
        load_nrrd(file)
    } else {
        Err(err(
            file,
            "file",
            "has no known extension: .nii, .nii.gz, .nrrd or .nhdr (headerless data: kind = \"raw\")",
        ))
    }
}

/// Write a NIfTI-1 file (little-endian, uncompressed): for tests and for caching derived
/// volumes such as distance fields.
pub fn nifti_bytes(v: &Volume) -> Vec<u8> {
    let mut h = vec![0u8; 352];
    h[0..4].copy_from_slice(&348i32.to_le_bytes());
    let mut put16 = |o: usize, x: i16| h[o..o + 2].copy_from_slice(&x.to_le_bytes());
    put16(40, 3);
    for a in 0..3 {
        put16(42 + 2 * a, v.dims[a] as i16);
    }
    put16(48, 1);
    let (dt, bits) = match v.voxels.ty() {
        VoxelType::U8 => (2, 8),
        VoxelType::I16 => (4, 16),
        VoxelType::U16 => (512, 16),
        VoxelType::F32 => (16, 32),
    };
    put16(70, dt);
    put16(72, bits);
    for a in 0..3 {
        h[80 + 4 * a..84 + 4 * a].copy_from_slice(&(v.spacing[a] as f32).to_le_bytes());
    }
    h[76..80].copy_from_slice(&1f32.to_le_bytes());
    h[108..112].copy_from_slice(&352f32.to_le_bytes());
    h[112..116].copy_from_slice(&1f32.to_le_bytes());
    h[344..348].copy_from_slice(b"n+1\0");
    match &v.voxels {
        Voxels::U8(d) => h.extend_from_slice(d),
        Voxels::U16(d) => d.iter().for_each(|x| h.extend_from_slice(&x.to_le_bytes())),
        Voxels::I16(d) => d.iter().for_each(|x| h.extend_from_slice(&x.to_le_bytes())),
        Voxels::F32(d) => d.iter().for_each(|x| h.extend_from_slice(&x.to_le_bytes())),
    }
    h
}
