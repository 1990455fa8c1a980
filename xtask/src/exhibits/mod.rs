//! What the book shows besides its sentences' numbers: each topic's figures
//! and tables, and the sentences that judge its results, made from the
//! library's typed results.
//!
//! Each topic module ([`dmp`], …) has an `exhibits` function, the figures
//! and tables of its chapter in chapter order, and a `prose` function, the
//! words its chapter takes from `results.json`, laid over the serialized
//! results with [`overlay`]. [`answers`] writes the sentences that open
//! each homework question.

pub mod answers;
pub mod dmp;
pub mod pendulum;
pub mod promp;
pub mod spinbot;

pub use rlbook::report::{Drawing, Exhibits};
use serde_json::Value;

/// Lays `top` over `base`: objects key by key (recursively), arrays item by
/// item, anything else replaced. The words a topic adds to its results go
/// where the results put the numbers they speak of.
pub fn overlay(base: &mut Value, top: Value) {
    match (base, top) {
        (Value::Object(base), Value::Object(top)) => {
            for (key, value) in top {
                match base.get_mut(&key) {
                    Some(slot) => overlay(slot, value),
                    None => {
                        base.insert(key, value);
                    }
                }
            }
        }
        (Value::Array(base), Value::Array(top)) => {
            for (i, value) in top.into_iter().enumerate() {
                match base.get_mut(i) {
                    Some(slot) => overlay(slot, value),
                    None => base.push(value),
                }
            }
        }
        (base, top) => *base = top,
    }
}

#[cfg(test)]
mod tests {
    use super::overlay;
    use serde_json::json;

    #[test]
    fn an_overlay_adds_keys_at_every_depth_and_keeps_the_rest() {
        let mut base = json!({"a": 1, "rows": [{"x": 1}, {"x": 2}], "n": {"k": true}});
        overlay(
            &mut base,
            json!({"v": "s", "rows": [{"label": "one"}, {"label": "two"}], "n": {"k": false}}),
        );
        assert_eq!(
            base,
            json!({
                "a": 1, "v": "s", "n": {"k": false},
                "rows": [{"x": 1, "label": "one"}, {"x": 2, "label": "two"}]
            })
        );
    }
}
