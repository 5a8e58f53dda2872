//! Cost against work (issue 21): how a study's frame time grows with each work axis it
//! sweeps (samples per ray, viewport pixels, volume voxels), the other settings held fixed.
//! For each such line of configurations: the log-log slope (1 where time is proportional to
//! the work, below 1 where a fixed part or better caching dilutes it), the straight-line fit
//! t = fixed + rate * work, and how far the measured points fall from that line (where the
//! cost is not linear).

use super::sweep::Row;
use std::collections::BTreeMap;
use std::fmt::Write;

/// What one configuration's work is along `axis` (None: not a work axis).
fn work(axis: &str, r: &Row) -> Option<f64> {
    let product =
        |dims: &str| -> Option<f64> { dims.split('x').map(|d| d.trim().parse::<f64>().ok()).product::<Option<f64>>() };
    match axis {
        "samples" => Some(r.samples as f64),
        "viewport" | "viewport.width" | "viewport.height" => product(&r.viewport),
        // "kind XxYxZ": the voxels.
        "dataset" => r.dataset.rsplit(' ').next().and_then(product),
        _ => None,
    }
}

/// The unit `work` counts along `axis`.
fn unit(axis: &str) -> &'static str {
    match axis {
        "samples" => "sample",
        "dataset" => "voxel",
        _ => "pixel",
    }
}

/// One line of configurations along a work axis, and its fits.
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    pub axis: String,
    /// The other settings, as `key=value` overrides.
    pub fixed: String,
    /// (work, frame median ms), by work.
    pub points: Vec<(f64, f64)>,
    /// Least-squares slope of log t against log work.
    pub log_slope: f64,
    /// t = intercept + rate * work, least squares.
    pub intercept_ms: f64,
    pub rate_ms: f64,
    /// The largest |measured - line| / measured over the points.
    pub worst_misfit: f64,
}

/// Least squares y = a + b x: (a, b).
fn fit(pts: &[(f64, f64)]) -> (f64, f64) {
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let b = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    (my - b * mx, b)
}

/// Every line along every work axis in `rows` (measured rows only) with at least two
/// different amounts of work.
pub fn lines(rows: &[&Row]) -> Vec<Line> {
    let mut out = Vec::new();
    let axes: Vec<String> = {
        let mut a: Vec<String> = rows
            .iter()
            .flat_map(|r| r.config.iter().filter_map(|c| c.split_once('=').map(|(k, _)| k.to_string())))
            .collect();
        a.sort();
        a.dedup();
        a
    };
    for axis in axes.iter().filter(|a| rows.first().is_some_and(|r| work(a, r).is_some())) {
        let mut groups: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
        for r in rows {
            let (Some(w), Some(f)) = (work(axis, r), r.frame_ms) else { continue };
            if !r.config.iter().any(|c| c.split_once('=').is_some_and(|(k, _)| k == axis)) {
                continue;
            }
            let rest: Vec<&str> = r
                .config
                .iter()
                .filter(|c| c.split_once('=').is_none_or(|(k, _)| k != axis))
                .map(String::as_str)
                .collect();
            let mut key = rest.join(" ");
            if axis == "dataset" {
                // A line along the volume's size keeps its kind: "bucky 64x64x64" -> bucky.
                let kind = r.dataset.rsplit_once(' ').map_or(r.dataset.as_str(), |(k, _)| k);
                key = format!("{key} ({kind})").trim_start().to_string();
            }
            groups.entry(key).or_default().push((w, f.median));
        }
        for (fixed, mut points) in groups {
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
            points.dedup_by(|a, b| a.0 == b.0);
            if points.len() < 2 || points.iter().any(|p| p.0 <= 0.0 || p.1 <= 0.0) {
                continue;
            }
            let logs: Vec<(f64, f64)> = points.iter().map(|p| (p.0.ln(), p.1.ln())).collect();
            let (_, log_slope) = fit(&logs);
            let (intercept_ms, rate_ms) = fit(&points);
            let worst_misfit =
                points.iter().map(|p| ((p.1 - (intercept_ms + rate_ms * p.0)) / p.1).abs()).fold(0.0, f64::max);
            out.push(Line { axis: axis.clone(), fixed, points, log_slope, intercept_ms, rate_ms, worst_misfit });
        }
    }
    out
}

