//! Why meshing stopped ([`MeshError`]).

use super::options::vertex_capacity;
use crate::criteria::CriteriaError;
use crate::domain::DomainError;
use crate::error::{ErrorCode, TriangulationError};
use std::fmt;

/// Why meshing stopped.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshError {
    /// The domain's oracle failed (e.g. a user callback threw or returned NaN).
    Domain(DomainError),
    /// A criterion is invalid.
    Criteria(CriteriaError),
    /// The triangulation rejected a point (a bug or an input outside the valid range).
    Triangulation(TriangulationError),
    /// Probing found no surface.
    NoSurface {
        /// The domain's description.
        domain: String,
        /// The volume inside the domain that its initial grid probe saw (`None`: none, or
        /// no probe): then the domain has parts, thinner than the sampling.
        probed_volume: Option<f64>,
    },
    /// The vertex budget was reached; the partial mesh is available.
    MaxVertices {
        /// The budget.
        limit: usize,
    },
    /// No size was given and the default sizes, which follow the domain's thin parts, would
    /// need more than [`DEFAULT_SIZE_VERTICES`](super::DEFAULT_SIZE_VERTICES) vertices (without a vertex budget).
    TooThin {
        /// The domain's description.
        domain: String,
        /// The thinnest place's thickness.
        thickness: f64,
        /// Where it is (a surface point).
        at: [f64; 3],
        /// The domain's bounding box diagonal.
        diagonal: f64,
        /// Estimated vertex count of the default sizes.
        estimate: f64,
        /// The default run's vertex count limit.
        budget: usize,
    },
    /// The time budget was reached; the partial mesh is available.
    TimeLimit {
        /// The budget, seconds.
        limit: f64,
    },
    /// The next growth of the mesher's arrays would exceed the memory budget; the partial
    /// mesh is available.
    MemoryLimit {
        /// The budget, MB (MiB).
        limit_mb: f64,
    },
    /// The manifold option was given and the boundary is not a 2-manifold at the end (the
    /// repair cannot make it one): where and why.
    NotManifold {
        /// Boundary edges with other than two facets (one, with boundary), per subdomain.
        edges: usize,
        /// Boundary vertices whose facets are not one fan, per subdomain.
        vertices: usize,
        /// Near the first of them.
        at: [f64; 3],
        /// Why, and the fix.
        why: String,
    },
}

impl MeshError {
    /// The stable kind of this error. A [`MeshError::Domain`] error raised while refining
    /// comes from the domain's oracle, which only fails when it is caller code (a callback):
    /// [`ErrorCode::CallbackFailed`].
    pub fn code(&self) -> ErrorCode {
        use MeshError as E;
        match self {
            E::Domain(_) => ErrorCode::CallbackFailed,
            E::Criteria(c) => c.code(),
            E::Triangulation(_) => ErrorCode::Internal,
            E::NoSurface { .. } => ErrorCode::NoSurface,
            E::TooThin { .. } | E::NotManifold { .. } => ErrorCode::InvalidInput,
            E::MaxVertices { .. } | E::TimeLimit { .. } | E::MemoryLimit { .. } => ErrorCode::BudgetExceeded,
        }
    }

    /// Did a budget stop the run (so that a partial mesh is available)?
    pub fn is_budget(&self) -> bool {
        matches!(self, MeshError::MaxVertices { .. } | MeshError::TimeLimit { .. } | MeshError::MemoryLimit { .. })
    }
}

impl fmt::Display for MeshError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MeshError::Domain(e) => write!(f, "domain error: {e}"),
            MeshError::Criteria(e) => write!(f, "invalid criteria: {e}"),
            MeshError::Triangulation(e) => write!(f, "triangulation error: {e}"),
            MeshError::NoSurface { domain, probed_volume: Some(v) } => write!(
                f,
                "no surface found in {domain}, although its grid probe found parts inside it (volume \
                 about {}): they are thinner than the sampling, and refinement never met their \
                 surface; give smaller sizes (facet_size, cell_size), or initial points on the surface",
                crate::criteria::length(*v)
            ),
            MeshError::NoSurface { domain, probed_volume: None } => write!(
                f,
                "no surface found in {domain}: its labels do not change between the initial points \
                 (for a function, check its sign convention, f < 0 inside, and the bounding radius); \
                 give initial points on the surface, or smaller sizes"
            ),
            MeshError::TooThin { domain, thickness, at, diagonal, estimate, budget } => {
                let g = crate::criteria::length;
                write!(
                    f,
                    "{domain} has parts {} thick (the thinnest near ({}, {}, {})), 1/{:.0} of its bounding \
                     box diagonal: default sizes that respect them need about {estimate:.1e} vertices, more \
                     than a run without sizes makes ({budget}); ",
                    g(*thickness),
                    g(at[0]),
                    g(at[1]),
                    g(at[2]),
                    diagonal / thickness,
                )?;
                let capacity = vertex_capacity();
                if *estimate <= capacity {
                    write!(
                        f,
                        "set a vertex budget (--max-vertices, maxVertices) of about {:.1e} to mesh it so, or ",
                        (estimate * 1.5).ceil()
                    )?;
                } else {
                    write!(
                        f,
                        "that is beyond this machine's memory (about {capacity:.0e} vertices; a thickness that \
                         goes down to nothing, as at a knife edge, cannot be followed): "
                    )?;
                }
                write!(
                    f,
                    "give smaller sizes yourself (facet_size, facet_distance, cell_size; parts thinner than \
                     the facet size may come out wrong, which a volume warning reports)"
                )
            }
            MeshError::NotManifold { edges, vertices, at, why } => {
                let g = crate::criteria::length;
                write!(
                    f,
                    "the boundary is not a 2-manifold (the manifold option) at {edges} edges and {vertices} vertices, \
                     the first near ({}, {}, {}): {why}",
                    g(at[0]),
                    g(at[1]),
                    g(at[2])
                )
            }
            MeshError::MaxVertices { limit } => write!(
                f,
                "stopped at the vertex budget ({limit} vertices) before the criteria were met: the \
                 mesh is partial; raise the vertex budget or relax the criteria"
            ),
            MeshError::TimeLimit { limit } => write!(
                f,
                "stopped at the time limit ({limit} s) before the criteria were met: the mesh is \
                 partial; raise the time limit or relax the criteria"
            ),
            MeshError::MemoryLimit { limit_mb } => write!(
                f,
                "stopped at the memory budget ({limit_mb} MB) before the criteria were met: the mesh \
                 is partial; raise max_memory_mb (in WebAssembly at most about 3500-4000 MB fit in \
                 the 4 GiB of wasm32: mesh natively beyond) or give larger sizes"
            ),
        }
    }
}

impl std::error::Error for MeshError {}

impl From<DomainError> for MeshError {
    fn from(e: DomainError) -> Self {
        MeshError::Domain(e)
    }
}

impl From<TriangulationError> for MeshError {
    fn from(e: TriangulationError) -> Self {
        MeshError::Triangulation(e)
    }
}
