//! `volume_layout` (issue 21: what lavapipe rewards): the volume texture stored with x and z
//! exchanged, so that a ray marching along z walks along texel rows instead of stepping a
//! whole slice of texels per sample. The image must not change: every read goes through one
//! coordinate swap (glsl/lib/volume.glsl `VTC`), and the texels are packed in the swapped
//! order (src/volume/texture.rs `Axes`).
//!
//! The volume is asymmetric on purpose: diagonal steps of 24 x 20 x 13 voxels at spacing
//! (1, 1, 2), so a swapped extent, a swapped index or a normal written in the wrong order
//! moves the steps. Tolerances: zyx against xyz RMSE <= 1e-5 and max <= 2/255 (tricubic
//! 2e-4 and 4/255), the filters' sums running in another order (measured: 0 but for tricubic,
//! RMSE up to 1.2e-4); against the f64 reference, each layout within the bounds below and the two errors'
//! RMSE within 1e-5 of each other.
//!
//! Deliberate breaks fail: packing the texels in xyz order under the swapped shader, and
//! swapping the texture's extent back.

mod common;
use common::*;
use voltex::scene::{file, Prepared, Scene};
use voltex::volume::texture::Axes;

// The steps' edges are hard for a lit composite: in either layout 0.14% of the covered
// pixels lie over 2/255 from the twin on IOS and IOM, 0.21% on OOP, whose RMSE is 1.2e-3
// (post) and 1.6e-3 (pre), max 0.12 (tests/gradient_storage.rs allows 0.1% on the BuckyBall).
const POST: Tolerance = Tolerance { rmse: 5e-4, max_abs: 0.02, pct_over: 0.5 };
const OOP_POST: Tolerance = Tolerance { rmse: 3e-3, max_abs: 0.2, pct_over: 0.5 };
const PRE: Tolerance = Tolerance { rmse: 1e-2, max_abs: 0.4, pct_over: 5.0 };

fn scene(technique: &str, class: &str, keys: &str) -> Scene {
    let text = format!(
        "technique = \"{technique}\"\nclassification = \"{class}\"\nsamples = 120\niso = 0.5\ntf = \"ramp\"\n\
         lighting = true\n{keys}\n[dataset]\nkind = \"steps\"\ndims = [24, 20, 13]\nlevels = 5\n\
         spacing = [1.0, 1.0, 2.0]\n[viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 25\npitch = 15\n"
    );
    file::parse(&text, "volume layout test", None, &[]).unwrap_or_else(|e| panic!("{e}"))
}

fn layout(s: &Scene, l: &str) -> Scene {
    let mut s = s.clone();
    s.volume_layout = match l {
        "xyz" => voltex::scene::VolumeLayout::Xyz,
        _ => voltex::scene::VolumeLayout::Zyx,
    };
    s
}

#[test]
fn the_swapped_layout_draws_the_same_image_on_every_technique_and_filter() {
    with_gpu(|ctx, sh| {
        let filters = [
            "",
            "reconstruction = \"nearest\"",
            "reconstruction = \"tricubic\"",
            "reconstruction = \"tricubic\"\ncubic_b = 1.0\ncubic_c = 0.0",
            "gradient = \"on-the-fly\"",
            "gradient = \"on-the-fly\"\nreconstruction = \"nearest\"",
            "gradient_storage = \"separate\"",
            // auto gives IOS iso the separate texture: its interleaved layout named.
            "gradient_storage = \"interleaved\"",
            "volume_precision = \"float32\"",
        ];
        let mut failures = Vec::new();
        for technique in ["ios", "oop", "iom"] {
            for class in ["post", "iso", "pre"] {
                for keys in filters {
                    let base = scene(technique, class, keys);
                    let (a, b) = (layout(&base, "xyz"), layout(&base, "zyx"));
                    assert_eq!((a.encoding().axes, b.encoding().axes), (Axes::Xyz, Axes::Zyx));
                    let prep = Prepared::new(&a).unwrap();
                    let ia = gpu_render(ctx, sh, &a, &prep).image;
                    let ib = gpu_render(ctx, sh, &b, &prep).image;
                    assert!(ib.first_non_finite().is_none(), "{technique} {class} {keys}");
                    assert!(ia.coverage() > 0.05, "the view must show the volume");
                    let e = ib.error(&ia, VISIBLE);
                    eprintln!("{technique} {class} [{}]: zyx vs xyz {e}", keys.replace('\n', ", "));
                    // Mitchell-Netravali's negative lobes cancel in its 64-voxel sum, which runs
                    // in the other order here: rounding grows (measured RMSE up to 1.2e-4, max
                    // 0.0087 at one pixel of IOM's pre-integrated B-spline).
                    let (rmse, max) = if keys.contains("tricubic") { (2e-4, 4.0 / 255.0) } else { (1e-5, 2.0 / 255.0) };
                    if !(e.rmse <= rmse && e.max_abs <= max) {
                        failures.push(format!("{technique} {class} [{}]: {e}", keys.replace('\n', ", ")));
                    }
                }
                let tol = match (technique, class) {
                    (_, "iso") => ISO_TOL,
                    (_, "pre") => PRE,
                    ("oop", _) => OOP_POST,
                    _ => POST,
                };
                let base = scene(technique, class, "");
                let ex = check_against_reference(ctx, sh, &layout(&base, "xyz"), tol, 0.05);
                let ez = check_against_reference(ctx, sh, &layout(&base, "zyx"), tol, 0.05);
                assert!((ez.rmse - ex.rmse).abs() <= 1e-5, "{technique} {class}: zyx {ez}, xyz {ex}");
            }
        }
        assert!(failures.is_empty(), "zyx and xyz differ:\n{}", failures.join("\n"));
    });
}

