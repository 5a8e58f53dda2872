//! The corpus of bad inputs (issue 19): each case runs the `voltex` (or `voltex-demo`) binary
//! on a generated bad file in a temporary folder and requires a non-zero exit, the expected
//! words in the error, no panic, an end within a generous timeout (no hang) and, where memory
//! is the point, an end under an address-space limit.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The corpus's working folder, emptied once per run: under cargo's target/tmp, so that runs
/// do not pile up 15 MB each in the system's temporary folder.
fn dir() -> PathBuf {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad-inputs");
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    })
    .clone()
}

struct Outcome {
    code: Option<i32>,
    stderr: String,
}

/// Run `bin args` in `cwd` with a timeout (the "no hang" bound) and, optionally, an address
/// space limit in MiB (the "bounded memory" bound: an allocation past it fails).
fn run(bin: &str, args: &[&str], cwd: &Path, vmem_mib: Option<u64>) -> Outcome {
    let mut c = match vmem_mib {
        Some(m) => {
            let mut c = Command::new("sh");
            c.arg("-c").arg(format!("ulimit -v {}; exec \"$0\" \"$@\"", m * 1024)).arg(bin).args(args);
            c
        }
        None => {
            let mut c = Command::new(bin);
            c.args(args);
            c
        }
    };
    c.current_dir(cwd).env("XDG_RUNTIME_DIR", "/tmp").stdin(Stdio::null()).stdout(Stdio::null());
    let mut child = c.stderr(Stdio::piped()).spawn().unwrap();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut stderr = String::new();
            use std::io::Read;
            child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
            return Outcome { code: status.code(), stderr };
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!("{bin} {args:?} still running after 120 s: it hangs");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

const VOLTEX: &str = env!("CARGO_BIN_EXE_voltex");

/// A bad input: non-zero exit (not a signal), one `error:` line with every word of `expect`,
/// no panic.
fn refused(o: &Outcome, case: &str, expect: &[&str]) {
    assert_eq!(o.code, Some(1), "{case}: exit {:?}, stderr:\n{}", o.code, o.stderr);
    assert!(!o.stderr.contains("panicked"), "{case}: panic:\n{}", o.stderr);
    for w in expect {
        assert!(o.stderr.contains(w), "{case}: `{w}` missing from:\n{}", o.stderr);
    }
}

fn nifti(dims: [i16; 3], vox_offset: f32) -> Vec<u8> {
    let mut h = vec![0u8; 352];
    h[0..4].copy_from_slice(&348i32.to_le_bytes());
    h[40..42].copy_from_slice(&3i16.to_le_bytes());
    for a in 0..3 {
        h[42 + 2 * a..44 + 2 * a].copy_from_slice(&dims[a].to_le_bytes());
    }
    h[70..72].copy_from_slice(&2i16.to_le_bytes());
    h[72..74].copy_from_slice(&8i16.to_le_bytes());
    for a in 0..3 {
        h[80 + 4 * a..84 + 4 * a].copy_from_slice(&1f32.to_le_bytes());
    }
    h[108..112].copy_from_slice(&vox_offset.to_le_bytes());
    h[344..348].copy_from_slice(b"n+1\0");
    h
}

fn gz(bytes: &[u8]) -> Vec<u8> {
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(bytes).unwrap();
    e.finish().unwrap()
}

fn file_scene(d: &Path, name: &str, volume: &str) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, format!("[dataset]\nkind = \"file\"\npath = \"{volume}\"\n")).unwrap();
    p
}

#[test]
fn outputs_are_refused_before_rendering_and_never_truncated() {
    let d = dir().join("out");
    std::fs::create_dir_all(&d).unwrap();
    for (flag, name) in [("-o", "precious.jpg"), ("-o", "precious.tiff"), ("--samples-out", "x.jpg")] {
        let p = d.join(name);
        std::fs::write(&p, b"precious").unwrap();
        let o = run(VOLTEX, &["render", "--validation", "off", flag, p.to_str().unwrap()], &d, None);
        refused(&o, name, &[name, "must end in .png"]);
        assert_eq!(std::fs::read(&p).unwrap(), b"precious", "{name} was damaged");
    }
    let o = run(VOLTEX, &["render", "--validation", "off", "-o", d.to_str().unwrap()], &d, None);
    refused(&o, "-o folder", &["is a folder"]);
    let o = run(VOLTEX, &["render", "--validation", "off", "-o", "/dev/full"], &d, None);
    refused(&o, "-o /dev/full", &["/dev/full", "character device"]);
    let o = run(VOLTEX, &["render", "--validation", "off", "-o", "no/such/folder/x.png"], &d, None);
    refused(&o, "-o missing folder", &["does not exist"]);
}

