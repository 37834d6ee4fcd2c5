//! The task file's text: key paths, where a key is (line and column), and `--set` overrides.
//!
//! A key path is dotted, with array elements by index: `scene.obstacles[2].shape.radius_m`
//! (`scene.obstacles.2.shape.radius_m` is read the same).

use toml_edit::{DocumentMut, Item, Table, Value};

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Seg {
    /// A table key.
    Key(String),
    /// An array element.
    Index(usize),
}

/// Splits `a.b[2].c` (or `a.b.2.c`) into segments.
pub fn parse_path(path: &str) -> Vec<Seg> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let mut rest = part;
        if let Some(i) = rest.find('[') {
            if i > 0 {
                out.push(Seg::Key(rest[..i].to_string()));
            }
            rest = &rest[i..];
            while let Some(stripped) = rest.strip_prefix('[') {
                let end = stripped.find(']').unwrap_or(stripped.len());
                if let Ok(n) = stripped[..end].parse() {
                    out.push(Seg::Index(n));
                }
                rest = stripped.get(end + 1..).unwrap_or("");
            }
        } else if let Ok(n) = rest.parse::<usize>() {
            out.push(Seg::Index(n));
        } else if !rest.is_empty() {
            out.push(Seg::Key(rest.to_string()));
        }
    }
    out
}

/// The override of `overridden` that gives `key` (the key itself, or a table or list it is in).
pub fn overriding<'a>(overridden: &'a [String], key: &str) -> Option<&'a str> {
    overridden.iter().map(String::as_str).find(|o| {
        key == *o
            || key
                .strip_prefix(*o)
                .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
    })
}

/// The 1-based line and column of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map_or(offset, |nl| offset - nl - 1) + 1;
    (line, col)
}