/// The report's "Cost against work" section (empty when the study sweeps no work axis).
pub fn markdown(rows: &[&Row]) -> String {
    let lines = lines(rows);
    if lines.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "\n## Cost against work\n\nEach line holds every setting but one work axis fixed. Slope: the least-squares \
         slope of log time against log work (1: time proportional to work; below 1: a part that does not grow, \
         or better caching, dilutes it). Fit: the straight line time = fixed + rate x work, and the worst \
         distance of a measured point from it (large where the cost is not linear).\n\n\
         | work axis | other settings | work: ms | slope (log-log) | fit: fixed ms + rate | worst misfit |\n\
         |---|---|---|---|---|---|\n",
    );
    for l in &lines {
        let pts: Vec<String> = l.points.iter().map(|(w, t)| format!("{w:.0}: {t:.1}")).collect();
        let per = if l.axis == "samples" { 1.0 } else { 1e6 };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.2} | {:.1} ms + {:.4} ms per {}{} | {:.0}% |",
            l.axis,
            if l.fixed.is_empty() { "-" } else { &l.fixed },
            pts.join(", "),
            l.log_slope,
            l.intercept_ms,
            l.rate_ms * per,
            if per > 1.0 { "million " } else { "" },
            unit(&l.axis).to_string() + if per > 1.0 { "s" } else { "" },
            100.0 * l.worst_misfit
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::sweep::Stats;

    fn row(config: &[&str], samples: u32, viewport: &str, dataset: &str, ms: f64) -> Row {
        let mut r = crate::study::sweep::not_applicable(0, String::new());
        r.config = config.iter().map(|s| s.to_string()).collect();
        (r.samples, r.viewport, r.dataset) = (samples, viewport.into(), dataset.into());
        r.frame_ms = Some(Stats::of(&[ms]));
        r
    }

    #[test]
    fn a_proportional_cost_has_slope_one_and_no_fixed_part() {
        let rows: Vec<Row> = [128u32, 256, 512]
            .iter()
            .map(|&n| {
                row(&[&format!("samples={n}"), "technique=\"ios\""], n, "64x64", "bucky 32x32x32", n as f64 * 0.5)
            })
            .collect();
        let l = lines(&rows.iter().collect::<Vec<_>>());
        assert_eq!(l.len(), 1, "{l:?}");
        assert_eq!((l[0].axis.as_str(), l[0].fixed.as_str()), ("samples", "technique=\"ios\""));
        assert!((l[0].log_slope - 1.0).abs() < 1e-9 && l[0].intercept_ms.abs() < 1e-9 && l[0].worst_misfit < 1e-9);
        assert!((l[0].rate_ms - 0.5).abs() < 1e-12);
    }

    #[test]
    fn a_fixed_part_lowers_the_slope_and_a_bend_shows_as_misfit() {
        // 40 ms fixed + 1 ms per million pixels: slope below 1, the fit finds the 40 ms.
        let vp = [256u32, 512, 1024];
        let rows: Vec<Row> = vp
            .iter()
            .map(|&w| {
                let px = (w * w) as f64;
                row(
                    &[&format!("viewport={{ width = {w}, height = {w} }}")],
                    256,
                    &format!("{w}x{w}"),
                    "x 8x8x8",
                    40.0 + px * 1e-6,
                )
            })
            .collect();
        let l = lines(&rows.iter().collect::<Vec<_>>());
        assert_eq!(l.len(), 1);
        assert!(l[0].log_slope < 0.1, "{l:?}");
        assert!((l[0].intercept_ms - 40.0).abs() < 1e-6 && l[0].worst_misfit < 1e-9, "{l:?}");
        // Voxels: a cost that jumps past a cache size is not a line.
        let rows: Vec<Row> = [32u32, 64, 128, 256]
            .iter()
            .map(|&n| {
                let v = (n * n * n) as f64;
                let t = if n >= 128 { 4.0 * v * 1e-5 } else { v * 1e-5 };
                row(
                    &[&format!("dataset={{ kind = \"bucky\", size = {n} }}")],
                    256,
                    "64x64",
                    &format!("bucky {n}x{n}x{n}"),
                    t,
                )
            })
            .collect();
        let l = lines(&rows.iter().collect::<Vec<_>>());
        assert_eq!(l[0].axis, "dataset");
        assert!(l[0].worst_misfit > 0.5, "{l:?}");
        assert!(markdown(&rows.iter().collect::<Vec<_>>()).contains("| dataset | (bucky) | 32768: "));
    }

    #[test]
    fn axes_that_are_not_work_make_no_line() {
        let rows: Vec<Row> = ["ios", "oop"]
            .iter()
            .map(|t| row(&[&format!("technique=\"{t}\"")], 256, "64x64", "bucky 32x32x32", 10.0))
            .collect();
        assert!(lines(&rows.iter().collect::<Vec<_>>()).is_empty());
        assert_eq!(markdown(&rows.iter().collect::<Vec<_>>()), "");
    }
}
