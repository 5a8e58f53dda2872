//! TOML scene files: parsing with line-numbered errors and "did you mean" suggestions,
//! `--set key=value` overrides, and relative paths resolved against the file's folder.

use super::{DatasetKind, Scene};
use std::fmt;
use std::path::Path;

/// The embedded default scene: what `voltex render` renders with no scene file.
pub const DEFAULT_SCENE: &str = include_str!("../../assets/scenes/default.toml");

/// A scene error: where (file and line, or the --set override), which key, what to do.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    pub origin: String,
    pub line: Option<usize>,
    pub key: Option<String>,
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.origin)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        if let Some(k) = &self.key {
            write!(f, ": {k}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for SceneError {}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// The words in backticks of a serde message: for "unknown field `x`, expected one of `a`,
/// `b`" that is [x, a, b].
fn backticked(msg: &str) -> Vec<&str> {
    msg.split('`').skip(1).step_by(2).collect()
}

/// Add a suggestion to serde's unknown-field / unknown-variant messages.
fn with_suggestion(msg: &str) -> String {
    let msg = msg.trim_end();
    if msg.starts_with("unknown field") || msg.starts_with("unknown variant") {
        let words = backticked(msg);
        if let Some((bad, candidates)) = words.split_first() {
            if let Some(s) = super::effects::suggest(bad, candidates.iter().copied()) {
                return format!("{msg}; did you mean `{s}`?");
            }
        }
    }
    msg.to_string()
}

fn de_error(origin: &str, text: &str, e: toml::de::Error) -> SceneError {
    SceneError {
        origin: origin.into(),
        line: e.span().map(|s| line_of(text, s.start)),
        key: None,
        message: with_suggestion(e.message()),
    }
}

/// A table header's name with the arrays of tables above it indexed: under the second
/// `[[effects]]`, `effects.keys` is `effects[1].keys`. `arrays` maps each array of tables seen
/// to its current entry.
fn indexed(name: &str, arrays: &std::collections::HashMap<String, String>) -> String {
    let parts: Vec<&str> = name.split('.').collect();
    (1..parts.len())
        .rev()
        .find_map(|n| arrays.get(&parts[..n].join(".")).map(|entry| format!("{entry}.{}", parts[n..].join("."))))
        .unwrap_or_else(|| name.to_string())
}

/// The line of a key path such as `samples`, `camera.zoom`, `effects[1].strength` or
/// `effects[0].keys[2].r_o` in a scene file (tables, arrays of tables, nested ones and dotted
/// keys); the section's line as a fallback.
pub fn locate(text: &str, key: &str) -> Option<usize> {
    // A key ending in an index (`effects[0].keys[1]`) is a section: its header's line.
    let (section, leaf) = match key.rsplit_once('.') {
        _ if key.ends_with(']') => (key.to_string(), ""),
        Some((s, l)) => (s.to_string(), l),
        None => (String::new(), key),
    };
    let mut current = String::new();
    let mut counters: std::collections::HashMap<String, usize> = Default::default();
    let mut arrays: std::collections::HashMap<String, String> = Default::default();
    let mut section_line = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if let Some(name) = line.strip_prefix("[[").and_then(|l| l.strip_suffix("]]")) {
            let name = name.trim().to_string();
            let path = indexed(&name, &arrays);
            let k = counters.entry(path.clone()).or_insert(0);
            current = format!("{path}[{k}]");
            *k += 1;
            arrays.insert(name, current.clone());
        } else if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            current = indexed(name.trim(), &arrays);
        } else if let Some((lhs, _)) = line.split_once('=') {
            let lhs = lhs.trim().trim_matches('"');
            let full = if current.is_empty() { lhs.to_string() } else { format!("{current}.{lhs}") };
            if full == key || (lhs == leaf && current == section) {
                return Some(i + 1);
            }
            continue;
        } else {
            continue;
        }
        if current == section && section_line.is_none() {
            section_line = Some(i + 1);
        }
    }
    section_line
}

/// Why a `--set` override cannot be applied (the message of its `SceneError`); `key` is the
/// key as the user wrote it.
#[derive(Debug, thiserror::Error)]
enum OverrideError {
    #[error("`{0}` is not key=value")]
    NotKeyValue(String),
    #[error("`{0}`: the key is empty or has an empty part")]
    EmptyKey(String),
    #[error(
        "`{key}`: the scene has no `{first}` entries to index ({index}); add one in the file, e.g. \
         [[{first}]] kind = \"...\", or set a whole list, e.g. --set '{first}=[{{kind = \"...\"}}]'"
    )]
    NoEntries { key: String, first: String, index: usize },
    #[error("`{key}`: `{first}` is a list; index it, e.g. {first}.0.NAME")]
    NotIndexed { key: String, first: String },
    #[error("`{key}`: index {index} is past the {len} entries of `{first}`")]
    PastEnd { key: String, first: String, index: usize, len: usize },
    #[error("`{key}`: set a field of the entry, e.g. {first}.{index}.NAME=VALUE")]
    WholeEntry { key: String, first: String, index: usize },
    #[error("`{key}`: `{first}` is a value, not a table")]
    NotTable { key: String, first: String },
}

