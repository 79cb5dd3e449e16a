//! The hostile suite: inputs a hostile file or a careless user would give, each built
//! here by the test itself, and what the tool must do with them (issue 13). Nothing
//! lost, nothing written where it should not be, no panic, no blow-up, nothing from
//! input obeyed by the terminal.
//!
//! One module per part of the tool:
//! - `outputs`: export and analyse outputs (same file as input, atomic writes,
//!   symlinks, session folder names, concurrent runs, Parquet `time_ns`, MCAP export).
//! - `text_logs`: candump, Vector ASC and CSV readers, stdin and FIFOs.
//! - `mcap_dbc`: MCAP and DBC readers (duplicates, caps on what a file can make us hold).
//! - `vehicle`: vehicle files and dyno tables (overflow, search and force cost).
//! - `fuzz_findings`: every input a fuzzer found, as its bytes.
//! - `terminal`: strings from input on stdout and stderr; messages and exit codes.

#[path = "../common/mod.rs"]
mod common;

mod fuzz_findings;
mod mcap_dbc;
mod outputs;
mod terminal;
mod text_logs;
mod vehicle;
