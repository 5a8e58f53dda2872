//! `voltex`: the command-line front end. Thin: it parses flags into a `Scene` and hands the
//! work to the library.

use anyhow::{bail, Context as _, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;
use voltex::frame::RgbaImage;
use voltex::render::Renderer;
use voltex::scene::{Camera, Classification, Dataset, Prepared, Projection, Scene, Technique};
use voltex::vk::{Context, ContextOptions, DeviceChoice, ShaderCompiler, Sources, Validation};
use voltex::volume::raw::{Endian, RawSpec};
use voltex::volume::texture::Precision;
use voltex::volume::{VoxelType, Window};

#[derive(Parser)]
#[command(
    name = "voltex",
    version,
    about = "Vulkan volume renderer after Miller (2006), Hardware Accelerated Volume Texturing"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a volume headless to a PNG and print the GPU time of each pass.
    ///
    /// With no arguments it renders the embedded default: the synthetic hydrogen-orbital
    /// dataset (64^3), IOS ray casting, lit post-classification, 512x512, 256 samples.
    Render(Box<RenderArgs>),
    /// List the Vulkan 1.3 devices, with the index and name `--device` accepts.
    Devices,
}

#[derive(Clone, Copy, ValueEnum)]
enum DatasetName {
    /// BuckyBall-like: 60 atoms of a truncated icosahedron (thesis: 32^3, 8 bit).
    Bucky,
    /// Hydrogen 3d_z2 orbital density (thesis AvsHydrogen: 64^3, 8 bit).
    Hydrogen,
    /// Signed distance to a sphere, float (thesis SphereDist: 256^3).
    SphereDist,
    /// A slab of small spheres as a distance field, float (thesis SphereMeso: 256x256x16).
    SphereMeso,
}

#[derive(Clone, Copy, ValueEnum)]
enum ClassArg {
    /// Post-classification with a 1D transfer function (thesis Fig 3.39).
    Post,
    /// First-hit iso-surface with deferred Blinn-Phong shading (thesis Fig 3.41).
    Iso,
}

#[derive(Clone, Copy, ValueEnum)]
enum TechniqueArg {
    /// Image-order single-pass ray casting.
    Ios,
}

#[derive(Clone, Copy, ValueEnum)]
enum ProjectionArg {
    Ortho,
    Perspective,
}

#[derive(Clone, Copy, ValueEnum)]
enum ValidationArg {
    /// Enable the Khronos validation layer when it is installed.
    Auto,
    /// Require it.
    On,
    Off,
}

#[derive(Clone, Copy, ValueEnum)]
enum PrecisionArg {
    /// 8-bit UNORM texels.
    #[value(name = "8")]
    P8,
    /// 16-bit UNORM texels.
    #[value(name = "16")]
    P16,
    /// 32-bit float texels.
    #[value(name = "32")]
    P32,
}

#[derive(Clone, Copy, ValueEnum)]
enum TypeArg {
    U8,
    U16,
    I16,
    F32,
}

#[derive(Clone, Copy, ValueEnum)]
enum EndianArg {
    Little,
    Big,
}

#[derive(Args)]
struct RenderArgs {
    /// Output PNG (RGB, composited over --background).
    #[arg(short, long, default_value = "voltex.png")]
    output: PathBuf,

    /// Synthetic dataset, generated in code.
    #[arg(long, value_enum, default_value = "hydrogen", help_heading = "Dataset")]
    dataset: DatasetName,
    /// Edge length of the synthetic dataset (default: the thesis size). For sphere-meso
    /// the slab is N x N x N/16.
    #[arg(long, help_heading = "Dataset")]
    size: Option<usize>,
    /// Load a raw volume file instead (no header); needs --dims and --type.
    #[arg(long, help_heading = "Dataset")]
    raw: Option<PathBuf>,
    /// Raw volume dimensions X,Y,Z (x fastest in the file).
    #[arg(long, value_parser = parse_dims, help_heading = "Dataset")]
    dims: Option<[usize; 3]>,
    /// Raw voxel type.
    #[arg(long = "type", value_enum, help_heading = "Dataset")]
    voxel_type: Option<TypeArg>,
    /// Raw byte order.
    #[arg(long, value_enum, default_value = "little", help_heading = "Dataset")]
    endian: EndianArg,
    /// Voxel spacing X,Y,Z, e.g. 1,1,2 for CTHead.
    #[arg(long, value_parser = parse_f64x3, default_value = "1,1,1", help_heading = "Dataset")]
    spacing: [f64; 3],
    /// Raw value window LO,HI mapped to the TF's [0, 1] (default: type range for u8/u16,
    /// data range for i16/f32).
    #[arg(long, value_parser = parse_f64x2, help_heading = "Dataset")]
    window: Option<[f64; 2]>,

