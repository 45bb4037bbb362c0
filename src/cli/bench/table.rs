//! `castl bench table`: the paper's Table I from the task suites, in oracle mode (the ground
//! truth solved and validated, with motion where the domain has it), trials in parallel,
//! resumable JSON Lines under `--out`, shards for a cluster and `merge` to join them.

use crate::evaluate::table::{self, Case, Record};
use crate::pipeline::display_path;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

#[derive(Debug, Clone, clap::Args)]
pub struct TableArgs {
    /// Domains: bw (BlocksWorld with tables), hc (HouseChip), kt (Kitchen).
    #[arg(long, value_delimiter = ',', default_values_t = ["hc".to_string(), "kt".to_string(), "bw".to_string()])]
    pub domains: Vec<String>,
    /// Classes: 1 (simple), 2 (complex), 3 (BW 2's environment with many more constraints).
    #[arg(long, value_delimiter = ',', default_values_t = [1u8, 2, 3])]
    pub classes: Vec<u8>,
    /// Trials per case.
    #[arg(long, default_value_t = 11)]
    pub trials: u64,
    /// Oracle: the ground truth's goal and spec, solved and validated (the pipeline's upper
    /// bound; needs no LLM).
    #[arg(long, value_enum, default_value_t = Mode::Oracle)]
    pub mode: Mode,
    /// Seconds per trial (the paper gives its solver 60).
    #[arg(long, default_value_t = 60.0)]
    pub timeout: f64,
    /// Trials run at once (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Only every N-th case from the I-th (`--shard 2/4`), for a job array.
    #[arg(long)]
    pub shard: Option<String>,
    /// The motion seed (each trial derives its own from it).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write results.jsonl (one record per trial; finished trials are skipped when run
    /// again) and table.md here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Only these kinds (no, impl, glob, impl-glob, impl-glob-attr).
    #[arg(long, value_delimiter = ',')]
    pub kinds: Vec<String>,
    /// Live and replay modes: the methods (castl, one-step, subtask, json).
    #[arg(long, value_delimiter = ',', default_values_t = ["castl".to_string()])]
    pub methods: Vec<String>,
    /// Live mode: the server and the model.
    #[command(flatten)]
    pub llm: super::super::translate::LlmArgs,
    /// Replay mode: the transcripts, one folder per trial and method
    /// (`KT-1-impl-0-castl/001-response.json`, ...), as `--record` writes them.
    #[arg(long)]
    pub replay: Option<PathBuf>,
    /// Live mode: save every trial's requests and responses here (no key).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Live and replay: the in-context examples of another domain (hc, kt, bw) for every
    /// case, the paper's Table III (methods are reported as `castl@bw`).
    #[arg(long)]
    pub examples_from: Option<String>,
    /// Corrective rounds per stage (live and replay).
    #[arg(long, default_value_t = 3)]
    pub attempts: usize,
    /// The suites' root (default: domains/ beside the current folder).
    #[arg(long, default_value = "domains")]
    pub root: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// The ground truth solved and validated.
    Oracle,
    /// The ground truth corrupted in the paper's failure ways: where castl stops each.
    Robustness,
    /// The request translated by an OpenAI-compatible LLM, solved, judged against the ground
    /// truth.
    Live,
    /// As live, with the answers served from `--replay DIR` on loopback.
    Replay,
}

/// A trial's folder name under `--record`/`--replay`.
pub fn slug(case: &str, method: &str) -> String {
    format!("{}-{method}", case.replace([' ', '/'], "-"))
}

fn method_mode(m: &str) -> Option<crate::llm::translate::Mode> {
    use crate::llm::translate::{Form, Mode as M};
    let base = M::default();
    Some(match m {
        "castl" => base,
        "one-step" => M {
            one_step: true,
            ..base
        },
        "subtask" => M {
            subtask: true,
            semantic: false,
            ..base
        },
        "json" => M {
            form: Form::Json,
            ..base
        },
        _ => return None,
    })
}

