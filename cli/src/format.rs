//! One output convention for every command that computes (`--format json|csv|table`, README
//! "Output formats"). A command builds one JSON document: its results, `inputs` (the flags
//! as typed values: arrays, numbers, lower-case choice names) and `units`, a unit for every
//! numeric field under its name (the field's path without array indices, `freq.G` for each
//! `freq[k].G`; a complex `{re, im}` has its field's unit). This module renders it:
//!
//! - `json`: the document (compact, or indented with `--pretty`);
//! - `csv`: the results in long form, `quantity,index,value,unit`, one row per number or
//!   text; `index` is the 1-based position in the field's arrays (`2,1` for M₂₁, `3,1,2`
//!   for the third frequency's G₁₂), empty for a scalar; numbers in shortest round-trip form;
//! - `table`: Markdown, the inputs on one line, then one row per field (vectors and matrices
//!   inline, six significant digits) and one table per list of records.

use crate::{CliError, console};
use clap::{Args, ValueEnum};
use flexjoint_runtime::csv::{Cell, number};
use serde_json::{Map, Value};
use std::fmt::Write;

/// How a command writes its result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// One JSON document: results, `inputs` and `units`.
    Json,
    /// Long-form CSV: quantity,index,value,unit.
    Csv,
    /// Markdown for reading.
    Table,
}

impl Format {
    pub fn as_str(self) -> &'static str {
        match self {
            Format::Json => "json",
            Format::Csv => "csv",
            Format::Table => "table",
        }
    }
}

/// `--format` and `--pretty`, flattened into every computing command's flags.
#[derive(Args, Debug, Clone, Default)]
pub struct FormatArgs {
    /// Output format: json (results, inputs and a unit per field), csv (long form:
    /// quantity,index,value,unit) or table (Markdown). Default: the command's own (its help
    /// says which).
    #[arg(long, value_enum)]
    pub format: Option<Format>,
    /// Indent the JSON (only with --format json).
    #[arg(long)]
    pub pretty: bool,
}

impl FormatArgs {
    /// The format asked for, or the command's `default`; `--pretty` outside JSON is refused
    /// (a flag that would do nothing).
    pub fn resolve(&self, default: Format) -> Result<Format, CliError> {
        let f = self.format.unwrap_or(default);
        if self.pretty && f != Format::Json {
            return Err(CliError::Usage(format!(
                "--pretty indents JSON; it does nothing with --format {}",
                f.as_str()
            )));
        }
        Ok(f)
    }
}

/// A command-line choice as the command line spells it (`q`, `ejm`, `relative-damped`): how
/// `inputs` echoes an enum.
pub fn choice<T: ValueEnum>(v: &T) -> Value {
    v.to_possible_value().map_or(Value::Null, |p| Value::from(p.get_name()))
}

/// `inputs` from (flag name, value) pairs, leaving out the flags not given.
pub fn inputs<const K: usize>(pairs: [(&str, Option<Value>); K]) -> Value {
    Value::Object(
        pairs
            .into_iter()
            .filter_map(|(k, v)| v.map(|v| (k.to_string(), v)))
            .collect(),
    )
}

/// Gives every numeric leaf under `doc[field]` the unit `unit` (a result keyed by names, such
/// as bench's `functions.M.ns_median`).
pub fn units_under(doc: &mut Value, field: &str, unit: &str) {
    let mut all = Vec::new();
    if let Some(v) = doc.get(field) {
        leaves(field, &mut Vec::new(), v, &mut all);
    }
    let paths: Vec<String> = all
        .into_iter()
        .filter(|(_, _, v)| v.is_number())
        .map(|(p, _, _)| p)
        .collect();
    for p in paths {
        doc["units"][p] = unit.into();
    }
}

/// Writes `doc` to stdout in `format`.
pub fn emit(doc: &Value, format: Format, pretty: bool) -> Result<(), CliError> {
    match format {
        Format::Json => console::json(doc, pretty),
        Format::Csv => console::print(&csv(doc)),
        Format::Table => console::print(&table(doc)),
    }
}

