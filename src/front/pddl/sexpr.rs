//! The tree layer: PDDL text to spanned s-expressions, with a hand-written scanner (the rules
//! are `grammar/pddl.pest`, which a test runs beside it on every corpus file and on random text).
//!
//! When the brackets do not balance, a parser's "expected `)`" at the end of the file helps no one,
//! so [`parse`] finds the `(` that is most likely missing its `)` itself (the innermost list
//! left open, or the one whose contents are indented less than it) and says so there.

use crate::diag::{Diagnostic, Diagnostics, FileId, Span, codes};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AtomKind {
    Variable,
    Keyword,
    Number,
    Name,
}

#[derive(Debug, Clone, PartialEq)]
pub enum SexpKind {
    List(Vec<Sexp>),
    /// An atom, lower-cased (PDDL names are case-insensitive).
    Atom(AtomKind, String),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Sexp {
    pub kind: SexpKind,
    pub span: Span,
}

impl Sexp {
    pub fn as_list(&self) -> Option<&[Sexp]> {
        match &self.kind {
            SexpKind::List(xs) => Some(xs),
            SexpKind::Atom(..) => None,
        }
    }
    pub fn as_atom(&self) -> Option<(AtomKind, &str)> {
        match &self.kind {
            SexpKind::Atom(k, s) => Some((*k, s)),
            SexpKind::List(_) => None,
        }
    }
    /// The atom's text if this is a name (`and`, `block`), else `None`.
    pub fn name(&self) -> Option<&str> {
        match self.as_atom() {
            Some((AtomKind::Name, s)) => Some(s),
            _ => None,
        }
    }
    pub fn keyword(&self) -> Option<&str> {
        match self.as_atom() {
            Some((AtomKind::Keyword, s)) => Some(s),
            _ => None,
        }
    }
    /// The head name of a list: `and` for `(and ...)`.
    pub fn head(&self) -> Option<&str> {
        self.as_list()
            .and_then(|xs| xs.first())
            .and_then(|h| h.as_atom())
            .map(|(_, s)| s)
    }
    /// A short description for "expected X, found Y" messages.
    pub fn describe(&self) -> String {
        match &self.kind {
            SexpKind::List(xs) if xs.is_empty() => "`()`".to_string(),
            SexpKind::List(_) => match self.head() {
                Some(h) => format!("a list `({h} ...)`"),
                None => "a list".to_string(),
            },
            SexpKind::Atom(AtomKind::Variable, s) => format!("the variable `{s}`"),
            SexpKind::Atom(AtomKind::Keyword, s) => format!("the keyword `{s}`"),
            SexpKind::Atom(AtomKind::Number, s) => format!("the number `{s}`"),
            SexpKind::Atom(AtomKind::Name, s) => format!("`{s}`"),
        }
    }
}

/// How deep PDDL lists may nest. Real domains stay below 30; the bound keeps the parser and
/// every later phase (each recursing once per level) far from the end of the stack.
pub const MAX_DEPTH: usize = 500;

/// Parses one file into its top-level items. Bracket and token errors go to `diags`.
pub fn parse(file: FileId, text: &str, diags: &mut Diagnostics) -> Option<Vec<Sexp>> {
    if let Some(d) = check_brackets(file, text) {
        diags.push(d);
        return None;
    }
    Some(scan(file, text))
}

/// The scanner, for text whose brackets balance (checked first). The lexical rules:
/// - white space is Unicode `White_Space`, plus a byte order mark between items;
/// - a comment runs from `;` to the end of the line (`\n`, `\r\n` or `\r`);
/// - an atom runs to the next `(`, `)`, `;` or white space, and is classified by its text:
///   `?x` a variable, `:x` a keyword, `-?[0-9]+(\.[0-9]+)?` a number, anything else
///   (`?` and `:` alone too) a name.
///
/// Every character is white space, a bracket, a comment or part of an atom, so balanced text
/// always scans.
fn scan(file: FileId, text: &str) -> Vec<Sexp> {
    let bytes = text.as_bytes();
    // The open lists: the offset of each `(` and the items read inside it so far; the bottom
    // entry holds the file's top-level items.
    let mut open: Vec<(usize, Vec<Sexp>)> = vec![(0, Vec::new())];
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'(' => {
                open.push((i, Vec::new()));
                i += 1;
            }
            b')' => {
                // Balanced: a `)` always closes a list opened in this file.
                if open.len() > 1 {
                    let (at, items) = open.pop().unwrap_or_default();
                    let list = Sexp {
                        kind: SexpKind::List(items),
                        span: Span::new(file, at, i + 1),
                    };
                    if let Some((_, parent)) = open.last_mut() {
                        parent.push(list);
                    }
                }
                i += 1;
            }
            b';' => {
                while i < bytes.len() && bytes[i] != b'\n' && bytes[i] != b'\r' {
                    i += 1;
                }
            }
            b if b.is_ascii_whitespace() || b == 0x0b => i += 1,
            b if b < 0x80 => i = atom(file, text, i, &mut open),
            _ => {
                let c = text[i..].chars().next().unwrap_or(' ');
                if c.is_whitespace() || c == '\u{feff}' {
                    i += c.len_utf8();
                } else {
                    i = atom(file, text, i, &mut open);
                }
            }
        }
    }
    open.pop().map(|(_, items)| items).unwrap_or_default()
}

