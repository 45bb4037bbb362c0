//! `castl bench memory`: castl's peak memory against Madagascar's, whole processes side by
//! side in one run (issue 17, item 4). Both are sampled from `/proc/PID/status` (`VmHWM`, the
//! resident high-water mark) every few milliseconds, so a peak in a process's last
//! milliseconds can be missed; on a system without `/proc` the columns say `-`.
//!
//! Madagascar stops at its first plan; castl's `--satisficing --timeout` run goes on improving
//! it and proving it shortest. So castl is read twice: by Madagascar's time (its peak and its
//! best plan when Madagascar printed its one), and over its whole run.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// The rows: IPC-2000 blocksworld (the sizes where Madagascar answers and beyond), childsnack
/// (IPC-2014, optimal and satisficing sets), the ICAPS-2021 constraint tasks compiled by
/// their authors.
const ROWS: &[(&str, &str, &str)] = &[
    (
        "blocksworld instance-10",
        "01-blocksworld/ipc2000-4ops-untyped/domain.pddl",
        "01-blocksworld/ipc2000-4ops-untyped/instances/instance-10.pddl",
    ),
    (
        "blocksworld instance-20",
        "01-blocksworld/ipc2000-4ops-untyped/domain.pddl",
        "01-blocksworld/ipc2000-4ops-untyped/instances/instance-20.pddl",
    ),
    (
        "blocksworld instance-30",
        "01-blocksworld/ipc2000-4ops-untyped/domain.pddl",
        "01-blocksworld/ipc2000-4ops-untyped/instances/instance-30.pddl",
    ),
    (
        "blocksworld instance-35",
        "01-blocksworld/ipc2000-4ops-untyped/domain.pddl",
        "01-blocksworld/ipc2000-4ops-untyped/instances/instance-35.pddl",
    ),
    (
        "blocksworld instance-40",
        "01-blocksworld/ipc2000-4ops-untyped/domain.pddl",
        "01-blocksworld/ipc2000-4ops-untyped/instances/instance-40.pddl",
    ),
    (
        "blocksworld instance-50",
        "01-blocksworld/ipc2000-4ops-untyped/domain.pddl",
        "01-blocksworld/ipc2000-4ops-untyped/instances/instance-50.pddl",
    ),
    (
        "blocksworld instance-60",
        "01-blocksworld/ipc2000-4ops-untyped/domain.pddl",
        "01-blocksworld/ipc2000-4ops-untyped/instances/instance-60.pddl",
    ),
    (
        "childsnack opt instance-1",
        "02-childsnack/ipc2014-optimal/domain.pddl",
        "02-childsnack/ipc2014-optimal/instances/instance-1.pddl",
    ),
    (
        "childsnack opt instance-5",
        "02-childsnack/ipc2014-optimal/domain.pddl",
        "02-childsnack/ipc2014-optimal/instances/instance-5.pddl",
    ),
    (
        "childsnack sat instance-2",
        "02-childsnack/ipc2014-satisficing/domain.pddl",
        "02-childsnack/ipc2014-satisficing/instances/instance-2.pddl",
    ),
    (
        "childsnack sat instance-6",
        "02-childsnack/ipc2014-satisficing/domain.pddl",
        "02-childsnack/ipc2014-satisficing/instances/instance-6.pddl",
    ),
    (
        "childsnack sat instance-10",
        "02-childsnack/ipc2014-satisficing/domain.pddl",
        "02-childsnack/ipc2014-satisficing/instances/instance-10.pddl",
    ),
    (
        "childsnack sat instance-11",
        "02-childsnack/ipc2014-satisficing/domain.pddl",
        "02-childsnack/ipc2014-satisficing/instances/instance-11.pddl",
    ),
    (
        "childsnack sat instance-13",
        "02-childsnack/ipc2014-satisficing/domain.pddl",
        "02-childsnack/ipc2014-satisficing/instances/instance-13.pddl",
    ),
    (
        "openstacks p01 (compiled)",
        "03-ipc2006-pddl3/icaps2021-hard-constraints-classical/openstacks/domain-p01.pddl",
        "03-ipc2006-pddl3/icaps2021-hard-constraints-classical/openstacks/p01.pddl",
    ),
    (
        "trucks p03 (compiled)",
        "03-ipc2006-pddl3/icaps2021-hard-constraints-classical/trucks/domain-p03.pddl",
        "03-ipc2006-pddl3/icaps2021-hard-constraints-classical/trucks/p03.pddl",
    ),
];

