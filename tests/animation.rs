//! Animation (thesis Sect. 4.4): key-framed effect parameters reach the GPU uniforms and the
//! f64 twin as the same interpolated values; a renderer built once renders every frame as a
//! fresh one would, distance leaping included; `voltex render --animate` writes one PNG per
//! frame time, each the PNG `voltex render --time` writes for that time, and never
//! overwrites a frame.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use voltex::render::Renderer;
use voltex::scene::effects::{self, keyframes::Interpolation};
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};

/// A 32^3 SphereDist fireball whose soft region r_o expands from 0.57 (t = 0) to 0.45
/// (t = 1, reached by smoothstep) while bias rises from 0.5 to 0.7, the noise moving.
fn text(technique: &str, extra: &str) -> String {
    format!(
        "technique = \"{technique}\"\nclassification = \"post\"\nsamples = 96\ntf = \"fire\"\n{extra}\n\
         [dataset]\nkind = \"sphere-dist\"\nsize = 32\ninvert = true\n\
         [viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 30\npitch = 20\n\
         [[effects]]\nkind = \"hypertexture\"\ndmf = \"fireball\"\nr_i = 0.59\nfrequency = 6.0\n\
         velocity = [0.4, 0.9, 0.0]\n\
         [[effects.keys]]\ntime = 0.0\nr_o = 0.57\nbias = 0.5\n\
         [[effects.keys]]\ntime = 1.0\ninterpolation = \"smooth\"\nr_o = 0.45\nbias = 0.7\n"
    )
}

fn scene(technique: &str, extra: &str, time: f64) -> Scene {
    let mut s = parse(&text(technique, extra), "animation test", None, &[]).unwrap_or_else(|e| panic!("{e}"));
    s.time = time;
    s.validate().unwrap_or_else(|e| panic!("{e}"));
    s
}

/// GPU against twin, as tests/hypertexture.rs (measured there: RMSE 8e-5, max 0.009 on
/// lavapipe); it fails a twin a tenth of a second off (`the_twin_at_another_time_fails`).
const TOL: Tolerance = Tolerance { rmse: 1e-3, max_abs: 0.03, pct_over: 0.5 };

/// The scene with its keys replaced by the values they give at its time: what the keyed
/// scene must render exactly like.
fn unkeyed(s: &Scene) -> Scene {
    let mut fixed = s.clone();
    let values = effects::active(s).remove(0).values;
    let spec = &mut fixed.effects[0];
    spec.keys.clear();
    for (name, v) in &values.0 {
        if let Some(t) = v.to_toml() {
            spec.params.insert(name.to_string(), t);
        }
    }
    fixed.validate().unwrap();
    fixed
}

#[test]
fn between_keys_the_gpu_and_the_twin_get_the_interpolated_values() {
    let t = 0.6;
    let s = scene("ios", "", t);
    // Smoothstep at 0.6 of the way from key 0 to key 1.
    let w = Interpolation::Smooth.weight(0.6);
    assert!((w - (3.0 * 0.36 - 2.0 * 0.216)).abs() < 1e-15);
    let v = &effects::active(&s)[0].values;
    assert!((v.float("r_o") - (0.57 * (1.0 - w) + 0.45 * w)).abs() < 1e-15, "r_o = {}", v.float("r_o"));
    assert!((v.float("bias") - (0.5 * (1.0 - w) + 0.7 * w)).abs() < 1e-15, "bias = {}", v.float("bias"));
    assert_eq!(v.float("r_i"), 0.59, "an unkeyed parameter keeps its value");
    with_gpu(|ctx, sh| {
        check_against_reference(ctx, sh, &s, TOL, 0.05);
        // The keyed scene renders exactly as the scene written with those values does, on the
        // GPU and in the reference: the uniforms and the twin got the interpolated values.
        let fixed = unkeyed(&s);
        let (p, pf) = (Prepared::new(&s).unwrap(), Prepared::new(&fixed).unwrap());
        let (g, gf) = (gpu_render(ctx, sh, &s, &p), gpu_render(ctx, sh, &fixed, &pf));
        assert_eq!(g.image.error(&gf.image, VISIBLE).max_abs, 0.0, "GPU: keyed vs written values");
        assert_eq!(reference(&s, &p).error(&reference(&fixed, &pf), VISIBLE).max_abs, 0.0, "twin: keyed vs written");
    });
}

