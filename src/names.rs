//! Names for the targets castl writes: one rule per target, in one place.
//!
//! - Ground names (`on_b1_b2`, `stack_c_b`), which every back end starts from: SMT-LIB
//!   simple-symbol characters only (others become `_`), unique (a `~2`, `~3` suffix on
//!   repeats). [`unique_symbols`], with [`plain`] telling when uniqueness is known.
//! - SMT-LIB symbols: bare when simple, `|quoted|` otherwise ([`quoted_symbol`]).
//! - PDDL identifiers: lower case, letters, digits, `-` and `_`, starting with a letter
//!   ([`pddl_identifier`]), unique by a `-2`, `-3` suffix ([`pddl_unique`]).
//!
//! This module imports nothing of castl's: every layer may use it.

// Ground names (the SMT-LIB character set).

/// Whether a byte may stand in an SMT-LIB simple symbol.
pub fn symbol_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b"_-.!$%&*+/<=>?^~".contains(&b)
}

/// Whether a name part is kept as it is in a joined name and holds no `_`, so that names
/// joined with `_` from such parts are unique when the parts are.
pub fn plain(name: &str) -> bool {
    name.bytes().all(|b| b != b'_' && symbol_byte(b))
}

/// Names made quoted-safe for SMT-LIB (other characters become `_`) and unique (a suffix
/// `~2`, `~3` on repeats); `known_unique` says the caller knows that they are (the check,
/// a hash of every name, is skipped).
pub fn unique_symbols(names: impl Iterator<Item = String>, known_unique: bool) -> Vec<String> {
    let mut names: Vec<String> = names
        .map(|n| {
            if n.bytes().all(symbol_byte) {
                return n;
            }
            n.chars()
                .map(|ch| {
                    if ch.is_ascii() && symbol_byte(ch as u8) {
                        ch
                    } else {
                        '_'
                    }
                })
                .collect()
        })
        .collect();
    if known_unique {
        return names;
    }
    // Counted over borrowed names; only repeats (rare) are renamed.
    let mut count: rustc_hash::FxHashMap<&str, usize> = Default::default();
    let mut repeats = Vec::new();
    for (i, n) in names.iter().enumerate() {
        let k = count.entry(n.as_str()).or_insert(0);
        *k += 1;
        if *k > 1 {
            repeats.push((i, *k));
        }
    }
    drop(count);
    for (i, k) in repeats {
        names[i] = format!("{}~{k}", names[i]);
    }
    names
}

// SMT-LIB symbols.

/// A name as an SMT-LIB symbol: bare when it is a simple symbol, `|quoted|` otherwise.
pub fn quoted_symbol(name: &str) -> String {
    let simple = name.chars().next().is_some_and(|c| !c.is_ascii_digit())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "~!@$%^&*_-+=<>.?/".contains(c));
    if simple {
        name.to_string()
    } else {
        format!("|{}|", name.replace(['|', '\\'], "_"))
    }
}

// PDDL identifiers.

/// A name as a PDDL identifier: lower case, letters, digits, `-` and `_`, from a letter.
pub fn pddl_identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    if !s.starts_with(|c: char| c.is_ascii_alphabetic()) {
        s.insert_str(0, "x-");
    }
    s
}

pub fn pddl_unique(names: impl Iterator<Item = String>) -> Vec<String> {
    let mut seen = std::collections::HashSet::new();
    names
        .map(|n| {
            let mut m = n.clone();
            let mut k = 2;
            while !seen.insert(m.clone()) {
                m = format!("{n}-{k}");
                k += 1;
            }
            m
        })
        .collect()
}
