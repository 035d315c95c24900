//! Hostile and careless inputs (issue 14): every example of the issue as a named test. Three
//! classes: a result that does not match its input is an error or a loud warning (never a
//! silent `complete` mesh); every run ends when its budget or its caller says so; options are
//! strict and each error names the field, the value and the fix.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/support.rs"]
mod support;

use support::{delmesh, text};

/// Runs the CLI expecting an input error: exit code 2, one line on stderr starting with
/// `delmesh: error: `, no panic. Returns the line.
fn cli_error(args: &[&str]) -> String {
    let o = delmesh(args);
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: exit {:?}, stderr: {err}", o.status.code());
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    let line = err
        .lines()
        .find(|l| l.starts_with("delmesh: error: "))
        .unwrap_or_else(|| panic!("{args:?}: no error line in {err}"));
    line.to_string()
}

// ----- 3. options are strict ---------------------------------------------------------------

#[test]
fn flag_given_twice_is_named() {
    for args in [
        &["mesh", "--implicit", "sphere", "--facet-size", "0.1", "--facet-size", "0.2"][..],
        &["mesh", "--implicit", "sphere", "--implicit", "torus"][..],
        &["mesh", "--implicit", "sphere", "--stats", "--stats"][..],
        &["mesh", "--implicit", "sphere", "--features", "--features", "30"][..],
        &["delaunay", "--random", "10", "--seed", "1", "--seed", "2"][..],
    ] {
        let e = cli_error(args);
        assert!(e.contains("given twice") && !e.contains("unknown flag"), "{args:?}: {e}");
    }
    // A repeatable flag stays repeatable.
    let e = cli_error(&["mesh", "--input", "/nonexistent/a.off", "--input", "/nonexistent/b.off"]);
    assert!(!e.contains("given twice"), "{e}");
}
