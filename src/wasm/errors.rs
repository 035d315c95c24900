//! Errors as JavaScript receives them, and the panic hook.
//!
//! Every error the binding throws is a JavaScript `Error` whose `code` is a stable
//! [`ErrorCode`] string (`"INVALID_OPTION"`, ...) and whose `details`, when present, carry the
//! data a program may branch on (the criterion and the point of a failed sizing field): the
//! package (`js/errors.js`) turns them into a `DelmeshError` without reading the message.
//!
//! A Rust panic is a bug. The hook installed at start-up prints it to the console (as
//! `console_error_panic_hook` does) and hands its message to the function registered with
//! `setPanicHandler`, before the module traps: the package puts it in the "internal error"
//! it rejects with.

use crate::error::ErrorCode;
use js_sys::{Function, Object, Reflect};
use std::cell::RefCell;
use wasm_bindgen::prelude::*;

/// A failure to throw to JavaScript: a message, a code and optional details.
#[derive(Clone)]
pub struct JsFailure {
    code: ErrorCode,
    message: String,
    details: Option<Object>,
}

impl JsFailure {
    /// A failure with `code` and `message`.
    pub fn new(code: ErrorCode, message: impl Into<String>) -> Self {
        JsFailure { code, message: message.into(), details: None }
    }

    /// An invalid option (the message names it).
    pub fn option(message: impl Into<String>) -> Self {
        Self::new(ErrorCode::InvalidOption, message)
    }

    /// Adds `details[key] = value`.
    pub fn detail(mut self, key: &str, value: impl Into<JsValue>) -> Self {
        let d = self.details.get_or_insert_with(Object::new);
        let _ = Reflect::set(d, &key.into(), &value.into());
        self
    }

    /// The code.
    pub fn code(&self) -> ErrorCode {
        self.code
    }

    /// The message.
    pub fn message(&self) -> &str {
        &self.message
    }
}

impl From<JsFailure> for JsValue {
    fn from(f: JsFailure) -> JsValue {
        let e = js_sys::Error::new(&f.message);
        let _ = Reflect::set(&e, &"code".into(), &f.code.as_str().into());
        if let Some(d) = f.details {
            let _ = Reflect::set(&e, &"details".into(), &d);
        }
        e.into()
    }
}

impl From<crate::input::BuildError> for JsFailure {
    fn from(e: crate::input::BuildError) -> Self {
        JsFailure::new(e.code, e.message)
    }
}

thread_local! {
    static PANIC_HANDLER: RefCell<Option<Function>> = const { RefCell::new(None) };
}

/// Registers `handler(message)`, called with a panic's message before the module traps
/// (`undefined` removes it). The package registers one in every thread that loads the module.
#[wasm_bindgen(js_name = setPanicHandler)]
pub fn set_panic_handler(handler: Option<Function>) {
    PANIC_HANDLER.with(|h| *h.borrow_mut() = handler);
}

fn panic_hook(info: &std::panic::PanicHookInfo<'_>) {
    console_error_panic_hook::hook(info);
    let message = info.to_string();
    PANIC_HANDLER.with(|h| {
        if let Ok(h) = h.try_borrow() {
            if let Some(f) = h.as_ref() {
                let _ = f.call1(&JsValue::NULL, &message.into());
            }
        }
    });
}

/// Installs the panic hook (once, at start-up).
pub fn install_panic_hook() {
    std::panic::set_hook(Box::new(panic_hook));
}

/// Panics with `message`: a real panic, for the tests of the internal-error path (the module
/// traps afterwards; in a worker, the package replaces the worker). Not for other uses.
#[wasm_bindgen(js_name = __panicForTests)]
pub fn panic_for_tests(message: String) {
    panic!("{message}");
}
