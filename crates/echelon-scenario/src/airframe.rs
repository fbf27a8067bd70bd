//! The airframe a scenario's fixed-wing plant flies: `\[plant\] airframe = ...` (issue #7).
//!
//! The key accepts one of
//!
//! * the name of a built-in airframe, [`BUILT_IN`] (`"aerosonde"`, also the default when the
//!   key is absent);
//! * the path of an airframe file, in the format of `crates/echelon-sixdof/airframes/aerosonde.toml`
//!   (every parameter required, unknown keys refused, values checked by
//!   [`Airframe::validate`]). A relative path is resolved against the directory of the scenario
//!   file ([`crate::scenario::Scenario::parse_toml_in`]); a scenario given as text without a
//!   file ([`crate::scenario::Scenario::parse_toml`]) resolves it against the current
//!   directory. A built-in name wins over a file of the same name: write `./aerosonde` for
//!   the file;
//! * a table `\[plant.airframe\]` holding the parameters inline: the airframe file's tables one
//!   level down (`\[plant.airframe.mass\]`, `\[plant.airframe.geometry\]`, …), every one required.
//!
//! **Design.** Whatever the key names, a loaded scenario holds the parameter set
//! ([`AirframeChoice::Loaded`]), and a scenario is always *written back with the
//! parameters inline* (`\[plant.airframe.mass\]` and the rest, about 60 values). A saved run's
//! `scenario.toml` is then self-contained: it repeats the run exactly even if the airframe file
//! is later edited, moved or deleted, or a later version changes the built-in Aerosonde set.
//! Writing back the name or an absolute path would be shorter but would not reproduce the run
//! once the file (or the built-in) changed; which file the parameters came from is not kept.
//!
//! A name is kept as written while the scenario is deserialised
//! ([`AirframeChoice::Named`]) and loaded right after, by the loader that knows the scenario
//! file's directory ([`load_choice`]). A file that cannot be read, does not parse or holds an invalid
//! value is a parse error of the scenario located at `plant.airframe`; its message names the
//! file, the parameter (`mass.mass`) with its line and column in the airframe file, and what is
//! allowed. Inline parameters are checked with the rest of the scenario
//! ([`echelon_model::plant::fixed_wing::FixedWingParams::validate`]: `plant.airframe.mass.mass`, located in
//! the scenario file).

use crate::diagnostics::{config_error, parse_error, suggest, Diagnostic, NoSections};
use crate::ConfigError;
use echelon_model::plant::fixed_wing::AirframeChoice;
use echelon_sixdof::Airframe;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Names of the built-in airframes, usable as `airframe = "NAME"`.
pub const BUILT_IN: [&str; 1] = ["aerosonde"];

/// Largest airframe file read \[bytes\]: a parameter file is a few kilobytes; this keeps a
/// path such as `/dev/zero` from reading forever.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// The built-in airframe called `name`, if there is one.
pub fn built_in(name: &str) -> Option<Airframe> {
    match name {
        "aerosonde" => Some(Airframe::aerosonde()),
        _ => None,
    }
}

/// The file `spec` names: `spec` itself when absolute, else `spec` inside `base_dir` (or as
/// given, relative to the current directory, without one).
pub fn resolve(spec: &str, base_dir: Option<&Path>) -> PathBuf {
    match base_dir {
        Some(dir) => dir.join(spec),
        None => PathBuf::from(spec),
    }
}

