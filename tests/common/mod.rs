//! Shared test helpers: finding the corpus, pairing its problems with their domains, loading.
#![allow(dead_code)]

use castl::diag::{Diagnostics, SourceMap, render_text};
use castl::front::pddl;
use std::path::{Path, PathBuf};

/// The shared corpus: `$CASTL_CORPUS`, or `../shared/corpus` beside the clone. `None` (and a
/// note on stderr) when it is absent, so that a clone elsewhere still passes.
pub fn corpus() -> Option<PathBuf> {
    let p = std::env::var_os("CASTL_CORPUS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus"));
    if p.join("INDEX.md").is_file() {
        Some(p)
    } else {
        eprintln!(
            "note: corpus not found at {} (set CASTL_CORPUS); skipping",
            p.display()
        );
        None
    }
}

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every file under `dir` with the extension, sorted.
pub fn files_with_ext(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == ext) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// What a PDDL file holds, read from its text (not from castl).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Kind {
    pub domain: Option<String>,
    pub problem_for: Option<String>,
}

fn squash(text: &str) -> String {
    // Lower case, comments dropped, white space folded: enough to find `(define (domain x)`.
    let mut out = String::new();
    for line in text.lines() {
        let line = line.split(';').next().unwrap_or("");
        out.push_str(&line.to_lowercase());
        out.push(' ');
    }
    out.split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .replace("( ", "(")
        .replace(" )", ")")
}

fn word_after<'a>(s: &'a str, pat: &str) -> Option<&'a str> {
    let i = s.find(pat)? + pat.len();
    s[i..]
        .split(|c: char| c.is_whitespace() || c == ')' || c == '(')
        .find(|w| !w.is_empty())
}

pub fn kind(path: &Path) -> Kind {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let s = squash(&text);
    Kind {
        domain: word_after(&s, "(define (domain").map(str::to_string),
        problem_for: word_after(&s, "(:domain").map(str::to_string),
    }
}

/// The requirement flags a file declares, from its text.
pub fn declared_requirements(path: &Path) -> Vec<String> {
    let s = squash(&std::fs::read_to_string(path).unwrap_or_default());
    let mut out = Vec::new();
    let mut rest = s.as_str();
    while let Some(i) = rest.find("(:requirements") {
        let tail = &rest[i + 14..];
        let end = tail.find(')').unwrap_or(tail.len());
        out.extend(tail[..end].split_whitespace().map(str::to_string));
        rest = &tail[end..];
    }
    out
}

/// A problem and the domain it belongs to.
#[derive(Debug, Clone)]
pub struct Pair {
    pub domain: PathBuf,
    pub problem: PathBuf,
}

/// Pairs every problem file under `root` with its domain: a `domain-<stem>.pddl` beside it, else
/// the domain file nearest above it (same folder, then parents) whose declared name matches the
/// problem's `(:domain ...)`, else the only domain file there. Files holding both come paired
/// with themselves.
pub fn pairs(root: &Path) -> Vec<Pair> {
    let files = files_with_ext(root, "pddl");
    let kinds: Vec<(PathBuf, Kind)> = files.iter().map(|f| (f.clone(), kind(f))).collect();
    let domains: Vec<&(PathBuf, Kind)> = kinds.iter().filter(|(_, k)| k.domain.is_some()).collect();
    let mut out = Vec::new();
    for (p, k) in &kinds {
        let Some(want) = &k.problem_for else { continue };
        if k.domain.is_some() {
            out.push(Pair {
                domain: p.clone(),
                problem: p.clone(),
            });
            continue;
        }
        let stem = p.file_stem().and_then(|s| s.to_str()).unwrap_or_default();
        let special = p.with_file_name(format!("domain-{stem}.pddl"));
        if special.is_file() {
            out.push(Pair {
                domain: special,
                problem: p.clone(),
            });
            continue;
        }
        let mut dir = p.parent();
        let mut found = None;
        while let Some(d) = dir {
            if !d.starts_with(root) {
                break;
            }
            let here: Vec<&&(PathBuf, Kind)> = domains
                .iter()
                .filter(|(f, _)| f.parent() == Some(d))
                .collect();
            if !here.is_empty() {
                found = here
                    .iter()
                    .find(|(_, dk)| dk.domain.as_deref() == Some(want.as_str()))
                    .or_else(|| {
                        here.iter()
                            .find(|(f, _)| f.file_name().is_some_and(|n| n == "domain.pddl"))
                    })
                    .or(if here.len() == 1 { here.first() } else { None })
                    .map(|(f, _)| f.clone());
                break;
            }
            dir = d.parent();
        }
        if let Some(d) = found {
            out.push(Pair {
                domain: d,
                problem: p.clone(),
            });
        }
    }
    out
}

