//! `voltex-demo`: the windowed demo. Thin: it resolves the scene like `voltex render` and
//! hands it to `voltex::demo::run`.

use clap::{Parser, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;
use voltex::demo::{self, controls};
use voltex::scene::file;
use voltex::vk::{DeviceChoice, Validation};

#[derive(Clone, Copy, ValueEnum)]
enum ValidationArg {
    /// Load the Khronos layer when it is installed.
    Auto,
    /// Require it; exit non-zero on any validation error.
    On,
    Off,
}

/// Explore a volume live: rotate, zoom, switch technique, classification and effects, change
/// samples, iso-value, light and TF, and watch the GPU time of each pass (timestamp queries,
/// rolling median of 30 frames) in the title bar and the terminal.
#[derive(Parser)]
#[command(name = "voltex-demo", version, after_help = controls::CONTROLS, after_long_help = format!("{}\n\n{}", controls::CONTROLS, voltex::scene::keys::help()))]
struct Cli {
    /// Scene file (TOML). Without one, the embedded default scene.
    scene: Option<PathBuf>,
    /// Override a scene key, as with `voltex render` (e.g. --set technique=iom). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Present N frames, then exit.
    #[arg(long, value_name = "N")]
    frames: Option<u64>,
    /// Save the last presented frame (read back from the swapchain) as a PNG at exit
    /// (with --frames), or when `s` is pressed otherwise.
    #[arg(long, value_name = "PNG")]
    screenshot: Option<PathBuf>,
    /// Press keys at given frames, e.g. --keys 10:2,20:3,30:c (scripted runs and tests).
    #[arg(long, value_name = "FRAME:KEY,...")]
    keys: Option<String>,
    /// Seconds between the live numbers printed to the terminal.
    #[arg(long, default_value_t = 2.0)]
    print_every: f64,
    /// Vulkan device: index or name substring from `voltex devices`.
    #[arg(long, env = "VOLTEX_DEVICE")]
    device: Option<String>,
    /// Frame-time budget while the view is dragged, ms: frames render smaller and with fewer
    /// samples to fit it, and at full quality again when the input stops.
    #[arg(long, default_value_t = 100.0, value_name = "MS")]
    interactive_ms: f64,
    /// Where the panel's `save scene` (and `p`) write the scene TOML; an edited TF goes
    /// beside it as a .tf file. Default: voltex-demo-scene.toml in the current folder.
    #[arg(long, value_name = "TOML")]
    save_scene: Option<PathBuf>,
    /// Open with the panel shown (`g` toggles it).
    #[arg(long)]
    panel: bool,
    /// Khronos validation layer.
    #[arg(long, value_enum, default_value = "auto")]
    validation: ValidationArg,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = (|| -> anyhow::Result<demo::Report> {
        let (scene, warnings) = match &cli.scene {
            Some(p) => file::load_with_warnings(p, &cli.set)?,
            None => file::default_with_warnings(&cli.set)?,
        };
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        // One message: a ScriptError's text includes its cause, which `{:#}` would repeat.
        let keys = controls::parse_script(cli.keys.as_deref().unwrap_or("")).map_err(anyhow::Error::msg)?;
        if !(cli.print_every.is_finite() && cli.print_every > 0.0) {
            anyhow::bail!("--print-every {}: must be a positive number of seconds", cli.print_every);
        }
        if !(cli.interactive_ms.is_finite() && cli.interactive_ms > 0.0) {
            anyhow::bail!("--interactive-ms {}: must be a positive number of milliseconds", cli.interactive_ms);
        }
        if cli.frames == Some(0) {
            anyhow::bail!("--frames 0: give at least 1 frame, or leave it out to run until closed");
        }
        Ok(demo::run(demo::Options {
            scene,
            validation: match cli.validation {
                ValidationArg::Auto => Validation::IfInstalled,
                ValidationArg::On => Validation::Required,
                ValidationArg::Off => Validation::Off,
            },
            device: cli.device.as_deref().map(DeviceChoice::parse).unwrap_or_default(),
            frames: cli.frames,
            screenshot: cli.screenshot.clone(),
            keys,
            print_every: Duration::from_secs_f64(cli.print_every),
            interactive_ms: cli.interactive_ms,
            save_scene: cli.save_scene.clone(),
            panel: cli.panel,
        })?)
    })();
    match result {
        Ok(r) => {
            println!(
                "voltex-demo: {} frames presented, {} renderer rebuilds, {} TF updates in place, validation: {} errors, {} warnings",
                r.frames, r.rebuilds, r.tf_updates, r.validation_errors, r.validation_warnings
            );
            if r.interactive_frames > 0 {
                let mut v = r.interactive_intervals.clone();
                v.sort_by(f64::total_cmp);
                let med = v.get(v.len() / 2).copied().unwrap_or(f64::NAN);
                println!(
                    "voltex-demo: {} interactive frames, median interval {med:.1} ms ({:.1} frames a second)",
                    r.interactive_frames,
                    1000.0 / med
                );
            }
            if r.non_finite_frames > 0 {
                eprintln!("voltex-demo: {} frames held NaN or infinite values", r.non_finite_frames);
                return ExitCode::FAILURE;
            }
            if r.validation_errors > 0 {
                return ExitCode::FAILURE;
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("voltex-demo: {e:#}");
            ExitCode::FAILURE
        }
    }
}
