//! The planetary gear set as a bond graph element group.
//!
//! ```text
//!   1 carrier ─⇀ TF (Z_s+Z_r) ─⇀ 0 mesh ─⇀ TF 1/Z_s ─⇀ 1 sun
//!                                   └──⇀ TF 1/Z_r ─⇀ 1 ring
//! ```
//!
//! The 0-junction carries the one force the planets pass between the
//! gears (its effort, per tooth) and sums the pitch-line speeds (its
//! flows, in teeth per second): `(Z_s+Z_r)·ω_c = Z_s·ω_s + Z_r·ω_r`,
//! which is Willis' relation `(1+ρ)·ω_c = ω_s + ρ·ω_r` with
//! `ρ = Z_r/Z_s`. The same TFs give the torques: `τ_s = Z_s·F`,
//! `τ_r = Z_r·F = ρ·τ_s`, `τ_c = (Z_s+Z_r)·F = (1+ρ)·τ_s`, with power
//! flowing in at the carrier and out at sun and ring (a flow of either
//! sign). The set is lossless: carrier power equals sun plus ring power,
//! by the junction alone. Causality and equations are the engine's, as
//! for any graph: three shafts with inertias and two degrees of freedom
//! put one inertia into derivative causality.

use bondcell_graph::{ElementKind as K, GraphBuilder, LawText as L};
use bondcell_spec::PlanetaryGear;

/// Names of the set's elements and bonds, for meters and outputs.
pub const MESH: &str = "mesh";
/// The TF between the carrier and the mesh; its bond from the carrier
/// junction is `carrier_in` (carrier torque and speed).
pub const CARRIER_TF: &str = "carrier_tf";
/// The TF between the mesh and the sun; its bond into the sun junction
/// is `sun_out`.
pub const SUN_TF: &str = "sun_tf";
/// The TF between the mesh and the ring; its bond into the ring junction
/// is `ring_out`.
pub const RING_TF: &str = "ring_tf";

/// Declare the set `gear` between the 1-junctions `carrier`, `sun` and
/// `ring` (declared here) and its tooth numbers as the parameters `Z_sun`
/// and `Z_ring`. The bonds `carrier_in`, `sun_out` and `ring_out` carry
/// each shaft's torque and speed at the set.
pub fn add_planetary(
    g: &mut GraphBuilder,
    gear: &PlanetaryGear,
    carrier: &str,
    sun: &str,
    ring: &str,
) {
    g.parameter("Z_sun", gear.sun_teeth)
        .parameter("Z_ring", gear.ring_teeth);
    g.element(K::One, carrier, L::None)
        .element(K::One, sun, L::None)
        .element(K::One, ring, L::None)
        .element(K::Zero, MESH, L::None)
        .element(K::TF, CARRIER_TF, L::value("Z_sun + Z_ring"))
        .element(K::TF, SUN_TF, L::value("1/Z_sun"))
        .element(K::TF, RING_TF, L::value("1/Z_ring"));
    g.named_bond("carrier_in", carrier, CARRIER_TF)
        .bond(CARRIER_TF, MESH)
        .bond(MESH, SUN_TF)
        .named_bond("sun_out", SUN_TF, sun)
        .bond(MESH, RING_TF)
        .named_bond("ring_out", RING_TF, ring);
}
