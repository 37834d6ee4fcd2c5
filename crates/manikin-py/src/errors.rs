//! Core errors as Python exceptions. Each carries the core's message; the CLI adds context.

use manikin::task::{ErrorKind, TaskError as CoreTaskError};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

pyo3::create_exception!(
    _core,
    ManikinError,
    PyValueError,
    "Base of every manikin error."
);
pyo3::create_exception!(
    _core,
    TaskParseError,
    ManikinError,
    "The task file is not valid TOML or does not fit the schema."
);
pyo3::create_exception!(
    _core,
    TaskInvalidError,
    ManikinError,
    "A task value is not acceptable."
);
pyo3::create_exception!(
    _core,
    AssetError,
    ManikinError,
    "A file the task refers to is missing or broken."
);

pyo3::create_exception!(
    _core,
    OutputDirError,
    ManikinError,
    "The output directory holds files manikin did not write."
);

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ManikinError", py.get_type::<ManikinError>())?;
    m.add("TaskParseError", py.get_type::<TaskParseError>())?;
    m.add("TaskInvalidError", py.get_type::<TaskInvalidError>())?;
    m.add("AssetError", py.get_type::<AssetError>())?;
    m.add("OutputDirError", py.get_type::<OutputDirError>())?;
    Ok(())
}

/// The Python exception for a task error.
pub(crate) fn task_error(e: CoreTaskError) -> PyErr {
    let msg = e.to_string();
    match e.kind() {
        ErrorKind::Parse => TaskParseError::new_err(msg),
        ErrorKind::Invalid => TaskInvalidError::new_err(msg),
        ErrorKind::Asset => AssetError::new_err(msg),
        _ => ManikinError::new_err(msg),
    }
}

/// A `TaskParseError` for a task that cannot be read as given from Python.
pub(crate) fn parse_error(msg: String) -> PyErr {
    TaskParseError::new_err(msg)
}

/// A `ValueError` for bad arguments from Python.
pub(crate) fn bad_argument(msg: impl Into<String>) -> PyErr {
    ManikinError::new_err(msg.into())
}

/// The Python exception for a figure file that cannot be read: an `AssetError`, raised as
/// `FileNotFoundError` too by the Python layer when the file is missing.
pub(crate) fn import_error(e: manikin::import::ImportError) -> PyErr {
    AssetError::new_err(e.to_string())
}
