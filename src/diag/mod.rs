//! Diagnostics for every phase: source files, spans, collected diagnostics, rendering.
//!
//! A phase never stops at its first mistake: it pushes [`Diagnostic`]s into a [`Diagnostics`]
//! sink and carries on where it can. Rendering (rustc-like text or JSON) happens in one place,
//! [`render_text`] and [`render_json`], at the edge of the program.

pub mod codes;

use codespan_reporting::diagnostic as cs;
use codespan_reporting::files::SimpleFiles;
use codespan_reporting::term;
use serde::Serialize;
use std::fmt::Write as _;

pub use codes::Code;

/// Which loaded file a span points into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct FileId(pub u32);

/// A byte range in one loaded file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Span {
    pub file: FileId,
    pub start: u32,
    pub end: u32,
}

impl Span {
    pub fn new(file: FileId, start: usize, end: usize) -> Span {
        Span {
            file,
            start: start as u32,
            end: end as u32,
        }
    }
    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        debug_assert_eq!(self.file, other.file);
        Span {
            file: self.file,
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }
    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.end as usize
    }
}

/// One loaded file.
#[derive(Debug, Clone)]
pub struct SourceFile {
    pub name: String,
    pub text: String,
    line_starts: Vec<usize>,
    /// ASCII only: a column is a byte difference (no counting along a long line).
    ascii: bool,
}

/// A line/column position, both 1-based; the column counts characters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct LineCol {
    pub line: usize,
    pub column: usize,
}

impl SourceFile {
    fn new(name: String, text: String) -> SourceFile {
        // Lines end at `\n`, `\r\n` or a lone `\r` (old Mac files), as every editor reads them.
        let mut line_starts = vec![0];
        let b = text.as_bytes();
        line_starts.extend(
            (0..b.len())
                .filter(|&i| b[i] == b'\n' || (b[i] == b'\r' && b.get(i + 1) != Some(&b'\n')))
                .map(|i| i + 1),
        );
        SourceFile {
            name,
            ascii: text.is_ascii(),
            text,
            line_starts,
        }
    }

    /// The byte range of the line holding `offset`, without its line break.
    pub fn line_span(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset) - 1;
        let start = self.line_starts[line];
        let mut end = self
            .line_starts
            .get(line + 1)
            .copied()
            .unwrap_or(self.text.len());
        let b = self.text.as_bytes();
        while end > start && (b[end - 1] == b'\n' || b[end - 1] == b'\r') {
            end -= 1;
        }
        (start, end)
    }

    /// The 1-based line and character column of a byte offset.
    pub fn line_col(&self, offset: usize) -> LineCol {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset) - 1;
        let start = self.line_starts[line];
        let column = if self.ascii {
            offset - start
        } else {
            self.text
                .get(start..offset)
                .map_or(offset - start, |s| s.chars().count())
        };
        LineCol {
            line: line + 1,
            column: column + 1,
        }
    }
}

/// All files loaded in one run; spans index into it.
#[derive(Debug, Clone, Default)]
pub struct SourceMap {
    files: Vec<SourceFile>,
}

impl SourceMap {
    pub fn new() -> SourceMap {
        SourceMap::default()
    }
    /// Adds a file's text under a display name and returns its id.
    pub fn add(&mut self, name: impl Into<String>, text: impl Into<String>) -> FileId {
        self.files.push(SourceFile::new(name.into(), text.into()));
        FileId(self.files.len() as u32 - 1)
    }
    pub fn get(&self, id: FileId) -> &SourceFile {
        &self.files[id.0 as usize]
    }
    /// The last file added under this display name.
    pub fn find(&self, name: &str) -> Option<FileId> {
        self.files
            .iter()
            .rposition(|f| f.name == name)
            .map(|i| FileId(i as u32))
    }
    pub fn text(&self, id: FileId) -> &str {
        &self.get(id).text
    }
    /// The text a span covers.
    pub fn snippet(&self, span: Span) -> &str {
        self.text(span.file).get(span.range()).unwrap_or("")
    }
    /// `file:line:col` of the start of a span.
    pub fn locate(&self, span: Span) -> String {
        let f = self.get(span.file);
        let lc = f.line_col(span.start as usize);
        format!("{}:{}:{}", f.name, lc.line, lc.column)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Error,
    Warning,
}

/// A secondary place that a diagnostic points at.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Label {
    pub span: Span,
    pub message: String,
}

