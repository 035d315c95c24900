//! Errors at delmesh's public boundaries. Each variant says what was wrong and how to fix it.

use std::fmt;

/// Errors of the triangulation API ([`crate::delaunay::Triangulation`]).
#[derive(Clone, Debug, PartialEq)]
pub enum TriangulationError {
    /// A coordinate is NaN, infinite or larger than [`crate::geometry::MAX_COORDINATE`].
    InvalidPoint {
        /// Index of the point in the caller's input.
        index: usize,
        /// The offending coordinates.
        point: [f64; 3],
    },
    /// A weight is NaN, infinite, negative or larger than `MAX_COORDINATE^2`.
    InvalidWeight {
        /// Index of the point in the caller's input.
        index: usize,
        /// The offending weight.
        weight: f64,
    },
    /// The operation needs a three-dimensional triangulation (at least four points that are
    /// not coplanar), which this point set does not (or would no longer) have.
    NotThreeDimensional {
        /// What was attempted.
        operation: &'static str,
    },
    /// The vertex id does not name a vertex of the triangulation (never inserted, hidden,
    /// duplicate or removed).
    NotAVertex {
        /// The id given.
        vertex: u32,
    },
    /// Moving the vertex would put it exactly onto another vertex.
    MoveOntoVertex {
        /// The vertex being moved.
        vertex: u32,
        /// The vertex already at the target position.
        other: u32,
    },
    /// The triangulation cannot hold more vertices or cells (ids are 32-bit).
    TooLarge,
}

impl fmt::Display for TriangulationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TriangulationError::InvalidPoint { index, point } => write!(
                f,
                "point {index} ({} {} {}) is not finite or exceeds 1e30 in absolute value: \
                 remove it or rescale the input",
                point[0], point[1], point[2]
            ),
            TriangulationError::InvalidWeight { index, weight } => write!(
                f,
                "weight {weight} of point {index} is not a finite number in [0, 1e60]: a weight \
                 is the squared radius of the point's ball"
            ),
            TriangulationError::NotThreeDimensional { operation } => write!(
                f,
                "cannot {operation}: a 3D triangulation needs at least 4 points that are not all \
                 coplanar"
            ),
            TriangulationError::NotAVertex { vertex } => write!(
                f,
                "{vertex} is not a vertex of the triangulation (it was never inserted, is hidden, \
                 a duplicate, or was removed)"
            ),
            TriangulationError::MoveOntoVertex { vertex, other } => write!(
                f,
                "cannot move vertex {vertex} onto the position of vertex {other}: remove one of \
                 them instead"
            ),
            TriangulationError::TooLarge => write!(
                f,
                "the triangulation would exceed 2^30 cells or 2^32 vertices: split the input"
            ),
        }
    }
}

impl std::error::Error for TriangulationError {}

/// A stable, machine-readable kind of error, the same natively and in JavaScript (where it is
/// the `code` of a rejected run's error). Messages may be reworded; codes do not change.
///
/// The JavaScript package adds codes of its own for what only happens there
/// (`WORKER_FAILED`, `TERMINATED`, `UNSUPPORTED_ENVIRONMENT`): see the README's "Errors".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ErrorCode {
    /// An option or criterion is missing, unknown or out of range (the message names it).
    InvalidOption,
    /// The input cannot be meshed as given: a malformed file or array, a surface with defects,
    /// an image with nothing to mesh.
    InvalidInput,
    /// A caller-supplied callback (an oracle, a sizing field) threw or returned an invalid value.
    CallbackFailed,
    /// Probing found no surface in the domain (a sign convention or bounding radius to check).
    NoSurface,
    /// `max_vertices`, `time_limit` or `max_memory_mb` stopped the run; a partial mesh is
    /// available.
    BudgetExceeded,
    /// A bug: an invariant did not hold (please report it with the options that caused it).
    Internal,
}

impl ErrorCode {
    /// The code as JavaScript spells it, e.g. `"INVALID_OPTION"`.
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorCode::InvalidOption => "INVALID_OPTION",
            ErrorCode::InvalidInput => "INVALID_INPUT",
            ErrorCode::CallbackFailed => "CALLBACK_FAILED",
            ErrorCode::NoSurface => "NO_SURFACE",
            ErrorCode::BudgetExceeded => "BUDGET_EXCEEDED",
            ErrorCode::Internal => "INTERNAL",
        }
    }
}

impl fmt::Display for ErrorCode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl crate::refine::MeshError {
    /// The stable kind of this error. A [`MeshError::Domain`](crate::refine::MeshError::Domain)
    /// error raised while refining comes from the domain's oracle, which only fails when it is
    /// caller code (a callback): [`ErrorCode::CallbackFailed`].
    pub fn code(&self) -> ErrorCode {
        use crate::refine::MeshError as E;
        match self {
            E::Domain(_) => ErrorCode::CallbackFailed,
            E::Criteria(_) => ErrorCode::InvalidOption,
            E::Triangulation(_) => ErrorCode::Internal,
            E::NoSurface { .. } => ErrorCode::NoSurface,
            E::TooThin { .. } | E::NotManifold { .. } => ErrorCode::InvalidInput,
            E::MaxVertices { .. } | E::TimeLimit { .. } | E::MemoryLimit { .. } => ErrorCode::BudgetExceeded,
        }
    }
}

impl TriangulationError {
    /// The stable kind of this error: invalid points and weights are the caller's input.
    pub fn code(&self) -> ErrorCode {
        match self {
            TriangulationError::InvalidPoint { .. } | TriangulationError::InvalidWeight { .. } => ErrorCode::InvalidInput,
            TriangulationError::NotThreeDimensional { .. } => ErrorCode::InvalidInput,
            TriangulationError::NotAVertex { .. } | TriangulationError::MoveOntoVertex { .. } => ErrorCode::InvalidOption,
            TriangulationError::TooLarge => ErrorCode::InvalidInput,
        }
    }
}

impl crate::criteria::CriteriaError {
    /// Always [`ErrorCode::InvalidOption`]: a criterion's value is out of range.
    pub fn code(&self) -> ErrorCode {
        ErrorCode::InvalidOption
    }
}
