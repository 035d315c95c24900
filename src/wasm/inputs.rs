//! `{ surface }` and `{ image }` domains from JavaScript, read into a
//! [`DomainSpec`] for the library's builder ([`crate::input`], which the CLI uses
//! too). A surface is a file's bytes or arrays `{ positions, indices (or triangles), patches?,
//! patchNames?, subdomainNames? }` (`patches`: a CAD model's face id per triangle, kept as the
//! output's patches; names as `{ id: name }`); an image is a file's bytes. Also the helpers
//! of face names and patch statistics for the binding's results.

use super::errors::JsFailure;
use super::get;
use crate::input::{DomainSpec, ImageInput, ImageMode, SurfaceInput, SurfaceSource};
use crate::domain::image::{Inside, LabelInterpolation};
use crate::error::ErrorCode;
use crate::geometry::DVec3;
use crate::io::readers::{ImageFormat, SurfaceFormat};
use crate::model::{PatchNames, TriangleMesh};
use js_sys::{Array, ArrayBuffer, Float64Array, Object, Reflect, Uint8Array};
use wasm_bindgen::{JsCast, JsValue};

/// The keys of a `{ surface }` domain.
pub const SURFACE_KEYS: &[&str] = &["surface", "format", "name", "acceptDefects", "weld", "patchNames", "subdomainNames"];
/// The keys of a `{ image }` domain.
pub const IMAGE_KEYS: &[&str] = &["image", "format", "name", "iso", "inside", "labelInterpolation"];
const ARRAY_KEYS: &[&str] = &["positions", "indices", "triangles", "patches", "patchNames", "subdomainNames"];

fn keys(o: &JsValue) -> Vec<String> {
    Object::keys(o.unchecked_ref::<Object>()).iter().filter_map(|k| k.as_string()).collect()
}

fn check_keys(o: &JsValue, what: &str, allowed: &[&str]) -> Result<(), JsFailure> {
    for k in keys(o) {
        if !allowed.contains(&k.as_str()) {
            return Err(JsFailure::option(format!("unknown key {what}.{k} (known: {})", allowed.join(", "))));
        }
    }
    Ok(())
}

/// An optional string option.
fn string(d: &JsValue, key: &str) -> Result<Option<String>, JsFailure> {
    let v = get(d, key);
    if v.is_undefined() || v.is_null() {
        return Ok(None);
    }
    v.as_string().map(Some).ok_or_else(|| JsFailure::option(format!("domain.{key} must be a string, got {}", shown(&v))))
}

/// An optional number option.
fn number(d: &JsValue, key: &str) -> Result<Option<f64>, JsFailure> {
    let v = get(d, key);
    if v.is_undefined() || v.is_null() {
        return Ok(None);
    }
    v.as_f64().map(Some).ok_or_else(|| {
        let hint = match v.as_string().map(|t| t.trim().parse::<f64>()) {
            Some(Ok(x)) => format!(": write {key}: {x} (a number, not a string)"),
            _ => String::new(),
        };
        JsFailure::option(format!("domain.{key} must be a number, got {}{hint}", shown(&v)))
    })
}

/// A value as messages show it: strings quoted, with its type.
fn shown(v: &JsValue) -> String {
    match v.as_string() {
        Some(t) => format!("'{t}' (a string)"),
        None => format!("{} ({})", super::domain::js_message(v), v.js_typeof().as_string().unwrap_or_default()),
    }
}

/// Is `v` a typed array of numbers (not BigInt) or a plain array?
fn is_number_array(v: &JsValue) -> bool {
    Array::is_array(v)
        || (ArrayBuffer::is_view(v)
            && !v.is_instance_of::<js_sys::BigInt64Array>()
            && !v.is_instance_of::<js_sys::BigUint64Array>()
            && !v.is_instance_of::<js_sys::DataView>())
}

