//! Parameter tables: a key described once by its type, range, unit and doc, as Mitsuba's
//! plugins describe their parameters. Each model (`src/vdf/`) and each preset section
//! (`src/preset/keys.rs`) has one table; the validation checks every key's own range from
//! it ([`check`]) and the schema lists it ([`describe`]), so a range cannot differ between
//! what is checked and what an interface (the Python package, the Blender extension)
//! offers.

use serde::Serialize;

/// The type of a key's value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Type {
    /// A number.
    Float,
    /// A whole number.
    Int,
    /// `true` or `false`.
    Bool,
    /// Text.
    Text,
    /// One of these words.
    Choice(&'static [&'static str]),
    /// Two numbers.
    Vec2,
    /// Three numbers (a point, a direction, a scale per axis).
    Vec3,
    /// Three numbers that are a colour or an intensity (linear RGB).
    Color,
    /// Two whole numbers: a first and a last frame.
    FramePair,
    /// A list of Henyey-Greenstein lobes `{ weight, g }`.
    Lobes,
    /// A list of points `[[x, y, z], …]` (a path).
    Points,
}

impl Type {
    /// The type's name in the schema.
    pub fn name(self) -> &'static str {
        match self {
            Type::Float => "float",
            Type::Int => "int",
            Type::Bool => "bool",
            Type::Text => "text",
            Type::Choice(_) => "choice",
            Type::Vec2 => "vec2",
            Type::Vec3 => "vec3",
            Type::Color => "color",
            Type::FramePair => "frames",
            Type::Lobes => "lobes",
            Type::Points => "points",
        }
    }
}

/// The range of a number (of each component of a vector).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// Any finite number.
    Finite,
    /// `x >= lo`.
    AtLeast(f64),
    /// `x > lo`.
    Above(f64),
    /// `lo <= x <= hi`.
    Between(f64, f64),
    /// `lo < x < hi`.
    Open(f64, f64),
    /// `lo <= x < hi`.
    BelowFrom(f64, f64),
    /// `lo < x <= hi`.
    AboveTo(f64, f64),
    /// `|x| <= m`.
    Within(f64),
    /// `x != 0`.
    NonZero,
}

impl Range {
    /// Whether `x` lies in the range (never for NaN or ±∞).
    pub fn holds(self, x: f64) -> bool {
        x.is_finite()
            && match self {
                Range::Finite => true,
                Range::AtLeast(lo) => x >= lo,
                Range::Above(lo) => x > lo,
                Range::Between(lo, hi) => (lo..=hi).contains(&x),
                Range::Open(lo, hi) => x > lo && x < hi,
                Range::BelowFrom(lo, hi) => x >= lo && x < hi,
                Range::AboveTo(lo, hi) => x > lo && x <= hi,
                Range::Within(m) => x.abs() <= m,
                Range::NonZero => x != 0.0,
            }
    }

    /// The smallest and largest values, and whether each bound is itself excluded.
    pub fn bounds(self) -> (Option<f64>, Option<f64>, bool, bool) {
        match self {
            Range::Finite | Range::NonZero => (None, None, false, false),
            Range::AtLeast(lo) => (Some(lo), None, false, false),
            Range::Above(lo) => (Some(lo), None, true, false),
            Range::Between(lo, hi) => (Some(lo), Some(hi), false, false),
            Range::Open(lo, hi) => (Some(lo), Some(hi), true, true),
            Range::BelowFrom(lo, hi) => (Some(lo), Some(hi), false, true),
            Range::AboveTo(lo, hi) => (Some(lo), Some(hi), true, false),
            Range::Within(m) => (Some(-m), Some(m), false, false),
        }
    }

    /// The range in words, for `name`: `a finite number > 0`, `0 to 1`, `0 < fov_deg < 180`.
    pub fn describe(self, name: &str) -> String {
        let n = |x: f64| show(x);
        match self {
            Range::Finite => "a finite number".into(),
            Range::AtLeast(lo) => format!("a finite number >= {}", n(lo)),
            Range::Above(lo) => format!("a finite number > {}", n(lo)),
            Range::Between(lo, hi) => format!("{} to {}", n(lo), n(hi)),
            Range::Open(lo, hi) => format!("{} < {name} < {}", n(lo), n(hi)),
            Range::BelowFrom(lo, hi) => format!("{} <= {name} < {}", n(lo), n(hi)),
            Range::AboveTo(lo, hi) => format!("{} < {name} <= {}", n(lo), n(hi)),
            Range::Within(m) => format!("a value within ±{}", n(m)),
            Range::NonZero => "a non-zero number".into(),
        }
    }
}

