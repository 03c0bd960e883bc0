//! Reading Matrix Market files (the writer is [`crate::report::write_mtx`]).
//!
//! Reads `%%MatrixMarket matrix coordinate {real|integer}
//! {general|symmetric|skew-symmetric}` and `%%MatrixMarket matrix array
//! {real|integer} {general|symmetric|skew-symmetric}` (NIST's format, as
//! written by scipy, Julia, MATLAB and `isopile export`; scipy writes every
//! symmetric square array, a 1x1 right-hand side among them, as a
//! symmetric array). Symmetric and skew-symmetric files store one
//! triangle; the reader expands it, so a [`SparseMatrix`] or
//! [`DenseMatrix`] always holds every entry. Duplicate entries of a general file are summed (as scipy
//! does).
//!
//! Every error names the line and the offending text. Nothing is allocated
//! in proportion to a size in the header before the data are there: the
//! entries are collected as they are read, and a dimension larger than the
//! number of entries present (an empty row or column) is caught before any
//! per-column array is built. The file is streamed, line by line: a line
//! longer than [`MAX_LINE`] bytes and a NUL byte in the first MiB (binary
//! data, `/dev/zero`) are refused at once, so a file that is not a Matrix
//! Market file costs no memory; there is no limit on the size of the file.

use std::io::{BufRead, Read};

use crate::math::Real;

/// Largest dimension accepted (rows or columns): $2^{31} - 1$, the index
/// range of METIS and of most readers of the format.
pub const MAX_DIM: usize = i32::MAX as usize;

/// Longest line accepted, in bytes (line end included): 1 MiB. A Matrix
/// Market file holds one entry per line, a few dozen bytes.
pub const MAX_LINE: usize = 1 << 20;

/// A NUL byte among this many first bytes of a file means binary data (the
/// same guard as the other readers of isopile).
const NUL_WINDOW: u64 = 1 << 20;

/// Which triangle a coordinate file stores.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Symmetry {
    /// Every entry is stored.
    General,
    /// $a_{ji} = a_{ij}$; the file stores $i \ge j$.
    Symmetric,
    /// $a_{ji} = -a_{ij}$; the file stores $i > j$.
    SkewSymmetric,
}

/// A sparse matrix read from a coordinate file, every entry present
/// (0-based, duplicates not yet summed).
#[derive(Clone, Debug, PartialEq)]
pub struct SparseMatrix {
    /// Rows.
    pub nrows: usize,
    /// Columns.
    pub ncols: usize,
    /// What the header said.
    pub symmetry: Symmetry,
    /// `(row, col, value)`, both triangles for (skew-)symmetric files.
    pub entries: Vec<(usize, usize, Real)>,
}

/// A dense matrix read from an array file (column-major).
#[derive(Clone, Debug, PartialEq)]
pub struct DenseMatrix {
    /// Rows.
    pub nrows: usize,
    /// Columns.
    pub ncols: usize,
    /// `values[i + nrows * j]`.
    pub values: Vec<Real>,
}

/// A Matrix Market file: coordinate (sparse) or array (dense).
#[derive(Clone, Debug, PartialEq)]
pub enum MatrixMarket {
    /// `coordinate`.
    Sparse(SparseMatrix),
    /// `array`.
    Dense(DenseMatrix),
}

/// What is wrong with a Matrix Market file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MmError {
    /// Reading failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A NUL byte near the start: binary data, not a text file.
    #[error("binary data (a NUL byte at offset {offset}), not a text file")]
    Binary {
        /// Byte offset of the NUL.
        offset: u64,
    },
    /// A line longer than [`MAX_LINE`].
    #[error("line {line} is longer than 1 MiB: not a Matrix Market file")]
    LineTooLong {
        /// 1-based line number.
        line: usize,
    },
    /// A line that is not UTF-8.
    #[error("line {line} is not UTF-8 text: not a Matrix Market file")]
    NotUtf8 {
        /// 1-based line number.
        line: usize,
    },
    /// The file does not start with a `%%MatrixMarket` header.
    #[error(
        "line 1: not a Matrix Market file: expected a header such as `%%MatrixMarket matrix \
         coordinate real general` (coordinate or array; real or integer; general, symmetric or \
         skew-symmetric), got {0:?}"
    )]
    NoHeader(String),
    /// A header this reader does not handle.
    #[error("line 1: unsupported Matrix Market header {header:?}: {why}")]
    Unsupported {
        /// The header line.
        header: String,
        /// What is not supported.
        why: &'static str,
    },
    /// A line that does not parse.
    #[error("line {line}: {what}, got {text:?}")]
    Parse {
        /// 1-based line number.
        line: usize,
        /// What was expected.
        what: String,
        /// The text found.
        text: String,
    },
    /// Fewer entries than the header declares.
    #[error(
        "truncated: the header (line {size_line}) declares {declared} entries, the file has {found}"
    )]
    Truncated {
        /// Line of the size line.
        size_line: usize,
        /// Declared entries.
        declared: usize,
        /// Entries found.
        found: usize,
    },
}

