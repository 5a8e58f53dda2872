//! NIfTI-1 and NRRD loaders: round trips, a corpus of malformed files (each a clear error
//! naming the field, never a panic), random bytes, and the real head CT and MRI, which
//! `make data` fetches (`make test` does it first); without them those tests fail, naming
//! `make data`.

mod common;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use voltex::volume::io::{load_file, nifti_bytes, parse_nifti, parse_nrrd};
use voltex::volume::{synth, Volume, VoxelType, Voxels};

fn tmp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("voltex-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn small() -> Volume {
    let mut v = synth::steps([5, 4, 3], 3, VoxelType::I16, 0.0, 1.0);
    v.spacing = [0.5, 1.0, 2.0];
    v
}

fn gz(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(bytes).unwrap();
    e.finish().unwrap()
}

#[test]
fn nifti_round_trips_plain_and_gzip_with_spacing() {
    let v = small();
    for (name, bytes) in [("a.nii", nifti_bytes(&v)), ("a.nii.gz", gz(&nifti_bytes(&v)))] {
        let back = load_file(&tmp(name, &bytes)).unwrap();
        assert_eq!(back.dims, v.dims);
        assert_eq!(back.spacing, v.spacing);
        assert_eq!(back.voxels, v.voxels);
    }
}

#[test]
fn nifti_scl_slope_and_inter_apply() {
    let mut b = nifti_bytes(&small());
    b[112..116].copy_from_slice(&2f32.to_le_bytes());
    b[116..120].copy_from_slice(&(-1f32).to_le_bytes());
    let v = parse_nifti(Path::new("s.nii"), &b).unwrap();
    let Voxels::F32(d) = &v.voxels else { panic!("scaled data becomes float") };
    let Voxels::I16(orig) = &small().voxels else { unreachable!() };
    assert_eq!(d[7], orig[7] as f32 * 2.0 - 1.0);
}

#[test]
fn nrrd_raw_gzip_detached_and_space_directions() {
    let v = small();
    let Voxels::I16(d) = &v.voxels else { unreachable!() };
    let data: Vec<u8> = d.iter().flat_map(|x| x.to_le_bytes()).collect();
    let header = |enc: &str| {
        format!("NRRD0004\n# comment\ntype: short\ndimension: 3\nsizes: 5 4 3\nendian: little\nencoding: {enc}\nspacings: 0.5 1 2\n\n")
    };
    let mut raw = header("raw").into_bytes();
    raw.extend_from_slice(&data);
    let a = parse_nrrd(Path::new("a.nrrd"), &raw).unwrap();
    assert_eq!((a.dims, a.spacing), (v.dims, v.spacing));
    assert_eq!(a.voxels, v.voxels);
    let mut g = header("gzip").into_bytes();
    g.extend_from_slice(&gz(&data));
    assert_eq!(parse_nrrd(Path::new("g.nrrd"), &g).unwrap().voxels, v.voxels);
    tmp("d.raw", &data);
    let nhdr = "NRRD0004\ntype: short\ndimension: 3\nsizes: 5 4 3\nencoding: raw\nspace directions: (0.5,0,0) (0,1,0) (0,0,2)\ndata file: d.raw\n\n";
    let p = tmp("d.nhdr", nhdr.as_bytes());
    let d = load_file(&p).unwrap();
    assert_eq!((d.spacing, d.voxels), (v.spacing, v.voxels));
}