/// A number as people read it: plain when moderate, in exponent form when huge or tiny.
pub(crate) fn show(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-4..1e5).contains(&a) {
        format!("{:e}", x as f32)
    } else {
        format!("{}", x as f32)
    }
}

/// One key of a section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Key {
    /// The key's name in its table.
    pub name: &'static str,
    /// What its value is.
    pub ty: Type,
    /// The range of each number.
    pub range: Range,
    /// The unit of its numbers, in words (`world units`, `degrees`), or empty.
    pub unit: &'static str,
    /// What it means.
    pub doc: &'static str,
    /// May be absent (it then has no default, or a default derived from other keys).
    pub optional: bool,
    /// The useful range of each number, `(low, high)`, inside [`Key::range`]: what a
    /// slider spans (Blender's soft limits); a value beyond it is allowed. `None`: derived
    /// from the default ([`Key::soft_range`]).
    pub soft: Option<(f64, f64)>,
}

impl Key {
    /// The key with the useful range `low..=high` ([`Key::soft`]).
    pub(crate) const fn soft(self, low: f64, high: f64) -> Key {
        Key {
            soft: Some((low, high)),
            ..self
        }
    }

    /// The useful range of the key's numbers: the one given ([`Key::soft`]), else, for a
    /// number with a default, from its hard range's low end (or 0) to four times the
    /// default's size (at least 1), clipped to the hard range; `None` for other keys.
    pub fn soft_range(&self, default: Option<&toml::Value>) -> Option<(f64, f64)> {
        if let Some(s) = self.soft {
            return Some(s);
        }
        match self.ty {
            Type::Float | Type::Int | Type::Vec2 | Type::Vec3 => {}
            // A colour's useful range is a reflectance's (brighter is allowed).
            Type::Color => return Some((0.0, 1.0)),
            _ => return None,
        }
        let size = |v: &toml::Value| match v {
            toml::Value::Float(x) => Some(x.abs()),
            toml::Value::Integer(i) => Some((*i as f64).abs()),
            toml::Value::Array(a) => a
                .iter()
                .filter_map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
                .map(f64::abs)
                .reduce(f64::max),
            _ => None,
        };
        let d = default.and_then(size)?;
        let (min, max, _, _) = self.range.bounds();
        // An angle's useful range is a half turn either way; another number's four times
        // its default (at least 1), both ways unless it cannot be negative.
        let reach = if self.unit == "degrees" {
            180.0
        } else {
            (4.0 * d).max(1.0)
        };
        let low = match min {
            Some(m) if m >= 0.0 => m,
            Some(m) => m.max(-reach),
            None => -reach,
        };
        let high = max.map_or(reach, |m| m.min(reach));
        (high > low).then_some((low, high))
    }
}

/// A key that must be there or has a default.
pub(crate) const fn key(
    name: &'static str,
    ty: Type,
    range: Range,
    unit: &'static str,
    doc: &'static str,
) -> Key {
    Key {
        name,
        ty,
        range,
        unit,
        doc,
        optional: false,
        soft: None,
    }
}

/// A key that may be left out.
pub(crate) const fn optional(
    name: &'static str,
    ty: Type,
    range: Range,
    unit: &'static str,
    doc: &'static str,
) -> Key {
    Key {
        optional: true,
        ..key(name, ty, range, unit, doc)
    }
}

/// The `mesh_digest` key of every section that takes a mesh (`[shape]`, `[vessel]`,
/// `[[flow.obstacle]]`): the mesh's digest, stored in place of its file or arrays.
pub(crate) const MESH_DIGEST: Key = optional(
    "mesh_digest",
    Type::Text,
    Range::Finite,
    "",
    "mesh: the digest of its vertices and triangles (16 hex digits), stored in place of the file or arrays it was given as; given with `mesh`, the file must have it",
);