fn parse_err(line: usize, what: impl Into<String>, text: &str) -> MmError {
    MmError::Parse {
        line,
        what: what.into(),
        text: text.chars().take(80).collect(),
    }
}

/// The lines of a Matrix Market file, read one at a time into one buffer,
/// each at most [`MAX_LINE`] bytes, with no NUL byte in the first
/// [`NUL_WINDOW`] bytes.
struct Lines<R> {
    r: R,
    /// Number of the line last read (1-based).
    number: usize,
    /// Bytes read so far.
    offset: u64,
    /// The line last read, without its end (`\n` or `\r\n`).
    line: String,
}

impl<R: BufRead> Lines<R> {
    fn new(r: R) -> Self {
        Self {
            r,
            number: 0,
            offset: 0,
            line: String::new(),
        }
    }

    /// Read the next line into `self.line`; false at the end of the file.
    fn advance(&mut self) -> Result<bool, MmError> {
        let mut buf = std::mem::take(&mut self.line).into_bytes();
        buf.clear();
        let read = loop {
            match (&mut self.r)
                .take(MAX_LINE as u64 + 1)
                .read_until(b'\n', &mut buf)
            {
                Ok(k) => break k,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e.into()),
            }
        };
        if read == 0 {
            return Ok(false);
        }
        self.number += 1;
        if self.offset < NUL_WINDOW {
            let look = (NUL_WINDOW - self.offset).min(buf.len() as u64) as usize;
            if let Some(z) = buf[..look].iter().position(|&c| c == 0) {
                return Err(MmError::Binary {
                    offset: self.offset + z as u64,
                });
            }
        }
        self.offset += read as u64;
        if buf.len() > MAX_LINE {
            return Err(MmError::LineTooLong { line: self.number });
        }
        if buf.ends_with(b"\n") {
            buf.pop();
            if buf.ends_with(b"\r") {
                buf.pop();
            }
        }
        self.line = String::from_utf8(buf).map_err(|_| MmError::NotUtf8 { line: self.number })?;
        Ok(true)
    }

    /// The next line and its number, or `None` at the end of the file.
    fn next_line(&mut self) -> Result<Option<(usize, &str)>, MmError> {
        Ok(self.advance()?.then_some((self.number, self.line.as_str())))
    }

    /// The next line that is neither blank nor a `%` comment.
    fn next_data(&mut self) -> Result<Option<(usize, &str)>, MmError> {
        while self.advance()? {
            let t = self.line.trim_start();
            if !(t.is_empty() || t.starts_with('%')) {
                return Ok(Some((self.number, self.line.as_str())));
            }
        }
        Ok(None)
    }
}