/// One finding: a code, a severity, a message, where, and what to do about it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    pub severity: Severity,
    pub code: Code,
    pub message: String,
    /// Where it is. `None` only for findings about no particular place (a missing file).
    pub span: Option<Span>,
    /// The text under the primary caret.
    pub label: String,
    pub labels: Vec<Label>,
    pub help: Option<String>,
    pub notes: Vec<String>,
    /// The JSON pointer of the place, when it is in a JSON input.
    pub pointer: Option<String>,
}

impl Diagnostic {
    fn new(severity: Severity, code: Code, span: Option<Span>, message: impl Into<String>) -> Self {
        Diagnostic {
            severity,
            code,
            message: message.into(),
            span,
            label: String::new(),
            labels: Vec::new(),
            help: None,
            notes: Vec::new(),
            pointer: None,
        }
    }
    pub fn error(code: Code, span: Span, message: impl Into<String>) -> Self {
        Self::new(Severity::Error, code, Some(span), message)
    }
    pub fn warning(code: Code, span: Span, message: impl Into<String>) -> Self {
        Self::new(Severity::Warning, code, Some(span), message)
    }
    /// An error tied to no place in any file (a file that cannot be read).
    pub fn error_nowhere(code: Code, message: impl Into<String>) -> Self {
        Self::new(Severity::Error, code, None, message)
    }
    /// The text under the primary caret.
    pub fn with_label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }
    pub fn with_secondary(mut self, span: Span, message: impl Into<String>) -> Self {
        self.labels.push(Label {
            span,
            message: message.into(),
        });
        self
    }
    pub fn with_help(mut self, help: impl Into<String>) -> Self {
        self.help = Some(help.into());
        self
    }
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
    }
    /// Adds `help` only when there is something to say.
    pub fn with_help_opt(self, help: Option<String>) -> Self {
        match help {
            Some(h) => self.with_help(h),
            None => self,
        }
    }
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
}

/// The sink every phase pushes into.
#[derive(Debug, Clone, Default)]
pub struct Diagnostics {
    items: Vec<Diagnostic>,
    /// How many of `items` are errors: phases ask after every statement, so it is kept,
    /// not counted (20,000 warnings made that quadratic).
    errors: usize,
}

impl Diagnostics {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn push(&mut self, mut d: Diagnostic) {
        // Every diagnostic names its fix: the code's usual one when the phase gave none.
        if d.help.is_none() {
            d.help = d.code.fix().map(str::to_string);
        }
        self.errors += usize::from(d.is_error());
        self.items.push(d);
    }
    pub fn has_errors(&self) -> bool {
        self.errors > 0
    }
    pub fn error_count(&self) -> usize {
        self.errors
    }
    pub fn warning_count(&self) -> usize {
        self.items.len() - self.error_count()
    }
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }
    pub fn len(&self) -> usize {
        self.items.len()
    }
    pub fn iter(&self) -> impl Iterator<Item = &Diagnostic> {
        self.items.iter()
    }
    pub fn extend(&mut self, other: Diagnostics) {
        self.errors += other.errors;
        self.items.extend(other.items);
    }
    /// The diagnostics in a stable order: by file, then position, then code; pass order breaks ties.
    pub fn sorted(&self) -> Vec<&Diagnostic> {
        let mut v: Vec<&Diagnostic> = self.items.iter().collect();
        v.sort_by_key(|d| (d.span.map(|s| (s.file, s.start)), d.code));
        v
    }
    /// Merges diagnostics that say the same thing (same severity, code and message) into the
    /// first, the others becoming "also here" labels: one undefined type used eleven times is
    /// one mistake, not eleven.
    pub fn coalesce(&mut self) {
        const SHOWN: usize = 8;
        let mut out: Vec<(Diagnostic, usize)> = Vec::with_capacity(self.items.len());
        // The first diagnostic of each (severity, code, message), found in constant time.
        let mut first: std::collections::HashMap<(bool, Code, String), usize> = Default::default();
        for d in std::mem::take(&mut self.items) {
            let key = (d.severity == Severity::Error, d.code, d.message.clone());
            let same = first.get(&key).map(|&i| &mut out[i]);
            match (same, d.span) {
                (Some((first, more)), Some(span)) => {
                    if *more < SHOWN {
                        first.labels.push(Label {
                            span,
                            message: "also here".to_string(),
                        });
                    }
                    *more += 1;
                }
                _ => {
                    first.entry(key).or_insert(out.len());
                    out.push((d, 0));
                }
            }
        }
        self.items = out
            .into_iter()
            .map(|(mut d, more)| {
                if more > SHOWN {
                    let n = more - SHOWN;
                    d.notes.push(format!(
                        "and {n} more place{}",
                        if n == 1 { "" } else { "s" }
                    ));
                }
                d
            })
            .collect();
        self.errors = self.items.iter().filter(|d| d.is_error()).count();
    }

    /// For adding what a later pass knows (a JSON pointer); a diagnostic's severity stays.
    pub fn iter_mut(&mut self) -> std::slice::IterMut<'_, Diagnostic> {
        self.items.iter_mut()
    }

    pub fn into_vec(self) -> Vec<Diagnostic> {
        self.items
    }
}