/// Runs `f` on every item with `jobs` threads; the results in the items' order.
fn parallel<T: Sync, R: Send>(items: &[T], jobs: usize, f: &(dyn Fn(&T) -> R + Sync)) -> Vec<R> {
    let next = Mutex::new(0usize);
    let out: Mutex<Vec<(usize, R)>> = Mutex::new(Vec::new());
    std::thread::scope(|sc| {
        for _ in 0..jobs.clamp(1, items.len().max(1)) {
            sc.spawn(|| {
                loop {
                    let k = {
                        let Ok(mut n) = next.lock() else { return };
                        let k = *n;
                        *n += 1;
                        k
                    };
                    let Some(it) = items.get(k) else { return };
                    let r = f(it);
                    if let Ok(mut o) = out.lock() {
                        o.push((k, r));
                    }
                }
            });
        }
    });
    let mut v = out.into_inner().unwrap_or_default();
    v.sort_by_key(|(k, _)| *k);
    v.into_iter().map(|(_, r)| r).collect()
}

/// `--mode robustness`: every ground-truth spec's mutants, judged; the counts by corruption.
fn robustness(cases: &[Case], jobs: usize, timeout: f64, out: Option<&Path>) -> u8 {
    use crate::evaluate::robust::{self, HOW};
    let mut work: Vec<(&Case, robust::Mutant)> = Vec::new();
    for c in cases
        .iter()
        .filter(|c| c.trial == 0 && !c.spec.trim().is_empty())
    {
        let mut src = crate::pipeline::Sources::new();
        let mut inputs = c.inputs();
        inputs.spec = None;
        let Some(task) = crate::pipeline::check(&mut src, &inputs).task() else {
            continue;
        };
        for m in robust::mutants(&c.spec, &task) {
            work.push((c, m));
        }
    }
    let caught = parallel(&work, jobs, &|(c, m)| robust::judge(c, m, timeout));
    let cols = ["rejected", "warned", "no plan", "validation", "harmless"];
    let mut text = String::from(
        "## Robustness (the ground truth corrupted as LLMs do; where castl stops each)\n\n",
    );
    text.push_str(&format!(
        "| corruption | {} | all |\n|---|{}---|\n",
        cols.join(" | "),
        "---|".repeat(cols.len())
    ));
    for how in HOW.iter().copied() {
        let row: Vec<&robust::Caught> = work
            .iter()
            .zip(&caught)
            .filter(|((_, m), _)| m.how == how)
            .map(|(_, c)| c)
            .collect();
        let counts: Vec<String> = cols
            .iter()
            .map(|col| {
                row.iter()
                    .filter(|c| c.column() == *col)
                    .count()
                    .to_string()
            })
            .collect();
        text.push_str(&format!(
            "| {how} | {} | {} |\n",
            counts.join(" | "),
            row.len()
        ));
    }
    text.push_str(
        "\nrejected: an error with its place in the spec, before any solver runs; warned: a \
         warning that the constraint does not say what it seems to; no plan: the solver finds \
         none; validation: a plan was found and only validating it against the ground truth \
         shows it wrong; harmless: the plan meets the ground truth anyway.\n",
    );
    let mut lines = String::new();
    for ((c, m), k) in work.iter().zip(&caught) {
        let detail = match k {
            robust::Caught::Rejected { code, at } => format!("{code} at {at}"),
            robust::Caught::Warned { code } => code.clone(),
            _ => String::new(),
        };
        lines.push_str(
            &serde_json::json!({"case": c.id, "corruption": m.how, "caught": k.column(), "detail": detail, "spec": m.spec})
                .to_string(),
        );
        lines.push('\n');
    }
    out!("{text}");
    if let Some(d) = out {
        let mut s = super::super::Session::new();
        if let Err(e) = std::fs::create_dir_all(d) {
            errln!("error[E0901]: cannot create {}: {e}", display_path(d));
            return super::super::EXIT_BAD_INPUT;
        }
        if !super::super::write_files(
            &[
                (d.join("robustness.jsonl"), lines.as_str()),
                (d.join("robustness.md"), text.as_str()),
            ],
            &mut s,
        ) {
            s.print_diagnostics();
            return super::super::EXIT_BAD_INPUT;
        }
    }
    super::super::EXIT_OK
}

const FOLDERS: &[(&str, &str)] = &[
    ("hc", "housechip"),
    ("kt", "kitchen"),
    ("bw", "blocksworld-tables"),
];

fn shard(s: &str) -> Option<(usize, usize)> {
    let (i, n) = s.split_once('/')?;
    let (i, n) = (i.trim().parse().ok()?, n.trim().parse().ok()?);
    (n >= 1 && (1..=n).contains(&i)).then_some((i, n))
}

