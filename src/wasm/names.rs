//! Names as the JavaScript API spells them.

use crate::util::sort::CompactSort;
use crate::refine::Phase;

/// The run's budget options: (core name, JavaScript name). The criteria's names are in
/// [`super::sizing`]'s tables.
const BUDGET_NAMES: [(&str, &str); 3] = [("max_vertices", "maxVertices"), ("time_limit", "timeLimit"), ("max_memory_mb", "maxMemoryMb")];

/// Criterion and budget names as the JavaScript API spells them, in the core's warnings
/// (which use CGAL's snake_case names). Errors are built from their data instead (see
/// `mesher_error`).
pub(crate) fn js_names(s: &str) -> String {
    let mut names: Vec<(&str, &str)> = super::sizing::criterion_name_pairs().chain(BUDGET_NAMES).collect();
    // Longer names first, so that no name is replaced inside a longer one.
    names.compact_sort_by_key(|&(core, _)| std::cmp::Reverse(core.len()));
    let mut s = s.to_string();
    for (core, js) in names {
        s = s.replace(core, js);
    }
    s
}

/// A phase as the progress objects name it.
pub(crate) fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Init => "init",
        Phase::Surface => "surface",
        Phase::CellScan => "cellScan",
        Phase::Volume => "volume",
        Phase::Done => "done",
    }
}
