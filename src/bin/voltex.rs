//! `voltex`: the command-line front end. Thin: it resolves a scene (file, or the embedded
//! default, plus `--set` overrides) and hands the work to the library.

use anyhow::{bail, Context as _, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;
use voltex::frame::RgbaImage;
use voltex::render::Renderer;
use voltex::scene::{effects, file, Prepared, Scene};
use voltex::vk::{Context, ContextOptions, DeviceChoice, Sources, Validation};

/// println! that ignores a closed stdout (`voltex check x | head -1` must not panic).
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($t)*);
    }};
}
macro_rules! outp {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($t)*);
    }};
}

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
    /// Render a scene headless to a PNG and print the GPU time of each pass.
    ///
    /// With no scene file it renders the embedded default (assets/scenes/default.toml): the
    /// synthetic hydrogen-orbital dataset (64^3), IOS ray casting, lit post-classification,
    /// 512x512, 256 samples.
    #[command(after_long_help = voltex::scene::keys::help())]
    Render(Box<RenderArgs>),
    /// Validate a scene without rendering; print what would be compiled and allocated.
    /// With --hard, run the hard-case corpus instead and print its matrix.
    #[command(after_long_help = voltex::scene::keys::help())]
    Check(CheckArgs),
    /// Run a study: a base scene swept over axes; writes results.csv, results.json,
    /// report.md, plots and difference images into --out.
    Study(StudyArgs),
    /// List the Vulkan 1.3 devices, with the index and name `--device` accepts.
    Devices,
    /// List the effects a scene may name, with their stages and typed parameters.
    Effects,
}

#[derive(Args)]
struct SceneArgs {
    /// Scene file (TOML). Without one, the embedded default scene.
    scene: Option<PathBuf>,
    /// Override a scene key: KEY=VALUE with a TOML value, e.g. --set samples=512
    /// --set camera.yaw=30 --set classification=iso. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Make a scene key that has no effect on the frame (an option of a technique or
    /// classification the scene does not use, such as iom.* under IOS) an error instead of a
    /// warning. Only keys written in the scene file or with --set are checked.
    #[arg(long)]
    strict: bool,
}

#[derive(Args)]
struct CheckArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Run the hard-case corpus (the folder given as SCENE, default assets/hard) against
    /// every technique and classification, and print the matrix; exit non-zero on a failure.
    #[arg(long)]
    hard: bool,
}

#[derive(Args)]
struct StudyArgs {
    /// Study file (TOML): [study] settings, base = "scene.toml" or [base], [axes] key = [values].
    study: PathBuf,
    /// Output folder.
    #[arg(long, default_value = "out/study")]
    out: PathBuf,
    /// Time even when the host is loaded above study.max_load.
    #[arg(long)]
    force: bool,
    /// Vulkan device: index or name substring from `voltex devices`.
    #[arg(long, env = "VOLTEX_DEVICE")]
    device: Option<String>,
    /// Khronos validation layer (off by default: it distorts timings).
    #[arg(long, value_enum, default_value = "off")]
    validation: ValidationArg,
}

#[derive(Clone, Copy, ValueEnum)]
enum ValidationArg {
    /// Enable the Khronos validation layer when it is installed.
    Auto,
    /// Require it.
    On,
    Off,
}