/// File bytes from a `Uint8Array`, an `ArrayBuffer` or a typed-array view.
fn bytes_of(v: &JsValue, what: &str) -> Result<Vec<u8>, JsFailure> {
    if let Some(a) = v.dyn_ref::<Uint8Array>() {
        return Ok(a.to_vec());
    }
    if let Some(b) = v.dyn_ref::<ArrayBuffer>() {
        return Ok(Uint8Array::new(b).to_vec());
    }
    if ArrayBuffer::is_view(v) {
        let buf = get(v, "buffer");
        let off = get(v, "byteOffset").as_f64().unwrap_or(0.0) as u32;
        let len = get(v, "byteLength").as_f64().unwrap_or(0.0) as u32;
        if let Some(b) = buf.dyn_ref::<ArrayBuffer>() {
            return Ok(Uint8Array::new_with_byte_offset_and_length(b, off, len).to_vec());
        }
    }
    Err(JsFailure::option(format!(
        "domain.{what} must be the file's bytes (Uint8Array or ArrayBuffer){}",
        if what == "surface" { ", or { positions, indices } arrays" } else { "" }
    )))
}

/// `{ positions, indices, patches? }`: a triangle surface as arrays.
fn surface_arrays(s: &JsValue, name: &str) -> Result<TriangleMesh, JsFailure> {
    check_keys(s, "domain.surface", ARRAY_KEYS)?;
    let input = |m: String| JsFailure::new(ErrorCode::InvalidInput, m);
    let numbers = |key: &str| -> Result<Vec<f64>, JsFailure> {
        let v = get(s, key);
        if !is_number_array(&v) {
            return Err(JsFailure::option(format!(
                "domain.surface.{key} must be an array or a typed array of numbers{}",
                if key == "patches" { " (one patch id per triangle), or left out" } else { "" }
            )));
        }
        // A plain array's entries must be numbers: the typed-array copy would turn '0' and
        // null into 0 without a word.
        if Array::is_array(&v) {
            let a: &Array = v.unchecked_ref();
            if let Some((i, x)) = a.iter().enumerate().find(|(_, x)| x.as_f64().is_none()) {
                return Err(JsFailure::option(format!(
                    "domain.surface.{key}[{i}] must be a number, got {}",
                    super::shown(&x)
                )));
            }
        }
        Ok(Float64Array::new(&v).to_vec())
    };
    let pos = numbers("positions")?;
    // `triangles` is another name of `indices` (the result's name for the same array).
    let idx = if get(s, "indices").is_undefined() && !get(s, "triangles").is_undefined() { numbers("triangles")? } else { numbers("indices")? };
    if pos.len() % 3 != 0 {
        return Err(input(format!("{name}: domain.surface.positions has {} numbers, not a multiple of 3 (x, y, z per vertex)", pos.len())));
    }
    if idx.len() % 3 != 0 {
        return Err(input(format!("{name}: domain.surface.indices has {} numbers, not a multiple of 3 (three vertices per triangle)", idx.len())));
    }
    let n = pos.len() / 3;
    let mut triangles = Vec::with_capacity(idx.len() / 3);
    for (k, t) in idx.chunks_exact(3).enumerate() {
        let mut tri = [0u32; 3];
        for (j, &i) in t.iter().enumerate() {
            if !(i.fract() == 0.0 && i >= 0.0 && i < n as f64) {
                return Err(input(format!(
                    "{name}: domain.surface.indices[{}] = {i} is not a vertex index (0 to {})",
                    3 * k + j,
                    n as i64 - 1
                )));
            }
            tri[j] = i as u32;
        }
        triangles.push(tri);
    }
    let vertices = pos.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect();
    let patches = if get(s, "patches").is_undefined() {
        Vec::new()
    } else {
        let p = numbers("patches")?;
        if p.len() != triangles.len() {
            return Err(input(format!("{name}: domain.surface.patches has {} ids for {} triangles", p.len(), triangles.len())));
        }
        if let Some(x) = p.iter().find(|x| !(x.fract() == 0.0 && x.abs() < 1e6)) {
            return Err(input(format!("{name}: domain.surface.patches holds {x}: patch ids are integers below 10^6")));
        }
        p.iter().map(|&x| x as i32).collect()
    };
    Ok(TriangleMesh { vertices, triangles, patches })
}

