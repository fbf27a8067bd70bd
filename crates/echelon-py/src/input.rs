//! Python's arguments as the scenario pipeline's [`ScenarioRequest`]: the same request the
//! command line builds from `echelon run [FILE] --preset … --set … --record-every …`.

use crate::errors::scenario_error;
use echelon_scenario::load::{ScenarioRequest, ScenarioSource};
use echelon_scenario::presets::Preset;
use echelon_scenario::scale::ScaleOverrides;
use echelon_scenario::settings::{KeyPath, Setting};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::PathBuf;

/// The name messages give TOML text passed as a string.
pub const TEXT_ORIGIN: &str = "<string>";
/// The name messages give a scenario passed as a dict.
pub const DICT_ORIGIN: &str = "<dict>";

/// Whether a string argument is TOML text rather than a path: it is empty, spans lines or
/// holds a `key = value`.
pub fn is_text(s: &str) -> bool {
    s.trim().is_empty() || s.contains('\n') || s.contains('=')
}

/// What a scenario argument names: `None` the embedded paper scenario, a path (`str` or
/// `os.PathLike`) a file, TOML text (a `str` that [`is_text`]) or a `dict` the scenario itself
/// (a dict as its TOML form).
pub fn source(scenario: Option<&Bound<'_, PyAny>>) -> PyResult<ScenarioSource> {
    let Some(obj) = scenario else {
        return Ok(ScenarioSource::Paper);
    };
    if obj.is_none() {
        return Ok(ScenarioSource::Paper);
    }
    if let Ok(s) = obj.cast::<PyString>() {
        let s = s.to_cow()?;
        let s: &str = &s;
        return Ok(if is_text(s) {
            ScenarioSource::Text {
                text: s.to_string(),
                origin: TEXT_ORIGIN.to_string(),
                base_dir: None,
            }
        } else {
            ScenarioSource::File(PathBuf::from(s))
        });
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let toml::Value::Table(table) = to_toml(d.as_any(), "")? else {
            return Err(PyTypeError::new_err("a scenario dict must be a table"));
        };
        let text = toml::to_string(&table).map_err(|e| {
            PyTypeError::new_err(format!("the scenario dict has no TOML form: {e}"))
        })?;
        return Ok(ScenarioSource::Text {
            text,
            origin: DICT_ORIGIN.to_string(),
            base_dir: None,
        });
    }
    match obj.extract::<PathBuf>() {
        Ok(path) => Ok(ScenarioSource::File(path)),
        Err(_) => Err(PyTypeError::new_err(format!(
            "a scenario is a path, TOML text or a dict, not {}",
            type_name(obj)
        ))),
    }
}

/// The presets of a `presets` argument: a name or names, in order; an unknown name is a
/// `ScenarioError` listing the known ones, with a "did you mean".
pub fn presets(py: Python<'_>, presets: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Preset>> {
    let names: Vec<String> = match presets {
        None => Vec::new(),
        Some(p) if p.is_none() => Vec::new(),
        Some(p) if p.is_instance_of::<PyString>() => vec![p.extract()?],
        Some(p) => p
            .try_iter()?
            .map(|n| n.and_then(|n| n.extract::<String>()))
            .collect::<PyResult<_>>()?,
    };
    names
        .iter()
        .map(|n| Preset::from_name(n).map_err(|e| scenario_error(py, e.to_string())))
        .collect()
}

/// The settings of a `set` argument, in order: a mapping of dotted keys to values, or an
/// iterable of `KEY=VALUE` strings as `--set` takes them. A string value is read as `--set
/// KEY=VALUE` reads its value (a TOML value, or a string when it is not one); any other value
/// is taken as it is (numbers, booleans, lists, dicts).
pub fn settings(py: Python<'_>, set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Setting>> {
    let invalid = |text: &str, e: String| scenario_error(py, format!("--set {text}: {e}"));
    let Some(set) = set.filter(|s| !s.is_none()) else {
        return Ok(Vec::new());
    };
    if let Ok(map) = set.cast::<PyDict>() {
        let mut out = Vec::with_capacity(map.len());
        for (key, value) in map.iter() {
            let key: String = key.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "a setting's key is a dotted path string, not {}",
                    type_name(&key)
                ))
            })?;
            let setting = if let Ok(text) = value.cast::<PyString>() {
                let text = format!("{key}={}", text.to_cow()?);
                Setting::parse(&text).map_err(|e| invalid(&text, e))?
            } else {
                let path = KeyPath::parse(key.trim()).map_err(|e| invalid(&key, e))?;
                Setting::new(path, to_toml(&value, &key)?)
            };
            out.push(setting);
        }
        return Ok(out);
    }
    if set.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(
            "`set` is a dict of settings or a list of KEY=VALUE strings, not one string",
        ));
    }
    set.try_iter()?
        .map(|item| {
            let text: String = item?.extract()?;
            Setting::parse(&text).map_err(|e| invalid(&text, e))
        })
        .collect()
}

/// The request `echelon run` builds from the same arguments.
pub fn request(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    presets_arg: Option<&Bound<'_, PyAny>>,
    set: Option<&Bound<'_, PyAny>>,
    record_every: Option<u64>,
    record_agents: Option<Vec<usize>>,
) -> PyResult<ScenarioRequest> {
    Ok(ScenarioRequest {
        source: source(scenario)?,
        presets: presets(py, presets_arg)?,
        settings: settings(py, set)?,
        overrides: ScaleOverrides {
            record_every,
            record_agents,
            ..ScaleOverrides::default()
        },
    })
}

/// A Python value as TOML: bool, int, float, str, list or tuple, dict with string keys (and
/// NumPy's scalars). `path` names the value in a `TypeError`.
pub fn to_toml(value: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    let at = |p: &str| {
        if p.is_empty() {
            "the scenario".to_string()
        } else {
            format!("`{p}`")
        }
    };
    if value.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(value.extract()?));
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(value.extract()?));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(d) = value.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{}: a key is a string, not {}",
                    at(path),
                    type_name(&k)
                ))
            })?;
            let child = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            if v.is_none() {
                // TOML has no null: an absent key is what None means (its default).
                continue;
            }
            table.insert(key, to_toml(&v, &child)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let mut array = Vec::new();
        for (i, v) in value.try_iter()?.enumerate() {
            array.push(to_toml(&v?, &format!("{path}[{i}]"))?);
        }
        return Ok(toml::Value::Array(array));
    }
    // NumPy's scalars: integers have __index__, floats __float__.
    if value.hasattr("__index__")? {
        return Ok(toml::Value::Integer(value.extract()?));
    }
    if value.hasattr("__float__")? {
        return Ok(toml::Value::Float(value.extract()?));
    }
    Err(PyTypeError::new_err(format!(
        "{}: a {} has no TOML form (use bool, int, float, str, list or dict)",
        at(path),
        type_name(value)
    )))
}

/// The name of `obj`'s type, for messages.
fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "value".to_string())
}
