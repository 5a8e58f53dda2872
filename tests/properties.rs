//! Property tests (proptest) for the GPU-free numerics and the parsers.

use proptest::prelude::*;
use std::path::Path;
use voltex::classify::iso::{first_crossing, IsoSurface};
use voltex::classify::preint::slab_exact;
use voltex::classify::{correct_opacity, TransferFunction};
use voltex::volume::gradient;
use voltex::volume::raw::{decode, Endian, RawSpec};
use voltex::volume::{Field, VoxelType};

fn any_alpha() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(1.0), Just(1e-300), Just(1.0 - 1e-16), 0.0..=1.0f64, -1.0..2.0f64]
}

fn any_ratio() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), Just(1e-12), Just(1e12), 0.0..64.0f64, 1e-9..1e-3f64]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn opacity_correction_stays_in_unit_range_and_is_monotone(a in any_alpha(), b in any_alpha(), r in any_ratio(), r2 in any_ratio()) {
        let v = correct_opacity(a, r);
        prop_assert!((0.0..=1.0).contains(&v));
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        prop_assert!(correct_opacity(lo, r) <= correct_opacity(hi, r));
        let (rlo, rhi) = if r <= r2 { (r, r2) } else { (r2, r) };
        prop_assert!(correct_opacity(a, rlo) <= correct_opacity(a, rhi));
    }

    #[test]
    fn slab_integrals_stay_in_range_and_converge_to_the_point_value(
        sf in 0.0..=1.0f64, exp in 3.0..15.0f64, r in 0.01..8.0f64, which in 0usize..4
    ) {
        let tf = TransferFunction::load(["bucky", "hydrogen", "ramp", "spiky"][which]).unwrap();
        let sb = (sf + 10f64.powf(-exp)).min(1.0);
        let e = slab_exact(&tf, sf, sb, r, 16);
        for v in e {
            prop_assert!(v.is_finite() && (0.0..=1.0 + 1e-12).contains(&v), "{e:?}");
        }
        for k in 0..3 {
            prop_assert!(e[k] <= e[3] + 1e-12, "associated colour exceeds alpha: {e:?}");
        }
        let point = slab_exact(&tf, sf, sf, r, 1);
        // The TF is linear between entries (slope at most 255 per unit scalar at opacity
        // jumps), so the slab differs from the point value by at most ~ slope * ds.
        let bound = 300.0 * (sb - sf) * r.max(1.0) + 1e-9;
        for k in 0..4 {
            prop_assert!((e[k] - point[k]).abs() <= bound, "{e:?} vs {point:?}");
        }
    }

    #[test]
    fn iso_weights_stay_in_unit_range(values in proptest::collection::vec(0.0..=1.0f64, 1..8), sf in 0.0..=1.0f64, sb in 0.0..=1.0f64) {
        let mut isos: Vec<IsoSurface> = values.iter().map(|&v| IsoSurface { value: v, front: [1.0; 3], back: None, opacity: 1.0 }).collect();
        isos.sort_by(|a, b| a.value.total_cmp(&b.value));
        if let Some(c) = first_crossing(&isos, sf, sb) {
            prop_assert!((0.0..=1.0).contains(&c.weight));
            let v = isos[c.index].value;
            prop_assert!((v - (sf + c.weight * (sb - sf))).abs() < 1e-9, "the weight lands on the surface");
        }
    }

    #[test]
    fn gradients_are_finite_for_any_field(
        dims in (1usize..6, 1usize..6, 1usize..6),
        seed in proptest::collection::vec(prop_oneof![Just(0.0f32), Just(1.0f32), Just(f32::MIN_POSITIVE), 0.0..=1.0f32], 216),
        sx in prop_oneof![Just(1e-6), Just(1e6), 0.1..10.0f64],
    ) {
        let n = dims.0 * dims.1 * dims.2;
        let f = Field { dims: [dims.0, dims.1, dims.2], spacing: [sx, 1.0, 2.0], values: seed[..n].to_vec() };
        for g in gradient::normals(&f) {
            prop_assert!(g.iter().all(|c| c.is_finite()));
            let l = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
            prop_assert!(l == 0.0 || (l - 1.0).abs() < 1e-4);
        }
    }

    #[test]
    fn raw_decoder_never_panics(bytes in proptest::collection::vec(any::<u8>(), 0..300), d in (0usize..9, 0usize..9, 0usize..9), ty in 0usize..4, big in any::<bool>()) {
        let ty = [VoxelType::U8, VoxelType::U16, VoxelType::I16, VoxelType::F32][ty];
        let spec = RawSpec { dims: [d.0, d.1, d.2], ty, endian: if big { Endian::Big } else { Endian::Little }, spacing: [1.0; 3] };
        let _ = decode(Path::new("fuzz.raw"), &spec, &bytes);
    }

    #[test]
    fn scene_parser_never_panics(text in "[a-z_\\.\\[\\]=\"0-9 \\n\\-]{0,200}", set in proptest::collection::vec("[a-z_\\.]{1,12}=[a-z0-9\\.\\-\"\\[\\],]{0,12}", 0..3)) {
        let _ = voltex::scene::file::parse(&text, "fuzz.toml", None, &set);
    }

    #[test]
    fn scene_parser_never_panics_on_near_valid_scenes(key in prop_oneof![Just("samples"), Just("camera.yaw"), Just("iso"), Just("dataset.size"), Just("effects.0.strength"), Just("viewport.width"), Just("accel.ert"), Just("dataset.dims"), Just("isos")], value in prop_oneof![Just("-1".to_string()), Just("1e400".to_string()), Just("nan".to_string()), Just("[1,2]".to_string()), Just("\"x\"".to_string()), Just("0".to_string()), Just("99999999999".to_string()), "[0-9\\.\\-]{1,8}"]) {
        let _ = voltex::scene::file::parse("[[effects]]\nkind = \"depth-cue\"\n", "fuzz.toml", None, &[format!("{key}={value}")]);
    }
}

fn any_normal() -> impl Strategy<Value = [f64; 3]> {
    let c = || prop_oneof![Just(0.0), Just(-0.0), Just(1.0), Just(-1.0), Just(1e-9), -1.0..1.0f64, -1e6..1e6f64];
    (c(), c(), c()).prop_map(|(x, y, z)| [x, y, z])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2048))]

    /// Tangent frames (thesis Eq 5.12-5.15): orthonormal and right-handed (N = T x B) for any
    /// gradient, the poles (+-y), the seam (z = 0) and zero or huge gradients included.
    #[test]
    fn tangent_frames_are_orthonormal_and_right_handed(n in any_normal()) {
        use voltex::reference::tangent::tangent_frame;
        let g = glam::DVec3::from(n);
        let (t, b, nn) = tangent_frame(g);
        for v in [t, b, nn] {
            prop_assert!(v.is_finite() && (v.length() - 1.0).abs() < 1e-9, "{v:?} for {g:?}");
        }
        prop_assert!(t.dot(b).abs() < 1e-9 && t.dot(nn).abs() < 1e-9 && b.dot(nn).abs() < 1e-9);
        prop_assert!((t.cross(b) - nn).length() < 1e-9, "N = T x B fails for {g:?}");
        if g.length() > 1e-12 {
            prop_assert!((nn - g.normalize()).length() < 1e-9, "N keeps the gradient's direction");
        }
    }
}
