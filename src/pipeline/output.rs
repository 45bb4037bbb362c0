//! Writing outputs without losing inputs: an output that is one of the inputs (the same
//! file, by device and inode, not by name) is refused, and every file is written to a
//! temporary file beside it and renamed into place only once all of them are written, so a
//! failure leaves every old file as it was.

use crate::diag::{Diagnostic, codes};
use crate::pipeline::display_path;
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// Whether two paths name the same existing file.
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

/// An error when `path` is one of `inputs` (the same file, not the same name).
fn refuse_inputs(path: &Path, inputs: &[PathBuf]) -> Result<(), Box<Diagnostic>> {
    match inputs.iter().find(|i| same_file(path, i)) {
        Some(i) => Err(Box::new(
            Diagnostic::error_nowhere(
                codes::IO,
                format!(
                    "refusing to write `{}`: it is the input `{}`",
                    display_path(path),
                    display_path(i)
                ),
            )
            .with_help("write the output somewhere else (-o)"),
        )),
        None => Ok(()),
    }
}

/// Writes every `(path, text)`, all or none; refuses a path that is one of `inputs`.
pub fn write_all(files: &[(PathBuf, &str)], inputs: &[PathBuf]) -> Result<(), Box<Diagnostic>> {
    for (p, _) in files {
        refuse_inputs(p, inputs)?;
    }
    let mut temps: Vec<PathBuf> = Vec::new();
    let fail = |temps: &[PathBuf], p: &Path, e: std::io::Error| -> Box<Diagnostic> {
        for t in temps {
            let _ = std::fs::remove_file(t);
        }
        Box::new(
            Diagnostic::error_nowhere(
                codes::IO,
                format!("cannot write `{}`: {e}", display_path(p)),
            )
            .with_help("check that the folder exists and is writable; nothing was replaced"),
        )
    };
    for (p, text) in files {
        let name = p
            .file_name()
            .map_or_else(|| "out".to_string(), |n| n.to_string_lossy().into_owned());
        let tmp = p.with_file_name(format!(".{name}.castl-{}.tmp", std::process::id()));
        if let Err(e) = std::fs::write(&tmp, text) {
            return Err(fail(&temps, p, e));
        }
        temps.push(tmp);
    }
    // Into place one by one, each old file kept aside until all are in, and put back if a
    // later one cannot be moved.
    let mut done: Vec<(&PathBuf, Option<PathBuf>)> = Vec::new();
    for ((p, _), tmp) in files.iter().zip(&temps) {
        let old = p.is_file().then(|| tmp.with_extension("old"));
        let moved = match &old {
            Some(o) => std::fs::rename(p, o).and_then(|()| std::fs::rename(tmp, p)),
            None => std::fs::rename(tmp, p),
        };
        if let Err(e) = moved {
            if let Some(o) = &old {
                let _ = std::fs::rename(o, p);
            }
            for (q, o) in done.into_iter().rev() {
                match o {
                    Some(o) => {
                        let _ = std::fs::rename(o, q);
                    }
                    None => {
                        let _ = std::fs::remove_file(q);
                    }
                }
            }
            return Err(fail(&temps, p, e));
        }
        done.push((p, old));
    }
    for (_, o) in done {
        if let Some(o) = o {
            let _ = std::fs::remove_file(o);
        }
    }
    Ok(())
}

/// A file being written through a temporary beside it, renamed into place by
/// [`Pending::commit`]; dropped uncommitted, the temporary is removed.
#[derive(Debug)]
pub struct Pending {
    tmp: PathBuf,
    path: PathBuf,
    done: bool,
}

/// Opens a temporary for `path` (refused when `path` is one of `inputs`).
pub fn create(
    path: &Path,
    inputs: &[PathBuf],
) -> Result<(std::fs::File, Pending), Box<Diagnostic>> {
    refuse_inputs(path, inputs)?;
    let name = path
        .file_name()
        .map_or_else(|| "out".to_string(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.castl-{}.tmp", std::process::id()));
    match std::fs::File::create(&tmp) {
        Ok(f) => Ok((
            f,
            Pending {
                tmp,
                path: path.to_path_buf(),
                done: false,
            },
        )),
        Err(e) => Err(Box::new(Diagnostic::error_nowhere(
            codes::IO,
            format!("cannot write `{}`: {e}", display_path(path)),
        ))),
    }
}

impl Pending {
    /// Moves the finished file into place.
    pub fn commit(mut self) -> Result<(), Box<Diagnostic>> {
        self.done = true;
        std::fs::rename(&self.tmp, &self.path).map_err(|e| {
            let _ = std::fs::remove_file(&self.tmp);
            Box::new(Diagnostic::error_nowhere(
                codes::IO,
                format!("cannot write `{}`: {e}", display_path(&self.path)),
            ))
        })
    }
}

impl Drop for Pending {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
