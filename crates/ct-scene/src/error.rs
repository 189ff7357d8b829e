//! Errors that say where: the file, the line when known, the field, and what was expected.

use std::fmt;

/// A problem in a scene file (world, URDF, mesh).
///
/// Displayed as `file:line: field: message`, leaving out the parts that are unknown, for
/// example `worlds/bin_picking.toml: heap.count: must be at least 1, got 0` or
/// `robots/kr16/kr16.urdf:88: joint "joint_a3": <limit>: lower (2.7) > upper (-2.3)`.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// The file, as given (relative paths stay relative).
    pub file: String,
    /// 1-based line, when known.
    pub line: Option<u32>,
    /// The field or element (`parts[2].kind`, `joint "joint_a3"`), when known.
    pub field: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl SceneError {
    /// An error in `file` about `field`.
    pub fn field(file: impl Into<String>, field: impl Into<String>, message: impl Into<String>) -> Self {
        Self { file: file.into(), line: None, field: Some(field.into()), message: message.into() }
    }

    /// An error about the whole file.
    pub fn file(file: impl Into<String>, message: impl Into<String>) -> Self {
        Self { file: file.into(), line: None, field: None, message: message.into() }
    }

    /// The same error, at `line`.
    pub fn at_line(mut self, line: Option<u32>) -> Self {
        if self.line.is_none() {
            self.line = line;
        }
        self
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        if let Some(field) = &self.field {
            write!(f, ": {field}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for SceneError {}

/// Something the loader tolerated but the user should know (an ignored element, a skipped
/// visual mesh in an unsupported format).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneWarning {
    /// The file.
    pub file: String,
    /// The element or field.
    pub field: String,
    /// What was done.
    pub message: String,
}

impl fmt::Display for SceneWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}: {}", self.file, self.field, self.message)
    }
}
