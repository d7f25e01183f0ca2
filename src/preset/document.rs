//! The TOML document under a scene description: where each key is (for messages with line
//! and column), command-line values merged in as a partial preset, and serde's messages
//! put in the preset's words.

use std::ops::Range;

use toml_edit::{DocumentMut, Item, Key, TableLike, Value};

/// A value for one key given on the command line (`--fov 40`, `--set render.albedo=0.8`).
/// Overrides are a partial preset: they are merged into the document before the one
/// validation, so a value from the command line gets the same check and message as the
/// same key in a file.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// The dotted key: `camera.fov_deg`, `light[0].intensity`, `model.steam.exponent`.
    pub key: String,
    /// The value as TOML: `40.0`, `[1.0, 2.0, 3.0]`, `"point"`.
    pub value: String,
    /// What the user typed, for messages: `--fov 40`.
    pub flag: String,
    /// Where it was typed, for messages: `command line`, or a caller such as the Python
    /// package's `set`.
    pub source: String,
    /// Keys this one replaces: `grid.resolution` removes `grid.voxel_size`.
    pub removes: Vec<String>,
}

impl Override {
    /// `key = value` (TOML), typed as `flag`.
    pub fn new(key: &str, value: impl Into<String>, flag: impl Into<String>) -> Self {
        Self {
            key: key.to_string(),
            value: value.into(),
            flag: flag.into(),
            source: "command line".into(),
            removes: Vec::new(),
        }
    }

    /// The same value given by a program rather than the command line: `source` names
    /// where (`gasvdb.bake(set=…)`), and the message shows `key = value`.
    pub fn from_caller(key: &str, value: impl Into<String>, source: &str) -> Self {
        let value = value.into();
        Self {
            flag: format!("{key} = {value}"),
            source: source.to_string(),
            ..Self::new(key, value, "")
        }
    }

    /// Takes `key` (a value or a whole table, such as `shape`) out of the preset, setting
    /// nothing: a program's way of saying a section is not there.
    pub fn removal(key: &str, source: &str) -> Self {
        Self {
            flag: format!("{key} removed"),
            source: source.to_string(),
            ..Self::new(key, "", "")
        }
        .removing(key)
    }

    /// The same, also removing `key` from the preset.
    pub fn removing(mut self, key: &str) -> Self {
        self.removes.push(key.to_string());
        self
    }

    /// `KEY=VALUE` as given to `--set`: the value is TOML (`4`, `[1, 2, 3]`, `"sun"`), or
    /// else taken as a string (`light[0].type=point`).
    pub fn parse_set(s: &str) -> Result<Override, String> {
        let (key, value) = s.split_once('=').ok_or_else(|| {
            format!("expected KEY=VALUE (such as render.albedo=0.8), found `{s}`")
        })?;
        let (key, value) = (key.trim(), value.trim());
        if key.is_empty() || parse_path(key).is_err() {
            return Err(format!(
                "expected a dotted key such as camera.fov_deg or light[0].intensity, found `{key}`"
            ));
        }
        let value = if value.parse::<Value>().is_ok() {
            value.to_string()
        } else {
            Value::from(value).to_string()
        };
        Ok(Override::new(key, value, format!("--set {s}")))
    }

    /// True when the error key `key` is this override's key, inside it, or holds it.
    pub fn covers(&self, key: &str) -> bool {
        let inside = |outer: &str, inner: &str| {
            inner == outer
                || inner
                    .strip_prefix(outer)
                    .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
        };
        inside(&self.key, key) || inside(key, &self.key) || self.removes.iter().any(|r| r == key)
    }
}

/// One segment of a dotted key: a name and an optional array index.
struct Segment<'a> {
    name: &'a str,
    index: Option<usize>,
}

fn parse_path(key: &str) -> Result<Vec<Segment<'_>>, String> {
    key.split('.')
        .map(|part| {
            let (name, index) = match part.split_once('[') {
                Some((name, rest)) => {
                    let i = rest
                        .strip_suffix(']')
                        .and_then(|i| i.parse::<usize>().ok())
                        .ok_or_else(|| {
                            format!("expected NAME[INDEX] in `{key}`, found `{part}`")
                        })?;
                    (name, Some(i))
                }
                None => (part, None),
            };
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err(format!(
                    "expected a key of letters, digits and _ in `{key}`, found `{part}`"
                ));
            }
            Ok(Segment { name, index })
        })
        .collect()
}

/// The document `source` with `overrides` applied in order; on failure the override and why.
pub(super) fn merge(
    source: &str,
    overrides: &[Override],
) -> Result<String, (Box<Override>, String)> {
    let mut doc: DocumentMut = source.parse().map_err(|e: toml_edit::TomlError| {
        (Box::new(overrides[0].clone()), e.message().to_string())
    })?;
    for o in overrides {
        for r in &o.removes {
            let path = parse_path(r).map_err(|e| (Box::new(o.clone()), e))?;
            if !remove(doc.as_table_mut(), &path) && o.value.is_empty() && !known_key(r) {
                // A removal of what no preset has is a misspelt key, not a no-op.
                return Err((
                    Box::new(o.clone()),
                    format!("`{r}` is no preset key or section, so there is nothing to take out"),
                ));
            }
        }
        if o.value.is_empty() {
            // A removal sets nothing.
            continue;
        }
        let value: Value = o.value.parse().map_err(|_| {
            (
                Box::new(o.clone()),
                format!("`{}` is not a TOML value", o.value),
            )
        })?;
        let path = parse_path(&o.key).map_err(|e| (Box::new(o.clone()), e))?;
        set(doc.as_table_mut(), &path, value).map_err(|e| (Box::new(o.clone()), e))?;
    }
    Ok(doc.to_string())
}