/// Checks the keys of one section's table `value` (a section serialised to TOML) against
/// `keys`: each number in its range. On failure the dotted key (under `prefix`) and what
/// was expected. Keys the table lacks are left to serde (missing required ones) or are
/// optional.
pub(crate) fn check(
    prefix: &str,
    value: &toml::Value,
    keys: &[Key],
) -> Result<(), (String, String)> {
    let Some(table) = value.as_table() else {
        return Ok(());
    };
    for k in keys {
        let Some(v) = table.get(k.name) else {
            continue;
        };
        let path = if prefix.is_empty() {
            k.name.to_string()
        } else {
            format!("{prefix}.{}", k.name)
        };
        check_value(&path, k, v)?;
    }
    Ok(())
}

/// Checks one value of `k` at `path`.
fn check_value(path: &str, k: &Key, v: &toml::Value) -> Result<(), (String, String)> {
    // The unit in brackets after the range: "a non-zero number (noise units per world
    // unit)", not "a non-zero number noise units per world unit".
    let unit = if k.unit.is_empty() {
        String::new()
    } else {
        format!(" ({})", k.unit)
    };
    let number = |path: &str, x: f64| -> Result<(), (String, String)> {
        if k.range.holds(x) {
            Ok(())
        } else {
            Err((
                path.to_string(),
                format!(
                    "expected {}{unit}, found {}",
                    k.range.describe(k.name),
                    show(x)
                ),
            ))
        }
    };
    let as_f64 = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    match k.ty {
        Type::Float | Type::Int => match as_f64(v) {
            Some(x) => number(path, x),
            None => Ok(()),
        },
        Type::Vec2 | Type::Vec3 | Type::Color | Type::FramePair => {
            for (i, c) in v.as_array().into_iter().flatten().enumerate() {
                if let Some(x) = as_f64(c) {
                    number(&format!("{path}[{i}]"), x)?;
                }
            }
            Ok(())
        }
        Type::Points => {
            for (i, p) in v.as_array().into_iter().flatten().enumerate() {
                for (j, c) in p.as_array().into_iter().flatten().enumerate() {
                    if let Some(x) = as_f64(c) {
                        number(&format!("{path}[{i}][{j}]"), x)?;
                    }
                }
            }
            Ok(())
        }
        Type::Lobes | Type::Bool | Type::Text | Type::Choice(_) => Ok(()),
    }
}

/// One key as the schema lists it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct KeyInfo {
    /// The dotted key (`model.smoke_column.density_scale`, `light[].intensity`).
    pub key: String,
    /// The section it belongs to (`model.smoke_column`, `object`, `light[]`).
    pub section: String,
    /// The key's own name.
    pub name: String,
    /// `float`, `int`, `bool`, `text`, `choice`, `vec2`, `vec3`, `color`, `frames`, `lobes`, `points`.
    #[serde(rename = "type")]
    pub ty: &'static str,
    /// The words of a `choice`.
    pub choices: Option<Vec<&'static str>>,
    /// The default, when it has one.
    pub default: Option<toml::Value>,
    /// Smallest value of each number.
    pub min: Option<f64>,
    /// Largest value of each number.
    pub max: Option<f64>,
    /// `min` itself is excluded.
    pub min_exclusive: bool,
    /// `max` itself is excluded.
    pub max_exclusive: bool,
    /// The range in words.
    pub range: String,
    /// The unit of its numbers.
    pub unit: &'static str,
    /// What it means.
    pub doc: &'static str,
    /// May be left out.
    pub optional: bool,
    /// The low end of its useful range (a slider's; [`Key::soft_range`]).
    pub soft_min: Option<f64>,
    /// The high end of its useful range.
    pub soft_max: Option<f64>,
}

/// `value` with each float that is a 32-bit number written as its shortest decimal (a
/// preset's `0.93` serialised through `f32` reads 0.9300000071525574 otherwise).
pub fn tidy_floats(value: &mut toml::Value) {
    match value {
        toml::Value::Float(x) if (*x as f32) as f64 == *x => {
            *x = format!("{}", *x as f32).parse().unwrap_or(*x);
        }
        toml::Value::Array(a) => a.iter_mut().for_each(tidy_floats),
        toml::Value::Table(t) => t.iter_mut().for_each(|(_, v)| tidy_floats(v)),
        _ => {}
    }
}

