//! Probe and table output as CSV. Values use Rust's `{}` for f64, which round-trips exactly.

use std::fmt::Write as _;
use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::Path;

use crate::output::atomic::write_atomic;

/// Appends one row per call and flushes it, so a killed run leaves a file that ends at the
/// last complete row.
#[derive(Debug)]
pub struct CsvWriter {
    file: File,
    columns: usize,
    line: String,
    rows: u64,
}

impl CsvWriter {
    /// Creates (truncating) `path` and writes the header row.
    pub fn create(path: &Path, header: &[&str]) -> io::Result<Self> {
        let mut file = File::create(path)?;
        let mut line = String::new();
        header_line(&mut line, header);
        file.write_all(line.as_bytes())?;
        file.flush()?;
        Ok(Self {
            file,
            columns: header.len(),
            line,
            rows: 0,
        })
    }

    /// Reopens `path` written by `create` with the same header, keeping its first `rows` data
    /// rows (a restart drops what was written after its checkpoint), and appends from there.
    pub fn resume(path: &Path, header: &[&str], rows: u64) -> io::Result<Self> {
        let text = std::fs::read_to_string(path)?;
        let mut head = String::new();
        header_line(&mut head, header);
        let damaged = |what: String| io::Error::new(io::ErrorKind::InvalidData, what);
        if !text.starts_with(&head) {
            return Err(damaged(format!(
                "{} does not start with the header {}",
                path.display(),
                head.trim_end()
            )));
        }
        let body = &text[head.len()..];
        let mut end = 0;
        for n in 0..rows {
            match body[end..].find('\n') {
                Some(k) => end += k + 1,
                None => {
                    return Err(damaged(format!(
                        "{} has {n} complete rows; the checkpoint expects {rows}",
                        path.display()
                    )));
                }
            }
        }
        write_atomic(path, format!("{head}{}", &body[..end]).as_bytes())?;
        let file = OpenOptions::new().append(true).open(path)?;
        Ok(Self {
            file,
            columns: header.len(),
            line: String::new(),
            rows,
        })
    }

    /// Data rows written so far (including those kept by `resume`).
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Appends one row; its length must match the header.
    pub fn row(&mut self, values: &[f64]) -> io::Result<()> {
        check_width(values.len(), self.columns)?;
        self.line.clear();
        value_line(&mut self.line, values);
        // One write call per row, unbuffered, so rows are never split across flushes.
        self.file.write_all(self.line.as_bytes())?;
        self.file.flush()?;
        self.rows += 1;
        Ok(())
    }
}

/// Writes a whole table atomically.
pub fn write_table(path: &Path, header: &[&str], rows: &[Vec<f64>]) -> io::Result<()> {
    let mut text = String::new();
    header_line(&mut text, header);
    for row in rows {
        check_width(row.len(), header.len())?;
        value_line(&mut text, row);
    }
    write_atomic(path, text.as_bytes())
}

fn check_width(got: usize, want: usize) -> io::Result<()> {
    if got == want {
        Ok(())
    } else {
        Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("CSV row has {got} values for {want} columns"),
        ))
    }
}

fn header_line(out: &mut String, header: &[&str]) {
    for (k, name) in header.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        // RFC 4180 quoting, so odd column names cannot shift columns.
        if name.contains([',', '"', '\n', '\r']) {
            out.push('"');
            out.push_str(&name.replace('"', "\"\""));
            out.push('"');
        } else {
            out.push_str(name);
        }
    }
    out.push('\n');
}

fn value_line(out: &mut String, values: &[f64]) {
    for (k, v) in values.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        let _ = write!(out, "{v}");
    }
    out.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("isph-csv-{name}-{}.csv", std::process::id()))
    }

    #[test]
    fn rows_are_flushed_and_round_trip() {
        let path = temp("probe");
        let mut w = CsvWriter::create(&path, &["t", "eta, m", "say \"hi\""]).unwrap();
        let row = [0.1 + 0.2, -1e-300, f64::MAX];
        w.row(&row).unwrap();
        // Read while the writer is still open: the row must already be on disk.
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next().unwrap(), "t,\"eta, m\",\"say \"\"hi\"\"\"");
        let back: Vec<f64> = lines
            .next()
            .unwrap()
            .split(',')
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(back, row);
        assert!(text.ends_with('\n'));
        assert_eq!(
            w.row(&[1.0]).unwrap_err().kind(),
            io::ErrorKind::InvalidInput
        );
        drop(w);
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn table_is_written_whole() {
        let path = temp("table");
        write_table(&path, &["x", "y"], &[vec![1.0, 2.5], vec![3.0, -4.0]]).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "x,y\n1,2.5\n3,-4\n"
        );
        assert!(write_table(&path, &["x"], &[vec![1.0, 2.0]]).is_err());
        // The failed write must not have touched the existing file.
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "x,y\n1,2.5\n3,-4\n"
        );
        std::fs::remove_file(&path).unwrap();
    }
}