/// The fields that are results (not `inputs`, not `units`).
fn results(doc: &Value) -> impl Iterator<Item = (&String, &Value)> {
    doc.as_object()
        .into_iter()
        .flat_map(Map::iter)
        .filter(|(k, _)| k.as_str() != "inputs" && k.as_str() != "units")
}

/// The unit of the field at `path` (`freq.G`, `G.re` → `G`'s), or "" for text.
fn unit_of<'a>(doc: &'a Value, path: &str) -> &'a str {
    let units = &doc["units"];
    let base = path
        .strip_suffix(".re")
        .or_else(|| path.strip_suffix(".im"))
        .unwrap_or(path);
    units[base].as_str().unwrap_or("")
}

/// Every leaf under `v` as (path without indices, 1-based indices, value).
fn leaves<'v>(path: &str, index: &mut Vec<usize>, v: &'v Value, out: &mut Vec<(String, Vec<usize>, &'v Value)>) {
    match v {
        Value::Array(items) => {
            for (k, item) in items.iter().enumerate() {
                index.push(k + 1);
                leaves(path, index, item, out);
                index.pop();
            }
        }
        Value::Object(fields) => {
            for (key, item) in fields {
                leaves(&format!("{path}.{key}"), index, item, out);
            }
        }
        leaf => out.push((path.to_string(), index.clone(), leaf)),
    }
}

fn cell(v: &Value) -> Cell {
    match v {
        Value::Number(n) => n.as_f64().map_or(Cell::Empty, Cell::Num),
        Value::String(s) => Cell::Text(s.clone()),
        Value::Bool(b) => Cell::Bool(*b),
        _ => Cell::Empty,
    }
}

/// The results in long form.
pub fn csv(doc: &Value) -> String {
    let mut all = Vec::new();
    for (name, v) in results(doc) {
        leaves(name, &mut Vec::new(), v, &mut all);
    }
    let rows = all.into_iter().map(|(path, index, v)| {
        let index = index.iter().map(usize::to_string).collect::<Vec<_>>().join(",");
        let unit = if v.is_number() { unit_of(doc, &path) } else { "" };
        vec![
            Cell::Text(path.clone()),
            Cell::Text(index),
            cell(v),
            Cell::Text(unit.to_string()),
        ]
    });
    flexjoint_runtime::csv::to_string(&["quantity", "index", "value", "unit"], rows)
}

/// A number to six significant digits, shortest form (`0.964040`, not `0.96403994670`).
pub fn short(v: f64) -> String {
    if !v.is_finite() {
        return number(v);
    }
    number(format!("{v:.5e}").parse().unwrap_or(v))
}

/// A value inline: numbers to six digits, arrays in brackets, complex as `a+bj`.
fn inline(v: &Value) -> String {
    match v {
        Value::Number(n) => n.as_f64().map_or_else(String::new, short),
        Value::String(s) => markdown_cell(s),
        Value::Bool(b) => b.to_string(),
        Value::Array(items) => format!("[{}]", items.iter().map(inline).collect::<Vec<_>>().join(", ")),
        Value::Object(o) if o.len() == 2 && o.contains_key("re") && o.contains_key("im") => {
            let (re, im) = (o["re"].as_f64().unwrap_or(0.0), o["im"].as_f64().unwrap_or(0.0));
            let sign = if im < 0.0 { '-' } else { '+' };
            format!("{}{sign}{}j", short(re), short(im.abs()))
        }
        Value::Object(o) => o
            .iter()
            .map(|(k, v)| format!("{} {}", markdown_cell(k), inline(v)))
            .collect::<Vec<_>>()
            .join(", "),
        Value::Null => String::new(),
    }
}

/// Text in a Markdown cell: terminal-safe, `|` escaped.
fn markdown_cell(s: &str) -> String {
    console::escape(s).replace('|', "\\|")
}

pub fn with_unit(name: &str, unit: &str) -> String {
    if unit.is_empty() {
        markdown_cell(name)
    } else {
        format!("{} [{}]", markdown_cell(name), markdown_cell(unit))
    }
}