/// The airframe `spec` names: a built-in name ([`BUILT_IN`]) or the path of an airframe file,
/// resolved with [`resolve`], read, parsed and validated. The error's field is `airframe`; its
/// reason names the file and, for a bad parameter, the parameter with its line and column.
pub fn load(spec: &str, base_dir: Option<&Path>) -> Result<Airframe, ConfigError> {
    if let Some(a) = built_in(spec) {
        return Ok(a);
    }
    let path = resolve(spec, base_dir);
    // Messages show the full path (a relative one may be relative to a directory not shown).
    let path = std::path::absolute(&path).unwrap_or(path);
    let fail = |reason: String| ConfigError::new("airframe", reason);
    let what = "`airframe` is the name of a built-in airframe (`aerosonde`) or the path of an airframe file";
    let relative = if Path::new(spec).is_relative() && base_dir.is_some() {
        format!(" (`{spec}` resolved against the scenario file's directory)")
    } else {
        String::new()
    };
    let hint = match suggest(spec, &BUILT_IN) {
        Some(name) => format!("; did you mean the built-in `{name}`?"),
        None => String::new(),
    };
    let meta = std::fs::metadata(&path).map_err(|e| {
        fail(format!(
            "cannot read airframe file `{}`{relative}: {e}; {what}{hint}",
            path.display()
        ))
    })?;
    if !meta.is_file() {
        return Err(fail(format!(
            "airframe file `{}` is not a regular file; {what}",
            path.display()
        )));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(fail(format!(
            "airframe file `{}` has {} bytes, more than the {MAX_FILE_BYTES} an airframe file may have",
            path.display(),
            meta.len()
        )));
    }
    let mut text = String::new();
    std::fs::File::open(&path)
        .and_then(|f| f.take(MAX_FILE_BYTES).read_to_string(&mut text))
        .map_err(|e| {
            fail(format!(
                "cannot read airframe file `{}`: {e}",
                path.display()
            ))
        })?;
    parse_file(&text, &path.display().to_string())
}

/// Parses and validates the text of an airframe file called `name` (in messages). The error's
/// field is `airframe`; its reason names the file and the parameter with its line and column
/// in `text`.
pub fn parse_file(text: &str, name: &str) -> Result<Airframe, ConfigError> {
    let explain = |d: Diagnostic| {
        let mut reason = match (&d.field, d.location, d.in_file) {
            (Some(field), Some(loc), true) => {
                format!("airframe file `{name}`: `{field}` at {loc}: {}", d.message)
            }
            (Some(field), Some(loc), false) => format!(
                "airframe file `{name}`: `{field}` (not in the file; `{}` is at {loc}): {}",
                d.nearest.as_deref().unwrap_or("its table"),
                d.message
            ),
            (Some(field), None, _) => {
                format!("airframe file `{name}`: `{field}`: {}", d.message)
            }
            (None, Some(loc), _) => {
                format!("airframe file `{name}` is not TOML at {loc}: {}", d.message)
            }
            (None, None, _) => format!("airframe file `{name}`: {}", d.message),
        };
        if let Some(s) = &d.suggestion {
            reason.push_str(&format!("; did you mean `{s}`?"));
        }
        ConfigError::new("airframe", reason)
    };
    let airframe: Airframe =
        toml::from_str(text).map_err(|e| explain(parse_error(text, &e, &NoSections)))?;
    airframe
        .validate()
        .map_err(|e| explain(config_error(Some(text), &e)))?;
    Ok(airframe)
}

/// Loads the named airframe of fixed-wing options (the registry's resolver of the
/// `fixed_wing` plant): [`load_choice`] on `params.airframe`.
pub fn load_fixed_wing(
    params: &mut echelon_model::plant::fixed_wing::FixedWingParams,
    base_dir: Option<&Path>,
) -> Result<(), ConfigError> {
    load_choice(&mut params.airframe, base_dir)
}

