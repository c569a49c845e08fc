//! `cargo xtask report DIR`: one self-contained `report.html` for a finished output directory.
//!
//! The page is built only from the files the command already wrote — `result.json`,
//! `run.json`, `history.csv`, `pareto.csv`, `sensitivity/*` (optimise), `calibration.json`
//! (calibrate), `summary.json` and `indices*.csv` (sensitivity), `metrics.json` (simulate) —
//! so rebuilding it from a copied directory gives the same page. The SVG plots are inlined, the
//! CSS is inline, there is no JavaScript and no link or resource outside the page itself: the
//! directory can be moved to another machine and the page still opens.
//!
//! Key numbers carry `data-key` (what they are) and `data-value` (the exact value, Rust's
//! shortest round-trip form) attributes; the text shows them with [`fmt_num`].

use std::{
    fmt::Write as _,
    path::{Path, PathBuf},
};

use anyhow::Context;
use serde_json::Value;

use crate::output::{input_error, write_atomic};

/// Flags of `cargo xtask report`.
#[derive(Debug, clap::Args)]
pub(crate) struct ReportArgs {
    /// A finished output directory of optimise, calibrate, sensitivity or simulate.
    #[arg(value_name = "DIR")]
    dir: PathBuf,
}

/// Runs `cargo xtask report DIR`.
pub(crate) fn run(args: ReportArgs) -> anyhow::Result<()> {
    if !args.dir.is_dir() {
        return Err(crate::output::input_error(format!(
            "{}: not a directory; give an output directory of simulate, calibrate, sensitivity \
             or optimise",
            args.dir.display()
        )));
    }
    let _lock = crate::output::lock_output_dir(&args.dir, "DIR")?;
    let path = write_report(&args.dir)?;
    println!("report: {}", path.display());
    Ok(())
}

/// Which command wrote an output directory, detected from its files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// `optimise`: `result.json` and `run.json`.
    Optimise,
    /// `calibrate`: `calibration.json`.
    Calibrate,
    /// `sensitivity` (with or without `--vehicle`): `summary.json` and `indices.csv`.
    Sensitivity,
    /// `simulate`: `metrics.json`.
    Simulate,
}

impl Kind {
    /// The command's name.
    fn command(self) -> &'static str {
        match self {
            Self::Optimise => "optimise",
            Self::Calibrate => "calibrate",
            Self::Sensitivity => "sensitivity",
            Self::Simulate => "simulate",
        }
    }
}

/// Detects the command that wrote `dir`; bad input (exit 2) when `dir` is not an output
/// directory.
pub(crate) fn detect(dir: &Path) -> anyhow::Result<Kind> {
    if !dir.is_dir() {
        return Err(input_error(format!("{}: no such directory", dir.display())));
    }
    let has = |name: &str| dir.join(name).is_file();
    if has("result.json") && has("run.json") {
        Ok(Kind::Optimise)
    } else if has("calibration.json") {
        Ok(Kind::Calibrate)
    } else if has("summary.json") && has("indices.csv") {
        Ok(Kind::Sensitivity)
    } else if has("metrics.json") {
        Ok(Kind::Simulate)
    } else {
        Err(input_error(format!(
            "{}: not an output directory of optimise, calibrate, sensitivity or simulate (none \
             of result.json + run.json, calibration.json, summary.json + indices.csv, \
             metrics.json)",
            dir.display()
        )))
    }
}

