//! Integration tests: one binary, one module per command or stage.

mod util;

mod architecture;

mod count;
mod dem;
mod draw;
mod export;
mod hostile;
mod import;
mod library;
mod modes;
mod pile;
mod push;
mod respond;
mod settle;
mod solve;
mod start;
mod study;
mod study_report;