/// Renders diagnostics like rustc does. Colour only when `color` is set (a terminal).
pub fn render_text(map: &SourceMap, diags: &Diagnostics, color: bool) -> String {
    let mut files = SimpleFiles::new();
    for f in &map.files {
        // codespan breaks lines at `\n` only: a lone `\r` becomes one (same length, so every
        // offset stays where it was).
        files.add(f.name.clone(), lone_cr_as_lf(&f.text));
    }
    let config = term::Config::default();
    let mut out = String::new();
    let styles = term::Styles::default();
    for d in diags.sorted() {
        // A label on a very long line (a one-line JSON spec, a 2,000-object `:objects` line)
        // is shown in a window around it: the whole line would drown the message.
        if touches_long_line(map, d) {
            out.push_str(&render_windowed(map, d));
            continue;
        }
        let cd = to_codespan(d);
        let rendered = if color {
            let mut buf = term::termcolor::Buffer::ansi();
            let mut w = term::StylesWriter::new(&mut buf, &styles);
            term::emit_to_write_style(&mut w, &config, &files, &cd)
                .map(|()| String::from_utf8_lossy(buf.as_slice()).into_owned())
        } else {
            term::emit_into_string(&config, &files, &cd)
        };
        match rendered {
            Ok(text) => out.push_str(&text),
            // A span outside its file is a bug in a phase; still say what we know.
            Err(_) => {
                let _ = writeln!(
                    out,
                    "{}[{}]: {}",
                    severity_word(d.severity),
                    d.code,
                    d.message
                );
            }
        }
    }
    out
}

/// Lines longer than this are shown in a window around each label.
const LONG_LINE: usize = 300;
/// Characters shown on each side of a label in such a window.
const WINDOW: usize = 60;

fn touches_long_line(map: &SourceMap, d: &Diagnostic) -> bool {
    d.span
        .into_iter()
        .chain(d.labels.iter().map(|l| l.span))
        .any(|s| {
            let Some(f) = map.files.get(s.file.0 as usize) else {
                return false;
            };
            let (a, b) = f.line_span(s.start as usize);
            b - a > LONG_LINE
        })
}

