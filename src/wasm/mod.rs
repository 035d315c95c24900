//! WebAssembly bindings (wasm-bindgen): a thin layer that converts options, forwards to the
//! library and returns typed arrays. No algorithm lives here.
//!
//! Files: `mesher.rs` (the `Mesher`, a driver of the library's pipeline), `options.rs` (the
//! run's options and domain), `optimize.rs` (the stages' options and statistics),
//! `names.rs` (names as JavaScript spells them), `js.rs` (helpers for JavaScript values),
//! `files.rs` (`meshFile`), `domain.rs`/`inputs.rs`/`sizing.rs` (JavaScript oracles, surface
//! and image inputs, sizing functions), `errors.rs` (errors and the panic hook).
//!
//! Ownership: a [`WasmMesher`] (JavaScript class `Mesher`) owns its triangulation inside the
//! wasm memory; call `free()` when done with it (the npm package's worker does). Arrays
//! returned by its accessors are copies in JavaScript memory, owned by the caller (copied
//! once, straight from the mesh into a new typed array).
//!
//! File writers: [`mesh_file`] (JavaScript `meshFile`) writes any mesh given as typed arrays
//! (a result that came out of a worker) with the library's writers, without a `Mesher`.

pub mod domain;
pub mod errors;
mod files;
pub mod inputs;
mod loaded;
mod js;
mod mesher;
mod names;
mod optimize;
mod options;
pub mod sizing;

pub use files::mesh_file;
pub use mesher::WasmMesher;

pub(crate) use js::{check_keys, get, set, shown};
pub(crate) use mesher::mesher_error;

use errors::JsFailure;
use js_sys::Object;
use wasm_bindgen::prelude::*;

#[wasm_bindgen(start)]
fn start() {
    errors::install_panic_hook();
}

/// The crate version.
#[wasm_bindgen]
pub fn version() -> String {
    crate::version().to_string()
}

/// Names of the built-in implicit shapes.
#[wasm_bindgen(js_name = implicitShapes)]
pub fn implicit_shapes() -> Vec<String> {
    crate::domain::implicit::SHAPES.iter().map(|s| s.name.to_string()).collect()
}

























/// Size of this module's wasm memory in MiB.
#[wasm_bindgen(js_name = wasmMemoryMb)]
pub fn wasm_memory_mb() -> f64 {
    let mem: js_sys::WebAssembly::Memory = wasm_bindgen::memory().unchecked_into();
    let buf: js_sys::ArrayBuffer = mem.buffer().unchecked_into();
    buf.byte_length() as f64 / (1024.0 * 1024.0)
}

/// Triangulates `n` random points in the unit cube (the CLI's `delaunay --random N` input,
/// identical for the same seed), in bulk or one by one in random order, and returns
/// `{ points, vertices, cells, hidden, duplicates, seconds, pointsPerS }` (the benchmark of
/// the triangulation in wasm). `weighted` draws random weights as the CLI's `--weights`.
#[wasm_bindgen(js_name = triangulateRandom)]
pub fn triangulate_random(n: u32, incremental: bool, weighted: bool, seed: u32) -> Result<JsValue, JsFailure> {
    use crate::delaunay::{random_order, random_points, Triangulation};
    let n = n as usize;
    let (pts, wts) = random_points(n, seed as u64, weighted);
    let w = weighted.then_some(wts.as_slice());
    let t0 = crate::sys::now_seconds();
    let t = if incremental {
        Triangulation::build_in_order(&pts, w, &random_order(n, seed as u64))
    } else {
        Triangulation::bulk(&pts, w, seed as u64)
    }
    .map_err(|e| JsFailure::new(e.code(), e.to_string()))?;
    let s = crate::sys::now_seconds() - t0;
    let o = Object::new();
    set(&o, "points", n as f64);
    set(&o, "vertices", t.num_vertices() as f64);
    set(&o, "cells", t.num_finite_cells() as f64);
    set(&o, "hidden", t.num_hidden() as f64);
    set(&o, "duplicates", t.num_duplicates() as f64);
    set(&o, "seconds", s);
    set(&o, "pointsPerS", n as f64 / s.max(1e-12));
    set(&o, "wasmMemoryMb", wasm_memory_mb());
    Ok(o.into())
}