/// Reads the atom starting at `start` into the innermost open list; returns where it ends.
fn atom(file: FileId, text: &str, start: usize, open: &mut [(usize, Vec<Sexp>)]) -> usize {
    let bytes = text.as_bytes();
    let mut end = start;
    while end < bytes.len() {
        let b = bytes[end];
        if b < 0x80 {
            if matches!(b, b'(' | b')' | b';') || b.is_ascii_whitespace() || b == 0x0b {
                break;
            }
            end += 1;
        } else {
            let c = text[end..].chars().next().unwrap_or(' ');
            if c.is_whitespace() {
                break;
            }
            end += c.len_utf8();
        }
    }
    let word = &text[start..end];
    let kind = match word.as_bytes() {
        [b'?', _, ..] => AtomKind::Variable,
        [b':', _, ..] => AtomKind::Keyword,
        _ if is_number(word) => AtomKind::Number,
        _ => AtomKind::Name,
    };
    let folded = if word.is_ascii() {
        word.to_ascii_lowercase()
    } else {
        word.to_lowercase()
    };
    if let Some((_, items)) = open.last_mut() {
        items.push(Sexp {
            kind: SexpKind::Atom(kind, folded),
            span: Span::new(file, start, end),
        });
    }
    end
}

/// `-?[0-9]+(\.[0-9]+)?`, the whole word.
fn is_number(word: &str) -> bool {
    let digits = word.strip_prefix('-').unwrap_or(word);
    let (whole, frac) = match digits.split_once('.') {
        Some((w, f)) => (w, Some(f)),
        None => (digits, None),
    };
    let all_digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    all_digits(whole) && frac.is_none_or(all_digits)
}

/// Finds unbalanced brackets before the scanner runs, to say where the mistake most likely is.
fn check_brackets(file: FileId, text: &str) -> Option<Diagnostic> {
    // Each open `(`: offset, line, column. A list whose child starts a later line at a column no
    // deeper than the list's own `(` is the likely culprit (the first such list in the file).
    struct Open {
        at: usize,
        line: usize,
        col: usize,
    }
    let mut stack: Vec<Open> = Vec::new();
    let mut suspicious: Option<(usize, usize)> = None; // (list's `(`, child's `(`)
    let (mut line, mut col, mut line_start_seen) = (1usize, 0usize, true);
    let mut chars = text.char_indices().peekable();
    while let Some((i, c)) = chars.next() {
        match c {
            ';' => {
                while let Some(&(_, c2)) = chars.peek() {
                    if c2 == '\n' || c2 == '\r' {
                        break;
                    }
                    chars.next();
                }
                continue;
            }
            '\r' if text.as_bytes().get(i + 1) == Some(&b'\n') => continue,
            '\n' | '\r' => {
                line += 1;
                col = 0;
                line_start_seen = true;
                continue;
            }
            '(' => {
                if line_start_seen
                    && let Some(parent) = stack.last()
                    && parent.line < line
                    && col <= parent.col
                    && suspicious.is_none()
                {
                    suspicious = Some((parent.at, i));
                }
                stack.push(Open { at: i, line, col });
                if stack.len() > MAX_DEPTH {
                    return Some(
                        Diagnostic::error(
                            codes::SYNTAX,
                            Span::new(file, i, i + 1),
                            format!("lists nest deeper than {MAX_DEPTH} levels here"),
                        )
                        .with_label("too deep")
                        .with_help(
                            "write the formula flatter: `(and (and a b) c)` is `(and a b c)`",
                        ),
                    );
                }
            }
            ')' if stack.pop().is_none() => {
                return Some(
                    Diagnostic::error(
                        codes::UNEXPECTED_CLOSE,
                        Span::new(file, i, i + 1),
                        "unexpected `)`",
                    )
                    .with_label("this closes nothing")
                    .with_help("remove it, or add the `(` it was meant to close"),
                );
            }
            _ => {}
        }
        if !c.is_whitespace() {
            line_start_seen = false;
        }
        col += 1;
    }
    let innermost = stack.last()?;
    let (at, child) = suspicious.map_or((innermost.at, None), |(a, c)| (a, Some(c)));
    let mut d = Diagnostic::error(
        codes::UNCLOSED,
        Span::new(file, at, at + 1),
        "unclosed `(`: a `)` is missing",
    )
    .with_label("this `(` is never closed");
    if let Some(c) = child {
        d = d.with_secondary(
            Span::new(file, c, c + 1),
            "this list is indented no deeper than the one above, which probably lacks its `)`",
        );
    }
    let open = stack.len();
    Some(d.with_help(format!(
        "{open} `(` {} still open at the end of the file; add the missing `)`",
        if open == 1 { "is" } else { "are" }
    )))
}