#[derive(Args)]
struct RenderArgs {
    #[command(flatten)]
    scene: SceneArgs,
    /// Output PNG (RGB, composited over the scene's background).
    #[arg(short, long, default_value = "voltex.png")]
    output: PathBuf,
    /// Print the fully resolved scene as TOML (every default filled in) and exit.
    #[arg(long)]
    print_scene: bool,
    /// Frames to render; timings are reported as median, min and max.
    #[arg(long, default_value_t = 1)]
    frames: u32,
    /// Also render the f64 CPU reference and print the GPU image's error against it.
    #[arg(long)]
    compare: bool,
    /// Save the reference image here (implies --compare).
    #[arg(long)]
    reference_out: Option<PathBuf>,
    /// Save the samples each ray took as a heat map PNG (IOS; sets count_samples), as in
    /// thesis Fig 3.11, and print their mean and maximum.
    #[arg(long, value_name = "PNG")]
    samples_out: Option<PathBuf>,
    /// Vulkan device: index or name substring from `voltex devices` (default: discrete GPU
    /// first, else any Vulkan 1.3 device such as lavapipe).
    #[arg(long, env = "VOLTEX_DEVICE")]
    device: Option<String>,
    /// Khronos validation layer.
    #[arg(long, value_enum, default_value = "auto")]
    validation: ValidationArg,
    /// Scene time in seconds, the same as --set time=SECONDS: every effect stage and the
    /// effects' keys (`[[effects.keys]]`) read it.
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    time: Option<f64>,
    /// Render an animation (thesis Sect. 4.4): the scene at t = START + k / FPS for
    /// k = 0 ..= floor((END - START) * FPS), into --out-dir as frame_00000.png, frame_00001.png,
    /// ..., printing each frame's GPU time and their median, min and max. The renderer is
    /// built once; between frames only the scene time and the effects' parameters change. An
    /// existing frame file is never overwritten: the run is refused first.
    #[arg(
        long,
        value_name = "START:END:FPS",
        allow_hyphen_values = true,
        requires = "out_dir",
        conflicts_with_all = ["time", "frames", "compare", "reference_out", "samples_out", "output", "print_scene"]
    )]
    animate: Option<String>,
    /// The folder --animate writes its frames into (created if missing).
    #[arg(long, value_name = "DIR", requires = "animate")]
    out_dir: Option<PathBuf>,
}

/// The scene, with one warning on stderr for each key the user wrote that has no effect
/// (an error with --strict).
fn load_scene(a: &SceneArgs) -> Result<Scene> {
    load_scene_with(a, &[])
}

/// `load_scene` with `extra` overrides after the user's --set ones, each (override, the
/// option that gave it: `--time 2`), which errors and warnings name instead of `--set`.
fn load_scene_with(a: &SceneArgs, extra: &[(String, String)]) -> Result<Scene> {
    let set: Vec<String> = a.set.iter().cloned().chain(extra.iter().map(|(o, _)| o.clone())).collect();
    let origin = |o: &mut String| {
        if let Some((_, flag)) = extra.iter().find(|(x, _)| *o == format!("--set {x}")) {
            *o = flag.clone();
        }
    };
    let loaded = match &a.scene {
        Some(p) => file::load_with_warnings(p, &set),
        None => file::default_with_warnings(&set),
    };
    let (scene, mut warnings) = loaded.map_err(|mut e| {
        origin(&mut e.origin);
        e
    })?;
    warnings.iter_mut().for_each(|w| origin(&mut w.origin));
    if a.strict && !warnings.is_empty() {
        let list: Vec<String> = warnings.iter().map(|w| format!("  {w}")).collect();
        bail!("{} scene key(s) have no effect (--strict makes that an error):\n{}", warnings.len(), list.join("\n"));
    }
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    Ok(scene)
}

fn stats(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let median = if v.len() % 2 == 1 { v[v.len() / 2] } else { 0.5 * (v[v.len() / 2 - 1] + v[v.len() / 2]) };
    (median, v[0], v[v.len() - 1])
}

fn mib(bytes: u64) -> String {
    if bytes >= 1 << 20 {
        format!("{:.1} MiB", bytes as f64 / (1u64 << 20) as f64)
    } else {
        format!("{:.1} KiB", bytes as f64 / 1024.0)
    }
}

fn validation(v: ValidationArg) -> Validation {
    match v {
        ValidationArg::Auto => Validation::IfInstalled,
        ValidationArg::On => Validation::Required,
        ValidationArg::Off => Validation::Off,
    }
}

/// A study error as `main` prints it: its message already includes its causes (the file, the
/// key, the fix, the lower layer's error), so it goes in as one message rather than as a chain
/// of causes, which `{:#}` would print a second time.
fn study_error(e: voltex::study::StudyError) -> anyhow::Error {
    anyhow::Error::msg(e)
}