    /// Rendering technique.
    #[arg(long, value_enum, default_value = "ios", help_heading = "Technique")]
    technique: TechniqueArg,
    /// Classification.
    #[arg(long, value_enum, default_value = "post", help_heading = "Technique")]
    classification: ClassArg,
    /// Transfer function: a preset (bucky, hydrogen, ramp, spiky) or a .tf file.
    #[arg(long, help_heading = "Technique")]
    tf: Option<String>,
    /// Iso-value in the normalised [0, 1] range (iso classification).
    #[arg(long, default_value_t = 0.5, help_heading = "Technique")]
    iso: f64,
    /// Turn Blinn-Phong lighting off (post-classification; iso-surfaces are always lit).
    #[arg(long, help_heading = "Technique")]
    no_lighting: bool,
    /// Samples across the volume's largest axis (the step is 1/samples of it).
    #[arg(long, default_value_t = 256, help_heading = "Technique")]
    samples: u32,
    /// Early-ray-termination opacity threshold (thesis: 0.98); 1 disables it.
    #[arg(long, default_value_t = 0.98, help_heading = "Technique")]
    ert: f64,
    /// Volume texture precision in bits.
    #[arg(long, value_enum, default_value = "16", help_heading = "Technique")]
    volume_precision: PrecisionArg,

    /// Viewport width.
    #[arg(long, default_value_t = 512, help_heading = "View")]
    width: u32,
    /// Viewport height.
    #[arg(long, default_value_t = 512, help_heading = "View")]
    height: u32,
    /// Camera projection.
    #[arg(long, value_enum, default_value = "ortho", help_heading = "View")]
    projection: ProjectionArg,
    /// Rotation about the vertical axis, degrees.
    #[arg(
        long,
        default_value_t = 30.0,
        allow_hyphen_values = true,
        help_heading = "View"
    )]
    yaw: f64,
    /// Rotation about the horizontal axis, degrees.
    #[arg(
        long,
        default_value_t = 20.0,
        allow_hyphen_values = true,
        help_heading = "View"
    )]
    pitch: f64,
    /// Magnification.
    #[arg(long, default_value_t = 1.0, help_heading = "View")]
    zoom: f64,
    /// Vertical field of view of the perspective camera, degrees.
    #[arg(long, default_value_t = 40.0, help_heading = "View")]
    fov: f64,
    /// Eye distance from the volume centre (perspective), in units of the largest axis.
    #[arg(long, default_value_t = 2.6, help_heading = "View")]
    distance: f64,
    /// Background colour R,G,B in [0, 1] for the PNG.
    #[arg(long, value_parser = parse_f64x3, default_value = "0,0,0", help_heading = "View")]
    background: [f64; 3],

    /// Frames to render; timings are reported as median, min and max.
    #[arg(long, default_value_t = 1, help_heading = "Measurement")]
    frames: u32,
    /// Also render the f64 CPU reference and print the GPU image's error against it.
    #[arg(long, help_heading = "Measurement")]
    compare: bool,
    /// Save the reference image here (implies --compare).
    #[arg(long, help_heading = "Measurement")]
    reference_out: Option<PathBuf>,

    /// Vulkan device: index or name substring from `voltex devices` (default: discrete GPU
    /// first, else any Vulkan 1.3 device such as lavapipe).
    #[arg(long, env = "VOLTEX_DEVICE", help_heading = "Vulkan")]
    device: Option<String>,
    /// Khronos validation layer.
    #[arg(long, value_enum, default_value = "auto", help_heading = "Vulkan")]
    validation: ValidationArg,
}