/// Each malformed file names the field at fault.
#[test]
fn malformed_corpus_gives_one_clear_error_each() {
    let good = nifti_bytes(&small());
    let set = |o: usize, v: &[u8]| {
        let mut b = good.clone();
        b[o..o + v.len()].copy_from_slice(v);
        b
    };
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated header", good[..100].to_vec(), "header"),
        ("wrong sizeof_hdr", set(0, &349i32.to_le_bytes()), "sizeof_hdr"),
        ("bad magic", set(344, b"ni1\0"), "magic"),
        ("2D", set(40, &2i16.to_le_bytes()), "dim[0]"),
        ("zero dim", set(44, &0i16.to_le_bytes()), "dim"),
        (
            "time series",
            set(40, &4i16.to_le_bytes()).into_iter().enumerate().map(|(i, x)| if i == 48 { 5 } else { x }).collect(),
            "dim",
        ),
        ("complex datatype", set(70, &32i16.to_le_bytes()), "datatype"),
        ("bitpix disagrees with datatype", set(72, &8i16.to_le_bytes()), "bitpix"),
        ("bitpix zero", set(72, &0i16.to_le_bytes()), "bitpix"),
        ("datatype disagrees with bitpix", set(70, &2i16.to_le_bytes()), "bitpix"),
        ("NaN pixdim", set(84, &f32::NAN.to_le_bytes()), "pixdim"),
        ("zero pixdim", set(88, &0f32.to_le_bytes()), "pixdim"),
        ("vox_offset inside header", set(108, &100f32.to_le_bytes()), "vox_offset"),
        ("vox_offset past end", set(108, &1e9f32.to_le_bytes()), "vox_offset"),
        ("truncated data", good[..good.len() - 10].to_vec(), "data"),
        ("infinite slope", set(112, &f32::INFINITY.to_le_bytes()), "scl_slope"),
    ];
    for (what, bytes, field) in cases {
        let e = parse_nifti(Path::new("bad.nii"), &bytes).unwrap_err();
        assert_eq!(e.field, field, "{what}: {e}");
        assert!(e.to_string().starts_with("bad.nii: "), "{what}: {e}");
    }
    let nrrd: Vec<(&str, &str, &str)> = vec![
        ("no magic", "P6\n", "magic"),
        ("no type", "NRRD0004\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n", "header"),
        ("4D", "NRRD0004\ntype: float\ndimension: 4\nsizes: 1 1 1 1\nencoding: raw\n\n", "dimension"),
        ("bad type", "NRRD0004\ntype: double\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n", "type"),
        ("bad sizes", "NRRD0004\ntype: float\ndimension: 3\nsizes: 1 x 1\nencoding: raw\n\n", "sizes"),
        ("huge sizes", "NRRD0004\ntype: float\ndimension: 3\nsizes: 99999 99999 99999\nencoding: raw\n\n", "sizes"),
        ("bad encoding", "NRRD0004\ntype: float\ndimension: 3\nsizes: 1 1 1\nencoding: bzip2\n\n", "encoding"),
        (
            "bad spacing",
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 1 1 1\nencoding: raw\nspacings: 1 -1 1\n\n",
            "spacings",
        ),
        ("short data", "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\nabc", "data"),
        ("bad gzip", "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: gzip\n\nnot gzip", "gzip"),
        (
            "missing data file",
            "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: nowhere.raw\n\n",
            "data file",
        ),
    ];
    let mut nan = b"NRRD0004\ntype: float\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n".to_vec();
    nan.extend_from_slice(&f32::NAN.to_le_bytes());
    assert_eq!(parse_nrrd(Path::new("nan.nrrd"), &nan).unwrap_err().field, "voxels");
    for (what, text, field) in nrrd {
        let e = parse_nrrd(Path::new("bad.nrrd"), text.as_bytes()).unwrap_err();
        assert_eq!(e.field, field, "{what}: {e}");
    }
    let e = load_file(Path::new("volume.vtk")).unwrap_err();
    assert!(e.message.contains(".nii"), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn parsers_never_panic_on_random_or_mutated_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..600), at in 0usize..360, val in any::<u8>()) {
        let _ = parse_nifti(Path::new("f.nii"), &bytes);
        let _ = parse_nrrd(Path::new("f.nrrd"), &bytes);
        let mut good = nifti_bytes(&small());
        if at < good.len() {
            good[at] = val;
        }
        let _ = parse_nifti(Path::new("m.nii"), &good);
        let mut text = b"NRRD0004\ntype: short\ndimension: 3\nsizes: 5 4 3\nencoding: raw\n\n".to_vec();
        text.extend_from_slice(&bytes);
        if at < text.len() {
            text[at] = val;
        }
        let _ = parse_nrrd(Path::new("m.nrrd"), &text);
    }
}

/// A real volume under data/: absent, the test fails (it is never skipped).
fn data(name: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("data").join(name);
    assert!(p.is_file(), "{} is absent: run `make data` (tools/fetch-data.sh) to fetch the real volumes", p.display());
    p
}

#[test]
fn real_mri_loads_as_the_package_describes() {
    let p = data("ch2.nii.gz");
    let t = std::time::Instant::now();
    let v = load_file(&p).unwrap();
    eprintln!("ch2.nii.gz loaded in {:.0} ms", t.elapsed().as_secs_f64() * 1e3);
    assert_eq!(v.dims, [181, 217, 181]);
    assert_eq!(v.voxels.ty(), VoxelType::U8);
    assert_eq!(v.spacing, [1.0; 3]);
}

