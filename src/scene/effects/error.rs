//! The effect layer's error (`EffectError`) and the typed reasons its variants carry. The
//! scene layer turns one into `Invalid { key, message }`: `param()` is the path below the
//! effect (`r_o`, `keys[1].octaves`) that follows `effects[i].` in the key, and the message
//! is this error's text.

use std::fmt;
use std::path::PathBuf;

/// What an effect, its parameters, its keys, its generated GLSL or the files it reads got
/// wrong, each with what to do.
#[derive(Debug, thiserror::Error)]
pub enum EffectError {
    /// A parameter's value does not fit its kind (`ParamDef::parse`). `param`: where, below
    /// the effect (`r_o`, `keys[1].r_o`).
    #[error("{why}")]
    Value { param: String, why: ValueError },
    /// A name that is no parameter of the effect, with the nearest one (or the known ones).
    #[error("`{kind}` has no parameter `{name}`{hint}")]
    UnknownParam { param: String, kind: &'static str, name: String, hint: Hint },
    /// A `kind` no registered effect has, with the nearest one (or the known ones).
    #[error("unknown effect `{kind}`{hint}")]
    UnknownEffect { kind: String, hint: Hint },
    /// The effect's check across parameters refused the values (`EffectDef::check`).
    #[error("{message}")]
    Check { param: String, message: String },
    /// The same, at a key or between two keys of an animation (`keyframes::check`).
    #[error("{when}: {message}")]
    KeyedCheck { param: String, when: When, message: String },
    /// A key's time is not finite or outside the scene's time range.
    #[error("{time} must be finite, within {max:e} seconds", max = super::keyframes::MAX_TIME)]
    KeyTime { param: String, time: f64 },
    /// A key's time is not after the previous key's.
    #[error("{time} is not after keys[{previous}].time = {previous_time}: keys must have strictly increasing times")]
    KeyOrder { param: String, time: f64, previous: usize, previous_time: f64 },
    /// A key that names no parameter.
    #[error("the key at time {time} names no parameter: give one (a float, vec3 or colour) or drop it")]
    EmptyKey { param: String, time: f64 },
    /// A key names a parameter that cannot change between frames; `what` says why.
    #[error(
        "`{name}` is {what}, so it cannot change between frames: set it on the effect, not in a key (keys take \
         float, vec3 and colour parameters)"
    )]
    NotKeyable { param: String, name: &'static str, what: &'static str },
    /// A stage that changes what is sampled, with an acceleration built from the stored volume.
    #[error(
        "effect `{kind}` changes the {stage} of every sample, which {accel} (built from the stored volume) does not \
         see: turn {accel} off or drop the effect"
    )]
    Acceleration { kind: &'static str, stage: &'static str, accel: &'static str },
    /// A variant's `EFFECTS` or `USER_SOURCES` define that does not parse back.
    #[error(transparent)]
    Define(#[from] DefineError),
    /// A user GLSL source (`user_glsl.rs`): the file, the line where one is at fault, why.
    #[error("{}{}: {why}", path.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
    UserGlsl { path: PathBuf, line: Option<usize>, why: SourceWhy },
    /// An image an effect reads that is not a bounded regular file (the message names it).
    #[error(transparent)]
    File(#[from] crate::fsio::FileError),
    /// An image whose header cannot be read or whose size is refused.
    #[error("{}: {why}", path.display())]
    Image { path: PathBuf, why: ImageWhy },
}

impl EffectError {
    /// The path below the effect at fault (`r_o`, `keys[1].octaves`, `keys[1]`), where the
    /// error concerns one parameter or key.
    pub fn param(&self) -> Option<&str> {
        match self {
            EffectError::Value { param, .. }
            | EffectError::UnknownParam { param, .. }
            | EffectError::Check { param, .. }
            | EffectError::KeyedCheck { param, .. }
            | EffectError::KeyTime { param, .. }
            | EffectError::KeyOrder { param, .. }
            | EffectError::EmptyKey { param, .. }
            | EffectError::NotKeyable { param, .. } => Some(param),
            _ => None,
        }
    }
}

/// What follows a refused name: the nearest candidate, the known ones, or nothing.
#[derive(Clone, Debug, PartialEq)]
pub enum Hint {
    None,
    Suggest(&'static str),
    Known(Vec<&'static str>),
}

impl fmt::Display for Hint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Hint::None => Ok(()),
            Hint::Suggest(s) => write!(f, "; did you mean `{s}`?"),
            Hint::Known(k) => write!(f, "; known: {}", k.join(", ")),
        }
    }
}

/// An integer or a float as the user wrote it (a range error prints it back).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Number {
    Int(i64),
    Float(f64),
}

