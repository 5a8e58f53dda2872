//! Embeds every file under glsl/ into the binary as a (relative path, source) table.
//! The sources are still compiled at run time by shaderc; embedding only makes the binary
//! self-contained. Setting VOLTEX_GLSL_DIR at run time reads them from disk instead.
use std::{env, fs, path::Path};

fn collect(dir: &Path, root: &Path, out: &mut Vec<(String, String)>) {
    let mut entries: Vec<_> = fs::read_dir(dir).expect("read glsl/").flatten().collect();
    entries.sort_by_key(|e| e.path());
    for e in entries {
        let p = e.path();
        if p.is_dir() {
            collect(&p, root, out);
        } else {
            let rel = p.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/");
            out.push((rel, p.canonicalize().unwrap().to_string_lossy().into_owned()));
        }
    }
}

fn main() {
    // At run time of the script, not its compile time: a build script compiled in another
    // checkout (a copied target/ folder) must embed this checkout's shaders.
    let root = Path::new(&env::var("CARGO_MANIFEST_DIR").unwrap()).join("glsl");
    println!("cargo:rerun-if-changed={}", root.display());
    let mut files = Vec::new();
    collect(&root, &root, &mut files);
    let mut src = String::from("pub static GLSL_SOURCES: &[(&str, &str)] = &[\n");
    for (rel, abs) in &files {
        println!("cargo:rerun-if-changed={abs}");
        src.push_str(&format!("    ({rel:?}, include_str!({abs:?})),\n"));
    }
    src.push_str("];\n");
    let out = Path::new(&env::var("OUT_DIR").unwrap()).join("glsl_sources.rs");
    fs::write(out, src).unwrap();
}