pub fn run(a: &TableArgs) -> u8 {
    for d in &a.domains {
        if !FOLDERS.iter().any(|(k, _)| k == d) {
            errln!("error: unknown domain `{d}`\n  = help: the domains are hc, kt and bw");
            return super::super::EXIT_BAD_INPUT;
        }
    }
    let part = match a.shard.as_deref().map(shard) {
        None => None,
        Some(Some(p)) => Some(p),
        Some(None) => {
            errln!(
                "error: `--shard {}` is not I/N with 1 <= I <= N",
                a.shard.as_deref().unwrap_or("")
            );
            return super::super::EXIT_BAD_INPUT;
        }
    };
    // The suites, in Table I's row order.
    let mut suites = Vec::new();
    for (key, folder) in FOLDERS
        .iter()
        .filter(|(k, _)| a.domains.iter().any(|d| d == k))
    {
        for class in &a.classes {
            let f = a
                .root
                .join(folder)
                .join("tasks")
                .join(format!("class{class}.json"));
            if !f.exists() {
                continue;
            }
            match table::load_suite(&f) {
                Ok(s) if &s.domain == key => suites.push(s),
                Ok(s) => {
                    errln!(
                        "error: {} says domain `{}`, but it lies under {folder}",
                        display_path(&f),
                        s.domain
                    );
                    return super::super::EXIT_BAD_INPUT;
                }
                Err(e) => {
                    errln!("error: {e}");
                    return super::super::EXIT_BAD_INPUT;
                }
            }
        }
    }
    if suites.is_empty() {
        errln!(
            "error: no task suites for these domains and classes under {}\n  = help: run from the repository root, or give --root",
            display_path(&a.root)
        );
        return super::super::EXIT_BAD_INPUT;
    }
    let mut cases: Vec<Case> = Vec::new();
    for s in &suites {
        match table::cases(s, a.trials) {
            Ok(c) => cases.extend(c),
            Err(e) => {
                errln!("error: {e}");
                return super::super::EXIT_BAD_INPUT;
            }
        }
    }
    if !a.kinds.is_empty() {
        cases.retain(|c| a.kinds.contains(&c.kind));
    }
    if let Some((i, n)) = part {
        cases = cases
            .into_iter()
            .enumerate()
            .filter(|(k, _)| k % n == i - 1)
            .map(|(_, c)| c)
            .collect();
    }
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    if a.mode == Mode::Robustness {
        return robustness(&cases, jobs, a.timeout, a.out.as_deref());
    }
    // Resume: the records already written.
    let mut done: Vec<Record> = Vec::new();
    let results = a.out.as_ref().map(|d| d.join("results.jsonl"));
    if let Some(f) = &results {
        if let Some(d) = f.parent()
            && let Err(e) = std::fs::create_dir_all(d)
        {
            errln!("error[E0901]: cannot create {}: {e}", display_path(d));
            return super::super::EXIT_BAD_INPUT;
        }
        if let Ok(t) = std::fs::read_to_string(f) {
            match table::read_records(&t, &display_path(f)) {
                Ok(r) => done = r,
                Err(e) => {
                    errln!("error: {e}\n  = help: remove the line, or the file to start again");
                    return super::super::EXIT_BAD_INPUT;
                }
            }
        }
    }
    // The trials to run: a case per method (oracle: one method).
    if let Some(e) = &a.examples_from
        && !FOLDERS.iter().any(|(k, _)| k == e)
    {
        errln!(
            "error: unknown domain `{e}` for --examples-from\n  = help: the domains are hc, kt and bw"
        );
        return super::super::EXIT_BAD_INPUT;
    }
    let methods: Vec<String> = match a.mode {
        Mode::Live | Mode::Replay => a
            .methods
            .iter()
            .map(|m| match &a.examples_from {
                Some(e) => format!("{m}@{e}"),
                None => m.clone(),
            })
            .collect(),
        _ => vec!["oracle".to_string()],
    };
    for m in &methods {
        if m != "oracle" && method_mode(m.split('@').next().unwrap_or(m)).is_none() {
            errln!(
                "error: unknown method `{m}`\n  = help: the methods are castl, one-step, subtask and json"
            );
            return super::super::EXIT_BAD_INPUT;
        }
    }
    if a.mode == Mode::Replay && a.replay.is_none() {
        errln!(
            "error: --mode replay needs --replay DIR (the transcripts, as --record writes them)"
        );
        return super::super::EXIT_BAD_INPUT;
    }
    let finished: BTreeSet<(String, String)> = done
        .iter()
        .map(|r| (r.case.clone(), r.method.clone()))
        .collect();
    let todo: Vec<(&Case, &str)> = cases
        .iter()
        .flat_map(|c| methods.iter().map(move |m| (c, m.as_str())))
        .filter(|(c, m)| !finished.contains(&(c.id.clone(), m.to_string())))
        .collect();
    if !finished.is_empty() {
        errln!(
            "{} trials already in {}; running the other {}",
            cases.len() * methods.len() - todo.len(),
            results
                .as_ref()
                .map(|f| display_path(f))
                .unwrap_or_default(),
            todo.len()
        );
    }
    let next = Mutex::new(0usize);
    let out = Mutex::new(Vec::<Record>::new());
    let file = Mutex::new(results.as_ref().and_then(|f| {
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(f)
            .ok()
    }));
    let total = todo.len();
    std::thread::scope(|sc| {
        for _ in 0..jobs.min(total.max(1)) {
            sc.spawn(|| {
                loop {
                    let k = {
                        let Ok(mut n) = next.lock() else { return };
                        let k = *n;
                        *n += 1;
                        k
                    };
                    let Some(&(c, m)) = todo.get(k) else { return };
                    let r = match a.mode {
                        Mode::Live | Mode::Replay => trial_live(a, c, m),
                        _ => table::oracle(c, a.seed, a.timeout),
                    };
                    if let Ok(mut f) = file.lock()
                        && let Some(f) = f.as_mut()
                    {
                        use std::io::Write;
                        let _ = writeln!(f, "{}", table::record_line(&r));
                    }
                    if let Ok(mut o) = out.lock() {
                        o.push(r);
                        progress(o.len(), total, &c.id, m);
                    }
                }
            });
        }
    });
    let mut records = done;
    records.extend(out.into_inner().unwrap_or_default());
    records.retain(|r| cases.iter().any(|c| c.id == r.case) && methods.contains(&r.method));
    let order: Vec<&str> = cases.iter().map(|c| c.id.as_str()).collect();
    records.sort_by_key(|r| {
        (
            methods.iter().position(|m| *m == r.method),
            order.iter().position(|c| *c == r.case),
        )
    });
    let names: Vec<String> = suites.iter().map(|s| s.suite.clone()).collect();
    print(&records, &names, a.out.as_deref())
}

