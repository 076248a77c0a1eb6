//! Where in a TOML file something is: byte offsets turned into 1-based line and column, and
//! the dotted key that owns the offset (the table header above it, the key before its `=`).
//!
//! The toml crate reports a byte span for every error but not the key path; the path is read
//! back from the text here. It is a reading aid for error messages, not a TOML parser: it
//! understands `[table]` headers, `key = value` lines, inline tables and multi-line arrays,
//! which covers every sweep file this tool documents.

/// A place in a file, for messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
    /// Dotted key path, e.g. `defaults.fail_limit` (empty at top level before any key).
    pub key: String,
}

impl std::fmt::Display for Location {
    /// `line N, column M`, as every message about a place in a sweep file gives it (the key
    /// apart: errors add it, warnings name what they are about themselves).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}, column {}", self.line, self.column)
    }
}

/// The line and column of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The location of a byte offset, with the key that owns it.
pub fn locate(text: &str, offset: usize) -> Location {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    let (line, column) = line_col(text, offset);
    let mut path = Vec::new();
    // The table header that owns the offset, and where its statements start.
    let owner = headers(text).into_iter().take_while(|&(at, _)| at < offset).last();
    if let Some((_, h)) = owner {
        path.push(h.to_string());
    }
    // Keys at the offset itself (an unknown field's span covers its key) and before it.
    let after = &text[offset..];
    let own = ident_prefix(after);
    let rest = after[own.len()..].trim_start();
    let here_is_key = !own.is_empty() && rest.starts_with('=');
    // The statements from the owning header on.
    let start = owner.map_or(0, |(at, _)| at);
    let region = &text[start..offset];
    let mut keys = keys_before(region);
    if here_is_key {
        keys.push(own.to_string());
    }
    // Keep the statement's outer key and the innermost one (inline tables).
    match keys.len() {
        0 => {}
        1 => path.push(keys.remove(0)),
        _ => {
            let inner = keys.pop().unwrap_or_default();
            let outer = keys.first().cloned().unwrap_or_default();
            path.push(outer);
            path.push(inner);
        }
    }
    Location { line, column, key: path.join(".") }
}

/// The keys assigned (`key =`) in `region`: the last top-level statement's key first, then
/// the last key inside an inline table that is still open at the end of the region.
fn keys_before(region: &str) -> Vec<String> {
    let mut outer: Option<String> = None;
    // Whether the last top-level statement is still open (same line, or inside brackets).
    let mut open = false;
    let mut inner: Option<String> = None;
    let mut depth_brace = 0i32;
    let mut depth_bracket = 0i32;
    let mut in_string = false;
    let mut chars = region.char_indices().peekable();
    let mut ident_start: Option<usize> = None;
    let mut last_ident: Option<String> = None;
    while let Some((i, c)) = chars.next() {
        if in_string {
            if c == '\\' {
                chars.next();
            } else if c == '"' || c == '\'' {
                in_string = false;
            }
            continue;
        }
        let is_ident = c.is_ascii_alphanumeric() || c == '_' || c == '-';
        if is_ident {
            ident_start.get_or_insert(i);
            continue;
        }
        if let Some(s) = ident_start.take() {
            last_ident = Some(region[s..i].to_string());
        }
        match c {
            '"' | '\'' => in_string = true,
            '#' => {
                for (_, c) in chars.by_ref() {
                    if c == '\n' {
                        break;
                    }
                }
                if depth_brace == 0 && depth_bracket == 0 {
                    open = false;
                }
            }
            '\n' if depth_brace == 0 && depth_bracket == 0 => open = false,
            '{' => depth_brace += 1,
            '}' => {
                depth_brace -= 1;
                if depth_brace == 0 {
                    inner = None;
                }
            }
            '[' => depth_bracket += 1,
            ']' => depth_bracket -= 1,
            '=' => {
                if let Some(k) = last_ident.take() {
                    if depth_brace == 0 && depth_bracket == 0 {
                        outer = Some(k);
                        open = true;
                        inner = None;
                    } else if depth_brace > 0 {
                        inner = Some(k);
                    }
                }
            }
            c if !c.is_whitespace() => last_ident = None,
            _ => {}
        }
    }
    if !open {
        return Vec::new();
    }
    outer.into_iter().chain(inner).collect()
}

