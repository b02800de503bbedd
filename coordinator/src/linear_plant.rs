//! The same plan on the linear plant (1), beside a run on the unicycles (56).
//!
//! Why this exists: the paper replaces its Case 2 unicycles by the double
//! integrators they are feedback-linearized to. A run on the vehicles themselves is
//! worth reading only beside the run the linearization promised: same design, same
//! initial states, same targets, the linear plant. That run is in process (a few
//! milliseconds for Case 2), in every mode, so `report.json`, the printed table and
//! the `vehicles` figure can put the two side by side.

use anyhow::{Context, Result};
use control::plant::PlantModel;
use control::trace::AgentTrace;
use design::config::{Plan, Swarm};
use report::{LinearComparison, Report};

use crate::simulate::simulate_plan;

/// For a swarm on a non-linear plant: simulates `plan` on the linear plant, records
/// its final errors and events in `report.linear_plant` and returns its traces (for
/// the figures). None, and nothing changed, on the linear plant.
pub fn compare(swarm: &Swarm, plan: &Plan, report: &mut Report) -> Result<Option<Vec<AgentTrace>>> {
    if swarm.plant == PlantModel::default() {
        return Ok(None);
    }
    let linear = swarm.with_plant(PlantModel::default());
    let sim = simulate_plan(&linear, plan).context("simulating the linear plant for comparison")?;
    let r = &sim.report;
    report.linear_plant = Some(LinearComparison {
        final_leader_error: r.final_leader_error,
        final_follower_error: r.final_follower_error,
        final_stress_error: r.final_stress_error,
        events: r.total_events(),
    });
    Ok(Some(sim.traces))
}