/// A path relative to `root`, with `/`.
pub fn rel(root: &Path, p: &Path) -> String {
    p.strip_prefix(root)
        .unwrap_or(p)
        .to_string_lossy()
        .replace('\\', "/")
}

/// Loads files into a source map under display names relative to `root`, and parses them.
pub fn parse_files(root: &Path, paths: &[&Path]) -> (SourceMap, Diagnostics, pddl::Parsed) {
    let mut map = SourceMap::new();
    let mut ids = Vec::new();
    let mut seen: Vec<&Path> = Vec::new();
    for p in paths {
        if seen.contains(p) {
            continue;
        }
        seen.push(p);
        let text =
            std::fs::read_to_string(p).unwrap_or_else(|e| panic!("reading {}: {e}", p.display()));
        ids.push(map.add(rel(root, p), text));
    }
    let mut diags = Diagnostics::new();
    let parsed = pddl::parse(&map, &ids, &mut diags);
    diags.coalesce();
    (map, diags, parsed)
}

pub fn render(map: &SourceMap, diags: &Diagnostics) -> String {
    render_text(map, diags, false)
}

/// INDEX.md's "requirements / features" column for each file (path relative to the corpus).
pub fn index_features(root: &Path) -> std::collections::BTreeMap<String, String> {
    let text = std::fs::read_to_string(root.join("INDEX.md")).unwrap_or_default();
    let mut out = std::collections::BTreeMap::new();
    for line in text.lines() {
        let cols: Vec<&str> = line.split(" | ").collect();
        if cols.len() >= 6 && cols[0].starts_with("| ") && cols[0].contains(".pddl") {
            out.insert(
                cols[0].trim_start_matches("| ").trim().to_string(),
                cols[5].to_string(),
            );
        }
    }
    out
}

/// A spec file's task, from its `# task: DOMAIN PROBLEM [SCENE]` line (for JSON, from a
/// `NAME.json.task` beside it or the `NAME.spec` of the same name): paths under `domains/`.
pub fn spec_task(path: &Path) -> (PathBuf, PathBuf, Option<PathBuf>) {
    let candidates = [
        path.to_path_buf(),
        PathBuf::from(format!("{}.task", path.display())),
        path.with_extension("spec"),
    ];
    for c in candidates {
        let Ok(text) = std::fs::read_to_string(&c) else {
            continue;
        };
        if let Some(line) = text.lines().find_map(|l| l.trim().strip_prefix("# task:")) {
            let w: Vec<&str> = line.split_whitespace().collect();
            let dir = repo().join("domains").join(w[0]);
            let scene = w.get(2).map(|s| dir.join(format!("{s}.json")));
            return (
                dir.join("domain.pddl"),
                dir.join(format!("{}.pddl", w[1])),
                scene,
            );
        }
    }
    panic!("{}: no `# task:` line", path.display());
}

/// `# expect: E0102 E0105` codes of a fixture (in the file or its `.task` companion).
pub fn expected_codes(path: &Path) -> Vec<String> {
    for c in [
        path.to_path_buf(),
        PathBuf::from(format!("{}.task", path.display())),
    ] {
        let Ok(text) = std::fs::read_to_string(&c) else {
            continue;
        };
        if let Some(line) = text
            .lines()
            .find_map(|l| l.trim().strip_prefix("# expect:"))
        {
            return line.split_whitespace().map(str::to_string).collect();
        }
    }
    Vec::new()
}

/// A task with its constraints (the problem's PDDL3 ones, then a spec's) and scene.
pub struct Case {
    pub task: castl::ir::Task,
    pub spec: castl::ir::spec::Spec,
    pub scene: castl::ir::scene::Scene,
}

/// Loads a task, a spec given as text, and a scene file through the library's pipeline;
/// panics on any error.
pub fn case(domain: &Path, problem: &Path, spec_text: Option<&str>, scene: Option<&Path>) -> Case {
    use castl::pipeline::{Input, Sources, TaskInputs, check};
    let mut src = Sources::new();
    let inputs = TaskInputs {
        domain: Input::path(domain),
        problem: Some(Input::path(problem)),
        spec: spec_text.map(|t| Input::text("spec", t)),
        scene: scene.map(Input::path),
    };
    let checked = check(&mut src, &inputs);
    src.diags.coalesce();
    assert!(!src.diags.has_errors(), "{}", render(&src.map, &src.diags));
    Case {
        task: checked.task().expect("task"),
        spec: checked.spec.expect("spec"),
        scene: checked.scene,
    }
}