fn study(a: &StudyArgs) -> Result<()> {
    let study = voltex::study::sweep::Study::load(&a.study).map_err(study_error)?;
    let ctx = Context::new(&ContextOptions {
        validation: validation(a.validation),
        device: a.device.as_deref().map(DeviceChoice::parse).unwrap_or_default(),
        presentation: None,
    })?;
    let shaders = voltex::render::shader_compiler(Sources::from_env())?;
    out!("device: {}", ctx.info);
    let total = study.configurations().len() as u64;
    let bar = indicatif::ProgressBar::new(total);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} configurations, ETA {eta} | {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let outcome = voltex::study::sweep::run(&ctx, &shaders, &study, &a.out, a.force, |done, _, current| {
        bar.set_position(done as u64);
        bar.set_message(current.to_string());
    })
    .map_err(study_error)?;
    bar.finish_and_clear();
    let plots = voltex::study::report::write_all(&outcome, &study.settings.name, &a.out)
        .with_context(|| format!("{}: cannot write the results", a.out.display()))?;
    for (p, r) in &plots {
        if let Err(e) = r {
            eprintln!("warning: plot {p} not drawn: {e}");
        }
    }
    let measured = outcome.rows.iter().filter(|r| r.frame_ms.is_some()).count();
    out!(
        "{} configurations ({} measured, {} not applicable or failed); results in {}",
        outcome.rows.len(),
        measured,
        outcome.rows.len() - measured,
        a.out.display()
    );
    if ctx.info.device_type == "CPU" {
        out!("note: on a CPU device (lavapipe) timestamps are CPU clock readings after a flush; treat them as approximate");
    }
    if measured == 0 {
        let first = outcome.rows.first().map(|r| r.note.as_str()).unwrap_or("no configurations");
        bail!(
            "{}: the study measured nothing: all {} configurations are not applicable or failed (the first: {first})",
            a.study.display(),
            outcome.rows.len()
        );
    }
    Ok(())
}

fn check_hard(dir: &std::path::Path) -> Result<()> {
    let cases =
        voltex::study::hard::corpus(dir).with_context(|| format!("{}: cannot list the corpus", dir.display()))?;
    if cases.is_empty() {
        bail!("{}: no .toml cases", dir.display());
    }
    let ctx = Context::new(&ContextOptions { validation: Validation::IfInstalled, ..Default::default() })?;
    let shaders = voltex::render::shader_compiler(Sources::from_env())?;
    out!("device: {}, validation {}", ctx.info, if ctx.validation_enabled { "on" } else { "off" });
    let mut results = Vec::new();
    let mut broken = 0;
    for c in &cases {
        // A case must be a valid scene as written: random bytes or an unknown key is a broken
        // case (a failure), not "n/a" for every technique.
        if let Err(e) = file::load(c, &[]) {
            eprintln!("FAIL {}: the case file is not a valid scene: {e}", c.display());
            broken += 1;
            continue;
        }
        let r = voltex::study::hard::run_case(&ctx, &shaders, c);
        for x in &r {
            if let voltex::study::hard::Status::Fail(m) = &x.status {
                eprintln!("FAIL {} {:?} {:?}: {m}", x.case, x.technique, x.classification);
            }
        }
        results.extend(r);
    }
    out!("{}", voltex::study::hard::matrix(&results));
    let failed = broken + results.iter().filter(|r| matches!(r.status, voltex::study::hard::Status::Fail(_))).count();
    if failed > 0 {
        bail!("{failed} hard-case run(s) failed");
    }
    let (total, declared_na) = voltex::study::hard::expected_cells(&cases);
    let na = results.iter().filter(|r| matches!(r.status, voltex::study::hard::Status::NotApplicable(_))).count();
    if results.len() != total || na != declared_na {
        bail!("{} cells ({na} n/a), but the corpus declares {total} ({declared_na} n/a)", results.len());
    }
    Ok(())
}

