//! The one error type of waymaker and its plugins.

use std::path::PathBuf;

/// Result alias used across waymaker.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Every failure a user can reach: bad input, I/O, a planner or solver that
/// could not deliver. Messages name the file, the field and what was expected.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is wrong.
    #[error("{file}: {field}: {message}")]
    Config {
        /// The file (or `<embedded>` / `<built-in>`) the value came from.
        file: String,
        /// Dotted path of the field, with a line number when known.
        field: String,
        /// What was wrong and what was expected.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A model or scene file (URDF, scene JSON, path file) is malformed.
    #[error("{file}: {element}: {message}")]
    Model {
        /// The file.
        file: String,
        /// The element (URDF tag, JSON key) that is wrong.
        element: String,
        /// What was wrong and what was expected.
        message: String,
    },
    /// An argument passed to a function is outside its domain.
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A dimension mismatch between two parts of the pipeline.
    #[error("dimension mismatch in {context}: expected {expected}, got {got}")]
    Dimension {
        /// Where the mismatch was found.
        context: String,
        /// The expected length.
        expected: usize,
        /// The length received.
        got: usize,
    },
    /// A numerical solver failed.
    #[error("solver failed: {0}")]
    Solver(String),
    /// A checkpoint is missing, corrupt or does not match the configuration.
    #[error("checkpoint {}: {message}", path.display())]
    Checkpoint {
        /// The checkpoint file or directory.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
    /// The simulator failed.
    #[error("simulation: {0}")]
    Simulation(String),
    /// A backend (e.g. libtorch) reported an error.
    #[error("backend: {0}")]
    Backend(String),
}

impl Error {
    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }

    /// An [`Error::Config`].
    pub fn config(
        file: impl Into<String>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Config {
            file: file.into(),
            field: field.into(),
            message: message.into(),
        }
    }

    /// The same error, a [`Error::Config`] whose field is read as one of
    /// the table `table` (`horizon` becomes `task.horizon`): a plugin's
    /// config knows its own fields, not the table it was written in.
    ///
    /// ```
    /// let e = waymaker::Error::config("<config>", "horizon", "expected >= 1").in_table("task");
    /// assert_eq!(e.to_string(), "<config>: task.horizon: expected >= 1");
    /// ```
    pub fn in_table(self, table: &str) -> Self {
        match self {
            Error::Config {
                file,
                field,
                message,
            } => Error::config(file, format!("{table}.{field}"), message),
            other => other,
        }
    }

    /// The same error, a [`Error::Config`] re-labelled as coming from
    /// `file` (validation runs on parsed values and knows only the field).
    pub fn in_file(self, file: &str) -> Self {
        match self {
            Error::Config { field, message, .. } => Error::config(file, field, message),
            other => other,
        }
    }

    /// An [`Error::Model`].
    pub fn model(
        file: impl Into<String>,
        element: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Model {
            file: file.into(),
            element: element.into(),
            message: message.into(),
        }
    }

    /// Checks that `got == expected`, naming `context` otherwise.
    pub fn check_dim(context: &str, expected: usize, got: usize) -> Result<()> {
        if expected == got {
            Ok(())
        } else {
            Err(Error::Dimension {
                context: context.to_string(),
                expected,
                got,
            })
        }
    }
}

/// Whether `x` is finite and strictly positive (false for NaN), for
/// validating parameters.
///
/// ```
/// assert!(waymaker::error::is_positive(0.1));
/// assert!(!waymaker::error::is_positive(f64::NAN) && !waymaker::error::is_positive(0.0));
/// ```
pub fn is_positive(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// `Ok` when the config field `field` of `file` holds a finite value > 0;
/// otherwise an [`Error::Config`] that names the file and the field and says
/// what it holds and what was expected.
///
/// ```
/// use waymaker::error::require_positive;
/// assert!(require_positive("pusher.toml", "task.horizon_s", 2.0).is_ok());
/// let err = require_positive("pusher.toml", "task.horizon_s", -1.0).unwrap_err();
/// assert_eq!(err.to_string(), "pusher.toml: task.horizon_s: is -1; expected a finite value > 0");
/// ```
pub fn require_positive(file: &str, field: impl Into<String>, value: f64) -> Result<()> {
    if is_positive(value) {
        Ok(())
    } else {
        Err(Error::config(
            file,
            field,
            format!("is {value}; expected a finite value > 0"),
        ))
    }
}

/// `Ok` when the config field `field` of `file` holds a finite value >= 0;
/// otherwise an [`Error::Config`] naming the file and the field, as
/// [`require_positive`] does.
///
/// ```
/// use waymaker::error::require_non_negative;
/// assert!(require_non_negative("<prm>", "coarse_factor", 0.0).is_ok());
/// let err = require_non_negative("<prm>", "coarse_factor", f64::NAN).unwrap_err();
/// assert_eq!(err.to_string(), "<prm>: coarse_factor: is NaN; expected a finite value >= 0");
/// ```
pub fn require_non_negative(file: &str, field: impl Into<String>, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::config(
            file,
            field,
            format!("is {value}; expected a finite value >= 0"),
        ))
    }
}

/// `Ok` when `value` (what `what` names, e.g. "control period dt") is
/// finite and > 0; otherwise an [`Error::InvalidInput`] saying what it is
/// and what was expected. For arguments that are not config fields.
pub fn require_positive_input(what: &str, value: f64) -> Result<()> {
    if is_positive(value) {
        Ok(())
    } else {
        Err(Error::InvalidInput(format!(
            "{what} is {value}; expected a finite value > 0"
        )))
    }
}
