//! One module per subcommand.

pub mod bench;
pub mod bode;
pub mod cell;
pub mod check;
pub mod cycle;
pub mod data;
pub mod dyno;
pub mod equations;
pub mod explain;
pub mod export;
pub mod figure;
pub mod linearize;
pub mod paper;
pub mod path;
pub mod render;
pub mod simulate;
pub mod sweep;
pub mod vehicle;

/// `--set NAME=VALUE`, the parameter overrides of the commands that take
/// a model file.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct ParameterArgs {
    /// Parameter value, NAME=VALUE (repeatable).
    #[arg(long)]
    pub set: Vec<String>,
}
