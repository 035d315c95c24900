//! Small structures shared by several layers (the refiner, the optimizers, the complex and
//! the output): they depend on nothing but `std`.
//!
//! * [`IndexedHeap`]: an indexed max-heap (the refinement and optimization queues);
//! * [`FixedMap`] / [`FixedHasher`]: hash maps with a fixed-seed hasher (deterministic);
//! * [`OUTWARD`]: the outward vertex order of a tetrahedron's faces.

pub mod hash;
pub mod heap;

pub use hash::{FixedHasher, FixedMap};
pub use heap::IndexedHeap;

/// A face's outward orientation: `(j, k, l)` such that the triangle `(v_j, v_k, v_l)` of a
/// positively oriented cell has its normal pointing away from `v_i`.
pub const OUTWARD: [[usize; 3]; 4] = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
pub mod sort;
