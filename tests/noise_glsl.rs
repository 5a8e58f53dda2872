//! glsl/lib/noise.glsl (thesis Sect. 4.1.2, local evaluation of Eq 4.1 and 4.2): it compiles
//! as a fragment-shader include with the crate's shader compiler, its include guard holds, and
//! its tables and constants are the ones the f64 twin (src/noise) uses. GPU-free (shaderc only).

use voltex::noise;
use voltex::vk::{ShaderCompiler, Sources, Stage, Variant};

const NOISE_GLSL: &str = include_str!("../glsl/lib/noise.glsl");

/// A glsl/ tree in a temporary directory holding lib/noise.glsl and one test shader.
fn tree(name: &str, main: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("voltex-noise-glsl-{}-{name}", std::process::id()));
    std::fs::create_dir_all(d.join("lib")).unwrap();
    std::fs::write(d.join("lib/noise.glsl"), NOISE_GLSL).unwrap();
    std::fs::write(d.join("main.frag"), main).unwrap();
    d
}

#[test]
fn noise_glsl_compiles_into_a_fragment_shader_and_guards_double_inclusion() {
    let main = r#"#version 450
#include "lib/noise.glsl"
#include "lib/noise.glsl"
layout(set = 0, binding = 0) uniform sampler3D block;
layout(location = 0) in vec4 pos;
layout(location = 0) out vec4 colour;
void main() {
    float a = noise3(pos.xyz);
    float b = noise4(pos);
    float c = turbulence3(pos.xyz, 8);
    float d = turbulence4(pos, int(pos.w));
    vec4 t = block_fetch(block, pos.xyz, 4.0);
    colour = vec4(a, b, c, d) + vec4(octaves4_turbulence(t));
}
"#;
    let sh = ShaderCompiler::new(Sources::Dir(tree("ok", main))).unwrap();
    let v = Variant::new("main.frag", Stage::Fragment);
    let words = sh.spirv(&v).unwrap_or_else(|e| panic!("{e}"));
    assert!(words.len() > 100);
}

#[test]
fn noise_glsl_has_no_bindings_and_no_float_hash() {
    // Code only, comments stripped.
    let code: String = NOISE_GLSL.lines().map(|l| l.split("//").next().unwrap()).collect::<Vec<_>>().join("\n");
    for banned in ["layout", "uniform", "289", "sin(", "fract("] {
        assert!(!code.contains(banned), "noise.glsl must not contain `{banned}`");
    }
    assert!(code.trim_start().starts_with("#ifndef NOISE_GLSL"));
    assert!(code.trim_end().ends_with("#endif"));
}

/// The numbers between `marker` and the next `)` (or `;`).
fn numbers_after(marker: &str) -> Vec<f64> {
    let at = NOISE_GLSL.find(marker).unwrap_or_else(|| panic!("{marker} not in noise.glsl")) + marker.len();
    let rest = &NOISE_GLSL[at..];
    let end = rest.find([')', ';']).unwrap();
    rest[..end]
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect()
}

#[test]
fn glsl_permutation_and_constants_match_the_f64_twin() {
    let glsl: Vec<f64> = numbers_after("const int NOISE_PERM[256] = int[256](");
    let rust: Vec<f64> = noise::PERMUTATION.iter().map(|&v| v as f64).collect();
    assert_eq!(glsl, rust);
    assert_eq!(numbers_after("const float NOISE4_SCALE ="), [noise::NOISE4_SCALE]);
    assert_eq!(numbers_after("const int NOISE_MAX_OCTAVES ="), [noise::MAX_OCTAVES as f64]);
}
