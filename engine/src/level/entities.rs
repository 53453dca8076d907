//! The source's entities, kept in the level (section `ENTS`) as real tools keep a map's entity
//! text: `mapc light` relights a level from its lights without the source, and the engine's
//! movers read the doors' and lifts' keys. A brush map's entities are its own, in order (0 the
//! worldspawn); a Doom map's are its things (`doom_thing`), the lines with a special
//! (`doom_line`) and the tagged or special sectors (`doom_sector`), with the keys a game needs
//! to run them; a native 2D map's are its things (`thing`).

use std::collections::BTreeMap;

use glam::DVec3;

use crate::diag::Location;

/// An entity: its class, origin (for point entities), angle and every key/value as written
/// (`classname` and `origin` among them), and where the source defines it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Entity {
    pub classname: String,
    pub origin: Option<DVec3>,
    pub angle: f64,
    pub keys: BTreeMap<String, String>,
    pub location: Location,
}

impl Entity {
    /// An entity of class `classname` with `keys` (the class among them), at `location`.
    #[must_use]
    pub fn with_keys(classname: &str, keys: impl IntoIterator<Item = (String, String)>, location: Location) -> Self {
        let mut keys: BTreeMap<String, String> = keys.into_iter().collect();
        keys.insert("classname".into(), classname.into());
        Entity { classname: classname.into(), origin: None, angle: 0.0, keys, location }
    }

    /// The value of key `key`, if the entity has it.
    #[must_use]
    pub fn key(&self, key: &str) -> Option<&str> {
        self.keys.get(key).map(String::as_str)
    }
}

/// Classes and how many entities each has, for statistics (`mapc info`).
#[must_use]
pub fn classes(entities: &[Entity]) -> BTreeMap<String, usize> {
    let mut out = BTreeMap::new();
    for e in entities {
        *out.entry(e.classname.clone()).or_insert(0) += 1;
    }
    out
}
