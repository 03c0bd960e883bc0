//! Integration tests: one binary, one module per command or stage.

mod util;

mod dem;
mod import;
mod pile;
mod settle;
mod respond;
mod count;