/// One sampled process: wall time, whether it ended by itself, and its high-water marks in
/// KiB over time (seconds from its start).
#[derive(Debug, Default)]
struct Sampled {
    secs: f64,
    ended: bool,
    hwm: Vec<(f64, u64)>,
}

impl Sampled {
    /// The peak by `t` seconds (the last sample at or before it), in MiB.
    fn peak_by(&self, t: f64) -> Option<f64> {
        self.hwm
            .iter()
            .take_while(|(s, _)| *s <= t)
            .last()
            .map(|&(_, k)| k as f64 / 1024.0)
    }
    fn peak(&self) -> Option<f64> {
        self.peak_by(f64::INFINITY)
    }
}

/// `VmHWM` of a live process, in KiB.
fn high_water(pid: u32) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = text.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Runs `cmd` in its own process group, sampling its high-water mark every 2 ms, killed past
/// `limit`.
fn sampled(mut cmd: Command, limit: Duration) -> Result<Sampled, &'static str> {
    use std::os::unix::process::CommandExt;
    let t0 = Instant::now();
    let mut child = cmd.process_group(0).spawn().map_err(|_| "cannot run")?;
    let mut hwm = Vec::new();
    let (status, secs) = crate::external::wait_watching(
        &mut child,
        t0,
        Some(limit),
        Duration::from_millis(2),
        &mut |pid| {
            if let Some(k) = high_water(pid) {
                hwm.push((t0.elapsed().as_secs_f64(), k));
            }
        },
    );
    Ok(Sampled {
        secs,
        ended: status.is_some(),
        hwm,
    })
}

/// castl's better plans as its stderr announced them: (seconds, actions).
fn announced(stderr: &str) -> Vec<(f64, usize)> {
    stderr
        .lines()
        .filter_map(|l| {
            let rest = l.strip_prefix("plan: ")?;
            let (n, rest) = rest.split_once(" steps (")?;
            let secs = rest.rsplit_once(", ")?.1.strip_suffix("s)")?;
            Some((secs.parse().ok()?, n.parse().ok()?))
        })
        .collect()
}

/// A row's two runs.
struct Row {
    m: Sampled,
    m_len: Option<usize>,
    castl: Sampled,
    plans: Vec<(f64, usize)>,
    proved: bool,
}

fn run_row(m: &Path, d: &Path, p: &Path, timeout: f64) -> Result<Row, &'static str> {
    let (cmd, dir) = super::madagascar_command(m, d, p, timeout, "mem-m")?;
    let ms = sampled(cmd, Duration::from_secs_f64(timeout));
    let m_len = super::madagascar_plan_len(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    let ms = ms?;
    let m_len = m_len.filter(|_| ms.ended);

    let exe = std::env::current_exe().map_err(|_| "cannot find castl")?;
    let t = format!("{timeout}");
    let words = [
        "solve",
        "--satisficing",
        "--timeout",
        t.as_str(),
        "-o",
        "plan",
    ];
    let args: Vec<&std::ffi::OsStr> = words.iter().map(std::ffi::OsStr::new).collect();
    let (mut cmd, dir) = super::peer_command(exe.as_os_str(), &args, d, p, "mem-castl")?;
    let cs = std::fs::File::create(dir.join("stderr"))
        .map_err(|_| "no temp dir")
        .and_then(|err| {
            cmd.stderr(err);
            sampled(cmd, Duration::from_secs_f64(timeout + 5.0))
        });
    let plans = announced(&std::fs::read_to_string(dir.join("stderr")).unwrap_or_default());
    let text = std::fs::read_to_string(dir.join("plan")).unwrap_or_default();
    let proved = text.contains("proved shortest");
    let _ = std::fs::remove_dir_all(&dir);
    Ok(Row {
        m: ms,
        m_len,
        castl: cs?,
        plans,
        proved,
    })
}

fn mib(x: Option<f64>) -> String {
    x.map_or_else(|| "-".into(), |v| format!("{v:.0} MiB"))
}

