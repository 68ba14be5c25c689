//! Configuration files: a JSON or TOML file overrides any subset of the keys of a serde
//! configuration (the FMUs' `config` parameter, the CLI's `--config`).
//!
//! The file is merged into the serialised base value object by object (a key in the file
//! replaces that key of the base; nested tables merge), then deserialised with the type's own
//! rules (`deny_unknown_fields`, validation by the caller), so an unknown or ill-typed key is an
//! error that names it, with its path.

use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_json::Value;
use std::path::Path;

/// Reads `path` (TOML if it ends in `.toml`, else JSON) and returns `base` with the file's keys
/// applied.
pub fn apply_file<T: Serialize + DeserializeOwned>(base: &T, path: &Path) -> Result<T, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("config file {}: {e}", path.display()))?;
    let is_toml = path.extension().is_some_and(|e| e == "toml");
    apply_text(base, &text, is_toml).map_err(|e| format!("config file {}: {e}", path.display()))
}

/// As [`apply_file`] for the text of a file.
pub fn apply_text<T: Serialize + DeserializeOwned>(
    base: &T,
    text: &str,
    is_toml: bool,
) -> Result<T, String> {
    let overrides: Value = if is_toml {
        let v: toml::Value = toml::from_str(text).map_err(|e| e.to_string())?;
        serde_json::to_value(v).map_err(|e| e.to_string())?
    } else {
        serde_json::from_str(text).map_err(|e| e.to_string())?
    };
    if !overrides.is_object() {
        return Err("expected a table/object of keys at the top level".into());
    }
    let mut merged = serde_json::to_value(base).map_err(|e| e.to_string())?;
    merge(&mut merged, overrides);
    serde_json::from_value(merged).map_err(|e| format!("bad key or value: {e}"))
}

/// Merges `over` into `base`; keys absent from `base` are added, so that deserialisation
/// rejects unknown ones by name.
fn merge(base: &mut Value, over: Value) {
    match (base, over) {
        (Value::Object(b), Value::Object(o)) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) if slot.is_object() && v.is_object() => merge(slot, v),
                    Some(slot) => *slot = v,
                    // absent from the base (an unknown key, or an optional one the base skips
                    // when serialising): deserialisation accepts it or names it
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, o) => *b = o,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    struct Inner {
        a: f64,
        b: Option<[f64; 2]>,
    }
    impl Default for Inner {
        fn default() -> Self {
            Inner { a: 1.0, b: None }
        }
    }
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
    #[serde(default, deny_unknown_fields)]
    struct Outer {
        n: u64,
        inner: Inner,
    }

    #[test]
    fn a_file_overrides_only_the_keys_it_names_and_nested_tables_merge() {
        let base = Outer {
            n: 3,
            inner: Inner { a: 2.0, b: None },
        };
        let v: Outer = apply_text(&base, r#"{"inner": {"b": [1, 2]}}"#, false).unwrap();
        assert_eq!(
            v,
            Outer {
                n: 3,
                inner: Inner {
                    a: 2.0,
                    b: Some([1.0, 2.0])
                }
            }
        );
        let v: Outer = apply_text(&base, "n = 7\n[inner]\na = 0.5\n", true).unwrap();
        assert_eq!(
            v,
            Outer {
                n: 7,
                inner: Inner { a: 0.5, b: None }
            }
        );
    }

    #[test]
    fn unknown_and_ill_typed_keys_are_errors_naming_them() {
        let base = Outer::default();
        let e = apply_text(&base, r#"{"inner": {"c": 1}}"#, false).unwrap_err();
        assert!(e.contains("unknown field `c`"), "{e}");
        let e = apply_text(&base, r#"{"n": "many"}"#, false).unwrap_err();
        assert!(
            e.contains("bad key or value") && e.contains("string"),
            "{e}"
        );
        let e = apply_text(&base, "n = [", true).unwrap_err();
        assert!(!e.is_empty());
        assert!(apply_text(&base, "[1]", false).is_err());
    }
}
