//! The `voltex` binary end to end: renders write a non-empty PNG, --help documents the
//! options, bad input exits non-zero with one clear message.

use std::process::Command;

fn voltex() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_voltex"));
    c.env("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()));
    c
}

fn out_dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("voltex-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn render_writes_a_png_showing_the_volume() {
    let png = out_dir().join("default.png");
    let out = voltex()
        .args(["render", "--validation", "on", "--set", "viewport.width=64", "--set", "viewport.height=64"])
        .args(["--set", "samples=64", "--compare", "-o"])
        .arg(&png)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "stdout:\n{stdout}\nstderr:\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("pass raycast: GPU"), "per-pass GPU time is printed: {stdout}");
    assert!(stdout.contains("reference (f64 CPU"), "{stdout}");
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 64));
    let lit = img.pixels().filter(|p| p.0.iter().any(|&c| c > 8)).count();
    assert!(lit > 64 * 64 / 20, "only {lit} visible pixels: the PNG does not show the volume");
}

#[test]
fn render_iso_perspective() {
    let png = out_dir().join("iso.png");
    let out = voltex()
        .arg("render")
        .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenes/bucky-iso.toml"))
        .args(["--set", "viewport.width=64", "--set", "viewport.height=48", "--validation", "on", "-o"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The PNG against the f64 reference of the same scene, composited the same way. An
    // iso-surface may flip a few silhouette pixels entirely (a sample within float32 rounding
    // of the iso-value), so: at most 1% of the covered pixels more than 2/255 off, RMSE over the
    // covered pixels at most 0.01 (as tests/common's ISO_TOL).
    let set = ["viewport.width=64".to_string(), "viewport.height=48".to_string()];
    let scene = voltex::scene::file::load(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes/bucky-iso.toml").as_path(),
        &set,
    )
    .unwrap();
    assert_eq!(scene.camera.projection, voltex::scene::Projection::Perspective);
    let prep = voltex::scene::Prepared::new(&scene).unwrap();
    let r = voltex::reference::render(&scene, &prep);
    let reference = voltex::frame::RgbaImage::from_f64(r.width, r.height, &r.rgba).to_rgb8(scene.background);
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 48));
    let bg = scene.background.map(|c| (c * 255.0).round() as u8);
    let (mut covered, mut over, mut sq) = (0usize, 0usize, 0.0f64);
    for (a, b) in img.as_raw().chunks_exact(3).zip(reference.chunks_exact(3)) {
        if a == bg && b == bg {
            continue;
        }
        covered += 1;
        let d: Vec<f64> = (0..3).map(|c| (a[c] as f64 - b[c] as f64).abs() / 255.0).collect();
        sq += d.iter().map(|x| x * x).sum::<f64>();
        over += d.iter().any(|x| *x > 2.0 / 255.0) as usize;
    }
    let rmse = (sq / (3.0 * covered.max(1) as f64)).sqrt();
    let pct = 100.0 * over as f64 / covered.max(1) as f64;
    eprintln!("iso perspective PNG vs reference: {covered} covered pixels, RMSE {rmse:.5}, {pct:.2}% over 2/255");
    assert!(covered > 64 * 48 / 20, "only {covered} pixels show the volume");
    assert!(
        rmse <= 0.01 && pct <= 1.0,
        "the PNG differs from the reference: RMSE {rmse:.5}, {pct:.2}% of {covered} covered pixels over 2/255"
    );
}

#[test]
fn help_documents_every_option_and_scene_key() {
    let out = voltex().args(["render", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&out.stdout);
    for opt in [
        "--set",
        "--output",
        "--print-scene",
        "--frames",
        "--compare",
        "--reference-out",
        "--device",
        "--validation",
        "--time",
        "--animate",
        "--out-dir",
        "[[effects[].keys]]",
        "effects[].keys[].interpolation",
        "effects[].keys[].<parameter>",
        "technique",
        "classification",
        "samples",
        "precision",
        "[dataset]",
        "[camera]",
        "[light]",
        "[accel]",
        "[[effects]]",
        "[viewport]",
    ] {
        assert!(help.contains(opt), "--help lacks {opt}:\n{help}");
    }
}

/// Key paths of a TOML document: tables and leaves, `isos[].value` inside arrays of tables.
fn toml_keys(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        out.push(key.clone());
        match v {
            toml::Value::Table(sub) => toml_keys(sub, &key, out),
            toml::Value::Array(a) => {
                a.iter().filter_map(|e| e.as_table()).for_each(|e| toml_keys(e, &format!("{key}[]"), out))
            }
            _ => {}
        }
    }
}

