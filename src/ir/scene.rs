//! Static attributes of objects (from a scene file), read by constraint filters at compile time.

use super::ObjId;
use std::collections::BTreeMap;

/// An attribute's value.
#[derive(Debug, Clone, PartialEq)]
pub enum AttrValue {
    Str(String),
    Num(f64),
    Bool(bool),
    List(Vec<AttrValue>),
}

impl AttrValue {
    pub fn kind(&self) -> &'static str {
        match self {
            AttrValue::Str(_) => "a string",
            AttrValue::Num(_) => "a number",
            AttrValue::Bool(_) => "a boolean",
            AttrValue::List(_) => "a list",
        }
    }
    /// The value as the DSL writes it.
    pub fn show(&self) -> String {
        match self {
            AttrValue::Str(s) if super::spec::is_plain_name(s) => s.clone(),
            AttrValue::Str(s) => format!("{s:?}"),
            AttrValue::Num(x) => super::fmt_number(*x),
            AttrValue::Bool(b) => b.to_string(),
            AttrValue::List(xs) => format!(
                "[{}]",
                xs.iter()
                    .map(AttrValue::show)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// The attributes of each object, by object id then attribute name.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    pub attrs: BTreeMap<ObjId, BTreeMap<String, AttrValue>>,
}

impl Scene {
    pub fn get(&self, o: ObjId, attr: &str) -> Option<&AttrValue> {
        self.attrs.get(&o).and_then(|m| m.get(attr))
    }
    /// Every attribute name, sorted.
    pub fn attribute_names(&self) -> Vec<&str> {
        let mut v: Vec<&str> = self
            .attrs
            .values()
            .flat_map(|m| m.keys().map(String::as_str))
            .collect();
        v.sort();
        v.dedup();
        v
    }
    /// The values an attribute takes over all objects (list members counted one by one), sorted.
    pub fn values_of(&self, attr: &str) -> Vec<&AttrValue> {
        let mut v: Vec<&AttrValue> = Vec::new();
        for m in self.attrs.values() {
            match m.get(attr) {
                Some(AttrValue::List(xs)) => v.extend(xs.iter()),
                Some(x) => v.push(x),
                None => {}
            }
        }
        v.sort_by_key(|a| a.show());
        v.dedup();
        v
    }
}