/// `{ surface: bytes | { positions, indices, patches? }, format?, name?, acceptDefects?, weld? }`.
///
/// # Errors
/// `INVALID_OPTION` for unknown keys and values of the wrong type, `INVALID_INPUT` for arrays
/// that do not describe triangles.
pub fn surface_spec(d: &JsValue, surf: &JsValue) -> Result<DomainSpec, JsFailure> {
    check_keys(d, "domain", SURFACE_KEYS)?;
    let name = string(d, "name")?.unwrap_or_else(|| "the surface".into());
    let format = string(d, "format")?;
    let arrays = surf.is_object() && !ArrayBuffer::is_view(surf) && !surf.is_instance_of::<ArrayBuffer>();
    let source = if arrays {
        if let Some(f) = format {
            return Err(JsFailure::option(format!(
                "domain.format '{f}' applies to file bytes: leave it out for {{ positions, indices }} arrays"
            )));
        }
        SurfaceSource::Mesh(surface_arrays(surf, &name)?)
    } else {
        for key in ["patchNames", "subdomainNames"] {
            if !get(surf, key).is_undefined() {
                return Err(JsFailure::option(format!("domain.surface.{key} applies to arrays: give domain.{key} with file bytes")));
            }
        }
        let format = match format {
            None => SurfaceFormat::from_file_name(&name),
            Some(f) => Some(
                SurfaceFormat::from_file_name(&format!("x.{}", f.to_ascii_lowercase()))
                    .ok_or_else(|| JsFailure::option(format!("domain.format '{f}' is not a surface format (off, stl, obj, ply)")))?,
            ),
        };
        SurfaceSource::Bytes { bytes: bytes_of(surf, "surface")?, format }
    };
    let weld = number(d, "weld")?;
    if let Some(w) = weld {
        if !(w.is_finite() && w >= 0.0) {
            return Err(JsFailure::option(format!("domain.weld must be a non-negative length, got {w}")));
        }
    }
    let accept = get(d, "acceptDefects");
    let accept_defects = match accept.as_bool() {
        Some(b) => b,
        None if accept.is_undefined() => false,
        None => {
            return Err(JsFailure::option(format!(
                "domain.acceptDefects must be true or false, got {}",
                shown(&accept)
            )))
        }
    };
    let mut patch_names = names_option(&get(d, "patchNames"), "domain.patchNames")?;
    let mut subdomain_names = names_option(&get(d, "subdomainNames"), "domain.subdomainNames")?;
    if arrays {
        patch_names.extend(names_option(&get(surf, "patchNames"), "domain.surface.patchNames")?);
        subdomain_names.extend(names_option(&get(surf, "subdomainNames"), "domain.surface.subdomainNames")?);
    }
    Ok(DomainSpec::Surfaces {
        surfaces: vec![SurfaceInput { source, name: name.clone(), inside: 1, outside: 0 }],
        accept_defects,
        weld,
        description: name,
        features: None,
        face_borders: true,
        patch_names,
        subdomain_names,
    })
}

