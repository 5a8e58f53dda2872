//! Volume file loaders: NIfTI-1 (.nii, .nii.gz) and NRRD (.nrrd with raw or gzip data).
//! Raw files with explicit dimensions are `raw.rs`. Every loader validates everything and
//! reports one error naming the file, the field and the fix; no input makes it panic.

use super::raw::{Endian, LoadError};
use super::{Volume, VoxelType, Voxels};
use flate2::read::MultiGzDecoder;
use std::io::Read;
use std::path::{Path, PathBuf};

fn err(file: &Path, field: &'static str, message: impl Into<String>) -> LoadError {
    LoadError { file: file.to_path_buf(), field, message: message.into() }
}

/// Refuse volumes above this many voxels (2^31): a corrupt header must not allocate
/// gigabytes.
const MAX_VOXELS: usize = 1 << 31;

/// The largest volume file read at all (compressed or not): the largest volume plus its
/// header, with deflate's worst-case growth.
const MAX_FILE_BYTES: u64 = (MAX_VOXELS as u64) * 4 + (MAX_VOXELS as u64) / 2 + (1 << 24);

fn file_err(file: &Path, e: crate::fsio::FileError) -> LoadError {
    let m = e.to_string();
    let prefix = format!("{}: ", file.display());
    err(file, "file", m.strip_prefix(&prefix).unwrap_or(&m).to_string())
}

fn gunzip(file: &Path, bytes: &[u8], limit: usize) -> Result<Vec<u8>, LoadError> {
    let mut out = Vec::new();
    // Every member of a multi-member stream (bgzip and pigz write those), not just the first.
    MultiGzDecoder::new(bytes)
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
    let bytes = nifti_bytes_of(file, usize::MAX)?;
    parse_nifti(file, &bytes)
}

/// The header of a NIfTI file, without its data (what `voltex check` and the memory budget
/// read first).
pub fn nifti_header_of(file: &Path) -> Result<NiftiHeader, LoadError> {
    nifti_header(file, &nifti_bytes_of(file, 348)?)
}

/// The header and data bytes of a .nii / .nii.gz file, at most `max` of them: the header is
/// read first, then exactly the bytes it implies (vox_offset plus the voxels), and no more,
/// however large the file or its inflated stream.
fn nifti_bytes_of(file: &Path, max: usize) -> Result<Vec<u8>, LoadError> {
    crate::fsio::check_input(file, "volume file", MAX_FILE_BYTES).map_err(|e| file_err(file, e))?;
    let f = std::fs::File::open(file).map_err(|e| err(file, "file", format!("cannot be read: {e}")))?;
    let mut r = std::io::BufReader::new(f);
    let gz = {
        use std::io::BufRead;
        r.fill_buf().map(|b| b.starts_with(&[0x1f, 0x8b])).unwrap_or(false)
    };
    if gz {
        read_nifti(file, MultiGzDecoder::new(r), max)
    } else {
        read_nifti(file, r, max)
    }
}

/// Read a NIfTI stream: the 348-byte header, then what it implies (within `max`).
fn read_nifti(file: &Path, mut r: impl Read, max: usize) -> Result<Vec<u8>, LoadError> {
    let io = |e: std::io::Error| err(file, "file", format!("cannot be read or inflated: {e}"));
    let mut b = Vec::with_capacity(348);
    (&mut r).take(348).read_to_end(&mut b).map_err(io)?;
    if b.len() < 348 || max <= 348 {
        return Ok(b);
    }
    let h = nifti_header(file, &b)?;
    let total = (h.vox_offset + h.data_bytes()).min(max);
    b.reserve_exact(total.saturating_sub(b.len()));
    r.take((total - b.len()) as u64).read_to_end(&mut b).map_err(io)?;
    Ok(b)
}

/// The bytes of a .nii or .nii.gz file (gzip recognised by its magic, inflated within the
/// volume size limit): what `load_nifti` does after reading, and what the fuzzer drives.
pub fn decode_nifti(file: &Path, raw: &[u8]) -> Result<Volume, LoadError> {
    if raw.starts_with(&[0x1f, 0x8b]) {
        parse_nifti(file, &read_nifti(file, MultiGzDecoder::new(raw), usize::MAX)?)
    } else {
        parse_nifti(file, raw)
    }
}

