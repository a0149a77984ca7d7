//! Run statistics of a DEM run (paper Table 3 and the engine's own counters), written as JSON.

use std::collections::BTreeMap;

/// Counters over the whole run. Collisions are counted per body pair and per body-wall
/// encounter (not per sub-sphere): a collision begins on the first step a pair (or a body and
/// the walls) touch after a step without contact.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DemStatistics {
    /// Simulated time (s).
    pub time: f64,
    /// DEM steps taken.
    pub steps: u64,
    /// Bodies in the domain now.
    pub particles: usize,
    /// Bodies created from `initialParticles`.
    pub initial: u64,
    /// Bodies injected.
    pub injected: u64,
    /// Injection attempts that found no free place and waited for a later step.
    pub injection_deferred: u64,
    /// Bodies injected with `velocity fluid` where no fluid velocity could be had (the point in
    /// no cell, or no fluid fields yet): injected at rest, each reported in the log (the first
    /// `engine::INJECTED_AT_REST_MESSAGES`).
    #[serde(default)]
    pub injected_at_rest: u64,
    /// Bodies whose centre crossed the bend's outlet section, each once (`DemWorld::bend`;
    /// 0 when the run has no bend geometry).
    #[serde(default)]
    pub particles_through_elbow: u64,
    /// Bodies that left through an outlet patch, in total and per patch.
    pub left_through_outlets: u64,
    pub left_by_patch: BTreeMap<String, u64>,
    /// Bodies that left the mesh through a patch that is not an outlet (e.g. tunnelling through
    /// a wall) and were removed.
    pub lost: u64,
    /// Bodies removed because their state became NaN or infinite.
    pub non_finite: u64,
    /// Particle-particle collisions (new body-pair contacts).
    pub particle_particle_collisions: u64,
    /// Particle-wall collisions (a body touching the walls after a step without wall contact).
    pub particle_wall_collisions: u64,
    /// Mean drag force magnitude over bodies and steps (N); 0 without a fluid.
    pub mean_drag_force: f64,
    #[serde(skip)]
    pub drag_sum: f64,
    #[serde(skip)]
    pub drag_samples: u64,
    /// The same mean over bodies whose centre is in the bend (`BendGeometry::wedge`) (N); 0
    /// when none was or the run has no bend geometry.
    #[serde(default)]
    pub mean_drag_force_bend: f64,
    #[serde(skip)]
    pub bend_drag_sum: f64,
    #[serde(skip)]
    pub bend_drag_samples: u64,
    /// Sub-sphere contacts in the last step: particle-particle and particle-wall.
    pub particle_contacts_now: usize,
    pub wall_contacts_now: usize,
    /// Full neighbour-list builds.
    pub rebuilds: u64,
    /// Steps whose neighbour lists were kept but updated for bodies added, removed or
    /// renumbered (docs/contacts.md, "Skin and list rebuilds").
    #[serde(default)]
    pub list_updates: u64,
    /// Body-steps of the step pipeline at the DEM step (each body, each step), and the
    /// body-seconds they advanced (s).
    #[serde(default)]
    pub fine_body_steps: u64,
    #[serde(default)]
    pub fine_body_time: f64,
    /// Multi-rate coarse steps (`coupling.multiRate`): one per body per fluid step it spent
    /// free of every possible contact (ended early when woken), and the body-seconds they
    /// advanced (s). The share of body-time on the coarse step is
    /// `coarse_body_time / (coarse_body_time + fine_body_time)`.
    #[serde(default)]
    pub coarse_body_steps: u64,
    #[serde(default)]
    pub coarse_body_time: f64,
    /// Coarse steps ended before the fluid step's end because another body could reach the
    /// body within the next DEM step (the body goes on at the DEM step).
    #[serde(default)]
    pub woken: u64,
    /// Wall-clock time split (s).
    pub seconds: TimeSplit,
}

/// Wall-clock seconds spent in each stage of the step pipeline.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TimeSplit {
    /// Neighbour-list checks and rebuilds.
    pub neighbour: f64,
    /// Particle-particle contacts.
    pub particle_contacts: f64,
    /// Particle-wall contacts and their bookkeeping.
    pub wall_contacts: f64,
    /// Kicks and drift.
    pub integration: f64,
    /// Gravity and fluid forces.
    pub fluid: f64,
    /// Sub-sphere world positions.
    pub sphere_positions: f64,
    /// Erosion recording, outflow, injection, removal, and the per-body arrays of the step
    /// pipeline remade after bodies were added or removed.
    pub bookkeeping: f64,
    /// Multi-rate sub-stepping (`coupling.multiRate`): which bodies go free, the wake checks,
    /// the coarse steps but their fluid forces (counted in `fluid`), moving bodies in and out
    /// of the step pipeline.
    #[serde(default)]
    pub multi_rate: f64,
}

impl TimeSplit {
    /// Sum of all stages (s).
    pub fn total(&self) -> f64 {
        self.neighbour + self.particle_contacts + self.wall_contacts + self.integration + self.fluid + self.sphere_positions + self.bookkeeping + self.multi_rate
    }
}

impl DemStatistics {
    /// The paper's Table 3 counters for `erosion::write_summary`.
    pub fn run_statistics(&self) -> crate::erosion::RunStatistics {
        crate::erosion::RunStatistics {
            particles_through_elbow: self.particles_through_elbow,
            particle_particle_collisions: self.particle_particle_collisions,
            particle_wall_collisions: self.particle_wall_collisions,
            mean_drag_force: mean(self.drag_sum, self.drag_samples),
            mean_drag_force_bend: mean(self.bend_drag_sum, self.bend_drag_samples),
            injected: self.injected,
            left_through_outlets: self.left_through_outlets,
            lost: self.lost,
            simulated_time: self.time,
            stokes: None,
            // The erosion totals hold it (`WallErosion::untracked_samples`): set by the caller.
            untracked_wall_samples: 0,
        }
    }

    /// The statistics as pretty JSON.
    pub fn to_json(&self) -> String {
        let mut s = self.clone();
        s.mean_drag_force = mean(self.drag_sum, self.drag_samples);
        s.mean_drag_force_bend = mean(self.bend_drag_sum, self.bend_drag_samples);
        serde_json::to_string_pretty(&s).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}

/// `sum / samples`, 0 without samples.
fn mean(sum: f64, samples: u64) -> f64 {
    if samples > 0 {
        sum / samples as f64
    } else {
        0.0
    }
}
