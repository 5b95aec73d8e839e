//! The scene editor: a windowless core ([`core::Editor`]: world, renderer, commands, undo,
//! project I/O) that the command line, scripts, tests and the egui shell all drive.
//!
//! The binary's `main` calls [`cli::main`], which parses arguments with clap and runs one
//! subcommand (`render`, `import`, ...), or opens the GUI.

pub mod bench_cmd;
pub mod bench_import_cmd;
pub mod bench_textures_cmd;
pub mod cli;
pub mod core;
pub mod gui;
pub mod import_cmd;
pub mod profile_cmd;
pub mod profile_trace;
pub mod render_cmd;
pub mod script;
pub mod script_cmd;
