//! User-written GLSL compiled into a variant at run time (a hypertexture's `dmf = "file"`,
//! thesis Sect. 4.3.2: "arbitrary DMF functions are defined in the fragment shader ... linked
//! at runtime dynamically"). An effect parameter of kind `Path` with the extension `glsl`
//! names such a file. The variant carries `USER_SOURCES` (each file's path and a hash of its
//! text, so an edited file compiles anew); glsl/lib/params.glsl includes
//! `generated/user_functions.glsl` first of all, before any binding or uniform block exists,
//! so the user's functions can read only the values they are called with. A `#line` with
//! the file's name makes glslang's messages name the user's file and line.
//!
//! The one binding declared before it is the noise permutation table its noise reads
//! (thesis Sect. 4.1.2), which it cannot sample itself. What a file may not contain, checked
//! before compiling (each would reach outside its inputs or the prelude): the storage
//! qualifiers `uniform`, `buffer`, `layout`, `shared`, `in`, `out`, any texture, texel,
//! image or sampler name, `gl_` built-ins, and the directives `#include`, `#extension`,
//! `#version` and `#line`.

use super::{DefineError, EffectError, Forbidden, SourceWhy};
use std::path::Path;

/// The largest user source read, bytes.
pub const MAX_BYTES: u64 = 64 * 1024;

/// Identifiers a user source may not use (see the module doc).
/// Identifier prefixes a user source may not use: texture and image functions, built-ins.
const FORBIDDEN_PREFIXES: &[&str] = &["texture", "texel", "image", "sampler", "gl_"];

const FORBIDDEN: &[&str] = &[
    "uniform",
    "buffer",
    "layout",
    "shared",
    "in",
    "out",
    "inout",
    "discard",
    "sampler1D",
    "sampler2D",
    "sampler3D",
    "samplerCube",
    "image1D",
    "image2D",
    "image3D",
    "texture",
    "texelFetch",
    "textureLod",
    "imageLoad",
    "imageStore",
];

const FORBIDDEN_DIRECTIVES: &[&str] = &["include", "extension", "version", "line"];

/// Read a user source the scene names: bounded, UTF-8, and free of what the module doc
/// forbids. Err: why, naming the file and line.
pub fn read(path: &Path) -> Result<String, EffectError> {
    let refused = |line, why| EffectError::UserGlsl { path: path.into(), line, why };
    let meta = std::fs::metadata(path).map_err(|e| refused(None, SourceWhy::Unreadable(e)))?;
    if !meta.is_file() {
        return Err(refused(None, SourceWhy::NotFile));
    }
    if meta.len() > MAX_BYTES {
        return Err(refused(None, SourceWhy::TooLarge { bytes: meta.len() }));
    }
    let text = std::fs::read(path).map_err(|e| refused(None, SourceWhy::Unreadable(e)))?;
    let text = String::from_utf8(text).map_err(|_| refused(None, SourceWhy::NotText))?;
    check(&text).map_err(|(line, why)| refused(Some(line), why.into()))?;
    Ok(text)
}

/// The first forbidden construct of a source: (line, why). Comments are skipped; `in` and
/// `out` are refused everywhere (function parameters are values: use none).
pub fn check(text: &str) -> Result<(), (usize, Forbidden)> {
    let mut in_block = false;
    for (n, raw) in text.lines().enumerate() {
        let line = strip_comments(raw, &mut in_block);
        let t = line.trim_start();
        if let Some(d) = t.strip_prefix('#') {
            let word = d.trim_start().split(|c: char| !c.is_ascii_alphanumeric()).next().unwrap_or("");
            if FORBIDDEN_DIRECTIVES.contains(&word) {
                return Err((n + 1, Forbidden::Directive(word.into())));
            }
        }
        for word in line.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
            if FORBIDDEN.contains(&word) || FORBIDDEN_PREFIXES.iter().any(|p| word.starts_with(p)) {
                return Err((n + 1, Forbidden::Identifier(word.into())));
            }
        }
    }
    Ok(())
}

/// `line` without its comments; `in_block` carries a `/* ... */` across lines.
fn strip_comments(line: &str, in_block: &mut bool) -> String {
    let mut out = String::new();
    let mut rest = line;
    loop {
        if *in_block {
            match rest.find("*/") {
                Some(i) => {
                    rest = &rest[i + 2..];
                    *in_block = false;
                }
                None => return out,
            }
        }
        let (line_c, block_c) = (rest.find("//"), rest.find("/*"));
        match (line_c, block_c) {
            (Some(l), Some(b)) if l < b => return out + &rest[..l],
            (Some(l), None) => return out + &rest[..l],
            (_, Some(b)) => {
                out.push_str(&rest[..b]);
                out.push(' ');
                rest = &rest[b + 2..];
                *in_block = true;
            }
            (None, None) => return out + rest,
        }
    }
}