/// Read a Matrix Market file.
pub fn read_matrix_market(r: impl BufRead) -> Result<MatrixMarket, MmError> {
    let mut lines = Lines::new(r);
    let header = match lines.next_line()? {
        Some((_, l)) => l.to_string(),
        None => return Err(MmError::NoHeader(String::new())),
    };
    let words: Vec<String> = header
        .split_whitespace()
        .map(|w| w.to_ascii_lowercase())
        .collect();
    if words.first().map(String::as_str) != Some("%%matrixmarket") {
        return Err(MmError::NoHeader(header.chars().take(80).collect()));
    }
    let unsupported = |why| MmError::Unsupported {
        header: header.chars().take(200).collect(),
        why,
    };
    let w = |k: usize| words.get(k).map(String::as_str).unwrap_or("");
    if w(1) != "matrix" || words.len() != 5 {
        return Err(unsupported(
            "expected `%%MatrixMarket matrix FORMAT FIELD SYMMETRY` (five words)",
        ));
    }
    let integer = match w(3) {
        "real" | "double" => false,
        "integer" => true,
        "pattern" => {
            return Err(unsupported(
                "a pattern matrix has no values; write it as real",
            ));
        }
        "complex" => return Err(unsupported("complex matrices are not supported")),
        _ => return Err(unsupported("unknown field (expected real or integer)")),
    };
    let symmetry = match w(4) {
        "general" => Symmetry::General,
        "symmetric" => Symmetry::Symmetric,
        "skew-symmetric" => Symmetry::SkewSymmetric,
        "hermitian" => return Err(unsupported("hermitian matrices are not supported")),
        _ => {
            return Err(unsupported(
                "unknown symmetry (expected general or symmetric)",
            ));
        }
    };
    let coordinate = match w(2) {
        "coordinate" => true,
        "array" => false,
        _ => return Err(unsupported("unknown format (expected coordinate or array)")),
    };
    let value = |s: &str, line: usize| parse_value(s, line, integer);

    // data lines: comments and blank lines skipped
    let (size_line, size) = match lines.next_data()? {
        Some((k, s)) => (k, s.to_string()),
        None => {
            return Err(MmError::Truncated {
                size_line: 1,
                declared: 1,
                found: 0,
            });
        }
    };
    let dims: Vec<&str> = size.split_whitespace().collect();
    let want = if coordinate { 3 } else { 2 };
    if dims.len() != want {
        return Err(parse_err(
            size_line,
            if coordinate {
                "expected the size line `ROWS COLS ENTRIES`"
            } else {
                "expected the size line `ROWS COLS`"
            },
            &size,
        ));
    }
    let dim = |k: usize, name: &str| -> Result<usize, MmError> {
        let v: usize = dims[k].parse().map_err(|_| {
            parse_err(
                size_line,
                format!("{name} must be a non-negative integer"),
                dims[k],
            )
        })?;
        if v > MAX_DIM && name != "the number of entries" {
            return Err(parse_err(
                size_line,
                format!("{name} exceeds the limit {MAX_DIM}"),
                dims[k],
            ));
        }
        Ok(v)
    };
    let nrows = dim(0, "the number of rows")?;
    let ncols = dim(1, "the number of columns")?;
    // NOTE: capacities are capped so that a lying header costs nothing
    const CAP: usize = 1 << 20;
    if coordinate {
        let declared = dim(2, "the number of entries")?;
        if symmetry != Symmetry::General && nrows != ncols {
            return Err(parse_err(
                size_line,
                "a symmetric matrix must be square",
                &size,
            ));
        }
        let mut entries = Vec::with_capacity(declared.min(CAP));
        let mut found = 0usize;
        while let Some((line, text)) = lines.next_data()? {
            if found == declared {
                return Err(parse_err(
                    line,
                    format!("more entries than the {declared} the header declares"),
                    text,
                ));
            }
            let mut t = text.split_whitespace();
            let (Some(si), Some(sj), Some(sv), None) = (t.next(), t.next(), t.next(), t.next())
            else {
                return Err(parse_err(line, "expected an entry `ROW COL VALUE`", text));
            };
            let index = |s: &str, n: usize, what: &str| -> Result<usize, MmError> {
                match s.parse::<usize>() {
                    Ok(v) if (1..=n).contains(&v) => Ok(v - 1),
                    Ok(_) => Err(parse_err(
                        line,
                        format!("{what} index out of range 1..={n}"),
                        s,
                    )),
                    Err(_) => Err(parse_err(
                        line,
                        format!("{what} index must be a positive integer"),
                        s,
                    )),
                }
            };
            let i = index(si, nrows, "row")?;
            let j = index(sj, ncols, "column")?;
            let v = value(sv, line)?;
            match symmetry {
                Symmetry::General => entries.push((i, j, v)),
                Symmetry::Symmetric | Symmetry::SkewSymmetric => {
                    if i < j {
                        return Err(parse_err(
                            line,
                            format!(
                                "entry ({}, {}) lies above the diagonal; a symmetric file stores the lower triangle",
                                i + 1,
                                j + 1
                            ),
                            text,
                        ));
                    }
                    if i == j && symmetry == Symmetry::SkewSymmetric && v != 0.0 {
                        return Err(parse_err(
                            line,
                            "a skew-symmetric matrix has a zero diagonal",
                            text,
                        ));
                    }
                    entries.push((i, j, v));
                    if i != j {
                        let m = if symmetry == Symmetry::Symmetric {
                            v
                        } else {
                            -v
                        };
                        entries.push((j, i, m));
                    }
                }
            }
            found += 1;
        }
        if found < declared {
            return Err(MmError::Truncated {
                size_line,
                declared,
                found,
            });
        }
        Ok(MatrixMarket::Sparse(SparseMatrix {
            nrows,
            ncols,
            symmetry,
            entries,
        }))
    } else {
        // a symmetric (skew-symmetric) array lists the lower triangle with
        // (without) the diagonal, column by column
        if symmetry != Symmetry::General && nrows != ncols {
            return Err(parse_err(
                size_line,
                "a symmetric or skew-symmetric array must be square",
                &size,
            ));
        }
        let declared = match symmetry {
            Symmetry::General => nrows.checked_mul(ncols),
            Symmetry::Symmetric => nrows.checked_mul(nrows + 1).map(|v| v / 2),
            Symmetry::SkewSymmetric => nrows.checked_mul(nrows.saturating_sub(1)).map(|v| v / 2),
        }
        .ok_or_else(|| parse_err(size_line, "ROWS x COLS overflows", &size))?;
        let mut values = Vec::with_capacity(declared.min(CAP));
        while let Some((line, text)) = lines.next_data()? {
            for tok in text.split_whitespace() {
                if values.len() == declared {
                    return Err(parse_err(
                        line,
                        format!("more values than the {nrows} x {ncols} the header declares"),
                        text,
                    ));
                }
                values.push(value(tok, line)?);
            }
        }
        if values.len() < declared {
            return Err(MmError::Truncated {
                size_line,
                declared,
                found: values.len(),
            });
        }
        if symmetry != Symmetry::General {
            let n = nrows;
            let mut full = vec![0.0; n * n];
            let mut it = values.into_iter();
            for j in 0..n {
                let first = if symmetry == Symmetry::Symmetric {
                    j
                } else {
                    j + 1
                };
                for i in first..n {
                    let v = it.next().unwrap_or(0.0);
                    full[i + j * n] = v;
                    full[j + i * n] = if symmetry == Symmetry::Symmetric {
                        v
                    } else {
                        -v
                    };
                }
            }
            values = full;
        }
        Ok(MatrixMarket::Dense(DenseMatrix {
            nrows,
            ncols,
            values,
        }))
    }
}

