//! Scene files: the embedded default, the shipped scenes, resolution and round trips,
//! overrides, and the errors a malformed scene gives (file, line, key, suggestion).

use std::path::Path;
use voltex::scene::file::{self, parse, to_toml};
use voltex::scene::{Classification, DatasetKind, Scene};

fn err(text: &str, overrides: &[&str]) -> String {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    parse(text, "s.toml", None, &o).unwrap_err().to_string()
}

#[test]
fn embedded_default_is_the_code_default() {
    assert_eq!(file::default_with(&[]).unwrap(), Scene::default());
}

#[test]
fn shipped_scenes_validate_and_round_trip_through_print_scene() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("toml") {
            continue;
        }
        let s = file::load(&p, &[]).unwrap_or_else(|e| panic!("{e}"));
        let printed = to_toml(&s);
        let again = parse(&printed, "printed", None, &[]).unwrap_or_else(|e| panic!("{}: {e}\n{printed}", p.display()));
        assert_eq!(again, s, "{} does not round-trip", p.display());
        n += 1;
    }
    assert!(n >= 5, "expected the shipped scenes, found {n}");
}

#[test]
fn print_scene_fills_every_default() {
    let printed = to_toml(&parse("[[effects]]\nkind = \"depth-cue\"\n", "s", None, &[]).unwrap());
    for key in ["technique", "samples", "precision", "[camera]", "yaw", "[light]", "shininess", "[accel]", "strength"] {
        assert!(printed.contains(key), "--print-scene lacks {key}:\n{printed}");
    }
}

#[test]
fn overrides_apply_to_nested_keys_and_effect_entries() {
    let text = "samples = 64\n[[effects]]\nkind = \"depth-cue\"\nstrength = 0.2\n";
    let o: Vec<String> =
        ["samples=512", "camera.yaw=-30", "classification=\"iso\"", "effects.0.strength=0.9", "dataset.kind=bucky"]
            .iter()
            .map(|s| s.to_string())
            .collect();
    let s = parse(text, "s", None, &o).unwrap();
    assert_eq!(s.samples, 512);
    assert_eq!(s.camera.yaw, -30.0);
    assert_eq!(s.classification, Classification::Iso);
    assert_eq!(s.dataset.kind, DatasetKind::Bucky);
    assert_eq!(s.effects[0].params["strength"].as_float(), Some(0.9));
}

#[test]
fn unknown_keys_name_the_line_and_suggest() {
    let e = err("technique = \"ios\"\nsamplse = 3\n", &[]);
    assert!(e.starts_with("s.toml:2:"), "{e}");
    assert!(e.contains("did you mean `samples`"), "{e}");
    let e = err("[camera]\nyaw = 1\nyow = 3\n", &[]);
    assert!(e.starts_with("s.toml:3:") && e.contains("`yaw`"), "{e}");
    let e = err("classification = \"isoo\"\n", &[]);
    assert!(e.starts_with("s.toml:1:") && e.contains("did you mean `iso`"), "{e}");
}

#[test]
fn wrong_types_and_ranges_name_the_line_and_key() {
    let e = err("samples = \"many\"\n", &[]);
    assert!(e.starts_with("s.toml:1:") && e.contains("expected u32"), "{e}");
    let e = err("tf = \"ramp\"\n\n[camera]\nzoom = -2\n", &[]);
    assert!(e.starts_with("s.toml:4: camera.zoom:"), "{e}");
    let e = err("iso = 7\n", &[]);
    assert!(e.starts_with("s.toml:1: iso:"), "{e}");
    let e = err("[viewport]\nwidth = 0\n", &[]);
    assert!(e.starts_with("s.toml:2: viewport.width"), "{e}");
}

#[test]
fn override_errors_name_the_override() {
    let e = err("", &["samples=0"]);
    assert!(e.starts_with("--set samples=0: samples:"), "{e}");
    let e = err("", &["camera.yow=1"]);
    assert!(e.contains("--set camera.yow=1") && e.contains("did you mean `yaw`"), "{e}");
    let e = err("", &["nokey"]);
    assert!(e.contains("not key=value"), "{e}");
    let e = err("", &["effects.3.strength=1"]);
    assert!(e.contains("effects"), "{e}");
}

