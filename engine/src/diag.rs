//! Diagnostics: where in a source file something is, and warnings that stages can repair.

use std::fmt;
use std::path::PathBuf;

/// A place in an input: the file, optionally a line and column, optionally an element
/// (`lines[12]`, `linedef 304`, `brush 7 of entity 0`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Location {
    pub file: PathBuf,
    pub line_col: Option<(usize, usize)>,
    pub element: Option<String>,
}

impl Location {
    #[must_use]
    pub fn file(file: impl Into<PathBuf>) -> Self {
        Self { file: file.into(), line_col: None, element: None }
    }

    #[must_use]
    pub fn at(mut self, line: usize, col: usize) -> Self {
        self.line_col = Some((line, col));
        self
    }

    #[must_use]
    pub fn element(mut self, element: impl Into<String>) -> Self {
        self.element = Some(element.into());
        self
    }
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((l, c)) = self.line_col {
            write!(f, ":{l}:{c}")?;
        }
        if let Some(e) = &self.element {
            write!(f, ": {e}")?;
        }
        Ok(())
    }
}

/// Something the compiler noticed and either repaired or could ignore safely.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Warning {
    pub location: Location,
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: warning: {}", self.location, self.message)
    }
}