/// The largest char boundary of `text` at or below `i`.
fn floor_boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// A diagnostic in codespan's plain layout, each label's line cut to a window around it.
fn render_windowed(map: &SourceMap, d: &Diagnostic) -> String {
    let mut out = format!("{}[{}]: {}\n", severity_word(d.severity), d.code, d.message);
    let mut labels: Vec<(Span, &str, char)> = Vec::new();
    if let Some(s) = d.span {
        labels.push((s, &d.label, '^'));
    }
    labels.extend(d.labels.iter().map(|l| (l.span, l.message.as_str(), '-')));
    let gutter = labels
        .iter()
        .map(|(s, _, _)| {
            map.get(s.file)
                .line_col(s.start as usize)
                .line
                .to_string()
                .len()
        })
        .max()
        .unwrap_or(1);
    let pad = " ".repeat(gutter);
    if let Some(s) = d.span.or(labels.first().map(|l| l.0)) {
        let _ = writeln!(out, "{pad} ┌─ {}", map.locate(s));
    }
    for (s, msg, mark) in labels {
        let f = map.get(s.file);
        let text = f.text.as_str();
        let lc = f.line_col(s.start as usize);
        let (ls, le) = f.line_span(s.start as usize);
        let a = floor_boundary(text, (s.start as usize).saturating_sub(WINDOW).max(ls));
        let span_end = (s.end as usize).min(le).max(s.start as usize);
        let b = floor_boundary(text, (span_end + WINDOW).min(le));
        let left = if a > ls { "…" } else { "" };
        let right = if b < le { "…" } else { "" };
        let shown: String = text[a..b]
            .chars()
            .map(|c| match c {
                '\t' => ' ',
                c if c.is_ascii_control() => '?',
                c => c,
            })
            .collect();
        let _ = writeln!(out, "{pad} │");
        let _ = writeln!(out, "{:>gutter$} │ {left}{shown}{right}", lc.line);
        let lead = left.chars().count()
            + text[a..floor_boundary(text, s.start as usize)]
                .chars()
                .count();
        let width = text[floor_boundary(text, s.start as usize)..floor_boundary(text, span_end)]
            .chars()
            .count()
            .clamp(1, 2 * WINDOW);
        let marks: String = std::iter::repeat_n(mark, width).collect();
        let _ = writeln!(out, "{pad} │ {}{marks} {msg}", " ".repeat(lead));
    }
    let mut notes: Vec<String> = d.notes.clone();
    if let Some(p) = &d.pointer {
        notes.insert(0, format!("at JSON pointer {p}"));
    }
    if let Some(h) = &d.help {
        notes.push(format!("help: {h}"));
    }
    if !notes.is_empty() {
        let _ = writeln!(out, "{pad} │");
    }
    for n in notes {
        let _ = writeln!(out, "{pad} = {n}");
    }
    out.push('\n');
    out
}

fn severity_word(s: Severity) -> &'static str {
    match s {
        Severity::Error => "error",
        Severity::Warning => "warning",
    }
}

fn to_codespan(d: &Diagnostic) -> cs::Diagnostic<usize> {
    let sev = match d.severity {
        Severity::Error => cs::Severity::Error,
        Severity::Warning => cs::Severity::Warning,
    };
    let mut labels = Vec::new();
    if let Some(span) = d.span {
        labels.push(cs::Label::primary(span.file.0 as usize, span.range()).with_message(&d.label));
    }
    for l in &d.labels {
        labels.push(
            cs::Label::secondary(l.span.file.0 as usize, l.span.range()).with_message(&l.message),
        );
    }
    let mut notes: Vec<String> = d.notes.clone();
    if let Some(p) = &d.pointer {
        notes.insert(0, format!("at JSON pointer {p}"));
    }
    if let Some(h) = &d.help {
        notes.push(format!("help: {h}"));
    }
    cs::Diagnostic::new(sev)
        .with_code(d.code.as_str())
        .with_message(&d.message)
        .with_labels(labels)
        .with_notes(notes)
}

/// A place in JSON output.
#[derive(Debug, Clone, Serialize)]
pub struct JsonPlace {
    pub file: String,
    pub line: usize,
    pub column: usize,
    pub end_line: usize,
    pub end_column: usize,
}

fn place(map: &SourceMap, span: Span) -> JsonPlace {
    let f = map.get(span.file);
    let a = f.line_col(span.start as usize);
    let b = f.line_col(span.end as usize);
    JsonPlace {
        file: f.name.clone(),
        line: a.line,
        column: a.column,
        end_line: b.line,
        end_column: b.column,
    }
}