/// The table headers of `text`, as (byte offset of the line, table): the lines that
/// [`table_header`] reads as one, outside any array or inline table that an earlier line left
/// open (a line `[0.1, 0.1, 0.1],` of a multi-line `classes = [` list heads nothing), and
/// outside multi-line strings.
fn headers(text: &str) -> Vec<(usize, &str)> {
    let mut found = Vec::new();
    // Open brackets and braces, and the multi-line string (its quote) the scan is in.
    let mut depth = 0i32;
    let mut long: Option<&str> = None;
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let at = offset;
        offset += line.len();
        if depth <= 0 && long.is_none() {
            if let Some(h) = table_header(line) {
                found.push((at, h));
                continue;
            }
        }
        let mut rest = line;
        while !rest.is_empty() {
            if let Some(q) = long {
                match rest.find(q) {
                    Some(i) => (long, rest) = (None, &rest[i + 3..]),
                    None => rest = "",
                }
                continue;
            }
            let Some(i) = rest.find(['"', '\'', '#', '[', ']', '{', '}']) else { break };
            let c = rest.as_bytes()[i];
            rest = &rest[i + 1..];
            match c {
                b'#' => rest = "",
                b'[' | b'{' => depth += 1,
                b']' | b'}' => depth -= 1,
                quote => {
                    let q = if quote == b'"' { "\"\"\"" } else { "\'\'\'" };
                    if let Some(after) = rest.strip_prefix(&q[1..]) {
                        (long, rest) = (Some(q), after);
                    } else {
                        rest = skip_string(rest, quote);
                    }
                }
            }
        }
    }
    found
}

/// The text after a one-line string whose opening `quote` precedes `rest` (a basic string
/// `"` has escapes; a literal `'` has none), or nothing when it runs to the line's end.
fn skip_string(rest: &str, quote: u8) -> &str {
    let bytes = rest.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'\\' if quote == b'"' => i += 2,
            b if b == quote => return &rest[i + 1..],
            _ => i += 1,
        }
    }
    ""
}

/// The table a line heads (`defaults` for `[defaults]`, `powders` for `[[powders]]`, a
/// comment after it or not), `None` for other lines.
fn table_header(line: &str) -> Option<&str> {
    let t = line.split('#').next().unwrap_or("").trim();
    (t.starts_with('[') && !t.contains('=')).then(|| t.trim_start_matches('[').trim_end_matches(']').trim())
}

fn ident_prefix(s: &str) -> &str {
    let end = s.char_indices().find(|(_, c)| !(c.is_ascii_alphanumeric() || *c == '_' || *c == '-')).map_or(s.len(), |(i, _)| i);
    &s[..end]
}

