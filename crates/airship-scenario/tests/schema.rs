//! `schemas/scenario.schema.json` is the schema generated from the scenario types (a stale copy
//! fails this test), and every scenario shipped in `scenarios/` validates against it
//! (with a small JSON Schema validator written here for the keywords schemars emits).

use serde_json::Value;

const STALE: &str = "schemas/scenario.schema.json is stale: run `cargo run -p airship-cli -- schema > schemas/scenario.schema.json`";

fn root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn shipped_schema_is_current() {
    let shipped = std::fs::read_to_string(root().join("schemas/scenario.schema.json")).expect(STALE);
    assert!(shipped == airship_scenario::schema_json(), "{STALE}");
}

fn resolve<'a>(root: &'a Value, s: &'a Value) -> &'a Value {
    match s.get("$ref").and_then(Value::as_str) {
        Some(r) => {
            let name = r.strip_prefix("#/$defs/").expect("local ref");
            resolve(root, &root["$defs"][name])
        }
        None => s,
    }
}

fn type_ok(t: &str, v: &Value) -> bool {
    match t {
        "object" => v.is_object(),
        "array" => v.is_array(),
        "string" => v.is_string(),
        "number" => v.is_number(),
        "integer" => v.is_i64() || v.is_u64(),
        "boolean" => v.is_boolean(),
        "null" => v.is_null(),
        other => panic!("unsupported type {other}"),
    }
}

/// Errors of `v` against schema `s` (empty if valid).
fn validate(root: &Value, s: &Value, v: &Value, path: &str) -> Vec<String> {
    let s = resolve(root, s);
    let mut errs = Vec::new();
    if let Some(t) = s.get("type") {
        let ok = match t {
            Value::String(t) => type_ok(t, v),
            Value::Array(ts) => ts.iter().any(|t| type_ok(t.as_str().unwrap(), v)),
            _ => panic!("bad type keyword"),
        };
        if !ok {
            return vec![format!("{path}: expected type {t}, got {v}")];
        }
    }
    if let Some(c) = s.get("const")
        && c != v
    {
        errs.push(format!("{path}: expected {c}"));
    }
    if let Some(e) = s.get("enum").and_then(Value::as_array)
        && !e.contains(v)
    {
        errs.push(format!("{path}: {v} not in {e:?}"));
    }
    if let (Some(m), Some(x)) = (s.get("minimum").and_then(Value::as_f64), v.as_f64())
        && x < m
    {
        errs.push(format!("{path}: {x} < minimum {m}"));
    }
    if let Some(arr) = v.as_array() {
        if let Some(n) = s.get("minItems").and_then(Value::as_u64)
            && (arr.len() as u64) < n
        {
            errs.push(format!("{path}: fewer than {n} items"));
        }
        if let Some(n) = s.get("maxItems").and_then(Value::as_u64)
            && (arr.len() as u64) > n
        {
            errs.push(format!("{path}: more than {n} items"));
        }
        if let Some(items) = s.get("items") {
            for (i, x) in arr.iter().enumerate() {
                errs.extend(validate(root, items, x, &format!("{path}[{i}]")));
            }
        }
    }
    if let Some(obj) = v.as_object() {
        let props = s.get("properties").and_then(Value::as_object);
        if let Some(req) = s.get("required").and_then(Value::as_array) {
            for r in req {
                if !obj.contains_key(r.as_str().unwrap()) {
                    errs.push(format!("{path}: missing {r}"));
                }
            }
        }
        for (k, x) in obj {
            match props.and_then(|p| p.get(k)) {
                Some(ps) => errs.extend(validate(root, ps, x, &format!("{path}.{k}"))),
                None if s.get("additionalProperties") == Some(&Value::Bool(false)) => errs.push(format!("{path}: unknown property {k}")),
                None => {}
            }
        }
    }
    if let Some(one) = s.get("oneOf").and_then(Value::as_array) {
        let n = one.iter().filter(|b| validate(root, b, v, path).is_empty()).count();
        if n != 1 {
            errs.push(format!("{path}: matches {n} of the oneOf branches"));
        }
    }
    if let Some(any) = s.get("anyOf").and_then(Value::as_array)
        && !any.iter().any(|b| validate(root, b, v, path).is_empty())
    {
        errs.push(format!("{path}: matches none of the anyOf branches"));
    }
    errs
}

#[test]
fn every_shipped_scenario_validates_against_the_schema() {
    let schema: Value = serde_json::from_str(&airship_scenario::schema_json()).unwrap();
    let mut n = 0;
    for e in std::fs::read_dir(root().join("scenarios")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "json") {
            let v: Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
            // editors find the schema through this key (and the file's relative path resolves)
            assert_eq!(v["$schema"], "../schemas/scenario.schema.json", "{}", p.display());
            assert!(p.parent().unwrap().join(v["$schema"].as_str().unwrap()).exists());
            let errs = validate(&schema, &schema, &v, "$");
            assert!(errs.is_empty(), "{}: {errs:#?}", p.display());
            n += 1;
        }
    }
    assert!(n >= 3);
}

/// The validator is not vacuous: it rejects what the loader rejects structurally.
#[test]
fn schema_rejects_unknown_fields_and_wrong_types() {
    let schema: Value = serde_json::from_str(&airship_scenario::schema_json()).unwrap();
    let mut v: Value = serde_json::from_str(include_str!("../../../scenarios/paper_uq.json")).unwrap();
    v["plant"]["mass_kg"] = 1.0.into();
    v["simulation"]["t_final_s"] = "sixty".into();
    v["driver"]["type"] = "pid".into();
    assert!(!validate(&schema, &schema, &v, "$").is_empty());
    // the airship branch names each problem
    let errs = validate(&schema, &schema["$defs"]["Scenario"], &v, "$");
    assert!(errs.iter().any(|e| e.contains("mass_kg")), "{errs:?}");
    assert!(errs.iter().any(|e| e.contains("t_final_s")), "{errs:?}");
    assert!(errs.iter().any(|e| e.contains("$.driver")), "{errs:?}");
}
