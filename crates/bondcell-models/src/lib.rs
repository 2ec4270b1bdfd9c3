//! Bond graphs with known answers, built with the builder API: the reference
//! cases of the design notes and the graphs of Filippa et al. (2005),
//! Fig. 1, 3, 5, 8(b) and 9. Tests check the causality and equations of
//! each against its closed form; the CLI shows them as examples.
//!
//! Every function returns a built graph; parameter values are SI.
#![deny(missing_docs)]

mod generated;
mod paper;
mod reference;

pub use generated::{chain, tree};
pub use paper::{
    fig1, fig3_road, fig5_cell, fig8b_dc_machine, fig9_extended_cell, fig9_fixed, table_i,
    table_ii, TableI, TableII, PAPER,
};
pub use reference::{
    dc_motor, inertia_emulation_merged, inertia_emulation_physical, mass_spring_damper,
    parallel_rc_source, resistive_loop, rigid_gear, two_inertias,
};

use bondcell_graph::{BondGraph, GraphBuilder};

/// Build a graph that is known to be valid.
pub(crate) fn finish(b: &GraphBuilder, name: &str) -> BondGraph {
    match b.build() {
        Ok(g) => g,
        // These graphs are fixed code, not user input: a failure is a bug here.
        Err(e) => panic!("built-in model `{name}` is invalid: {e}"),
    }
}