#[test]
fn auto_swaps_where_the_camera_looks_mainly_along_z() {
    for (yaw, pitch, want) in [
        (0.0, 0.0, Axes::Zyx),
        (30.0, 20.0, Axes::Zyx),
        (90.0, 0.0, Axes::Xyz),
        (0.0, 80.0, Axes::Xyz),
        (60.0, 0.0, Axes::Xyz),
    ] {
        let mut s = scene("ios", "post", "");
        s.camera.yaw = yaw;
        s.camera.pitch = pitch;
        assert_eq!(s.volume_axes(), want, "yaw {yaw} pitch {pitch}");
    }
    let s = file::parse("[dataset]\nkind = \"bucky\"\nsize = 16\n[camera.template]\n", "t", None, &[]).unwrap();
    assert!(s.camera.template.is_some());
    assert_eq!(s.volume_axes(), Axes::Xyz, "a template camera keeps the stored order");
}

#[test]
fn the_swapped_texture_has_the_swapped_extent_as_planned() {
    with_gpu(|ctx, sh| {
        for class in ["post", "iso"] {
            for keys in ["", "gradient_storage = \"interleaved\"", "gradient_storage = \"separate\""] {
                let (rs, _) = built(ctx, sh, &layout(&scene("ios", class, keys), "zyx"));
                for r in rs.iter().filter(|r| r.name == "volume" || r.name == "gradient") {
                    assert!(r.kind.contains(" 13x20x24 "), "{class} {keys}: {} {}", r.name, r.kind);
                }
                let (rs, _) = built(ctx, sh, &layout(&scene("ios", class, keys), "xyz"));
                let v = rs.iter().find(|r| r.name == "volume").unwrap();
                assert!(v.kind.contains(" 24x20x13 "), "{}", v.kind);
            }
        }
    });
}

