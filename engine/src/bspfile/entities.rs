//! The entities lump: Quake's entity text, `{ "key" "value" … }` blocks, as the engines'
//! `ED_ParseEdict` reads it (quoted strings may span lines; `//` comments outside them).

use super::BspError;

/// One entity of the lump, its keys in the file's order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BspEntity {
    pub keys: Vec<(String, String)>,
    /// The line of its `{` in the lump's text (1-based), for messages.
    pub line: usize,
}

impl BspEntity {
    /// The value of `key` (the last one, as the engines keep it), if any.
    #[must_use]
    pub fn get(&self, key: &str) -> Option<&str> {
        self.keys.iter().rev().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
    }

    #[must_use]
    pub fn classname(&self) -> &str {
        self.get("classname").unwrap_or("")
    }
}

/// Parse the entity text; an error names the line.
pub fn parse_entities(text: &str) -> Result<Vec<BspEntity>, BspError> {
    let bad = |line: usize, reason: String| BspError::BadValue { lump: "entities", index: line, reason };
    let mut tokens = Tokens { s: text.as_bytes(), pos: 0, line: 1 };
    let mut out = Vec::new();
    while let Some((tok, line)) = tokens.next() {
        if tok != Token::Open {
            return Err(bad(line, format!("line {line}: expected '{{' to open an entity, found {tok:?}")));
        }
        let mut e = BspEntity { keys: Vec::new(), line };
        loop {
            match tokens.next() {
                Some((Token::Close, _)) => break,
                Some((Token::Word(k), kl)) => match tokens.next() {
                    Some((Token::Word(v), _)) => e.keys.push((k, v)),
                    other => {
                        return Err(bad(
                            kl,
                            format!("line {kl}: key {k:?} has no value (found {:?})", other.map(|t| t.0)),
                        ));
                    }
                },
                Some((t, l)) => return Err(bad(l, format!("line {l}: expected a key or '}}', found {t:?}"))),
                None => return Err(bad(line, format!("line {line}: the entity opened here is not closed"))),
            }
        }
        out.push(e);
    }
    Ok(out)
}

#[derive(Debug, PartialEq, Eq)]
enum Token {
    Open,
    Close,
    Word(String),
}

struct Tokens<'a> {
    s: &'a [u8],
    pos: usize,
    line: usize,
}

impl Tokens<'_> {
    fn next(&mut self) -> Option<(Token, usize)> {
        loop {
            let c = *self.s.get(self.pos)?;
            if c == b'\n' {
                self.line += 1;
            }
            if c.is_ascii_whitespace() || c == 0 {
                self.pos += 1;
            } else if c == b'/' && self.s.get(self.pos + 1) == Some(&b'/') {
                while self.s.get(self.pos).is_some_and(|&c| c != b'\n') {
                    self.pos += 1;
                }
            } else {
                break;
            }
        }
        let line = self.line;
        let c = self.s[self.pos];
        self.pos += 1;
        let tok = match c {
            b'{' => Token::Open,
            b'}' => Token::Close,
            b'"' => {
                let start = self.pos;
                while self.s.get(self.pos).is_some_and(|&c| c != b'"') {
                    if self.s[self.pos] == b'\n' {
                        self.line += 1;
                    }
                    self.pos += 1;
                }
                let w = String::from_utf8_lossy(&self.s[start..self.pos]).into_owned();
                self.pos = (self.pos + 1).min(self.s.len());
                Token::Word(w)
            }
            _ => {
                let start = self.pos - 1;
                while self.s.get(self.pos).is_some_and(|c| !c.is_ascii_whitespace() && !b"{}\"".contains(c)) {
                    self.pos += 1;
                }
                Token::Word(String::from_utf8_lossy(&self.s[start..self.pos]).into_owned())
            }
        };
        Some((tok, line))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entities_parse_with_their_lines() {
        let e =
            parse_entities("{\n\"classname\" \"worldspawn\"\n\"wad\" \"a.wad\"\n}\n{\n\"classname\" \"light\"\n}\n")
                .unwrap();
        assert_eq!(e.len(), 2);
        assert_eq!(e[0].classname(), "worldspawn");
        assert_eq!(e[0].get("wad"), Some("a.wad"));
        assert_eq!((e[1].classname(), e[1].line), ("light", 5));
    }

    #[test]
    fn broken_text_names_its_line() {
        let err = parse_entities("{\n\"classname\" \"worldspawn\"\n\"wad\"\n").unwrap_err().to_string();
        assert!(err.contains("line 3"), "{err}");
        let err = parse_entities("{\n\"classname\" \"worldspawn\"\n").unwrap_err().to_string();
        assert!(err.contains("not closed"), "{err}");
    }
}
