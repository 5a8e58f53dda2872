//! Typed effect parameters: what a scene may write under `[[effects]]`, how each value is
//! checked, and where it goes. Int, bool and enum parameters choose code: they become
//! `#define`s of the variant (so two scenes differing only there compile two variants).
//! Float, vec3 and colour parameters are uniforms: packed by `pack_std140` into the effect's
//! member of the `EffectParams` block, whose GLSL declaration `glsl_struct` writes from the
//! same list, so no offset is written by hand twice. Paths name files relative to the scene
//! and feed an effect's texture builders; they never reach the shader.

use super::error::{Hint, Number, ValueError};
use std::path::PathBuf;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamKind {
    Float {
        default: f64,
        min: f64,
        max: f64,
    },
    Int {
        default: i64,
        min: i64,
        max: i64,
    },
    Bool {
        default: bool,
    },
    /// Three numbers, each in [min, max] (a direction, an offset).
    Vec3 {
        default: [f64; 3],
        min: f64,
        max: f64,
    },
    /// An RGB colour in [0, 1].
    Color {
        default: [f64; 3],
    },
    Enum {
        default: &'static str,
        options: &'static [&'static str],
    },
    /// A file relative to the scene, with one of these extensions (lower case, no dot).
    Path {
        extensions: &'static [&'static str],
    },
}

pub struct ParamDef {
    pub name: &'static str,
    pub kind: ParamKind,
    pub doc: &'static str,
}

impl ParamDef {
    /// Whether the value selects code (a `#define`) rather than a uniform.
    pub fn compile_time(&self) -> bool {
        matches!(self.kind, ParamKind::Int { .. } | ParamKind::Bool { .. } | ParamKind::Enum { .. })
    }

    /// Whether the value names user GLSL compiled into the variant (a path to a `.glsl`
    /// file, src/scene/effects/user_glsl.rs).
    pub fn is_source(&self) -> bool {
        matches!(self.kind, ParamKind::Path { extensions: ["glsl"] })
    }

    pub fn uniform(&self) -> bool {
        matches!(self.kind, ParamKind::Float { .. } | ParamKind::Vec3 { .. } | ParamKind::Color { .. })
    }

    pub fn default_value(&self) -> Value {
        match self.kind {
            ParamKind::Float { default, .. } => Value::Float(default),
            ParamKind::Int { default, .. } => Value::Int(default),
            ParamKind::Bool { default } => Value::Bool(default),
            ParamKind::Vec3 { default, .. } | ParamKind::Color { default } => Value::Vec3(default),
            ParamKind::Enum { default, .. } => Value::Enum(default),
            ParamKind::Path { .. } => Value::Path(None),
        }
    }

    /// The type as the user writes it, for errors and `--help`.
    pub fn type_name(&self) -> String {
        match self.kind {
            ParamKind::Float { min, max, .. } => format!("a number in [{min}, {max}]"),
            ParamKind::Int { min, max, .. } => format!("an integer in [{min}, {max}]"),
            ParamKind::Bool { .. } => "true or false".into(),
            ParamKind::Vec3 { min, max, .. } => format!("three numbers in [{min}, {max}]"),
            ParamKind::Color { .. } => "a colour [r, g, b] in [0, 1]".into(),
            ParamKind::Enum { options, .. } => format!("one of {}", quoted(options)),
            ParamKind::Path { extensions } => format!("a file path ({})", extensions.join(", ")),
        }
    }

