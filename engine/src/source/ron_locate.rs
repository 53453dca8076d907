//! Find where an element of a RON document starts, so that semantic errors found after
//! deserialization (a dangling index in `lines[12]`) can still point at `file:line:col`.
//!
//! This is a structural scan, not a parser: it skips strings, chars and comments, tracks
//! bracket nesting, and records the start of every element of every array that is the value of
//! a top-level field. It never fails; an element it cannot find simply has no position.

use std::collections::BTreeMap;

/// Positions (1-based line, column) of the elements of each top-level array field,
/// plus the position of each top-level field itself.
#[derive(Debug, Default)]
pub struct RonIndex {
    fields: BTreeMap<String, (usize, usize)>,
    elements: BTreeMap<String, Vec<(usize, usize)>>,
}

impl RonIndex {
    #[must_use]
    pub fn field(&self, name: &str) -> Option<(usize, usize)> {
        self.fields.get(name).copied()
    }

    #[must_use]
    pub fn element(&self, field: &str, index: usize) -> Option<(usize, usize)> {
        self.elements.get(field).and_then(|v| v.get(index)).copied()
    }

    #[must_use]
    pub fn scan(text: &str) -> RonIndex {
        let mut s = Scanner { bytes: text.as_bytes(), pos: 0, line: 1, col: 1 };
        let mut index = RonIndex::default();
        // Skip `#![enable(...)]` attributes, comments and an optional struct name to the top-level '('.
        loop {
            s.skip_trivia();
            match s.peek() {
                Some(b'#') => {
                    while let Some(c) = s.bump() {
                        if c == b']' {
                            break;
                        }
                    }
                }
                Some(c) if c.is_ascii_alphabetic() || c == b'_' => {
                    s.ident();
                }
                Some(b'(') => {
                    s.bump();
                    break;
                }
                _ => return index,
            }
        }
        // Top-level fields: `name: value,`
        loop {
            s.skip_trivia();
            let start = (s.line, s.col);
            let name = match s.peek() {
                Some(c) if c.is_ascii_alphabetic() || c == b'_' => s.ident(),
                _ => return index,
            };
            s.skip_trivia();
            if s.peek() != Some(b':') {
                return index;
            }
            s.bump();
            s.skip_trivia();
            index.fields.insert(name.clone(), start);
            if s.peek() == Some(b'[') {
                s.bump();
                let mut elems = Vec::new();
                loop {
                    s.skip_trivia();
                    match s.peek() {
                        Some(b']') => {
                            s.bump();
                            break;
                        }
                        None => break,
                        _ => {}
                    }
                    elems.push((s.line, s.col));
                    s.skip_value();
                    s.skip_trivia();
                    if s.peek() == Some(b',') {
                        s.bump();
                    }
                }
                index.elements.insert(name, elems);
            } else {
                s.skip_value();
            }
            s.skip_trivia();
            if s.peek() == Some(b',') {
                s.bump();
            }
        }
    }
}

struct Scanner<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
    col: usize,
}

impl Scanner<'_> {
    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.pos).copied()
    }

    fn bump(&mut self) -> Option<u8> {
        let c = self.peek()?;
        self.pos += 1;
        if c == b'\n' {
            self.line += 1;
            self.col = 1;
        } else if c & 0xC0 != 0x80 {
            // Count characters, not UTF-8 continuation bytes.
            self.col += 1;
        }
        Some(c)
    }

    fn skip_trivia(&mut self) {
        loop {
            match self.peek() {
                Some(c) if c.is_ascii_whitespace() => {
                    self.bump();
                }
                Some(b'/') if self.bytes.get(self.pos + 1) == Some(&b'/') => {
                    while let Some(c) = self.bump() {
                        if c == b'\n' {
                            break;
                        }
                    }
                }
                Some(b'/') if self.bytes.get(self.pos + 1) == Some(&b'*') => {
                    self.bump();
                    self.bump();
                    let mut depth = 1;
                    while depth > 0 {
                        match self.bump() {
                            None => return,
                            Some(b'*') if self.peek() == Some(b'/') => {
                                self.bump();
                                depth -= 1;
                            }
                            Some(b'/') if self.peek() == Some(b'*') => {
                                self.bump();
                                depth += 1;
                            }
                            _ => {}
                        }
                    }
                }
                _ => return,
            }
        }
    }

    fn ident(&mut self) -> String {
        let start = self.pos;
        while let Some(c) = self.peek() {
            if c.is_ascii_alphanumeric() || c == b'_' {
                self.bump();
            } else {
                break;
            }
        }
        String::from_utf8_lossy(&self.bytes[start..self.pos]).into_owned()
    }

    fn skip_string(&mut self, quote: u8) {
        self.bump();
        while let Some(c) = self.bump() {
            if c == b'\\' {
                self.bump();
            } else if c == quote {
                return;
            }
        }
    }

    /// Skip one value: a bracketed group, a string, or a run of scalar characters.
    fn skip_value(&mut self) {
        let mut depth = 0usize;
        loop {
            self.skip_trivia();
            match self.peek() {
                None => return,
                Some(b'"') => self.skip_string(b'"'),
                Some(b'\'') => self.skip_string(b'\''),
                Some(b'(' | b'[' | b'{') => {
                    depth += 1;
                    self.bump();
                }
                Some(b')' | b']' | b'}') => {
                    if depth == 0 {
                        return;
                    }
                    depth -= 1;
                    self.bump();
                    if depth == 0 {
                        return;
                    }
                }
                Some(b',') if depth == 0 => return,
                Some(_) => {
                    // Scalars, identifiers (including a struct name before its parenthesis).
                    self.bump();
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_array_elements() {
        let text = "// c\nMap2D(\n  version: 1,\n  name: \"a, ]\",\n  lines: [\n    (v1: 0, v2: 1),\n    /* x */ (v1: 1, v2: [2]),\n  ],\n)";
        let idx = RonIndex::scan(text);
        assert_eq!(idx.field("version"), Some((3, 3)));
        assert_eq!(idx.element("lines", 0), Some((6, 5)));
        assert_eq!(idx.element("lines", 1), Some((7, 13)));
        assert_eq!(idx.element("lines", 2), None);
    }
}