/// Every key --print-scene prints, for scenes that between them set every optional key
/// (dataset.distance, window, steps options, raw options, multi-iso surfaces, an effect), is
/// listed in render --help.
#[test]
fn help_lists_every_key_print_scene_prints() {
    let help = String::from_utf8_lossy(&voltex().args(["render", "--help"]).output().unwrap().stdout).into_owned();
    let raw = out_dir().join("keys.raw");
    std::fs::write(&raw, [0u8; 8]).unwrap();
    let scenes = [
        String::new(),
        "[dataset]\nkind = \"steps\"\ndims = [8, 8, 8]\nlevels = 3\ntype = \"f32\"\noffset = 1.0\nscale = 2.0\n\
         window = [1.0, 5.0]\ninvert = true\ndistance = { threshold = 0.5, range = 8.0 }\n"
            .to_string(),
        format!("[dataset]\nkind = \"raw\"\npath = {:?}\ndims = [2, 2, 2]\ntype = \"u8\"\n", raw.to_str().unwrap()),
        "classification = \"multi-iso\"\n[[isos]]\nvalue = 0.4\nfront = [1, 0, 0]\nback = [0, 0, 1]\nopacity = 0.5\n\
         [[effects]]\nkind = \"depth-cue\"\n"
            .to_string(),
        "[[effects]]\nkind = \"depth-cue\"\n[[effects.keys]]\ntime = 1\nstrength = 0.2\n".to_string(),
    ];
    let mut seen = Vec::new();
    for (i, text) in scenes.iter().enumerate() {
        let p = out_dir().join(format!("keys-{i}.toml"));
        std::fs::write(&p, text).unwrap();
        let out = voltex().args(["render", "--print-scene"]).arg(&p).output().unwrap();
        assert!(out.status.success(), "{text}: {}", String::from_utf8_lossy(&out.stderr));
        let printed: toml::Table = String::from_utf8_lossy(&out.stdout).parse().unwrap();
        toml_keys(&printed, "", &mut seen);
    }
    for must in [
        "dataset.distance.threshold",
        "dataset.path",
        "isos[].back",
        "effects[].strength",
        "dataset.offset",
        "effects[].keys[].strength",
    ] {
        assert!(seen.iter().any(|k| k == must), "the scenes print no {must}: {seen:?}");
    }
    for k in &seen {
        // A key's parameter values are one entry, `effects[].keys[].<parameter>`.
        let keyed = k.starts_with("effects[].keys[].") && !k.ends_with("].time") && !k.ends_with("].interpolation");
        let listed = help.contains(&format!("  {k} "))
            || help.contains(&format!("[{k}]"))
            || (keyed && help.contains(voltex::scene::keys::KEYED_PARAMETER));
        assert!(listed, "render --help does not list `{k}`, which --print-scene prints:\n{help}");
    }
}

