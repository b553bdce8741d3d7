//! A motion evaluated on the circuit it is driven with: the machine teleop drives (the planning
//! options' cross-over setting over the file's, the core's [`Machine::for_crossover`]; a plan's
//! own is [`hydroplan_core::Plan::circuit_machine`]), and the one-shot λ of a motion given by its
//! samples (Fig. 3.26).

use std::borrow::Cow;
use std::sync::Arc;

use hydroplan_core::dynamics::Chain;
use hydroplan_core::hydraulics::Hydraulics;
use hydroplan_core::scaling::{Prepared, PreparedSample, cylinder_jacobians};
use hydroplan_core::{Machine, Sample};

/// The machine for a cross-over setting, kept while the setting stays (a machine is cloned only
/// when the setting overrides the file).
#[derive(Default)]
pub struct CrossoverMachine(Option<(Option<bool>, Arc<Machine>)>);

impl CrossoverMachine {
    /// `file` with the cross-overs as `crossover` sets them ([`Machine::for_crossover`]).
    pub fn get(&mut self, file: &Arc<Machine>, crossover: Option<bool>) -> &Arc<Machine> {
        if self.0.as_ref().is_some_and(|(c, _)| *c != crossover) {
            self.0 = None;
        }
        let (_, machine) = self.0.get_or_insert_with(|| {
            let machine = match file.for_crossover(crossover) {
                Cow::Borrowed(_) => file.clone(),
                Cow::Owned(m) => Arc::new(m),
            };
            (crossover, machine)
        });
        machine
    }
}

/// The thesis's one-shot λ = 1 / min k(t) of a motion given by its samples (Fig. 3.26), through
/// the core's [`Prepared::one_shot_lambda`] (k capped at 1; ∞ where some k is 0): the samples'
/// states taken as one segment at their own times.
pub fn one_shot_lambda(chain: &Chain, hyd: &Hydraulics, samples: &[Sample]) -> f64 {
    let prepared = Prepared {
        samples: samples
            .iter()
            .map(|s| PreparedSample::of_state(chain, 0, s.t, s.state, cylinder_jacobians(hyd, &s.state)))
            .collect(),
    };
    prepared.one_shot_lambda(hyd)
}
