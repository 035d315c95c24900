//! Helpers for JavaScript values: properties, keys, how values are shown in messages.

use super::domain;
use super::errors::JsFailure;
use js_sys::{Array, Object, Reflect};
use wasm_bindgen::prelude::*;

/// `o[k]` (`undefined` when `o` has no such property or is not an object).
pub(crate) fn get(o: &JsValue, k: &str) -> JsValue {
    Reflect::get(o, &k.into()).unwrap_or(JsValue::UNDEFINED)
}

/// A value as messages show it: strings quoted, arrays and objects as JSON, with the type.
pub(crate) fn shown(v: &JsValue) -> String {
    match v.as_string() {
        Some(t) => format!("'{t}' (a string)"),
        None => format!("{} ({})", domain::js_message(v), v.js_typeof().as_string().unwrap_or_default()),
    }
}

/// Unknown keys are errors (a misspelt criterion must not be silently ignored).
pub(crate) fn check_keys(o: &JsValue, what: &str, allowed: &[&str]) -> Result<(), JsFailure> {
    if !o.is_object() || Array::is_array(o) {
        return Err(JsFailure::option(format!("{what} must be an object, got {}", shown(o))));
    }
    for k in Object::keys(o.unchecked_ref::<Object>()).iter() {
        let k = k.as_string().unwrap_or_default();
        if !allowed.contains(&k.as_str()) {
            return Err(JsFailure::option(format!("unknown key {what}.{k} (known: {})", allowed.join(", "))));
        }
    }
    Ok(())
}

pub(crate) fn set(o: &Object, k: &str, v: impl Into<JsValue>) {
    let _ = Reflect::set(o, &k.into(), &v.into());
}