/// Apply one `key.path=value` override to a TOML document. The value is TOML (`512`,
/// `"iso"`, `[1, 1, 2]`, `true`); a bare word is taken as a string. `effects.0.strength`
/// indexes an array of tables.
fn apply_override(doc: &mut toml_edit::DocumentMut, o: &str) -> Result<(), OverrideError> {
    let (key, value) = o.split_once('=').ok_or_else(|| OverrideError::NotKeyValue(o.into()))?;
    let (key, value) = (key.trim(), value.trim());
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(OverrideError::EmptyKey(o.into()));
    }
    let parsed: toml_edit::Value =
        value.parse().unwrap_or_else(|_| toml_edit::Value::from(value.trim_matches('"').to_string()));
    let parts: Vec<&str> = key.split('.').collect();
    set_in(doc.as_table_mut(), &parts, parsed, key)
}

fn set_in(
    t: &mut dyn toml_edit::TableLike,
    parts: &[&str],
    value: toml_edit::Value,
    key: &str,
) -> Result<(), OverrideError> {
    let (first, rest) = parts.split_first().expect("non-empty key");
    if rest.is_empty() {
        t.insert(first, toml_edit::Item::Value(value));
        return Ok(());
    }
    if t.get(first).is_none() {
        if let Ok(index) = rest[0].parse::<usize>() {
            return Err(OverrideError::NoEntries { key: key.into(), first: first.to_string(), index });
        }
        t.insert(first, toml_edit::Item::Table(toml_edit::Table::new()));
    }
    let item = t.get_mut(first).expect("inserted above");
    if let Some(arr) = item.as_array_of_tables_mut() {
        let (idx, rest) = rest.split_first().expect("checked non-empty");
        let i: usize =
            idx.parse().map_err(|_| OverrideError::NotIndexed { key: key.into(), first: first.to_string() })?;
        let len = arr.len();
        let tbl = arr.get_mut(i).ok_or_else(|| OverrideError::PastEnd {
            key: key.into(),
            first: first.to_string(),
            index: i,
            len,
        })?;
        if rest.is_empty() {
            return Err(OverrideError::WholeEntry { key: key.into(), first: first.to_string(), index: i });
        }
        return set_in(tbl, rest, value, key);
    }
    let sub = item
        .as_table_like_mut()
        .ok_or_else(|| OverrideError::NotTable { key: key.into(), first: first.to_string() })?;
    set_in(sub, rest, value, key)
}

/// Parse a scene from TOML text. `origin` names the file in errors; relative dataset paths
/// resolve against `base_dir`; `overrides` are `key=value` strings applied on top.
pub fn parse(text: &str, origin: &str, base_dir: Option<&Path>, overrides: &[String]) -> Result<Scene, SceneError> {
    // The file alone first, so that type and key errors point at its lines.
    let mut scene: Scene = toml::from_str(text).map_err(|e| de_error(origin, text, e))?;
    let set_origin = || format!("{origin} with --set {}", overrides.join(" --set "));
    if !overrides.is_empty() {
        let mut doc: toml_edit::DocumentMut = text.parse().map_err(|e: toml_edit::TomlError| SceneError {
            origin: origin.into(),
            line: e.span().map(|s| line_of(text, s.start)),
            key: None,
            message: e.message().to_string(),
        })?;
        for o in overrides {
            apply_override(&mut doc, o).map_err(|e| SceneError {
                origin: format!("--set {o}"),
                line: None,
                key: None,
                message: e.to_string(),
            })?;
        }
        scene = toml::from_str(&doc.to_string()).map_err(|e| SceneError {
            origin: set_origin(),
            line: None,
            key: None,
            message: with_suggestion(e.message()),
        })?;
    }
    if let Some(dir) = base_dir {
        if let Some(p) = &scene.dataset.path {
            if p.is_relative() {
                scene.dataset.path = Some(dir.join(p));
            }
        }
        // A TF that is not a preset is a file, relative to the scene's folder.
        let is_preset = crate::classify::tf::PRESETS.iter().any(|(n, _)| *n == scene.tf);
        if !is_preset && Path::new(&scene.tf).is_relative() {
            scene.tf = dir.join(&scene.tf).to_string_lossy().into_owned();
        }
        // Effect parameters that name files are relative to the scene's folder too.
        for spec in &mut scene.effects {
            let Some(def) = super::effects::find(&spec.kind) else { continue };
            for p in def.params.iter().filter(|p| matches!(p.kind, super::effects::ParamKind::Path { .. })) {
                if let Some(toml::Value::String(f)) = spec.params.get_mut(p.name) {
                    if Path::new(f.as_str()).is_relative() {
                        *f = dir.join(&*f).to_string_lossy().into_owned();
                    }
                }
            }
        }
    }
    scene.validate().map_err(|inv| {
        // An override of the key or of a table above it (`effects` for `effects[0].kind`).
        let dotted = inv.key.replace('[', ".").replace(']', "");
        let overridden = overrides.iter().find(|o| {
            let k = o.split('=').next().unwrap_or("").trim();
            dotted == k || dotted.starts_with(&format!("{k}."))
        });
        match overridden {
            Some(o) => {
                SceneError { origin: format!("--set {o}"), line: None, key: Some(inv.key), message: inv.message }
            }
            None => SceneError {
                origin: origin.into(),
                line: locate(text, &inv.key),
                key: Some(inv.key),
                message: inv.message,
            },
        }
    })?;
    check_files(&scene, origin, text)?;
    canonical_effects(&mut scene);
    Ok(scene)
}

