//! The optimise configuration file: the schema, presets and validation are
//! `monorail_study::config` (re-exported here); this module reads the file and turns a
//! configuration error into one that names the file, line and field (exit code 2). Every field
//! is documented in `docs/config.md`.

use std::path::{Path, PathBuf};

use monorail_study::ConfigError;
pub(crate) use monorail_study::config::*;
use monorail_vehicle::ParameterCatalogue;

use crate::{output::input_error, pipeline::input};

/// `--preset` on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum PresetArg {
    /// The quick preset (the default).
    Quick,
    /// The paper's method: its objective and schedule.
    Paper,
    /// The quick schedule on the paper's objective (the default before the duty cycle).
    #[value(name = "quick_paper")]
    QuickPaper,
}

impl From<PresetArg> for PresetName {
    fn from(arg: PresetArg) -> Self {
        match arg {
            PresetArg::Quick => PresetName::Quick,
            PresetArg::Paper => PresetName::Paper,
            PresetArg::QuickPaper => PresetName::QuickPaper,
        }
    }
}

/// Where a configuration came from, for error messages.
#[derive(Debug, Clone)]
pub(crate) struct ConfigSource {
    /// The file, if any.
    pub(crate) path: Option<PathBuf>,
    /// Its text.
    pub(crate) text: String,
}

impl ConfigSource {
    /// An error about `field`: with file and line when it came from a file.
    pub(crate) fn error(&self, field: &str, message: impl std::fmt::Display) -> anyhow::Error {
        match &self.path {
            Some(path) => input::field_error(path, &self.text, field, message),
            None => input_error(format!("configuration field `{field}`: {message}")),
        }
    }

    /// A configuration error as an input error naming the file, line and field.
    pub(crate) fn config_error(&self, err: ConfigError) -> anyhow::Error {
        let file = self
            .path
            .as_ref()
            .map_or_else(|| "configuration".to_owned(), |p| p.display().to_string());
        match err {
            ConfigError::Field { field, message } => self.error(&field, message),
            other => input_error(format!("{file}: {other}")),
        }
    }
}

/// Loads the configuration: `preset` (CLI) or the file's `preset` or `quick`, with the file's
/// fields over it, and `seed` (CLI) over everything. Validates only the syntax and field names;
/// call [`validate`] with the catalogue for the rest.
pub(crate) fn load(
    path: Option<&Path>,
    cli_preset: Option<PresetArg>,
    cli_seed: Option<u64>,
) -> anyhow::Result<(OptimiseConfig, ConfigSource)> {
    let cli_preset = cli_preset.map(PresetName::from);
    let (mut config, source) = match path {
        Some(path) => {
            let text = input::read_text(path)?;
            let source = ConfigSource { path: Some(path.to_owned()), text };
            let base_dir = path.parent().unwrap_or(Path::new("."));
            let config = from_toml_str(&source.text, base_dir, cli_preset)
                .map_err(|err| source.config_error(err))?;
            (config, source)
        }
        None => (
            preset(cli_preset.unwrap_or(PresetName::Quick)),
            ConfigSource { path: None, text: String::new() },
        ),
    };
    if let Some(seed) = cli_seed {
        config.seed = seed;
    }
    Ok((config, source))
}

/// Checks every field against `catalogue`; the first problem is an input error naming the
/// field (and the file and line when it came from one).
pub(crate) fn validate(
    config: &OptimiseConfig,
    source: &ConfigSource,
    catalogue: &ParameterCatalogue,
) -> anyhow::Result<()> {
    monorail_study::config::validate(config, catalogue).map_err(|err| source.config_error(err))
}