/// A value of a `real` (any finite number) or `integer` (an optional sign
/// and digits) file.
fn parse_value(s: &str, line: usize, integer: bool) -> Result<Real, MmError> {
    if integer {
        let digits = s.strip_prefix(['+', '-']).unwrap_or(s);
        if digits.is_empty() || !digits.bytes().all(|c| c.is_ascii_digit()) {
            return Err(parse_err(
                line,
                "the value must be an integer (the header says `integer`)",
                s,
            ));
        }
    }
    match s.parse::<Real>() {
        // NOTE: a nonzero literal that reads as 0 (1e-400) underflowed:
        // taken as 0 it would make a column look zero for no visible reason
        Ok(v) if v == 0.0 && mantissa_nonzero(s) => Err(parse_err(
            line,
            "the value underflows to zero in double precision (below 4.9e-324): rescale the \
             matrix",
            s,
        )),
        // NOTE: an integer beyond 2^53 that a double cannot hold would be
        // rounded (9007199254740993 read as ...992): a different matrix
        Ok(v)
            if integer && v.is_finite() && v.abs() >= 9_007_199_254_740_992.0 && {
                let digits = s
                    .strip_prefix(['+', '-'])
                    .unwrap_or(s)
                    .trim_start_matches('0');
                format!("{:.0}", v.abs()) != digits
            } =>
        {
            Err(parse_err(
                line,
                "the integer is beyond 2^53 and not exactly representable in double precision \
                 (it would be rounded)",
                s,
            ))
        }
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(parse_err(line, "the value must be finite", s)),
        Err(_) => Err(parse_err(line, "the value must be a number", s)),
    }
}

