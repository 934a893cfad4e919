//! Helpers shared by the checker's mutation tests.

use serde_json::Value;

/// Writes `v` with every object's keys in reverse order and odd whitespace: a certificate that
/// means the same and must still validate.
pub fn reversed_keys(v: &Value, out: &mut String) {
    match v {
        Value::Object(m) => {
            out.push_str("{\n\t");
            for (i, (k, x)) in m.iter().rev().enumerate() {
                if i > 0 {
                    out.push_str(" ,\r\n  ");
                }
                out.push_str(&serde_json::to_string(k).unwrap());
                out.push_str(" :\t");
                reversed_keys(x, out);
            }
            out.push_str("\n}");
        }
        Value::Array(a) => {
            out.push_str("[ ");
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push_str(",\n");
                }
                reversed_keys(x, out);
            }
            out.push_str(" ]");
        }
        x => out.push_str(&serde_json::to_string(x).unwrap()),
    }
}