/// What the pre-integration table's size costs in error for this scene's TF and step
/// (bilinear lookups between its entries against a table twice as fine), and the size that
/// keeps it under 2/255 where the scene's does not.
fn preint_cost(scene: &voltex::scene::Scene) -> Result<()> {
    use voltex::classify::preint::bilinear_error;
    let prep = Prepared::new(scene)?;
    let Some(table) = &prep.preint else { return Ok(()) };
    let n = scene.preint_size as usize;
    let e = bilinear_error(&prep.tf, table.ratio, n);
    out!(
        "pre-integration table {n} x {n}: bilinear lookups up to {:.1}/255 from the slab integral for this TF",
        e * 255.0
    );
    if e > 2.0 / 255.0 {
        // Up to 1024: its check builds a table of 2047 x 2047 (130 MB).
        let better = [512usize, 1024].into_iter().filter(|&m| m > n).find_map(|m| {
            let e = bilinear_error(&prep.tf, table.ratio, m);
            (e <= 2.0 / 255.0).then_some((m, e))
        });
        match better {
            Some((m, e)) => out!("  preint_size = {m} keeps it at {:.1}/255", e * 255.0),
            None if n < 1024 => out!(
                "  no table up to 1024 x 1024 keeps it under 2/255 at this step; more samples (a smaller step) lower it"
            ),
            None => {}
        }
    }
    Ok(())
}

fn check(a: &CheckArgs) -> Result<()> {
    if a.hard {
        let dir = a.scene.scene.clone().unwrap_or_else(|| PathBuf::from("assets/hard"));
        return check_hard(&dir);
    }
    let a = &a.scene;
    let scene = load_scene(a)?;
    let name = a.scene.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "<embedded default>".into());
    // What render refuses, check refuses: the volume's header gives the real sizes, the
    // memory budget is applied to them, and the voxels are loaded (NaN, truncated data).
    let (dims, ty) = voltex::scene::budget::volume_shape(&scene)?;
    let estimate = voltex::scene::budget::check(&scene, dims, ty)?;
    scene.dataset.load()?;
    // The plan of a file dataset with the sizes its header gives.
    let mut planned = scene.clone();
    if scene.dataset.kind == voltex::scene::DatasetKind::File {
        planned.dataset.dims = Some(dims);
    }
    let plan = voltex::render::plan(&planned);
    let [nx, ny, nz] = dims;
    out!("scene {name}: valid");
    out!(
        "technique {:?}, {:?} classification, {} samples, {}x{}",
        scene.technique,
        scene.classification,
        scene.samples,
        scene.width(),
        scene.height()
    );
    out!(
        "dataset {:?} {nx}x{ny}x{nz} {ty}, spacing {:?}; preparation needs about {} of memory",
        scene.dataset.kind,
        scene.dataset.spacing,
        mib(estimate.total())
    );
    out!("shader variants:");
    for v in &plan.variants {
        out!("  {v}");
    }
    out!("textures and buffers:");
    let mut total = 0;
    for r in &plan.resources {
        out!("  {:<24} {:<44} {}", r.name, r.kind, mib(r.bytes));
        total += r.bytes;
    }
    out!("  total {}", mib(total));
    out!("passes: {}", plan.passes.join(", "));
    if scene.classification == voltex::scene::Classification::Pre {
        preint_cost(&scene)?;
    }
    let active = effects::active(&scene);
    if active.is_empty() {
        out!("effects: none");
    } else {
        for a in active {
            let p: Vec<String> =
                a.values.0.iter().filter_map(|(n, v)| v.to_toml().map(|t| format!("{n}={t}"))).collect();
            let stages: Vec<&str> = a.def.stages.iter().map(|s| s.name()).collect();
            out!("effect {} ({}; stages {}): {}", a.def.kind, a.def.glsl, stages.join(", "), p.join(", "));
            if !a.keys.is_empty() {
                let times: Vec<String> = a.keys.iter().map(|k| k.time.to_string()).collect();
                out!(
                    "  {} keys at t = {} s (the values above are at the scene time {} s)",
                    a.keys.len(),
                    times.join(", "),
                    scene.time
                );
            }
        }
    }
    Ok(())
}

/// `--set time=T` for `flag` (`--time 2`): the scene time as the override that sets it, so
/// that it is validated and warned about (a scene without effects) like any other.
fn time_override(t: f64, flag: String) -> Result<(String, String)> {
    if !t.is_finite() {
        bail!("{flag}: the scene time must be a finite number of seconds");
    }
    Ok((format!("time={t:?}"), flag))
}

