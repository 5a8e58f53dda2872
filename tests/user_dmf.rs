//! User DMFs (thesis Sect. 4.3.2: DMFs "defined in the fragment shader ... linked at runtime
//! dynamically"): a hypertexture with `dmf = "file"` compiles the user's GLSL into the
//! variant. The thesis's fireball written as a user would renders as the built-in one; a
//! compile error names the user's file and line and nothing is rendered; what would read
//! outside the function's inputs is refused before compiling; the reference says in one line
//! that no f64 twin exists, and the GPU-side checks still hold.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use voltex::scene::file::parse;
use voltex::scene::{Prepared, Scene, Technique};

fn assets(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A 40^3 SphereDist with a soft region and `effect` (the hypertexture's own keys).
fn text(effect: &str) -> String {
    format!(
        "technique = \"ios\"\nclassification = \"post\"\nsamples = 96\ntf = \"fire\"\nlighting = false\n\
         [dataset]\nkind = \"sphere-dist\"\nsize = 40\ninvert = true\n\
         [viewport]\nwidth = 64\nheight = 64\n[camera]\nyaw = 30\npitch = 20\n\
         [[effects]]\nkind = \"hypertexture\"\nr_i = 0.59\nr_o = 0.45\n{effect}\n"
    )
}

fn scene(effect: &str) -> Result<Scene, voltex::scene::file::SceneError> {
    parse(&text(effect), "user-dmf test", None, &[])
}

fn user(path: &Path) -> String {
    format!("dmf = \"file\"\npath = \"{}\"", path.display())
}

/// A scratch folder of this test process.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("voltex-user-dmf-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_thesis_fireball_written_by_a_user_renders_as_the_built_in_one() {
    with_gpu(|ctx, sh| {
        for technique in [Technique::Ios, Technique::Oop, Technique::Iom] {
            let mut mine = scene(&user(&assets("assets/dmf/fireball.glsl"))).unwrap_or_else(|e| panic!("{e}"));
            let mut builtin = scene("dmf = \"fireball\"\nfrequency = 6.0\noctaves = 4").unwrap();
            for s in [&mut mine, &mut builtin] {
                s.technique = technique;
            }
            let (pm, pb) = (Prepared::new(&mine).unwrap(), Prepared::new(&builtin).unwrap());
            let (a, b) = (gpu_render(ctx, sh, &mine, &pm).image, gpu_render(ctx, sh, &builtin, &pb).image);
            assert!(a.first_non_finite().is_none());
            assert!(a.coverage() > 0.1, "{technique:?}: the user DMF renders something");
            let e = a.error(&b, VISIBLE);
            eprintln!("{technique:?}: user fireball vs built-in: {e}");
            assert!(e.max_abs < 1e-5, "{technique:?}: the user's fireball differs from the built-in: {e}");
        }
    });
}

/// A user DMF of one's own: no twin, so the GPU-side checks: finite, deterministic,
/// validation clean (with_gpu), and not the same as without the DMF.
#[test]
fn a_users_own_dmf_renders_finite_and_deterministic() {
    with_gpu(|ctx, sh| {
        let s = scene(&user(&assets("assets/dmf/rings.glsl"))).unwrap_or_else(|e| panic!("{e}"));
        let prep = Prepared::new(&s).unwrap();
        let msg = voltex::reference::missing_twin(&s, &prep).expect("a user DMF has no twin");
        assert!(msg.contains("rings.glsl") && msg.contains("no f64 twin"), "{msg}");
        let mut r = voltex::render::Renderer::new(ctx, sh, &s, &prep).unwrap();
        let (a, b) = (r.render(ctx, &s).unwrap().image, r.render(ctx, &s).unwrap().image);
        r.destroy(ctx);
        assert!(a.first_non_finite().is_none());
        assert!(a.data.iter().zip(&b.data).all(|(x, y)| x.map(f32::to_bits) == y.map(f32::to_bits)));
        let plain = scene("dmf = \"none\"").unwrap();
        let pp = Prepared::new(&plain).unwrap();
        let e = a.error(&gpu_render(ctx, sh, &plain, &pp).image, VISIBLE);
        assert!(e.rmse > 0.01, "the shells must show: {e}");
    });
}

/// The variant carries a hash of the file's text: an edited file compiles anew.
#[test]
fn an_edited_file_is_compiled_anew() {
    let dir = scratch("edit");
    let f = dir.join("mine.glsl");
    with_gpu(|ctx, sh| {
        let mut images = Vec::new();
        for k in ["1.0", "0.25"] {
            std::fs::write(&f, format!("float dmf(float d, vec3 p, float s, vec3 n, float t) {{ return {k} * d; }}\n"))
                .unwrap();
            let s = scene(&user(&f)).unwrap();
            let prep = Prepared::new(&s).unwrap();
            images.push(gpu_render(ctx, sh, &s, &prep).image);
        }
        assert!(images[0].error(&images[1], VISIBLE).rmse > 0.01, "the second version must be compiled");
    });
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_compile_error_names_the_users_file_and_line_and_renders_nothing() {
    let dir = scratch("compile");
    let f = dir.join("broken.glsl");
    std::fs::write(
        &f,
        "float dmf(float d, vec3 p, float s, vec3 n, float t) {\n    float x = d *;\n    return x;\n}\n",
    )
    .unwrap();
    let scene_file = dir.join("s.toml");
    std::fs::write(&scene_file, text("dmf = \"file\"\npath = \"broken.glsl\"")).unwrap();
    let png = dir.join("out.png");
    let out = Command::new(env!("CARGO_BIN_EXE_voltex"))
        .args(["render", scene_file.to_str().unwrap(), "-o", png.to_str().unwrap(), "--validation", "off"])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "a compile error must fail: {err}");
    assert!(err.contains(&format!("{}:2: error", f.display())), "the message names the file and line: {err}");
    assert!(!png.exists(), "nothing is rendered");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_reference_says_in_one_line_that_there_is_no_twin() {
    let dir = scratch("compare");
    let scene_file = dir.join("s.toml");
    std::fs::write(&scene_file, text(&user(&assets("assets/dmf/rings.glsl")))).unwrap();
    let png = dir.join("out.png");
    let out = Command::new(env!("CARGO_BIN_EXE_voltex"))
        .args(["render", scene_file.to_str().unwrap(), "-o", png.to_str().unwrap(), "--compare"])
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .output()
        .unwrap();
    let all = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(out.status.success(), "{all}");
    assert_eq!(all.lines().filter(|l| l.contains("no f64 twin")).count(), 1, "{all}");
    assert!(png.exists(), "the render still runs");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn what_would_read_outside_its_inputs_is_refused_before_compiling() {
    let dir = scratch("refuse");
    for (i, (body, word)) in [
        ("layout(set = 0, binding = 1) uniform sampler3D v;\nfloat dmf(float d, vec3 p, float s, vec3 n, float t) { return d; }", "layout"),
        ("float dmf(float d, vec3 p, float s, vec3 n, float t) {\n  return texture(volume_tex, p).a;\n}", "texture"),
        ("#include \"lib/volume.glsl\"\nfloat dmf(float d, vec3 p, float s, vec3 n, float t) { return d; }", "#include"),
        ("float dmf(float d, vec3 p, float s, vec3 n, float t) { return gl_FragCoord.x; }", "gl_FragCoord"),
    ]
    .iter()
    .enumerate()
    {
        let f = dir.join(format!("bad{i}.glsl"));
        std::fs::write(&f, body).unwrap();
        let e = scene(&user(&f)).unwrap_err();
        assert_eq!(e.key.as_deref(), Some("effects[0].path"), "{e}");
        assert!(e.message.contains(word) && e.message.contains("bad"), "{word}: {e}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn file_and_path_go_together() {
    let e = scene("dmf = \"file\"").unwrap_err();
    assert_eq!(e.key.as_deref(), Some("effects[0].path"), "{e}");
    let e = scene(&format!("dmf = \"fur\"\npath = \"{}\"", assets("assets/dmf/rings.glsl").display())).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("effects[0].path"), "{e}");
    assert!(e.message.contains("dmf = \"file\""), "{e}");
    let e = scene(&user(Path::new("/nonexistent/x.glsl"))).unwrap_err();
    assert!(e.message.contains("/nonexistent/x.glsl"), "{e}");
}
