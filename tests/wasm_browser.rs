//! The wasm bindings in a real browser (headless Chromium through chromedriver):
//! `wasm-pack test --headless --chrome --chromedriver /usr/bin/chromedriver --release --
//! --test wasm_browser`, see scripts/test.sh. Options parsing and its errors, JavaScript
//! oracles (per point, batched, labels) and their error paths, buffer strides and labels, and
//! a few triangulation cases of the native suite.
#![cfg(target_arch = "wasm32")]

#[path = "common/pointsets.rs"]
mod pointsets;
#[path = "common/delaunay_cases.rs"]
mod cases;

use delmesh::wasm::WasmMesher;
use js_sys::{Array, Function, Object, Reflect};
use wasm_bindgen::JsValue;
use wasm_bindgen_test::{wasm_bindgen_test, wasm_bindgen_test_configure};

wasm_bindgen_test_configure!(run_in_browser);

fn get(o: &JsValue, k: &str) -> JsValue {
    Reflect::get(o, &k.into()).unwrap()
}

/// A JS object from key/value pairs.
fn obj(pairs: &[(&str, JsValue)]) -> JsValue {
    let o = Object::new();
    for (k, v) in pairs {
        Reflect::set(&o, &(*k).into(), v).unwrap();
    }
    o.into()
}

fn coarse() -> JsValue {
    obj(&[
        ("facetAngle", 30.0.into()),
        ("facetSize", 0.1.into()),
        ("facetDistance", 0.02.into()),
        ("cellRadiusEdgeRatio", 2.0.into()),
        ("cellSize", 0.1.into()),
    ])
}

fn options(domain: JsValue) -> JsValue {
    obj(&[("domain", domain), ("criteria", coarse())])
}

fn sphere_source() -> Function {
    Function::new_with_args("x, y, z", "return x*x + y*y + z*z - 1")
}

/// The message of a failed constructor or step.
fn message(e: impl Into<JsValue>) -> String {
    let v: JsValue = e.into();
    get(&v, "message").as_string().unwrap()
}

fn new_mesher(o: JsValue) -> WasmMesher {
    WasmMesher::new(o).map_err(message).expect("valid options")
}

/// Steps to the end; returns the last progress object.
fn run(m: &mut WasmMesher) -> Result<JsValue, String> {
    loop {
        let p = m.step(5000).map_err(message)?;
        if get(&p, "done").as_bool() == Some(true) {
            return Ok(p);
        }
    }
}

/// The error of a run that must fail, at construction or while stepping.
fn failure(o: JsValue) -> String {
    match WasmMesher::new(o) {
        Err(e) => message(e),
        Ok(mut m) => run(&mut m).expect_err("the run should fail"),
    }
}

/// Checks strides and index ranges; returns (vertices, tetrahedra, triangles).
fn check_buffers(m: &mut WasmMesher) -> (usize, usize, usize) {
    let pos = m.positions().to_vec();
    let tets = m.tetrahedra().to_vec();
    let tris = m.triangles().to_vec();
    assert_eq!(pos.len() % 3, 0);
    assert_eq!(tets.len() % 4, 0);
    assert_eq!(tris.len() % 3, 0);
    let (nv, nt, nf) = (pos.len() / 3, tets.len() / 4, tris.len() / 3);
    assert_eq!(m.vertex_dimensions().to_vec().len(), nv);
    assert_eq!(m.tetrahedron_labels().to_vec().len(), nt);
    assert_eq!(m.triangle_subdomains().to_vec().len(), 2 * nf);
    assert_eq!(m.triangle_labels().to_vec().len(), nf);
    assert!(tets.iter().chain(tris.iter()).all(|&v| (v as usize) < nv));
    assert!(pos.iter().all(|x| x.is_finite()));
    let stats = m.stats();
    assert_eq!(get(&stats, "vertices").as_f64(), Some(nv as f64));
    assert_eq!(get(&stats, "cells").as_f64(), Some(nt as f64));
    assert_eq!(get(&stats, "boundaryFacets").as_f64(), Some(nf as f64));
    (nv, nt, nf)
}

