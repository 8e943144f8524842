//! Scene parameters addressed by key path (`tether.length_m`): reading and overriding them on
//! the TOML tree of a scene, and `--set key.path=value` assignments.
//!
//! A campaign varies a scene by overriding paths on the base scene's TOML and deserialising the
//! result into a [`SceneSpec`](super::SceneSpec): the same typed, validated spec that
//! `aerotether run` reads, so any campaign run can be reproduced alone. The table column each
//! path becomes is the table's business ([`crate::table::params`]).

use crate::error::SpecError;

/// Looks up a dotted path in a TOML tree ([`crate::input::lookup`], the generic helper).
pub use crate::input::lookup as get;

/// Sets a dotted path in a TOML tree, creating tables on the way.
pub fn set(root: &mut toml::Value, path: &str, value: toml::Value) -> Result<(), SpecError> {
    let keys: Vec<&str> = path.split('.').collect();
    let mut v = root;
    for (i, k) in keys.iter().enumerate() {
        let table = v.as_table_mut().ok_or_else(|| {
            SpecError::new(
                path,
                "(not a table)",
                format!("`{}` to be a table", keys[..i].join(".")),
            )
        })?;
        if i + 1 == keys.len() {
            table.insert(k.to_string(), value);
            return Ok(());
        }
        v = table
            .entry(k.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
    }
    Ok(())
}

/// Parses `key.path=VALUE` (VALUE in TOML syntax; a bare word is taken as a string).
pub fn parse_assignment(text: &str) -> Result<(String, toml::Value), SpecError> {
    let (k, v) = text.split_once('=').ok_or_else(|| {
        SpecError::new("--set", text, "KEY.PATH=VALUE, e.g. integrator.rho_b=0.5")
    })?;
    let k = k.trim().to_string();
    let v = v.trim();
    let parsed: Result<toml::Table, _> = toml::from_str(&format!("x = {v}"));
    let value = match parsed {
        Ok(mut t) => t.remove("x").unwrap_or(toml::Value::String(v.into())),
        Err(_) => toml::Value::String(v.to_string()),
    };
    Ok((k, value))
}

/// The clap value parser of a `--set KEY.PATH=VALUE` option ([`parse_assignment`], its error as
/// clap's message).
pub fn parse_set_option(s: &str) -> Result<(String, toml::Value), String> {
    parse_assignment(s).map_err(|e| e.allowed)
}

/// A scene file as a TOML tree with every `--set` override applied (not yet validated).
pub fn read_with_sets(
    path: &std::path::Path,
    sets: &[(String, toml::Value)],
) -> Result<toml::Value, SpecError> {
    let text = crate::input::read_spec_text(path, "scene file")?;
    let mut value: toml::Value =
        toml::from_str(&text).map_err(|e| SpecError::parse(e.to_string()).in_file(path))?;
    for (k, v) in sets {
        set(&mut value, k, v.clone())?;
    }
    Ok(value)
}

/// Names the command-line option a scene error comes from (issue 16, class 7): an error on a
/// key given as `--set KEY=VALUE` names `--set KEY` (and the value as given), an error on a
/// scene key that an option became (`options`: (scene key, option), e.g. (`tether.segments`,
/// `--segments`)) names the option. Other errors are returned unchanged.
pub fn name_option(
    e: SpecError,
    sets: &[(String, toml::Value)],
    options: &[(&str, &str)],
) -> SpecError {
    // A type error carries its key at the end of its message: "…\nin `tether.segments`".
    let (key, message) = if e.key.is_empty() {
        match e.allowed.rsplit_once("\nin `") {
            Some((m, k)) => (k.trim().trim_end_matches('`').to_string(), Some(m.trim())),
            None => return e,
        }
    } else {
        (e.key.clone(), None)
    };
    let allowed = |m: &str| {
        m.split_once(", expected ")
            .map(|(_, x)| x.to_string())
            .unwrap_or_else(|| m.to_string())
    };
    let renamed = if let Some((_, option)) = options.iter().find(|(k, _)| *k == key) {
        Some(option.to_string())
    } else if sets.iter().any(|(k, _)| *k == key) {
        Some(format!("--set {key}"))
    } else {
        None
    };
    let Some(option) = renamed else {
        return e;
    };
    let value = match (message, sets.iter().find(|(k, _)| *k == key)) {
        (Some(_), Some((_, v))) => crate::input::show(v),
        _ => e.value.clone(),
    };
    SpecError {
        key: option,
        value,
        allowed: message.map(allowed).unwrap_or(e.allowed),
        file: e.file,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn options_are_named() {
        let sets = vec![("tether.segments".to_string(), toml::Value::Float(12.5))];
        let e = SpecError::parse(
            "invalid type: floating point `12.5`, expected u32\nin `tether.segments`".into(),
        );
        let e = name_option(e, &sets, &[]);
        assert_eq!(e.key, "--set tether.segments");
        assert_eq!(e.value, "12.5");
        assert_eq!(e.allowed, "an integer >= 0");
        let e = SpecError::new("tether.segments", 0, "an integer from 1 to 100000");
        let e = name_option(e, &[], &[("tether.segments", "--segments")]);
        assert_eq!(e.key, "--segments");
        let e = SpecError::new("tether.length_m", -1, "a finite number > 0");
        assert_eq!(name_option(e.clone(), &sets, &[]), e);
    }
}