    /// Check a TOML value against the kind.
    pub fn parse(&self, v: &toml::Value) -> Result<Value, ValueError> {
        let num = |v: &toml::Value| match v {
            toml::Value::Float(f) => Some(*f),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        };
        let bad = || ValueError::Type { expected: self.type_name(), found: describe(v) };
        let range = |value, min, max| ValueError::Range { value, min, max, doc: self.doc };
        match self.kind {
            ParamKind::Float { min, max, .. } => {
                let f = num(v).ok_or_else(bad)?;
                if !(f >= min && f <= max) {
                    return Err(range(Number::Float(f), Number::Float(min), Number::Float(max)));
                }
                Ok(Value::Float(f))
            }
            ParamKind::Int { min, max, .. } => {
                let toml::Value::Integer(i) = v else { return Err(bad()) };
                if !(*i >= min && *i <= max) {
                    return Err(range(Number::Int(*i), Number::Int(min), Number::Int(max)));
                }
                Ok(Value::Int(*i))
            }
            ParamKind::Bool { .. } => v.as_bool().map(Value::Bool).ok_or_else(bad),
            ParamKind::Vec3 { .. } | ParamKind::Color { .. } => {
                let (min, max) = match self.kind {
                    ParamKind::Vec3 { min, max, .. } => (min, max),
                    _ => (0.0, 1.0),
                };
                let arr = v.as_array().filter(|a| a.len() == 3).ok_or_else(bad)?;
                let mut out = [0.0; 3];
                for (o, e) in out.iter_mut().zip(arr) {
                    *o = num(e).ok_or_else(bad)?;
                    if !(*o >= min && *o <= max) {
                        return Err(range(Number::Float(*o), Number::Float(min), Number::Float(max)));
                    }
                }
                Ok(Value::Vec3(out))
            }
            ParamKind::Enum { options, .. } => {
                let s = v.as_str().ok_or_else(bad)?;
                options.iter().find(|o| **o == s).map(|o| Value::Enum(o)).ok_or_else(|| ValueError::Option {
                    value: s.to_string(),
                    expected: self.type_name(),
                    hint: super::suggest(s, options.iter().copied()).map(Hint::Suggest).unwrap_or(Hint::None),
                })
            }
            ParamKind::Path { extensions } => {
                let s = v.as_str().ok_or_else(bad)?;
                let p = PathBuf::from(s);
                let ext = p.extension().and_then(|e| e.to_str()).map(str::to_lowercase).unwrap_or_default();
                if !extensions.contains(&ext.as_str()) {
                    return Err(ValueError::Extension { value: s.to_string(), expected: self.type_name() });
                }
                Ok(Value::Path(Some(p)))
            }
        }
    }
}

fn quoted(options: &[&str]) -> String {
    options.iter().map(|o| format!("\"{o}\"")).collect::<Vec<_>>().join(" | ")
}

fn describe(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("\"{s}\""),
        other => format!("{} {other}", other.type_str()),
    }
}

/// One resolved parameter value.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Float(f64),
    Int(i64),
    Bool(bool),
    Vec3([f64; 3]),
    Enum(&'static str),
    Path(Option<PathBuf>),
}

impl Value {
    pub fn to_toml(&self) -> Option<toml::Value> {
        Some(match self {
            Value::Float(f) => toml::Value::Float(*f),
            Value::Int(i) => toml::Value::Integer(*i),
            Value::Bool(b) => toml::Value::Boolean(*b),
            Value::Vec3(v) => toml::Value::Array(v.iter().map(|x| toml::Value::Float(*x)).collect()),
            Value::Enum(s) => toml::Value::String((*s).into()),
            Value::Path(p) => toml::Value::String(p.as_ref()?.to_string_lossy().into_owned()),
        })
    }

    /// The text of a compile-time value in the variant's EFFECTS define.
    pub fn define_text(&self) -> String {
        match self {
            Value::Int(i) => i.to_string(),
            Value::Bool(b) => (*b as u32).to_string(),
            Value::Enum(s) => (*s).to_string(),
            other => unreachable!("{other:?} is not a compile-time value"),
        }
    }
}