#[wasm_bindgen_test]
fn builtin_sphere_strides_and_labels() {
    let mut m = new_mesher(options(obj(&[("implicit", "sphere".into())])));
    let p = run(&mut m).unwrap();
    assert_eq!(get(&p, "phase").as_string().as_deref(), Some("done"));
    let (nv, nt, nf) = check_buffers(&mut m);
    assert!(nv > 1000 && nt > 3000 && nf > 500, "{nv} {nt} {nf}");
    assert!(m.tetrahedron_labels().to_vec().iter().all(|&l| l == 1));
    assert!(m.triangle_subdomains().to_vec().chunks(2).all(|s| s == [1, 0]));
    assert!(m.vertex_dimensions().to_vec().iter().all(|&d| d == 2 || d == 3));
    let medit = String::from_utf8(m.to_medit()).unwrap();
    assert!(medit.starts_with("MeshVersionFormatted 2\nDimension 3\nVertices\n"));
    assert_eq!(m.to_stl().len(), 84 + 50 * nf);
    assert!(String::from_utf8(m.to_vtu()).unwrap().starts_with("<?xml"));
    assert!(String::from_utf8(m.to_off()).unwrap().starts_with("OFF\n"));
}

#[wasm_bindgen_test]
fn nested_spheres_have_interfaces() {
    let mut m = new_mesher(options(obj(&[("implicit", "nested_spheres".into())])));
    run(&mut m).unwrap();
    check_buffers(&mut m);
    let labels: std::collections::BTreeSet<i32> = m.tetrahedron_labels().to_vec().into_iter().collect();
    assert!(labels.len() >= 2, "{labels:?}");
    assert!(m.triangle_subdomains().to_vec().chunks(2).any(|s| s[0] != 0 && s[1] != 0));
}

#[wasm_bindgen_test]
fn function_and_batch_oracles_agree() {
    let f = options(obj(&[("function", sphere_source().into()), ("boundingRadius", 2.0.into())]));
    let mut a = new_mesher(f);
    run(&mut a).unwrap();
    // The batch callback records the largest batch it saw: points cross in batches.
    let batch = Function::new_with_args(
        "p, out",
        "globalThis.__maxBatch = Math.max(globalThis.__maxBatch || 0, out.length);\
         if (p.length !== 3 * out.length) throw new Error('stride');\
         for (let i = 0; i < out.length; i++) out[i] = p[3*i]*p[3*i] + p[3*i+1]*p[3*i+1] + p[3*i+2]*p[3*i+2] - 1;",
    );
    let mut b = new_mesher(options(obj(&[("batch", batch.into()), ("boundingRadius", 2.0.into())])));
    run(&mut b).unwrap();
    assert_eq!(a.positions().to_vec(), b.positions().to_vec());
    assert_eq!(a.tetrahedra().to_vec(), b.tetrahedra().to_vec());
    assert_eq!(a.triangles().to_vec(), b.triangles().to_vec());
    let max = get(&js_sys::global(), "__maxBatch").as_f64().unwrap();
    assert!(max > 100.0, "largest batch {max}");
}

#[wasm_bindgen_test]
fn label_batch_gives_two_subdomains() {
    let lb = Function::new_with_args(
        "p, out",
        "for (let i = 0; i < out.length; i++) { const r = Math.hypot(p[3*i], p[3*i+1], p[3*i+2]); out[i] = r < 0.5 ? 2 : r < 1 ? 1 : 0; }",
    );
    let mut m = new_mesher(options(obj(&[("labelBatch", lb.into()), ("boundingRadius", 1.5.into())])));
    run(&mut m).unwrap();
    check_buffers(&mut m);
    let labels: std::collections::BTreeSet<i32> = m.tetrahedron_labels().to_vec().into_iter().collect();
    assert_eq!(labels.into_iter().collect::<Vec<_>>(), vec![1, 2]);
}