/// A list whose items are all objects: a table of its own.
fn records(v: &Value) -> Option<&Vec<Value>> {
    v.as_array()
        .filter(|items| !items.is_empty() && items.iter().all(Value::is_object))
}

/// The document as Markdown.
pub fn table(doc: &Value) -> String {
    let mut s = String::new();
    if let Some(inputs) = doc["inputs"].as_object() {
        let line = inputs
            .iter()
            .map(|(k, v)| format!("{k} {}", inline(v)))
            .collect::<Vec<_>>()
            .join(", ");
        let _ = writeln!(s, "inputs: {}\n", console::escape(&line));
    }
    let (lists, fields): (Vec<_>, Vec<_>) = results(doc).partition(|(_, v)| records(v).is_some());
    if !fields.is_empty() {
        let _ = writeln!(s, "| quantity | value | unit |\n|---|---|---|");
        for (name, v) in fields {
            let unit = unit_of(doc, name);
            let _ = writeln!(
                s,
                "| {} | {} | {} |",
                markdown_cell(name),
                inline(v),
                markdown_cell(unit)
            );
        }
    }
    for (name, v) in lists {
        let items = records(v).map(Vec::as_slice).unwrap_or_default();
        let mut columns: Vec<&String> = Vec::new();
        for item in items {
            for key in item.as_object().into_iter().flat_map(Map::keys) {
                if !columns.contains(&key) {
                    columns.push(key);
                }
            }
        }
        let header: Vec<String> = columns
            .iter()
            .map(|c| with_unit(c, unit_of(doc, &format!("{name}.{c}"))))
            .collect();
        let _ = writeln!(s, "\n{}:\n\n| {} |", markdown_cell(name), header.join(" | "));
        let _ = writeln!(s, "|{}", "---|".repeat(columns.len()));
        for item in items {
            let cells: Vec<String> = columns.iter().map(|c| inline(&item[c.as_str()])).collect();
            let _ = writeln!(s, "| {} |", cells.join(" | "));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn doc() -> Value {
        json!({
            "inputs": {"robot": "a|b", "q": [0.1, 0.2]},
            "M": [[1.0, 0.5], [0.5, 2.0]],
            "backend": "compiled",
            "freq": [{"omega": 0.01, "G": [{"re": 1.0, "im": -2.0}]}],
            "units": {"q": "rad", "M": "kg m²", "freq.omega": "rad/s", "freq.G": "rad/(N m)"},
        })
    }

    #[test]
    fn csv_is_long_form_with_units_and_indices() {
        let text = csv(&doc());
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "quantity,index,value,unit");
        assert!(lines.contains(&"M,\"2,1\",0.5,kg m²"), "{text}");
        assert!(lines.contains(&"backend,,compiled,"), "{text}");
        assert!(lines.contains(&"freq.G.im,\"1,1\",-2,rad/(N m)"), "{text}");
        assert!(lines.contains(&"freq.omega,1,0.01,rad/s"), "{text}");
        assert!(!text.contains("inputs"));
    }

    #[test]
    fn table_renders_fields_and_records_with_escaped_text() {
        let text = table(&doc());
        assert!(text.starts_with("inputs: robot a\\|b, q [0.1, 0.2]"), "{text}");
        assert!(text.contains("| M | [[1, 0.5], [0.5, 2]] | kg m² |"), "{text}");
        assert!(text.contains("| omega [rad/s] | G [rad/(N m)] |"), "{text}");
        assert!(text.contains("| 0.01 | [1-2j] |"), "{text}");
        assert_eq!(short(0.96403994670), "0.96404");
    }

    #[test]
    fn pretty_outside_json_is_refused() {
        let a = FormatArgs {
            format: Some(Format::Csv),
            pretty: true,
        };
        assert!(a.resolve(Format::Json).is_err());
        assert_eq!(FormatArgs::default().resolve(Format::Table).unwrap(), Format::Table);
    }
}