/// What a NIfTI-1 header says, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct NiftiHeader {
    pub dims: [usize; 3],
    pub ty: VoxelType,
    pub endian: Endian,
    pub spacing: [f64; 3],
    /// scl_slope, scl_inter (None: no scaling).
    pub scale: Option<(f64, f64)>,
    pub vox_offset: usize,
}

impl NiftiHeader {
    /// Bytes of voxel data the header implies.
    pub fn data_bytes(&self) -> usize {
        self.dims.iter().product::<usize>() * self.ty.size()
    }
}

pub fn parse_nifti(file: &Path, b: &[u8]) -> Result<Volume, LoadError> {
    let h = nifti_header(file, b)?;
    let off = h.vox_offset;
    let data = b
        .get(off..)
        .ok_or_else(|| err(file, "vox_offset", format!("{off} is past the end of the file ({} bytes)", b.len())))?;
    let mut v = decode(file, data, h.ty, h.endian, h.dims, h.spacing, h.scale)?;
    v.name = file.file_stem().map(|s| s.to_string_lossy().trim_end_matches(".nii").to_string()).unwrap_or_default();
    Ok(v)
}

/// Validate the 348-byte NIfTI-1 header at the start of `b`.
pub fn nifti_header(file: &Path, b: &[u8]) -> Result<NiftiHeader, LoadError> {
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
    // Bytes 348..352 are the extension flag of a single .nii file: data starts at 352 or later.
    if !(vox_offset.is_finite() && vox_offset >= 352.0 && vox_offset <= (1u32 << 30) as f32) {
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
    Ok(NiftiHeader { dims, ty, endian, spacing, scale, vox_offset: vox_offset as usize })
}

/// Options of the file loaders that widen what a file may reach.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Let an NRRD header name a detached data file outside its own folder (`[dataset]
    /// allow_external_data = true`); by default `data file: /etc/passwd` or `../x.raw` is
    /// refused.
    pub allow_external_data: bool,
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
/// endian, encoding raw or gzip, spacings or space directions, line skip and byte skip.
pub fn load_nrrd(file: &Path) -> Result<Volume, LoadError> {
    load_nrrd_with(file, LoadOptions::default())
}

pub fn load_nrrd_with(file: &Path, opts: LoadOptions) -> Result<Volume, LoadError> {
    let (header, f) = read_nrrd_header(file)?;
    let h = nrrd_header(file, &header)?;
    let payload = if h.data_file.is_some() {
        Vec::new()
    } else {
        // Attached data: at most what the payload can take (raw, or gzip of it), after skips.
        let limit = h.bytes_needed as u64 + h.bytes_needed as u64 / 8 + (1 << 16) + h.skip_allowance();
        let mut out = Vec::new();
        f.take(limit + 1).read_to_end(&mut out).map_err(|e| err(file, "data", format!("cannot be read: {e}")))?;
        if out.len() as u64 > limit {
            return Err(err(file, "data", format!("is more than {limit} bytes, more than the header's sizes need")));
        }
        out
    };
    nrrd_volume(file, &h, &payload, opts)
}

/// The header of an NRRD file without its data (what `voltex check` and the memory budget
/// read first).
pub fn nrrd_header_of(file: &Path) -> Result<NrrdHeader, LoadError> {
    let (header, _) = read_nrrd_header(file)?;
    nrrd_header(file, &header)
}

/// The header text of an NRRD file (up to its first empty line, LF or CRLF), and the file
/// positioned after it.
fn read_nrrd_header(file: &Path) -> Result<(Vec<u8>, std::io::BufReader<std::fs::File>), LoadError> {
    use std::io::BufRead;
    crate::fsio::check_input(file, "volume file", MAX_FILE_BYTES).map_err(|e| file_err(file, e))?;
    let f = std::fs::File::open(file).map_err(|e| err(file, "file", format!("cannot be read: {e}")))?;
    let mut r = std::io::BufReader::new(f);
    let mut header = Vec::new();
    loop {
        let start = header.len();
        let n = (&mut r)
            .take(crate::fsio::MAX_TEXT_BYTES + 1 - header.len().min(crate::fsio::MAX_TEXT_BYTES as usize) as u64)
            .read_until(b'\n', &mut header)
            .map_err(|e| err(file, "file", format!("cannot be read: {e}")))?;
        if header.len() as u64 > crate::fsio::MAX_TEXT_BYTES {
            return Err(err(file, "header", "has no empty line in its first 16 MiB (where is the data?)"));
        }
        let line = &header[start..];
        if n == 0 || line == b"\n" || line == b"\r\n" {
            break;
        }
        if start == 0 && !line.starts_with(b"NRRD000") {
            break;
        }
    }
    Ok((header, r))
}

/// A parsed NRRD header.
#[derive(Clone, Debug, PartialEq)]
pub struct NrrdHeader {
    pub dims: [usize; 3],
    pub ty: VoxelType,
    pub endian: Endian,
    pub spacing: [f64; 3],
    pub gzip: bool,
    /// The detached data file as written in the header.
    pub data_file: Option<String>,
    pub line_skip: usize,
    /// Bytes to skip before the data (of the decompressed stream with gzip); -1 with raw
    /// encoding: the data are the last bytes of the file.
    pub byte_skip: i64,
    pub bytes_needed: usize,
}

impl NrrdHeader {
    fn skip_allowance(&self) -> u64 {
        self.byte_skip.max(0) as u64 + self.line_skip as u64 * 4096
    }
}

pub fn parse_nrrd(file: &Path, raw: &[u8]) -> Result<Volume, LoadError> {
    if !raw.starts_with(b"NRRD000") {
        return Err(err(file, "magic", "does not start with NRRD000x: not a NRRD file"));
    }
    // The header ends at the first empty line (LF or CRLF line ends).
    let mut end = None;
    let mut pos = 0;
    while pos < raw.len() {
        let next = raw[pos..].iter().position(|&c| c == b'\n').map(|i| pos + i + 1).unwrap_or(raw.len());
        let line = &raw[pos..next];
        if line == b"\n" || line == b"\r\n" {
            end = Some(next);
            break;
        }
        pos = next;
    }
    let (header, data) = match end {
        Some(e) => (&raw[..e], &raw[e..]),
        None => (raw, &raw[raw.len()..]),
    };
    let h = nrrd_header(file, header)?;
    nrrd_volume(file, &h, data, LoadOptions::default())
}

/// Validate the header text (the magic line through the empty line).
pub fn nrrd_header(file: &Path, header: &[u8]) -> Result<NrrdHeader, LoadError> {
    if !header.starts_with(b"NRRD000") {
        return Err(err(file, "magic", "does not start with NRRD000x: not a NRRD file"));
    }
    let header = std::str::from_utf8(header).map_err(|_| err(file, "header", "is not text"))?;
    let mut fields = std::collections::HashMap::new();
    for line in header.lines().skip(1) {
        if line.starts_with('#') || line.trim().is_empty() {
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
    let gzip = match get("encoding")?.as_str() {
        "raw" => false,
        "gzip" | "gz" => true,
        other => return Err(err(file, "encoding", format!("`{other}` is not supported; use raw or gzip"))),
    };
    let line_skip = match fields.get("line skip").or(fields.get("lineskip")) {
        None => 0,
        Some(v) => v
            .parse::<usize>()
            .ok()
            .filter(|&n| n <= 1 << 20)
            .ok_or_else(|| err(file, "line skip", format!("`{v}` must be a number of lines, 0 to 1048576")))?,
    };
    let byte_skip = match fields.get("byte skip").or(fields.get("byteskip")) {
        None => 0,
        Some(v) => {
            v.parse::<i64>().ok().filter(|&n| (-1..=1 << 32).contains(&n) && !(gzip && n == -1)).ok_or_else(|| {
                err(file, "byte skip", format!("`{v}` must be a byte count, or -1 (data at the end) with raw encoding"))
            })?
        }
    };
    Ok(NrrdHeader {
        dims: [sizes[0], sizes[1], sizes[2]],
        ty,
        endian,
        spacing,
        gzip,
        data_file: fields.get("data file").or(fields.get("datafile")).cloned(),
        line_skip,
        byte_skip,
        bytes_needed: sizes[0] * sizes[1] * sizes[2] * ty.size(),
    })
}

/// The voxels of a parsed header: from the attached `data`, or from its detached data file
/// (in the header's folder or below it unless `opts` allows more).
fn nrrd_volume(file: &Path, h: &NrrdHeader, data: &[u8], opts: LoadOptions) -> Result<Volume, LoadError> {
    let need = h.bytes_needed;
    let detached;
    let mut payload: &[u8] = match &h.data_file {
        Some(df) => {
            let p = detached_path(file, df, opts)?;
            let limit = need as u64 + need as u64 / 8 + (1 << 16) + h.skip_allowance();
            detached = crate::fsio::read_bounded(&p, "detached data file", limit)
                .map_err(|e| err(file, "data file", e.to_string()))?;
            &detached
        }
        None => data,
    };
    for _ in 0..h.line_skip {
        match payload.iter().position(|&c| c == b'\n') {
            Some(i) => payload = &payload[i + 1..],
            None => return Err(err(file, "line skip", format!("{} lines are more than the data holds", h.line_skip))),
        }
    }
    let inflated;
    if h.gzip {
        inflated = gunzip(file, payload, need + h.byte_skip.max(0) as usize + 16)?;
        payload = &inflated;
    }
    let payload = match h.byte_skip {
        -1 => payload.get(payload.len().saturating_sub(need)..).unwrap_or(payload),
        n => payload
            .get(n as usize..)
            .ok_or_else(|| err(file, "byte skip", format!("{n} is more than the {} bytes of data", payload.len())))?,
    };
    let mut v = decode(file, payload, h.ty, h.endian, h.dims, h.spacing, None)?;
    v.name = file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    Ok(v)
}

/// The detached data file `df` of header `file`: resolved against the header's folder,
/// symlinks resolved, and refused outside that folder unless allowed.
fn detached_path(file: &Path, df: &str, opts: LoadOptions) -> Result<PathBuf, LoadError> {
    let dir = match file.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let p = dir.join(df);
    if opts.allow_external_data {
        return Ok(p);
    }
    // An absolute path or a `..` step is refused as written, before the file system is
    // asked anything about it (whether it exists outside the folder is none of our business).
    let refuse = |to: String| {
        err(
            file,
            "data file",
            format!(
                "`{df}` {to}, outside the header's folder {}; move the data beside the header, \
                 or set `allow_external_data = true` in [dataset] if you trust this header",
                dir.display()
            ),
        )
    };
    let escapes = Path::new(df).components().any(|c| {
        matches!(c, std::path::Component::ParentDir | std::path::Component::RootDir | std::path::Component::Prefix(_))
    });
    if escapes {
        return Err(refuse("names a path by `..` or from the root".into()));
    }
    let real_dir =
        std::fs::canonicalize(&dir).map_err(|e| err(file, "data file", format!("{}: {e}", dir.display())))?;
    let real = std::fs::canonicalize(&p).map_err(|e| err(file, "data file", format!("{}: {e}", p.display())))?;
    if !real.starts_with(&real_dir) {
        return Err(refuse(format!("resolves to {}", real.display())));
    }
    Ok(real)
}

/// A volume file by extension: .nii / .nii.gz (NIfTI-1), .nrrd / .nhdr (NRRD).
pub fn load_file(file: &Path) -> Result<Volume, LoadError> {
    load_file_with(file, LoadOptions::default())
}

pub fn load_file_with(file: &Path, opts: LoadOptions) -> Result<Volume, LoadError> {
    let name = file.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if name.ends_with(".nii") || name.ends_with(".nii.gz") {
        load_nifti(file)
    } else if name.ends_with(".nrrd") || name.ends_with(".nhdr") {
        load_nrrd_with(file, opts)
    } else {
        Err(unknown_extension(file))
    }
}

/// Dimensions and voxel type of a volume file from its header alone: what `voltex check`
/// reports and what the memory budget is computed from, before any voxel is read.
pub fn probe_file(file: &Path) -> Result<([usize; 3], VoxelType), LoadError> {
    let name = file.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
    if name.ends_with(".nii") || name.ends_with(".nii.gz") {
        nifti_header_of(file).map(|h| (h.dims, h.ty))
    } else if name.ends_with(".nrrd") || name.ends_with(".nhdr") {
        nrrd_header_of(file).map(|h| (h.dims, h.ty))
    } else {
        Err(unknown_extension(file))
    }
}

fn unknown_extension(file: &Path) -> LoadError {
    err(file, "file", "has no known extension: .nii, .nii.gz, .nrrd or .nhdr (headerless data: kind = \"raw\")")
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