#[test]
fn effect_errors_name_effect_parameter_and_line() {
    let e = err("[[effects]]\nkind = \"depth-que\"\n", &[]);
    assert!(e.contains("effects[0].kind") && e.contains("did you mean `depth-cue`"), "{e}");
    assert!(e.starts_with("s.toml:2:"), "{e}");
    let e = err("[[effects]]\nkind = \"depth-cue\"\nstrenght = 0.5\n", &[]);
    assert!(e.starts_with("s.toml:3:") && e.contains("did you mean `strength`"), "{e}");
    let e = err("[[effects]]\nkind = \"depth-cue\"\nstrength = 3\n", &[]);
    assert!(e.contains("outside [0, 1]"), "{e}");
    let e = err("[[effects]]\nkind = \"depth-cue\"\nstrength = \"x\"\n", &[]);
    assert!(e.contains("expected a number"), "{e}");
    let e = err("[[effects]]\nkind = \"depth-cue\"\n[[effects]]\nkind = \"depth-cue\"\n", &[]);
    assert!(e.contains("twice"), "{e}");
}

#[test]
fn technique_options_are_validated() {
    let s = parse("technique = \"oop\"\nprecision = \"rgba8\"\n", "s", None, &[]).unwrap();
    assert_eq!(s.effective_ert(), f64::INFINITY, "OOP cannot terminate rays early");
    let e = err("technique = \"iom\"\nprecision = \"rgba8\"\n", &[]);
    assert!(e.contains("IOM ping-pongs between float targets"), "{e}");
    assert!(err("technique = \"iom\"\n[iom]\nsteps = 0\n", &[]).starts_with("s.toml:3: iom.steps"));
    let e = err("classification = \"multi-iso\"\n", &[]);
    assert!(e.contains("isos") && e.contains("1 to 8"), "{e}");
    let e = err("[[isos]]\nvalue = 2\nfront = [1, 1, 1]\n", &[]);
    assert!(e.starts_with("s.toml:2: isos[0].value"), "{e}");
    let e = err("precision = \"rgba8\"\n", &[]);
    assert!(e.starts_with("s.toml:1: precision:") && e.contains("float32 inside the shader"), "{e}");
}

#[test]
fn missing_files_are_errors() {
    let e = file::load(Path::new("/nonexistent/scene.toml"), &[]).unwrap_err().to_string();
    assert!(e.contains("/nonexistent/scene.toml") && e.contains("cannot be read"), "{e}");
    let e = err("[dataset]\nkind = \"raw\"\npath = \"/nonexistent.raw\"\ndims = [2, 2, 2]\ntype = \"u8\"\n", &[]);
    assert!(e.starts_with("s.toml:3: dataset.path") && e.contains("/nonexistent.raw"), "{e}");
    let e = err("[dataset]\nkind = \"raw\"\npath = \"x.raw\"\n", &[]);
    assert!(e.contains("dataset.dims"), "{e}");
}

#[test]
fn relative_raw_paths_resolve_against_the_scene_folder() {
    let dir = std::env::temp_dir().join(format!("voltex-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("v.raw"), [0u8; 8]).unwrap();
    std::fs::write(
        dir.join("s.toml"),
        "[dataset]\nkind = \"raw\"\npath = \"v.raw\"\ndims = [2, 2, 2]\ntype = \"u8\"\n",
    )
    .unwrap();
    let s = file::load(&dir.join("s.toml"), &[]).unwrap();
    assert_eq!(s.dataset.path.unwrap(), dir.join("v.raw"));
    std::fs::write(
        dir.join("bad.toml"),
        "[dataset]\nkind = \"raw\"\npath = \"v.raw\"\ndims = [3, 3, 3]\ntype = \"u8\"\n",
    )
    .unwrap();
    let e = file::load(&dir.join("bad.toml"), &[]).unwrap_err().to_string();
    assert!(e.contains("bad.toml:3") && e.contains("27"), "{e}");
}

fn warned(text: &str, overrides: &[&str]) -> Vec<String> {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let (_, w) = file::parse_with_warnings(text, "s.toml", None, &o).unwrap_or_else(|e| panic!("{e}"));
    w.iter().map(|w| w.to_string()).collect()
}

/// A key that cannot change the frame under the scene's technique or classification gets one
/// warning naming it, where it was written and why; keys the user did not write get none.
#[test]
fn keys_with_no_effect_are_warned_about_once_where_written() {
    let w = warned("technique = \"ios\"\n[iom]\nsteps = 4\nquery_every = 2\n", &[]);
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(w[0].starts_with("s.toml:3: iom.steps has no effect: ") && w[0].contains("IOS"), "{w:?}");
    assert!(w[1].starts_with("s.toml:4: iom.query_every"), "{w:?}");
    // The thesis's examples of the issue: ERT for first-hit iso, leap_rule with leaping off,
    // lighting for iso.
    let w = warned("classification = \"iso\"\nlighting = false\n[accel]\nert = 0.5\nleap_rule = \"threshold\"\n", &[]);
    let keys: Vec<&str> = w.iter().map(|w| w.split(' ').nth(1).unwrap()).collect();
    assert_eq!(keys, ["lighting", "accel.ert", "accel.leap_rule"], "{w:?}");
    assert!(w[1].contains("first-hit") && w[2].contains("leaping is off"), "{w:?}");
    // A --set of a key the file also writes: one warning, naming the override.
    let w = warned("[iom]\nsteps = 4\n", &["iom.steps=8"]);
    assert_eq!(w, ["--set iom.steps=8: iom.steps has no effect: the [iom] options are for technique = \"iom\"; this scene is IOS"]);
    // Keys that matter, and defaults nobody wrote, give nothing.
    assert!(warned("technique = \"iom\"\n[iom]\nsteps = 4\n", &[]).is_empty());
    assert!(warned("classification = \"iso\"\niso = 0.3\n", &[]).is_empty());
    assert!(warned("", &["classification=iso"]).is_empty());
    // The embedded default writes lighting = true; switching it to iso warns about nothing the
    // user wrote.
    let (_, w) = file::default_with_warnings(&["classification=iso".to_string()]).unwrap();
    assert!(w.is_empty(), "{w:?}");
    let (_, w) =
        file::default_with_warnings(&["classification=iso".to_string(), "lighting=false".to_string()]).unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].to_string().starts_with("--set lighting=false: lighting has no effect"), "{w:?}");
}