/// A progress bar on a terminal (redrawn in place); one line per trial otherwise (logs).
fn progress(done: usize, total: usize, case: &str, method: &str) {
    use std::io::IsTerminal;
    if std::io::stderr().is_terminal() {
        let width = 30;
        let fill = done * width / total.max(1);
        errout!(
            "\r[{}{}] {done}/{total} {case} ({method})\x1b[K",
            "#".repeat(fill),
            ".".repeat(width - fill)
        );
        if done == total {
            errln!("");
        }
    } else {
        errln!("[{done}/{total}] {case} ({method})");
    }
}

/// One live or replayed trial: the client (a loopback server for a replay), the examples of
/// the case's domain, the record.
fn trial_live(a: &TableArgs, c: &Case, method: &str) -> Record {
    use super::super::translate::Connect;
    let failed = |why: String| Record {
        stage: Some("translate".into()),
        reason: Some(why),
        ..Record::new(c, method)
    };
    let base = method.split('@').next().unwrap_or(method);
    let Some(mode) = method_mode(base) else {
        return failed(format!("unknown method {method}"));
    };
    let replay = match (a.mode, &a.replay) {
        (Mode::Replay, Some(dir)) => Some(dir.join(slug(&c.id, method))),
        _ => None,
    };
    let (client, _server) = match a.llm.connect(replay.as_deref()) {
        Ok(c) => c,
        Err(Connect::Replay(e)) => return failed(e.to_string()),
        Err(Connect::Client(e)) => return failed(e.to_string()),
    };
    let key = a
        .examples_from
        .clone()
        .unwrap_or_else(|| c.suite.to_lowercase().chars().take(2).collect());
    let folder = FOLDERS
        .iter()
        .find(|(k, _)| *k == key)
        .map_or("", |(_, f)| f);
    let examples = super::super::translate::examples(&a.root.join(folder).join("examples"));
    let mut log: Vec<(serde_json::Value, serde_json::Value)> = Vec::new();
    let mut keep = |q: &serde_json::Value, r: &serde_json::Value| log.push((q.clone(), r.clone()));
    let how = table::Live {
        client: &client,
        mode,
        examples: &examples,
        attempts: a.attempts,
        seed: a.seed,
        timeout: a.timeout,
    };
    let mut rec = table::live(
        c,
        &how,
        a.record
            .is_some()
            .then_some(&mut keep as &mut dyn FnMut(&serde_json::Value, &serde_json::Value)),
    );
    rec.method = method.to_string();
    if let Some(dir) = &a.record {
        let d = dir.join(slug(&c.id, method));
        if std::fs::create_dir_all(&d).is_ok() {
            for (name, text) in crate::llm::server::recording(&log) {
                let _ = std::fs::write(d.join(name), text);
            }
        }
    }
    rec
}

