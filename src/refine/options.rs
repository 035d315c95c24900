//! Options of a meshing run besides the criteria ([`MeshOptions`], [`Manifold`]).

use crate::domain::features::FeatureGraph;
use crate::geometry::DVec3;

/// Without a size criterion and without a vertex budget, a run whose default sizes (which
/// follow thin parts) need more vertices than this is refused with [`MeshError::TooThin`](super::MeshError::TooThin).
pub const DEFAULT_SIZE_VERTICES: usize = 1_000_000;

/// About how many vertices this machine's memory holds (about 1 KB per vertex; infinite
/// when the memory is unknown).
pub(crate) fn vertex_capacity() -> f64 {
    crate::sys::memory_bytes().unwrap_or(f64::INFINITY) / 1000.0
}

/// Options of a meshing run besides the criteria.
#[derive(Clone, Debug)]
pub struct MeshOptions {
    /// Stop after the surface step: the output is a surface mesh.
    pub surface_only: bool,
    /// Seed of every random choice (initial probing); the same seed gives the same mesh.
    pub seed: u64,
    /// Stop with [`MeshError::MaxVertices`](super::MeshError::MaxVertices) when the mesh reaches this many vertices.
    pub max_vertices: Option<usize>,
    /// Stop with [`MeshError::TimeLimit`](super::MeshError::TimeLimit) after this many seconds of refinement.
    pub time_limit: Option<f64>,
    /// Stop with [`MeshError::MemoryLimit`](super::MeshError::MemoryLimit) before the mesher's large structures would
    /// exceed this many MB (MiB), with room left to extract the partial mesh (see
    /// [`memory`]; the domain's own data is not counted).
    pub max_memory_mb: Option<f64>,
    /// Extra initial points on the surface, inserted with the probed ones.
    pub initial_points: Vec<DVec3>,
    /// Sharp features to protect (corners and curves; see [`protect`]).
    pub features: Option<FeatureGraph>,
    /// Refine until the boundary is a 2-manifold (CGAL's `manifold()` options).
    pub manifold: Manifold,
}

impl Default for MeshOptions {
    fn default() -> Self {
        MeshOptions {
            surface_only: false,
            seed: 0,
            max_vertices: None,
            time_limit: None,
            max_memory_mb: None,
            initial_points: Vec::new(),
            features: None,
            manifold: Manifold::Off,
        }
    }
}

/// The manifold guarantee (CGAL's `parameters::manifold()`, `manifold_with_boundary()`,
/// `non_manifold()`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Manifold {
    /// No topological condition beyond the criteria.
    #[default]
    Off,
    /// Refine until every boundary edge has two facets and every boundary vertex one
    /// closed fan of facets around it (feature edges where more than two surfaces meet
    /// excepted).
    Manifold,
    /// As `Manifold`, but open boundaries (edges with one facet, vertices with one open fan)
    /// are accepted.
    WithBoundary,
}