/// Loads a named airframe of a fixed-wing plant ([`AirframeChoice::Named`]) with [`load`],
/// relative paths against `base_dir`; a loaded one is left as it is. The error's field is
/// `airframe` (the caller places it under `plant`).
pub fn load_choice(
    choice: &mut AirframeChoice,
    base_dir: Option<&Path>,
) -> Result<(), ConfigError> {
    if let AirframeChoice::Named(spec) = choice {
        *choice = AirframeChoice::Loaded(load(spec, base_dir)?);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use echelon_sixdof::airframe::AEROSONDE_TOML;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!(
            "echelon-sim-airframe-{}-{name}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn built_in_names_need_no_file() {
        assert_eq!(load("aerosonde", None).unwrap(), Airframe::aerosonde());
        assert_eq!(
            load("aerosonde", Some(Path::new("/nonexistent"))).unwrap(),
            Airframe::aerosonde()
        );
    }

    #[test]
    fn relative_paths_resolve_against_the_base_directory() {
        let dir = scratch("relative");
        let heavy = AEROSONDE_TOML.replace("mass = 11.0", "mass = 13.5");
        std::fs::create_dir_all(dir.join("frames")).unwrap();
        std::fs::write(dir.join("frames/heavy.toml"), heavy).unwrap();
        let a = load("frames/heavy.toml", Some(&dir)).unwrap();
        assert_eq!(a.mass.mass, 13.5);
        // Absolute paths ignore the base directory.
        let abs = dir.join("frames/heavy.toml");
        let a = load(abs.to_str().unwrap(), Some(Path::new("/elsewhere"))).unwrap();
        assert_eq!(a.mass.mass, 13.5);
        // Not found relative to another directory.
        let e = load("frames/heavy.toml", Some(Path::new("/nonexistent"))).unwrap_err();
        assert_eq!(e.field, "airframe");
        assert!(e.reason.contains("/nonexistent/frames/heavy.toml"), "{e}");
        assert!(e.reason.contains("scenario file's directory"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn file_errors_name_the_file_and_the_parameter() {
        let dir = scratch("errors");
        let e = load("aerosnde", Some(&dir)).unwrap_err();
        assert!(e.reason.contains("cannot read airframe file"), "{e}");
        assert!(
            e.reason.contains("did you mean the built-in `aerosonde`?"),
            "{e}"
        );
        let e = load(".", Some(&dir)).unwrap_err();
        assert!(e.reason.contains("is not a regular file"), "{e}");

        std::fs::write(
            dir.join("unknown.toml"),
            AEROSONDE_TOML.replace("jxz = 0.1204", "jxz = 0.1204\njxzz = 0.0"),
        )
        .unwrap();
        let e = load("unknown.toml", Some(&dir)).unwrap_err();
        assert!(e.reason.contains("`mass.jxzz` at line 16, column 1"), "{e}");
        assert!(e.reason.contains("unknown field `jxzz`"), "{e}");
        assert!(e.reason.contains("did you mean `jxz`?"), "{e}");

        std::fs::write(
            dir.join("negative.toml"),
            AEROSONDE_TOML.replace("mass = 11.0", "mass = -11.0"),
        )
        .unwrap();
        let e = load("negative.toml", Some(&dir)).unwrap_err();
        assert!(e.reason.contains("`mass.mass` at line 11, column 8"), "{e}");
        assert!(e.reason.contains("> 0 (got -11)"), "{e}");

        std::fs::write(
            dir.join("missing.toml"),
            AEROSONDE_TOML.replace("oswald = 0.9", ""),
        )
        .unwrap();
        let e = load("missing.toml", Some(&dir)).unwrap_err();
        assert!(e.reason.contains("`geometry.oswald`"), "{e}");
        assert!(e.reason.contains("missing field `oswald`"), "{e}");

        std::fs::write(dir.join("syntax.toml"), "[mass\nmass = 1.0\n").unwrap();
        let e = load("syntax.toml", Some(&dir)).unwrap_err();
        assert!(e.reason.contains("is not TOML at line 1"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A named choice is loaded in place (a relative path against the base directory); a
    /// loaded one is left alone; a name that is neither built in nor a file is an error.
    #[test]
    fn named_choices_are_loaded_in_place() {
        let mut named = AirframeChoice::Named("aerosonde".into());
        load_choice(&mut named, None).unwrap();
        assert_eq!(named, AirframeChoice::Loaded(Airframe::aerosonde()));
        let dir = scratch("choice");
        std::fs::write(dir.join("mine.toml"), AEROSONDE_TOML).unwrap();
        let mut file = AirframeChoice::Named("mine.toml".into());
        load_choice(&mut file, Some(&dir)).unwrap();
        assert_eq!(file, AirframeChoice::Loaded(Airframe::aerosonde()));
        let mut missing = AirframeChoice::Named("nowhere.toml".into());
        let e = load_choice(&mut missing, Some(&dir)).unwrap_err();
        assert!(e.reason.contains("cannot read airframe file"), "{e}");
        assert_eq!(missing, AirframeChoice::Named("nowhere.toml".into()));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