/// Builds `DIR/report.html` from the files in `dir` and writes it atomically; returns its path.
pub(crate) fn write_report(dir: &Path) -> anyhow::Result<PathBuf> {
    let kind = detect(dir)?;
    let html = render(dir, kind)?;
    let path = dir.join("report.html");
    write_atomic(&path, html.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}

/// Escapes text for HTML element content and attribute values.
pub(crate) fn esc(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// How the page shows a number: 4 decimals for moderate magnitudes, else 4 significant digits
/// in scientific notation; "n/a" when not finite.
pub(crate) fn fmt_num(v: f64) -> String {
    if !v.is_finite() {
        "n/a".to_owned()
    } else if v == 0.0 || (0.01..1e5).contains(&v.abs()) {
        format!("{v:.4}")
    } else {
        format!("{v:.3e}")
    }
}

/// A table cell with a key number: `data-key`, exact `data-value` and the formatted text.
fn num_cell(key: &str, v: f64) -> String {
    format!("<td class=\"num\" data-key=\"{}\" data-value=\"{v}\">{}</td>", esc(key), fmt_num(v))
}

/// A table cell with a number that is not checked against a source file.
fn plain_num(v: f64) -> String {
    format!("<td class=\"num\">{}</td>", fmt_num(v))
}

/// A text table cell, escaped.
fn text_cell(text: &str) -> String {
    format!("<td>{}</td>", esc(text))
}

/// Reads and parses a JSON file of `dir`.
fn read_json(dir: &Path, name: &str) -> anyhow::Result<Value> {
    let path = dir.join(name);
    let text = crate::pipeline::input::read_text(&path)?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

/// Reads a JSON file of `dir` if it exists.
fn read_json_opt(dir: &Path, name: &str) -> anyhow::Result<Option<Value>> {
    if dir.join(name).is_file() { read_json(dir, name).map(Some) } else { Ok(None) }
}

/// A CSV file: header and rows of text fields (the pipelines write no quoted fields).
struct Csv {
    /// Column names.
    header: Vec<String>,
    /// Rows.
    rows: Vec<Vec<String>>,
}

impl Csv {
    /// The index of column `name`.
    fn col(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
}

/// Reads a CSV file of `dir` if it exists.
fn read_csv_opt(dir: &Path, name: &str) -> anyhow::Result<Option<Csv>> {
    let path = dir.join(name);
    if !path.is_file() {
        return Ok(None);
    }
    let text = crate::pipeline::input::read_text(&path)?;
    let mut lines = text.lines().filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
    let header = lines.next().map(split_csv).unwrap_or_default();
    Ok(Some(Csv { header, rows: lines.map(split_csv).collect() }))
}

/// Splits one CSV line into fields.
fn split_csv(line: &str) -> Vec<String> {
    line.split(',').map(|f| f.trim().to_owned()).collect()
}

/// An SVG file of `dir`, ready to inline (anything before `<svg` dropped), if it exists.
fn inline_svg(dir: &Path, name: &str) -> anyhow::Result<Option<String>> {
    let path = dir.join(name);
    if !path.is_file() {
        return Ok(None);
    }
    let text = crate::pipeline::input::read_text(&path)?;
    let start =
        text.find("<svg").with_context(|| format!("{}: no <svg> element", path.display()))?;
    // Inside HTML the SVG namespace is implied; dropping the attribute leaves the page
    // without a single URL.
    let svg = text[start..].replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1);
    anyhow::ensure!(
        !svg.contains("<script") && !svg.contains("href="),
        "{}: scripts or links in a plot",
        path.display()
    );
    Ok(Some(svg))
}

/// The page being built.
struct Page {
    /// HTML of the body so far.
    body: String,
    /// Warnings, in words.
    warnings: Vec<String>,
}

impl Page {
    /// Opens a section with a heading.
    fn section(&mut self, id: &str, title: &str) {
        let _ = writeln!(self.body, "<section id=\"{}\"><h2>{}</h2>", esc(id), esc(title));
    }

    /// Closes a section.
    fn end(&mut self) {
        self.body.push_str("</section>\n");
    }

    /// A paragraph of escaped text.
    fn para(&mut self, text: &str) {
        let _ = writeln!(self.body, "<p>{}</p>", esc(text));
    }

    /// A table with escaped header cells and pre-built row HTML.
    fn table(&mut self, header: &[&str], rows: &[String]) {
        self.body.push_str("<table><thead><tr>");
        for h in header {
            let _ = write!(self.body, "<th>{}</th>", esc(h));
        }
        self.body.push_str("</tr></thead><tbody>\n");
        for row in rows {
            let _ = writeln!(self.body, "<tr>{row}</tr>");
        }
        self.body.push_str("</tbody></table>\n");
    }

    /// Inlines the plots that exist, each in a figure with its file name as caption.
    fn plots(&mut self, dir: &Path, names: &[&str]) -> anyhow::Result<()> {
        for name in names {
            if let Some(svg) = inline_svg(dir, name)? {
                let _ = writeln!(
                    self.body,
                    "<figure>{svg}<figcaption>{}</figcaption></figure>",
                    esc(name)
                );
            }
        }
        Ok(())
    }

    /// A JSON value as an indented block.
    fn json_block(&mut self, value: &Value) {
        let text = serde_json::to_string_pretty(value).unwrap_or_default();
        let _ = writeln!(self.body, "<pre>{}</pre>", esc(&text));
    }
}

/// A number field of a JSON value (NaN when missing).
fn f(value: &Value, key: &str) -> f64 {
    value.get(key).and_then(Value::as_f64).unwrap_or(f64::NAN)
}

/// A JSON value as short text (strings unquoted).
fn text_of(value: &Value) -> String {
    match value {
        Value::String(s) => s.clone(),
        Value::Null => "none".to_owned(),
        other => other.to_string(),
    }
}

/// The page's CSS.
const CSS: &str = "body{font-family:sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;\
color:#222}h1{font-size:1.6em}h2{border-bottom:2px solid #1f77b4;padding-bottom:.2em;\
margin-top:1.6em}table{border-collapse:collapse;margin:.6em 0}th,td{border:1px solid #ccc;\
padding:.25em .6em;text-align:left}td.num{text-align:right;font-variant-numeric:tabular-nums}\
thead th{background:#eef3f8}figure{margin:1em 0}figure svg{max-width:100%;height:auto;\
border:1px solid #ddd}figcaption{color:#666;font-size:.9em}pre{background:#f6f6f6;\
padding:.6em;overflow-x:auto;font-size:.85em}.warn li{color:#8a4b00}.better{color:#1a7f37}\
.worse{color:#b42318}";

/// Renders the page for `dir`, written by `kind`.
fn render(dir: &Path, kind: Kind) -> anyhow::Result<String> {
    let mut page = Page { body: String::new(), warnings: Vec::new() };
    match kind {
        Kind::Optimise => optimise(dir, &mut page)?,
        Kind::Calibrate => calibrate(dir, &mut page)?,
        Kind::Sensitivity => sensitivity(dir, &mut page, None)?,
        Kind::Simulate => simulate(dir, &mut page)?,
    }
    let mut html =
        String::from("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">");
    let title = format!("monorail {} report", kind.command());
    let _ = write!(
        html,
        "<meta name=\"viewport\" content=\"width=device-width\"><title>{t}</title>\
         <style>{CSS}</style></head>\n<body>\n<h1>{t}</h1>\n",
        t = esc(&title)
    );
    let dir_name = dir
        .canonicalize()
        .ok()
        .and_then(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_default();
    let _ = writeln!(
        html,
        "<p>Output directory <code>{}</code>, written by <code>cargo xtask {}</code>; rebuild \
         this page with <code>cargo xtask report DIR</code>.</p>",
        esc(&dir_name),
        kind.command()
    );
    html.push_str("<section id=\"warnings\"><h2>Warnings</h2>\n");
    if page.warnings.is_empty() {
        html.push_str("<p>None.</p>\n");
    } else {
        html.push_str("<ul class=\"warn\">\n");
        for w in &page.warnings {
            let _ = writeln!(html, "<li>{}</li>", esc(w));
        }
        html.push_str("</ul>\n");
    }
    html.push_str("</section>\n");
    html.push_str(&page.body);
    html.push_str("</body></html>\n");
    Ok(html)
}

/// The optimise page: summary, parameters, constraints, convergence, Sobol, Pareto, provenance.
fn optimise(dir: &Path, page: &mut Page) -> anyhow::Result<()> {
    let result = read_json(dir, "result.json")?;
    let run = read_json(dir, "run.json")?;
    page.section("summary", "Summary");
    page.para(
        "ob (Eq. 37) and the normalised metrics g1-g4 (Eqs. 33-36) of the best vehicle; the \
         baseline is 1 by construction, so lower is better.",
    );
    let labels = [
        ("ob", "ob (weighted objective)", "ob"),
        ("g1", "g1 Sperling", "sperling"),
        ("g2", "g2 wear", "wear"),
        ("g3", "g3 noise", "noise"),
        ("g4", "g4 stress", "stress"),
    ];
    let weights: Vec<f64> = result["weights"]
        .as_array()
        .map(|w| w.iter().filter_map(Value::as_f64).collect())
        .unwrap_or_default();
    let mut rows = Vec::new();
    for (idx, (key, label, improvement_key)) in labels.iter().enumerate() {
        let weight =
            if idx == 0 { f64::NAN } else { weights.get(idx - 1).copied().unwrap_or(f64::NAN) };
        let improvement = f(&result["improvement_percent"], improvement_key);
        rows.push(format!(
            "{}{}<td class=\"num\">1</td>{}{}",
            text_cell(label),
            if idx == 0 {
                "<td></td>".to_owned()
            } else {
                num_cell(&format!("weights.{}", idx - 1), weight)
            },
            num_cell(key, f(&result, key)),
            num_cell(&format!("improvement_percent.{improvement_key}"), improvement),
        ));
    }
    page.table(&["quantity", "weight", "before", "after", "improvement, %"], &rows);
    let before = result["metrics_before"].as_array().cloned().unwrap_or_default();
    let after = result["metrics_after"].as_array().cloned().unwrap_or_default();
    let metrics = [
        ("lateral_sperling", "lateral Sperling W_y", "-"),
        ("vertical_sperling", "vertical Sperling W_z", "-"),
        ("sperling_sum", "Sperling sum", "-"),
        ("wear_n_per_m2", "wear index sum", "N/m²"),
        ("noise_db", "noise level sum", "dB"),
        ("stress_pa", "stress sum", "Pa"),
    ];
    for (i, (b, a)) in before.iter().zip(&after).enumerate() {
        let _ = writeln!(
            page.body,
            "<h3>Metrics on track seed {}</h3>",
            esc(&text_of(&b["track_seed"]))
        );
        let rows: Vec<String> = metrics
            .iter()
            .map(|(key, label, unit)| {
                let (vb, va) = (f(b, key), f(a, key));
                let change = if vb != 0.0 { 100.0 * (va - vb) / vb } else { f64::NAN };
                format!(
                    "{}{}{}{}{}",
                    text_cell(label),
                    text_cell(unit),
                    num_cell(&format!("metrics_before.{i}.{key}"), vb),
                    num_cell(&format!("metrics_after.{i}.{key}"), va),
                    plain_num(change)
                )
            })
            .collect();
        page.table(&["metric", "unit", "before", "after", "change, %"], &rows);
    }
    page.plots(dir, &["metrics_before_after.svg"])?;
    page.end();

    page.section("parameters", "Parameters changed");
    page.para("Correction exponents x (k = 10^x k0, Eq. 21) and the physical values they give.");
    let x_ranges = parameter_ranges(&run);
    let mut rows = Vec::new();
    for (i, p) in result["parameters"].as_array().cloned().unwrap_or_default().iter().enumerate() {
        let name = text_of(&p["name"]);
        let x = f(p, "x");
        if let Some(&(lo, hi)) = x_ranges.iter().find(|(n, _)| *n == name).map(|(_, r)| r) {
            let tol = 1e-6 * (hi - lo).abs().max(1e-12);
            if (x - lo).abs() <= tol || (x - hi).abs() <= tol {
                page.warnings.push(format!(
                    "{name} ended at the bound of its range [{lo}, {hi}] (x = {}): the bound is \
                     active, a wider range might improve ob further.",
                    fmt_num(x)
                ));
            }
        }
        rows.push(format!(
            "{}{}{}{}{}{}",
            text_cell(&name),
            text_cell(&text_of(&p["unit"])),
            num_cell(&format!("parameters.{i}.x"), x),
            num_cell(&format!("parameters.{i}.factor"), f(p, "factor")),
            num_cell(&format!("parameters.{i}.before"), f(p, "before")),
            num_cell(&format!("parameters.{i}.after"), f(p, "after")),
        ));
    }
    page.table(&["parameter", "unit", "x", "factor 10^x", "before", "after"], &rows);
    page.end();

    page.section("constraints", "Constraints");
    let limits = &run["config"]["constraints"]["max_static_deflection_m"];
    let mut rows = Vec::new();
    for (kind, field) in [("driving", "driving_m"), ("guide", "guide_m"), ("stable", "stable_m")] {
        let limit = limits.get(kind).and_then(Value::as_f64);
        let b = f(&result["static_deflection_before"], field);
        let a = f(&result["static_deflection_after"], field);
        let margin = limit.map_or(f64::NAN, |l| l - a);
        if let Some(l) = limit
            && margin <= 0.02 * l
        {
            page.warnings.push(format!(
                "The static deflection limit of the {kind} wheels is active: {} m of {} m used.",
                fmt_num(a),
                fmt_num(l)
            ));
        }
        rows.push(format!(
            "{}{}{}{}{}",
            text_cell(&format!("{kind} wheels")),
            num_cell(&format!("static_deflection_before.{field}"), b),
            num_cell(&format!("static_deflection_after.{field}"), a),
            limit.map_or_else(|| text_cell("no limit"), plain_num),
            limit.map_or_else(|| text_cell(""), |_| plain_num(margin)),
        ));
    }
    page.para("Largest static tyre deflection, m (a constraint only where a limit is set).");
    page.table(&["wheels", "before, m", "after, m", "limit, m", "margin, m"], &rows);
    constraint_table(page, &result);
    page.end();

    page.section("convergence", "Convergence");
    let levels = read_csv_opt(dir, "history.csv")?.map_or(0, |c| c.rows.len());
    if run["annealing"]["algorithm"].as_str() == Some("efficient") {
        page.para(&format!(
            "The efficient optimiser (generalised simulated annealing with restarts and a local \
             search): {levels} iterations recorded in history.csv."
        ));
        page.plots(dir, &["convergence.svg"])?;
    } else {
        page.para(&format!("{levels} temperature levels recorded in history.csv."));
        if levels == 0 {
            page.warnings.push(
                "No temperature level completed (history.csv is empty): the budget ran out \
                 during the starts and probes, so the convergence plots show no annealing."
                    .to_owned(),
            );
        }
        page.plots(
            dir,
            &[
                "objective_vs_inverse_temperature.svg",
                "best_vs_inverse_temperature.svg",
                "path_vs_inverse_temperature.svg",
            ],
        )?;
    }
    page.end();

    page.section("per-wheel", "Per-wheel and per-component results");
    page.plots(
        dir,
        &[
            "sperling_before_after.svg",
            "wear_before_after.svg",
            "stress_before_after.svg",
            "noise_before_after.svg",
        ],
    )?;
    page.end();

    let selected: Vec<String> = run["selected_parameters"]
        .as_array()
        .map(|a| a.iter().map(text_of).collect())
        .unwrap_or_default();
    let sens = dir.join("sensitivity");
    if sens.join("indices.csv").is_file() {
        sensitivity(&sens, page, Some(&selected))?;
    } else {
        page.section("sobol", "Sobol ranking");
        page.para("No Sobol step ran: the parameters were given in the configuration.");
        page.end();
    }

    pareto(dir, page, &selected)?;
    provenance(&run, &result, page);
    Ok(())
}

/// Each parameter's x-range from run.json's selection bounds (only those set explicitly).
/// The duty cycle's constraints at the optimum: the margin on the search's draws (against the
/// limits tightened by the search allowance) and on the hold-out draws (nominal limits), with
/// a warning for every violated or active one and for a hold-out ob far from the search's.
fn constraint_table(page: &mut Page, result: &Value) {
    let Some(search) = result["constraints"].as_array().filter(|c| !c.is_empty()) else {
        return;
    };
    let holdout = &result["holdout"];
    let held = holdout["constraints"].as_array();
    let margin_cell = |key: String, c: &Value| match c["margin"].as_f64() {
        Some(m) => num_cell(&key, m),
        None => text_cell("not judged"),
    };
    let mut rows = Vec::new();
    for (i, c) in search.iter().enumerate() {
        let name = text_of(&c["name"]);
        let h = held.and_then(|h| h.get(i));
        let status = match (c["satisfied"].as_bool(), h.and_then(|h| h["satisfied"].as_bool())) {
            (Some(false), _) => "violated in the search",
            (_, Some(false)) => "VIOLATED on the hold-out draws",
            _ if c["active"] == true => "active",
            _ => "",
        };
        if !status.is_empty() && status != "active" {
            page.warnings.push(format!("Constraint {name}: {status}."));
        }
        rows.push(format!(
            "{}{}{}{}{}",
            text_cell(&name),
            text_cell(&text_of(&c["limits"])),
            margin_cell(format!("constraints.{i}.margin"), c),
            h.map_or_else(
                || text_cell("no hold-out"),
                |h| { margin_cell(format!("holdout.constraints.{i}.margin"), h) }
            ),
            text_cell(status),
        ));
    }
    page.para(
        "Constraint margins (limit − value)/limit of the best design: ≥ 0 satisfied. The search \
         holds designs to limits tightened by its allowance; the hold-out check re-runs the \
         design on unseen track draws against the nominal limits. \"not judged\": no scenario \
         of the duty cycle decides it.",
    );
    page.table(&["constraint", "what it limits", "search margin", "hold-out margin", ""], &rows);
    if let (Some(ob), Some(change)) =
        (holdout["ob"].as_f64(), holdout["ob_relative_change"].as_f64())
    {
        page.para(&format!(
            "Hold-out check on track seeds {}: ob = {} ({:+.1} % from the search's), every \
             scenario re-run.",
            holdout["track_seeds"],
            fmt_num(ob),
            1e2 * change
        ));
        if change.abs() > 0.05 {
            page.warnings.push(format!(
                "The hold-out ob differs from the search's by {:+.1} %: the optimum is tuned to \
                 the search's track draw.",
                1e2 * change
            ));
        }
    }
}

fn parameter_ranges(run: &Value) -> Vec<(String, (f64, f64))> {
    run["config"]["selection"]["bounds"]
        .as_object()
        .map(|b| {
            b.iter()
                .filter_map(|(name, r)| {
                    let r = r.as_array()?;
                    Some((name.clone(), (r.first()?.as_f64()?, r.get(1)?.as_f64()?)))
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The Pareto set of pareto.csv as a table: the scores, and the x of the optimised
/// parameters only (the other catalogue parameters stay at the baseline).
fn pareto(dir: &Path, page: &mut Page, selected: &[String]) -> anyhow::Result<()> {
    let Some(csv) = read_csv_opt(dir, "pareto.csv")? else { return Ok(()) };
    page.section("pareto", "Pareto set");
    page.para(&format!(
        "{} evaluated vehicles that no other evaluated vehicle beats in all of g1-g4 \
         (pareto.csv; x = log10 of the correction factor of each optimised parameter).",
        csv.rows.len()
    ));
    let keep: Vec<usize> = csv
        .header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.strip_prefix("x_").is_none_or(|n| selected.iter().any(|s| s == n)))
        .map(|(i, _)| i)
        .collect();
    let header: Vec<&str> = keep.iter().map(|&i| csv.header[i].as_str()).collect();
    const MAX_ROWS: usize = 100;
    let rows: Vec<String> = csv
        .rows
        .iter()
        .take(MAX_ROWS)
        .map(|r| {
            keep.iter()
                .map(|&i| {
                    let c = r.get(i).map_or("", String::as_str);
                    c.parse::<f64>().map_or_else(|_| text_cell(c), plain_num)
                })
                .collect::<String>()
        })
        .collect();
    page.table(&header, &rows);
    if csv.rows.len() > MAX_ROWS {
        page.para(&format!(
            "… the first {MAX_ROWS} of {} rows; all are in pareto.csv.",
            csv.rows.len()
        ));
    }
    page.end();
    Ok(())
}

/// Configuration and provenance of an optimise run, and warnings from run.json.
fn provenance(run: &Value, result: &Value, page: &mut Page) {
    let ev = &run["evaluations"];
    let total = f(ev, "total");
    let filtered = f(ev, "divergent_filtered");
    if filtered > 0.0 {
        page.warnings.push(format!(
            "{filtered} of {total} evaluations diverged or broke a constraint and were filtered \
             out (examples in run.json)."
        ));
    }
    let stop = text_of(&run["annealing"]["stop_reason"]);
    // The efficient optimiser is sized by its budget: running it out is its normal end.
    let normal_end = if run["annealing"]["algorithm"].as_str() == Some("efficient") {
        "EvaluationBudget"
    } else {
        "FinalTemperature"
    };
    if stop != normal_end {
        let why = match stop.as_str() {
            "EvaluationBudget" => "the evaluation budget (annealing.max_evaluations) ran out",
            "Stagnation" => "the best ob stopped improving",
            "TargetReached" => "the target value was reached",
            _ => stop.as_str(),
        };
        page.warnings.push(format!(
            "The optimiser stopped because {why}, not at its normal end: the result may not be \
             converged; a larger budget may find a better vehicle."
        ));
    }
    if f(result, "ob") >= 1.0 {
        page.warnings.push("No vehicle better than the baseline was found (ob = 1).".to_owned());
    }
    let seeds = result["track_seeds"].as_array().map_or(0, Vec::len);
    if seeds <= 1 {
        page.warnings.push(
            "Every evaluation drove on one irregularity realisation: the improvement is \
             measured on that track only; add track seeds to check it carries over."
                .to_owned(),
        );
    }
    if let Some(from) = run["resumed_from"].as_str() {
        page.warnings.push(format!("The run was resumed from a checkpoint ({from})."));
    }
    if run["version"] != run["started_with_version"] {
        page.warnings.push(format!(
            "The run was started with version {} and finished with {}.",
            text_of(&run["started_with_version"]),
            text_of(&run["version"])
        ));
    }
    page.section("provenance", "Configuration and provenance");
    let wall = &run["wall_time_s"];
    let rows: Vec<String> = [
        ("version", text_of(&run["version"])),
        ("started with version", text_of(&run["started_with_version"])),
        ("seed", text_of(&run["seed"])),
        ("track seeds", text_of(&run["track_seeds"])),
        ("threads", text_of(&run["threads"])),
        ("vehicle", text_of(&run["vehicle"])),
        ("selection method", text_of(&result["selection_method"])),
        ("selected parameters", text_of(&run["selected_parameters"])),
        ("evaluations", text_of(ev)),
        ("annealing", text_of(&run["annealing"])),
        ("evaluations per second", fmt_num(f(run, "evaluations_per_s"))),
        ("wall time, s", text_of(wall)),
    ]
    .iter()
    .map(|(k, v)| format!("{}{}", text_cell(k), text_cell(v)))
    .collect();
    page.table(&["field", "value"], &rows);
    page.body.push_str("<h3>Resolved configuration</h3>\n");
    page.json_block(&run["config"]);
    page.end();
}

/// The Sobol section from a sensitivity directory (`summary.json`, `indices*.csv`,
/// `total_effect.svg`); `selected` marks the parameters optimise went on with.
fn sensitivity(dir: &Path, page: &mut Page, selected: Option<&[String]>) -> anyhow::Result<()> {
    let summary = read_json_opt(dir, "summary.json")?.unwrap_or(Value::Null);
    page.section("sobol", "Sobol ranking");
    let prefix = if selected.is_some() { "sensitivity/" } else { "" };
    page.para(&format!(
        "Sobol' indices of the primary output (ob) from {prefix}indices.csv, ranked by the \
         total effect ST; ± the bootstrap confidence half-widths (N = {}, {} model runs).",
        text_of(&summary["n_base"]),
        text_of(&summary["n_runs"])
    ));
    for w in summary["warnings"].as_array().cloned().unwrap_or_default() {
        page.warnings.push(format!("Sobol step: {}", text_of(&w)));
    }
    if f(&summary, "n_dropped_blocks") > 0.0 {
        page.warnings.push(format!(
            "Sobol step: {} Saltelli blocks were dropped after failed runs.",
            text_of(&summary["n_dropped_blocks"])
        ));
    }
    let Some(csv) = read_csv_opt(dir, "indices.csv")? else {
        page.end();
        return Ok(());
    };
    let cols = ["name", "S1", "S1_conf", "ST", "ST_conf"].map(|c| csv.col(c));
    let [Some(name), Some(s1), Some(s1c), Some(st), Some(stc)] = cols else {
        return Err(anyhow::anyhow!(
            "{}: expected columns name,S1,S1_conf,ST,ST_conf",
            dir.join("indices.csv").display()
        ));
    };
    let num =
        |r: &[String], c: usize| r.get(c).and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN);
    let mut order: Vec<&Vec<String>> = csv.rows.iter().collect();
    order.sort_by(|a, b| num(b, st).total_cmp(&num(a, st)));
    let mut header = vec!["rank", "parameter", "ST", "± ST", "S1", "± S1"];
    if selected.is_some() {
        header.push("optimised");
    }
    let rows: Vec<String> = order
        .iter()
        .enumerate()
        .map(|(rank, r)| {
            let n = r.get(name).cloned().unwrap_or_default();
            let mut row = format!(
                "<td class=\"num\">{}</td>{}{}{}{}{}",
                rank + 1,
                text_cell(&n),
                plain_num(num(r, st)),
                plain_num(num(r, stc)),
                plain_num(num(r, s1)),
                plain_num(num(r, s1c))
            );
            if let Some(sel) = selected {
                row.push_str(&text_cell(if sel.contains(&n) { "yes" } else { "" }));
            }
            row
        })
        .collect();
    page.table(&header, &rows);
    page.plots(dir, &["total_effect.svg"])?;
    page.end();
    Ok(())
}

/// The calibrate page from calibration.json and the fit plots.
fn calibrate(dir: &Path, page: &mut Page) -> anyhow::Result<()> {
    let cal = read_json(dir, "calibration.json")?;
    page.section("summary", "Calibration summary");
    page.para("The fitted correction exponents and the goodness of fit, from calibration.json.");
    json_table(page, &cal, "");
    page.plots(dir, &["fit_lateral.svg", "fit_vertical.svg"])?;
    page.end();
    for w in cal["identifiability"]["warnings"].as_array().cloned().unwrap_or_default() {
        page.warnings.push(format!("Identifiability: {}", text_of(&w)));
    }
    Ok(())
}

/// The simulate page from metrics.json and the acceleration plots.
fn simulate(dir: &Path, page: &mut Page) -> anyhow::Result<()> {
    let metrics = read_json(dir, "metrics.json")?;
    page.section("summary", "Metrics");
    page.para("Every metric of the run, from metrics.json.");
    json_table(page, &metrics, "");
    let mut plots: Vec<String> = std::fs::read_dir(dir)
        .with_context(|| format!("listing {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned()))
        .filter(|n| n.ends_with(".svg"))
        .collect();
    plots.sort();
    let names: Vec<&str> = plots.iter().map(String::as_str).collect();
    page.plots(dir, &names)?;
    page.end();
    for w in metrics["warnings"].as_array().cloned().unwrap_or_default() {
        page.warnings.push(text_of(&w));
    }
    Ok(())
}

/// A JSON document flattened into a two-column table of dotted keys and values; numbers carry
/// their `data-key`. Long arrays of numbers are summarised.
fn json_table(page: &mut Page, value: &Value, prefix: &str) {
    let mut rows = Vec::new();
    flatten(value, prefix, &mut rows);
    page.table(&["field", "value"], &rows);
}

/// Appends the rows of [`json_table`] for `value` under `key`.
fn flatten(value: &Value, key: &str, rows: &mut Vec<String>) {
    const MAX_ARRAY: usize = 64;
    match value {
        Value::Object(map) => {
            for (k, v) in map {
                let sub = if key.is_empty() { k.clone() } else { format!("{key}.{k}") };
                flatten(v, &sub, rows);
            }
        }
        Value::Array(items) if items.len() <= MAX_ARRAY => {
            for (i, v) in items.iter().enumerate() {
                flatten(v, &format!("{key}.{i}"), rows);
            }
        }
        Value::Array(items) => {
            rows.push(format!(
                "{}{}",
                text_cell(key),
                text_cell(&format!("{} values", items.len()))
            ));
        }
        Value::Number(n) => {
            rows.push(format!(
                "{}{}",
                text_cell(key),
                num_cell(key, n.as_f64().unwrap_or(f64::NAN))
            ));
        }
        other => rows.push(format!("{}{}", text_cell(key), text_cell(&text_of(other)))),
    }
}

#[cfg(test)]
mod tests;