/// The location of `key = ...` inside table `table` (or at top level), if written; for a
/// table written inline at top level (`defaults = { fail_limit = 0 }`), the line of that
/// table when it holds `key`.
pub fn find_key(text: &str, table: Option<&str>, key: &str) -> Option<Location> {
    let mut current: Option<&str> = None;
    let mut offset = 0;
    let mut inline = None;
    let mut headers = headers(text).into_iter().peekable();
    for l in text.split_inclusive('\n') {
        let t = l.trim();
        let start = offset + (l.len() - l.trim_start().len());
        if let Some((_, h)) = headers.next_if(|&(at, _)| at == offset) {
            offset += l.len();
            current = Some(h);
            continue;
        }
        offset += l.len();
        let id = ident_prefix(t);
        let Some(value) = t[id.len()..].trim_start().strip_prefix('=').map(str::trim_start) else { continue };
        let at = |key: String| {
            let (line, column) = line_col(text, start);
            Location { line, column, key }
        };
        if current == table && id == key {
            return Some(at(table.map_or(key.to_string(), |t| format!("{t}.{key}"))));
        }
        // `name = { ..., key = ..., }` on one line, at top level.
        let holds = || value.starts_with('{') && value.split(['{', ',']).any(|part| ident_prefix(part.trim_start()) == key);
        if let (None, Some(name), None) = (&current, table, &inline) {
            if id == name && holds() {
                inline = Some(at(format!("{name}.{key}")));
            }
        }
    }
    inline
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "name = \"x\"\n[defaults]\nfail_limit = \"many\"\n[sweep]\nradius = [\n  0.02,\n  true,\n]\n";

    #[test]
    fn lines_and_columns_are_one_based() {
        assert_eq!(line_col(DOC, 0), (1, 1));
        let at = DOC.find("\"many\"").unwrap();
        assert_eq!(line_col(DOC, at), (3, 14));
    }

    #[test]
    fn keys_come_from_the_header_and_the_assignment() {
        let at = DOC.find("\"many\"").unwrap();
        assert_eq!(locate(DOC, at).key, "defaults.fail_limit");
        let at = DOC.find("true").unwrap();
        assert_eq!(locate(DOC, at).key, "sweep.radius");
        let doc = "powders = [\"fine\", { name = \"m\", clases = [] }]\n";
        let at = doc.find("clases").unwrap();
        assert_eq!(locate(doc, at).key, "powders.clases");
        let doc = "cases = [\"I\"]\nreplica = 3\n";
        assert_eq!(locate(doc, doc.find("replica").unwrap()).key, "replica");
        let doc = "cases = [\"I\",\n  \"VII\"]\n";
        assert_eq!(locate(doc, doc.find("\"VII").unwrap()).key, "cases");
        assert_eq!(find_key(DOC, Some("defaults"), "fail_limit").unwrap().line, 3);
        assert_eq!(find_key(DOC, None, "name").unwrap().key, "name");
        // An inline table at top level: its line, when it holds the key.
        let doc = "name = \"x\"\ndefaults = { voxels = 64, fail_limit = 0 }\n[analysis]\nrdf = false\n";
        let at = find_key(doc, Some("defaults"), "fail_limit").unwrap();
        assert_eq!((at.line, at.column, at.key.as_str()), (2, 1, "defaults.fail_limit"));
        assert_eq!(find_key(doc, Some("defaults"), "radius"), None);
        assert_eq!(find_key(doc, Some("defaults"), "fail"), None, "a whole key, not a prefix");
        // A comment after a table header (it made the table unknown: no line for its keys).
        let doc = "name = \"x\"\n[defaults]  # the model, = the paper's but for\ndomain = 2.0\n[[powders]] # one\nname = \"p\"\n";
        assert_eq!(find_key(doc, Some("defaults"), "domain").map(|l| (l.line, l.key)), Some((3, "defaults.domain".into())));
        assert_eq!(locate(doc, doc.find("2.0").unwrap()).key, "defaults.domain");
        assert_eq!(locate(doc, doc.find("\"p\"").unwrap()).key, "powders.name");
    }

    #[test]
    fn lines_of_an_open_array_or_string_head_no_table() {
        // A class on a line of its own is not a `[0.1, 0.1, 0.06]` table.
        let doc = "name = \"x\"\n[[powders]]\nname = \"m\"\nclasses = [\n  [0.2, 0.2, 0.12],\n  [0.1, 0.1, 0.06],  # small\n]\nfail = 3\n[defaults]\nvoxels = 64\n";
        assert_eq!(locate(doc, doc.find("fail").unwrap()).key, "powders.fail");
        assert_eq!(locate(doc, doc.find("0.06],").unwrap()).key, "powders.classes");
        assert_eq!(locate(doc, doc.find("64").unwrap()).key, "defaults.voxels");
        assert_eq!(find_key(doc, Some("powders"), "fail").map(|l| (l.line, l.key)), Some((8, "powders.fail".into())));
        assert_eq!(find_key(doc, Some("defaults"), "voxels").map(|l| l.line), Some(10));
        // Brackets in strings and comments do not count, nor do lines of multi-line strings.
        let doc = "a = \"[\" # [\nb = '[['\nc = \"\"\"\n[not]\n\"\"\"\n[t]\nd = 1\n";
        assert_eq!(headers(doc), vec![(doc.find("[t]").unwrap(), "t")]);
        assert_eq!(locate(doc, doc.find('1').unwrap()).key, "t.d");
        let doc = "a = \"\\\"[\"\n[t]\nd = 1\n";
        assert_eq!(headers(doc).len(), 1, "an escaped quote does not end the string");
    }
}
