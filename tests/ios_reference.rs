//! IOS on the GPU (lavapipe in CI) against the f64 CPU reference.
//!
//! Tolerances, over premultiplied RGBA in [0, 1]:
//! - post-classification, 16/32-bit volume: RMSE <= 5e-4, max <= 0.02, <= 0.1% of pixels
//!   over 2/255 (lavapipe filters in float32; measured RMSE is about 1e-6);
//! - iso-surfaces: a sample within float32 rounding of the iso-value may hit on one side and
//!   miss on the other, so a few silhouette pixels may differ entirely: RMSE <= 0.01,
//!   <= 1% of pixels over 2/255, no bound on the max;
//! - 8-bit volumes: the 8-bit normal quantisation is in the GPU image only: RMSE <= 2e-3,
//!   max <= 0.05, <= 1% over 2/255 (measured RMSE 1.4e-4).
//!
//! GPUs that filter with 8-bit fixed-point weights would need wider tolerances; these are
//! stated for float filtering, which lavapipe has.

mod common;
use common::*;
use voltex::classify::TransferFunction;
use voltex::scene::{Camera, Classification, DatasetDesc, DatasetKind, Prepared, Projection, Scene, Viewport};
use voltex::volume::raw::{Endian, RawSpec};
use voltex::volume::texture::Precision;
use voltex::volume::{synth, VoxelType, Voxels};

const POST: Tolerance = Tolerance { rmse: 5e-4, max_abs: 0.02, pct_over: 0.1 };
const ISO: Tolerance = ISO_TOL;
const POST_8BIT: Tolerance = Tolerance { rmse: 2e-3, max_abs: 0.05, pct_over: 1.0 };

fn scene(dataset: DatasetDesc, classification: Classification, tf: &str) -> Scene {
    Scene {
        dataset,
        classification,
        tf: tf.into(),
        viewport: Viewport { width: 96, height: 96 },
        samples: 128,
        camera: Camera { yaw: 30.0, pitch: 20.0, ..Camera::default() },
        ..Scene::default()
    }
}

#[test]
fn post_lit_orthographic_rotated() {
    with_gpu(|ctx, sh| {
        let s = scene(DatasetDesc::synthetic(DatasetKind::Hydrogen, 48), Classification::Post, "hydrogen");
        check_against_reference(ctx, sh, &s, POST, 0.2);
    });
}

#[test]
fn post_unlit_orthographic_axis_aligned() {
    with_gpu(|ctx, sh| {
        let mut s = scene(DatasetDesc::synthetic(DatasetKind::Bucky, 32), Classification::Post, "bucky");
        s.lighting = false;
        s.camera = Camera::default();
        check_against_reference(ctx, sh, &s, POST, 0.1);
    });
}

#[test]
fn post_lit_perspective_rotated() {
    with_gpu(|ctx, sh| {
        let mut s = scene(DatasetDesc::synthetic(DatasetKind::Bucky, 32), Classification::Post, "bucky");
        s.camera = Camera { projection: Projection::Perspective, yaw: -40.0, pitch: 35.0, ..Camera::default() };
        check_against_reference(ctx, sh, &s, POST, 0.1);
    });
}

/// Eq 3.9's specular power both ways: a whole exponent compiled into the pipelines
/// (exponentiation by squaring, glsl/lib/lighting.glsl `specular_power`) and a fractional one
/// through pow with the uniform, against the reference's powf, with a strong specular term.
/// The renderer says which way it took.
#[test]
fn specular_power_whole_and_fractional() {
    with_gpu(|ctx, sh| {
        for (m, whole) in [(24.0, 24), (7.0, 7), (1024.0, 1024), (1.0, 1), (20.5, 0)] {
            let mut s = scene(DatasetDesc::synthetic(DatasetKind::Hydrogen, 48), Classification::Post, "hydrogen");
            s.light.specular = 0.9;
            s.light.shininess = m;
            let prep = Prepared::new(&s).unwrap();
            let r = voltex::render::Renderer::new(ctx, sh, &s, &prep).unwrap();
            assert_eq!(r.shared().shininess_whole(), whole, "shininess {m}");
            r.destroy(ctx);
            eprint!("shininess {m}: ");
            check_against_reference(ctx, sh, &s, POST, 0.2);
        }
    });
}

/// A renderer whose pipelines hold a whole exponent refuses a frame at another one (the image
/// would be wrong) and says what to do; one built for a fractional exponent takes any.
#[test]
fn a_compiled_specular_exponent_refuses_another() {
    with_gpu(|ctx, sh| {
        let mut s = scene(DatasetDesc::synthetic(DatasetKind::Bucky, 32), Classification::Post, "bucky");
        s.viewport = Viewport { width: 32, height: 32 };
        let prep = Prepared::new(&s).unwrap();
        let mut r = voltex::render::Renderer::new(ctx, sh, &s, &prep).unwrap();
        r.render(ctx, &s).unwrap();
        s.light.shininess = 30.0;
        let Err(e) = r.render(ctx, &s) else { panic!("a frame at another compiled exponent must be refused") };
        let e = e.to_string();
        assert!(e.contains("light.shininess") && e.contains("build a new renderer"), "{e}");
        r.destroy(ctx);
        s.light.shininess = 20.5;
        let mut r = voltex::render::Renderer::new(ctx, sh, &s, &prep).unwrap();
        s.light.shininess = 30.0;
        r.render(ctx, &s).unwrap();
        r.destroy(ctx);
    });
}