#[test]
fn real_ct_and_mri_render_like_the_reference() {
    data("cranium.raw");
    data("ch2.nii.gz");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes");
    common::with_gpu(|ctx, sh| {
        for (scene, tol) in [
            ("ct-skin-bone.toml", common::Tolerance { rmse: 1e-3, max_abs: 0.05, pct_over: 0.5 }),
            ("ct-bone-iso.toml", common::ISO_TOL),
            ("mri-post.toml", common::Tolerance { rmse: 1e-3, max_abs: 0.05, pct_over: 0.5 }),
            ("ct-dist.toml", common::ISO_TOL),
        ] {
            let set = ["viewport.width=64".to_string(), "viewport.height=64".to_string(), "samples=128".to_string()];
            let s = voltex::scene::file::load(&dir.join(scene), &set).unwrap();
            common::check_against_reference(ctx, sh, &s, tol, 0.05);
        }
    });
}

/// The CTHeadDist-like field: leaping on and off give the same image.
#[test]
fn real_ct_distance_field_leaps_without_changing_the_image() {
    data("cranium.raw");
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/ct-dist.toml");
    let set = |leap: &str| {
        ["viewport.width=64", "viewport.height=64", "samples=128", leap]
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
    };
    let on = voltex::scene::file::load(&p, &set("accel.leaping=distance")).unwrap();
    let off = voltex::scene::file::load(&p, &set("accel.leaping=off")).unwrap();
    common::with_gpu(|ctx, sh| {
        let (pa, pb) = (voltex::scene::Prepared::new(&on).unwrap(), voltex::scene::Prepared::new(&off).unwrap());
        let a = common::gpu_render(ctx, sh, &on, &pa).image;
        let b = common::gpu_render(ctx, sh, &off, &pb).image;
        assert_eq!(a.error(&b, common::VISIBLE).max_abs, 0.0);
        assert!(a.coverage() > 0.05, "the skull is visible");
    });
}

/// The fuzz targets' seed corpus (tools/fuzz/seeds, where cargo fuzz's reproducers are kept
/// too) runs here on every CI build: each file parses to a self-consistent volume or gives
/// one error, and the well-formed seeds parse.
#[test]
fn fuzz_seeds_parse_or_fail_cleanly() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/fuzz/seeds");
    let mut seen = 0;
    for (dir, parse) in [
        (
            "nifti",
            voltex::volume::io::decode_nifti as fn(&Path, &[u8]) -> Result<Volume, voltex::volume::raw::LoadError>,
        ),
        ("nrrd", parse_nrrd),
    ] {
        let mut files: Vec<PathBuf> = std::fs::read_dir(root.join(dir)).unwrap().map(|e| e.unwrap().path()).collect();
        files.sort();
        for f in files {
            let bytes = std::fs::read(&f).unwrap();
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            // The parser sees the seed under its own name (gzip is chosen by the name).
            match parse(Path::new(&name), &bytes) {
                Ok(v) => assert_eq!(v.voxels.len(), v.dims.iter().product::<usize>(), "{name}"),
                Err(e) => {
                    let expected_bad = ["truncated", "dev-zero", "crash-", "oom-", "timeout-"];
                    assert!(expected_bad.iter().any(|b| name.contains(b)), "{name}: a well-formed seed failed: {e}");
                    assert!(e.to_string().starts_with(&name), "{name}: {e}");
                }
            }
            seen += 1;
        }
    }
    assert!(seen >= 10, "the seed corpus is missing ({seen} files)");
}

/// A detached data file that is a device (or a FIFO) is refused, not read forever.
#[test]
fn nrrd_data_file_must_be_a_bounded_regular_file() {
    let hdr = "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: /dev/zero\n\n";
    // Outside the header's folder: refused before it is even opened.
    let e = parse_nrrd(Path::new("z.nhdr"), hdr.as_bytes()).unwrap_err();
    assert_eq!(e.field, "data file", "{e}");
    assert!(e.message.contains("outside the header's folder"), "{e}");
    // Allowed outside, a device is still not a data file.
    let z = tmp("z.nhdr", hdr.as_bytes());
    let opts = voltex::volume::io::LoadOptions { allow_external_data: true };
    let e = voltex::volume::io::load_file_with(&z, opts).unwrap_err();
    assert_eq!(e.field, "data file", "{e}");
    assert!(e.message.contains("regular file"), "{e}");
    tmp("big.raw", &vec![0u8; 1 << 20]);
    let p =
        tmp("big.nhdr", b"NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: big.raw\n\n");
    let e = load_file(&p).unwrap_err();
    assert!(e.field == "data file" && e.message.contains("more than"), "{e}");
}
