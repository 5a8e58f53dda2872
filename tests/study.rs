//! The study tool on a tiny sweep: CSV, JSON, Markdown, plots and difference images are
//! produced and agree with each other. No timing is asserted.

mod common;
use common::with_gpu;
use voltex::study::{report, sweep};

#[test]
fn a_tiny_sweep_writes_consistent_outputs() {
    let dir = std::env::temp_dir().join(format!("voltex-study-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let text = "[study]\nname = \"t\"\nframes = 2\nwarmup = 1\nmax_load = 1000.0\nconverged_samples = 256\n\
                [base]\ntf = \"bucky\"\nlighting = false\n[base.dataset]\nkind = \"bucky\"\nsize = 12\n\
                [base.viewport]\nwidth = 32\nheight = 32\n\
                [axes]\ntechnique = [\"ios\", \"oop\"]\nprecision = [\"rgba8\", \"rgba32f\"]\nsamples = [16, 32]\n";
    let study = sweep::Study::parse(text, "t.toml", None).unwrap();
    assert_eq!(study.configurations().len(), 8);
    let (outcome, plots) = with_gpu(|ctx, sh| {
        let mut seen = Vec::new();
        let o = sweep::run(ctx, sh, &study, &dir, true, |done, total, _| seen.push((done, total))).unwrap();
        assert_eq!(seen.last(), Some(&(8, 8)), "progress reaches the end");
        let plots = report::write_all(&o, "t", &dir).unwrap();
        (o, plots)
    });
    // IOS has no 8-bit blend target: two configurations are not applicable, with the reason.
    let na: Vec<_> = outcome.rows.iter().filter(|r| r.frame_ms.is_none()).collect();
    assert_eq!(na.len(), 2, "{:?}", outcome.rows.iter().map(|r| &r.note).collect::<Vec<_>>());
    assert!(na.iter().all(|r| r.note.contains("not applicable") && r.note.contains("precision")));
    for (p, r) in &plots {
        r.as_ref().unwrap_or_else(|e| panic!("{p}: {e}"));
        let img = image::open(dir.join(p)).unwrap();
        assert!(img.width() > 100 && img.height() > 100);
    }
    // CSV: a header and one line per configuration, medians equal to the JSON's.
    let csv = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 9);
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = header.iter().position(|h| *h == "frame_ms_median").unwrap();
    let col_cov = header.iter().position(|h| *h == "pct_over_covered").expect("the covered-pixel share is reported");
    let col_tex = header.iter().position(|h| *h == "volume_texture").expect("the volume texture is reported");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let results = json["results"].as_array().unwrap();
    assert_eq!(results.len(), 8);
    assert!(json["environment"]["device"].as_str().unwrap().len() > 1);
    for (line, r) in lines[1..].iter().zip(results) {
        let cells = split_csv(line);
        match r["frame_ms"]["median"].as_f64() {
            Some(m) => {
                let c: f64 = cells[col].parse().unwrap_or_else(|_| panic!("{line}"));
                assert!((c - m).abs() < 1e-3, "{c} vs {m}");
                let diff = r["diff_image"].as_str().unwrap();
                assert!(image::open(dir.join(diff)).is_ok(), "{diff}");
                assert!(r["rmse"].as_f64().unwrap().is_finite());
                // Both error scopes are reported: the whole frame and the covered pixels.
                assert!(r["rmse_covered"].as_f64().unwrap().is_finite());
                let pc = r["pct_over_covered"].as_f64().unwrap();
                let c: f64 = cells[col_cov].parse().unwrap_or_else(|_| panic!("{line}"));
                assert!((c - pc).abs() < 1e-3 && pc >= r["pct_over"].as_f64().unwrap() - 1e-9, "{c} vs {pc}");
                assert!(r["samples_per_ray_max"].as_u64().unwrap() > 0);
                // Unlit: the volume texture is the scalar alone, named in both outputs.
                let tex = r["volume_texture"].as_str().unwrap();
                assert!(tex.starts_with("scalar "), "{tex}");
                assert_eq!(cells[col_tex], tex, "{line}");
            }
            None => assert!(cells[col].is_empty()),
        }
    }
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for needle in [
        "## Method",
        "| dataset | viewport | samples |",
        "IOS post precision=rgba32f",
        "OOP post precision=rgba8",
        "error-vs-time.png",
        "converged render",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A cost study (`reference = "none"`): no f64 reference is rendered, the error columns are
/// empty rather than zero, and the report fits time against each work axis.
#[test]
fn a_cost_study_has_no_error_columns_and_fits_time_against_work() {
    let dir = std::env::temp_dir().join(format!("voltex-study-cost-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let text = "[study]\nname = \"c\"\nframes = 1\nwarmup = 0\nmax_load = 1000.0\nreference = \"none\"\n\
                [base]\ntf = \"bucky\"\n[base.viewport]\nwidth = 32\nheight = 32\n\
                [axes]\ndataset = [{ kind = \"bucky\", size = 12 }, { kind = \"bucky\", size = 16 }]\n\
                viewport = [{ width = 24, height = 24 }, { width = 32, height = 32 }]\nsamples = [16, 32]\n";
    let study = sweep::Study::parse(text, "c.toml", None).unwrap();
    let outcome = with_gpu(|ctx, sh| sweep::run(ctx, sh, &study, &dir, true, |_, _, _| {}).unwrap());
    report::write_all(&outcome, "c", &dir).unwrap();
    assert_eq!(outcome.rows.len(), 8);
    for r in &outcome.rows {
        assert!(r.frame_ms.is_some(), "{}", r.note);
        assert!(r.rmse.is_none() && r.diff_image.is_none(), "no reference, no error: {:?}", r.config);
        // IOS counts its own samples.
        assert!(r.samples_per_ray_max.is_some_and(|m| m > 0));
    }
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(md.contains("## Cost against work") && md.contains("reference = \"none\""), "{md}");
    // Two settings of each other axis pair: 4 lines per work axis.
    let cost = md.split("## Cost against work").nth(1).unwrap().split("## Plots").next().unwrap();
    for axis in ["| dataset |", "| samples |", "| viewport |"] {
        assert_eq!(cost.matches(axis).count(), 4, "{axis} in\n{cost}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn malformed_studies_are_clear_errors() {
    use voltex::study::StudyError;
    let err = |text: &str| sweep::Study::parse(text, "s.toml", None).unwrap_err();
    // Each failure is its own variant, naming the key as written; the message says the same.
    let e = err("[axes]\nsamples = 3\n");
    assert!(matches!(&e, StudyError::AxisNotList { key, .. } if key == "samples"), "{e:?}");
    assert!(e.to_string().contains("axes.samples must be a list"), "{e}");
    let e = err("[study]\nframes = 0\n");
    assert!(matches!(&e, StudyError::Setting { key: "study.frames", .. }), "{e:?}");
    assert!(e.to_string().contains("frames"), "{e}");
    let e = err("[study]\nfrmaes = 2\n");
    assert!(matches!(&e, StudyError::Settings { .. }), "{e:?}");
    assert!(e.to_string().contains("frmaes"), "{e}");
    let e = err("base = \"/nonexistent.toml\"\n");
    assert!(matches!(&e, StudyError::BaseFile { .. }), "{e:?}");
    assert!(e.to_string().contains("/nonexistent.toml"), "{e}");
    let e = err("[base]\nsamplse = 3\n");
    assert!(matches!(&e, StudyError::BaseScene { source, .. } if source.message.contains("samplse")), "{e:?}");
    assert!(e.to_string().contains("samples"), "{e}");
}

/// Split one CSV line, honouring double-quoted fields.
fn split_csv(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    for ch in line.chars() {
        match ch {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(String::new()),
            c => out.last_mut().unwrap().push(c),
        }
    }
    out
}

/// Every shipped study parses, its base is a valid scene and every configuration is either a
/// valid scene or refused by the scene's validation with the key at fault and a reason (the
/// study records those as not applicable). A configuration that fails for any other reason
/// (a missing file, a malformed value) fails here.
#[test]
fn shipped_studies_parse_and_every_configuration_is_valid_or_refused_with_a_reason() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/studies");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            let s = voltex::study::sweep::Study::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            let configs = s.configurations();
            assert!(!configs.is_empty(), "{}", p.display());
            let mut valid = 0;
            for set in &configs {
                match s.scene(set) {
                    Ok(scene) => {
                        scene.validate().unwrap_or_else(|e| panic!("{} {set:?}: {e:?}", p.display()));
                        valid += 1;
                    }
                    Err(e) => {
                        // A refusal names the key at fault and says why; the file checks
                        // (dataset.path, tf) are failures, not combinations.
                        let key = e.key.clone().unwrap_or_default();
                        assert!(
                            !key.is_empty() && !["dataset.path", "tf"].contains(&key.as_str()) && e.message.len() > 10,
                            "{} {set:?}: not a refusal with a reason: {e}",
                            p.display()
                        );
                    }
                }
            }
            assert!(valid > 0, "{}: no configuration is a valid scene", p.display());
            n += 1;
        }
    }
    assert!(n >= 4, "{n} studies");
}