#[test]
fn iso_orthographic_rotated() {
    with_gpu(|ctx, sh| {
        let mut s = scene(DatasetDesc::synthetic(DatasetKind::Bucky, 32), Classification::Iso, "bucky");
        s.iso = 0.4;
        check_against_reference(ctx, sh, &s, ISO, 0.1);
    });
}

#[test]
fn iso_perspective_rotated() {
    with_gpu(|ctx, sh| {
        let mut s = scene(DatasetDesc::synthetic(DatasetKind::Hydrogen, 48), Classification::Iso, "hydrogen");
        s.iso = 0.3;
        s.camera = Camera { projection: Projection::Perspective, yaw: 60.0, pitch: -25.0, ..Camera::default() };
        check_against_reference(ctx, sh, &s, ISO, 0.05);
    });
}

#[test]
fn perspective_camera_inside_the_volume_covers_every_pixel() {
    with_gpu(|ctx, sh| {
        let mut s = scene(DatasetDesc::synthetic(DatasetKind::Hydrogen, 48), Classification::Post, "hydrogen");
        s.camera = Camera { projection: Projection::Perspective, distance: 0.3, fov_y: 70.0, ..Camera::default() };
        check_against_reference(ctx, sh, &s, POST, 0.2);
        // Every pixel must get a fragment from the box's back faces.
        let prep = Prepared::new(&s).unwrap();
        let f = gpu_render(ctx, sh, &s, &prep);
        assert_eq!(f.passes[0].occlusion_samples, Some((s.width() * s.height()) as u64));
    });
}

#[test]
fn volume_precision_8_and_32_bits() {
    with_gpu(|ctx, sh| {
        let mut s = scene(DatasetDesc::synthetic(DatasetKind::Hydrogen, 48), Classification::Post, "hydrogen");
        s.volume_precision = Precision::Float32;
        check_against_reference(ctx, sh, &s, POST, 0.2);
        s.volume_precision = Precision::Unorm8;
        check_against_reference(ctx, sh, &s, POST_8BIT, 0.2);
    });
}

