//! Integration tests: one binary, one module per command or stage.

mod util;

mod architecture;

mod count;
mod dem;
mod export;
mod import;
mod modes;
mod pile;
mod push;
mod respond;
mod settle;
mod solve;
mod study;
mod study_report;
