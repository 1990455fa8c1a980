//! A panic inside a stage becomes that stage's error, with the panic's
//! message and where it happened, instead of tearing the run down.
//!
//! The process-wide panic hook is replaced once: on a thread that is
//! running [`catching`] it records the message and location (and prints
//! nothing, the error will); on any other thread it defers to the previous
//! hook, so a panic elsewhere still prints as usual.

use anyhow::{Result, anyhow};
use std::cell::{Cell, RefCell};
use std::panic::{self, AssertUnwindSafe};
use std::sync::Once;

thread_local! {
    /// This thread runs inside [`catching`].
    static CATCHING: Cell<bool> = const { Cell::new(false) };
    /// The last panic caught on this thread: message and location.
    static CAUGHT: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// The text of a panic's payload: `panic!` gives `&str` or `String`.
fn payload_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".to_string()
    }
}

/// Installs the recording hook (once per process).
pub fn capture_in_this_process() {
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info| {
            if CATCHING.with(Cell::get) {
                let mut text = payload_text(info.payload());
                if let Some(at) = info.location() {
                    text.push_str(&format!(" (at {at})"));
                }
                CAUGHT.with(|c| *c.borrow_mut() = Some(text));
            } else {
                previous(info);
            }
        }));
    });
}

/// Runs `f`; a panic in it becomes an error "an internal error (a panic): …".
pub fn catching<T>(f: impl FnOnce() -> Result<T>) -> Result<T> {
    CATCHING.with(|c| c.set(true));
    let outcome = panic::catch_unwind(AssertUnwindSafe(f));
    CATCHING.with(|c| c.set(false));
    outcome.unwrap_or_else(|payload| {
        let text = CAUGHT
            .with(|c| c.borrow_mut().take())
            .unwrap_or_else(|| payload_text(payload.as_ref()));
        Err(anyhow!(
            "an internal error stopped the computation (a panic): {text}"
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_an_error_with_its_message_and_place() {
        capture_in_this_process();
        let e = catching::<()>(|| panic!("Singular value was NaN")).unwrap_err();
        let text = e.to_string();
        assert!(text.contains("Singular value was NaN"), "{text}");
        assert!(text.contains("panics.rs:"), "{text}");
        let owned = catching::<()>(|| panic!("{} apples", 3)).unwrap_err();
        assert!(owned.to_string().contains("3 apples"));
        assert_eq!(catching(|| Ok(7)).unwrap(), 7);
    }
}