#[wasm_bindgen_test]
fn custom_oracle() {
    let is_in = Function::new_with_args(
        "p, out",
        "for (let i = 0; i < out.length; i++) out[i] = Math.max(Math.abs(p[3*i]), Math.abs(p[3*i+1]), Math.abs(p[3*i+2])) < 0.5 ? 1 : 0;",
    );
    let bbox = Array::new();
    for x in [-1.0, -1.0, -1.0, 1.0, 1.0, 1.0] {
        bbox.push(&x.into());
    }
    let bbox: JsValue = bbox.into();
    let oracle = obj(&[("bbox", bbox), ("isInDomainBatch", is_in.into())]);
    let mut m = new_mesher(options(obj(&[("oracle", oracle)])));
    run(&mut m).unwrap();
    let (_, nt, _) = check_buffers(&mut m);
    assert!(nt > 0);
}

#[wasm_bindgen_test]
fn option_errors_name_the_option() {
    let sphere = || obj(&[("implicit", "sphere".into())]);
    let e = failure(obj(&[("domain", sphere()), ("criterion", coarse())]));
    assert!(e.contains("unknown key options.criterion"), "{e}");
    let e = failure(obj(&[("domain", sphere()), ("criteria", obj(&[("facetSizee", 1.0.into())]))]));
    assert!(e.contains("unknown key criteria.facetSizee"), "{e}");
    let e = failure(obj(&[("domain", sphere()), ("criteria", obj(&[("facetSize", (-1.0).into())]))]));
    assert!(e.contains("-1"), "{e}");
    let e = failure(obj(&[("domain", sphere()), ("seed", (-1.0).into())]));
    assert!(e.contains("seed must be a non-negative integer"), "{e}");
    let e = failure(obj(&[("domain", obj(&[("implicit", "cube".into())]))]));
    assert!(e.contains("unknown implicit shape 'cube'"), "{e}");
    let e = failure(obj(&[("domain", obj(&[("function", sphere_source().into())]))]));
    assert!(e.contains("boundingRadius is required"), "{e}");
    let e = failure(obj(&[("domain", obj(&[("source", "return 1".into())]))]));
    assert!(e.contains("handled by the JavaScript package"), "{e}");
}

#[wasm_bindgen_test]
fn callback_errors_name_the_callback() {
    let bounded = |k: &str, f: Function| options(obj(&[(k, f.into()), ("boundingRadius", 2.0.into())]));
    let e = failure(bounded("function", Function::new_with_args("x, y, z", "throw new Error('boom')")));
    assert!(e.contains("`function`") && e.contains("boom"), "{e}");
    let e = failure(bounded("function", Function::new_with_args("x, y, z", "return NaN")));
    assert!(e.contains("`function`") && e.contains("NaN"), "{e}");
    let e = failure(bounded("batch", Function::new_with_args("p, out", "return new Float64Array(3)")));
    assert!(e.contains("`batch`") && e.contains("returned 3 values"), "{e}");
    let e = failure(bounded("label", Function::new_with_args("x, y, z", "return 0.5")));
    assert!(e.contains("`label`") && e.contains("integers"), "{e}");
    let e = failure(bounded("labelBatch", Function::new_with_args("p, out", "throw new Error('kernel down')")));
    assert!(e.contains("`labelBatch`") && e.contains("kernel down"), "{e}");
}

#[wasm_bindgen_test]
fn budget_stops_with_a_partial_mesh() {
    let o = obj(&[("domain", obj(&[("implicit", "sphere".into())])), ("criteria", coarse()), ("maxVertices", 500.0.into())]);
    let mut m = new_mesher(o);
    let p = run(&mut m).unwrap();
    assert!(get(&p, "budgetExceeded").as_string().unwrap().contains("vertex budget"));
    let (nv, _, _) = check_buffers(&mut m);
    assert!(nv >= 500);
    assert_eq!(get(&m.stats(), "complete").as_bool(), Some(false));
}

#[wasm_bindgen_test]
fn triangulation_random_cube() {
    cases::case_random_cube(300);
}

#[wasm_bindgen_test]
fn triangulation_cospherical() {
    cases::case_cospherical();
}

#[wasm_bindgen_test]
fn triangulation_weighted_with_hidden() {
    cases::case_weighted(200);
}

#[wasm_bindgen_test]
fn triangulation_lower_dimensional_and_invalid() {
    cases::case_lower_dimensional_and_invalid();
}

