//! The gains panel under the flown control law: its conditions, its design, and its defaults when the law
//! changes on the ground.

use super::GainsPanel;
use crate::app::panels::Shared;
use crate::control::Gains;
use crate::control::design::{Condition, DesignInputs};
use crate::control::full_state::design as fs;
use crate::params::ControlLaw;

impl GainsPanel {
    /// Follows the law of the mission flown. Changed on the ground while the gains in force are the last
    /// law's own defaults, they become the new law's (the switch's shipped set, the full-state law's design
    /// for the vehicle); gains loaded, designed or edited stay, checked against the new law.
    pub(super) fn follow_law(&mut self, sh: &Shared<'_>) {
        let Some(s) = sh.snap else { return };
        let law = s.mission.control.law;
        if law == self.law {
            return;
        }
        let mut old = (*s.mission).clone();
        old.control.law = self.law;
        let old_default = crate::runner::default_gains_for_law(&old);
        self.law = law;
        // The design's free gains: the law's own defaults.
        let base = DesignInputs {
            a: self.inputs.a,
            theta_max_rad: self.inputs.theta_max_rad,
            ..DesignInputs::default()
        };
        self.inputs = match law {
            ControlLaw::Switching => base,
            ControlLaw::FullState => {
                let hd = self.heading_inputs.unwrap_or_default();
                crate::control::full_state::design::default_inputs(&self.vehicle.1, &base, &hd).0
            }
        };
        // The 3-D loops shown are the flown ones, designed where the set has none: compared without them.
        let unedited = self.gains.with_heading(None) == old_default.with_heading(None);
        if unedited && (self.source == Self::BUILT_IN || self.source == Self::FULL_STATE_DESIGN) {
            let new_default = crate::runner::default_gains_for_law(&s.mission);
            let source = match law {
                ControlLaw::Switching => Self::BUILT_IN,
                ControlLaw::FullState => Self::FULL_STATE_DESIGN,
            };
            self.saved = new_default;
            self.next_source = Some(source.into());
            self.propose(
                sh,
                new_default,
                format!("the {} law's defaults", law.name()),
            );
        } else if self.source == Self::BUILT_IN
            && law == ControlLaw::FullState
            && self.gains == crate::runner::default_gains_for_law(&s.mission)
        {
            // A full-state mission opened without a gains file: its own defaults are in force.
            self.source = Self::FULL_STATE_DESIGN.into();
        }
    }

    /// The full-state law's conditions on `g` for the vehicle flown, with `g`'s 3-D loops, else the
    /// full-state design's.
    pub(super) fn full_state_conditions(&self, g: &Gains) -> Vec<Condition> {
        let hd = self.heading_inputs.unwrap_or_default();
        let h = fs::heading_of(g, &self.vehicle.1, &self.inputs, &hd)
            .unwrap_or_else(|_| crate::control::heading::default_heading_gains());
        fs::check(g, &h, &self.vehicle.1, &self.inputs, &hd)
    }

    /// The full-state design for the vehicle flown and the panel's design inputs.
    pub(super) fn full_state_design(&self) -> Result<Gains, String> {
        let hd = self.heading_inputs.unwrap_or_default();
        fs::design(&self.vehicle.1, &self.inputs, &hd)
    }
}