#[test]
fn check_reports_variants_resources_and_passes() {
    let out = voltex()
        .args(["check", concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenes/hydrogen-depth-cue.toml")])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "valid",
        "glsl/ios.frag",
        "-DEFFECTS=depth-cue",
        "volume",
        "R16G16B16A16_UNORM",
        "transfer function",
        "effect params",
        "passes: raycast",
        "strength=0.7",
    ] {
        assert!(s.contains(needle), "check output lacks {needle}:\n{s}");
    }
}

/// Pre-integrated scenes: what the table size costs for the TF, and a size that keeps it
/// under 2/255 where one does (a sharp TF), nothing more for a smooth one.
#[test]
fn check_says_what_the_pre_integration_table_size_costs() {
    let run = |tf: &str| {
        let out =
            voltex().args(["check", "--set", "classification=pre", "--set", &format!("tf={tf}")]).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    let sharp = run("spiky");
    assert!(sharp.contains("pre-integration table 256 x 256: bilinear lookups up to"), "{sharp}");
    assert!(sharp.contains("preint_size = ") || sharp.contains("no table up to 1024"), "{sharp}");
    let smooth = run("ramp");
    assert!(smooth.contains("pre-integration table 256 x 256") && !smooth.contains("preint_size = "), "{smooth}");
}

#[test]
fn print_scene_output_renders_the_same_scene() {
    let out = voltex().args(["render", "--print-scene", "--set", "samples=77"]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let s = voltex::scene::file::parse(&text, "printed", None, &[]).unwrap();
    assert_eq!(s.samples, 77);
    let default = voltex::scene::Scene { samples: 77, ..Default::default() };
    assert_eq!(s, default);
}

fn fails_with(args: &[&str], needle: &str) {
    let out = voltex().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(err.contains(needle), "{args:?}: stderr lacks `{needle}`:\n{err}");
    assert!(!err.contains("panicked"), "{args:?} panicked:\n{err}");
}

#[test]
fn bad_input_gives_one_clear_error() {
    let raw = out_dir().join("small.raw");
    std::fs::write(&raw, [0u8; 10]).unwrap();
    let raw = raw.to_str().unwrap();
    let raw_scene = out_dir().join("raw.toml");
    std::fs::write(
        &raw_scene,
        format!("[dataset]\nkind = \"raw\"\npath = \"{raw}\"\ndims = [4, 4, 4]\ntype = \"u8\"\n"),
    )
    .unwrap();
    fails_with(&["render", raw_scene.to_str().unwrap()], "raw.toml:3: dataset.path");
    fails_with(&["check", raw_scene.to_str().unwrap()], "64");
    fails_with(&["render", "/nonexistent/scene.toml"], "/nonexistent/scene.toml");
    fails_with(&["render", "--set", "samples=0"], "samples");
    fails_with(&["render", "--set", "iso=1.5"], "iso");
    fails_with(&["render", "--set", "tf=no-such-tf", "--set", "viewport.width=8"], "no-such-tf");
    fails_with(&["render", "--device", "no-such-gpu", "--set", "viewport.width=8"], "no-such-gpu");
    fails_with(&["check", "--set", "samplse=3"], "did you mean `samples`");
}

#[test]
fn study_runs_the_quick_sweep_end_to_end() {
    let out = out_dir().join("quick-study");
    let o = voltex()
        .args(["study", concat!(env!("CARGO_MANIFEST_DIR"), "/assets/studies/quick.toml"), "--force", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["results.csv", "results.json", "report.md", "error-vs-time.png", "time-vs-samples.png", "diff-000.png"] {
        assert!(std::fs::metadata(out.join(f)).map(|m| m.len() > 0).unwrap_or(false), "{f} missing");
    }
    fails_with(&["study", "/nonexistent/study.toml"], "/nonexistent/study.toml");
}

/// A key with no effect is one warning on stderr (and the command still succeeds); with
/// --strict it is an error naming the key.
#[test]
fn keys_with_no_effect_warn_and_strict_refuses_them() {
    let png = out_dir().join("warn.png");
    let small = ["--set", "viewport.width=8", "--set", "viewport.height=8", "--set", "samples=8"];
    for cmd in ["check", "render"] {
        let mut c = voltex();
        c.args([cmd, "--set", "iom.steps=4"]);
        if cmd == "render" {
            c.args(small).args(["--validation", "on", "-o"]).arg(&png);
        }
        let out = c.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{cmd}: {err}");
        let warnings: Vec<&str> = err.lines().filter(|l| l.starts_with("warning:")).collect();
        assert_eq!(warnings.len(), 1, "{cmd}: {err}");
        assert!(warnings[0].contains("iom.steps has no effect") && warnings[0].contains("IOS"), "{cmd}: {err}");
        fails_with(&[cmd, "--strict", "--set", "iom.steps=4"], "iom.steps has no effect");
    }
    // Without such keys --strict changes nothing.
    let out = voltex().args(["check", "--strict", "--set", "technique=iom", "--set", "iom.steps=4"]).output().unwrap();
    assert!(out.status.success() && out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn devices_lists_at_least_one() {
    let out = voltex().arg("devices").output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("Vulkan 1."));
}
