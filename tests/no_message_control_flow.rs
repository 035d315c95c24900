//! No control flow reads message text (issue 20, "outcomes are types, not sentences"): errors
//! and warnings carry kinds (`DomainErrorKind`, `WarningKind`, `OptionsError`), and a program
//! branches on those. Rewording a message must never change behaviour.
//!
//! What the check flags, in every `.rs`, `.js` and `.mjs` file under `src/` and `js/` (the code
//! of a line, spaces between words kept and others removed; comment lines and assertion
//! lines, which test messages on purpose, are skipped):
//!
//! 1. a message-like value compared or searched: `message`, `.message`, `msg` or
//!    `.to_string()` followed by `==`, `!=`, `===`, `!==` or a string search (`.contains(`,
//!    `.starts_with(`, `.ends_with(`, `.split(`, `.split_once(`, `.rsplit(`, `.find(`,
//!    `.strip_prefix(`, `.strip_suffix(`, `.includes(`, `.startsWith(`, `.endsWith(`,
//!    `.indexOf(`, `.match(`, `.test(`), but not `typeof x.message` (a type test);
//! 2. a string search on the names the code gives messages, warnings and errors (`m`, `w`,
//!    `e`, `err`, `warning`);
//! 3. a string search or comparison whose operand is a message constant (an upper-case name
//!    ending in `_WARNING`, `_PASSED`, `_ENDED` or `_MESSAGE`).
//!
//! The lines of `main` before issue 20 that did so (deadlines recognised by their message,
//! the volume warning by its prefix, optimizer warnings by `split(':')`) are checked to be
//! flagged, so that the check can fail (and `NO_MESSAGE_ROOT=DIR` runs the scan on another
//! tree's `src/` and `js/`).

use std::path::Path;

const SEARCHES: &[&str] = &[
    "contains", "starts_with", "ends_with", "split", "split_once", "rsplit", "rsplit_once", "find", "strip_prefix",
    "strip_suffix", "includes", "startsWith", "endsWith", "indexOf", "match", "test",
];

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Does `rest` start with `.SEARCH(`?
fn starts_with_search(rest: &str) -> bool {
    let Some(r) = rest.strip_prefix('.') else { return false };
    SEARCHES.iter().any(|m| r.strip_prefix(m).is_some_and(|t| t.starts_with('(')))
}

/// Does `rest` start with a comparison?
fn starts_with_comparison(rest: &str) -> bool {
    rest.starts_with("==") || rest.starts_with("!=")
}

/// Byte offsets where `word` occurs in `s` as a whole identifier (not after a `.` when
/// `bare`: a field of something else).
fn occurrences<'a>(s: &'a str, word: &'a str, bare: bool) -> impl Iterator<Item = usize> + 'a {
    s.match_indices(word).map(|(i, _)| i).filter(move |&i| {
        let before = s[..i].chars().next_back();
        let after = s[i + word.len()..].chars().next();
        let word_start = word.starts_with('.') || !before.is_some_and(is_ident);
        let not_field = !bare || before != Some('.');
        let word_end = word.ends_with(')') || !after.is_some_and(is_ident);
        word_start && not_field && word_end
    })
}

/// Is `name` a message constant (`VOLUME_WARNING`, `DEADLINE_PASSED`, ...)?
fn message_constant(s: &str) -> bool {
    let mut words = s.split(|c: char| !is_ident(c));
    words.any(|w| {
        w.chars().next().is_some_and(|c| c.is_ascii_uppercase())
            && w.chars().all(|c| c.is_ascii_uppercase() || c == '_' || c.is_ascii_digit())
            && ["_WARNING", "_PASSED", "_ENDED", "_MESSAGE"].iter().any(|e| w.ends_with(e))
    })
}

/// `t` without spaces, but for one between two identifier characters (`if msg` stays two
/// words).
fn squeeze(t: &str) -> String {
    let chars: Vec<char> = t.chars().collect();
    let mut out = String::new();
    for (i, &c) in chars.iter().enumerate() {
        if !c.is_whitespace() {
            out.push(c);
        } else if out.chars().next_back().is_some_and(is_ident)
            && chars[i + 1..].iter().find(|c| !c.is_whitespace()).is_some_and(|&c| is_ident(c))
            && !out.ends_with(' ')
        {
            out.push(' ');
        }
    }
    out
}

