//! Mesh files from JavaScript: the writers' output as chunks, and meshes given as typed
//! arrays (`meshFile`).

use super::errors::JsFailure;
use super::js::get;
use crate::mesh::Mesh;
use wasm_bindgen::prelude::*;

/// The bytes a writer writes, for the `Mesher`'s own writers (tests compare them with the
/// result's).
pub(crate) fn to_bytes(f: impl FnOnce(&mut Vec<u8>) -> std::io::Result<()>) -> Vec<u8> {
    let mut v = Vec::new();
    let _ = f(&mut v); // writing into a Vec cannot fail
    v
}

/// Output chunks: each write becomes a new `Uint8Array` (the writers hand over 64 KiB at a
/// time), so the file never exists whole in wasm memory.
pub(crate) struct JsChunks(js_sys::Array);

impl std::io::Write for JsChunks {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        self.0.push(&js_sys::Uint8Array::from(b));
        Ok(b.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

/// A typed array property of `o` copied into wasm memory; empty when `needed` is false.
pub(crate) fn array_of<T: Default + Clone>(o: &JsValue, key: &str, needed: bool, to_vec: impl Fn(&JsValue) -> Option<Vec<T>>) -> Result<Vec<T>, JsFailure> {
    if !needed {
        return Ok(Vec::new());
    }
    to_vec(&get(o, key))
        .ok_or_else(|| JsFailure::new(crate::error::ErrorCode::InvalidInput, format!("mesh.{key} must be a typed array (the result's {key})")))
}

/// Writes a mesh given as the result's typed arrays (`{ positions, vertexDimensions,
/// tetrahedra, tetrahedronLabels, triangles, triangleSubdomains, triangleLabels }`, e.g. a
/// `MeshResult`) in `format` (`"mesh"`, `"vtu"`, `"off"`, `"stl"`, `"msh"`; `binary` for
/// MSH) and returns the file as an array of `Uint8Array` chunks, in order. Stateless: the
/// arrays a format needs (OFF and STL: positions and triangles only) are copied into wasm
/// memory for the call and freed after it; the file itself is streamed out in 64 KiB chunks.
///
/// # Errors
/// A JavaScript `Error` for an unknown format, a missing array, or arrays that disagree
/// (strides, lengths, indices), naming the first problem.
#[wasm_bindgen(js_name = meshFile)]
pub fn mesh_file(mesh: JsValue, format: &str, binary: bool) -> Result<js_sys::Array, JsFailure> {
    use crate::io::{medit, msh, off, vtu};
    let surface = matches!(format, "off" | "stl");
    if !matches!(format, "mesh" | "vtu" | "msh" | "off" | "stl") {
        return Err(JsFailure::option(format!("unknown mesh file format '{format}' (known: mesh, vtu, msh, off, stl)")));
    }
    if !mesh.is_object() {
        return Err(JsFailure::new(crate::error::ErrorCode::InvalidInput, "meshFile(mesh, format): mesh must be an object with the result's typed arrays"));
    }
    let f64s = |v: &JsValue| v.dyn_ref::<js_sys::Float64Array>().map(|a| a.to_vec());
    let u8s = |v: &JsValue| v.dyn_ref::<js_sys::Uint8Array>().map(|a| a.to_vec());
    let u32s = |v: &JsValue| v.dyn_ref::<js_sys::Uint32Array>().map(|a| a.to_vec());
    let i32s = |v: &JsValue| v.dyn_ref::<js_sys::Int32Array>().map(|a| a.to_vec());
    let m = Mesh {
        positions: array_of(&mesh, "positions", true, f64s)?,
        vertex_dimensions: array_of(&mesh, "vertexDimensions", !surface, u8s)?,
        tetrahedra: array_of(&mesh, "tetrahedra", !surface, u32s)?,
        tetrahedron_labels: array_of(&mesh, "tetrahedronLabels", !surface, i32s)?,
        triangles: array_of(&mesh, "triangles", true, u32s)?,
        triangle_subdomains: array_of(&mesh, "triangleSubdomains", !surface, i32s)?,
        triangle_labels: array_of(&mesh, "triangleLabels", !surface, i32s)?,
        // Optional: results without features may not carry them.
        feature_edges: if surface || get(&mesh, "featureEdges").is_undefined() { Vec::new() } else { array_of(&mesh, "featureEdges", true, u32s)? },
        edge_labels: if surface || get(&mesh, "edgeLabels").is_undefined() { Vec::new() } else { array_of(&mesh, "edgeLabels", true, i32s)? },
        patch_names: super::inputs::names_option(&get(&mesh, "patchNames"), "mesh.patchNames")?,
        subdomain_names: super::inputs::names_option(&get(&mesh, "subdomainNames"), "mesh.subdomainNames")?,
    };
    crate::io::check_mesh(&m, surface).map_err(|e| JsFailure::new(crate::error::ErrorCode::InvalidInput, format!("meshFile: {e}")))?;
    // A second-order result (`order: 2`) is written with its edge nodes (not OFF and STL,
    // which have no such elements: their corners only).
    let q = match get(&mesh, "order") {
        v if v.is_undefined() || v.as_f64() == Some(1.0) => None,
        v if v.as_f64() == Some(2.0) => {
            if surface {
                None
            } else {
                Some(order2_of(&mesh, &m)?)
            }
        }
        v => return Err(JsFailure::new(crate::error::ErrorCode::InvalidInput, format!("mesh.order must be 1 or 2, got {}", super::js::shown(&v)))),
    };
    let mut out = JsChunks(js_sys::Array::new());
    let r = match (format, &q) {
        ("mesh", Some(q)) => medit::write_medit_order2(&mut out, &m, q),
        ("vtu", Some(q)) => vtu::write_vtu_order2(&mut out, &m, q),
        ("msh", Some(q)) => msh::write_msh_order2(&mut out, &m, q, binary),
        ("mesh", None) => medit::write_medit(&mut out, &m),
        ("vtu", None) => vtu::write_vtu(&mut out, &m),
        ("msh", None) => msh::write_msh(&mut out, &m, binary),
        ("off", _) => off::write_off(&mut out, &m),
        _ => off::write_stl(&mut out, &m),
    };
    r.map_err(|e| JsFailure::new(crate::error::ErrorCode::Internal, e.to_string()))?;
    Ok(out.0)
}

/// The second-order nodes and elements of a result with `order: 2` (`edgeNodes`,
/// `tetrahedra10`, `triangles6`, `lines3`), checked against its first-order arrays `m`: the
/// strides and counts, the corners equal to `m`'s elements, every index a node. The edge
/// nodes' dimensions are found again as [`crate::elevate::elevate`] sets them: 1 for the
/// nodes of `lines3`, 2 of `triangles6`, else 3.
fn order2_of(mesh: &JsValue, m: &Mesh) -> Result<crate::elevate::Order2, JsFailure> {
    let bad = |msg: String| JsFailure::new(crate::error::ErrorCode::InvalidInput, format!("meshFile: {msg}"));
    let f64s = |v: &JsValue| v.dyn_ref::<js_sys::Float64Array>().map(|a| a.to_vec());
    let u32s = |v: &JsValue| v.dyn_ref::<js_sys::Uint32Array>().map(|a| a.to_vec());
    let edge_nodes = array_of(mesh, "edgeNodes", true, f64s)?;
    let tetrahedra10 = array_of(mesh, "tetrahedra10", true, u32s)?;
    let triangles6 = array_of(mesh, "triangles6", true, u32s)?;
    let lines3 = if m.feature_edges.is_empty() && get(mesh, "lines3").is_undefined() { Vec::new() } else { array_of(mesh, "lines3", true, u32s)? };
    if edge_nodes.len() % 3 != 0 {
        return Err(bad(format!("edgeNodes: {} values, not a multiple of 3 (stride 3)", edge_nodes.len())));
    }
    let nv = m.num_vertices();
    let n = nv + edge_nodes.len() / 3;
    for (name, a, k, corners, of, first) in [
        ("tetrahedra10", &tetrahedra10, 10, 4, "tetrahedra", &m.tetrahedra),
        ("triangles6", &triangles6, 6, 3, "triangles", &m.triangles),
        ("lines3", &lines3, 3, 2, "featureEdges", &m.feature_edges),
    ] {
        let count = first.len() / corners;
        if a.len() != k * count {
            return Err(bad(format!("{name}: {} values for {count} {of} ({k} each)", a.len())));
        }
        for (i, (e, c)) in a.chunks_exact(k).zip(first.chunks_exact(corners)).enumerate() {
            if e[..corners] != *c {
                return Err(bad(format!("{name}[{}..{}] does not start with the corners of {of}[{}..{}]", k * i, k * i + corners, corners * i, corners * i + corners)));
            }
            if let Some(j) = e[corners..].iter().position(|&v| (v as usize) < nv || v as usize >= n) {
                let v = e[corners + j];
                return Err(bad(format!("{name}[{}] = {v} is not an edge node (those are {nv}..{n})", k * i + corners + j)));
            }
        }
    }
    let mut edge_dimensions = vec![3u8; n - nv];
    for t in triangles6.chunks_exact(6) {
        for &v in &t[3..] {
            edge_dimensions[v as usize - nv] = 2;
        }
    }
    for l in lines3.chunks_exact(3) {
        edge_dimensions[l[2] as usize - nv] = 1;
    }
    Ok(crate::elevate::Order2 { edge_nodes, edge_dimensions, tetrahedra10, triangles6, lines3, ..Default::default() })
}
