//! The outflow schedule of the decomposed mode: the ranks check for bodies that left the mesh
//! at the steps the serial run does (docs/parallel.md, "Outlets").
//!
//! The serial pipeline (`DemPipeline::schedule_outflow`) checks at the start of a step when,
//! at the end of the step before, bodies had been added or removed since the last check, or
//! some body lay more than skin/2 from its centre at the last check. Both are a property of
//! all bodies, so each rank decides them for its own bodies (events of its own injection and
//! removals; its own bodies' distances from their centres at the last check, kept by id) and
//! the ranks or the decision through a flag in the header of the exchange that follows every
//! step (`wire::FLAG_OUTFLOW_DUE`): no extra collective.
//!
//! The centres at the last check are kept by id for every body a rank holds after that
//! check's exchange (its own and its ghosts). A body that migrates before the next check
//! is already among them on its new rank: it has moved less than skin/2 from its centre x0 at
//! the check (else the check would be due), so the cell c it reaches and its cell c0 at the
//! check satisfy |C_c - C_c0| <= rho_c + skin/2 + rho_c0, within the ghost reach; its new
//! rank was thus in `near_ranks(c0)` and got it as a ghost at the check's exchange.

use std::collections::HashMap;

use crate::dem::{DemStatistics, DemWorld};
use crate::math::Vec3;

/// One rank's view of the serial outflow schedule.
#[derive(Debug, Clone, Default)]
pub(super) struct OutflowSchedule {
    /// Centres [m] at the last check, by id: the bodies this rank held after its exchange.
    from: HashMap<u64, Vec3>,
    /// This rank's injections and removals ([`events`]) at the last check.
    events: u64,
    /// The decision of the last exchange: the next step starts with the check.
    due: bool,
    /// Bodies were added or removed before a restart, since its last check: the next
    /// decision is a check.
    pending: bool,
}

/// The injections and removals counted on a rank so far (each changes the set of bodies).
fn events(s: &DemStatistics) -> u64 {
    s.injected + s.left_through_outlets + s.lost + s.non_finite
}

impl OutflowSchedule {
    /// Starts the schedule at the current state (the priming, or a restart): the centres of
    /// every body held now are those of the last check.
    pub(super) fn start(&mut self, w: &DemWorld, due: bool) {
        self.reset(w);
        self.due = due;
    }

    fn reset(&mut self, w: &DemWorld) {
        self.from.clear();
        self.from.extend(w.bodies.ids.iter().copied().zip(w.bodies.position.iter().copied()));
        self.events = events(&w.stats);
    }

    /// Whether this rank's bodies call for the check after the step that ended (before the
    /// exchange): bodies added or removed here since the last check, or one of its own more
    /// than skin/2 from its centre then (the serial test, the same arithmetic). A body without
    /// a recorded centre (none by the argument of the module doc) calls for it too.
    pub(super) fn local_due(&self, w: &DemWorld) -> bool {
        if self.pending || events(&w.stats) != self.events {
            return true;
        }
        let skin = w.contacts.skin();
        let lim = 0.25 * skin * skin;
        let b = &w.bodies;
        (0..b.len()).filter(|&i| !w.is_ghost(i)).any(|i| self.from.get(&b.ids[i]).is_none_or(|q| (b.position[i] - q).norm_squared() > lim))
    }

    /// After the exchange: `due` is the ranks' decision; a check due records the centres.
    pub(super) fn decided(&mut self, w: &DemWorld, due: bool) {
        self.pending = false;
        if due {
            self.reset(w);
        }
        self.due = due;
    }

    /// After a restart's first exchange ([`OutflowSchedule::start`]): the centres of the last
    /// check are those the state holds (`centres`, by id; the restarted run's own when it has
    /// none for a body), and `pending` the state's bodies added or removed since.
    pub(super) fn restore(&mut self, centres: HashMap<u64, Vec3>, pending: bool) {
        self.from.extend(centres);
        self.pending = pending;
    }

    /// Whether the next step starts with the check.
    pub(super) fn due(&self) -> bool {
        self.due
    }

    /// The centre at the last check of body `id` (`None`: not held here then).
    pub(super) fn centre_of(&self, id: u64) -> Option<Vec3> {
        self.from.get(&id).copied()
    }
}
