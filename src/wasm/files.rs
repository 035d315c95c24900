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
    let mut out = JsChunks(js_sys::Array::new());
    let r = match format {
        "mesh" => medit::write_medit(&mut out, &m),
        "vtu" => vtu::write_vtu(&mut out, &m),
        "msh" => msh::write_msh(&mut out, &m, binary),
        "off" => off::write_off(&mut out, &m),
        _ => off::write_stl(&mut out, &m),
    };
    r.map_err(|e| JsFailure::new(crate::error::ErrorCode::Internal, e.to_string()))?;
    Ok(out.0)
}