/// Does this line of code make a decision on message text (see the module documentation)?
fn reads_message(line: &str) -> bool {
    let t = line.trim();
    let skipped = ["//", "*", "/*", "assert", "debug_assert", "t.assert", "expect("];
    if skipped.iter().any(|p| t.starts_with(p)) {
        return false;
    }
    let s = squeeze(t);
    // 1. message-like values.
    for word in [".message", "message", "msg", ".to_string()"] {
        for i in occurrences(&s, word, word == "message" || word == "msg") {
            let rest = &s[i + word.len()..];
            let before = &s[..i];
            // `typeof e.message === 'string'`: a type test.
            let type_test = before.trim_end_matches(is_ident).trim_end().ends_with("typeof");
            if !type_test && (starts_with_search(rest) || starts_with_comparison(rest)) {
                return true;
            }
        }
    }
    // 2. the names given to messages, warnings and errors.
    for word in ["m", "w", "e", "err", "warning"] {
        if occurrences(&s, word, true).any(|i| starts_with_search(&s[i + word.len()..])) {
            return true;
        }
    }
    // 3. message constants as operands.
    for (i, _) in s.match_indices('.') {
        if starts_with_search(&s[i..]) {
            let args = &s[i..];
            let open = args.find('(').expect("a search has a parenthesis");
            let close = args[open..].find(')').map_or(args.len(), |c| open + c);
            if message_constant(&args[open..close]) {
                return true;
            }
        }
    }
    for op in ["==", "!="] {
        for (i, _) in s.match_indices(op) {
            let rhs = s[i + 2..].trim_start_matches('=');
            let end = rhs.find(|c: char| !(is_ident(c) || c == ':' || c == '.')).unwrap_or(rhs.len());
            if message_constant(&rhs[..end]) {
                return true;
            }
        }
    }
    false
}

fn scan(dir: &Path, found: &mut Vec<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let mut entries: Vec<_> = entries.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            scan(&p, found);
        } else if p.extension().is_some_and(|e| e == "rs" || e == "js" || e == "mjs") {
            let text = std::fs::read_to_string(&p).unwrap_or_default();
            for (k, line) in text.lines().enumerate() {
                if reads_message(line) {
                    found.push(format!("{}:{}: {}", p.display(), k + 1, line.trim()));
                }
            }
        }
    }
}

/// Scans this tree's `src/` and `js/` (or those under `$NO_MESSAGE_ROOT`, to try the check on
/// another tree: on `git archive main~N src js` of before issue 20 it fails).
#[test]
fn no_control_flow_reads_message_text() {
    let root = std::env::var_os("NO_MESSAGE_ROOT").map_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).to_path_buf(), Into::into);
    let mut found = Vec::new();
    scan(&root.join("src"), &mut found);
    scan(&root.join("js"), &mut found);
    assert!(
        found.is_empty(),
        "control flow on message text (branch on an error's or warning's kind instead):\n{}",
        found.join("\n")
    );
}

/// The check flags what `main` did before issue 20, and leaves legitimate code alone.
#[test]
fn the_check_flags_the_old_message_tests() {
    let old = [
        // src/refine/mod.rs: the native deadline recognised by its message.
        "(Err(MeshError::Domain(e)), Some(limit)) if e.message == crate::domain::CALL_DEADLINE_PASSED => {",
        // src/wasm/mod.rs: the wasm deadline and slice end.
        "(Err(MeshError::Domain(e)), Some(limit)) if e.message.contains(domain::DEADLINE_PASSED) => {",
        "(Err(MeshError::Domain(e)), _) if e.message.contains(domain::SLICE_ENDED) => Ok(inner.progress()),",
        // src/bin/delmesh.rs and src/wasm/mod.rs: the volume warning by its prefix.
        "let volume_mismatch = mesher.warnings().iter().any(|w| w.starts_with(delmesh::refine::verify::VOLUME_WARNING));",
        "set(&o, \"volumeMismatch\", w.iter().any(|w| w.starts_with(crate::refine::verify::VOLUME_WARNING)));",
        // src/wasm/optimize.rs and src/bin/delmesh/args.rs: the stage out of the message.
        "let stage = m.split(':').next().unwrap_or(\"odt\");",
        // Others of the same kinds.
        "if err.message.includes('time limit') {",
        "if (e.message === DEADLINE_MESSAGE) return;",
        "if msg.starts_with(\"stopped\") {",
        "if e.to_string().contains(\"budget\") {",
    ];
    for line in old {
        assert!(reads_message(line), "not flagged: {line}");
    }
    let fine = [
        "if (e && typeof e === 'object' && typeof e.message === 'string') return e.message;",
        "(Err(MeshError::Domain(e)), Some(limit)) if e.kind == DomainErrorKind::DeadlinePassed => {",
        "let Some((field, value)) = text.split_once(':') else {",
        "let (base, suffix) = c.criterion.split_once('.').map_or((c.criterion.as_str(), \"\"), |(b, s)| (b, s));",
        "assert!(e.message.contains(\"boundary edges\"), \"{}\", e.message);",
        "// e.message.contains(\"x\") in a comment",
        "let stage = e.stage().name();",
        "eprintln!(\"delmesh: warning: {w}\");",
    ];
    for line in fine {
        assert!(!reads_message(line), "flagged: {line}");
    }
}