fn parse_list<const N: usize, T: std::str::FromStr>(s: &str) -> Result<[T; N], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != N {
        return Err(format!("expected {N} comma-separated values, got `{s}`"));
    }
    let vals: Result<Vec<T>, _> = parts.iter().map(|p| p.parse::<T>()).collect();
    let vals = vals.map_err(|_| format!("`{s}` is not {N} numbers"))?;
    vals.try_into().map_err(|_| "internal".to_string())
}
fn parse_dims(s: &str) -> Result<[usize; 3], String> {
    parse_list::<3, usize>(s)
}
fn parse_f64x3(s: &str) -> Result<[f64; 3], String> {
    parse_list::<3, f64>(s)
}
fn parse_f64x2(s: &str) -> Result<[f64; 2], String> {
    parse_list::<2, f64>(s)
}

fn scene_from(a: &RenderArgs) -> Result<Scene> {
    let dataset = if let Some(path) = &a.raw {
        let (Some(dims), Some(ty)) = (a.dims, a.voxel_type) else {
            bail!(
                "--raw {}: a raw file needs --dims X,Y,Z and --type u8|u16|i16|f32",
                path.display()
            );
        };
        let ty = match ty {
            TypeArg::U8 => VoxelType::U8,
            TypeArg::U16 => VoxelType::U16,
            TypeArg::I16 => VoxelType::I16,
            TypeArg::F32 => VoxelType::F32,
        };
        let endian = match a.endian {
            EndianArg::Little => Endian::Little,
            EndianArg::Big => Endian::Big,
        };
        Dataset::Raw {
            path: path.clone(),
            spec: RawSpec {
                dims,
                ty,
                endian,
                spacing: a.spacing,
            },
        }
    } else {
        if let Some(s) = a.size {
            if !(2..=1024).contains(&s) {
                bail!("--size {s}: synthetic datasets are 2 to 1024 voxels on a side");
            }
        }
        match a.dataset {
            DatasetName::Bucky => Dataset::Bucky {
                size: a.size.unwrap_or(32),
            },
            DatasetName::Hydrogen => Dataset::Hydrogen {
                size: a.size.unwrap_or(64),
            },
            DatasetName::SphereDist => Dataset::SphereDist {
                size: a.size.unwrap_or(256),
            },
            DatasetName::SphereMeso => {
                let n = a.size.unwrap_or(256);
                Dataset::SphereMeso {
                    dims: [n, n, (n / 16).max(1)],
                }
            }
        }
    };
    let default_tf = match a.dataset {
        DatasetName::Bucky => "bucky",
        DatasetName::Hydrogen => "hydrogen",
        _ => "ramp",
    };
    let scene = Scene {
        dataset,
        window: a
            .window
            .map(|w| Window::Range(w[0], w[1]))
            .unwrap_or(Window::Auto),
        technique: match a.technique {
            TechniqueArg::Ios => Technique::Ios,
        },
        classification: match a.classification {
            ClassArg::Post => Classification::Post,
            ClassArg::Iso => Classification::Iso,
        },
        tf: a.tf.clone().unwrap_or_else(|| default_tf.into()),
        iso: a.iso,
        lighting: !a.no_lighting,
        samples: a.samples,
        width: a.width,
        height: a.height,
        camera: Camera {
            projection: match a.projection {
                ProjectionArg::Ortho => Projection::Orthographic,
                ProjectionArg::Perspective => Projection::Perspective,
            },
            yaw: a.yaw,
            pitch: a.pitch,
            zoom: a.zoom,
            fov_y: a.fov,
            distance: a.distance,
        },
        ert: a.ert,
        volume_precision: match a.volume_precision {
            PrecisionArg::P8 => Precision::Unorm8,
            PrecisionArg::P16 => Precision::Unorm16,
            PrecisionArg::P32 => Precision::Float32,
        },
        background: a.background,
        ..Scene::default()
    };
    scene.validate().map_err(anyhow::Error::msg)?;
    Ok(scene)
}

fn stats(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let median = if v.len() % 2 == 1 {
        v[v.len() / 2]
    } else {
        0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2])
    };
    (median, v[0], v[v.len() - 1])
}

