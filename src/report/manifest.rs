//! `DIR/report.json`: what the report holds, every figure with its file, title and what it
//! shows.

/// One figure written: its path relative to the report's directory, its title and a sentence
/// on what it shows.
#[derive(Debug, Clone, PartialEq)]
pub struct FigureEntry {
    pub file: String,
    pub title: String,
    pub shows: String,
}

/// The manifest as JSON: `{"kind", "format", "html", "figures": [{"file", "title", "shows"}]}`.
pub fn manifest_json(kind: &str, format: &str, figures: &[FigureEntry]) -> String {
    let entries: Vec<String> = figures
        .iter()
        .map(|f| {
            format!(
                "    {{\"file\": {}, \"title\": {}, \"shows\": {}}}",
                quoted(&f.file),
                quoted(&f.title),
                quoted(&f.shows)
            )
        })
        .collect();
    format!(
        "{{\n  \"kind\": {},\n  \"format\": {},\n  \"html\": \"report.html\",\n  \"figures\": [\n{}\n  ]\n}}\n",
        quoted(kind),
        quoted(format),
        entries.join(",\n")
    )
}

/// `text` as a JSON string literal.
fn quoted(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 2);
    out.push('"');
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_and_control_characters_are_escaped() {
        assert_eq!(quoted("a \"b\" \\ \n\t"), "\"a \\\"b\\\" \\\\ \\n\\u0009\"");
    }
}
