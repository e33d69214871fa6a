//! CSV contract helpers (docs/formats.md, "CSV files"): a header row of snake_case names that
//! carry the unit, numbers written with enough digits to round-trip f64, files written atomically.

use std::io::{self, Write};
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    #[error("{path}: {message}")]
    Io { path: String, message: String },
    #[error("{path}: missing column `{column}` (header has: {header})")]
    MissingColumn {
        path: String,
        column: String,
        header: String,
    },
    #[error("{path}:{line}: column `{column}`: cannot read {value:?} as a number")]
    BadNumber {
        path: String,
        line: usize,
        column: String,
        value: String,
    },
    #[error("{path}:{line}: {message}")]
    Row {
        path: String,
        line: usize,
        message: String,
    },
}

/// A table of named columns of text cells, as read from a CSV file.
#[derive(Debug, Clone)]
pub struct Table {
    pub path: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
    /// Line in the file of each row (comment lines and blank lines counted).
    pub lines: Vec<usize>,
}

impl Table {
    /// Reads a CSV file (`-` for standard input).
    pub fn read(path: &Path) -> Result<Table, CsvError> {
        let name = path.display().to_string();
        let text = if name == "-" {
            io::read_to_string(io::stdin())
        } else {
            std::fs::read_to_string(path)
        }
        .map_err(|e| CsvError::Io {
            path: name.clone(),
            message: e.to_string(),
        })?;
        Table::parse(&text, &name)
    }

    pub fn parse(text: &str, name: &str) -> Result<Table, CsvError> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let io_err = |e: csv::Error| CsvError::Io {
            path: name.to_string(),
            message: e.to_string(),
        };
        let header: Vec<String> = rdr
            .headers()
            .map_err(io_err)?
            .iter()
            .map(str::to_string)
            .collect();
        let mut rows = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(io_err)?;
            rows.push(rec.iter().map(str::to_string).collect());
        }
        // The csv reader's own line numbers lose count across comment lines. Rows are one line
        // each in these files: the lines that are neither blank nor comments, after the header.
        let mut lines: Vec<usize> = text
            .lines()
            .enumerate()
            .filter(|(_, l)| {
                let t = l.trim();
                !t.is_empty() && !t.starts_with('#')
            })
            .map(|(k, _)| k + 1)
            .skip(1)
            .collect();
        if lines.len() != rows.len() {
            // A quoted cell spans lines: no line numbers rather than wrong ones.
            lines.clear();
        }
        Ok(Table {
            path: name.to_string(),
            header,
            rows,
            lines,
        })
    }

    pub fn column_index(&self, column: &str) -> Result<usize, CsvError> {
        self.header
            .iter()
            .position(|h| h == column)
            .ok_or_else(|| CsvError::MissingColumn {
                path: self.path.clone(),
                column: column.to_string(),
                header: self.header.join(", "),
            })
    }

    pub fn has_column(&self, column: &str) -> bool {
        self.header.iter().any(|h| h == column)
    }

    /// Line in the file of data row `i`, as an editor numbers it (comment and blank lines
    /// counted); for a file with cells over several lines, the row's place after the header.
    pub fn line_of(&self, i: usize) -> usize {
        self.lines.get(i).copied().unwrap_or(i + 2)
    }

    /// A numeric column; empty cells and non-numbers are errors naming the line.
    pub fn f64_column(&self, column: &str) -> Result<Vec<f64>, CsvError> {
        self.cells(column, |i, cell| self.number(i, column, cell))
    }

    /// Row i's cell as a finite number. Rust parses "NaN" and "inf": a stage never takes them
    /// as data.
    fn number(&self, i: usize, column: &str, cell: &str) -> Result<f64, CsvError> {
        match cell.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(CsvError::BadNumber {
                path: self.path.clone(),
                line: self.line_of(i),
                column: column.to_string(),
                value: cell.to_string(),
            }),
        }
    }

    /// `f(row, cell)` over a column's cells (an absent cell reads as empty).
    fn cells<T>(
        &self,
        column: &str,
        f: impl Fn(usize, &str) -> Result<T, CsvError>,
    ) -> Result<Vec<T>, CsvError> {
        let c = self.column_index(column)?;
        self.rows
            .iter()
            .enumerate()
            .map(|(i, r)| f(i, r.get(c).map(String::as_str).unwrap_or("")))
            .collect()
    }

    /// A text column.
    pub fn str_column(&self, column: &str) -> Result<Vec<String>, CsvError> {
        let c = self.column_index(column)?;
        Ok(self
            .rows
            .iter()
            .map(|r| r.get(c).cloned().unwrap_or_default())
            .collect())
    }
}