#[cfg(test)]
mod tests {
    //! The scanner against the grammar: pest's reading of `grammar/pddl.pest` is the reference,
    //! on every PDDL file of the corpus and on random text built from the characters where the
    //! rules differ (brackets, comments, line ends, Unicode white space, a byte order mark,
    //! signs, dots and digits, `?` and `:`).
    use super::*;
    use pest::Parser;
    use pest_derive::Parser;

    #[derive(Parser)]
    #[grammar = "../grammar/pddl.pest"]
    struct Reference;

    fn reference(file: FileId, text: &str) -> Option<Vec<Sexp>> {
        fn build(file: FileId, pair: pest::iterators::Pair<'_, Rule>) -> Sexp {
            let sp = pair.as_span();
            let span = Span::new(file, sp.start(), sp.end());
            let kind = match pair.as_rule() {
                Rule::list => SexpKind::List(pair.into_inner().map(|p| build(file, p)).collect()),
                rule => {
                    let kind = match rule {
                        Rule::variable => AtomKind::Variable,
                        Rule::keyword => AtomKind::Keyword,
                        Rule::number => AtomKind::Number,
                        _ => AtomKind::Name,
                    };
                    SexpKind::Atom(kind, pair.as_str().to_lowercase())
                }
            };
            Sexp { kind, span }
        }
        let mut pairs = Reference::parse(Rule::file, text).ok()?;
        Some(
            pairs
                .next()?
                .into_inner()
                .filter(|p| p.as_rule() != Rule::EOI)
                .map(|p| build(file, p))
                .collect(),
        )
    }

    fn agree(text: &str) {
        let file = FileId(0);
        if check_brackets(file, text).is_some() {
            return;
        }
        let ours = scan(file, text);
        let theirs = reference(file, text);
        assert_eq!(
            Some(ours),
            theirs,
            "the scanner and the grammar disagree on {text:?}"
        );
    }

    #[test]
    fn agrees_with_the_grammar_on_random_text() {
        const PIECES: &[&str] = &[
            "(", ")", "(", ")", " ", " ", "\n", "\r", "\r\n", "\t", "\u{b}", "\u{c}", ";", ";c",
            "\u{feff}", "\u{a0}", "\u{85}", "\u{2028}", "\u{3000}", "?", ":", "-", ".", "0", "5",
            "12", "a", "B", "on", "é", "Σ", "İ", "=", "<=",
        ];
        let mut seed: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let mut checked = 0;
        for _ in 0..20_000 {
            let len = (next() % 24) as usize;
            let text: String = (0..len)
                .map(|_| PIECES[(next() % PIECES.len() as u64) as usize])
                .collect();
            if check_brackets(FileId(0), &text).is_none() {
                checked += 1;
            }
            agree(&text);
        }
        assert!(checked > 2_000, "too few balanced samples: {checked}");
    }

    #[test]
    fn agrees_with_the_grammar_on_the_corpus() {
        let root = std::env::var_os("CASTL_CORPUS")
            .map(std::path::PathBuf::from)
            .unwrap_or_else(|| {
                std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/corpus")
            });
        let mut stack = vec![
            root.clone(),
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("domains"),
        ];
        let mut files = 0;
        while let Some(dir) = stack.pop() {
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            for e in entries.flatten() {
                let path = e.path();
                if path.is_dir() {
                    stack.push(path);
                } else if path.extension().is_some_and(|x| x == "pddl") {
                    // The largest generated files take pest seconds each; the scanner's rules
                    // do not depend on size.
                    if e.metadata().is_ok_and(|m| m.len() < 400_000)
                        && let Ok(text) = std::fs::read_to_string(&path)
                    {
                        agree(&text);
                        files += 1;
                    }
                }
            }
        }
        assert!(
            files > 0,
            "no PDDL files found under {} or domains/",
            root.display()
        );
    }

    #[test]
    fn classifies_atoms() {
        let items = scan(FileId(0), "(?x :k -5 0.75 5. 5a ? : -  ABC)");
        let kinds: Vec<(AtomKind, &str)> = items[0]
            .as_list()
            .expect("a list")
            .iter()
            .map(|x| x.as_atom().expect("an atom"))
            .collect();
        use AtomKind::*;
        assert_eq!(
            kinds,
            [
                (Variable, "?x"),
                (Keyword, ":k"),
                (Number, "-5"),
                (Number, "0.75"),
                (Name, "5."),
                (Name, "5a"),
                (Name, "?"),
                (Name, ":"),
                (Name, "-"),
                (Name, "abc"),
            ]
        );
    }
}