fn print(records: &[Record], suites: &[String], out: Option<&Path>) -> u8 {
    let methods = table::methods_of(records);
    let mut text = String::new();
    for m in &methods {
        let rs: Vec<Record> = records.iter().filter(|r| r.method == *m).cloned().collect();
        if *m == "oracle" {
            text.push_str("## Table I (oracle: the ground truth solved, with motion where the domain has it)\n\n");
        } else {
            let tokens: Vec<u64> = rs.iter().map(|r| r.prompt_tokens).collect();
            let llm: f64 = rs.iter().map(|r| r.llm_seconds).sum::<f64>() / rs.len().max(1) as f64;
            text.push_str(&format!(
                "## Table I, method {m} (judged against the ground truth; {:.0} input tokens and {llm:.2} s in the LLM per trial on average)\n\n",
                tokens.iter().sum::<u64>() as f64 / tokens.len().max(1) as f64
            ));
        }
        text.push_str(&table::table_i(&rs, suites));
        text.push('\n');
    }
    if methods.len() > 1 {
        text.push_str(
            "## The methods side by side (Table II: `castl` against `json`; Table III: `castl` against `castl@bw`)\n\n",
        );
        text.push_str(&table::methods_table(records, suites));
        text.push('\n');
    }
    let f = table::failures(records);
    if !f.is_empty() {
        text.push_str("\nFailures:\n");
        for l in &f {
            text.push_str(&format!("- {l}\n"));
        }
    }
    out!("{text}");
    if let Some(d) = out {
        let mut s = super::super::Session::new();
        let svg = table::plot(records);
        if !super::super::write_files(
            &[
                (d.join("table.md"), text.as_str()),
                (d.join("success.svg"), svg.as_str()),
            ],
            &mut s,
        ) {
            s.print_diagnostics();
            return super::super::EXIT_BAD_INPUT;
        }
    }
    if records.iter().all(|r| r.logic == Some(true)) {
        super::super::EXIT_OK
    } else {
        super::super::EXIT_NEGATIVE
    }
}

/// `castl bench table merge`: the shards' records joined (a trial in two shards counts once).
pub fn merge(dirs: &[PathBuf], out: Option<&Path>) -> u8 {
    let mut records: Vec<Record> = Vec::new();
    let mut seen = BTreeSet::new();
    for d in dirs {
        let f = d.join("results.jsonl");
        let t = match std::fs::read_to_string(&f) {
            Ok(t) => t,
            Err(e) => {
                errln!("error[E0901]: {}: {e}", display_path(&f));
                return super::super::EXIT_BAD_INPUT;
            }
        };
        match table::read_records(&t, &display_path(&f)) {
            Ok(rs) => records.extend(
                rs.into_iter()
                    .filter(|r| seen.insert((r.case.clone(), r.method.clone()))),
            ),
            Err(e) => {
                errln!("error: {e}");
                return super::super::EXIT_BAD_INPUT;
            }
        }
    }
    let mut suites: Vec<String> = Vec::new();
    for r in &records {
        if !suites.contains(&r.suite) {
            suites.push(r.suite.clone());
        }
    }
    records.sort_by(|a, b| (a.suite.as_str(), &a.case).cmp(&(b.suite.as_str(), &b.case)));
    if let Some(d) = out {
        if let Err(e) = std::fs::create_dir_all(d) {
            errln!("error[E0901]: cannot create {}: {e}", display_path(d));
            return super::super::EXIT_BAD_INPUT;
        }
        let body: String = records
            .iter()
            .map(|r| table::record_line(r) + "\n")
            .collect();
        let mut s = super::super::Session::new();
        if !super::super::write_files(&[(d.join("results.jsonl"), body.as_str())], &mut s) {
            s.print_diagnostics();
            return super::super::EXIT_BAD_INPUT;
        }
    }
    print(&records, &suites, out)
}