/// Writes to standard output through `fill`, buffered; a reader that stops early (`| head`)
/// is not an error. For the stages' `--dump` of a binary file as its CSV twin.
pub fn write_stdout(fill: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> io::Result<()> {
    let mut out = io::BufWriter::new(io::stdout().lock());
    match fill(&mut out).and_then(|()| out.flush()) {
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(()),
        r => r,
    }
}

/// Writes one CSV row of numbers in shortest round-trip form.
pub fn write_row(w: &mut dyn Write, values: &[f64]) -> io::Result<()> {
    let mut first = true;
    for v in values {
        if !first {
            w.write_all(b",")?;
        }
        first = false;
        write!(w, "{v}")?;
    }
    w.write_all(b"\n")
}

/// Writes a whole numeric table atomically: a header and rows.
pub fn write_table(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> io::Result<()> {
    crate::atomic::write_atomic(path, |w| {
        writeln!(w, "{}", header.join(","))?;
        for r in rows {
            write_row(w, r)?;
        }
        Ok(())
    })
}

/// Writes one named record (`name,value` pairs as a one-row table) of mixed cells atomically.
pub fn write_record(path: &Path, fields: &[(&str, String)]) -> io::Result<()> {
    crate::atomic::write_atomic(path, |w| {
        let names: Vec<&str> = fields.iter().map(|f| f.0).collect();
        let values: Vec<&str> = fields.iter().map(|f| f.1.as_str()).collect();
        writeln!(w, "{}", names.join(","))?;
        writeln!(w, "{}", values.join(","))
    })
}

/// A `quantity,value` table: one row per named quantity, the name carrying the unit
/// (`heave_amplitude_m`). Used by `motion.csv`.
#[derive(Debug, Clone)]
pub struct Quantities {
    pub path: String,
    pub rows: Vec<(String, String)>,
}

impl Quantities {
    pub fn read(path: &Path) -> Result<Quantities, CsvError> {
        let t = Table::read(path)?;
        let names = t.str_column("quantity")?;
        let values = t.str_column("value")?;
        Ok(Quantities {
            path: t.path,
            rows: names.into_iter().zip(values).collect(),
        })
    }

    pub fn get(&self, name: &str) -> Option<&str> {
        self.rows.iter().find(|r| r.0 == name).map(|r| r.1.as_str())
    }

    /// A numeric quantity; a missing row or an empty value is None, a non-number or a
    /// non-finite number ("NaN", "-inf") an error.
    pub fn f64(&self, name: &str) -> Result<Option<f64>, CsvError> {
        match self.get(name) {
            None | Some("") => Ok(None),
            Some(v) => match v.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(Some(x)),
                _ => Err(CsvError::BadNumber {
                    path: self.path.clone(),
                    line: self.rows.iter().position(|r| r.0 == name).unwrap() + 2,
                    column: name.to_string(),
                    value: v.to_string(),
                }),
            },
        }
    }

    /// Writes the table to `out`; the names may be `&str` or `String` (names built at run
    /// time, as motion's per point).
    pub fn write<K: AsRef<str>>(rows: &[(K, String)], out: &mut dyn Write) -> io::Result<()> {
        writeln!(out, "quantity,value")?;
        for (k, v) in rows {
            writeln!(out, "{},{v}", k.as_ref())?;
        }
        Ok(())
    }
}

impl Table {
    /// A numeric column where empty cells are None (missing values); a cell that is not a finite
    /// number is an error naming its line.
    pub fn f64_column_opt(&self, column: &str) -> Result<Vec<Option<f64>>, CsvError> {
        self.cells(column, |i, cell| {
            if cell.is_empty() {
                Ok(None)
            } else {
                self.number(i, column, cell).map(Some)
            }
        })
    }

    /// [`f64_column_opt`](Self::f64_column_opt) with the empty cells as NaN (a gauge in the air),
    /// for arithmetic that skips them.
    pub fn f64_column_nan(&self, column: &str) -> Result<Vec<f64>, CsvError> {
        Ok(self
            .f64_column_opt(column)?
            .into_iter()
            .map(|v| v.unwrap_or(f64::NAN))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_line_an_editor_shows() {
        let text = "# a comment\nx_m,y_m\n# another\n1,2\n\n# third\n3,oops\n4,NaN\n";
        let t = Table::parse(text, "t.csv").unwrap();
        assert_eq!(t.lines, [4, 7, 8]);
        let e = t.f64_column("y_m").unwrap_err().to_string();
        assert!(e.starts_with("t.csv:7:") && e.contains("oops"), "{e}");
        let t = Table::parse("x_m\n1\ninf\n", "u.csv").unwrap();
        let e = t.f64_column("x_m").unwrap_err().to_string();
        assert!(e.starts_with("u.csv:3:") && e.contains("inf"), "{e}");
        let t = Table::parse("x_m\n1\n\"\"\n-inf\n", "v.csv").unwrap();
        let e = t.f64_column_opt("x_m").unwrap_err().to_string();
        assert!(e.starts_with("v.csv:4:") && e.contains("-inf"), "{e}");
        let q = Quantities {
            path: "motion.csv".into(),
            rows: vec![("a_m".into(), "-inf".into()), ("b_m".into(), "".into())],
        };
        assert!(q.f64("a_m").is_err() && q.f64("b_m").unwrap().is_none());
    }
}
