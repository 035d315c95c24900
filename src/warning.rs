//! Warnings of a meshing run: a [`WarningKind`] with a stable code beside the message.
//!
//! A run that completes may still have something to say (default sizes were used, the volume
//! differs from the input's, the time limit cut the optimization short). Programs branch on
//! the kind ([`WarningKind::code`], the same natively and in JavaScript); the message is for
//! people and may be reworded.

use std::fmt;

/// What a warning is about. Codes ([`WarningKind::code`]) do not change.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum WarningKind {
    /// Building the domain: input defects accepted, a surface repaired, a callback domain
    /// that reaches its bounding sphere.
    Domain,
    /// Options that do not apply to this run (tetrahedra options in a surface-only run).
    IgnoredOptions,
    /// Criteria that may not terminate or that other criteria make irrelevant.
    Criteria,
    /// No size was given: sizes scaled to the domain (and its thin parts) are used.
    DefaultSizes,
    /// The sizes need more vertices than the vertex budget (or very many): the run will
    /// probably stop at the budget or take long.
    SizeEstimate,
    /// The protection of sharp features could not follow the sizes asked for somewhere.
    Protection,
    /// Feature edges or polylines are missing from the final mesh.
    Features,
    /// The boundary is not a 2-manifold and refinement cannot repair it.
    NotManifold,
    /// The mesh's volume differs from the domain's (a part missed or added).
    VolumeMismatch,
    /// Facets between equal labels are left: parts or gaps thinner than the sizes.
    ThinParts,
    /// The run's time limit stopped the optimization before its stages finished (the mesh
    /// is complete).
    OptimizationTimeLimit,
    /// Second-order elevation left edges straight (a curved edge would have inverted an
    /// element, or its surface point was not found).
    StraightEdges,
}

impl WarningKind {
    /// The stable code, e.g. `"volume_mismatch"`.
    pub fn code(self) -> &'static str {
        match self {
            WarningKind::Domain => "domain",
            WarningKind::IgnoredOptions => "ignored_options",
            WarningKind::Criteria => "criteria",
            WarningKind::DefaultSizes => "default_sizes",
            WarningKind::SizeEstimate => "size_estimate",
            WarningKind::Protection => "protection",
            WarningKind::Features => "features",
            WarningKind::NotManifold => "not_manifold",
            WarningKind::VolumeMismatch => "volume_mismatch",
            WarningKind::ThinParts => "thin_parts",
            WarningKind::OptimizationTimeLimit => "optimization_time_limit",
            WarningKind::StraightEdges => "straight_edges",
        }
    }
}

impl fmt::Display for WarningKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.code())
    }
}

/// A warning: its kind (for programs) and its message (for people).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    /// What it is about.
    pub kind: WarningKind,
    /// What happened and what to do about it.
    pub message: String,
}

impl Warning {
    /// A warning of `kind`.
    pub fn new(kind: WarningKind, message: impl Into<String>) -> Self {
        Warning { kind, message: message.into() }
    }

    /// The message with `rename` applied (a caller's names for the core's options).
    pub fn renamed(&self, rename: impl Fn(&str) -> String) -> Warning {
        Warning { kind: self.kind, message: rename(&self.message) }
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}