/// The comparison sees the keys: the twin a tenth of a second later (r_o and bias elsewhere
/// on their way, the noise moved) fails the tolerance the right time passes.
#[test]
fn the_twin_at_another_time_fails() {
    with_gpu(|ctx, sh| {
        let s = scene("ios", "", 0.6);
        let p = Prepared::new(&s).unwrap();
        let gpu = gpu_render(ctx, sh, &s, &p);
        let later = scene("ios", "", 0.7);
        let err = gpu.image.error(&reference(&later, &Prepared::new(&later).unwrap()), VISIBLE);
        assert!(TOL.violations(&err).is_some(), "t = 0.7's twin passed for t = 0.6: {err}");
        let ok = gpu.image.error(&reference(&s, &p), VISIBLE);
        assert!(ok.rmse < err.rmse / 2.0, "the right time must be much closer: {ok} vs {err}");
    });
}

/// What `--animate` does: one renderer, built at the first frame's time, only its uniforms
/// updated; each frame equals a renderer built for that frame, on every technique. With
/// distance leaping the leap distances, built once, go toward the lowest r_o of the keys, so
/// a later frame (a wider soft region) still equals the frame without leaping.
#[test]
fn a_renderer_built_once_renders_every_frame_as_a_fresh_one() {
    let times = [0.0, 0.35, 1.5];
    with_gpu(|ctx, sh| {
        for (technique, extra) in [("ios", ""), ("oop", ""), ("iom", ""), ("ios", "[accel]\nleaping = \"distance\"")] {
            let first = scene(technique, extra, times[0]);
            let prep = Prepared::new(&first).unwrap();
            let mut r = Renderer::new(ctx, sh, &first, &prep).unwrap();
            let mut frames = Vec::new();
            for t in times {
                let s = scene(technique, extra, t);
                let once = r.render(ctx, &s).unwrap_or_else(|e| panic!("{technique} t = {t}: {e}"));
                // Fresh, and without leaping: the same image.
                let plain = scene(technique, "", t);
                let fresh = gpu_render(ctx, sh, &plain, &Prepared::new(&plain).unwrap());
                let err = once.image.error(&fresh.image, VISIBLE);
                assert_eq!(err.max_abs, 0.0, "{technique} {extra} t = {t}: built once vs fresh: {err}");
                frames.push(once.image);
            }
            r.destroy(ctx);
            for (i, a) in frames.iter().enumerate() {
                for b in &frames[i + 1..] {
                    assert!(a.error(b, VISIBLE).max_abs > 0.05, "{technique}: two frames are alike");
                }
            }
        }
    });
}

fn voltex() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_voltex"));
    c.env("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()));
    c
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("voltex-animation-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn files(d: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

#[test]
fn animate_writes_each_frame_as_render_at_its_time_and_never_overwrites() {
    let d = dir("cli");
    let scene_file = d.join("keyed.toml");
    // Keys over the 0.2 s the frames cover, so that each frame differs from the next.
    let keyed = text("ios", "").replace("time = 1.0", "time = 0.2");
    std::fs::write(&scene_file, keyed).unwrap();
    let out_dir = d.join("frames");
    let animate = || {
        voltex()
            .args(["render", "--validation", "on", "--animate", "0:0.2:10", "--out-dir"])
            .arg(&out_dir)
            .arg(&scene_file)
            .output()
            .unwrap()
    };
    let o = animate();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}\n{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(files(&out_dir), ["frame_00000.png", "frame_00001.png", "frame_00002.png"], "{stdout}");
    for (k, t) in ["0", "0.1", "0.2"].iter().enumerate() {
        assert!(stdout.contains(&format!("frame {k:05} t = {t} s: GPU ")), "frame {k}'s GPU time:\n{stdout}");
    }
    assert!(stdout.contains("GPU per frame") && stdout.contains("(median of 3, min "), "{stdout}");
    let frame = |k: u32| std::fs::read(out_dir.join(format!("frame_{k:05}.png"))).unwrap();
    let frames: Vec<Vec<u8>> = (0..3).map(frame).collect();
    let pixels = |png: &[u8]| image::load_from_memory(png).unwrap().to_rgb8().into_raw();
    for (a, b) in [(0, 1), (1, 2), (0, 2)] {
        assert_ne!(pixels(&frames[a]), pixels(&frames[b]), "frames {a} and {b} are alike: the keys did not move");
    }
    // Frame 1 is `render --time 0.1`, byte for byte.
    let single = d.join("t0.1.png");
    let o =
        voltex().args(["render", "--validation", "on", "--time", "0.1", "-o"]).arg(&single).arg(&scene_file).output();
    let o = o.unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(&single).unwrap(), frames[1], "frame 1 differs from render --time 0.1");
    // Again into the same folder: refused, naming the frame and the fix, nothing touched.
    let o = animate();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("frame_00000.png: exists") && err.contains("another --out-dir"), "{err}");
    assert_eq!((0..3).map(frame).collect::<Vec<_>>(), frames, "a refused run changed the frames");
    assert_eq!(files(&out_dir).len(), 3, "a refused run left files");
    std::fs::remove_dir_all(&d).ok();
}
