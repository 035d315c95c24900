//! # delmesh
//!
//! Tetrahedral and surface mesh generation by restricted Delaunay refinement, in the style of
//! CGAL's Mesh_3 (Alliez, Jamin, Rineau, Tayeb, Tournois, Yvinec: "CGALmesh: a Generic
//! Framework for Delaunay Mesh Generation"), for native code and WebAssembly.
//!
//! The crate is layered so that algorithms know nothing about JavaScript and topology knows
//! nothing about coordinates:
//!
//! * [`util`]: small shared structures (indexed heap, fixed-seed hash maps, face orders);
//! * [`geometry`]: exact predicates (the only place a topological decision is made) and
//!   approximate constructions;
//! * [`delaunay`]: the 3D Delaunay / regular triangulation;
//! * [`model`]: the data domains are built from (triangle surfaces, 3D images, polylines);
//! * [`domain`]: the oracle describing what to mesh, and its models;
//! * [`criteria`]: facet and cell criteria;
//! * [`complex`]: the mesh complex (the triangulation with `Del|Ω`, `Del|S`, vertex
//!   dimensions and feature edges), kept up to date from the triangulation's journal;
//! * [`refine`]: restricted Delaunay refinement on the complex;
//! * [`optimize`]: mesh optimization after refinement (ODT, Lloyd, sliver perturbation and
//!   exudation) on the complex;
//! * [`pipeline`]: the whole run (CGAL's `make_mesh_3`): refinement, then the optimization
//!   stages, stepped with one budget and one observer; the CLI and the wasm binding drive it;
//! * [`warning`]: warnings with stable kinds;
//! * [`mesh`]: the output as flat buffers extracted from the complex, with quality statistics;
//! * [`elevate`]: second-order (10-node) tetrahedra from a mesh and its domain;
//! * [`io`]: readers and writers.

pub mod complex;
pub mod criteria;
pub mod delaunay;
pub mod domain;
pub mod elevate;
pub mod error;
pub mod geometry;
pub mod input;
pub mod io;
pub mod mesh;
pub mod model;
pub mod optimize;
pub mod pipeline;
pub mod refine;
pub mod rng;
pub mod sys;
pub mod util;
pub mod warning;
#[cfg(target_arch = "wasm32")]
pub mod wasm;

pub use delaunay::{CellId, Triangulation, VertexId};
pub use error::TriangulationError;

/// The crate version.
pub fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}
