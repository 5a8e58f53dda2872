//! Study outputs: results.csv, results.json, report.md with thesis-style tables (rows
//! dataset / viewport / samples, columns the techniques, cells ms and fps), and two PNG
//! plots: error against time with the Pareto front per dataset, and time against samples
//! per technique.

use super::sweep::{Outcome, Row};
use super::StudyError;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// `v` with `digits` decimals, or "-" where there is none (a cost study's error).
fn fixed(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.digits$}"))
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map(|v| v.to_string()).unwrap_or_default()
}

pub fn csv(o: &Outcome) -> String {
    let mut s = String::from(
        "index,config,technique,classification,dataset,viewport,samples,precision,volume_texture,frame_ms_median,frame_ms_min,frame_ms_max,frame_ms_iqr,cpu_submit_ms_median,fragment_invocations,occlusion_samples,samples_per_ray_mean,samples_per_ray_max,group_samples_per_ray_mean,lookups_per_ray_mean,group_lookups_per_ray_mean,rmse,rmse_same_sampling,psnr_db,max_abs,pct_over,rmse_covered,pct_over_covered,repeats,msamples_per_s,ceiling_msamples_per_s,fraction_of_ceiling,diff_image,note\n",
    );
    for r in &o.rows {
        let f = r.frame_ms;
        let frag: Option<u64> = r.passes.iter().map(|p| p.fragment_invocations).sum();
        let occ: Option<u64> = r.passes.iter().map(|p| p.occlusion_samples).sum();
        let cells = [
            r.index.to_string(),
            format!("\"{}\"", r.config.join(" ").replace('"', "'")),
            r.technique.clone(),
            r.classification.clone(),
            format!("\"{}\"", r.dataset),
            r.viewport.clone(),
            r.samples.to_string(),
            r.precision.clone(),
            r.volume_texture.clone(),
            opt(f.map(|f| format!("{:.4}", f.median))),
            opt(f.map(|f| format!("{:.4}", f.min))),
            opt(f.map(|f| format!("{:.4}", f.max))),
            opt(f.map(|f| format!("{:.4}", f.iqr))),
            opt(r.cpu_submit_ms.map(|f| format!("{:.4}", f.median))),
            opt(frag),
            opt(occ),
            opt(r.samples_per_ray_mean.map(|v| format!("{v:.2}"))),
            opt(r.samples_per_ray_max),
            opt(r.group_samples_per_ray_mean.map(|v| format!("{v:.2}"))),
            opt(r.lookups_per_ray_mean.map(|v| format!("{v:.2}"))),
            opt(r.group_lookups_per_ray_mean.map(|v| format!("{v:.2}"))),
            opt(r.rmse.map(|v| format!("{v:.6}"))),
            opt(r.rmse_same_sampling.map(|v| format!("{v:.6}"))),
            opt(r.psnr_db.map(|v| format!("{v:.2}"))),
            opt(r.max_abs.map(|v| format!("{v:.5}"))),
            opt(r.pct_over.map(|v| format!("{v:.3}"))),
            opt(r.rmse_covered.map(|v| format!("{v:.6}"))),
            opt(r.pct_over_covered.map(|v| format!("{v:.3}"))),
            r.repeats.to_string(),
            opt(r.msamples_per_s.map(|v| format!("{v:.3}"))),
            opt(r.ceiling_msamples_per_s.map(|v| format!("{v:.3}"))),
            opt(r.fraction_of_ceiling.map(|v| format!("{v:.3}"))),
            opt(r.diff_image.clone()),
            format!("\"{}\"", r.note.replace('"', "'")),
        ];
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

pub fn json(o: &Outcome) -> String {
    serde_json::to_string_pretty(
        &serde_json::json!({ "environment": o.env, "settings": o.settings, "results": o.rows }),
    )
    .expect("results serialise")
}

/// The thesis-style table: rows dataset / viewport / samples, columns technique and
/// classification (and precision where it varies), cells "ms (fps)".
pub fn thesis_table(rows: &[&Row]) -> String {
    // Columns: every swept key except those that make the rows (dataset, viewport, samples);
    // technique and classification lead when they are swept.
    let col = |r: &Row| {
        let mut parts: Vec<String> = vec![format!("{} {}", r.technique.to_uppercase(), r.classification)];
        for c in &r.config {
            let key = c.split('=').next().unwrap_or("");
            if ["technique", "classification", "samples"].contains(&key)
                || key.starts_with("dataset")
                || key.starts_with("viewport")
            {
                continue;
            }
            parts.push(c.replace('"', ""));
        }
        parts.join(" ")
    };
    let mut cols: Vec<String> = Vec::new();
    let mut table: BTreeMap<(String, String, u32), BTreeMap<String, String>> = BTreeMap::new();
    for r in rows {
        let Some(f) = r.frame_ms else { continue };
        let c = col(r);
        if !cols.contains(&c) {
            cols.push(c.clone());
        }
        let fps = if f.median > 0.0 { 1000.0 / f.median } else { f64::INFINITY };
        table
            .entry((r.dataset.clone(), r.viewport.clone(), r.samples))
            .or_default()
            .insert(c, format!("{:.1} ms ({fps:.1} fps)", f.median));
    }
    let mut s = format!("| dataset | viewport | samples | {} |\n", cols.join(" | "));
    s.push_str(&format!("|---|---|---|{}\n", "---|".repeat(cols.len())));
    for ((d, v, n), cells) in &table {
        let row: Vec<String> = cols.iter().map(|c| cells.get(c).cloned().unwrap_or_else(|| "n/a".into())).collect();
        s.push_str(&format!("| {d} | {v} | {n} | {} |\n", row.join(" | ")));
    }
    s
}

pub fn markdown(o: &Outcome, name: &str, plots: &[(String, Result<(), StudyError>)]) -> String {
    let e = &o.env;
    let mut s = format!("# Study: {name}\n\n");
    let _ = writeln!(
        s,
        "Measured on {} ({}, Vulkan {}, driver {}), CPU {} ({} cores), {} build, validation {}. \
         timestampPeriod {} ns, {} valid bits. Host load per core: {:.2} before, {:.2} after.\n",
        e.device,
        e.device_type,
        e.vulkan,
        e.driver,
        e.cpu,
        e.cores,
        e.build_profile,
        if e.validation { "on" } else { "off" },
        e.timestamp_period_ns,
        e.timestamp_valid_bits,
        e.load_before,
        e.load_after
    );
    let _ = writeln!(
        s,
        "## Method\n\nEach configuration renders W warm-up frames, then N timed frames. GPU time per pass and \
         per frame comes from timestamp queries (median, min, max, interquartile range), next to the CPU wall \
         time from submit to fence. The work counters do not depend on the clock: fragment-shader invocations \
         (pipeline statistics), occlusion samples, and samples per ray (IOS: the ray caster's own count, \
         which sees early termination, leaping and skipping; OOP and IOM: the f64 reference's count in the \
         same sampling model; IOM with TF skipping or leaping, whose culled passes that model does not follow: \
         not counted). IOS also counts what each ray's SIMD group ran (`subgroupMax` over the device's \
         subgroup: a loop runs until its longest lane ends, so time follows that count, not the ray's), and, \
         where it skips or leaps, each ray's look-ups of the skip map and the leap distance, the \
         acceleration's own work that the samples leave out. \
         Samples per second are reported against a ceiling: the device's trilinear fetch \
         throughput for the same volume, view and samples, measured by a plain IOS march with no \
         classification. Error is against the f64 CPU reference at the same viewport: RMSE, PSNR, max \
         absolute error, and the share of pixels off by more than 2/255; difference images carry a key \
         (black 0, white the maximum). A configuration whose spread (max - min) / median exceeds the study's \
         limit is repeated. The tool refuses to time on a loaded host unless forced.\n"
    );
    if e.device_type == "CPU" {
        let _ = writeln!(
            s,
            "**Caveat (lavapipe):** on a CPU device the timestamps are CPU clock readings taken after the queued \
             work is flushed; they include thread scheduling and other processes. Treat the times as \
             approximate and read them with the counters.\n"
        );
    }
    let _ = writeln!(
        s,
        "Error reference: {}. Frames: {} timed after {} warm-up.\n",
        match o.settings.reference {
            super::sweep::ReferenceKind::Converged =>
                format!(
                "a converged render (f64 reference, {} samples, IOS sampling, no early termination; pre-integration \
                 compared with its limit, post-classification; effects {}), which the techniques approximate; the \
                 column 'RMSE same' is against the f64 reference in each technique's own sampling (its \
                 implementation error)",
                o.settings.converged_samples,
                if o.settings.converge_effects {
                    "in their exact forms, e.g. local noise for a pre-computed block"
                } else {
                    "as configured"
                }
            ) + &converged_filter(&o.settings),
            super::sweep::ReferenceKind::Same => "the f64 reference in each technique's own sampling".to_string(),
            super::sweep::ReferenceKind::None =>
                "none (a cost study: `reference = \"none\"` measures time and counts only, so the error \
                 columns are empty; OOP and IOM, whose samples per ray come from the reference, show none)"
                    .to_string(),
        },
        o.settings.frames,
        o.settings.warmup
    );
    let measured: Vec<&Row> = o.rows.iter().filter(|r| r.frame_ms.is_some()).collect();
    let _ = writeln!(s, "## Frame time (thesis Tables 3.6-3.8 layout)\n\n{}", thesis_table(&measured));
    let _ = writeln!(
        s,
        "## All configurations\n\n| # | configuration | ms median (min-max, IQR) | submit ms | fragments | samples/ray mean (max; SIMD group's mean) [look-ups/ray; group's] | Msamples/s (% of fetch ceiling) | RMSE | RMSE same | PSNR dB | max | % > 2/255 | diff |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in &o.rows {
        match r.frame_ms {
            Some(f) => {
                let frag: Option<u64> = r.passes.iter().map(|p| p.fragment_invocations).sum();
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.2} ({:.2}-{:.2}, {:.2}) | {:.2} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                    r.index,
                    if r.config.is_empty() { "base".into() } else { r.config.join(" ") },
                    f.median,
                    f.min,
                    f.max,
                    f.iqr,
                    r.cpu_submit_ms.map(|c| c.median).unwrap_or(0.0),
                    opt(frag),
                    match (r.samples_per_ray_mean, r.samples_per_ray_max) {
                        (Some(m), Some(x)) => {
                            let group = r.group_samples_per_ray_mean.map(|g| format!("; {g:.1}")).unwrap_or_default();
                            let looks = match (r.lookups_per_ray_mean, r.group_lookups_per_ray_mean) {
                                (Some(l), Some(g)) => format!(" [{l:.1}; {g:.1}]"),
                                (Some(l), None) => format!(" [{l:.1}]"),
                                _ => String::new(),
                            };
                            format!("{m:.1} ({x}{group}){looks}")
                        }
                        _ => "-".into(),
                    },
                    match (r.msamples_per_s, r.fraction_of_ceiling) {
                        (Some(m), Some(f)) => format!("{m:.1} ({:.0}%)", 100.0 * f),
                        _ => "-".into(),
                    },
                    fixed(r.rmse, 5),
                    fixed(r.rmse_same_sampling, 5),
                    fixed(r.psnr_db, 1),
                    fixed(r.max_abs, 4),
                    fixed(r.pct_over, 2),
                    r.diff_image.clone().map(|d| format!("[{d}]({d})")).unwrap_or_default()
                );
            }
            None => {
                let _ = writeln!(s, "| {} | {} | {} | | | | | | | | | | |", r.index, r.config.join(" "), r.note);
            }
        }
    }
    let _ = write!(s, "{}", super::slopes::markdown(&measured));
    let _ = writeln!(s, "\n## Plots\n");
    for (p, r) in plots {
        match r {
            Ok(()) => {
                let _ = writeln!(s, "![{p}]({p})\n");
            }
            Err(e) => {
                let _ = writeln!(s, "{p}: not drawn ({e})\n");
            }
        }
    }
    s
}

