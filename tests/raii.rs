//! GPU objects are released on every error path: a renderer build that fails late (a shader
//! source missing, a shader that does not compile, effect textures prepared for another
//! scene), for each technique after its shared resources exist, returns the error and
//! leaks nothing. `with_gpu` fails on any validation error, including the objects still
//! alive when the device is destroyed (VUID-vkDestroyDevice-device-00378).

mod common;
use common::with_gpu;
use std::path::{Path, PathBuf};
use voltex::render::{shader_compiler, Renderer};
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene};
use voltex::vk::{Buffer, Context, Destroy, Sources, VkError};

fn scene(technique: &str, set: &[&str]) -> Scene {
    let text = format!(
        "technique = \"{technique}\"\nsamples = 32\n[dataset]\nkind = \"hydrogen\"\nsize = 16\n\
         [viewport]\nwidth = 32\nheight = 32\n"
    );
    let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    parse(&text, "raii test", None, &o).unwrap_or_else(|e| panic!("{e}"))
}

/// A fresh directory under the system temp dir, for this test process.
fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("voltex-raii-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

/// A copy of glsl/ with `broken` replaced by a shader that does not compile.
fn glsl_with_broken(broken: &str) -> PathBuf {
    let d = temp_dir(&broken.replace('/', "_"));
    copy_tree(&Path::new(env!("CARGO_MANIFEST_DIR")).join("glsl"), &d);
    std::fs::write(d.join(broken), "#version 450\nvoid main() { this is not glsl; }\n").unwrap();
    d
}

/// Build `scene` with `sources`: the build must fail with an error `check` accepts.
fn build_fails(ctx: &Context, sources: Sources, scene: &Scene, prep: &Prepared, check: impl Fn(&VkError) -> bool) {
    let shaders = shader_compiler(sources).expect("shaderc");
    match Renderer::new(ctx, &shaders, scene, prep) {
        Ok(r) => {
            r.destroy(ctx);
            panic!("{:?} {:?}: the build should have failed", scene.technique, scene.accel.skipping);
        }
        Err(e) => assert!(check(&e), "{:?}: unexpected error {e}", scene.technique),
    }
}

/// The cases: IOS, OOP and IOM fail at their pipelines, after the shared set, the targets
/// (and for IOM the set-up sets and sampler) exist; IOS with TF skipping fails inside the
/// shared set's build, after the volume and the TF exist.
fn cases() -> Vec<Scene> {
    vec![scene("ios", &[]), scene("oop", &[]), scene("iom", &[]), scene("ios", &["accel.skipping=tf"])]
}

#[test]
fn missing_shader_sources_leak_nothing() {
    let empty = temp_dir("empty");
    with_gpu(|ctx, _| {
        for s in cases() {
            let prep = Prepared::new(&s).unwrap();
            build_fails(
                ctx,
                Sources::Dir(empty.clone()),
                &s,
                &prep,
                |e| matches!(e, VkError::Shader(m) if m.contains("not found")),
            );
        }
    });
}

#[test]
fn shader_compile_errors_leak_nothing() {
    with_gpu(|ctx, _| {
        // IOM's main and intermediate passes are its third and fourth pipelines: the first
        // two (and their layouts) exist when they fail.
        let cases = [
            (scene("ios", &[]), "ios.frag"),
            (scene("oop", &[]), "oop.frag"),
            (scene("iom", &[]), "iom_main.frag"),
            (scene("iom", &[]), "iom_intermediate.frag"),
            (scene("ios", &["accel.skipping=tf"]), "skip.comp"),
        ];
        for (s, file) in cases {
            let prep = Prepared::new(&s).unwrap();
            build_fails(
                ctx,
                Sources::Dir(glsl_with_broken(file)),
                &s,
                &prep,
                |e| matches!(e, VkError::Shader(m) if m.contains(&format!("compiling glsl/{file}"))),
            );
        }
    });
}

#[test]
fn effect_textures_for_another_scene_leak_nothing() {
    with_gpu(|ctx, shaders| {
        // The check comes after the volume, the params and the effect params exist.
        for technique in ["ios", "oop", "iom"] {
            let plain = scene(technique, &[]);
            let prep = Prepared::new(&plain).unwrap();
            let text = format!(
                "technique = \"{technique}\"\nclassification = \"iso\"\nsamples = 32\n[dataset]\nkind = \"hydrogen\"\n\
                 size = 16\n[viewport]\nwidth = 32\nheight = 32\n\
                 [[effects]]\nkind = \"solid-texture\"\npattern = \"wood\"\nnoise = \"local\"\n"
            );
            let textured = parse(&text, "raii test", None, &[]).unwrap_or_else(|e| panic!("{e}"));
            match Renderer::new(ctx, shaders, &textured, &prep) {
                Ok(r) => {
                    r.destroy(ctx);
                    panic!("{technique}: effect textures of another scene were accepted");
                }
                Err(e) => assert!(e.to_string().contains("prepared effect textures"), "{technique}: {e}"),
            }
        }
    });
}

#[test]
fn guards_destroy_unless_disarmed() {
    with_gpu(|ctx, _| {
        let usage = voltex::vk::raw::BufferUsageFlags::UNIFORM_BUFFER;
        let make = || Buffer::new(ctx, "guarded", 64, usage, gpu_allocator::MemoryLocation::CpuToGpu).unwrap();
        // Dropped: destroyed by the guard.
        let g = ctx.guard(vec![make(), make()]);
        assert_eq!(g.len(), 2);
        drop(g);
        // Disarmed: the caller destroys it.
        let b = ctx.guard(make()).into_inner();
        Destroy::destroy(b, ctx);
    });
}

/// `voltex render ARGS -o OUT` with VOLTEX_GLSL_DIR set to `glsl_dir`: its output.
fn render_cli(args: &[&str], out: &std::path::Path, glsl_dir: &str) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_voltex"))
        .arg("render")
        .args(args)
        .arg("-o")
        .arg(out)
        .env("VOLTEX_GLSL_DIR", glsl_dir)
        .env("XDG_RUNTIME_DIR", std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()))
        .output()
        .unwrap()
}

#[test]
fn render_with_missing_shaders_prints_only_the_error() {
    let out = temp_dir("cli").join("x.png");
    let o = render_cli(&[], &out, "/nonexistent");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("error: shader: shader source /nonexistent/") && err.contains("not found"), "{err}");
    assert!(err.contains("VOLTEX_GLSL_DIR=/nonexistent"), "the error must name the variable: {err}");
    assert!(!err.contains("VUID") && !err.contains("validation error"), "validation messages:\n{err}");
    assert!(!out.exists());
}

/// An empty VOLTEX_GLSL_DIR (as `VOLTEX_GLSL_DIR= voltex ...` sets it) means unset: the
/// embedded shaders render.
#[test]
fn an_empty_glsl_dir_means_the_embedded_shaders() {
    let out = temp_dir("cli-empty-glsl").join("x.png");
    let o = render_cli(&["--set", "viewport.width=32", "--set", "viewport.height=32"], &out, "");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(out.exists(), "no image written: {err}");
}
