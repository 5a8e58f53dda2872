//! Shared test harness: a validated Vulkan context per test, and the GPU-vs-reference check.
#![allow(dead_code)]

use voltex::frame::{ImageError, RgbaImage};
use voltex::render::{FrameResult, Renderer};
use voltex::scene::{Prepared, Scene};
use voltex::vk::{Context, ContextOptions, DeviceChoice, ShaderCompiler, Sources, Validation};

/// Run `f` with a context that has the Khronos validation layer (required), then destroy
/// everything and fail on any validation error, including those reported at teardown.
/// Without a loader or a device this panics with what to install: it never passes silently.
pub fn with_gpu<T>(f: impl FnOnce(&Context, &ShaderCompiler) -> T) -> T {
    with_gpu_lacking(|_| {}, f)
}

/// `with_gpu` on a context whose recorded capabilities `lack` turns off first (the device is
/// not changed): what the renderer does on a device without them.
pub fn with_gpu_lacking<T>(lack: impl FnOnce(&mut Context), f: impl FnOnce(&Context, &ShaderCompiler) -> T) -> T {
    std::env::set_var("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()));
    let device = std::env::var("VOLTEX_DEVICE").ok().map(|d| DeviceChoice::parse(&d)).unwrap_or_default();
    let mut ctx = Context::new(&ContextOptions { validation: Validation::Required, device, presentation: None })
        .unwrap_or_else(|e| panic!("GPU tests need Vulkan with validation: {e}"));
    lack(&mut ctx);
    let counter = ctx.message_counter();
    let shaders = voltex::render::shader_compiler(Sources::Embedded).expect("shaderc");
    let out = f(&ctx, &shaders);
    drop(shaders);
    drop(ctx);
    assert_eq!(counter.errors(), 0, "validation errors:\n{}", counter.messages().join("\n"));
    out
}

/// Render a scene on the GPU (one frame).
pub fn gpu_render(ctx: &Context, shaders: &ShaderCompiler, scene: &Scene, prep: &Prepared) -> FrameResult {
    let mut r = Renderer::new(ctx, shaders, scene, prep).unwrap_or_else(|e| panic!("renderer: {e}"));
    let out = r.render(ctx, scene);
    r.destroy(ctx);
    out.unwrap_or_else(|e| panic!("render: {e}"))
}

pub fn reference(scene: &Scene, prep: &Prepared) -> RgbaImage {
    let r = voltex::reference::render(scene, prep);
    RgbaImage::from_f64(r.width, r.height, &r.rgba)
}

/// The visible-difference level used for the pixel-percentage metric: 2/255.
pub const VISIBLE: f64 = 2.0 / 255.0;

/// Iso-surfaces: a sample within float32 rounding of the iso-value may hit on one side
/// and miss on the other, so a few silhouette pixels may differ entirely.
pub const ISO_TOL: Tolerance = Tolerance { rmse: 0.01, max_abs: f64::INFINITY, pct_over: 1.0 };

/// Tolerances for one comparison: RMSE and the share of pixels over VISIBLE bind over the
/// whole frame and over the covered pixels alike (see `voltex::frame::Tolerance`).
pub use voltex::frame::Tolerance;

/// Render on the GPU and in the f64 reference, check finiteness, coverage and tolerance.
pub fn check_against_reference(
    ctx: &Context,
    shaders: &ShaderCompiler,
    scene: &Scene,
    tol: Tolerance,
    min_coverage: f64,
) -> ImageError {
    let prep = Prepared::new(scene).expect("prepare");
    let gpu = gpu_render(ctx, shaders, scene, &prep);
    assert!(gpu.image.first_non_finite().is_none(), "NaN/Inf in GPU output at {:?}", gpu.image.first_non_finite());
    let r = reference(scene, &prep);
    assert!(r.first_non_finite().is_none(), "NaN/Inf in reference output");
    let cov = r.coverage();
    assert!(cov >= min_coverage, "reference coverage {cov:.3} below {min_coverage}: the view shows too little to test");
    let err = gpu.image.error(&r, VISIBLE);
    eprintln!("{:?} {:?}: {err}", scene.classification, scene.camera.projection);
    if let Some(v) = tol.violations(&err) {
        panic!("GPU vs f64 reference outside tolerance {tol:?}: {v}\n{err}");
    }
    err
}

/// A scene parsed from `base` with `set` overrides, and the same with `extra` added: the
/// pair an acceleration test compares (with and without the acceleration).
pub fn scene_pair(base: &str, origin: &str, set: &[&str], extra: &str) -> (Scene, Scene) {
    let parse = |set: &[&str]| {
        let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
        voltex::scene::file::parse(base, origin, None, &o).unwrap_or_else(|e| panic!("{e}"))
    };
    let mut on = set.to_vec();
    on.push(extra);
    (parse(set), parse(&on))
}

/// The 64^2 BuckyBall scene the effect tests share (a surface with curvature everywhere, an
/// opaque-ish multi-iso surface, the bucky TF), with `effect` (TOML, `[[effects]]` tables)
/// last.
pub fn effect_scene_text(technique: &str, class: &str, effect: &str) -> String {
    format!(
        "technique = \"{technique}\"\nclassification = \"{class}\"\nsamples = 96\niso = 0.4\ntf = \"bucky\"\n\
         [dataset]\nkind = \"bucky\"\nsize = 32\n[viewport]\nwidth = 64\nheight = 64\n\
         [camera]\nyaw = 30\npitch = 20\n\
         [[isos]]\nvalue = 0.4\nfront = [0.8, 0.8, 0.8]\nopacity = 0.7\n{effect}\n"
    )
}

/// Tolerances of an effect against its f64 twin: the GPU's trilinear weights and float32
/// evaluation against f64. Iso classifications carry the whole-pixel silhouette (and
/// highlight) flips of `ISO_TOL`.
pub fn effect_tolerance(class: &str) -> Tolerance {
    match class {
        "iso" | "multi-iso" => Tolerance { rmse: 0.02, max_abs: f64::INFINITY, pct_over: 2.5 },
        _ => Tolerance { rmse: 4e-3, max_abs: 0.1, pct_over: 2.0 },
    }
}

/// Every technique x classification x route of an effect against its twin.
pub fn effect_everywhere(routes: &[&str], scene: impl Fn(&str, &str, &str) -> Scene) {
    with_gpu(|ctx, sh| {
        for technique in ["ios", "oop", "iom"] {
            for class in ["iso", "multi-iso", "post", "pre"] {
                for r in routes {
                    let s = scene(technique, class, r);
                    eprintln!("{technique} {class} {}", r.replace('\n', " "));
                    check_against_reference(ctx, sh, &s, effect_tolerance(class), 0.05);
                }
            }
        }
    });
}

/// Whether SPIR-V words hold a string (debug names: a function or block that was compiled in).
pub fn spirv_contains(words: &[u32], needle: &str) -> bool {
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    bytes.windows(needle.len()).any(|w| w == needle.as_bytes())
}

/// Build the renderer and return (resources, the last variant's SPIR-V) as actually
/// created, checked against what `voltex check` plans.
pub fn built(ctx: &Context, sh: &ShaderCompiler, s: &Scene) -> (Vec<voltex::render::Resource>, Vec<u32>) {
    let prep = Prepared::new(s).unwrap();
    let r = Renderer::new(ctx, sh, s, &prep).unwrap();
    let plan = voltex::render::plan(s);
    assert_eq!(r.resources(), &plan.resources[..], "the builder must create exactly what `voltex check` plans");
    assert_eq!(r.variants(), plan.variants);
    let resources = r.resources().to_vec();
    let fs = sh.spirv(r.variants().last().unwrap()).unwrap();
    r.destroy(ctx);
    (resources, fs.to_vec())
}

/// An over-eager skip map, for the tests that must catch one: TF skipping's block ranges
/// recomputed over each `edge`^3 block alone, without the one-voxel overlap that trilinear
/// samples near a block face read.
pub fn ranges_without_overlap(prep: &mut Prepared, edge: usize) {
    let g = prep.blocks.as_mut().expect("a scene with TF skipping");
    g.ranges = ranges_alone(&prep.field, g.dims, edge);
}

/// The same for the half-edge sub-blocks alone, the block ranges left right: only the
/// occupied blocks' sub-block masks are over-eager.
pub fn sub_ranges_without_overlap(prep: &mut Prepared) {
    let g = prep.blocks.as_mut().expect("a scene with TF skipping");
    let half = g.block / 2;
    let sub = g.sub.as_mut().expect("an even block edge has sub-blocks");
    sub.ranges = ranges_alone(&prep.field, sub.dims, half);
}

/// Each `edge`^3 cell's scalar range over its own voxels, on a grid of `dims` cells.
fn ranges_alone(f: &voltex::volume::Field, dims: [usize; 3], edge: usize) -> Vec<[f32; 2]> {
    let [gx, gy, gz] = dims;
    (0..gx * gy * gz)
        .map(|i| {
            let b = [i % gx, (i / gx) % gy, i / (gx * gy)];
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            for z in b[2] * edge..((b[2] + 1) * edge).min(f.dims[2]) {
                for y in b[1] * edge..((b[1] + 1) * edge).min(f.dims[1]) {
                    for x in b[0] * edge..((b[0] + 1) * edge).min(f.dims[0]) {
                        lo = lo.min(f.at(x, y, z));
                        hi = hi.max(f.at(x, y, z));
                    }
                }
            }
            [lo, hi]
        })
        .collect()
}

/// An over-eager skip map (`ranges_without_overlap`, 4-voxel blocks) must break the image:
/// `skipping` (TF skipping with `accel.skip_block = 4`) against `plain`, the same scene
/// without it.
pub fn assert_over_eager_skip_map_breaks(ctx: &Context, sh: &ShaderCompiler, plain: &Scene, skipping: &Scene) {
    let pa = Prepared::new(plain).unwrap();
    let mut pb = Prepared::new(skipping).unwrap();
    let want = gpu_render(ctx, sh, plain, &pa).image;
    ranges_without_overlap(&mut pb, 4);
    let e = gpu_render(ctx, sh, skipping, &pb).image.error(&want, VISIBLE);
    eprintln!("no overlap: {e}");
    assert!(e.max_abs > 0.05, "block ranges without their overlap must break the image: {e}");
    // The sub-block masks alone over-eager (the distances right): a ray then skips the
    // sub-blocks of occupied blocks whose margin it needs.
    let mut pc = Prepared::new(skipping).unwrap();
    sub_ranges_without_overlap(&mut pc);
    let e = gpu_render(ctx, sh, skipping, &pc).image.error(&want, VISIBLE);
    eprintln!("sub-blocks without overlap: {e}");
    assert!(e.max_abs > 0.05, "sub-block ranges without their overlap must break the image: {e}");
}

/// The occlusion counts (rays drawn) of the passes whose names start with `prefix` that ran, in order: an
/// IOM frame's main or live-ray passes (a pass predicated off by conditional rendering is
/// left out).
pub fn pass_counts(f: &FrameResult, prefix: &str) -> Vec<u64> {
    f.passes
        .iter()
        .filter(|p| p.name.starts_with(prefix) && !p.name.ends_with("(predicated off)"))
        .map(|p| p.occlusion_samples.expect("precise occlusion"))
        .collect()
}