/// `castl bench memory --madagascar M`: the table, and how many rows castl's peak is at or
/// below Madagascar's, by Madagascar's time and over castl's whole run.
pub fn run_memory(corpus: &Path, timeout: f64, madagascar: Option<&Path>) -> u8 {
    outln!(
        "castl bench memory: corpus {}, castl solve --satisficing --timeout {timeout} against Madagascar M -Q -r {}",
        corpus.display(),
        timeout.ceil()
    );
    let Some(m) = madagascar else {
        outln!("(no Madagascar: pass --madagascar <M>, built by hand from Rintanen's sources)");
        return super::super::EXIT_OK;
    };
    if !Path::new("/proc/self/status").exists() {
        outln!("(no /proc on this system: peak memory cannot be sampled)");
        return super::super::EXIT_OK;
    }
    outln!(
        "\n| task | M: time, actions, peak | castl by M's time: actions, peak | castl whole run: end, actions, peak | M / castl peak (by M's time, whole) |"
    );
    outln!("|---|---|---|---|---|");
    let (mut rows, mut by_time, mut whole) = (0, 0, 0);
    for (name, d, p) in ROWS {
        let (d, p) = (corpus.join(d), corpus.join(p));
        if !d.exists() || !p.exists() {
            outln!("| {name} | (not in this corpus) | | | |");
            continue;
        }
        let r = match run_row(m, &d, &p, timeout) {
            Ok(r) => r,
            Err(why) => {
                outln!("| {name} | {why} | | | |");
                continue;
            }
        };
        // Madagascar failed before its time limit (it reads no such input): nothing to compare.
        if r.m.ended && r.m_len.is_none() && r.m.secs < 0.9 * timeout {
            outln!("| {name} | M failed at {:.2} s, no plan | | | |", r.m.secs);
            continue;
        }
        // Madagascar's time, or the time limit when it gave no plan.
        let at = if r.m_len.is_some() { r.m.secs } else { timeout };
        let best_by = |t: f64| {
            r.plans
                .iter()
                .filter(|(s, _)| *s <= t)
                .map(|&(_, n)| n)
                .min()
        };
        let m_cell = match r.m_len {
            Some(n) => format!("{:.2} s, {n}, {}", r.m.secs, mib(r.m.peak())),
            None => format!("> {timeout} s, -, {}", mib(r.m.peak())),
        };
        let n = |x: Option<usize>| x.map_or_else(|| "-".into(), |n| n.to_string());
        let by = r.castl.peak_by(at);
        let all = r.castl.peak();
        let ratio = |c: Option<f64>| match (r.m.peak(), c) {
            (Some(m), Some(c)) if c > 0.0 => format!("{:.2}x", m / c),
            _ => "-".into(),
        };
        rows += 1;
        if let (Some(mp), Some(c)) = (r.m.peak(), by)
            && c <= mp
        {
            by_time += 1;
        }
        if let (Some(mp), Some(c)) = (r.m.peak(), all)
            && c <= mp
        {
            whole += 1;
        }
        let end = if r.proved {
            format!("{:.2} s proved", r.castl.secs)
        } else {
            format!("{:.2} s", r.castl.secs)
        };
        outln!(
            "| {name} | {m_cell} | {}, {} | {end}, {}, {} | {}, {} |",
            n(best_by(at)),
            mib(by),
            n(best_by(f64::INFINITY)),
            mib(all),
            ratio(by),
            ratio(all)
        );
    }
    outln!(
        "\ncastl's peak at or below Madagascar's: {by_time} of {rows} rows by Madagascar's time, {whole} of {rows} over castl's whole run"
    );
    super::super::EXIT_OK
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn announced_plans_are_read_from_castl_stderr() {
        let err = "plan: 66 steps (search, 0.03s)\nnoise\nplan: 46 steps (sat, 5.12s)\n";
        assert_eq!(announced(err), vec![(0.03, 66), (5.12, 46)]);
    }

    #[test]
    fn the_peak_by_a_time_is_the_last_sample_before_it() {
        let s = Sampled {
            secs: 1.0,
            ended: true,
            hwm: vec![(0.1, 1024), (0.5, 4096), (0.9, 8192)],
        };
        assert_eq!(s.peak_by(0.6), Some(4.0));
        assert_eq!(s.peak_by(0.05), None);
        assert_eq!(s.peak(), Some(8.0));
    }

    /// A child is sampled while it runs (its high-water mark never falls), and killed at the
    /// limit.
    #[test]
    fn a_child_process_is_sampled_until_it_ends_or_the_limit() {
        if !Path::new("/proc/self/status").exists() {
            return;
        }
        let mut cmd = Command::new("sleep");
        cmd.arg("0.1");
        let s = sampled(cmd, Duration::from_secs(20)).expect("runs sleep");
        assert!(s.ended && s.secs >= 0.1, "{s:?}");
        assert!(
            s.hwm.len() > 5 && s.hwm.iter().all(|&(_, k)| k > 0),
            "{s:?}"
        );
        assert!(s.hwm.windows(2).all(|w| w[0].1 <= w[1].1), "{s:?}");
        let mut cmd = Command::new("sleep");
        cmd.arg("30");
        let s = sampled(cmd, Duration::from_millis(100)).expect("runs sleep");
        assert!(!s.ended && s.secs < 10.0, "{s:?}");
    }
}