/// Removes `path` from `table` (a key, a section, or one element of an array or array of
/// tables, `light[1]`); whether there was something to remove.
fn remove(table: &mut dyn TableLike, path: &[Segment<'_>]) -> bool {
    match path {
        [] => false,
        [last] if last.index.is_none() => table.remove(last.name).is_some(),
        [last] => {
            let i = last.index.unwrap_or(0);
            match table.get_mut(last.name) {
                Some(Item::ArrayOfTables(a)) if i < a.len() => {
                    a.remove(i);
                    true
                }
                Some(Item::Value(Value::Array(a))) if i < a.len() => {
                    a.remove(i);
                    true
                }
                _ => false,
            }
        }
        [first, rest @ ..] => match table.get_mut(first.name) {
            Some(child) => child_table(child, first.index).is_some_and(|t| remove(t, rest)),
            None => false,
        },
    }
}

/// Whether `key` (indices left out) names a preset key or a section of them.
fn known_key(key: &str) -> bool {
    let plain = without_indices(key);
    let plain = plain.as_str();
    super::keys::schema().iter().any(|k| {
        let k = k.key.replace("[]", "");
        k == plain || k.starts_with(&format!("{plain}."))
    }) || crate::vdf::ModelSpec::sections()
        .iter()
        .any(|(n, _, _)| plain == "model" || plain == format!("model.{n}"))
}

/// The table inside `item` (at `index` of an array of tables or inline tables).
fn child_table(item: &mut Item, index: Option<usize>) -> Option<&mut dyn TableLike> {
    match (item, index) {
        (Item::ArrayOfTables(a), Some(i)) => a.get_mut(i).map(|t| t as &mut dyn TableLike),
        (Item::Value(Value::Array(a)), Some(i)) => match a.get_mut(i) {
            Some(Value::InlineTable(t)) => Some(t as &mut dyn TableLike),
            _ => None,
        },
        (item, None) => item.as_table_like_mut(),
        _ => None,
    }
}

fn set(table: &mut dyn TableLike, path: &[Segment<'_>], value: Value) -> Result<(), String> {
    let Some((first, rest)) = path.split_first() else {
        return Ok(());
    };
    if rest.is_empty() {
        match first.index {
            None => {
                table.insert(first.name, Item::Value(value));
                return Ok(());
            }
            Some(i) => {
                if let Some(Item::Value(Value::Array(a))) = table.get_mut(first.name)
                    && i < a.len()
                {
                    a.replace(i, value);
                    return Ok(());
                }
                return Err(format!("`{}` has no element {i}", first.name));
            }
        }
    }
    if table.get(first.name).is_none() {
        if first.index.is_some() {
            return Err(format!("the preset has no `{}` to index", first.name));
        }
        let mut t = toml_edit::Table::new();
        t.set_implicit(true);
        table.insert(first.name, Item::Table(t));
    }
    let count = match table.get(first.name) {
        Some(Item::ArrayOfTables(a)) => a.len(),
        Some(Item::Value(Value::Array(a))) => a.len(),
        _ => 0,
    };
    let child = table
        .get_mut(first.name)
        .and_then(|item| child_table(item, first.index))
        .ok_or_else(|| match first.index {
            Some(i) => format!("`{}` has {count} entries, so no [{i}]", first.name),
            None => format!("`{}` is a value, not a table", first.name),
        })?;
    set(child, rest, value)
}

/// The model sections a preset may hold, as a list for messages (`basic_gas, …, flame`).
fn model_list(or: &str) -> String {
    let names: Vec<String> = crate::vdf::ModelSpec::sections()
        .iter()
        .map(|(n, _, _)| format!("[model.{n}]"))
        .collect();
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} {or} {last}", rest.join(", ")),
        _ => names.join(""),
    }
}

/// The choices of the preset key `key` (`color.index`, `light[0].type`), if it has some.
fn choices_of(key: &str) -> Option<Vec<&'static str>> {
    let plain = without_indices(key);
    super::keys::schema()
        .into_iter()
        .find(|k| k.key.replace("[]", "") == plain)
        .and_then(|k| k.choices)
}

/// `key` without its array indices (`light[2].type` → `light.type`).
fn without_indices(key: &str) -> String {
    let mut out = String::with_capacity(key.len());
    let mut depth = 0;
    for c in key.chars() {
        match c {
            '[' => depth += 1,
            ']' => depth -= 1,
            _ if depth == 0 => out.push(c),
            _ => {}
        }
    }
    out.trim().to_string()
}