/// Every effect parameter resolved and written in its canonical form (defaults filled in,
/// numbers as the kind holds them, keys likewise), so a scene and its `--print-scene` compare
/// equal.
fn canonical_effects(scene: &mut Scene) {
    use super::effects;
    for spec in &mut scene.effects {
        if let Some((values, keys)) = effects::find(&spec.kind).and_then(|d| effects::resolve_keyed(d, spec).ok()) {
            spec.params = values.0.iter().filter_map(|(n, v)| Some((n.to_string(), v.to_toml()?))).collect();
            spec.keys = effects::keyframes::canonical(&keys);
        }
    }
}

/// What to run when a volume file of the shipped real-data scenes (under a `data/` folder) is
/// missing: `make data` fetches them.
fn fetch_hint(path: &Path) -> &'static str {
    let in_data = path.parent().and_then(|d| d.file_name()).is_some_and(|d| d == "data");
    if in_data && !path.exists() {
        " (the real head CT and MRI: run `make data`)"
    } else {
        ""
    }
}

/// A raw dataset's file must exist and have the right size (checked without reading it).
fn check_files(scene: &Scene, origin: &str, text: &str) -> Result<(), SceneError> {
    crate::classify::TransferFunction::load(&scene.tf).map_err(|e| SceneError {
        origin: origin.into(),
        line: locate(text, "tf"),
        key: Some("tf".into()),
        message: e.to_string(),
    })?;
    if scene.dataset.kind == DatasetKind::File {
        let path = scene.dataset.path.clone().unwrap_or_default();
        if !path.is_file() {
            return Err(SceneError {
                origin: origin.into(),
                line: locate(text, "dataset.path"),
                key: Some("dataset.path".into()),
                message: format!("{} does not exist{}", path.display(), fetch_hint(&path)),
            });
        }
        return Ok(());
    }
    if scene.dataset.kind != DatasetKind::Raw {
        return Ok(());
    }
    let path = scene.dataset.path.clone().unwrap_or_default();
    let spec = scene.dataset.raw_spec().expect("validated");
    let err = |message: String| SceneError {
        origin: origin.into(),
        line: locate(text, "dataset.path"),
        key: Some("dataset.path".into()),
        message,
    };
    let meta = std::fs::metadata(&path)
        .map_err(|e| err(format!("{}: cannot be opened: {e}{}", path.display(), fetch_hint(&path))))?;
    crate::volume::raw::check(&path, &spec, meta.len()).map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// A key the user wrote that has no effect on the scene's frame (see `super::inert`): where
/// (file and line, or the --set override), which key, why.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneWarning {
    pub origin: String,
    pub line: Option<usize>,
    pub key: String,
    pub reason: String,
}

impl fmt::Display for SceneWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.origin)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        write!(f, ": {} has no effect: {}", self.key, self.reason)
    }
}

/// The dotted key paths a TOML table writes, leaves only: `[camera] yaw = 1` gives
/// `camera.yaw`; an array of tables (`[[isos]]`) is reported whole, as `isos`.
fn flatten_keys(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(sub) => flatten_keys(sub, &key, out),
            _ => out.push(key),
        }
    }
}

