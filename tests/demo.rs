//! The windowed demo under Xvfb (started with -displayfd, so it picks a free display): it
//! opens a window on lavapipe, presents a few dozen frames while switching techniques,
//! classification and effects, exits with 0 validation errors, and what it presented (read
//! back from the swapchain image) is not empty and equals what `voltex render` writes.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

/// An Xvfb server on a display it chose; killed when dropped.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Self {
        let mut child = Command::new("Xvfb")
            .args(["-displayfd", "1", "-screen", "0", "640x480x24", "-nolisten", "tcp"])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("the demo tests need Xvfb (`apt-get install xvfb`, or `make setup`): {e}"));
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).expect("Xvfb -displayfd");
        let n: u32 = line.trim().parse().unwrap_or_else(|_| panic!("Xvfb printed `{line}`, not a display number"));
        Xvfb { child, display: format!(":{n}") }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("voltex-demo-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn demo(x: &Xvfb, args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_voltex-demo"))
        .args(args)
        .env("DISPLAY", &x.display)
        .env_remove("WAYLAND_DISPLAY")
        .env("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()))
        .output()
        .expect("run voltex-demo");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.success(), text)
}

/// Run the `voltex` binary with `args` (the renders the demo's images are checked against).
fn voltex(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_voltex")).args(args).env("XDG_RUNTIME_DIR", "/tmp").output().expect("voltex")
}

fn rgb(path: &Path) -> (u32, u32, Vec<u8>) {
    let img = image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8();
    (img.width(), img.height(), img.into_raw())
}

const SMALL: [&str; 6] = ["--set", "viewport.width=96", "--set", "viewport.height=96", "--set", "samples=64"];

#[test]
fn demo_presents_while_switching_techniques_with_no_validation_errors() {
    let x = Xvfb::start();
    let shot = tmp("switching.png");
    let s = shot.to_str().unwrap();
    // IOS -> OOP -> IOM -> pre -> IOS pre -> depth cue -> iso -> a light change, 40 frames;
    // then print the scene, which `voltex render` must reproduce.
    let keys = "5:2,10:3,15:c,20:1,25:e,30:c,33:ArrowLeft,35:],39:p";
    let mut args = vec!["--frames", "40", "--keys", keys, "--screenshot", s, "--validation", "on"];
    args.extend(SMALL);
    let (ok, text) = demo(&x, &args);
    assert!(ok, "voltex-demo failed:\n{text}");
    assert!(text.contains("40 frames presented"), "{text}");
    assert!(text.contains("validation: 0 errors"), "{text}");
    for what in ["technique Oop", "technique Iom", "classification Pre", "effect depth-cue", "classification Iso"] {
        assert!(text.contains(what), "the demo never said `{what}`:\n{text}");
    }
    // The live numbers: per-pass GPU times, rolling medians.
    assert!(text.contains("ms GPU (median of"), "{text}");
    let (w, h, px) = rgb(&shot);
    assert_eq!((w, h), (96, 96), "the swapchain matches the window, which matches the viewport");
    let lit = px.chunks_exact(3).filter(|p| p.iter().any(|&c| c > 8)).count();
    let frac = lit as f64 / (w * h) as f64;
    assert!(frac > 0.01, "the presented image is (nearly) empty: {:.1}% of pixels lit", 100.0 * frac);
    // The printed scene reproduces the presented frame with `voltex render`.
    let start = text.find("# the current scene").expect("`p` printed the scene");
    let toml = &text[start..start + text[start..].find("# end of scene").expect("end marker")];
    let scene = tmp("printed.toml");
    std::fs::write(&scene, toml).unwrap();
    let png = tmp("printed.png");
    let out = voltex(&["render", scene.to_str().unwrap(), "-o", png.to_str().unwrap(), "--validation", "on"]);
    assert!(out.status.success(), "{}\n{toml}", String::from_utf8_lossy(&out.stderr));
    assert_same_8bit("printed scene", &(w, h, px), &rgb(&png));
}

/// Presented (the driver's float-to-UNORM blit) vs written by `voltex render` (rounded on the
/// CPU): both round to nearest, so they may differ by one step where a value sits on a half.
fn assert_same_8bit(what: &str, a: &(u32, u32, Vec<u8>), b: &(u32, u32, Vec<u8>)) {
    assert_eq!((a.0, a.1), (b.0, b.1), "{what}: sizes differ");
    let diffs: Vec<u8> = a.2.iter().zip(&b.2).map(|(p, q)| p.abs_diff(*q)).collect();
    let max = diffs.iter().copied().max().unwrap();
    let off = diffs.iter().filter(|d| **d > 0).count() as f64 / diffs.len() as f64;
    assert!(max <= 1 && off < 0.05, "{what}: presented vs rendered: max diff {max}, {:.1}% differ", 100.0 * off);
}