#[wasm_bindgen_test]
fn sizing_function_from_js_equals_the_rust_closure() {
    use delmesh::criteria::{Criteria, SizingField};
    use delmesh::refine::{MeshOptions, Mesher};
    use std::sync::Arc;
    // The same field: a JavaScript function through the binding, a Rust closure directly.
    let js = Function::new_with_args("x, y, z", "return 0.06 + 0.04 * Math.abs(x)");
    let criteria = obj(&[
        ("facetAngle", 30.0.into()),
        ("facetSize", js.clone().into()),
        ("facetDistance", 0.02.into()),
        ("cellRadiusEdgeRatio", 2.0.into()),
        ("cellSize", js.into()),
    ]);
    let mut a = new_mesher(obj(&[("domain", obj(&[("implicit", "sphere".into())])), ("criteria", criteria)]));
    run(&mut a).unwrap();
    let f = Arc::new(|p: delmesh::geometry::DVec3| 0.06 + 0.04 * p.x.abs());
    let c = Criteria {
        facet_angle: Some(30.0),
        facet_size: Some(SizingField::Function(f.clone())),
        facet_distance: Some(0.02.into()),
        cell_radius_edge_ratio: Some(2.0),
        cell_size: Some(SizingField::Function(f)),
        ..Default::default()
    };
    let mut b = Mesher::new(delmesh::domain::implicit::builtin("sphere", None).unwrap(), c, MeshOptions::default()).unwrap();
    b.run().unwrap();
    // Then the default optimization, as the binding runs it.
    let criteria = b.criteria().clone();
    let (cx, d) = b.into_parts();
    let mut cx = cx.unwrap();
    delmesh::optimize::Optimizer::new(&Default::default(), Some(&criteria)).unwrap().run(&mut cx, d.as_ref()).unwrap();
    let m = delmesh::mesh::Mesh::from_complex(&cx);
    assert_eq!(a.positions().to_vec(), m.positions);
    assert_eq!(a.tetrahedra().to_vec(), m.tetrahedra);
    assert_eq!(a.triangles().to_vec(), m.triangles);
}

#[wasm_bindgen_test]
fn errors_carry_a_code_and_details() {
    let code = |o: JsValue| -> (String, JsValue) {
        let e: JsValue = match WasmMesher::new(o) {
            Err(e) => e.into(),
            Ok(mut m) => loop {
                match m.step(5000) {
                    Err(e) => break e.into(),
                    Ok(p) if get(&p, "done").as_bool() == Some(true) => panic!("the run should fail"),
                    Ok(_) => {}
                }
            },
        };
        (get(&e, "code").as_string().unwrap(), get(&e, "details"))
    };
    let sphere = || obj(&[("implicit", "sphere".into())]);
    assert_eq!(code(obj(&[("domain", obj(&[("implicit", "cube".into())]))])).0, "INVALID_OPTION");
    let (c, d) = code(obj(&[("domain", sphere()), ("criteria", obj(&[("facetSize", (-1.0).into())]))]));
    assert_eq!(c, "INVALID_OPTION");
    assert_eq!(get(&d, "criterion").as_string().as_deref(), Some("facetSize"));
    let junk = js_sys::Uint8Array::from(&[1u8, 2, 3][..]);
    assert_eq!(code(obj(&[("domain", obj(&[("surface", junk.into())]))])).0, "INVALID_INPUT");
    let f = Function::new_with_args("x, y, z", "return 1");
    assert_eq!(code(options(obj(&[("function", f.into()), ("boundingRadius", 2.0.into())]))).0, "NO_SURFACE");
    let bad = Function::new_with_args("x, y, z", "return z > 0.5 ? -1 : 0.1");
    let (c, d) = code(obj(&[("domain", sphere()), ("criteria", obj(&[("cellSize", bad.into())]))]));
    assert_eq!(c, "CALLBACK_FAILED");
    assert_eq!(get(&d, "criterion").as_string().as_deref(), Some("cellSize"));
    let point = Array::from(&get(&d, "point"));
    assert_eq!(point.length(), 3);
    assert!(point.get(2).as_f64().unwrap() > 0.5);
    assert_eq!(get(&d, "value").as_f64(), Some(-1.0));
}