/// FNV-1a of a text: what tells two versions of a file apart in a variant.
pub fn hash(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

/// The `USER_SOURCES` entry of a file: its path and the hash of its text (or of nothing
/// where it cannot be read now: compiling it then says why), hex-encoded after a `u`, so
/// that glslang, which tokenizes every command-line define, sees one identifier.
pub fn entry(path: &Path) -> String {
    let h = std::fs::read_to_string(path).map(|t| hash(&t)).unwrap_or(0);
    let text = format!("{}\n{h:016x}", path.display());
    "u".chars().chain(text.bytes().flat_map(|b| format!("{b:02x}").chars().collect::<Vec<_>>())).collect()
}

/// The path of an entry.
fn entry_path(entry: &str) -> Result<String, DefineError> {
    let hex = entry.strip_prefix('u').ok_or_else(|| DefineError::EntryPrefix { entry: entry.into() })?;
    let bytes: Option<Vec<u8>> =
        (0..hex.len() / 2).map(|i| hex.get(2 * i..2 * i + 2).and_then(|h| u8::from_str_radix(h, 16).ok())).collect();
    let text =
        bytes.and_then(|b| String::from_utf8(b).ok()).ok_or_else(|| DefineError::Entry { entry: entry.into() })?;
    Ok(text.split_once('\n').map(|(p, _)| p.to_string()).unwrap_or(text))
}

/// Separates the entries of `USER_SOURCES`.
pub const SEPARATOR: char = '_';

/// The text of `generated/user_functions.glsl` for a variant's `USER_SOURCES`: the prelude
/// (noise, bias, gain), then each file under a `#line` naming it.
/// `noise_perm`: the noise permutation texture the prelude's noise reads (its name and
/// binding, declared here, before the user's code, and marked so that the effects' block
/// does not declare it again); the user's code cannot sample it, as it may name no texture
/// function.
pub fn generated(define: &str, noise_perm: Option<(String, u32)>) -> Result<String, EffectError> {
    let mut out =
        String::from("// Generated by src/scene/effects/user_glsl.rs: user GLSL, before any other binding.\n");
    if let Some((name, binding)) = noise_perm {
        out.push_str(&format!(
            "layout(set = 0, binding = {binding}) uniform sampler1D {name};\n#define DECLARED_{name} 1\n\
             #define NOISE_PERM_SAMPLER {name}\n"
        ));
    }
    out.push_str("#include \"lib/user_prelude.glsl\"\n");
    for e in define.split(SEPARATOR).filter(|e| !e.is_empty()) {
        let path = entry_path(e)?;
        let text = read(Path::new(&path))?;
        out.push_str(&format!("#line 1 \"{path}\"\n{text}\n"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forbidden_constructs_are_found_with_their_line_and_comments_are_not() {
        assert!(check("float dmf(float d, vec3 p, float s, vec3 n, float t) {\n    return d;\n}\n").is_ok());
        assert!(check("// a uniform in a comment\n/* layout(binding = 1)\n uniform */ float x;\n").is_ok());
        assert_eq!(
            check("float a;\nlayout(binding = 3) uniform sampler3D v;\n").unwrap_err(),
            (2, Forbidden::Identifier("layout".into()))
        );
        assert_eq!(
            check("\n\n#include \"lib/volume.glsl\"\n").unwrap_err(),
            (3, Forbidden::Directive("include".into()))
        );
        assert!(check("float f() { return gl_FragCoord.x; }").is_err());
        assert!(check("float f(in float x) { return x; }").is_err());
        assert!(check("vec4 f() { return texture(volume_tex, vec3(0)); }").is_err());
    }

    #[test]
    fn entries_are_one_identifier_and_give_the_path_back() {
        let e = entry(Path::new("/tmp/3d-thing/my dmf.glsl"));
        assert!(e.chars().all(|c| c.is_ascii_alphanumeric()), "{e}");
        assert_eq!(entry_path(&e).unwrap(), "/tmp/3d-thing/my dmf.glsl");
    }

    #[test]
    fn the_hash_tells_versions_apart() {
        assert_ne!(hash("return d;"), hash("return d * 2.0;"));
        assert_eq!(hash("x"), hash("x"));
    }
}