fn render(a: &RenderArgs) -> Result<()> {
    let scene = scene_from(a)?;
    if a.frames == 0 {
        bail!("--frames 0: render at least one frame");
    }
    let t = std::time::Instant::now();
    let prep = Prepared::new(&scene)?;
    let prep_ms = t.elapsed().as_secs_f64() * 1e3;
    let opts = ContextOptions {
        validation: match a.validation {
            ValidationArg::Auto => Validation::IfInstalled,
            ValidationArg::On => Validation::Required,
            ValidationArg::Off => Validation::Off,
        },
        device: a
            .device
            .as_deref()
            .map(DeviceChoice::parse)
            .unwrap_or_default(),
    };
    let ctx = Context::new(&opts)?;
    let shaders = ShaderCompiler::new(Sources::from_env())?;
    println!("device: {}", ctx.info);
    println!(
        "validation: {}",
        if ctx.validation_enabled {
            "on (timings include its overhead; --validation off for studies)"
        } else {
            "off"
        }
    );
    let [nx, ny, nz] = prep.field.dims;
    println!(
        "volume: {} {nx}x{ny}x{nz}, spacing {:?}, prepared in {prep_ms:.0} ms; {:?} classification, {} samples, {}x{}",
        prep.volume_name, prep.field.spacing, scene.classification, scene.samples, scene.width, scene.height
    );
    let mut renderer = Renderer::new(&ctx, &shaders, &scene, &prep)?;
    let mut frames = Vec::new();
    let result = (|| -> Result<()> {
        for _ in 0..a.frames {
            frames.push(renderer.render(&ctx, &scene)?);
        }
        Ok(())
    })();
    renderer.destroy(&ctx);
    result?;
    let last = frames.last().unwrap();
    for (i, pass) in last.passes.iter().enumerate() {
        let mut ms: Vec<f64> = frames.iter().map(|f| f.passes[i].gpu_ms).collect();
        let (med, lo, hi) = stats(&mut ms);
        print!(
            "pass {}: GPU {med:.3} ms (median of {}, min {lo:.3}, max {hi:.3})",
            pass.name,
            frames.len()
        );
        if let Some(n) = pass.fragment_invocations {
            print!(", {n} fragment invocations");
        }
        if let Some(n) = pass.occlusion_samples {
            print!(", {n} occlusion samples");
        }
        println!();
    }
    let mut cpu: Vec<f64> = frames.iter().map(|f| f.cpu_submit_ms).collect();
    let (med, lo, hi) = stats(&mut cpu);
    println!("frame: submit-to-fence {med:.3} ms (min {lo:.3}, max {hi:.3})");
    if ctx.info.device_type == "CPU" {
        println!("note: on a CPU device (lavapipe) timestamps are CPU clock readings after a flush; treat them as approximate");
    }
    if let Some((x, y)) = last.image.first_non_finite() {
        bail!("the rendered image holds NaN or Inf at pixel ({x}, {y}): this is a bug, please report the command line");
    }
    last.image
        .save_png(&a.output, scene.background)
        .with_context(|| format!("{}: cannot write the PNG", a.output.display()))?;
    println!(
        "wrote {} ({:.1}% covered)",
        a.output.display(),
        100.0 * last.image.coverage()
    );
    if a.compare || a.reference_out.is_some() {
        let t = std::time::Instant::now();
        let r = voltex::reference::render(&scene, &prep);
        let reference = RgbaImage::from_f64(r.width, r.height, &r.rgba);
        println!(
            "reference (f64 CPU, {:.0} ms): GPU error {}",
            t.elapsed().as_secs_f64() * 1e3,
            last.image.error(&reference, 2.0 / 255.0)
        );
        if let Some(p) = &a.reference_out {
            reference
                .save_png(p, scene.background)
                .with_context(|| format!("{}: cannot write", p.display()))?;
            println!("wrote {}", p.display());
        }
    }
    let m = ctx.messages();
    if m.errors() > 0 {
        bail!(
            "{} Vulkan validation error(s) were reported (see above)",
            m.errors()
        );
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match &cli.command {
        Command::Render(a) => render(a),
        Command::Devices => voltex::vk::list_devices().map_err(Into::into).map(|devs| {
            for d in devs {
                println!("{d}");
            }
        }),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