fn colour(i: usize) -> RGBColor {
    let (r, g, b) = Palette99::pick(i).to_rgba().rgb();
    RGBColor(r, g, b)
}

/// Error (RMSE, log scale) against frame time, one point per configuration, the Pareto
/// front (lowest error for the time) of each dataset drawn as a line.
pub fn plot_error_vs_time(o: &Outcome, path: &Path) -> Result<(), StudyError> {
    let pts: Vec<&Row> = o.rows.iter().filter(|r| r.frame_ms.is_some() && r.rmse.is_some()).collect();
    if pts.is_empty() {
        return Err(StudyError::NothingToPlot);
    }
    let xs: Vec<f64> = pts.iter().map(|r| r.frame_ms.unwrap().median).collect();
    let ys: Vec<f64> = pts.iter().map(|r| r.rmse.unwrap().max(1e-7)).collect();
    let (x0, x1) = (0.0, xs.iter().copied().fold(0.0, f64::max) * 1.1 + 1e-3);
    let (y0, y1) = (ys.iter().copied().fold(1.0, f64::min) / 2.0, ys.iter().copied().fold(0.0, f64::max) * 2.0);
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("error vs time (Pareto front per dataset)", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, (y0..y1).log_scale())?;
    chart.configure_mesh().x_desc("frame GPU time, ms (median)").y_desc("RMSE vs f64 reference").draw()?;
    let mut techs: Vec<String> = pts.iter().map(|r| format!("{} {}", r.technique, r.classification)).collect();
    techs.sort();
    techs.dedup();
    for (ti, t) in techs.iter().enumerate() {
        let c = colour(ti);
        let series: Vec<(f64, f64)> = pts
            .iter()
            .zip(xs.iter().zip(&ys))
            .filter(|(r, _)| &format!("{} {}", r.technique, r.classification) == t)
            .map(|(_, (x, y))| (*x, *y))
            .collect();
        chart
            .draw_series(series.iter().map(|p| Circle::new(*p, 5, c.filled())))?
            .label(t.clone())
            .legend(move |(x, y)| Circle::new((x, y), 5, c.filled()));
    }
    let mut datasets: Vec<&str> = pts.iter().map(|r| r.dataset.as_str()).collect();
    datasets.sort();
    datasets.dedup();
    for d in datasets {
        let mut front: Vec<(f64, f64)> =
            pts.iter().zip(xs.iter().zip(&ys)).filter(|(r, _)| r.dataset == d).map(|(_, (x, y))| (*x, *y)).collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut best = f64::INFINITY;
        front.retain(|p| {
            let keep = p.1 < best;
            if keep {
                best = p.1;
            }
            keep
        });
        chart.draw_series(LineSeries::new(front, BLACK.stroke_width(1)))?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    Ok(root.present()?)
}

/// Frame time against samples, one line per technique and classification.
pub fn plot_time_vs_samples(o: &Outcome, path: &Path) -> Result<(), StudyError> {
    let pts: Vec<&Row> = o.rows.iter().filter(|r| r.frame_ms.is_some()).collect();
    if pts.is_empty() {
        return Err(StudyError::NothingToPlot);
    }
    let x1 = pts.iter().map(|r| r.samples).max().unwrap_or(1) as f64 * 1.1;
    let y1 = pts.iter().map(|r| r.frame_ms.unwrap().median).fold(0.0, f64::max) * 1.1 + 1e-3;
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("time vs samples", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..x1, 0.0..y1)?;
    chart.configure_mesh().x_desc("samples").y_desc("frame GPU time, ms (median)").draw()?;
    let mut groups: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for r in &pts {
        groups
            .entry(format!("{} {} {} {}", r.technique, r.classification, r.viewport, r.precision))
            .or_default()
            .push((r.samples as f64, r.frame_ms.unwrap().median));
    }
    for (i, (k, mut v)) in groups.into_iter().enumerate() {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        let c = colour(i);
        chart
            .draw_series(LineSeries::new(v.clone(), c.stroke_width(2)))?
            .label(k)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        chart.draw_series(v.iter().map(|p| Circle::new(*p, 4, c.filled())))?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    Ok(root.present()?)
}

/// Write every output into `dir`; returns the plot results for the caller to report.
pub fn write_all(o: &Outcome, name: &str, dir: &Path) -> std::io::Result<Vec<(String, Result<(), StudyError>)>> {
    std::fs::write(dir.join("results.csv"), csv(o))?;
    std::fs::write(dir.join("results.json"), json(o))?;
    let plots = vec![
        ("error-vs-time.png".to_string(), plot_error_vs_time(o, &dir.join("error-vs-time.png"))),
        ("time-vs-samples.png".to_string(), plot_time_vs_samples(o, &dir.join("time-vs-samples.png"))),
    ];
    std::fs::write(dir.join("report.md"), markdown(o, name, &plots))?;
    Ok(plots)
}

/// The converged render's reconstruction and gradient where the study fixes them.
fn converged_filter(s: &super::sweep::Settings) -> String {
    let mut v = Vec::new();
    // The values as a scene file spells them.
    let name = |v: toml::Value| v.as_str().unwrap_or_default().to_string();
    if let Some(r) = s.converged_reconstruction {
        let r = toml::Value::try_from(r).map(name).unwrap_or_default();
        v.push(format!("reconstruction {r} (B = C = 1/3 where tricubic)"));
    }
    if let Some(g) = s.converged_gradient {
        v.push(format!("gradient {}", toml::Value::try_from(g).map(name).unwrap_or_default()));
    }
    if v.is_empty() {
        String::new()
    } else {
        format!("; the converged render with {} for every configuration", v.join(" and "))
    }
}
