//! The shader system: includes across glsl/, variants, compile errors with file and line,
//! and the in-memory SPIR-V cache. GPU-free (shaderc only).

use std::sync::Arc;
use voltex::vk::{ShaderCompiler, Sources, Stage, Variant};

fn dir_with(files: &[(&str, &str)]) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("voltex-glsl-{}-{}", std::process::id(), files[0].0.replace('/', "_")));
    for (name, text) in files {
        let p = d.join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, text).unwrap();
    }
    d
}

#[test]
fn every_embedded_ios_variant_compiles() {
    let sh = voltex::render::shader_compiler(Sources::Embedded).unwrap();
    sh.spirv(&Variant::new("proxy_box.vert", Stage::Vertex)).unwrap();
    for grad in [0, 1] {
        for remap in [0, 1] {
            for lit in [0, 1] {
                let v = Variant::new("ios.frag", Stage::Fragment)
                    .define("VOLUME_GRADIENT", grad)
                    .define("VOLUME_REMAPPED", remap)
                    .define("CLASSIFY_POST", 1)
                    .define("LIGHTING", lit * grad);
                sh.spirv(&v).unwrap_or_else(|e| panic!("{v}: {e}"));
            }
            let v = Variant::new("ios.frag", Stage::Fragment)
                .define("VOLUME_GRADIENT", 1)
                .define("VOLUME_REMAPPED", remap)
                .define("CLASSIFY_ISO", 1);
            sh.spirv(&v).unwrap();
        }
    }
}

#[test]
fn cache_returns_the_same_words_and_keys_on_defines() {
    let sh = voltex::render::shader_compiler(Sources::Embedded).unwrap();
    let v = Variant::new("ios.frag", Stage::Fragment).define("VOLUME_GRADIENT", 1).define("CLASSIFY_ISO", 1);
    let a = sh.spirv(&v).unwrap();
    let b = sh.spirv(&v).unwrap();
    assert!(Arc::ptr_eq(&a, &b), "second request must hit the cache");
    let other = sh.spirv(&v.clone().define("VOLUME_REMAPPED", 1)).unwrap();
    assert!(!Arc::ptr_eq(&a, &other));
    assert_eq!(sh.compiled_variants().len(), 2);
}

#[test]
fn includes_resolve_relative_and_from_the_root() {
    let d = dir_with(&[
        ("a/main.frag", "#version 450\n#include \"lib.glsl\"\n#include \"b/root.glsl\"\nlayout(location=0) out vec4 o;\nvoid main(){ o = vec4(f() + g()); }\n"),
        ("a/lib.glsl", "float f() { return 1.0; }\n"),
        ("b/root.glsl", "float g() { return 2.0; }\n"),
    ]);
    let sh = ShaderCompiler::new(Sources::Dir(d)).unwrap();
    sh.spirv(&Variant::new("a/main.frag", Stage::Fragment)).unwrap();
}

#[test]
fn compile_errors_name_the_file_and_line() {
    let d = dir_with(&[
        ("bad/main.frag", "#version 450\n#include \"inc.glsl\"\nvoid main() {}\n"),
        ("bad/inc.glsl", "float ok() { return 1.0; }\nfloat broken() { return undefined_thing; }\n"),
    ]);
    let sh = ShaderCompiler::new(Sources::Dir(d)).unwrap();
    let e = sh.spirv(&Variant::new("bad/main.frag", Stage::Fragment).define("X", 3)).unwrap_err().to_string();
    assert!(e.contains("inc.glsl:2"), "error must point at the included file and line: {e}");
    assert!(e.contains("-DX=3"), "error must name the variant: {e}");
}

#[test]
fn missing_include_and_missing_file_are_clear() {
    let d = dir_with(&[("m/main.frag", "#version 450\n#include \"nowhere.glsl\"\nvoid main() {}\n")]);
    let sh = ShaderCompiler::new(Sources::Dir(d)).unwrap();
    let e = sh.spirv(&Variant::new("m/main.frag", Stage::Fragment)).unwrap_err().to_string();
    assert!(e.contains("nowhere.glsl"), "{e}");
    let e = sh.spirv(&Variant::new("m/absent.frag", Stage::Fragment)).unwrap_err().to_string();
    assert!(e.contains("absent.frag") && e.contains("not found"), "{e}");
}
