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
pub mod recall;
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
    let (cmd, dir) = peer_command(program, args, d, p, tag)?;
    run_peer(cmd, &dir, timeout, read)
}

/// The command of [`peer_process`], unstarted, and its directory (the caller removes it):
/// run in that directory and in its own process group, output to nowhere.
pub(super) fn peer_command(
    program: &std::ffi::OsStr,
    args: &[&std::ffi::OsStr],
    d: &Path,
    p: &Path,
    tag: &str,
) -> Result<(std::process::Command, std::path::PathBuf), &'static str> {
    use std::process::{Command, Stdio};
    let (Ok(d), Ok(p)) = (std::fs::canonicalize(d), std::fs::canonicalize(p)) else {
        return Err("no such file");
    };
    let dir = scratch_dir(tag)?;
    let mut cmd = Command::new(program);
    cmd.args(args)
        .arg(&d)
        .arg(&p)
        .current_dir(&dir)
        .process_group(0)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    Ok((cmd, dir))
}

/// Runs a [`peer_command`] to its end or `timeout` (its group killed then), then gives the
/// wall time, the exit status and what `read` makes of `dir`, which it removes.
pub(super) fn run_peer<T>(
    mut cmd: std::process::Command,
    dir: &Path,
    timeout: f64,
    read: impl FnOnce(&Path) -> T,
) -> Result<(f64, Option<std::process::ExitStatus>, T), &'static str> {
    let t0 = Instant::now();
    let spawned = cmd.spawn();
    let Ok(mut child) = spawned else {
        let _ = std::fs::remove_dir_all(dir);
        return Err("cannot run");
    };
    let (status, secs) = crate::external::wait_limited(
        &mut child,
        t0,
        Some(std::time::Duration::from_secs_f64(timeout.min(1e9))),
    );
    let out = read(dir);
    let _ = std::fs::remove_dir_all(dir);
    Ok((secs, status, out))
}

/// Madagascar's `M` (Rintanen's SAT planner, built by hand) on a PDDL pair, as a
/// [`peer_command`]: quiet, its plan to `plan` in its directory, its own limit at `timeout`
/// rounded up.
pub(super) fn madagascar_command(
    m: &Path,
    d: &Path,
    p: &Path,
    timeout: f64,
    tag: &str,
) -> Result<(std::process::Command, std::path::PathBuf), &'static str> {
    let limit = format!("{}", timeout.ceil());
    let words = ["-Q", "-o", "plan", "-r", limit.as_str()];
    let args: Vec<&std::ffi::OsStr> = words.iter().map(std::ffi::OsStr::new).collect();
    peer_command(m.as_os_str(), &args, d, p, tag)
}

/// The length of the plan a [`madagascar_command`] left in `dir`, if it left one.
pub(super) fn madagascar_plan_len(dir: &Path) -> Option<usize> {
    let text = std::fs::read_to_string(dir.join("plan")).ok()?;
    Some(text.lines().filter(|l| l.contains('(')).count())
}

/// An empty directory of this process's own under the temporary directory, for a peer's (or
/// castl's) output files; the caller removes it.
pub(super) fn scratch_dir(tag: &str) -> Result<std::path::PathBuf, &'static str> {
    let dir = std::env::temp_dir().join(format!("castl-bench-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|_| "no temp dir")?;
    Ok(dir)
}
