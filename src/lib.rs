//! The library behind the `bondcell` command line: one module per
//! subcommand (`commands`), each split into a part that computes (load the
//! files, resolve the settings, run, build the JSON summary) and a part
//! that prints. The binary (`main.rs`) parses the flags and calls them;
//! the Python package (`python/`) calls the computing parts directly, so
//! that a run from Python is the CLI's run, to the bit.

pub mod commands;
pub mod exit;
pub mod model_file;
pub mod output;
