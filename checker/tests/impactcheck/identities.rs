//! The model layer against the prover's sample: the canonical oscillator model reads, hashes to
//! its `model_hash`, and derives and proves exactly the sample's identity list; a wrong form is
//! refused.

use impactcheck::eval::model_identities;
use impactcheck::json::{canonical, sha256};
use impactcheck::model::Model;
use serde_json::Value;

fn sample() -> Value {
    serde_json::from_slice(include_bytes!("../data/oscillator.json")).unwrap()
}

#[test]
fn oscillator_identities_are_the_samples_and_proved() {
    let s = sample();
    let m = Model::read(&s["model"].to_string()).unwrap();
    let mut text = String::new();
    canonical(&s["model"], &mut text);
    assert_eq!(format!("sha256:{}", sha256(text.as_bytes())), s["model_hash"]);
    let want: Vec<String> = serde_json::from_value(s["identities"].clone()).unwrap();
    assert_eq!(model_identities(&m).unwrap(), want);
    let d = m.describe();
    assert!(d.contains("dE = (1 + alpha) * ((1 + alpha) / 2 - beta - v * (alpha + (1 - alpha) * v / 2))"), "{d}");
    assert!(d.contains("tc = root(beta + v * t - t^2 / 2 - (t - t^2 / 2), t, 0, 2)"), "{d}");
}

#[test]
fn a_wrong_form_is_refused() {
    let mut s = String::new();
    canonical(&sample()["model"], &mut s);
    // chart impact: beta' = alpha*(1 - v)*(2 - tau) becomes alpha*(1 - v)*(2 + tau).
    let old = r#"[["image","beta"],["*",["*",["var","alpha"],["-",["num","1"],["var","v"]]],["-",["num","2"],["var","tau"]]]]"#;
    assert!(s.contains(old));
    let bad =
        s.replacen(old, &old.replace(r#"["-",["num","2"],["var","tau"]]"#, r#"["+",["num","2"],["var","tau"]]"#), 1);
    let e = model_identities(&Model::read(&bad).unwrap()).unwrap_err();
    assert!(e.contains("chart impact: beta' = alpha * (1 - v) * (2 + tau)"), "{e}");
    // A root form that is not a zero of its gap.
    let tc = r#"[["here","tc"],["/",["var","beta"],["-",["num","1"],["var","v"]]]]"#;
    let bad = s.replacen(tc, &tc.replace(r#"["num","1"]"#, r#"["num","2"]"#), 1);
    let e = model_identities(&Model::read(&bad).unwrap()).unwrap_err();
    assert!(e.contains("branch impact: form tc = beta / (2 - v) is a zero of its gap"), "{e}");
    // A form of a quantity the model does not have.
    let bad = s.replacen(r#"[["image","dR"]"#, r#"[["image","dQ"]"#, 1);
    assert!(model_identities(&Model::read(&bad).unwrap()).unwrap_err().contains("dQ'"));
    assert!(Model::read(&s.replacen(r#""units":"#, r#""unit":"#, 1)).unwrap_err().contains("unknown field"));
}