fn render(a: &RenderArgs) -> Result<()> {
    if let Some(spec) = &a.animate {
        return animate(a, spec);
    }
    let extra = match a.time {
        Some(t) => vec![time_override(t, format!("--time {t}"))?],
        None => Vec::new(),
    };
    let mut scene = load_scene_with(&a.scene, &extra)?;
    if a.samples_out.is_some() {
        scene.count_samples = true;
        scene.validate().map_err(|e| anyhow::anyhow!("--samples-out: {}: {}", e.key, e.message))?;
    }
    if a.print_scene {
        outp!("{}", file::to_toml(&scene));
        return Ok(());
    }
    if a.frames == 0 {
        bail!("--frames 0: render at least one frame");
    }
    // Every output is checked before any work: an unsupported extension, a folder, a device or
    // an unwritable folder is refused now, not after the render (and nothing is truncated).
    voltex::fsio::check_output(&a.output, "-o", &["png"])?;
    if let Some(p) = &a.samples_out {
        voltex::fsio::check_output(p, "--samples-out", &["png"])?;
    }
    if let Some(p) = &a.reference_out {
        voltex::fsio::check_output(p, "--reference-out", &["png"])?;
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
        device: a.device.as_deref().map(DeviceChoice::parse).unwrap_or_default(),
        presentation: None,
    };
    let ctx = Context::new(&opts)?;
    let shaders = voltex::render::shader_compiler(Sources::from_env())?;
    out!("device: {}", ctx.info);
    out!(
        "validation: {}",
        if ctx.validation_enabled { "on (timings include its overhead; --validation off for studies)" } else { "off" }
    );
    let [nx, ny, nz] = prep.field.dims;
    out!(
        "volume: {} {nx}x{ny}x{nz}, spacing {:?}, prepared in {prep_ms:.0} ms; {:?} {:?}, {} samples, {}x{}",
        prep.volume_name,
        prep.field.spacing,
        scene.technique,
        scene.classification,
        scene.samples,
        scene.width(),
        scene.height()
    );
    let t = std::time::Instant::now();
    let mut renderer = Renderer::new(&ctx, &shaders, &scene, &prep)?;
    out!(
        "renderer: built in {:.0} ms (its textures uploaded, its maps built, its pipelines compiled)",
        t.elapsed().as_secs_f64() * 1e3
    );
    if let Some(m) = renderer.shared().skip.as_ref().filter(|_| scene.classification.is_projection()) {
        let [gx, gy, gz] = m.grid;
        out!(
            "tf skipping ({:?}): {gx}x{gy}x{gz} blocks of {}^3 voxels, each's extremum for the running-extremum \
             test, built in {:.3} ms GPU ({:.3} ms submit-to-fence)",
            scene.classification,
            m.block,
            m.build_gpu_ms,
            m.build_cpu_ms
        );
    } else if let Some(m) = &renderer.shared().skip {
        let [gx, gy, gz] = m.grid;
        out!(
            "tf skipping: {gx}x{gy}x{gz} blocks of {}^3 voxels, {} occupied ({:.1}%); distance map built in {:.3} ms GPU ({:.3} ms submit-to-fence)",
            m.block,
            m.occupied(),
            100.0 * m.occupied() as f64 / m.host.len().max(1) as f64,
            m.build_gpu_ms,
            m.build_cpu_ms
        );
    }
    // Only the timings of every frame are kept, and the last frame whole: `--frames 100000`
    // must not hold 100000 float images.
    let mut pass_ms: Vec<Vec<f64>> = Vec::new();
    let mut cpu: Vec<f64> = Vec::new();
    let mut last = None;
    let result = (|| -> Result<()> {
        for _ in 0..a.frames {
            let f = renderer.render(&ctx, &scene)?;
            pass_ms.resize(f.passes.len(), Vec::new());
            for (v, p) in pass_ms.iter_mut().zip(&f.passes) {
                v.push(p.gpu_ms);
            }
            cpu.push(f.cpu_submit_ms);
            last = Some(f);
        }
        Ok(())
    })();
    renderer.destroy(&ctx);
    result?;
    let last = last.expect("at least one frame");
    for (pass, ms) in last.passes.iter().zip(&mut pass_ms) {
        let n = ms.len();
        let (med, lo, hi) = stats(ms);
        outp!("pass {}: GPU {med:.3} ms (median of {n}, min {lo:.3}, max {hi:.3})", pass.name);
        if let Some(n) = pass.fragment_invocations {
            outp!(", {n} fragment invocations");
        }
        if let Some(n) = pass.occlusion_samples {
            outp!(", {n} occlusion samples");
        }
        out!();
    }
    let (med, lo, hi) = stats(&mut cpu);
    out!("frame: submit-to-fence {med:.3} ms (min {lo:.3}, max {hi:.3})");
    if ctx.info.device_type == "CPU" {
        out!("note: on a CPU device (lavapipe) timestamps are CPU clock readings after a flush; treat them as approximate");
    }
    if let Some((x, y)) = last.image.first_non_finite() {
        bail!("the rendered image holds NaN or Inf at pixel ({x}, {y}): this is a bug, please report the scene");
    }
    last.image.save_png(&a.output, scene.background)?;
    out!("wrote {} ({:.1}% covered)", a.output.display(), 100.0 * last.image.coverage());
    if let Some(counts) = &last.sample_counts {
        let rays = last.passes.first().and_then(|p| p.occlusion_samples);
        let (mean, max) = voltex::frame::sample_count_stats(counts, rays);
        out!(
            "samples per ray: mean {mean:.1} over the {} rays that entered the volume, max {max}",
            rays.map(|r| r.to_string()).unwrap_or_else(|| "sampled".into())
        );
        if let Some(groups) = &last.group_sample_counts {
            let (paid, used) = voltex::frame::group_sample_stats(counts, groups, rays);
            out!(
                "samples per ray its SIMD group ran (subgroupMax, subgroupSize {}): mean {paid:.1}; \
                 the rays' own samples are {:.0}% of it",
                ctx.subgroup_size,
                100.0 * used
            );
        }
        if let Some(looks) = &last.lookup_counts {
            let groups = last.group_lookup_counts.as_deref();
            let (mean, max, group) = voltex::frame::lookup_stats(counts, looks, groups, rays);
            out!(
                "look-ups per ray of the skip map and the leap distance: mean {mean:.1}, max {max}{}",
                group.map(|g| format!("; its SIMD group made {g:.1}")).unwrap_or_default()
            );
        }
        if let Some(p) = &a.samples_out {
            voltex::frame::save_counts_png(p, scene.width(), scene.height(), counts, scene.max_samples_per_ray())?;
            out!(
                "wrote {} (samples per ray: black none, blue few, yellow {})",
                p.display(),
                scene.max_samples_per_ray()
            );
        }
    }
    let missing_twin = voltex::reference::missing_twin(&scene, &prep);
    if let (true, Some(why)) = (a.compare || a.reference_out.is_some(), &missing_twin) {
        out!("reference: {why}");
    } else if a.compare || a.reference_out.is_some() {
        let t = std::time::Instant::now();
        let r = voltex::reference::render(&scene, &prep);
        let reference = RgbaImage::from_f64(r.width, r.height, &r.rgba);
        out!(
            "reference (f64 CPU, {:.0} ms): GPU error {}",
            t.elapsed().as_secs_f64() * 1e3,
            last.image.error(&reference, 2.0 / 255.0)
        );
        if let Some(p) = &a.reference_out {
            reference.save_png(p, scene.background)?;
            out!("wrote {}", p.display());
        }
    }
    let m = ctx.messages();
    if m.errors() > 0 {
        bail!("{} Vulkan validation error(s) were reported (see above)", m.errors());
    }
    Ok(())
}