/// The keys of `keys` under `section`, with the defaults of `defaults` (the section's
/// `Default` serialised to TOML, where it has one).
pub(crate) fn describe(
    section: &str,
    keys: &[Key],
    defaults: Option<&toml::Value>,
) -> Vec<KeyInfo> {
    keys.iter()
        .map(|k| {
            let (min, max, min_exclusive, max_exclusive) = k.range.bounds();
            let numeric = !matches!(k.ty, Type::Bool | Type::Text | Type::Choice(_));
            let default = defaults
                .and_then(|d| d.as_table())
                .and_then(|t| t.get(k.name));
            let soft = k.soft_range(default);
            KeyInfo {
                key: format!("{section}.{}", k.name),
                section: section.to_string(),
                name: k.name.to_string(),
                ty: k.ty.name(),
                choices: match k.ty {
                    Type::Choice(c) => Some(c.to_vec()),
                    _ => None,
                },
                default: defaults
                    .and_then(|d| d.as_table())
                    .and_then(|t| t.get(k.name))
                    .cloned()
                    .map(|mut v| {
                        tidy_floats(&mut v);
                        v
                    }),
                min: min.filter(|_| numeric),
                max: max.filter(|_| numeric),
                min_exclusive,
                max_exclusive,
                range: if numeric {
                    k.range.describe(k.name)
                } else {
                    String::new()
                },
                unit: k.unit,
                doc: k.doc,
                optional: k.optional,
                soft_min: soft.map(|s| s.0),
                soft_max: soft.map(|s| s.1),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Useful ranges: the one given, else four times the default (at least 1) on each side
    /// the hard range allows, a half turn for angles, reflectances for colours, none for
    /// words; inside the hard range always.
    #[test]
    fn soft_ranges_are_given_or_derived_inside_the_hard_ones() {
        let f = |x: f64| toml::Value::Float(x);
        let k = key("a", Type::Float, Range::AtLeast(0.0), "", "");
        assert_eq!(k.soft_range(Some(&f(0.5))), Some((0.0, 2.0)));
        assert_eq!(k.soft_range(Some(&f(0.01))), Some((0.0, 1.0)));
        assert_eq!(k.soft_range(None), None);
        assert_eq!(k.soft(0.5, 3.0).soft_range(Some(&f(9.0))), Some((0.5, 3.0)));
        let signed = key("b", Type::Vec3, Range::Finite, "world units", "");
        let v = toml::Value::Array(vec![f(0.0), f(-2.0), f(1.0)]);
        assert_eq!(signed.soft_range(Some(&v)), Some((-8.0, 8.0)));
        let clipped = key("c", Type::Float, Range::Between(-0.5, 0.45), "", "");
        assert_eq!(clipped.soft_range(Some(&f(0.4))), Some((-0.5, 0.45)));
        let angle = key("d", Type::Float, Range::Finite, "degrees", "");
        assert_eq!(angle.soft_range(Some(&f(45.0))), Some((-180.0, 180.0)));
        let colour = key("e", Type::Color, Range::Finite, "", "");
        assert_eq!(colour.soft_range(Some(&v)), Some((0.0, 1.0)));
        let word = key("f", Type::Text, Range::Finite, "", "");
        assert_eq!(
            word.soft_range(Some(&toml::Value::String("x".into()))),
            None
        );
        for info in crate::preset::schema() {
            if let (Some(lo), Some(hi)) = (info.soft_min, info.soft_max) {
                assert!(lo < hi, "{}", info.key);
                assert!(info.min.is_none_or(|m| m <= lo), "{}", info.key);
                assert!(info.max.is_none_or(|m| hi <= m), "{}", info.key);
            }
        }
    }

    #[test]
    fn ranges_hold_and_read() {
        assert!(Range::Open(0.0, 180.0).holds(90.0));
        assert!(!Range::Open(0.0, 180.0).holds(180.0));
        assert!(!Range::Above(0.0).holds(f64::NAN));
        assert_eq!(
            Range::Open(0.0, 180.0).describe("fov_deg"),
            "0 < fov_deg < 180"
        );
        assert_eq!(Range::Above(0.0).describe("x"), "a finite number > 0");
        assert_eq!(Range::Between(0.0, 1e6).describe("x"), "0 to 1e6");
    }
}
