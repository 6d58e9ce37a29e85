//! The control law the operator chose in the window: set on the ground, and over the `[control] law` of every
//! mission sent to the loop after it.

use super::{AIRBORNE, Loop};
use crate::mission::Mission;
use crate::params::ControlLaw;
use crate::record::Level;

impl Loop {
    /// The 3-D control law from now on, for the mission flown and every one after it; refused in the air
    /// (the controller is made again for it).
    pub(super) fn set_law(&mut self, law: ControlLaw) {
        if let Some(d) = &mut self.drone {
            if !d.flight().on_ground() {
                self.error = Some(format!("the {} law: {AIRBORNE}", law.name()));
                return;
            }
            let mut m = d.flight().mission().clone();
            m.control.law = law;
            if let Err(why) = d.flight_mut().set_mission(&m) {
                self.error = Some(format!("the {} law: {why}", law.name()));
                return;
            }
        }
        self.law = Some(law);
        self.mission.control.law = law;
        self.note_now(Level::Info, format!("control law: {}", law.name()));
    }

    /// The operator's law, if one was chosen, over the mission's own.
    pub(super) fn operators_law(&self, m: &mut Mission) {
        if let Some(law) = self.law {
            m.control.law = law;
        }
    }
}
