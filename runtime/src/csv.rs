//! The one CSV writer of every file flexjoint writes (the study's tables and `metrics.csv`,
//! the robustness files, `analyze --csv`, the `simulate` log): RFC 4180 quoting by the
//! `csv` crate, numbers in shortest round-trip form, and text cells that a spreadsheet
//! would run as a formula (a leading `=`, `+`, `-`, `@`, tab or carriage return) prefixed
//! with `'` (OWASP's CSV-injection rule). Numbers are never altered: only text is.

use std::borrow::Cow;
use std::io;

/// One cell, typed: text is neutralised, numbers are written exactly.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    Text(String),
    Num(f64),
    Int(i64),
    Bool(bool),
    Empty,
}

impl From<&str> for Cell {
    fn from(s: &str) -> Self {
        Cell::Text(s.to_string())
    }
}
impl From<String> for Cell {
    fn from(s: String) -> Self {
        Cell::Text(s)
    }
}
impl From<f64> for Cell {
    fn from(v: f64) -> Self {
        Cell::Num(v)
    }
}
impl From<usize> for Cell {
    fn from(v: usize) -> Self {
        Cell::Int(i64::try_from(v).unwrap_or(i64::MAX))
    }
}
impl From<bool> for Cell {
    fn from(v: bool) -> Self {
        Cell::Bool(v)
    }
}
impl From<Option<f64>> for Cell {
    fn from(v: Option<f64>) -> Self {
        v.map_or(Cell::Empty, Cell::Num)
    }
}

/// A number as the CSV files write it: the shortest text that reads back to the same f64
/// (`1`, `0.1`, `0.30000000000000004`, `4.95e-5`, `1e16`), positional unless the exponent
/// form is shorter; `inf`, `-inf`, `NaN` as such; zero as `0`.
pub fn number(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let plain = format!("{v}");
    if !v.is_finite() {
        return plain;
    }
    let exponent = format!("{v:e}");
    if exponent.len() < plain.len() { exponent } else { plain }
}

/// Text that a spreadsheet would evaluate (`=HYPERLINK(…)`, `+1`, `-2+3`, `@SUM`) prefixed
/// with `'`, so that it shows as text; anything else unchanged.
pub fn neutralize(text: &str) -> Cow<'_, str> {
    if text.starts_with(['=', '+', '-', '@', '\t', '\r']) {
        Cow::Owned(format!("'{text}"))
    } else {
        Cow::Borrowed(text)
    }
}

impl Cell {
    fn text(&self) -> Cow<'_, str> {
        match self {
            Cell::Text(s) => neutralize(s),
            Cell::Num(v) => Cow::Owned(number(*v)),
            Cell::Int(v) => Cow::Owned(v.to_string()),
            Cell::Bool(b) => Cow::Borrowed(if *b { "true" } else { "false" }),
            Cell::Empty => Cow::Borrowed(""),
        }
    }
}

/// A CSV stream: a header, then rows of as many cells.
pub struct Writer<W: io::Write> {
    inner: csv::Writer<W>,
}

fn to_io(e: csv::Error) -> io::Error {
    match e.into_kind() {
        csv::ErrorKind::Io(e) => e,
        other => io::Error::other(format!("{other:?}")),
    }
}

impl<W: io::Write> Writer<W> {
    /// Starts the stream with its header (fixed column names, written as given).
    pub fn new(out: W, header: &[&str]) -> io::Result<Self> {
        let mut inner = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(out);
        inner.write_record(header).map_err(to_io)?;
        Ok(Writer { inner })
    }

    /// One row; its cell count must be the header's (the csv crate checks it).
    pub fn row<I: IntoIterator<Item = Cell>>(&mut self, cells: I) -> io::Result<()> {
        let cells: Vec<Cell> = cells.into_iter().collect();
        self.inner
            .write_record(cells.iter().map(|c| c.text().into_owned()))
            .map_err(to_io)
    }

    pub fn into_inner(self) -> io::Result<W> {
        self.inner.into_inner().map_err(|e| e.into_error())
    }
}

/// A whole CSV file as text.
pub fn to_string(header: &[&str], rows: impl IntoIterator<Item = Vec<Cell>>) -> String {
    let run = || -> io::Result<Vec<u8>> {
        let mut w = Writer::new(Vec::new(), header)?;
        for r in rows {
            w.row(r)?;
        }
        w.into_inner()
    };
    // Writing to memory fails only on a row of the wrong length, a programming error that
    // the tests catch; the text so far is still returned.
    String::from_utf8(run().unwrap_or_default()).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_neutralizes_text_and_round_trips_numbers() {
        let text = to_string(
            &["robot", "x"],
            vec![
                vec![Cell::from("a,b\n\"c\""), Cell::from(0.1)],
                vec![Cell::from("=HYPERLINK(\"x\")"), Cell::from(-2.5)],
                vec![Cell::from("-1"), Cell::Num(1e-7)],
            ],
        );
        assert_eq!(
            text,
            "robot,x\n\"a,b\n\"\"c\"\"\",0.1\n\"'=HYPERLINK(\"\"x\"\")\",-2.5\n'-1,1e-7\n"
        );
        for v in [
            0.1,
            1.0,
            0.30000000000000004,
            1e-300,
            1.7976931348623157e308,
            -3e-6,
            123456.75,
        ] {
            assert_eq!(number(v).parse::<f64>().unwrap(), v);
        }
        assert_eq!(number(1.0), "1");
        assert_eq!(number(4.951622186316337e-5), "4.951622186316337e-5");
        assert_eq!(number(123456.0), "123456");
        assert_eq!(number(1e16), "1e16");
        assert_eq!(number(-0.0), "0");
    }
}