/// One diagnostic as JSON: severity, code, message, file, line, column, end, labels, help, notes.
pub fn diagnostic_json(map: &SourceMap, d: &Diagnostic) -> serde_json::Value {
    let mut o = serde_json::Map::new();
    o.insert(
        "severity".into(),
        serde_json::json!(severity_word(d.severity)),
    );
    o.insert("code".into(), serde_json::json!(d.code.as_str()));
    o.insert("message".into(), serde_json::json!(d.message));
    match d.span {
        Some(span) => {
            let p = place(map, span);
            o.insert("file".into(), serde_json::json!(p.file));
            o.insert("line".into(), serde_json::json!(p.line));
            o.insert("column".into(), serde_json::json!(p.column));
            o.insert("end_line".into(), serde_json::json!(p.end_line));
            o.insert("end_column".into(), serde_json::json!(p.end_column));
        }
        None => {
            for k in ["file", "line", "column", "end_line", "end_column"] {
                o.insert(k.into(), serde_json::Value::Null);
            }
        }
    }
    o.insert("label".into(), serde_json::json!(d.label));
    let labels: Vec<serde_json::Value> = d
        .labels
        .iter()
        .map(|l| {
            let mut v = serde_json::to_value(place(map, l.span)).unwrap_or_default();
            v["message"] = serde_json::json!(l.message);
            v
        })
        .collect();
    o.insert("labels".into(), serde_json::Value::Array(labels));
    o.insert("pointer".into(), serde_json::json!(d.pointer));
    o.insert("help".into(), serde_json::json!(d.help));
    o.insert("notes".into(), serde_json::json!(d.notes));
    serde_json::Value::Object(o)
}

/// All diagnostics as a JSON array, in the stable order of [`Diagnostics::sorted`].
pub fn render_json(map: &SourceMap, diags: &Diagnostics) -> serde_json::Value {
    serde_json::Value::Array(
        diags
            .sorted()
            .into_iter()
            .map(|d| diagnostic_json(map, d))
            .collect(),
    )
}

/// "did you mean `x`?" for the closest of `candidates`, if one is close enough.
pub fn did_you_mean<'a>(
    wanted: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<String> {
    closest(wanted, candidates).map(|c| format!("did you mean `{c}`?"))
}

/// The candidate closest to `wanted`: by edit distance when it is close enough to be a
/// typo; else by the forms LLMs write names in (`block3` for `b3`, `block_a` for `a`,
/// `put-on` for `stack`), when exactly one candidate has that form.
pub fn closest<'a>(wanted: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let all: Vec<&'a str> = candidates.into_iter().collect();
    if let Some(c) = synonym(wanted, &all) {
        return Some(c);
    }
    let mut best: Option<(f64, &str)> = None;
    for &c in &all {
        let score = strsim::normalized_damerau_levenshtein(wanted, c);
        // A name contained in the other (`table` vs `on-table`) counts as close too, unless the
        // shorter is a mere fragment of the longer (`on` in `ontable`, `?r` in `?robot`).
        let (short, long) = if c.len() <= wanted.len() {
            (c, wanted)
        } else {
            (wanted, c)
        };
        let contained = long.contains(short) && short.len() >= 4 && 2 * short.len() >= long.len();
        let score = if contained { score.max(0.7) } else { score };
        if score >= 0.6 && best.is_none_or(|(b, _)| score > b) {
            best = Some((score, c));
        }
    }
    best.map(|(_, c)| c).or_else(|| by_form(wanted, &all))
}

/// Words LLMs use for the usual planning actions, with the names domains give them.
const SYNONYMS: &[(&[&str], &[&str])] = &[
    (
        &[
            "put-on",
            "puton",
            "place-on",
            "put-on-top",
            "stack-on",
            "stackon",
        ],
        &["stack"],
    ),
    (
        &["take-off", "takeoff", "remove", "unstack-from", "pick-off"],
        &["unstack"],
    ),
    (
        &["pickup", "pick", "grasp", "grab", "take", "lift"],
        &["pick-up", "pickup"],
    ),
    (
        &["putdown", "put", "place", "drop", "release", "set-down"],
        &["put-down", "putdown"],
    ),
    (
        &["go", "goto", "go-to", "walk", "drive", "navigate"],
        &["move"],
    ),
];