/// A raw file with odd, non-power-of-two dimensions and 1:1:2 spacing, through the loader.
#[test]
fn anisotropic_odd_sized_raw_volume() {
    let dir = std::env::temp_dir().join(format!("voltex-test-aniso-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("blobs.raw");
    // 40 x 36 x 13 voxels, i16 big-endian: blobs of the bucky generator resampled.
    let src = synth::bucky_ball(40);
    let Voxels::U8(v) = &src.voxels else { unreachable!() };
    let (nx, ny, nz) = (40usize, 36usize, 13usize);
    let mut bytes = Vec::new();
    for z in 0..nz {
        for y in 0..ny {
            for x in 0..nx {
                let sz = (z * 40 / nz).min(39);
                let val = v[x + 40 * (y + 40 * sz)] as i16 * 100 - 12000;
                bytes.extend_from_slice(&val.to_be_bytes());
            }
        }
    }
    std::fs::write(&path, bytes).unwrap();
    let spec = RawSpec { dims: [nx, ny, nz], ty: VoxelType::I16, endian: Endian::Big, spacing: [1.0, 1.0, 2.0] };
    with_gpu(|ctx, sh| {
        let dataset = DatasetDesc {
            kind: DatasetKind::Raw,
            path: Some(path.clone()),
            dims: Some(spec.dims),
            voxel_type: Some(spec.ty),
            endian: spec.endian,
            spacing: spec.spacing,
            ..DatasetDesc::default()
        };
        let mut s = scene(dataset, Classification::Post, "bucky");
        s.camera = Camera { yaw: 70.0, pitch: 10.0, ..Camera::default() };
        check_against_reference(ctx, sh, &s, POST, 0.05);
        s.classification = Classification::Iso;
        s.iso = 0.45;
        check_against_reference(ctx, sh, &s, ISO, 0.05);
    });
    let _ = std::fs::remove_dir_all(&dir);
}

/// The tolerance must be able to fail: a reference rendered with the camera turned by two
/// degrees, or with half the samples, is outside it.
#[test]
fn tolerance_detects_a_wrong_camera_or_sample_count() {
    with_gpu(|ctx, sh| {
        let s = scene(DatasetDesc::synthetic(DatasetKind::Bucky, 32), Classification::Post, "bucky");
        let prep = Prepared::new(&s).unwrap();
        let gpu = gpu_render(ctx, sh, &s, &prep);
        let mut turned = s.clone();
        turned.camera.yaw += 2.0;
        let e = gpu.image.error(&reference(&turned, &prep), VISIBLE);
        assert!(
            e.rmse > POST.rmse || e.max_abs > POST.max_abs || e.pct_over > POST.pct_over,
            "2 degree turn not detected: {e}"
        );
        let mut fewer = s.clone();
        fewer.samples /= 2;
        let e = gpu.image.error(&reference(&fewer, &prep), VISIBLE);
        assert!(
            e.rmse > POST.rmse || e.max_abs > POST.max_abs || e.pct_over > POST.pct_over,
            "half the samples not detected: {e}"
        );
    });
}

/// Early ray termination biases the result by at most 1 - threshold per channel (the
/// remaining transmittance), on the GPU as in the reference; the bias is reported.
#[test]
fn ert_bias_is_bounded_by_the_remaining_transmittance() {
    with_gpu(|ctx, sh| {
        let mut s = scene(DatasetDesc::synthetic(DatasetKind::Bucky, 32), Classification::Post, "ramp");
        s.accel.ert = 0.9;
        let prep = Prepared::new(&s).unwrap();
        let with = gpu_render(ctx, sh, &s, &prep);
        let mut off = s.clone();
        off.accel.ert = 1.0;
        let without = gpu_render(ctx, sh, &off, &prep);
        let e = with.image.error(&without.image, VISIBLE);
        eprintln!("ERT 0.9 bias against no ERT: {e}");
        assert!(e.max_abs <= 1.0 - s.accel.ert + 1e-4, "ERT bias {} exceeds 1 - threshold", e.max_abs);
        assert!(e.max_abs > 0.0, "the ramp TF should terminate some rays early");
    });
}

/// Work counters: fragment invocations cover the occlusion samples, both non-zero, and
/// timings are finite and non-negative (never asserted beyond that).
#[test]
fn queries_report_passes_and_counters() {
    with_gpu(|ctx, sh| {
        let s = scene(DatasetDesc::synthetic(DatasetKind::Bucky, 16), Classification::Post, "bucky");
        let prep = Prepared::new(&s).unwrap();
        let f = gpu_render(ctx, sh, &s, &prep);
        assert_eq!(f.passes.len(), 1);
        let p = &f.passes[0];
        assert_eq!(p.name, "raycast");
        assert!(p.gpu_ms.is_finite() && p.gpu_ms >= 0.0);
        let occ = p.occlusion_samples.unwrap();
        assert!(occ > 0 && occ <= (s.width() * s.height()) as u64);
        if let Some(frag) = p.fragment_invocations {
            assert!(frag >= occ, "fragment invocations {frag} < covered samples {occ}");
        }
    });
}

/// Only what the scene needs is compiled and allocated: an iso scene has no TF texture and
/// no post-classification code; unlit post has a scalar-only volume and no lighting code.
#[test]
fn variants_and_resources_follow_the_scene() {
    with_gpu(|ctx, sh| {
        let mut s = scene(DatasetDesc::synthetic(DatasetKind::Bucky, 16), Classification::Iso, "bucky");
        let prep = Prepared::new(&s).unwrap();
        let r = voltex::render::Renderer::new(ctx, sh, &s, &prep).unwrap();
        let names: Vec<_> = r.resources().iter().map(|x| x.name.clone()).collect();
        assert!(!names.iter().any(|n| n.contains("transfer")), "{names:?}");
        let fs = r.variants()[1].clone();
        assert_eq!(fs.defines.get("CLASSIFY_ISO").map(String::as_str), Some("1"));
        assert!(!fs.defines.contains_key("CLASSIFY_POST"));
        r.destroy(ctx);

        s.classification = Classification::Post;
        s.lighting = false;
        let prep = Prepared::new(&s).unwrap();
        assert!(prep.normals.is_none(), "unlit post must not compute gradients");
        let r = voltex::render::Renderer::new(ctx, sh, &s, &prep).unwrap();
        let vol = r.resources().iter().find(|x| x.name == "volume").unwrap().clone();
        assert!(vol.kind.contains("R16_UNORM"), "{vol:?}");
        assert_eq!(vol.bytes, 16 * 16 * 16 * 2);
        assert_eq!(r.variants()[1].defines.get("LIGHTING").map(String::as_str), Some("0"));
        r.destroy(ctx);
        let _ = TransferFunction::load("bucky").unwrap();
    });
}

/// One sample per voxel (dt/ds = 1): the builders compile opacity correction out through
/// specialisation constant 0; either way the image matches the reference, and a ratio of
/// 1 +- 1e-3 (correction compiled in) stays within the same tolerance.
#[test]
fn opacity_correction_identity_and_near_identity() {
    with_gpu(|ctx, sh| {
        for samples in [64, 63, 65] {
            let mut s = scene(DatasetDesc::synthetic(DatasetKind::Hydrogen, 64), Classification::Post, "hydrogen");
            s.samples = samples;
            let prep = Prepared::new(&s).unwrap();
            let r = voltex::render::Renderer::new(ctx, sh, &s, &prep).unwrap();
            let identity = r.shared().opacity_identity();
            r.destroy(ctx);
            assert_eq!(identity, samples == 64, "{samples} samples");
            check_against_reference(ctx, sh, &s, POST, 0.05);
        }
    });
}