/// `{ image: bytes, format?, name?, iso?, inside?, labelInterpolation? }`.
///
/// # Errors
/// `INVALID_OPTION` for unknown keys, values of the wrong type and options that do not go
/// together (`inside` without `iso`, `labelInterpolation` with it).
pub fn image_spec(d: &JsValue, img: &JsValue) -> Result<DomainSpec, JsFailure> {
    check_keys(d, "domain", IMAGE_KEYS)?;
    let name = string(d, "name")?.unwrap_or_else(|| "the image".into());
    let format = match string(d, "format")? {
        None => ImageFormat::from_file_name(&name),
        Some(f) => Some(
            ImageFormat::from_file_name(&format!("x.{}", f.to_ascii_lowercase()))
                .ok_or_else(|| JsFailure::option(format!("domain.format '{f}' is not an image format (inr, nrrd)")))?,
        ),
    };
    let inside = string(d, "inside")?;
    let interpolation = string(d, "labelInterpolation")?;
    let mode = match number(d, "iso")? {
        Some(iso) => {
            if interpolation.is_some() {
                return Err(JsFailure::option(
                    "domain.labelInterpolation applies to labeled images: leave it out with domain.iso (a grey-level image)",
                ));
            }
            let inside = match inside.as_deref() {
                None | Some("above") => Inside::Above,
                Some("below") => Inside::Below,
                Some(x) => return Err(JsFailure::option(format!("domain.inside must be 'above' or 'below', got '{x}'"))),
            };
            ImageMode::Grey { iso, inside }
        }
        None => {
            if inside.is_some() {
                return Err(JsFailure::option(
                    "domain.inside applies to grey-level images: give domain.iso too (without it, voxels are labels)",
                ));
            }
            ImageMode::Labels(match interpolation.as_deref() {
                None | Some("smooth") => LabelInterpolation::Smooth,
                Some("nearest") => LabelInterpolation::Nearest,
                Some(x) => {
                    return Err(JsFailure::option(format!("domain.labelInterpolation must be 'nearest' or 'smooth', got '{x}'")))
                }
            })
        }
    };
    Ok(DomainSpec::Image(ImageInput { bytes: bytes_of(img, "image")?, format, name: name.clone(), description: name, mode }))
}

/// Names `{ id: name }` (an object whose keys are integer ids and values strings), or absent.
///
/// # Errors
/// `INVALID_OPTION` naming `what` for another value, a key that is not an integer or a value
/// that is not a string.
pub fn names_option(v: &JsValue, what: &str) -> Result<PatchNames, JsFailure> {
    if v.is_undefined() || v.is_null() {
        return Ok(Vec::new());
    }
    if !v.is_object() || Array::is_array(v) {
        return Err(JsFailure::option(format!("{what} must be an object {{ id: name }}, got {}", shown(v))));
    }
    let mut out = Vec::new();
    for k in keys(v) {
        let id = k
            .parse::<i32>()
            .map_err(|_| JsFailure::option(format!("{what}: the key '{k}' is not an integer id (give {{ id: name }})")))?;
        let name = get(v, &k).as_string().ok_or_else(|| JsFailure::option(format!("{what}[{k}] must be a string, got {}", shown(&get(v, &k)))))?;
        out.push((id, name));
    }
    out.sort_unstable();
    Ok(out)
}

/// Names as a JavaScript object `{ id: name }`.
pub fn names_object(names: &[(i32, String)]) -> JsValue {
    let o = Object::new();
    for (id, n) in names {
        let _ = Reflect::set(&o, &JsValue::from(id.to_string()), &JsValue::from(n.as_str()));
    }
    o.into()
}

/// `stats.patches`: `[{ id, name, triangles, area }]` of the mesh's patches with the names
/// given (`name` null where the input gives none).
pub fn patch_stats_array(m: &crate::mesh::Mesh, names: &[(i32, String)]) -> JsValue {
    let a = Array::new();
    for mut p in m.patch_stats() {
        p.name = names.binary_search_by_key(&p.id, |(i, _)| *i).ok().map(|k| names[k].1.clone());
        let o = Object::new();
        let _ = Reflect::set(&o, &"id".into(), &JsValue::from(p.id));
        let _ = Reflect::set(&o, &"name".into(), &p.name.as_deref().map_or(JsValue::NULL, JsValue::from));
        let _ = Reflect::set(&o, &"triangles".into(), &JsValue::from(p.triangles as f64));
        let _ = Reflect::set(&o, &"area".into(), &JsValue::from(p.area));
        a.push(&o);
    }
    a.into()
}

/// `options.features.faceBorders`: protect the borders between face ids (default true).
///
/// # Errors
/// `INVALID_OPTION` for a value that is not true or false.
pub fn face_borders_option(features: &JsValue) -> Result<bool, JsFailure> {
    if !features.is_object() {
        return Ok(true);
    }
    let v = get(features, "faceBorders");
    match v.as_bool() {
        Some(b) => Ok(b),
        None if v.is_undefined() => Ok(true),
        None => Err(JsFailure::option(format!("features.faceBorders must be true or false, got {}", shown(&v)))),
    }
}