/// The keys a user wrote: those of the file `text` (with their lines) and of the overrides
/// (each with its `--set` origin), in that order.
fn written_keys(text: &str, origin: &str, overrides: &[String]) -> Vec<(String, String, Option<usize>)> {
    let mut out = Vec::new();
    if let Ok(t) = text.parse::<toml::Table>() {
        let mut keys = Vec::new();
        flatten_keys(&t, "", &mut keys);
        out.extend(keys.into_iter().map(|k| {
            let header = format!("[[{k}]]");
            let line = locate(text, &k).or_else(|| text.lines().position(|l| l.trim() == header).map(|i| i + 1));
            (k, origin.to_string(), line)
        }));
        // In the order the file writes them.
        out.sort_by_key(|(_, _, line)| line.unwrap_or(usize::MAX));
    }
    for o in overrides {
        let key = o.split('=').next().unwrap_or("").trim().to_string();
        let value = o.split_once('=').map(|(_, v)| v.trim()).unwrap_or("");
        // `--set camera={ yaw = 3 }` writes the table's keys.
        let mut keys = Vec::new();
        if let Ok(t) = format!("v = {value}").parse::<toml::Table>() {
            if let Some(toml::Value::Table(sub)) = t.get("v") {
                flatten_keys(sub, &key, &mut keys);
            }
        }
        if keys.is_empty() {
            keys.push(key);
        }
        out.extend(keys.into_iter().map(|k| (k, format!("--set {o}"), None)));
    }
    out
}

/// The warnings for the keys a user wrote (file `text` as `origin`, and `overrides`) that have
/// no effect on `scene`: one per key (the --set one where both wrote it).
pub fn warnings(scene: &Scene, text: &str, origin: &str, overrides: &[String]) -> Vec<SceneWarning> {
    let inert = super::inert::inert_keys(scene);
    let mut out: Vec<SceneWarning> = Vec::new();
    for (key, origin, line) in written_keys(text, origin, overrides) {
        if let Some(i) = inert.iter().find(|i| super::inert::covers(i.key, &key)) {
            let w = SceneWarning { origin, line, key: key.clone(), reason: i.reason.clone() };
            match out.iter_mut().find(|w| w.key == key) {
                Some(old) => *old = w,
                None => out.push(w),
            }
        }
    }
    out
}

/// `parse`, and the warnings for the keys written in `text` or `overrides` that have no effect.
pub fn parse_with_warnings(
    text: &str,
    origin: &str,
    base_dir: Option<&Path>,
    overrides: &[String],
) -> Result<(Scene, Vec<SceneWarning>), SceneError> {
    let scene = parse(text, origin, base_dir, overrides)?;
    let w = warnings(&scene, text, origin, overrides);
    Ok((scene, w))
}

/// `load`, and the warnings for the keys the file or the overrides wrote that have no effect.
pub fn load_with_warnings(path: &Path, overrides: &[String]) -> Result<(Scene, Vec<SceneWarning>), SceneError> {
    let scene = load(path, overrides)?;
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let w = warnings(&scene, &text, &path.display().to_string(), overrides);
    Ok((scene, w))
}

/// `default_with`, and the warnings for the overrides that have no effect (the embedded
/// default's own keys are not the user's, and are not reported).
pub fn default_with_warnings(overrides: &[String]) -> Result<(Scene, Vec<SceneWarning>), SceneError> {
    let scene = default_with(overrides)?;
    let w = warnings(&scene, "", "<embedded default scene>", overrides);
    Ok((scene, w))
}

/// Load a scene file.
pub fn load(path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
    let text = crate::fsio::read_text(path, "scene file").map_err(|e| SceneError {
        origin: path.display().to_string(),
        line: None,
        key: None,
        message: e.to_string().trim_start_matches(&format!("{}: ", path.display())).to_string(),
    })?;
    parse(&text, &path.display().to_string(), path.parent(), overrides)
}

/// The embedded default with overrides.
pub fn default_with(overrides: &[String]) -> Result<Scene, SceneError> {
    parse(DEFAULT_SCENE, "<embedded default scene>", None, overrides)
}

/// The fully resolved scene as TOML: every default filled in, effect parameters included.
pub fn to_toml(scene: &Scene) -> String {
    let mut s = scene.clone();
    match s.dataset.kind {
        DatasetKind::Raw | DatasetKind::File => {}
        DatasetKind::SphereMeso => s.dataset.dims = Some(s.dataset.dims()),
        _ => s.dataset.size = Some(s.dataset.dims()[0]),
    }
    canonical_effects(&mut s);
    toml::to_string(&s).expect("a scene always serialises")
}
