//! `castl bench ...`: castl against a peer on the same files, in one run, as medians and
//! ratios: `validate` (unified-planning's validator), `ground` (Fast Downward's translator),
//! `solve` (Fast Downward's search), `memory` (Madagascar's peak memory), `compile`
//! (unified-planning's compile-away). Process control of the peers comes from
//! `crate::external`; the tables are printed here.

mod compile;
mod frontend;
mod ground;
mod memory;
mod motion;
mod solve;
pub mod table;
mod validate;

pub use compile::run_compile;
pub use frontend::run_frontend;
pub use ground::run_ground;
pub use memory::run_memory;
pub use motion::run_motion;
pub use solve::run_solve;
pub use validate::run;

use super::Session;
use crate::front::pddl;
use crate::ir::Task;
use std::os::unix::process::CommandExt;
use std::path::Path;
use std::time::Instant;

pub(super) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

pub(super) fn load(s: &mut Session, d: &Path, p: &Path) -> Option<Task> {
    let files: Vec<_> = [d, p].iter().filter_map(|f| s.load(f)).collect();
    pddl::parse(&s.src.map, &files, &mut s.src.diags).into_task()
}

/// Fast Downward with some options on a PDDL pair (see [`peer_process`]).
#[allow(clippy::too_many_arguments)]
pub(super) fn fd_process<T>(
    python: &str,
    fd: &Path,
    opts: &[&str],
    d: &Path,
    p: &Path,
    timeout: f64,
    tag: &str,
    read: impl FnOnce(&Path) -> T,
) -> Result<(f64, Option<std::process::ExitStatus>, T), &'static str> {
    let mut args = vec![fd.as_os_str()];
    args.extend(opts.iter().map(std::ffi::OsStr::new));
    peer_process(
        std::ffi::OsStr::new(python),
        &args,
        d,
        p,
        timeout,
        tag,
        read,
    )
}

/// A peer planner (`program`, then `args`, then the domain and problem) in a directory of
/// its own (it writes its output there: it is given absolute paths) and its own process
/// group, killed whole past the time limit. Gives the wall time, the exit status (`None`:
/// timed out) and what `read` makes of the directory before it is removed.
pub(super) fn peer_process<T>(
    program: &std::ffi::OsStr,
    args: &[&std::ffi::OsStr],
    d: &Path,
    p: &Path,
    timeout: f64,
    tag: &str,
    read: impl FnOnce(&Path) -> T,
) -> Result<(f64, Option<std::process::ExitStatus>, T), &'static str> {
    use std::process::{Command, Stdio};
    let dir = scratch_dir(tag)?;
    let (Ok(d), Ok(p)) = (std::fs::canonicalize(d), std::fs::canonicalize(p)) else {
        return Err("no such file");
    };
    let t0 = Instant::now();
    let mut child = Command::new(program)
        .args(args)
        .arg(&d)
        .arg(&p)
        .current_dir(&dir)
        .process_group(0)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|_| "cannot run")?;
    let (status, secs) = crate::external::wait_limited(
        &mut child,
        t0,
        Some(std::time::Duration::from_secs_f64(timeout.min(1e9))),
    );
    let out = read(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    Ok((secs, status, out))
}

/// An empty directory of this process's own under the temporary directory, for a peer's (or
/// castl's) output files; the caller removes it.
pub(super) fn scratch_dir(tag: &str) -> Result<std::path::PathBuf, &'static str> {
    let dir = std::env::temp_dir().join(format!("castl-bench-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|_| "no temp dir")?;
    Ok(dir)
}
