//! Trustworthy features, phases and files (issue 23): every example of the issue as a named
//! test. Files: output never replaces an input and is never left half written; polylines:
//! duplicated, reversed, overlapping, unchained, over-sampled and oversized ones are merged or
//! refused with a message; phases: protection stops at its time and memory budgets; warnings
//! are true.
#![cfg(not(target_arch = "wasm32"))]

#[path = "common/support.rs"]
mod support;

use delmesh::domain::features::FeatureGraph;
use delmesh::geometry::DVec3;
use delmesh::model::Polyline;
use support::{cli_error, delmesh, text};

// ----- 5. files --------------------------------------------------------------------------------

/// A closed unit box as OFF text.
fn box_off(lo: [f64; 3], hi: [f64; 3]) -> String {
    let mut s = String::from("OFF\n8 12 0\n");
    for i in 0..8 {
        let c = |b: usize, d: usize| if i & b == 0 { lo[d] } else { hi[d] };
        s.push_str(&format!("{} {} {}\n", c(1, 0), c(2, 1), c(4, 2)));
    }
    for q in support::CUBE_QUADS {
        s.push_str(&format!("3 {} {} {}\n3 {} {} {}\n", q[0], q[1], q[2], q[0], q[2], q[3]));
    }
    s
}

#[test]
fn out_naming_the_input_is_refused_before_meshing() {
    let input = support::scratch("files-input.off");
    let original = box_off([0.0; 3], [1.0; 3]);
    std::fs::write(&input, &original).unwrap();
    let i = input.to_str().unwrap();
    // The same path, with a budget that would stop with a partial mesh.
    let e = cli_error(&["mesh", "--input", i, "--facet-size", "0.3", "--time-limit", "0.01", "--out", i]);
    assert!(e.contains("is the input file") && e.contains("another path"), "{e}");
    // A hard link and a symbolic link to it, and the path spelled differently.
    let hard = support::scratch("files-hard.off");
    let _ = std::fs::remove_file(&hard);
    std::fs::hard_link(&input, &hard).unwrap();
    let soft = support::scratch("files-soft.off");
    let _ = std::fs::remove_file(&soft);
    std::os::unix::fs::symlink(&input, &soft).unwrap();
    let dotted = input.parent().unwrap().join(".").join(input.file_name().unwrap());
    for out in [&hard, &soft, &dotted] {
        let e = cli_error(&["mesh", "--input", i, "--facet-size", "0.3", "--out", out.to_str().unwrap()]);
        assert!(e.contains("is the input file"), "{}: {e}", out.display());
    }
    // The polyline file too.
    let pl = support::scratch("files-lines.off");
    std::fs::write(&pl, "2 0 0 0 1 1 1\n").unwrap();
    let p = pl.to_str().unwrap();
    let e = cli_error(&["mesh", "--implicit", "sphere", "--polylines", p, "--out", p]);
    assert!(e.contains("is the input file"), "{e}");
    assert_eq!(std::fs::read_to_string(&input).unwrap(), original, "the input was changed");
}

#[test]
fn an_existing_output_is_replaced_whole_never_rewritten_in_place() {
    // A reader holding the old file sees it unchanged: the new mesh went to a temporary file
    // renamed into place (an in-place rewrite truncates what the reader sees).
    let out = support::scratch("files-replaced.mesh");
    std::fs::write(&out, "old content\n").unwrap();
    let mut old = std::fs::File::open(&out).unwrap();
    let o = delmesh(&["mesh", "--implicit", "sphere", "--facet-size", "0.3", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let mut seen = String::new();
    std::io::Read::read_to_string(&mut old, &mut seen).unwrap();
    assert_eq!(seen, "old content\n", "the old file was rewritten in place");
    assert!(std::fs::read_to_string(&out).unwrap().starts_with("MeshVersionFormatted"));
    // No temporary file is left beside it.
    let dir = out.parent().unwrap();
    let left: Vec<_> = std::fs::read_dir(dir).unwrap().filter_map(|e| e.ok()).filter(|e| e.file_name().to_string_lossy().ends_with(".tmp")).collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_failed_write_leaves_the_existing_file_and_no_half_file() {
    use delmesh::io::output::{OutputError, OutputTarget};
    let out = support::scratch("files-failed.vtu");
    std::fs::write(&out, "the user's file\n").unwrap();
    let t = OutputTarget::check(out.to_str().unwrap(), &[]).unwrap();
    let e = t
        .write(|w| {
            w.write_all(&vec![b'x'; 1 << 20])?;
            Err(std::io::Error::new(std::io::ErrorKind::Interrupted, "interrupted"))
        })
        .unwrap_err();
    assert!(matches!(e, OutputError::Write { .. }), "{e}");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "the user's file\n");
    let dir = out.parent().unwrap();
    assert!(!std::fs::read_dir(dir).unwrap().any(|e| e.unwrap().file_name().to_string_lossy().contains("files-failed.vtu.delmesh")));
}

#[test]
fn out_linked_to_dev_full_reports_the_device_error() {
    if !std::path::Path::new("/dev/full").exists() {
        return;
    }
    let link = support::scratch("files-full.mesh");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink("/dev/full", &link).unwrap();
    let e = cli_error(&["mesh", "--implicit", "sphere", "--facet-size", "0.3", "--out", link.to_str().unwrap()]);
    assert!(e.contains("writing failed") && e.contains("space"), "{e}");
    // The link is still a link to the device (no rename onto it).
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
}

#[test]
fn out_linked_to_dev_null_is_told_apart_from_a_file() {
    let link = support::scratch("files-null.mesh");
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink("/dev/null", &link).unwrap();
    let o = delmesh(&["mesh", "--implicit", "sphere", "--facet-size", "0.3", "--out", link.to_str().unwrap()]);
    let err = text(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("not a regular file") && err.contains("no file kept"), "{err}");
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert!(!std::fs::metadata("/dev/null").unwrap().is_file());
}