/// The shipped scenes write no key that does nothing (they pass `voltex render --strict`).
#[test]
fn shipped_scenes_have_no_keys_without_effect() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenes");
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) == Some("toml") {
            let (_, w) = file::load_with_warnings(&p, &[]).unwrap_or_else(|e| panic!("{e}"));
            assert!(w.is_empty(), "{}: {w:?}", p.display());
        }
    }
}

const KEYED: &str = "[dataset]\nkind = \"sphere-dist\"\nsize = 16\ninvert = true\n\
    [[effects]]\nkind = \"hypertexture\"\nr_o = 0.5\n\
    [[effects.keys]]\ntime = 0.0\nr_o = 0.55\n\
    [[effects.keys]]\ntime = 2\nr_o = 0.35\nbias = 0.7\ninterpolation = \"smooth\"\n";

/// Keys (`[[effects.keys]]`, thesis Sect. 4.4.3) print back as the kinds hold them and parse
/// back equal; --set reaches them; their errors name the file's line and the key path.
#[test]
fn effect_keys_round_trip_and_their_errors_name_line_and_key() {
    let s = parse(KEYED, "s.toml", None, &[]).unwrap();
    assert_eq!(s.effects[0].keys.len(), 2);
    let printed = to_toml(&s);
    assert!(printed.contains("[[effects.keys]]") && printed.contains("interpolation = \"smooth\""), "{printed}");
    assert!(printed.contains("time = 2.0"), "times print as numbers of seconds: {printed}");
    assert_eq!(parse(&printed, "printed", None, &[]).unwrap(), s);
    let o = ["effects.0.keys.1.r_o=0.4".to_string()];
    assert_eq!(parse(KEYED, "s.toml", None, &o).unwrap().effects[0].keys[1].params["r_o"].as_float(), Some(0.4));
    // Line 14 is the second key's `bias`, line 8 the first key's header.
    let e = err(&KEYED.replace("bias = 0.7", "octaves = 3"), &[]);
    assert!(e.starts_with("s.toml:14: effects[0].keys[1].octaves:") && e.contains("selects code"), "{e}");
    let e = err(&KEYED.replace("bias = 0.7", "bias = 1.7"), &[]);
    assert!(e.starts_with("s.toml:14: effects[0].keys[1].bias:") && e.contains("outside"), "{e}");
    let e = err(&KEYED.replace("time = 2", "time = -1"), &[]);
    assert!(e.starts_with("s.toml:12: effects[0].keys[1].time:") && e.contains("strictly increasing"), "{e}");
    let e = err(&KEYED.replace("r_o = 0.55", "r_o = 0.65"), &[]);
    assert!(e.starts_with("s.toml:8: effects[0].keys[0]:") && e.contains("at keys[0] (time 0)"), "{e}");
    let e = err(&KEYED.replace("interpolation = \"smooth\"", "interpolation = \"smoth\""), &[]);
    assert!(e.contains("did you mean `smooth`"), "{e}");
    let e = err(KEYED, &["effects.0.keys.0.gain=2"]);
    assert!(e.starts_with("--set effects.0.keys.0.gain=2: effects[0].keys[0].gain:"), "{e}");
}