/// A sample counter larger than the device's maxStorageBufferRange is refused before any
/// frame, and nothing is written: two u32 a pixel (on lavapipe, 128 MiB, a 4097^2 viewport is
/// past it), and four where the scene skips, as it then counts the look-ups too (2897^2,
/// which would fit without them). A device whose limit the largest viewport (8192^2) cannot
/// pass renders it.
#[test]
fn a_sample_counter_past_the_storage_limit_is_refused() {
    use voltex::vk::{Context, ContextOptions, Validation};
    std::env::set_var("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()));
    let ctx = Context::new(&ContextOptions { validation: Validation::Off, ..Default::default() }).unwrap();
    let limit = ctx.limits.max_storage_buffer_range as u64;
    drop(ctx);
    for (bytes, extra) in [(8u64, None), (16, Some("accel.skipping=tf"))] {
        let side = (((limit / bytes) as f64).sqrt() as u64 + 1).min(8192);
        let d = dir().join(format!("counter-{bytes}"));
        std::fs::create_dir_all(&d).unwrap();
        let (img, counts) = (d.join("img.png"), d.join("counts.png"));
        let (w, h) = (format!("viewport.width={side}"), format!("viewport.height={side}"));
        let args = ["render", "--validation", "off", "--frames", "1", "--set", &w, "--set", &h, "-o"];
        let mut args: Vec<&str> = args.to_vec();
        args.extend([img.to_str().unwrap(), "--samples-out", counts.to_str().unwrap()]);
        if let Some(x) = extra {
            args.extend(["--set", x]);
        }
        let o = run(VOLTEX, &args, &d, None);
        if bytes * side * side > limit {
            let at = format!("count_samples at {side}x{side}");
            refused(&o, "counter past the limit", &[&at, "maxStorageBufferRange", "smaller viewport"]);
            assert!(!img.exists() && !counts.exists());
        } else {
            assert_eq!(o.code, Some(0), "{side}^2 within the device's limit {limit}:\n{}", o.stderr);
        }
    }
}

#[test]
fn inputs_must_be_regular_files() {
    let d = dir().join("in");
    std::fs::create_dir_all(&d).unwrap();
    let o = run(VOLTEX, &["render", "--validation", "off", "/dev/zero"], &d, Some(2048));
    refused(&o, "scene /dev/zero", &["/dev/zero", "character device"]);
    let o = run(VOLTEX, &["check", "--set", "tf=\"/dev/zero\""], &d, Some(2048));
    refused(&o, "tf /dev/zero", &["tf", "/dev/zero", "character device"]);
    let fifo = d.join("fifo.toml");
    let _ = std::fs::remove_file(&fifo);
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let o = run(VOLTEX, &["check", fifo.to_str().unwrap()], &d, None);
    refused(&o, "scene FIFO", &["fifo.toml", "FIFO"]);
    let tf_scene = d.join("tf-fifo.toml");
    std::fs::write(&tf_scene, "tf = \"fifo.toml\"\n").unwrap();
    let o = run(VOLTEX, &["check", tf_scene.to_str().unwrap()], &d, None);
    refused(&o, "tf FIFO", &["tf", "FIFO"]);
    let study = d.join("fifo-study.toml");
    std::fs::write(&study, "base = \"fifo.toml\"\n").unwrap();
    let o = run(VOLTEX, &["study", study.to_str().unwrap(), "--out", d.join("s").to_str().unwrap()], &d, None);
    refused(&o, "study base FIFO", &["base", "FIFO"]);
}

#[test]
fn nrrd_data_files_stay_in_the_headers_folder() {
    let d = dir().join("nrrd");
    std::fs::create_dir_all(d.join("sub")).unwrap();
    let header =
        |df: &str| format!("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: {df}\n\n");
    std::fs::write(d.join("passwd.nhdr"), header("/etc/passwd")).unwrap();
    std::fs::write(d.join("up.nhdr"), header("../../../../etc/passwd")).unwrap();
    let _ = std::fs::remove_file(d.join("sub/link.raw"));
    std::os::unix::fs::symlink("/etc/hostname", d.join("sub/link.raw")).unwrap();
    std::fs::write(d.join("link.nhdr"), header("sub/link.raw")).unwrap();
    std::fs::write(d.join("ok.raw"), [0u8, 1, 2, 3, 4, 5, 6, 7]).unwrap();
    std::fs::write(d.join("ok.nhdr"), header("ok.raw")).unwrap();
    for name in ["passwd", "up", "link"] {
        let s = file_scene(&d, &format!("{name}.toml"), &format!("{name}.nhdr"));
        let o = run(VOLTEX, &["check", s.to_str().unwrap()], &d, None);
        refused(&o, name, &["data file", "outside the header's folder", "allow_external_data"]);
    }
    let s = file_scene(&d, "ok.toml", "ok.nhdr");
    let o = run(VOLTEX, &["check", s.to_str().unwrap()], &d, None);
    assert_eq!(o.code, Some(0), "a data file beside the header loads: {}", o.stderr);
}

#[test]
fn nifti_headers_are_read_first_and_vox_offset_checked() {
    let d = dir().join("nii");
    std::fs::create_dir_all(&d).unwrap();
    // vox_offset 348: the 4 extension bytes would become voxels.
    let mut b = nifti([4, 4, 4], 348.0);
    b.extend_from_slice(&[0u8; 64]);
    std::fs::write(d.join("off348.nii"), &b).unwrap();
    let s = file_scene(&d, "off348.toml", "off348.nii");
    let o = run(VOLTEX, &["check", s.to_str().unwrap()], &d, None);
    refused(&o, "vox_offset 348", &["off348.nii", "vox_offset", "352"]);
    // A valid 8^3 header followed by 3 GiB of zeros (48 gzip members of 64 MiB: a 3 MB
    // file) loads within 1 GiB of address space: only the bytes the header implies are inflated.
    let mut data = nifti([8, 8, 8], 352.0);
    data.extend((0..512).map(|i| (i % 251) as u8));
    let mut z = gz(&data);
    let member = gz(&vec![0u8; 64 << 20]);
    for _ in 0..48 {
        z.extend_from_slice(&member);
    }
    std::fs::write(d.join("bomb.nii.gz"), &z).unwrap();
    let s = file_scene(&d, "bomb.toml", "bomb.nii.gz");
    let o = run(VOLTEX, &["check", s.to_str().unwrap()], &d, Some(1024));
    assert_eq!(o.code, Some(0), "header-first loading: {}", o.stderr);
    // Multi-member, as bgzip and pigz write: header and data in separate members.
    let mut mm = gz(&data[..352]);
    mm.extend_from_slice(&gz(&data[352..]));
    std::fs::write(d.join("multi.nii.gz"), &mm).unwrap();
    let v = voltex::volume::io::load_nifti(&d.join("multi.nii.gz")).unwrap();
    assert_eq!(v.dims, [8, 8, 8]);
    // A header claiming 32767^3 voxels is refused from the header alone.
    std::fs::write(d.join("huge.nii.gz"), gz(&nifti([32767, 32767, 32767], 352.0))).unwrap();
    let s = file_scene(&d, "huge.toml", "huge.nii.gz");
    let o = run(VOLTEX, &["check", s.to_str().unwrap()], &d, Some(1024));
    refused(&o, "32767^3", &["huge.nii.gz", "dim", "too large"]);
}

#[test]
fn memory_is_estimated_before_allocating() {
    let d = dir();
    for cmd in ["check", "render"] {
        let o = run(
            VOLTEX,
            &[cmd, "--set", "dataset.kind=\"sphere-dist\"", "--set", "dataset.size=1024", "-o", "x.png"]
                [..if cmd == "check" { 5 } else { 7 }],
            &d,
            Some(4096),
        );
        refused(&o, cmd, &["1024x1024x1024", "GiB of memory", "dataset.size", "volume_precision"]);
    }
}

#[test]
fn check_reports_what_render_would_refuse() {
    let d = dir().join("check");
    std::fs::create_dir_all(&d).unwrap();
    // A raw f32 file with a NaN voxel.
    let mut raw: Vec<u8> = (0..8).flat_map(|i| (i as f32).to_le_bytes()).collect();
    raw[12..16].copy_from_slice(&f32::NAN.to_le_bytes());
    std::fs::write(d.join("nan.raw"), &raw).unwrap();
    let s = d.join("nan.toml");
    std::fs::write(&s, "[dataset]\nkind = \"raw\"\npath = \"nan.raw\"\ndims = [2, 2, 2]\ntype = \"f32\"\n").unwrap();
    let o = run(VOLTEX, &["check", s.to_str().unwrap()], &d, None);
    refused(&o, "NaN voxel", &["nan.raw", "NaN"]);
    // A truncated NIfTI.
    std::fs::write(d.join("short.nii"), nifti([8, 8, 8], 352.0)).unwrap();
    let s = file_scene(&d, "short.toml", "short.nii");
    let o = run(VOLTEX, &["check", s.to_str().unwrap()], &d, None);
    refused(&o, "truncated NIfTI", &["short.nii", "holds 0 bytes"]);
    // check --hard with a broken case.
    let hard = d.join("hard");
    std::fs::create_dir_all(&hard).unwrap();
    std::fs::write(hard.join("random.toml"), [0x93u8, 0x17, 0xff, 0x00, 0x42, 0x9c]).unwrap();
    std::fs::write(hard.join("typo.toml"), "sampels = 64\n").unwrap();
    let o = run(VOLTEX, &["check", "--hard", hard.to_str().unwrap()], &d, None);
    refused(&o, "check --hard", &["random.toml", "typo.toml", "not a valid scene", "sampels"]);
}

#[test]
fn studies_are_bounded() {
    let d = dir().join("study");
    std::fs::create_dir_all(&d).unwrap();
    let axes: String = (0..10).map(|i| format!("\"camera.yaw{i}\" = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]\n")).collect();
    for (name, text, expect) in [
        ("huge.toml", format!("[axes]\n{axes}"), &["configurations", "10000000000"][..]),
        ("nan.toml", "[study]\nmax_spread = nan\nrepeats = 4000000000\n".to_string(), &["max_spread"][..]),
        ("repeats.toml", "[study]\nrepeats = 4000000000\n".to_string(), &["repeats"][..]),
    ] {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        let o = run(VOLTEX, &["study", p.to_str().unwrap(), "--out", d.join("o").to_str().unwrap()], &d, Some(4096));
        refused(&o, name, expect);
    }
}

#[test]
fn overrides_and_demo_keys_say_what_is_wrong() {
    let d = dir();
    let o = run(VOLTEX, &["check", "--set", "effects.0.strength=0.3"], &d, None);
    refused(&o, "effects.0 without effects", &["effects.0.strength", "no `effects` entries"]);
    let o = run(env!("CARGO_BIN_EXE_voltex-demo"), &["--keys", "1:zz", "--frames", "1"], &d, None);
    assert_eq!(o.code, Some(1), "{}", o.stderr);
    assert!(o.stderr.contains("`zz`") && o.stderr.contains("not a control"), "{}", o.stderr);
}

#[test]
fn nrrd_skips_and_crlf_headers_are_honoured() {
    use voltex::volume::io::parse_nrrd;
    let p = Path::new("s.nrrd");
    let body = |extra: &str, eol: &str| {
        format!("NRRD0004{eol}type: uchar{eol}dimension: 3{eol}sizes: 2 2 2{eol}encoding: raw{eol}{extra}{eol}")
            .into_bytes()
    };
    let voxels = [1u8, 2, 3, 4, 5, 6, 7, 8];
    let mut crlf = body("", "\r\n");
    crlf.extend_from_slice(&voxels);
    assert_eq!(parse_nrrd(p, &crlf).unwrap().voxels, voltex::volume::Voxels::U8(voxels.to_vec()));
    let mut skip = body("byte skip: 3\n", "\n");
    skip.extend_from_slice(&[9, 9, 9]);
    skip.extend_from_slice(&voxels);
    assert_eq!(parse_nrrd(p, &skip).unwrap().voxels, voltex::volume::Voxels::U8(voxels.to_vec()));
    let mut lines = body("line skip: 2\n", "\n");
    lines.extend_from_slice(b"junk\nmore junk\n");
    lines.extend_from_slice(&voxels);
    assert_eq!(parse_nrrd(p, &lines).unwrap().voxels, voltex::volume::Voxels::U8(voxels.to_vec()));
    let mut end = body("byte skip: -1\n", "\n");
    end.extend_from_slice(&[7; 5]);
    end.extend_from_slice(&voxels);
    assert_eq!(parse_nrrd(p, &end).unwrap().voxels, voltex::volume::Voxels::U8(voxels.to_vec()));
}

/// Scene values past what float32 holds (issue 19, silent nonsense): each refused by its key,
/// with the allowed range and why, before anything renders.
#[test]
fn values_past_float32_are_refused_by_key() {
    let d = dir();
    let steps = "dataset.kind=\"steps\"";
    for (case, sets, expect) in [
        ("steps scale 1e308", &[steps, "dataset.scale=1e308"][..], &["dataset.scale", "1e308", "float32"][..]),
        ("steps offset -1e39", &[steps, "dataset.offset=-1e39"][..], &["dataset.offset", "float32"][..]),
        (
            "steps levels merge",
            &[steps, "dataset.offset=1e6", "dataset.scale=1e-30"][..],
            &["dataset.scale", "same float32"][..],
        ),
        ("spacing 1e308", &["dataset.spacing=[1e308, 1, 1]"][..], &["dataset.spacing", "[1e-30, 1e30]"][..]),
        ("spacing 1e-300", &["dataset.spacing=[1e-300, 1, 1]"][..], &["dataset.spacing", "[1e-30, 1e30]"][..]),
        ("spacing ratio 1e6", &["dataset.spacing=[1e-6, 1, 1]"][..], &["dataset.spacing", "1e4", "float32"][..]),
        ("zoom 1e8", &["camera.zoom=1e8"][..], &["camera.zoom", "(0, 1e5]", "float32"][..]),
        (
            "fov 1e-6",
            &["camera.projection=\"perspective\"", "camera.fov=1e-6"][..],
            &["camera.fov", "[1e-3, 179)", "float32"][..],
        ),
        (
            "narrow fov x zoom",
            &["camera.projection=\"perspective\"", "camera.fov=1e-3", "camera.zoom=100"][..],
            &["camera.zoom", "at most", "float32"][..],
        ),
        ("window overflows", &["dataset.window=[-1e308, 1e308]"][..], &["dataset.window"][..]),
    ] {
        let mut args = vec!["render", "--validation", "off", "-o", "x.png"];
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = run(VOLTEX, &args, &d, None);
        refused(&o, case, expect);
        assert!(!d.join("x.png").exists(), "{case}: rendered");
    }
    // The same bounds from `check`.
    let o = run(VOLTEX, &["check", "--set", "camera.zoom=1e8"], &d, None);
    refused(&o, "check zoom 1e8", &["camera.zoom"]);
}

/// NaN and Inf voxels of a raw or NIfTI f32 file are refused by name, with their count; a
/// header's spacing past float32's range is refused like the scene key.
#[test]
fn non_finite_voxels_and_header_spacings_are_counted_and_refused() {
    let d = dir().join("finite");
    std::fs::create_dir_all(&d).unwrap();
    let mut vals = [0.5f32; 8];
    vals[1] = f32::NAN;
    vals[5] = f32::INFINITY;
    vals[6] = f32::NAN;
    let raw: Vec<u8> = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
    std::fs::write(d.join("nan3.raw"), &raw).unwrap();
    let s = d.join("nan3.toml");
    std::fs::write(&s, "[dataset]\nkind = \"raw\"\npath = \"nan3.raw\"\ndims = [2, 2, 2]\ntype = \"f32\"\n").unwrap();
    for cmd in ["check", "render"] {
        let o = run(
            VOLTEX,
            &[cmd, s.to_str().unwrap(), "--validation", "off", "-o", "x.png"][..if cmd == "check" { 2 } else { 6 }],
            &d,
            None,
        );
        refused(&o, &format!("{cmd} raw NaN"), &["nan3.raw", "3 of 8 voxels are not finite", "2 NaN, 1 Inf"]);
    }
    // NIfTI float32 (datatype 16, bitpix 32) with NaN voxels.
    let mut h = nifti([2, 2, 2], 352.0);
    h[70..72].copy_from_slice(&16i16.to_le_bytes());
    h[72..74].copy_from_slice(&32i16.to_le_bytes());
    h.extend_from_slice(&raw);
    std::fs::write(d.join("nan.nii"), &h).unwrap();
    let s = file_scene(&d, "nan-nii.toml", "nan.nii");
    let o = run(VOLTEX, &["check", s.to_str().unwrap()], &d, None);
    refused(&o, "NIfTI NaN", &["nan.nii", "3 of 8 voxels are not finite"]);
    // A NIfTI header whose pixdim anisotropy is past float32.
    let mut h = nifti([2, 2, 2], 352.0);
    h[80..84].copy_from_slice(&1e-7f32.to_le_bytes());
    h.extend_from_slice(&[7u8; 8]);
    std::fs::write(d.join("thin.nii"), &h).unwrap();
    let s = file_scene(&d, "thin.toml", "thin.nii");
    let o = run(VOLTEX, &["check", s.to_str().unwrap()], &d, None);
    refused(&o, "NIfTI thin pixdim", &["thin.nii", "spacing", "dataset.spacing"]);
}

/// A study that would measure nothing says so and exits non-zero: an axis that is not a scene
/// key (with a suggestion), `converged_samples = 0`, and every configuration not applicable.
#[test]
fn studies_that_measure_nothing_fail() {
    let d = dir().join("study-nothing");
    std::fs::create_dir_all(&d).unwrap();
    for (name, text, expect) in [
        (
            "typo.toml",
            "[axes]\nsampels = [16, 32]\n",
            &["axes.sampels", "not a scene key", "did you mean `samples`"][..],
        ),
        (
            "typo-nested.toml",
            "[axes]\ncamera = { yaww = [0, 30] }\n",
            &["axes.camera.yaww", "did you mean `camera.yaw`"][..],
        ),
        ("iso-index.toml", "[axes]\n\"isos.0.valeu\" = [0.2]\n", &["isos.0.valeu", "did you mean `isos.0.value`"][..]),
        ("converged.toml", "[study]\nconverged_samples = 0\n", &["converged_samples", "1..=65536"][..]),
        (
            "all-na.toml",
            "[study]\nframes = 1\nwarmup = 0\nmax_load = 1000\n[axes]\nsamples = [0, 70000]\n",
            &["measured nothing", "all 2 configurations", "samples"][..],
        ),
    ] {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        let o = run(
            VOLTEX,
            &["study", p.to_str().unwrap(), "--validation", "off", "--out", d.join("o").to_str().unwrap()],
            &d,
            None,
        );
        refused(&o, name, expect);
    }
}

/// A brute-force pre-integration table past a minute's work is refused before it starts,
/// with the estimate and the builders that are fast.
#[test]
fn slow_preintegration_is_refused_with_its_estimate() {
    let d = dir();
    let pre = ["--set", "classification=\"pre\"", "--set", "preintegration=\"brute\""];
    for cmd in ["check", "render"] {
        let mut args = vec![cmd, "--validation", "off", "--set", "preint_size=2048", "-o", "x.png"];
        if cmd == "check" {
            args.retain(|a| !["--validation", "off", "-o", "x.png"].contains(a));
        }
        args.extend(pre);
        let start = Instant::now();
        let o = run(VOLTEX, &args, &d, None);
        refused(&o, cmd, &["preint_size", "2048", "brute", "s here", "at most 1024", "engel", "lum"]);
        assert!(start.elapsed() < Duration::from_secs(30), "{cmd}: refused only after {:?}", start.elapsed());
    }
}

/// Bad key frames (thesis Sect. 4.4.3) are refused by `check` and `render` with the key as
/// the user writes it and why; bad `--animate` values with the value and the fix; an
/// existing frame is never overwritten.
#[test]
fn bad_keys_and_animations_are_refused_by_key() {
    let d = dir().join("keys");
    std::fs::create_dir_all(&d).unwrap();
    let base = "[dataset]\nkind = \"sphere-dist\"\nsize = 16\ninvert = true\n[viewport]\nwidth = 8\nheight = 8\n\
        [[effects]]\nkind = \"hypertexture\"\n";
    let key = |time: &str, body: &str| format!("[[effects.keys]]\ntime = {time}\n{body}\n");
    for (name, keys, expect) in [
        (
            "order.toml",
            key("1.0", "r_o = 0.5") + &key("0.5", "r_o = 0.4"),
            &["order.toml:14", "effects[0].keys[1].time", "strictly increasing"][..],
        ),
        (
            "octaves.toml",
            key("0.0", "r_o = 0.5") + &key("1.0", "octaves = 3"),
            &["effects[0].keys[1].octaves", "selects code", "not in a key"][..],
        ),
        ("dmf.toml", key("0.0", "dmf = \"fur\""), &["effects[0].keys[0].dmf", "selects code"][..]),
        (
            "rate.toml",
            key("0.0", "r_o = 0.5") + &key("1.0", "velocity = [0.0, 1.0, 0.0]"),
            &["effects[0].keys[1].velocity", "a rate", "key the offset"][..],
        ),
        (
            "range.toml",
            key("0.0", "bias = 1.5"),
            &["range.toml:12", "effects[0].keys[0].bias", "outside [0.01, 0.99]"][..],
        ),
        ("unknown.toml", key("0.0", "r_oo = 0.5"), &["effects[0].keys[0].r_oo", "did you mean `r_o`"][..]),
        (
            "radii.toml",
            key("0.0", "r_o = 0.5") + &key("2.0", "r_o = 0.7"),
            &["effects[0].keys[1]", "at keys[1] (time 2)", "r_i"][..],
        ),
        ("no-time.toml", "[[effects.keys]]\nr_o = 0.5\n".to_string(), &["time"][..]),
    ] {
        let p = d.join(name);
        std::fs::write(&p, format!("{base}{keys}")).unwrap();
        for cmd in ["check", "render"] {
            let o = run(VOLTEX, &[cmd, p.to_str().unwrap()], &d, None);
            refused(&o, &format!("{cmd} {name}"), expect);
        }
    }
    let ok = d.join("ok.toml");
    std::fs::write(&ok, format!("{base}{}", key("0.0", "r_o = 0.5"))).unwrap();
    let ok = ok.to_str().unwrap();
    for (spec, expect) in [
        ("2:1:10", &["--animate 2:1:10", "END 1 is before START 2"][..]),
        ("0:1:0", &["FPS 0", "positive"][..]),
        ("0:1:-3", &["FPS -3", "positive"][..]),
        ("0:1", &["START:END:FPS"][..]),
        ("a:1:10", &["START `a` is not a number"][..]),
        ("0:1e9:1", &["END", "1e6"][..]),
        ("0:100000:1", &["100001 frames", "more than the 10000"][..]),
    ] {
        let o = run(VOLTEX, &["render", ok, "--validation", "off", "--animate", spec, "--out-dir", "frames"], &d, None);
        refused(&o, &format!("--animate {spec}"), expect);
    }
    assert!(!d.join("frames").exists(), "a refused --animate created its folder");
    // An existing frame: refused before rendering, the file left as it was.
    let frames = d.join("old");
    std::fs::create_dir_all(&frames).unwrap();
    std::fs::write(frames.join("frame_00001.png"), b"precious").unwrap();
    let o = run(VOLTEX, &["render", ok, "--validation", "off", "--animate", "0:1:2", "--out-dir", "old"], &d, None);
    refused(&o, "existing frame", &["old/frame_00001.png: exists", "does not overwrite", "another --out-dir"]);
    assert_eq!(std::fs::read(frames.join("frame_00001.png")).unwrap(), b"precious", "the old frame was damaged");
    assert!(!frames.join("frame_00000.png").exists(), "frames were written before the refusal");
    // --out-dir is a file.
    let o = run(VOLTEX, &["render", ok, "--validation", "off", "--animate", "0:1:2", "--out-dir", ok], &d, None);
    refused(&o, "--out-dir a file", &["is not a folder"]);
    // --time must be a number the scene time takes.
    let o = run(VOLTEX, &["render", ok, "--validation", "off", "--time", "2e7", "-o", "x.png"], &d, None);
    refused(&o, "--time 2e7", &["--time 20000000", "time", "1e6"]);
}
