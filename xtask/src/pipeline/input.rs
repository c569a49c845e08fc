//! Reading the pipelines' input files: TOML with errors that name file, line and field, the
//! vehicle description and the parameter catalogue (embedded defaults or the user's files).
//!
//! Every failure here is the user's bad input (exit code 2, see [`crate::output::input_error`]).

use std::path::Path;

use monorail_vehicle::{ParameterCatalogue, VehicleDescription, VehicleError};

use crate::output::input_error;

/// Reads a text file; a missing or unreadable file is an input error naming it. Only regular
/// files no larger than `--max-input-mib` are read: a directory, FIFO, socket or device
/// (`/dev/zero`) is refused before it is opened, so nothing blocks or reads without end.
pub(crate) fn read_text(path: &Path) -> anyhow::Result<String> {
    read_text_limited(path, crate::limits::get().max_input_bytes)
}

/// [`read_text`] with an explicit size limit, bytes.
pub(crate) fn read_text_limited(path: &Path, max_bytes: u64) -> anyhow::Result<String> {
    use std::io::Read as _;
    let meta =
        std::fs::metadata(path).map_err(|err| input_error(format!("{}: {err}", path.display())))?;
    if !meta.is_file() {
        let kind = if meta.is_dir() {
            "a directory"
        } else {
            "not a regular file (a FIFO, socket or device)"
        };
        return Err(input_error(format!("{}: {kind}; expected a regular file", path.display())));
    }
    if meta.len() > max_bytes {
        return Err(too_large(&path.display().to_string(), meta.len(), max_bytes));
    }
    let file = std::fs::File::open(path)
        .map_err(|err| input_error(format!("{}: {err}", path.display())))?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // The file may grow while it is read: read at most one byte past the limit.
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|err| input_error(format!("{}: {err}", path.display())))?;
    if bytes.len() as u64 > max_bytes {
        return Err(too_large(&path.display().to_string(), bytes.len() as u64, max_bytes));
    }
    String::from_utf8(bytes).map_err(|err| {
        input_error(format!(
            "{}: not UTF-8 text (invalid byte at offset {})",
            path.display(),
            err.utf8_error().valid_up_to()
        ))
    })
}

/// The error of an input larger than the limit.
pub(crate) fn too_large(name: &str, len: u64, max_bytes: u64) -> anyhow::Error {
    input_error(format!(
        "{name}: {} is larger than the input limit of {}; raise it with --max-input-mib {}",
        crate::limits::human_bytes(len as f64),
        crate::limits::human_bytes(max_bytes as f64),
        (len as f64 / (1024.0 * 1024.0)).ceil().max(1.0)
    ))
}

/// An input error about field `field` (a dotted path such as `annealing.cooling_factor`) of the
/// file `path` whose text is `text`: `FILE: line L: field `x`: message`, the line found by
/// [`locate_field`] (omitted when the field is not written in the file, e.g. a default).
pub(crate) fn field_error(
    path: &Path,
    text: &str,
    field: &str,
    message: impl std::fmt::Display,
) -> anyhow::Error {
    match locate_field(text, field) {
        Some(line) => {
            input_error(format!("{}: line {line}: field `{field}`: {message}", path.display()))
        }
        None => input_error(format!("{}: field `{field}`: {message}", path.display())),
    }
}

