//! Output helpers shared by the subcommands.

use std::io::Write;

pub use isopile::report::{OutputSet, write_atomic};

/// Standard output for a command's report. A write error names standard
/// output and keeps its kind, so `cli::run` ends a closed pipe quietly
/// (status 0) and reports any other failure (`> /dev/full`) in one line.
/// Once an output file is standard output itself (`-o -`), the report goes
/// to standard error instead, so the output is not mixed with it.
pub struct Out(std::io::StdoutLock<'static>);

/// The command's standard output.
pub fn stdout() -> Out {
    Out(std::io::stdout().lock())
}

fn named(e: std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), format!("writing to standard output: {e}"))
}

impl Write for Out {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if isopile::report::stdout_is_output() {
            return std::io::stderr().write(buf);
        }
        self.0.write(buf).map_err(named)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        if isopile::report::stdout_is_output() {
            self.0.flush().map_err(named)?;
            return std::io::stderr().flush();
        }
        self.0.flush().map_err(named)
    }
}
