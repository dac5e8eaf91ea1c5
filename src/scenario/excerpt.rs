//! A TOML error as a short excerpt: the line and column, at most [`EXCERPT_CHARS`] of the
//! line around the column with a caret under it, and toml's message cut to
//! [`MESSAGE_CHARS`]. toml's own text echoes the whole line, which for a scenario whose value
//! nests 100 000 brackets deep is 200 KB of one line.

/// Characters of the offending line shown, centred on the column.
pub const EXCERPT_CHARS: usize = 80;

/// Characters of toml's message shown.
pub const MESSAGE_CHARS: usize = 300;

/// `error` on `text` (the text it was parsed from), in at most about
/// 4 + [`EXCERPT_CHARS`] + [`MESSAGE_CHARS`] characters on four lines.
pub fn describe(error: &toml::de::Error, text: &str) -> String {
    let message = cut(error.message().trim(), MESSAGE_CHARS);
    let Some(span) = error.span() else {
        return format!("TOML parse error: {message}");
    };
    let start = floor_char_boundary(text, span.start.min(text.len()));
    let line_start = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let line: Vec<char> = text[line_start..line_end].trim_end_matches('\r').chars().collect();
    let line_no = text[..start].matches('\n').count() + 1;
    let column = text[line_start..start].chars().count();
    let (shown, caret) = window(&line, column);
    let gutter = " ".repeat(line_no.to_string().len());
    format!(
        "TOML parse error at line {line_no}, column {}\n{gutter} |\n{line_no} | {shown}\n{gutter} | {}^\n{message}",
        column + 1,
        " ".repeat(caret)
    )
}

/// At most [`EXCERPT_CHARS`] of `line` around `column` (0-based, in chars), with `…` where it
/// is cut, and the caret's position in what is shown.
fn window(line: &[char], column: usize) -> (String, usize) {
    let half = EXCERPT_CHARS / 2;
    let from = column
        .saturating_sub(half)
        .min(line.len().saturating_sub(EXCERPT_CHARS));
    let to = (from + EXCERPT_CHARS).min(line.len());
    let mut shown: String = line[from..to].iter().collect();
    let mut caret = column - from;
    if from > 0 {
        shown.insert(0, '…');
        caret += 1;
    }
    if to < line.len() {
        shown.push('…');
    }
    (shown, caret)
}

/// `text` cut to `max` characters, with `…` where it is cut.
fn cut(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_string(),
    }
}

/// The largest char boundary of `text` at or below `i` (`i ≤ text.len()`).
fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}
