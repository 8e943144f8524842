//! The orbit of the centre of mass: osculating apoapse and periapse altitudes (two-body, μ
//! only, [`crate::orbit::apsides`]) at the start and the end of the run, and the inertial
//! angular rate of the orbiter–probe line; from the apsides, the propellant equivalence of the
//! apoapse change ([`crate::mission`]).

use super::{ObserveConfig, Observer, RunSummary, Sample, Status, Stop};
use crate::V3;
use crate::mission::Equivalence;
use crate::orbit::{Apsides, centre_of_mass_apsides};

/// Apsides and tether-line rate at the start and the end.
#[derive(Debug, Clone)]
pub struct OrbitObserver {
    gm: f64,
    masses: Vec<f64>,
    r_ref: f64,
    tether_mass: f64,
    mission: crate::mission::MissionSpec,
    start: Option<Apsides>,
    rate_start: f64,
}

/// Inertial angular rate of the line from the last node to the first [rad/s].
pub fn line_rate(x: &[V3], v: &[V3]) -> f64 {
    let n = x.len() - 1;
    let d = x[0] - x[n];
    let dd = v[0] - v[n];
    (d.cross(&dd) / d.norm_squared()).norm()
}

impl OrbitObserver {
    /// The orbit observer of a run with the settings of `c`.
    pub fn new(c: &ObserveConfig<'_>) -> Self {
        OrbitObserver {
            gm: c.planet.gm,
            masses: c.masses.to_vec(),
            r_ref: c.altitude_reference_radius,
            tether_mass: c.tether_mass,
            mission: c.mission.clone(),
            start: None,
            rate_start: f64::NAN,
        }
    }

    fn apsides(&self, s: &Sample<'_>) -> Apsides {
        centre_of_mass_apsides(self.gm, &self.masses, s.x, s.v)
    }
}

impl Observer for OrbitObserver {
    fn start(&mut self, s: &Sample<'_>) -> Result<(), Stop> {
        self.start = Some(self.apsides(s));
        self.rate_start = line_rate(s.x, s.v);
        Ok(())
    }

    fn after_step(&mut self, _: &Sample<'_>) -> Result<(), Stop> {
        Ok(())
    }

    fn finish(&self, last: &Sample<'_>, out: &mut RunSummary) {
        let end = self.apsides(last);
        if let Some(a) = self.start {
            out.apoapse_start = a.apoapse_radius - self.r_ref;
            out.periapse_start = a.periapse_radius - self.r_ref;
        }
        out.apoapse_end = end.apoapse_radius - self.r_ref;
        out.periapse_end = end.periapse_radius - self.r_ref;
        out.tether_rate_start = self.rate_start;
        out.tether_rate_end = line_rate(last.x, last.v);
        // The burn at the start orbit's periapse radius that gives the same apoapse change, by
        // the spacecraft without its tether: orbiter + probe = the node masses less the
        // tether's; the tether system is the tether and its deployer. Not applicable (NaN, the
        // table's convention) when the run did not end ok.
        let eq = match self.start {
            Some(a) if out.status == Status::Ok => Equivalence::of(
                self.gm,
                a.periapse_radius,
                a.apoapse_radius,
                end.apoapse_radius,
                self.masses.iter().sum::<f64>() - self.tether_mass,
                self.tether_mass + self.mission.deployer_mass_kg,
                self.mission.isp_s,
            ),
            _ => Equivalence::NONE,
        };
        out.delta_v_equivalent = eq.delta_v;
        out.propellant_mass_equivalent = eq.propellant_mass;
        out.mass_benefit = eq.mass_benefit;
    }
}