/// Line and column of the value at `path` in `text`, or of the nearest enclosing key found.
pub fn locate(text: &str, path: &str) -> Option<(usize, usize)> {
    let doc = toml_edit::Document::parse(text).ok()?;
    let segs = parse_path(path);
    let mut best: Option<std::ops::Range<usize>> = None;
    enum Node<'a> {
        I(&'a Item),
        V(&'a Value),
        T(&'a Table),
    }
    let mut node = Node::T(doc.as_table());
    for seg in &segs {
        let next = match (&node, seg) {
            (Node::T(t), Seg::Key(k)) => {
                if let Some(key) = t.key(k) {
                    if let Some(s) = key.span() {
                        best = Some(s);
                    }
                }
                t.get(k).map(Node::I)
            }
            (Node::I(Item::Table(t)), Seg::Key(k)) => {
                if let Some(key) = t.key(k) {
                    if let Some(s) = key.span() {
                        best = Some(s);
                    }
                }
                t.get(k).map(Node::I)
            }
            (Node::I(Item::Value(v)), s) | (&Node::V(v), s) => match (v, s) {
                (Value::InlineTable(t), Seg::Key(k)) => {
                    if let Some(key) = t.key(k) {
                        if let Some(s) = key.span() {
                            best = Some(s);
                        }
                    }
                    t.get(k).map(Node::V)
                }
                (Value::Array(a), Seg::Index(i)) => a.get(*i).map(Node::V),
                _ => None,
            },
            (Node::I(Item::ArrayOfTables(a)), Seg::Index(i)) => a.get(*i).map(Node::T),
            _ => None,
        };
        let Some(n) = next else { break };
        let span = match &n {
            Node::I(i) => i.span(),
            Node::V(v) => v.span(),
            Node::T(t) => t.span(),
        };
        if let Some(s) = span {
            best = Some(s);
        }
        node = n;
    }
    best.map(|s| line_col(text, s.start))
}

/// Applies `key=value` overrides to the text: `value` is read as a TOML value (`3`, `1.5`,
/// `"female"`, `[0.1, 0.2]`), or taken as a string when it is not one (`female`). Missing
/// tables are created. Returns the new text or a message naming the key.
pub fn apply_overrides(
    text: &str,
    overrides: &[(String, String)],
) -> Result<String, (String, String)> {
    if overrides.is_empty() {
        return Ok(text.to_string());
    }
    let mut doc: DocumentMut = text
        .parse()
        .map_err(|e: toml_edit::TomlError| (String::new(), e.message().to_string()))?;
    for (key, raw) in overrides {
        let value: Value = raw
            .trim()
            .parse()
            .unwrap_or_else(|_| Value::from(raw.as_str()));
        let segs = parse_path(key);
        if segs.is_empty() {
            return Err((key.clone(), "the key is empty".into()));
        }
        set_in_table(doc.as_table_mut(), &segs, value).map_err(|m| (key.clone(), m))?;
    }
    Ok(doc.to_string())
}

fn set_in_table(t: &mut Table, segs: &[Seg], value: Value) -> Result<(), String> {
    let Seg::Key(k) = &segs[0] else {
        return Err("an index can only follow an array".into());
    };
    if segs.len() == 1 {
        t.insert(k, Item::Value(value));
        return Ok(());
    }
    let entry = t.entry(k).or_insert(Item::Table(Table::new()));
    set_in_item(entry, &segs[1..], value)
}

fn set_in_item(item: &mut Item, segs: &[Seg], value: Value) -> Result<(), String> {
    match item {
        Item::Table(t) => set_in_table(t, segs, value),
        Item::ArrayOfTables(a) => match &segs[0] {
            Seg::Index(i) => {
                let n = a.len();
                let t = a
                    .get_mut(*i)
                    .ok_or_else(|| format!("index {i} is past the end of an array of {n}"))?;
                if segs.len() == 1 {
                    return Err("a whole table cannot be replaced from the command line".into());
                }
                set_in_table(t, &segs[1..], value)
            }
            Seg::Key(k) => Err(format!("`{k}` names a key, but this is an array of tables")),
        },
        Item::Value(v) => set_in_value(v, segs, value),
        Item::None => Err("no such key".into()),
    }
}

fn set_in_value(v: &mut Value, segs: &[Seg], value: Value) -> Result<(), String> {
    match (v, &segs[0]) {
        (Value::InlineTable(t), Seg::Key(k)) => {
            if segs.len() == 1 {
                t.insert(k, value);
                Ok(())
            } else {
                let e = t
                    .get_mut(k)
                    .ok_or_else(|| format!("no key `{k}` in this inline table"))?;
                set_in_value(e, &segs[1..], value)
            }
        }
        (Value::Array(a), Seg::Index(i)) => {
            let n = a.len();
            if *i >= n {
                return Err(format!("index {i} is past the end of an array of {n}"));
            }
            if segs.len() == 1 {
                a.replace(*i, value);
                Ok(())
            } else {
                let e = a.get_mut(*i).ok_or_else(|| "no such element".to_string())?;
                set_in_value(e, &segs[1..], value)
            }
        }
        (_, Seg::Key(k)) => Err(format!("`{k}` is set under a value that is not a table")),
        (_, Seg::Index(i)) => Err(format!(
            "index {i} is applied to a value that is not an array"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "[figure]\nstature_m = 1.7\n\n[[scene.obstacles]]\nname = \"a\"\nshape = { type = \"sphere\", radius_m = 0.2 }\n";

    #[test]
    fn paths_parse_both_ways() {
        let want = vec![Seg::Key("a".into()), Seg::Index(2), Seg::Key("c".into())];
        assert_eq!(parse_path("a[2].c"), want);
        assert_eq!(parse_path("a.2.c"), want);
    }

    #[test]
    fn locate_finds_nested_values() {
        assert_eq!(locate(TEXT, "figure.stature_m"), Some((2, 13)));
        let (line, _) = locate(TEXT, "scene.obstacles[0].shape.radius_m").expect("found");
        assert_eq!(line, 6);
    }

    #[test]
    fn overrides_replace_and_create() {
        let out = apply_overrides(
            TEXT,
            &[
                ("figure.sex".into(), "female".into()),
                ("scene.obstacles[0].shape.radius_m".into(), "0.5".into()),
                ("planner.seed".into(), "7".into()),
            ],
        )
        .expect("applied");
        let v: toml::Table = toml::from_str(&out).expect("valid toml");
        assert_eq!(v["figure"]["sex"].as_str(), Some("female"));
        assert_eq!(v["planner"]["seed"].as_integer(), Some(7));
        assert_eq!(
            v["scene"]["obstacles"][0]["shape"]["radius_m"].as_float(),
            Some(0.5)
        );
        assert!(apply_overrides(TEXT, &[("scene.obstacles[3].name".into(), "x".into())]).is_err());
    }
}
