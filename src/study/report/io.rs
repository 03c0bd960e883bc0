//! Atomic output: every file of a report is staged beside its final name in
//! one [`OutputSet`] and renamed when the whole
//! report is ready, so a report that fails or is interrupted leaves no file
//! of it (and the previous report as it was).
//! The figures are drawn and saved by [`crate::draw`] ([`crate::draw::Figure`],
//! [`crate::draw::save_figure`]).

use std::path::Path;

use crate::study::StudyError;

type Result<T, E = StudyError> = std::result::Result<T, E>;

use crate::report::OutputSet;
pub use crate::report::write_atomic;

/// A CSV table: a header and rows of already formatted fields.
#[derive(Clone, Debug, Default)]
pub struct Csv {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

impl Csv {
    /// An empty table with these columns.
    pub fn new(header: &[&str]) -> Csv {
        Csv {
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Append a row.
    #[track_caller]
    pub fn push(&mut self, row: Vec<String>) {
        assert_eq!(row.len(), self.header.len(), "csv row of the wrong length");
        self.rows.push(row);
    }

    /// Write the table to `dir/name` atomically; returns `name`.
    pub fn write(&self, dir: &Path, name: &str) -> Result<String> {
        let mut set = OutputSet::new();
        self.stage(&mut set, dir, name)?;
        set.commit()?;
        Ok(name.to_string())
    }

    /// Stage the table as `dir/name` in `set` (it lands when the set
    /// commits); returns `name`.
    pub fn stage(&self, set: &mut OutputSet, dir: &Path, name: &str) -> Result<String> {
        set.file(&dir.join(name), |w| {
            let mut c = csv::Writer::from_writer(w);
            c.write_record(&self.header)?;
            for r in &self.rows {
                c.write_record(r)?;
            }
            c.flush()?;
            Ok(())
        })?;
        Ok(name.to_string())
    }
}

/// A number for a CSV or a table: shortest round-trip form; empty for NaN.
pub fn num(v: f64) -> String {
    if v.is_nan() {
        String::new()
    } else {
        format!("{v}")
    }
}