/// The 1-based line on which the dotted field `field` is assigned in a TOML text, if it is.
///
/// `a.b.c` is found as key `c` inside table `[a.b]`, as `b.c = …` inside `[a]`, or as
/// `a.b.c = …` at top level. Array indices (`parameter[2].x_min`) select the n-th `[[parameter]]`
/// table. Inline tables on one line are found by their key.
pub(crate) fn locate_field(text: &str, field: &str) -> Option<usize> {
    // Split "a.b[2].c" into segments with optional indices.
    let segments: Vec<(String, Option<usize>)> = field
        .split('.')
        .map(|seg| match seg.split_once('[') {
            Some((name, rest)) => (name.to_owned(), rest.trim_end_matches(']').parse().ok()),
            None => (seg.to_owned(), None),
        })
        .collect();
    if segments.is_empty() {
        return None;
    }
    let names: Vec<&str> = segments.iter().map(|(n, _)| n.as_str()).collect();
    let mut table: Vec<String> = Vec::new();
    let mut array_counts: std::collections::HashMap<String, usize> = Default::default();
    let mut table_index_ok = true;
    for (line_idx, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        if let Some(header) = line.strip_prefix("[[").and_then(|l| l.split("]]").next()) {
            table = header.split('.').map(|s| s.trim().trim_matches('"').to_owned()).collect();
            let key = table.join(".");
            let count = array_counts.entry(key).or_insert(0);
            *count += 1;
            let wanted = segments.get(table.len() - 1).and_then(|(_, idx)| *idx);
            table_index_ok = wanted.is_none_or(|idx| idx + 1 == *count);
            continue;
        }
        if let Some(header) = line.strip_prefix('[').and_then(|l| l.split(']').next()) {
            table = header.split('.').map(|s| s.trim().trim_matches('"').to_owned()).collect();
            table_index_ok = true;
            continue;
        }
        let Some((key, _)) = line.split_once('=') else { continue };
        let key: Vec<&str> = key.split('.').map(|s| s.trim().trim_matches('"')).collect();
        let full: Vec<&str> = table.iter().map(String::as_str).chain(key.iter().copied()).collect();
        if table_index_ok && full.len() <= names.len() && full[..] == names[..full.len()] {
            // Either the exact field, or the start of an inline table holding it.
            if full.len() == names.len() || raw.contains('{') {
                return Some(line_idx + 1);
            }
        }
    }
    None
}

/// Turns a vehicle-model error about a description file into an input error naming the file,
/// and the line for a field error.
pub(crate) fn vehicle_input_error(path: &Path, text: &str, err: &VehicleError) -> anyhow::Error {
    match err {
        VehicleError::Parse { line, column, message, .. } => {
            input_error(format!("{}: line {line}, column {column}: {message}", path.display()))
        }
        VehicleError::InvalidField { field, .. } => field_error(path, text, field, err),
        VehicleError::NonPhysicalInertia { body, .. } => field_error(path, text, body, err),
        _ => input_error(format!("{}: {err}", path.display())),
    }
}

/// The vehicle description in `path`, or the embedded default (`crates/monorail-vehicle/data/vehicle.toml`).
pub(crate) fn load_vehicle(path: Option<&Path>) -> anyhow::Result<VehicleDescription> {
    match path {
        None => Ok(VehicleDescription::safege_default()),
        Some(path) => {
            let text = read_text(path)?;
            VehicleDescription::from_toml_str(&text)
                .map_err(|err| vehicle_input_error(path, &text, &err))
        }
    }
}

/// The vehicle of a command that builds one model of it (`modes`, `export`): [`load_vehicle`]
/// with `--load-case` applied, checked against the limits like one run (the model builds its
/// guideway for the file's run), and the name of its source for messages.
pub(crate) fn load_one_vehicle(
    command: &str,
    path: Option<&Path>,
    load_case: Option<monorail_vehicle::LoadCase>,
) -> anyhow::Result<(VehicleDescription, String)> {
    let mut description = load_vehicle(path)?;
    if let Some(case) = load_case {
        description.vehicle.payload.load_case = case;
    }
    crate::limits::check(
        command,
        &crate::limits::Estimate {
            work: 0.0,
            ..crate::limits::vehicle_runs(
                &description,
                1.0,
                1,
                "run.duration_s or run.speed_m_per_s, or raise irregularity.sample_spacing_m",
            )
        },
    )?;
    let source =
        path.map_or_else(|| "embedded default vehicle".to_owned(), |p| p.display().to_string());
    Ok((description, source))
}

/// The parameter catalogue in `path`, or the embedded default (`crates/monorail-vehicle/data/parameters.toml`).
pub(crate) fn load_catalogue(path: Option<&Path>) -> anyhow::Result<ParameterCatalogue> {
    match path {
        None => Ok(ParameterCatalogue::safege_default()),
        Some(path) => {
            let text = read_text(path)?;
            ParameterCatalogue::from_toml_str(&text)
                .map_err(|err| vehicle_input_error(path, &text, &err))
        }
    }
}