/// An effect's parameters, every one resolved (defaults filled in), in definition order.
#[derive(Clone, Debug, PartialEq)]
pub struct Values(pub Vec<(&'static str, Value)>);

impl Values {
    fn get(&self, name: &str) -> &Value {
        &self.0.iter().find(|(n, _)| *n == name).unwrap_or_else(|| panic!("no parameter `{name}`")).1
    }
    pub fn float(&self, name: &str) -> f64 {
        match self.get(name) {
            Value::Float(f) => *f,
            other => panic!("`{name}` is {other:?}, not a float"),
        }
    }
    pub fn int(&self, name: &str) -> i64 {
        match self.get(name) {
            Value::Int(i) => *i,
            other => panic!("`{name}` is {other:?}, not an int"),
        }
    }
    pub fn boolean(&self, name: &str) -> bool {
        match self.get(name) {
            Value::Bool(b) => *b,
            other => panic!("`{name}` is {other:?}, not a bool"),
        }
    }
    pub fn vec3(&self, name: &str) -> [f64; 3] {
        match self.get(name) {
            Value::Vec3(v) => *v,
            other => panic!("`{name}` is {other:?}, not a vec3"),
        }
    }
    pub fn choice(&self, name: &str) -> &'static str {
        match self.get(name) {
            Value::Enum(s) => s,
            other => panic!("`{name}` is {other:?}, not an enum"),
        }
    }
    pub fn path(&self, name: &str) -> Option<&PathBuf> {
        match self.get(name) {
            Value::Path(p) => p.as_ref(),
            other => panic!("`{name}` is {other:?}, not a path"),
        }
    }
}

/// std140 alignment and size of a uniform parameter: float 4, vec3 16 (12 bytes used).
fn std140_align(kind: &ParamKind) -> (usize, usize) {
    match kind {
        ParamKind::Float { .. } => (4, 4),
        _ => (16, 12),
    }
}

/// Byte offsets of the uniform parameters in the effect's std140 struct, and its size
/// (rounded up to 16, a struct's std140 alignment). A struct without uniforms holds one
/// unused float: GLSL has no empty structs.
pub fn std140_layout(params: &[ParamDef]) -> (Vec<(&ParamDef, usize)>, usize) {
    let mut offset = 0usize;
    let mut out = Vec::new();
    for p in params.iter().filter(|p| p.uniform()) {
        let (align, size) = std140_align(&p.kind);
        offset = offset.next_multiple_of(align);
        out.push((p, offset));
        offset += size;
    }
    (out, offset.max(4).next_multiple_of(16))
}

/// The uniform values at their std140 offsets.
pub fn pack_std140(params: &[ParamDef], values: &Values) -> Vec<u8> {
    let (layout, size) = std140_layout(params);
    let mut out = vec![0u8; size];
    for (p, offset) in layout {
        let floats: Vec<f32> = match values.get(p.name) {
            Value::Float(f) => vec![*f as f32],
            Value::Vec3(v) => v.iter().map(|x| *x as f32).collect(),
            other => unreachable!("{other:?} is not a uniform"),
        };
        for (k, f) in floats.iter().enumerate() {
            out[offset + 4 * k..offset + 4 * k + 4].copy_from_slice(&f.to_le_bytes());
        }
    }
    out
}

/// `struct <Name> { ... };` for the uniform parameters, in the order `std140_layout` packs.
pub fn glsl_struct(struct_name: &str, params: &[ParamDef]) -> String {
    let (layout, _) = std140_layout(params);
    let mut s = format!("struct {struct_name} {{\n");
    if layout.is_empty() {
        s.push_str("    float unused_;\n");
    }
    for (p, offset) in layout {
        let ty = if let ParamKind::Float { .. } = p.kind { "float" } else { "vec3" };
        s.push_str(&format!("    {ty} {}; // offset {offset}: {}\n", p.name, p.doc));
    }
    s.push_str("};\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEFS: &[ParamDef] = &[
        ParamDef { name: "a", kind: ParamKind::Float { default: 1.0, min: 0.0, max: 2.0 }, doc: "a" },
        ParamDef { name: "col", kind: ParamKind::Color { default: [0.5; 3] }, doc: "c" },
        ParamDef { name: "mode", kind: ParamKind::Enum { default: "x", options: &["x", "y"] }, doc: "m" },
        ParamDef { name: "b", kind: ParamKind::Float { default: 3.0, min: 0.0, max: 4.0 }, doc: "b" },
        ParamDef { name: "c", kind: ParamKind::Float { default: 5.0, min: 0.0, max: 9.0 }, doc: "c" },
    ];

    #[test]
    fn std140_places_vec3_on_16_and_floats_in_its_tail() {
        let (layout, size) = std140_layout(DEFS);
        let offsets: Vec<(&str, usize)> = layout.iter().map(|(p, o)| (p.name, *o)).collect();
        // float at 0, vec3 at 16 (12 bytes), the next float fills the vec3's tail at 28.
        assert_eq!(offsets, vec![("a", 0), ("col", 16), ("b", 28), ("c", 32)]);
        assert_eq!(size, 48);
        let values = Values(DEFS.iter().map(|p| (p.name, p.default_value())).collect());
        let bytes = pack_std140(DEFS, &values);
        let f = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap());
        assert_eq!((f(0), f(16), f(24), f(28), f(32)), (1.0, 0.5, 0.5, 3.0, 5.0));
        let g = glsl_struct("T", DEFS);
        assert!(g.contains("float a;") && g.contains("vec3 col;") && !g.contains("mode"), "{g}");
    }

    #[test]
    fn values_are_checked_by_kind() {
        let enum_def = &DEFS[2];
        assert_eq!(enum_def.parse(&toml::Value::String("y".into())), Ok(Value::Enum("y")));
        let e = enum_def.parse(&toml::Value::String("xx".into())).unwrap_err();
        assert_eq!(e.to_string(), "`xx` is not one of \"x\" | \"y\"; did you mean `x`?");
        let e = DEFS[0].parse(&toml::Value::Float(2.5)).unwrap_err();
        assert_eq!(e.to_string(), "2.5 is outside [0, 2] (a)");
        assert!(matches!(e, ValueError::Range { value: Number::Float(2.5), .. }), "{e:?}");
        let e = DEFS[1].parse(&toml::Value::Float(0.5)).unwrap_err();
        assert!(matches!(e, ValueError::Type { .. }) && e.to_string().contains("colour"), "{e}");
        assert!(DEFS[0].parse(&toml::Value::Float(f64::NAN)).is_err(), "NaN is refused");
    }
}
