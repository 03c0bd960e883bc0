//! Integration tests: one binary, one module per command or stage.

mod util;

mod settle;
mod count;
