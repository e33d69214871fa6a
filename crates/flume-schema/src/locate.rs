//! Finds the line of a field in a case file's text, so that a validation error can say
//! `case.toml:12: wave.height: ...`. A light scanner, not a TOML parser: it tracks the current
//! `[table]` / `[[array]]` header and finds `key =` under it, which is what hand-written case files
//! look like. Where it cannot find the key it falls back to the table's header line.

/// Line (1-based) of a dotted field path such as `wave.height`, `body[1].mass` or `version`.
pub(crate) fn find_line(src: &str, path: &str) -> Option<usize> {
    let mut parts: Vec<&str> = path.split('.').collect();
    while !parts.is_empty() {
        let (table, key) = parts.split_at(parts.len() - 1);
        if let Some(line) = find_key(src, &table.join("."), key[0]) {
            return Some(line);
        }
        // `a.b` may itself be a table header.
        if let Some(line) = find_header(src, &parts.join(".")) {
            return Some(line);
        }
        parts.pop();
    }
    None
}

/// Splits `body[1]` into (`body`, Some(1)).
fn split_index(table: &str) -> (String, Option<usize>) {
    let mut name = String::new();
    let mut index = None;
    for seg in table.split('.') {
        if !name.is_empty() {
            name.push('.');
        }
        match seg.find('[') {
            Some(i) => {
                name.push_str(&seg[..i]);
                index = seg[i + 1..].trim_end_matches(']').parse().ok();
            }
            None => name.push_str(seg),
        }
    }
    (name, index)
}

/// Iterates over (line number, current header, index of that array-of-tables entry, line text).
fn scan(src: &str) -> impl Iterator<Item = (usize, String, usize, &str)> {
    let mut header = String::new();
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    let mut index = 0usize;
    src.lines().enumerate().map(move |(i, raw)| {
        let line = raw.trim();
        if let Some(rest) = line.strip_prefix("[[") {
            header = rest.split("]]").next().unwrap_or("").trim().to_string();
            let c = counts.entry(header.clone()).or_insert(0);
            index = *c;
            *c += 1;
        } else if let Some(rest) = line.strip_prefix('[') {
            header = rest.split(']').next().unwrap_or("").trim().to_string();
            index = 0;
        }
        (i + 1, header.clone(), index, raw)
    })
}

fn find_key(src: &str, table: &str, key: &str) -> Option<usize> {
    let (name, want) = split_index(table);
    let want = want.unwrap_or(0);
    scan(src).find_map(|(n, header, index, raw)| {
        let line = raw.trim();
        if header != name || index != want || line.starts_with('[') {
            return None;
        }
        let (k, _) = line.split_once('=')?;
        (k.trim().trim_matches('"') == key).then_some(n)
    })
}

fn find_header(src: &str, table: &str) -> Option<usize> {
    let (name, want) = split_index(table);
    let want = want.unwrap_or(0);
    scan(src).find_map(|(n, header, index, raw)| {
        (raw.trim().starts_with('[') && header == name && index == want).then_some(n)
    })
}

/// The dotted field written on `line` (1-based), e.g. `resolution.dp`, for parse errors.
pub(crate) fn field_at_line(src: &str, line: usize) -> Option<String> {
    let (_, header, index, raw) = scan(src).find(|(n, ..)| *n == line)?;
    let text = raw.trim();
    let table = if src
        .lines()
        .any(|l| l.trim().starts_with(&format!("[[{header}]]")))
    {
        format!("{header}[{index}]")
    } else {
        header
    };
    if text.starts_with('[') {
        return (!table.is_empty()).then_some(table);
    }
    let key = text.split_once('=')?.0.trim().trim_matches('"');
    Some(if table.is_empty() {
        key.to_string()
    } else {
        format!("{table}.{key}")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = "version = 1\n[wave]\nheight = 0.1\n\n[[body]]\nname = \"a\"\n[[body]]\nname = \"b\"\nmass = 3\n";

    #[test]
    fn finds_keys_tables_and_array_entries() {
        assert_eq!(find_line(SRC, "version"), Some(1));
        assert_eq!(find_line(SRC, "wave.height"), Some(3));
        assert_eq!(find_line(SRC, "wave.kappa"), Some(2));
        assert_eq!(find_line(SRC, "body[1].mass"), Some(9));
        assert_eq!(find_line(SRC, "body[0].mass"), Some(5));
        assert_eq!(field_at_line(SRC, 3).as_deref(), Some("wave.height"));
        assert_eq!(field_at_line(SRC, 9).as_deref(), Some("body[1].mass"));
    }
}
