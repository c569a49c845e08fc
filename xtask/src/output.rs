//! Shared output plumbing: atomic file writes, input-error marking, CSV and JSON helpers.

use std::{
    fmt, fs,
    io::Write,
    path::{Path, PathBuf},
};

use anyhow::Context;

/// Marks an error as the user's bad input (exit code 2), as opposed to an internal failure.
#[derive(Debug)]
pub(crate) struct InputError(pub(crate) String);

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for InputError {}

/// Builds an `anyhow::Error` that exits with code 2.
pub(crate) fn input_error(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(InputError(message.into()))
}

/// Marks a run stopped by SIGINT / SIGTERM after its checkpoint (exit code 130).
#[derive(Debug)]
pub(crate) struct Interrupted(pub(crate) String);

impl fmt::Display for Interrupted {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Interrupted {}

/// Builds an `anyhow::Error` that exits with code 130 (128 + SIGINT).
pub(crate) fn interrupted(message: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(Interrupted(message.into()))
}

/// Whether any error in the chain is an [`Interrupted`].
pub(crate) fn is_interrupted(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| cause.downcast_ref::<Interrupted>().is_some())
}

/// Whether any error in the chain is an [`InputError`].
pub(crate) fn is_input_error(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| cause.downcast_ref::<InputError>().is_some())
}

/// An output directory checked (a directory, writable) and locked for the whole run: the
/// advisory lock on `DIR/.lock` is released when this is dropped or the process ends, however
/// it ends. Two runs into one directory would mix their files; the second is refused.
#[derive(Debug)]
pub(crate) struct OutputLock {
    _file: fs::File,
}

/// Checks that `dir` is (or can be created as) a writable directory and takes its lock, before
/// any computation. `flag` names the option the directory came from (e.g. `--out`).
pub(crate) fn lock_output_dir(dir: &Path, flag: &str) -> anyhow::Result<OutputLock> {
    if dir.exists() && !dir.is_dir() {
        return Err(input_error(format!(
            "{flag} {}: exists and is not a directory; choose a directory",
            dir.display()
        )));
    }
    fs::create_dir_all(dir).map_err(|err| {
        input_error(format!("{flag} {}: cannot create the directory: {err}", dir.display()))
    })?;
    let path = dir.join(".lock");
    let file = fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|err| input_error(format!("{flag} {}: not writable: {err}", dir.display())))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(fs::TryLockError::WouldBlock) => {
            return Err(input_error(format!(
                "{flag} {}: another run is writing there (it holds {}); wait for it to finish \
                 or choose another {flag}",
                dir.display(),
                path.display()
            )));
        }
        Err(fs::TryLockError::Error(err)) => {
            return Err(input_error(format!(
                "{flag} {}: cannot lock {}: {err}",
                dir.display(),
                path.display()
            )));
        }
    }
    // The lock file itself proves the directory writable; a probe write catches a full or
    // read-only file system before the run rather than after it.
    let probe = dir.join(format!(".probe.{}", std::process::id()));
    fs::write(&probe, b"probe")
        .map_err(|err| input_error(format!("{flag} {}: not writable: {err}", dir.display())))?;
    let _ = fs::remove_file(&probe);
    Ok(OutputLock { _file: file })
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, then `rename`.
/// A reader never sees a half-written file, and a failed run leaves any old file untouched.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    fs::create_dir_all(dir).with_context(|| format!("creating directory {}", dir.display()))?;
    let file_name = path
        .file_name()
        .with_context(|| format!("output path {} has no file name", path.display()))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(".{}.tmp", std::process::id()));
    let tmp_path: PathBuf = dir.join(tmp_name);
    {
        let mut file = fs::File::create(&tmp_path)
            .with_context(|| format!("creating {}", tmp_path.display()))?;
        file.write_all(bytes).with_context(|| format!("writing {}", tmp_path.display()))?;
        file.sync_all().with_context(|| format!("syncing {}", tmp_path.display()))?;
    }
    fs::rename(&tmp_path, path)
        .with_context(|| format!("renaming {} to {}", tmp_path.display(), path.display()))?;
    Ok(())
}

/// Serialises `value` as pretty JSON and writes it atomically.
pub(crate) fn write_json<T: serde::Serialize>(path: &Path, value: &T) -> anyhow::Result<()> {
    let mut text = serde_json::to_string_pretty(value).context("serialising JSON")?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// Writes a CSV with a header row and numeric columns of equal length, atomically.
/// Values are printed with Rust's shortest round-trip formatting, so nothing is lost.
pub(crate) fn write_csv_columns(
    path: &Path,
    header: &[String],
    columns: &[Vec<f64>],
) -> anyhow::Result<()> {
    anyhow::ensure!(header.len() == columns.len(), "CSV header and column count differ");
    let n_rows = columns.first().map_or(0, Vec::len);
    anyhow::ensure!(columns.iter().all(|c| c.len() == n_rows), "CSV columns differ in length");
    let mut text = header.join(",");
    text.push('\n');
    for row_idx in 0..n_rows {
        for (col_idx, column) in columns.iter().enumerate() {
            if col_idx > 0 {
                text.push(',');
            }
            text.push_str(&format!("{}", column[row_idx]));
        }
        text.push('\n');
    }
    write_atomic(path, text.as_bytes())
}
