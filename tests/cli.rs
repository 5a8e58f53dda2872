//! The `voltex` binary end to end: renders write a non-empty PNG, --help documents the
//! options, bad input exits non-zero with one clear message.

use std::process::Command;

fn voltex() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_voltex"));
    c.env(
        "XDG_RUNTIME_DIR",
        std::env::var("XDG_RUNTIME_DIR").unwrap_or_else(|_| "/tmp".into()),
    );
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
        .args([
            "render",
            "--validation",
            "on",
            "--width",
            "64",
            "--height",
            "64",
            "--samples",
            "64",
            "--compare",
            "-o",
        ])
        .arg(&png)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "stdout:\n{stdout}\nstderr:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("pass raycast: GPU"),
        "per-pass GPU time is printed: {stdout}"
    );
    assert!(stdout.contains("reference (f64 CPU"), "{stdout}");
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!(img.dimensions(), (64, 64));
    let lit = img.pixels().filter(|p| p.0.iter().any(|&c| c > 8)).count();
    assert!(
        lit > 64 * 64 / 20,
        "only {lit} visible pixels: the PNG does not show the volume"
    );
}

#[test]
fn render_iso_perspective() {
    let png = out_dir().join("iso.png");
    let out = voltex()
        .args([
            "render",
            "--dataset",
            "bucky",
            "--classification",
            "iso",
            "--iso",
            "0.4",
        ])
        .args([
            "--projection",
            "perspective",
            "--width",
            "64",
            "--height",
            "48",
            "--validation",
            "on",
            "-o",
        ])
        .arg(&png)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::metadata(&png).unwrap().len() > 100);
}

#[test]
fn help_documents_every_option() {
    let out = voltex().args(["render", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&out.stdout);
    for opt in [
        "--output",
        "--dataset",
        "--size",
        "--raw",
        "--dims",
        "--type",
        "--endian",
        "--spacing",
        "--window",
        "--technique",
        "--classification",
        "--tf",
        "--iso",
        "--no-lighting",
        "--samples",
        "--ert",
        "--volume-precision",
        "--width",
        "--height",
        "--projection",
        "--yaw",
        "--pitch",
        "--zoom",
        "--fov",
        "--distance",
        "--background",
        "--frames",
        "--compare",
        "--reference-out",
        "--device",
        "--validation",
    ] {
        assert!(help.contains(opt), "--help lacks {opt}:\n{help}");
    }
}

fn fails_with(args: &[&str], needle: &str) {
    let out = voltex().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} should fail");
    assert!(
        err.contains(needle),
        "{args:?}: stderr lacks `{needle}`:\n{err}"
    );
    assert!(!err.contains("panicked"), "{args:?} panicked:\n{err}");
}

#[test]
fn bad_input_gives_one_clear_error() {
    let raw = out_dir().join("small.raw");
    std::fs::write(&raw, [0u8; 10]).unwrap();
    let raw = raw.to_str().unwrap();
    fails_with(
        &["render", "--raw", raw, "--dims", "4,4,4", "--type", "u8"],
        "size",
    );
    fails_with(&["render", "--raw", raw], "--dims");
    fails_with(
        &[
            "render",
            "--raw",
            "/nonexistent.raw",
            "--dims",
            "2,2,2",
            "--type",
            "u8",
        ],
        "/nonexistent.raw",
    );
    fails_with(&["render", "--samples", "0"], "samples");
    fails_with(
        &["render", "--iso", "1.5", "--classification", "iso"],
        "iso",
    );
    fails_with(&["render", "--tf", "no-such-tf"], "no-such-tf");
    fails_with(
        &[
            "render",
            "--device",
            "no-such-gpu",
            "--width",
            "8",
            "--height",
            "8",
        ],
        "no-such-gpu",
    );
    fails_with(&["render", "--dims", "1,2"], "3 comma-separated");
}

#[test]
fn devices_lists_at_least_one() {
    let out = voltex().arg("devices").output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("Vulkan 1."));
}