/// The grounding of a case (panics if it does not ground).
/// A bundled case from `domains/<dir>`: its `domain.pddl`, a problem there, the spec
/// `specs/<spec>.spec` and a scene file there, each when given.
pub fn bundled(dir: &str, problem: &str, spec: Option<&str>, scene: Option<&str>) -> Case {
    let d = repo().join("domains").join(dir);
    let text = spec.map(|s| {
        std::fs::read_to_string(d.join(format!("specs/{s}.spec")))
            .unwrap_or_else(|e| panic!("spec {s}: {e}"))
    });
    case(
        &d.join("domain.pddl"),
        &d.join(problem),
        text.as_deref(),
        scene.map(|f| d.join(f)).as_deref(),
    )
}

/// The bundled specs of blocksworld p04 (with `scene-p04.json`): every constraint class.
pub const BW_P04_SPECS: [&str; 5] = [
    "p04-no",
    "p04-impl",
    "p04-glob",
    "p04-impl-glob",
    "p04-impl-glob-attr",
];

/// How many actions a plan file holds (its `(...)` lines); `None` when it cannot be read.
pub fn plan_length(path: &Path) -> Option<usize> {
    let text = std::fs::read_to_string(path).ok()?;
    Some(
        text.lines()
            .filter(|l| l.trim_start().starts_with('('))
            .count(),
    )
}

/// IPC-2000 blocksworld instance `i` of the corpus (typed), with the length of its optimal
/// plan (`None` when the corpus has none for it).
pub fn ipc_blocksworld(root: &Path, i: usize) -> (Case, Option<usize>) {
    let typed = root.join("01-blocksworld/ipc2000-4ops-typed");
    let c = case(
        &typed.join("domain.pddl"),
        &typed.join(format!("instances/instance-{i}.pddl")),
        None,
        None,
    );
    let n = plan_length(&root.join(format!(
        "01-blocksworld/ipc2000-4ops-untyped/plans/instance-{i}.plan"
    )));
    (c, n)
}

/// IPC-2014 childsnack (optimal track) instance `i` of the corpus.
pub fn childsnack(root: &Path, i: usize) -> Case {
    let cs = root.join("02-childsnack/ipc2014-optimal");
    case(
        &cs.join("domain.pddl"),
        &cs.join(format!("instances/instance-{i}.pddl")),
        None,
        None,
    )
}

/// A domain and problem given as text (a compiler's output), read back as a case through a
/// temporary directory named after `tag`.
pub fn read_back(tag: &str, domain: &str, problem: &str) -> Case {
    let dir = std::env::temp_dir().join(format!("castl-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::write(dir.join("domain.pddl"), domain).expect("write");
    std::fs::write(dir.join("problem.pddl"), problem).expect("write");
    let back = case(
        &dir.join("domain.pddl"),
        &dir.join("problem.pddl"),
        None,
        None,
    );
    let _ = std::fs::remove_dir_all(&dir);
    back
}

pub fn grounded(c: &Case) -> castl::ground::Grounded {
    castl::ground::ground(&c.task, Some(&c.spec), &c.scene, &mut Diagnostics::new())
        .expect("grounds")
}

/// The shortest plan of a ground task (SAT, sequential) up to `max` steps, as ground action
/// indices.
pub fn shortest(g: &castl::ground::Grounded, max: usize) -> Option<Vec<usize>> {
    use castl::encode::{Answer, Encoder};
    let mut e = Encoder::new(g, castl::back::sat::SatOutlet::new(None));
    (0..=max).find_map(|h| (e.check(h) == Answer::Sat).then(|| e.plan(h)))
}

/// Ground actions (indices into `g.actions`) as the plan the validator reads.
pub fn plan_of(c: &Case, g: &castl::ground::Grounded, actions: &[usize]) -> castl::ir::plan::Plan {
    g.plan(&c.task, actions)
}

/// The live backends this build has: the embedded SAT solver, and Z3 with the feature.
pub fn backends() -> Vec<&'static str> {
    let mut v = vec!["sat"];
    if cfg!(feature = "z3") {
        v.push("z3");
    }
    v
}

/// A live outlet of a backend named by [`backends`].
pub fn outlet(backend: &str) -> Box<dyn castl::encode::Outlet> {
    match backend {
        "sat" => Box::new(castl::back::sat::SatOutlet::new(None)),
        #[cfg(feature = "z3")]
        "z3" => Box::new(castl::back::z3::Z3Outlet::new(None)),
        other => panic!("no backend {other}"),
    }
}

/// Runs the `castl` binary in the repository's folder.
pub fn castl(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_castl"))
        .current_dir(repo())
        .args(args)
        .output()
        .expect("run castl")
}

/// A command's standard output, as text.
pub fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A command's standard error, as text.
pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A temporary directory, removed when dropped.
pub struct TempDir(pub PathBuf);

impl std::ops::Deref for TempDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A fresh temporary directory for a test (the tag and the process id in its name).
pub fn tempdir(tag: &str) -> TempDir {
    let d = std::env::temp_dir().join(format!("castl-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    TempDir(d)
}
