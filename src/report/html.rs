//! `DIR/report.html`: one page with no outside resources: the figures beside it (by relative
//! path), the tables of the study's summary files, the scenario text and the provenance keys.

use super::manifest::FigureEntry;
use crate::output::parquet::ReadTable;
use arrow::datatypes::DataType;
use std::collections::BTreeMap;

/// What the page shows.
pub struct Page<'a> {
    /// The page's heading (the directory reported).
    pub title: String,
    /// The `drumdrive.*` metadata of the main file, the scenario text excepted.
    pub provenance: &'a BTreeMap<String, String>,
    /// The resolved scenario text (`drumdrive.scenario`).
    pub scenario: &'a str,
    /// Tables under a heading each (summary, exceedance).
    pub tables: Vec<(String, ReadTable)>,
    pub figures: &'a [FigureEntry],
}

/// The page as HTML.
pub fn page(p: &Page) -> String {
    let mut html = String::new();
    html.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    html.push_str(&format!("<title>{}</title>\n", escape(&p.title)));
    html.push_str(
        "<style>body{font-family:sans-serif;margin:2em;max-width:1300px}\
         table{border-collapse:collapse;font-size:0.85em;margin-bottom:1.5em}\
         td,th{border:1px solid #aaa;padding:2px 6px;text-align:right}\
         figure{margin:1em 0}img{width:100%;max-width:1200px;border:1px solid #ddd}\
         pre{background:#f4f4f4;padding:1em;overflow:auto}</style>\n</head>\n<body>\n",
    );
    html.push_str(&format!("<h1>{}</h1>\n", escape(&p.title)));
    for (heading, table) in &p.tables {
        html.push_str(&format!("<h2>{}</h2>\n{}", escape(heading), table_html(table)));
    }
    html.push_str("<h2>Figures</h2>\n");
    for f in p.figures {
        html.push_str(&format!(
            "<figure><img src=\"{}\" alt=\"{}\" width=\"1200\" height=\"800\"><figcaption><b>{}</b>: {} ({})</figcaption></figure>\n",
            escape(&f.file),
            escape(&f.title),
            escape(&f.title),
            escape(&f.shows),
            escape(&f.file)
        ));
    }
    html.push_str("<h2>Provenance</h2>\n<table>\n");
    for (key, value) in p.provenance {
        html.push_str(&format!(
            "<tr><th>{}</th><td>{}</td></tr>\n",
            escape(key),
            escape(value)
        ));
    }
    html.push_str("</table>\n<h2>Scenario</h2>\n");
    html.push_str(&format!("<pre>{}</pre>\n</body>\n</html>\n", escape(p.scenario)));
    html
}

/// `t` as an HTML table: floats to 6 significant digits, nulls empty.
fn table_html(t: &ReadTable) -> String {
    let names = t.column_names();
    let mut columns: Vec<Vec<String>> = Vec::with_capacity(names.len());
    for name in &names {
        let cells = match t.data_type(name) {
            Ok(DataType::Float64) => t
                .opt_f64_column(name)
                .map(|v| v.iter().map(|x| x.map_or(String::new(), sig6)).collect()),
            Ok(DataType::Int64) => t
                .opt_i64_column(name)
                .map(|v| v.iter().map(|x| x.map_or(String::new(), |x| x.to_string())).collect()),
            Ok(DataType::Utf8) => t
                .opt_utf8_column(name)
                .map(|v| v.into_iter().map(Option::unwrap_or_default).collect()),
            Ok(DataType::Boolean) => t.bool_column(name).map(|v| v.iter().map(bool::to_string).collect()),
            _ => Ok(vec![String::new(); t.num_rows()]),
        };
        columns.push(cells.unwrap_or_else(|_| vec![String::new(); t.num_rows()]));
    }
    let mut html = String::from("<table>\n<tr>");
    for name in &names {
        html.push_str(&format!("<th>{}</th>", escape(name)));
    }
    html.push_str("</tr>\n");
    for row in 0..t.num_rows() {
        html.push_str("<tr>");
        for column in &columns {
            html.push_str(&format!("<td>{}</td>", escape(&column[row])));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table>\n");
    html
}

/// `v` to 6 significant digits, as C's `%.6g` writes it (trailing zeros dropped).
pub fn sig6(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let e = format!("{v:.5e}");
    let (mantissa, exponent) = e.split_once('e').expect("{:e} has an exponent");
    let exponent: i32 = exponent.parse().expect("{:e} writes an integer exponent");
    if (-5..6).contains(&exponent) {
        let text = format!("{:.*}", (5 - exponent) as usize, v);
        trim_zeros(&text).to_owned()
    } else {
        format!("{}e{exponent}", trim_zeros(mantissa))
    }
}

/// `text` without the trailing zeros of its fraction (and the point, if nothing is left).
fn trim_zeros(text: &str) -> &str {
    match text.contains('.') {
        true => text.trim_end_matches('0').trim_end_matches('.'),
        false => text,
    }
}

/// `text` with `&`, `<`, `>` and `"` escaped.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn six_significant_digits_as_percent_g() {
        assert_eq!(sig6(320000.0), "320000");
        assert_eq!(sig6(1234567.0), "1.23457e6");
        assert_eq!(sig6(0.000123456789), "0.000123457");
        assert_eq!(sig6(-2.5), "-2.5");
        assert_eq!(sig6(1e-7), "1e-7");
    }
}