/// Whether the mantissa of the decimal literal `s` has a nonzero digit.
fn mantissa_nonzero(s: &str) -> bool {
    s.split(['e', 'E'])
        .next()
        .is_some_and(|m| m.bytes().any(|c| (b'1'..=b'9').contains(&c)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn symmetric_and_skew_arrays_are_expanded() {
        // lower triangle by columns: (0,0) (1,0) (2,0) (1,1) (2,1) (2,2)
        let Ok(MatrixMarket::Dense(d)) =
            read("%%MatrixMarket matrix array real symmetric\n3 3\n1\n2\n3\n4\n5\n6\n")
        else {
            panic!("dense expected")
        };
        assert_eq!(d.values, vec![1.0, 2.0, 3.0, 2.0, 4.0, 5.0, 3.0, 5.0, 6.0]);
        let Ok(MatrixMarket::Dense(d)) =
            read("%%MatrixMarket matrix array real skew-symmetric\n3 3\n1\n2\n3\n")
        else {
            panic!("dense expected")
        };
        assert_eq!(
            d.values,
            vec![0.0, 1.0, 2.0, -1.0, 0.0, 3.0, -2.0, -3.0, 0.0]
        );
        // scipy's 1x1 right-hand side
        let Ok(MatrixMarket::Dense(d)) =
            read("%%MatrixMarket matrix array real symmetric\n1 1\n7.0\n")
        else {
            panic!("dense expected")
        };
        assert_eq!(d.values, vec![7.0]);
        assert!(read("%%MatrixMarket matrix array real symmetric\n2 3\n1\n").is_err());
        let e = read("%%MatrixMarket matrix array real symmetric\n3 3\n1\n2\n").unwrap_err();
        assert!(
            matches!(
                e,
                MmError::Truncated {
                    declared: 6,
                    found: 2,
                    ..
                }
            ),
            "{e:?}"
        );
    }

    #[test]
    fn an_underflowing_value_is_refused_and_zeros_are_not() {
        for zero in ["0", "-0.0", "0e-400", "0.000e5"] {
            assert_eq!(parse_value(zero, 1, false).unwrap(), 0.0, "{zero}");
        }
        assert!(
            parse_value("1e-310", 1, false).unwrap() > 0.0,
            "subnormals are kept"
        );
        let e = parse_value("1e-400", 7, false).unwrap_err().to_string();
        assert!(e.contains("underflows") && e.contains("1e-400"), "{e}");
    }

    fn read(s: &str) -> Result<MatrixMarket, MmError> {
        read_matrix_market(std::io::Cursor::new(s.as_bytes()))
    }

    #[test]
    fn symmetric_files_are_expanded() {
        let m =
            read("%%MatrixMarket matrix coordinate real symmetric\n% c\n2 2 2\n1 1 4.0\n2 1 -1\n")
                .unwrap();
        let MatrixMarket::Sparse(m) = m else { panic!() };
        assert_eq!(m.entries, vec![(0, 0, 4.0), (1, 0, -1.0), (0, 1, -1.0)]);
    }

    #[test]
    fn errors_name_the_line_and_the_value() {
        let cases = [
            (
                "%%MatrixMarket matrix coordinate real general\n2 2 1\n3 1 1.0\n",
                "line 3",
                "\"3\"",
            ),
            (
                "%%MatrixMarket matrix coordinate real general\n2 2 1\n1 1 NaN\n",
                "line 3",
                "finite",
            ),
            (
                "%%MatrixMarket matrix coordinate real general\n2 2 1\n1 1 x1\n",
                "line 3",
                "\"x1\"",
            ),
            (
                "%%MatrixMarket matrix coordinate real general\n2 2 3\n1 1 1\n",
                "declares 3",
                "has 1",
            ),
            (
                "%%MatrixMarket matrix coordinate pattern general\n2 2 1\n1 1\n",
                "pattern",
                "line 1",
            ),
            (
                "%%MatrixMarket matrix coordinate real symmetric\n2 2 1\n1 2 1\n",
                "line 3",
                "above the diagonal",
            ),
            ("hello\n", "line 1", "not a Matrix Market"),
            (
                "%%MatrixMarket matrix array real general\n3 1\n1\n2\n",
                "declares 3",
                "has 2",
            ),
        ];
        for (text, a, b) in cases {
            let e = read(text).unwrap_err().to_string();
            assert!(e.contains(a) && e.contains(b), "{text:?}: {e}");
        }
    }

    #[test]
    fn binary_data_and_endless_lines_are_refused_at_once() {
        use std::io::{BufReader, Cursor, Read};
        // /dev/zero and an endless line: refused after at most 1 MiB read
        let e = read_matrix_market(BufReader::new(std::io::repeat(0))).unwrap_err();
        assert!(matches!(e, MmError::Binary { offset: 0 }), "{e}");
        assert!(e.to_string().contains("NUL byte at offset 0"), "{e}");
        let e = read_matrix_market(BufReader::new(std::io::repeat(b'x'))).unwrap_err();
        assert!(matches!(e, MmError::LineTooLong { line: 1 }), "{e}");
        assert_eq!(
            e.to_string(),
            "line 1 is longer than 1 MiB: not a Matrix Market file"
        );
        let head = "%%MatrixMarket matrix coordinate real general\n% c\n";
        let r = Cursor::new(head).chain(std::io::repeat(b'1'));
        let e = read_matrix_market(BufReader::new(r)).unwrap_err();
        assert!(matches!(e, MmError::LineTooLong { line: 3 }), "{e}");
        // a NUL byte later in the first MiB, with its offset
        let e = read(&format!("{head}1 1 1\n1 1 \0\n")).unwrap_err();
        let at = head.len() + 6 + 4;
        assert!(e.to_string().contains(&format!("offset {at}")), "{e}");
        let e = read_matrix_market(Cursor::new(b"%%MatrixMarket \xff\n".to_vec())).unwrap_err();
        assert!(matches!(e, MmError::NotUtf8 { line: 1 }), "{e}");
        // a line of exactly the limit is read; CRLF ends lines too
        let long = format!("%{}\n", "c".repeat(MAX_LINE - 2));
        let text = format!("{head}{long}1 1 1\r\n1 1 2.5\r\n");
        let MatrixMarket::Sparse(m) = read(&text).unwrap() else {
            panic!()
        };
        assert_eq!(m.entries, vec![(0, 0, 2.5)]);
        let text = format!("{head}%{}\n1 1 1\n1 1 2.5\n", "c".repeat(MAX_LINE));
        assert!(matches!(
            read(&text).unwrap_err(),
            MmError::LineTooLong { line: 3 }
        ));
    }

    #[test]
    fn an_integer_file_holds_integers() {
        let h = "%%MatrixMarket matrix coordinate integer general\n2 2 2\n";
        let MatrixMarket::Sparse(m) = read(&format!("{h}1 1 -4\n2 2 +12\n")).unwrap() else {
            panic!()
        };
        assert_eq!(m.entries, vec![(0, 0, -4.0), (1, 1, 12.0)]);
        // integers a double holds exactly, also beyond 2^53, are read
        let text = format!("{h}1 1 9007199254740992\n2 2 -0018014398509481984\n");
        let MatrixMarket::Sparse(m) = read(&text).unwrap() else {
            panic!()
        };
        assert_eq!(
            m.entries,
            vec![(0, 0, 2f64.powi(53)), (1, 1, -(2f64.powi(54)))]
        );
        for bad in [
            "4.5",
            "1e3",
            "-",
            "0x10",
            "9007199254740993",
            "-18014398509481985",
        ] {
            let e = read(&format!("{h}1 1 {bad}\n2 2 3\n"))
                .unwrap_err()
                .to_string();
            assert!(
                e.contains("line 3") && e.contains(&format!("{bad:?}")) && e.contains("integer"),
                "{bad}: {e}"
            );
        }
        let a = "%%MatrixMarket matrix array integer general\n2 1\n3\n4.5\n";
        let e = read(a).unwrap_err().to_string();
        assert!(e.contains("line 4") && e.contains("\"4.5\""), "{e}");
    }

    #[test]
    fn a_lying_header_allocates_nothing_big() {
        let e = read("%%MatrixMarket matrix coordinate real general\n5 5 1000000000000\n1 1 1\n")
            .unwrap_err();
        assert!(matches!(e, MmError::Truncated { found: 1, .. }));
        let e = read("%%MatrixMarket matrix array real general\n100000 100000\n1\n").unwrap_err();
        assert!(matches!(e, MmError::Truncated { found: 1, .. }));
    }
}