fn context(a: &RenderArgs) -> Result<Context> {
    Ok(Context::new(&ContextOptions {
        validation: validation(a.validation),
        device: a.device.as_deref().map(DeviceChoice::parse).unwrap_or_default(),
        presentation: None,
    })?)
}

/// `render --animate START:END:FPS --out-dir DIR` (thesis Sect. 4.4): one renderer, built for
/// the scene at START; each frame sets the scene time, which moves the effects' keys and
/// time-dependent uniforms, and `Renderer::render` writes only the uniform blocks before
/// drawing (a key may not name a parameter that would need another shader variant or
/// texture: validation refuses it).
fn animate(a: &RenderArgs, spec: &str) -> Result<()> {
    use voltex::scene::timeline::{frame_path, Timeline};
    let timeline: Timeline = spec.parse()?;
    let dir = a.out_dir.as_deref().expect("clap requires --out-dir with --animate");
    let mut scene = load_scene_with(&a.scene, &[time_override(timeline.start, format!("--animate {spec}"))?])?;
    // Every frame is a valid scene: the keys' cross-parameter checks hold at its time.
    for t in timeline.times() {
        scene.time = t;
        scene.validate().map_err(|e| anyhow::anyhow!("--animate {spec}: at time {t}: {e}"))?;
    }
    scene.time = timeline.start;
    if dir.exists() && !dir.is_dir() {
        bail!("--out-dir {}: is not a folder; name a folder for the frames", dir.display());
    }
    std::fs::create_dir_all(dir).with_context(|| format!("--out-dir {}: cannot create the folder", dir.display()))?;
    // Nothing is overwritten: an existing frame refuses the run before any work.
    let frames = timeline.frames();
    if let Some(k) = (0..frames).find(|&k| std::fs::symlink_metadata(frame_path(dir, k)).is_ok()) {
        bail!(
            "{}: exists, and --animate does not overwrite frames: remove the old frames (rm {}/frame_*.png) or \
             choose another --out-dir",
            frame_path(dir, k).display(),
            dir.display()
        );
    }
    voltex::fsio::check_output(&frame_path(dir, 0), "--out-dir", &["png"])?;
    let prep = Prepared::new(&scene)?;
    let ctx = context(a)?;
    let shaders = voltex::render::shader_compiler(Sources::from_env())?;
    out!("device: {}", ctx.info);
    out!(
        "animation: {frames} frames, t = {} .. {} s at {} fps; {:?} {:?}, {} samples, {}x{}",
        timeline.start,
        timeline.time(frames - 1),
        timeline.fps,
        scene.technique,
        scene.classification,
        scene.samples,
        scene.width(),
        scene.height()
    );
    let mut renderer = Renderer::new(&ctx, &shaders, &scene, &prep)?;
    let bar = indicatif::ProgressBar::new(frames);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} frames, ETA {eta} | {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut gpu = Vec::with_capacity(frames as usize);
    let result = (|| -> Result<()> {
        for (k, t) in timeline.times().enumerate() {
            scene.time = t;
            bar.set_message(format!("t = {t} s"));
            let f = renderer.render(&ctx, &scene)?;
            if let Some((x, y)) = f.image.first_non_finite() {
                bail!("frame {k} (t = {t} s) holds NaN or Inf at pixel ({x}, {y}): this is a bug, please report the scene");
            }
            let path = frame_path(dir, k as u64);
            if std::fs::symlink_metadata(&path).is_ok() {
                bail!("{}: appeared during the run; --animate does not overwrite frames", path.display());
            }
            f.image.save_png(&path, scene.background)?;
            let passes: Vec<String> = f.passes.iter().map(|p| format!("{} {:.3}", p.name, p.gpu_ms)).collect();
            bar.suspend(|| {
                out!("frame {k:05} t = {t} s: GPU {:.3} ms ({}) -> {}", f.gpu_ms(), passes.join(", "), path.display())
            });
            gpu.push(f.gpu_ms());
            bar.inc(1);
        }
        Ok(())
    })();
    bar.finish_and_clear();
    renderer.destroy(&ctx);
    result?;
    let (med, lo, hi) = stats(&mut gpu);
    out!(
        "animation: GPU per frame {med:.3} ms (median of {frames}, min {lo:.3}, max {hi:.3}); wrote {} .. {}",
        frame_path(dir, 0).display(),
        frame_path(dir, frames - 1).display()
    );
    if ctx.info.device_type == "CPU" {
        out!("note: on a CPU device (lavapipe) timestamps are CPU clock readings after a flush; treat them as approximate");
    }
    let m = ctx.messages();
    if m.errors() > 0 {
        bail!("{} Vulkan validation error(s) were reported (see above)", m.errors());
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match &cli.command {
        Command::Render(a) => render(a),
        Command::Check(a) => check(a),
        Command::Study(a) => study(a),
        Command::Effects => {
            print!("{}", effects::help_text());
            Ok(())
        }
        Command::Devices => voltex::vk::list_devices().map_err(Into::into).map(|devs| {
            for d in devs {
                out!("{d}");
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