#[test]
fn presented_image_equals_voltex_render() {
    let x = Xvfb::start();
    for technique in ["ios", "iom", "oop"] {
        let shot = tmp(&format!("{technique}-demo.png"));
        let png = tmp(&format!("{technique}-render.png"));
        let set = format!("technique={technique}");
        let mut args = vec!["--frames", "3", "--screenshot", shot.to_str().unwrap(), "--validation", "on"];
        args.extend(SMALL);
        args.extend(["--set", &set]);
        let (ok, text) = demo(&x, &args);
        assert!(ok, "{technique}: voltex-demo failed:\n{text}");
        let mut rargs = vec!["render", "-o", png.to_str().unwrap(), "--validation", "on"];
        rargs.extend(SMALL);
        rargs.extend(["--set", &set]);
        let out = voltex(&rargs);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert_same_8bit(technique, &rgb(&shot), &rgb(&png));
    }
}

/// The scene `p` printed in a demo run's output.
fn printed_scene(text: &str) -> &str {
    let start = text.find("# the current scene").expect("`p` printed the scene");
    &text[start..start + text[start..].find("# end of scene").expect("end marker")]
}

/// A keyed scene plays its time on the demo's clock (thesis Sect. 4.4): paused at frame 0 and
/// stepped three frames of 1/30 s, it presents the scene at t = 0.1, which `voltex render`
/// reproduces from the printed scene; left playing, the time moves on with the wall clock.
#[test]
fn the_demo_plays_pauses_and_steps_an_animated_scene() {
    let x = Xvfb::start();
    let explosion = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/scenes/sphere-dist-explosion.toml");
    let small = ["--set", "viewport.width=64", "--set", "viewport.height=64", "--set", "dataset.size=32"];
    let shot = tmp("stepped.png");
    let mut args = vec![explosion, "--frames", "6", "--keys", "0:k,2:f,3:f,4:f,5:p", "--validation", "on"];
    args.extend(["--screenshot", shot.to_str().unwrap()]);
    args.extend(small);
    let (ok, text) = demo(&x, &args);
    assert!(ok, "voltex-demo failed:\n{text}");
    assert!(text.contains("scene time 0 s (paused)") && text.contains("stepped 1/30 s"), "{text}");
    let toml = printed_scene(&text);
    let printed: voltex::scene::Scene = voltex::scene::file::parse(toml, "printed", None, &[]).unwrap();
    assert!((printed.time - 0.1).abs() < 1e-12, "three steps of 1/30 s from 0: t = {}", printed.time);
    assert_eq!(printed.effects[0].keys.len(), 3, "the keys print with the scene");
    let scene = tmp("stepped.toml");
    std::fs::write(&scene, toml).unwrap();
    let png = tmp("stepped-render.png");
    let out = voltex(&["render", scene.to_str().unwrap(), "-o", png.to_str().unwrap(), "--validation", "on"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_same_8bit("stepped explosion", &rgb(&shot), &rgb(&png));
    // Playing: the printed time is past the start, and the title's line says so.
    let mut args = vec![explosion, "--frames", "4", "--keys", "3:p", "--validation", "on"];
    args.extend(small);
    let (ok, text) = demo(&x, &args);
    assert!(ok, "voltex-demo failed:\n{text}");
    let t = voltex::scene::file::parse(printed_scene(&text), "printed", None, &[]).unwrap().time;
    assert!(t > 0.0, "the scene time did not advance while playing: {t}\n{text}");
    assert!(text.contains("effects hypertexture, t "), "the live line shows the scene time:\n{text}");
}

#[test]
fn bad_arguments_fail_with_one_clear_message() {
    let run = |args: &[&str], env_display: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_voltex-demo"));
        c.args(args).env_remove("WAYLAND_DISPLAY");
        if !env_display {
            c.env_remove("DISPLAY");
        }
        let out = c.output().unwrap();
        let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
        (out.status.success(), text(&out.stdout), text(&out.stderr))
    };
    let (ok, _, err) = run(&["--keys", "5c"], true);
    assert!(!ok && err.contains("FRAME:KEY"), "{err}");
    let (ok, _, err) = run(&["--set", "samples=0"], true);
    assert!(!ok && err.contains("samples"), "{err}");
    let (ok, _, err) = run(&["--frames", "2"], false);
    assert!(!ok && err.contains("DISPLAY") && !err.contains("panicked"), "{err}");
    // --help needs no display: it succeeds, prints the usage and the controls, and no error.
    let (ok, out, err) = run(&["--help"], false);
    assert!(ok, "--help without a display failed:\n{err}");
    assert!(err.is_empty(), "--help wrote to stderr:\n{err}");
    assert!(out.contains("Usage") && out.contains("technique: IOS / OOP / IOM"), "--help printed:\n{out}");
}

#[test]
fn help_lists_the_controls() {
    let out = Command::new(env!("CARGO_BIN_EXE_voltex-demo")).arg("--help").output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    for k in ["left drag", "technique: IOS / OOP / IOM", "print the current scene as TOML", "--frames", "--screenshot"]
    {
        assert!(text.contains(k), "--help lacks `{k}`:\n{text}");
    }
    // The README documents the same controls, line for line.
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    for line in voltex::demo::controls::CONTROLS.lines() {
        assert!(readme.contains(line.trim()), "README.md lacks the control `{}`", line.trim());
    }
}

/// A scripted session with the panel (issue #22): the panel opens, a TF point is moved (the
/// TF's tables re-uploaded in place, no new renderer), the technique and an effect
/// parameter change through the panel's own calls, the view is dragged (interactive quality,
/// then full quality once released), the specular exponent changes (a new renderer, the
/// prepared volume kept), the scene is saved and the panel hidden; validation on,
/// 0 errors. The saved scene (with its edited TF beside it) renders with `voltex render` to
/// the same image as the demo's last, full-quality frame, and the edited TF is in it: the
/// same scene with the preset TF renders differently.
#[test]
fn a_scripted_panel_session_saves_a_scene_voltex_render_reproduces() {
    let x = Xvfb::start();
    let shot = tmp("panel-session.png");
    let saved = tmp("panel-session.toml");
    let panel_shot = tmp("panel-open.png");
    let keys = [
        "1:g",
        "2:tf-move=2/0.3/0.9",
        "4:set=technique/oop",
        "6:e",
        "8:param=0/strength/0.25",
        "10:drag=40/0",
        "11:drag=40/0",
        "12:drag=40/0",
        "13:s",
        "14:release",
        "16:set=light.shininess/30",
        "17:save-scene",
        "18:g",
    ]
    .join(",");
    let size = ["--set", "viewport.width=160", "--set", "viewport.height=160", "--set", "samples=64"];
    let mut args = vec!["--frames", "22", "--keys", &keys, "--validation", "on", "--interactive-ms", "1"];
    args.extend(["--screenshot", shot.to_str().unwrap(), "--save-scene", saved.to_str().unwrap()]);
    args.extend(size);
    let dir = shot.parent().unwrap().to_path_buf();
    let (ok, text) = demo_in(&x, &args, &dir);
    assert!(ok, "voltex-demo failed:\n{text}");
    assert!(text.contains("22 frames presented") && text.contains("validation: 0 errors"), "{text}");
    for what in [
        "panel shown",
        "tf-move=2/0.3/0.9",
        "technique oop",
        "effect depth-cue",
        "depth-cue.strength 0/strength/0.25",
        "light.shininess 30",
        "panel hidden",
    ] {
        assert!(text.contains(what), "the demo never said `{what}`:\n{text}");
    }
    // The TF edit re-uploaded the tables: 1 TF update in place, and the rebuilds are the
    // technique, the effect (its parameter is a uniform: no rebuild) and the specular
    // exponent (a whole one is compiled into the pipelines).
    assert!(text.contains("3 renderer rebuilds, 1 TF updates in place"), "{text}");
    // The drag switched to an interactive level (a 1 ms budget: the coarsest) and back.
    assert!(text.contains("quality: interactive level"), "{text}");
    let back = text.find("quality: full").expect("back to full quality after the release");
    assert!(back > text.find("quality: interactive level").unwrap(), "{text}");
    // The screenshot taken while dragging (frame 13, `s`) with the panel open is in the
    // folder the demo ran in; it shows the panel.
    let dragged = dir.join("voltex-demo-0.png");
    assert!(text.contains("interactive level"), "{text}");
    std::fs::rename(&dragged, &panel_shot).unwrap();
    let (_, _, px) = rgb(&panel_shot);
    // egui's window fill is a neutral dark grey; the scene's background is black and the
    // volume coloured: most of the top-left corner is the panel.
    let (w, _, _) = rgb(&panel_shot);
    let corner: Vec<&[u8]> =
        (0..100).flat_map(|y| (0..100).map(move |x| (y * w + x) as usize * 3)).map(|i| &px[i..i + 3]).collect();
    let grey = corner.iter().filter(|p| p[0] == p[1] && p[1] == p[2] && (15..=80).contains(&p[0])).count();
    assert!(grey * 10 > corner.len() * 4, "the panel is not in the screenshot: {grey} of {} grey", corner.len());
    // The saved scene names the edited TF beside it, and reproduces the last frame.
    let toml = std::fs::read_to_string(&saved).unwrap();
    assert!(toml.contains("panel-session.tf"), "{toml}");
    assert!(toml.contains("technique = \"oop\"") && toml.contains("strength = 0.25"), "{toml}");
    let png = tmp("panel-session-render.png");
    let out = voltex(&["render", saved.to_str().unwrap(), "-o", png.to_str().unwrap(), "--validation", "on"]);
    assert!(out.status.success(), "{}\n{toml}", String::from_utf8_lossy(&out.stderr));
    let demo_img = rgb(&shot);
    assert_same_8bit("saved scene", &demo_img, &rgb(&png));
    // Without the edit (the preset the scene started from) the image differs: the saved TF
    // carries the edit.
    let preset = tmp("panel-session-preset.png");
    let out = voltex(&["render", saved.to_str().unwrap(), "-o", preset.to_str().unwrap(), "--set", "tf=hydrogen"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let other = rgb(&preset);
    let differ = demo_img.2.iter().zip(&other.2).filter(|(a, b)| a.abs_diff(**b) > 2).count();
    assert!(differ > 100, "the TF edit changed nothing visible ({differ} channel values differ)");
}

/// `demo` in folder `dir` (where `s` writes its screenshots).
fn demo_in(x: &Xvfb, args: &[&str], dir: &Path) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_voltex-demo"))
        .args(args)
        .current_dir(dir)
        .env("DISPLAY", &x.display)
        .env_remove("WAYLAND_DISPLAY")
        .env("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()))
        .output()
        .expect("run voltex-demo");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    (out.status.success(), text)
}

/// The TF editor under the mouse, through egui's own hit-testing: a left drag that starts on
/// empty space of the canvas adds a point and carries it to where the button is let go
/// (`ui-mouse` events into the panel's input, at the canvas the panel reports); the TF's
/// tables are updated in place, the saved `.tf` holds the point there, validation on.
#[test]
fn a_mouse_drag_on_the_tf_canvas_adds_and_carries_a_point() {
    let x = Xvfb::start();
    let size = ["--set", "viewport.width=320", "--set", "viewport.height=320", "--set", "samples=64"];
    let mut args = vec!["--panel", "--frames", "4", "--validation", "off"];
    args.extend(size);
    let (ok, text) = demo(&x, &args);
    assert!(ok, "{text}");
    // egui sizes the window over its first frames: the last position printed holds.
    let line = text.lines().rfind(|l| l.contains("] panel: TF editor canvas at ")).expect("the canvas line");
    let nums: Vec<f64> = line
        .split("canvas at ")
        .nth(1)
        .unwrap_or("")
        .trim_end_matches(" (points)")
        .split([',', ' '])
        .filter_map(|t| t.parse().ok())
        .collect();
    let [x0, y0, x1, y1] = nums[..] else { panic!("{line}") };
    // From the centre (s 0.5, alpha 0.5: empty for hydrogen's TF, between its points at 0.3
    // and 0.55, which a dragged point does not pass) up and left.
    let (sx, sy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (ex, ey) = (x0 + 0.45 * (x1 - x0), y1 - 0.8 * (y1 - y0));
    let keys = format!(
        "3:ui-mouse={sx}/{sy}/move,4:ui-mouse={sx}/{sy}/press,5:ui-mouse={}/{}/move,6:ui-mouse={ex}/{ey}/move,7:ui-mouse={ex}/{ey}/release,8:save-tf",
        0.5 * (sx + ex),
        0.5 * (sy + ey)
    );
    let saved = tmp("mouse.toml");
    let mut args = vec!["--panel", "--frames", "10", "--keys", &keys, "--validation", "on"];
    args.extend(["--save-scene", saved.to_str().unwrap()]);
    args.extend(size);
    let (ok, text) = demo(&x, &args);
    assert!(ok, "voltex-demo failed:\n{text}");
    assert!(text.contains("validation: 0 errors") && text.contains("0 renderer rebuilds"), "{text}");
    assert!(text.contains("TF edited: 7 points"), "hydrogen's 6 points and the new one:\n{text}");
    assert!(!text.contains(" 0 TF updates in place"), "{text}");
    let tf = std::fs::read_to_string(saved.with_extension("tf")).unwrap();
    let points = voltex::classify::tf::parse_points("saved", &tf).unwrap();
    assert!(
        points.iter().any(|(s, c)| (s - 0.45).abs() < 0.02 && (c[3] - 0.8).abs() < 0.02),
        "no point near (0.45, 0.8) where the drag ended:\n{tf}"
    );
}