/// serde's message for `key` (when known) put in the preset's words: no Rust types, the
/// allowed values named.
pub(super) fn plain(message: &str, key: Option<&str>) -> String {
    let m = message.trim();
    if m.starts_with("wanted exactly 1 element") {
        return format!(
            "expected exactly one model table, {}; found {}",
            model_list("or"),
            if m.contains("more than 1") {
                "several"
            } else {
                "none"
            }
        );
    }
    if m.starts_with("wanted string or table") {
        if let Some(choices) = key.and_then(choices_of) {
            return format!("expected one of {}", choices.join(", "));
        }
        if key.is_none_or(|k| k == "model" || k.starts_with("model.")) {
            return format!("expected a model table, one of {}", model_list("or"));
        }
        return "expected a word (a quoted string)".into();
    }
    // `invalid type: map, expected f32` → `expected a number, found a table`.
    if let Some(rest) = m.strip_prefix("invalid type: ")
        && let Some((found, wanted)) = rest.split_once(", expected ")
    {
        return format!(
            "expected {}, found {}",
            type_words(wanted),
            type_words(found)
        );
    }
    if let Some(rest) = m.strip_prefix("invalid value: ")
        && let Some((found, wanted)) = rest.split_once(", expected ")
    {
        return format!(
            "expected {}, found {}",
            type_words(wanted),
            type_words(found)
        );
    }
    m.to_string()
}

/// A serde type description in the preset's words.
fn type_words(s: &str) -> String {
    let s = s.trim();
    let word = match s {
        "f32" | "f64" | "floating point" => "a number",
        "u8" | "u16" | "u32" | "u64" | "usize" => "a whole number >= 0",
        "i8" | "i16" | "i32" | "i64" | "isize" => "a whole number",
        "map" => "a table",
        "sequence" => "an array",
        "a boolean" | "boolean" | "bool" => "true or false",
        _ if s.starts_with("struct ") => "a table",
        _ if s.starts_with("an array of length") => {
            return s.replace("an array of length", "an array of");
        }
        _ => return s.replace("a sequence", "an array"),
    };
    word.to_string()
}

/// One key of the document, flattened: dotted path, spans, and its value if a float.
#[derive(Debug)]
pub(super) struct Entry {
    pub(super) path: String,
    pub(super) key_span: Option<Range<usize>>,
    pub(super) value_span: Option<Range<usize>>,
    pub(super) float: Option<f64>,
}

/// Every key and array element of the document, depth first.
pub(super) fn entries<S>(document: &toml_edit::Document<S>) -> Vec<Entry> {
    let mut out = Vec::new();
    walk_item(document.as_item(), "", None, &mut out);
    out
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn walk_item(item: &Item, path: &str, key: Option<&Key>, out: &mut Vec<Entry>) {
    if !path.is_empty() {
        out.push(Entry {
            path: path.to_string(),
            key_span: key.and_then(|k| k.span()),
            value_span: item.span(),
            float: item.as_float(),
        });
    }
    match item {
        Item::Table(t) => {
            for (k, v) in t.iter() {
                walk_item(v, &join(path, k), t.key(k), out);
            }
        }
        Item::ArrayOfTables(a) => {
            for (i, t) in a.iter().enumerate() {
                let p = format!("{path}[{i}]");
                out.push(Entry {
                    path: p.clone(),
                    key_span: None,
                    value_span: t.span(),
                    float: None,
                });
                for (k, v) in t.iter() {
                    walk_item(v, &join(&p, k), t.key(k), out);
                }
            }
        }
        Item::Value(v) => walk_value_children(v, path, out),
        Item::None => {}
    }
}

fn walk_value_children(value: &Value, path: &str, out: &mut Vec<Entry>) {
    match value {
        Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                let p = format!("{path}[{i}]");
                out.push(Entry {
                    path: p.clone(),
                    key_span: None,
                    value_span: v.span(),
                    float: v.as_float(),
                });
                walk_value_children(v, &p, out);
            }
        }
        Value::InlineTable(t) => {
            for (k, v) in t.iter() {
                let p = join(path, k);
                out.push(Entry {
                    path: p.clone(),
                    key_span: t.key(k).and_then(|k| k.span()),
                    value_span: v.span(),
                    float: v.as_float(),
                });
                walk_value_children(v, &p, out);
            }
        }
        _ => {}
    }
}

/// The innermost key whose key or value covers byte `offset`.
pub(super) fn key_at(entries: &[Entry], offset: usize) -> Option<String> {
    entries
        .iter()
        .filter_map(|e| {
            let start = e.key_span.as_ref().or(e.value_span.as_ref())?.start;
            let end = e.value_span.as_ref().or(e.key_span.as_ref())?.end;
            (start <= offset && offset < end.max(start + 1)).then_some((end - start, &e.path))
        })
        .min_by_key(|(len, _)| *len)
        .map(|(_, p)| p.clone())
}

/// 1-based line and column (in characters) of a byte offset.
pub(super) fn line_column(source: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(source.len());
    let before = source.get(..offset).unwrap_or(source);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}