/// The one candidate that is the usual name of what `wanted` says (`put-on`: `stack`).
fn synonym<'a>(wanted: &str, all: &[&'a str]) -> Option<&'a str> {
    let w = wanted.to_ascii_lowercase();
    let (_, means) = SYNONYMS
        .iter()
        .find(|(says, _)| says.contains(&w.as_str()))?;
    let mut it = all.iter().filter(|c| means.contains(c));
    match (it.next(), it.next()) {
        (Some(c), None) => Some(*c),
        _ => None,
    }
}

/// The one candidate `wanted` names in another form, if exactly one fits.
fn by_form<'a>(wanted: &str, all: &[&'a str]) -> Option<&'a str> {
    let w = wanted.to_ascii_lowercase();
    let unique = |fits: &dyn Fn(&str) -> bool| -> Option<&'a str> {
        let mut it = all.iter().filter(|c| fits(c));
        match (it.next(), it.next()) {
            (Some(c), None) => Some(*c),
            _ => None,
        }
    };
    // Separators and case: `Pick_Up` for `pick-up`.
    let squash = |s: &str| -> String {
        s.chars()
            .filter(|c| c.is_ascii_alphanumeric())
            .collect::<String>()
            .to_ascii_lowercase()
    };
    let sw = squash(&w);
    if let Some(c) = unique(&|c: &str| squash(c) == sw) {
        return Some(c);
    }
    // A word and a number, `block3` or `block_3`, for a name of the word's initial and the
    // number, `b3`; or a word and a name, `block_a`, for the name, `a`.
    let letters: String = sw.chars().take_while(|c| c.is_ascii_alphabetic()).collect();
    let digits: String = sw[letters.len()..].to_string();
    if letters.len() >= 2 && !digits.is_empty() && digits.chars().all(|c| c.is_ascii_digit()) {
        let short = format!("{}{digits}", &letters[..1]);
        if let Some(c) = unique(&|c: &str| squash(c) == short || squash(c) == digits) {
            return Some(c);
        }
    }
    if let Some((_, tail)) = w.rsplit_once(['_', '-'])
        && !tail.is_empty()
        && let Some(c) = unique(&|c: &str| c == tail)
    {
        return Some(c);
    }
    None
}

/// A short list of names for a hint: "a, b, c" or "a, b, c, … (12 in all)".
pub fn list_names<'a>(names: impl IntoIterator<Item = &'a str>, max: usize) -> String {
    let all: Vec<&str> = names.into_iter().collect();
    if all.is_empty() {
        return "none".to_string();
    }
    if all.len() <= max {
        all.join(", ")
    } else {
        format!("{}, … ({} in all)", all[..max].join(", "), all.len())
    }
}

/// The text with every `\r` not followed by `\n` replaced by `\n`, and other control
/// characters (a NUL in a corrupt file) by `?`, byte for byte, so no offset moves and no
/// terminal receives them raw.
fn lone_cr_as_lf(text: &str) -> String {
    if !text.contains(|c: char| c.is_ascii_control() && c != '\n' && c != '\t') {
        return text.to_string();
    }
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    for (i, c) in text.char_indices() {
        if c == '\r' && b.get(i + 1) != Some(&b'\n') {
            out.push('\n');
        } else if c.is_ascii_control() && c != '\n' && c != '\t' && c != '\r' {
            out.push('?');
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod name_tests {
    use super::closest;

    #[test]
    fn names_as_llms_write_them_find_the_real_one() {
        let objs = ["b1", "b2", "b3", "a", "table0"];
        assert_eq!(closest("block3", objs), Some("b3"));
        assert_eq!(closest("block_3", objs), Some("b3"));
        assert_eq!(closest("block_a", objs), Some("a"));
        assert_eq!(closest("Table0", objs), Some("table0"));
        let acts = ["pick-up", "put-down", "stack", "unstack"];
        assert_eq!(closest("put-on", acts), Some("stack"));
        assert_eq!(closest("take-off", acts), Some("unstack"));
        assert_eq!(closest("pickup", acts), Some("pick-up"));
        assert_eq!(closest("Pick_Up", acts), Some("pick-up"));
        // Typos still go by edit distance; nothing far is suggested.
        assert_eq!(closest("stak", acts), Some("stack"));
        assert_eq!(closest("teleport", acts), None);
    }
}