impl fmt::Display for Number {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Number::Int(i) => write!(f, "{i}"),
            Number::Float(x) => write!(f, "{x}"),
        }
    }
}

/// Why a value does not fit its parameter's kind (`ParamDef::parse`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ValueError {
    /// `expected`: the kind as the user writes it (`ParamDef::type_name`); `found`: the value.
    #[error("expected {expected}, found {found}")]
    Type { expected: String, found: String },
    /// `doc`: what the parameter is.
    #[error("{value} is outside [{min}, {max}] ({doc})")]
    Range { value: Number, min: Number, max: Number, doc: &'static str },
    #[error("`{value}` is not {expected}{hint}")]
    Option { value: String, expected: String, hint: Hint },
    #[error("`{value}`: expected {expected}")]
    Extension { value: String, expected: String },
}

/// When a keyed check failed (`keyframes::check`).
#[derive(Clone, Debug, PartialEq)]
pub enum When {
    /// At key `key`'s own time.
    AtKey { key: usize, time: f64 },
    /// Between key `key - 1` and key `key`, at `time`.
    Between { key: usize, from: f64, to: f64, time: f64 },
}

impl fmt::Display for When {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            When::AtKey { key, time } => write!(f, "at keys[{key}] (time {time})"),
            When::Between { key, from, to, time } => {
                write!(f, "between keys[{}] (time {from}) and keys[{key}] (time {to}), at time {time}", key - 1)
            }
        }
    }
}

/// Why a variant's `EFFECTS` or `USER_SOURCES` define does not parse back (what the shader
/// generator reads; a define the library wrote always does).
#[derive(Debug, thiserror::Error)]
pub enum DefineError {
    #[error("unclosed `(` in `{item}`")]
    Unclosed { item: String },
    #[error("EFFECTS names unknown effect `{kind}`")]
    UnknownEffect { kind: String },
    #[error("`{arg}` in `{item}` is not name=value")]
    NotNameValue { arg: String, item: String },
    #[error("`{kind}` has no `{name}`")]
    UnknownParam { kind: &'static str, name: String },
    #[error("{name}={value}: {why}")]
    NotInteger { name: String, value: String, why: std::num::ParseIntError },
    /// A compile-time value the effect refuses: the effect and why (its `param()` says which).
    #[error("{kind}.{}: {error}", error.param().unwrap_or(""))]
    Value { kind: &'static str, error: Box<EffectError> },
    #[error("USER_SOURCES entry `{entry}` lacks its `u`")]
    EntryPrefix { entry: String },
    #[error("bad USER_SOURCES entry `{entry}`")]
    Entry { entry: String },
}

/// Why a user GLSL source is refused (`user_glsl::read`).
#[derive(Debug, thiserror::Error)]
pub enum SourceWhy {
    #[error("cannot be read: {0}")]
    Unreadable(std::io::Error),
    #[error("not a file")]
    NotFile,
    #[error("{bytes} bytes, more than the {max} a user source may have", max = super::user_glsl::MAX_BYTES)]
    TooLarge { bytes: u64 },
    #[error("not UTF-8 text")]
    NotText,
    /// A construct the module doc of `user_glsl.rs` forbids (the error has its line).
    #[error(transparent)]
    Forbidden(#[from] Forbidden),
    /// A hypertexture's `dmf = "file"` source without the function.
    #[error("defines no `float dmf(float d, vec3 p, float s, vec3 n, float t)`")]
    NoDmf,
}

/// A construct a user source may not contain (`user_glsl::check`).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Forbidden {
    #[error("`#{0}` is not allowed in a user source (it gets values only)")]
    Directive(String),
    #[error("`{0}` is not allowed in a user source: it may read only the values it is called with")]
    Identifier(String),
}

/// Why an image an effect reads is refused (`texture_2d.rs`).
#[derive(Debug, thiserror::Error)]
pub enum ImageWhy {
    #[error(transparent)]
    Header(#[from] image::ImageError),
    #[error("{width}x{height} pixels; at most {max} a side", max = super::texture_2d::MAX_EDGE)]
    Size { width: u32, height: u32 },
}