/// The leaping distance texture is stored in the volume's axis order too (glsl/lib/leap.glsl
/// `leap_distance`): under zyx its extent is swapped, and a ray's leaps are the same in either
/// layout, so IOS's per-ray sample counts are equal, IOM's intermediate pass (which culls by
/// the same texture) lets the same rays into each main pass (their occlusion counts), and
/// the images match xyz's. A distance texture packed in xyz order under the swapped shader
/// reads another cell's distance and leaps elsewhere: the counts differ (checked by packing
/// it so on purpose). At leap cells of 2 (the default) and 8, whose last cells along z the
/// volume's edge cuts (26 voxels). The counts are compared exactly: both layouts filter the same texels
/// in the same order on lavapipe (a driver that rounds the two differently could move a
/// sample at the iso-value).
#[test]
fn the_leap_distance_texture_follows_the_layout() {
    with_gpu(|ctx, sh| {
        for (technique, cell) in [("ios", 2), ("iom", 2), ("ios", 8), ("iom", 8)] {
            // The steps' top plateau alone is solid (iso 0.9), in a volume twice the size:
            // free space to leap across, asymmetric under the x-z swap.
            let text = format!(
                "technique = \"{technique}\"\nclassification = \"iso\"\nsamples = 160\niso = 0.9\n\
                 [accel]\nleaping = \"distance\"\nleap_cell = {cell}\n[dataset]\nkind = \"steps\"\ndims = [48, 40, 26]\n\
                 levels = 5\nspacing = [1.0, 1.0, 2.0]\n[viewport]\nwidth = 64\nheight = 64\n\
                 [camera]\nyaw = 25\npitch = 15\n"
            );
            let base = file::parse(&text, "volume layout test", None, &[]).unwrap_or_else(|e| panic!("{e}"));
            let (mut a, mut b) = (layout(&base, "xyz"), layout(&base, "zyx"));
            a.count_samples = technique == "ios";
            b.count_samples = technique == "ios";
            let (rs, _) = built(ctx, sh, &b);
            let leap = rs.iter().find(|r| r.name == "leap distance").expect("a leap distance texture");
            // One half a leap cell, z first: 48 x 40 x 26 voxels in cells of 2 or 8.
            let extent = if cell == 2 { " 13x20x24 " } else { " 4x5x6 " };
            assert!(leap.kind.contains(extent), "{technique}, cell {cell}: {}", leap.kind);
            assert!(leap.kind.ends_with("R16_SFLOAT"), "{technique}: {}", leap.kind);
            let prep = Prepared::new(&a).unwrap();
            let (fa, fb) = (gpu_render(ctx, sh, &a, &prep), gpu_render(ctx, sh, &b, &prep));
            assert!(fa.image.coverage() > 0.05, "the view must show the volume");
            let e = fb.image.error(&fa.image, VISIBLE);
            assert!(e.rmse <= 1e-5 && e.max_abs <= 2.0 / 255.0, "{technique}: zyx vs xyz {e}");
            // The same scene without leaping, for what leaping must save.
            let mut plain = a.clone();
            plain.accel.leaping = voltex::scene::Leaping::Off;
            let fp = gpu_render(ctx, sh, &plain, &Prepared::new(&plain).unwrap());
            if technique == "iom" {
                // Rays each main pass drew: equal in both layouts, and fewer than without
                // leaping (the intermediate pass culled some).
                let main = |f| pass_counts(f, "main");
                assert_eq!(main(&fa), main(&fb), "IOM's culling differs between the layouts");
                let total = |v: Vec<u64>| v.iter().sum::<u64>();
                assert!(total(main(&fa)) < total(main(&fp)), "IOM must cull with leaping");
            }
            if technique == "ios" {
                let (ca, cb) = (fa.sample_counts.unwrap(), fb.sample_counts.unwrap());
                let cp = fp.sample_counts.unwrap();
                let sum = |c: &[u32]| c.iter().map(|&x| x as u64).sum::<u64>();
                assert!(sum(&ca) * 2 < sum(&cp), "the rays must leap: {} of {} samples", sum(&ca), sum(&cp));
                let differ = |x: &[u32], y: &[u32]| x.iter().zip(y).filter(|(p, q)| p != q).count();
                assert_eq!(differ(&ca, &cb), 0, "rays whose leaps differ between the layouts");
                // The break: the cells in xyz order under the swapped shader. The zyx pack
                // writes texel q (cell z fastest) from cell x + cx (y + cy z); scattering so
                // puts each cell's distance at its xyz-order texel, and every voxel of a cell
                // takes its cell's value.
                let mut wrong = Prepared::new(&a).unwrap();
                let d = prep.leap_distance.as_ref().unwrap();
                let dims = prep.field.dims;
                let cells = voltex::volume::texture::cell_minima(d, dims, cell);
                let [cx, cy, cz] = voltex::volume::texture::cell_grid(dims, cell);
                let mut wc = vec![0.0; cells.len()];
                for (q, &v) in cells.iter().enumerate() {
                    let (z, y, x) = (q % cz, q / cz % cy, q / (cz * cy));
                    wc[x + cx * (y + cy * z)] = v;
                }
                let w: Vec<f32> = (0..d.len()).map(|i| wc[voltex::volume::texture::cell_of(i, dims, cell)]).collect();
                wrong.leap_distance = Some(w);
                let cw = gpu_render(ctx, sh, &b, &wrong).sample_counts.unwrap();
                assert!(differ(&ca, &cw) > 0, "a distance texture in the wrong order must change the leaps");
            }
        }
    });
}

/// An upload made slab by slab (`Image::upload_slices`: the volume packed straight into a
/// staging buffer a few slices deep, reused) holds exactly the texels of the whole: a 3D
/// RGBA16 image in slabs of two slices (the last one short), a slab past the depth, and a
/// 2D image (one slice). Reading back the texels a slab's copy wrote at the wrong depth
/// offset, or a slab's fill given the wrong slices, would not match.
#[test]
fn an_upload_in_slabs_holds_the_whole_volume() {
    use voltex::vk::raw;
    use voltex::vk::Image;
    with_gpu(|ctx, _| {
        for (ty, [w, h, d]) in [(raw::ImageType::TYPE_3D, [9u32, 7, 13]), (raw::ImageType::TYPE_2D, [5, 3, 1])] {
            let format = raw::Format::R16G16B16A16_UNORM;
            let extent = raw::Extent3D { width: w, height: h, depth: d };
            let usage =
                raw::ImageUsageFlags::SAMPLED | raw::ImageUsageFlags::TRANSFER_DST | raw::ImageUsageFlags::TRANSFER_SRC;
            let img = Image::new(ctx, "slab test", ty, format, extent, usage).unwrap();
            let slice = (w * h * 8) as usize;
            // Byte b of the whole holds a hash of its index, so that any misplaced byte shows.
            let whole: Vec<u8> = (0..slice * d as usize).map(|b| (b.wrapping_mul(2654435761) >> 13) as u8).collect();
            for slab in [2 * slice as u64, 1, 1 << 30] {
                let mut seen = Vec::new();
                img.upload_slices(ctx, slab, |z, dst| {
                    seen.push(z.clone());
                    dst.copy_from_slice(&whole[z.start * slice..z.end * slice]);
                })
                .unwrap();
                assert_eq!(img.download(ctx).unwrap(), whole, "{ty:?} in slabs of {slab} bytes");
                let covered: Vec<usize> = seen.iter().flat_map(|z| z.clone()).collect();
                assert_eq!(covered, (0..d as usize).collect::<Vec<_>>(), "each slice once, in order: {seen:?}");
            }
            img.destroy(ctx);
        }
    });
}
