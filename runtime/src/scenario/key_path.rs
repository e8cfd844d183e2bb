//! TOML key paths (`bounds.theta[1]`): the path of the entry at a byte
//! offset, and the span of the entry at a path.

use super::Origin;
use super::diagnostic::Diagnostic;
use super::schema::RENAMED_KEYS;
use std::ops::Range;
use toml::de::{DeTable, DeValue};

/// A `toml` error as a diagnostic, with the key path of the place it points at.
pub(super) fn parse_diagnostic(e: &toml::de::Error, origin: &Origin) -> Diagnostic {
    let table = DeTable::parse(&origin.text).ok();
    if let Some(d) = (table.as_ref()).and_then(|t| both_names(t.get_ref(), e.message(), origin)) {
        return d;
    }
    match e.span() {
        // A missing top-level key is reported at 0..0: no line to show.
        Some(span) if span != (0..0) => {
            let mut field = String::new();
            if let Some(t) = &table {
                path_at(t.get_ref(), span.start, &mut field);
            }
            Diagnostic::new(Some(origin), field, e.message().to_owned(), Some(span))
        }
        _ => Diagnostic::new(Some(origin), String::new(), e.message().to_owned(), None),
    }
}

/// serde's `duplicate field` error of a renamed key ([`RENAMED_KEYS`]) that
/// `table` writes under both its names, placed at the old name's key.
fn both_names(table: &DeTable<'_>, message: &str, origin: &Origin) -> Option<Diagnostic> {
    let (name, old) = RENAMED_KEYS.into_iter().find(|&(name, old)| {
        message == format!("duplicate field `{}`", leaf(name))
            && is_written(table, name)
            && is_written(table, old)
    })?;
    let message = format!("the old name of `{name}`, which the file gives too: write one of them");
    let span = span_of(table, old, true);
    Some(Diagnostic::new(Some(origin), old.to_owned(), message, span))
}

fn contains(span: Range<usize>, offset: usize) -> bool {
    span.contains(&offset) || span.start == offset
}

fn push_key(path: &mut String, key: &str) {
    if !path.is_empty() {
        path.push('.');
    }
    path.push_str(key);
}

/// Extends `path` by the keys and indices leading to the innermost entry of
/// `table` at byte `offset`; whether one was found.
fn path_at(table: &DeTable<'_>, offset: usize, path: &mut String) -> bool {
    for (key, value) in table {
        let len = path.len();
        push_key(path, key.get_ref());
        // Children first: a `[table]`'s span is its header, its keys follow.
        if value_path_at(value.get_ref(), offset, path)
            || contains(key.span(), offset)
            || contains(value.span(), offset)
        {
            return true;
        }
        path.truncate(len);
    }
    false
}

fn value_path_at(value: &DeValue<'_>, offset: usize, path: &mut String) -> bool {
    match value {
        DeValue::Table(t) => path_at(t, offset, path),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                if value_path_at(item.get_ref(), offset, path) || contains(item.span(), offset) {
                    return true;
                }
                path.truncate(len);
            }
            false
        }
        _ => false,
    }
}

/// The rest of the key path `field` after `key` (empty, `.…` or `[…]…`) if
/// `field` is `key` or below it.
pub(super) fn below<'f>(field: &'f str, key: &str) -> Option<&'f str> {
    let rest = field.strip_prefix(key)?;
    (rest.is_empty() || rest.starts_with(['.', '['])).then_some(rest)
}

/// The other name of a renamed key ([`RENAMED_KEYS`]) at the key path
/// `key`, if it is one.
pub(super) fn other_name(key: &str) -> Option<&'static str> {
    RENAMED_KEYS
        .iter()
        .find_map(|&(name, old)| {
            [(name, old), (old, name)]
                .into_iter()
                .find(|(k, _)| *k == key)
        })
        .map(|(_, other)| other)
}

/// The key path `field` as `table` spells it: with a renamed key's old name
/// ([`RENAMED_KEYS`]) where the file writes that one and not the new one.
pub(super) fn as_written(table: &DeTable<'_>, field: &str) -> String {
    for (name, old) in RENAMED_KEYS {
        if let Some(rest) = below(field, name)
            && is_written(table, old)
            && !is_written(table, name)
        {
            return format!("{old}{rest}");
        }
    }
    field.to_owned()
}

/// The last key of the dotted key path `key`.
pub(super) fn leaf(key: &str) -> &str {
    key.rsplit_once('.').map_or(key, |(_, leaf)| leaf)
}

/// Whether `table` has a key at the dotted key path `key`.
fn is_written(table: &DeTable<'_>, key: &str) -> bool {
    let (parents, leaf) = key.rsplit_once('.').unwrap_or(("", key));
    let mut table = table;
    for part in parents.split('.').filter(|p| !p.is_empty()) {
        match table.get(part).and_then(|v| v.get_ref().as_table()) {
            Some(inner) => table = inner,
            None => return false,
        }
    }
    table.contains_key(leaf)
}

/// The span of the value (or, with `key`, the key) at a key path such as
/// `bounds.theta[1]`, or of its nearest parent written in the file.
pub(super) fn span_of(table: &DeTable<'_>, field: &str, key: bool) -> Option<Range<usize>> {
    let mut found = None;
    let mut table = table;
    for part in field.split('.') {
        let (name, indices) = part.split_once('[').unwrap_or((part, ""));
        let Some((k, v)) = table.get_key_value(name) else {
            return found;
        };
        found = Some(if key && indices.is_empty() {
            k.span()
        } else {
            v.span()
        });
        let mut value = v.get_ref();
        for index in indices.split('[').filter(|s| !s.is_empty()) {
            let Ok(i) = index.trim_end_matches(']').parse::<usize>() else {
                return found;
            };
            let Some(item) = value.as_array().and_then(|items| items.get(i)) else {
                return found;
            };
            found = Some(item.span());
            value = item.get_ref();
        }
        match value.as_table() {
            Some(t) => table = t,
            None => return found,
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_paths_locate_values_keys_and_parents() {
        let text = "[bounds]\ntheta = [[1.0, 2.0], [3.0, 4.0]]\n[parameters]\ntau = 1.0\n";
        let table = DeTable::parse(text).unwrap().into_inner();
        let at = |field, key| span_of(&table, field, key).map(|s| &text[s]);
        assert_eq!(at("bounds.theta[1]", false), Some("[3.0, 4.0]"));
        assert_eq!(at("bounds.theta", false), Some("[[1.0, 2.0], [3.0, 4.0]]"));
        assert_eq!(
            at("bounds.theta[7]", false),
            Some("[[1.0, 2.0], [3.0, 4.0]]")
        );
        assert_eq!(at("bounds.time", false), Some("[bounds]"));
        assert_eq!(at("robust.epsilon", false), None);
        assert_eq!(at("parameters.tau", true), Some("tau"));
        assert_eq!(at("bounds", false), Some("[bounds]"));
        let mut path = String::new();
        assert!(path_at(&table, text.find("3.0").unwrap(), &mut path));
        assert_eq!(path, "bounds.theta[1][0]");
    }
}
