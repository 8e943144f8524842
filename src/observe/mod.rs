//! Observers: per-step measurements that become a run's summary row, and the guards that end
//! a run that went wrong. Every integrator of the crate is observed by the same
//! [`RunObservers`]: the generalized-α run driver ([`crate::run`]) and the RK4/DOP853 baselines
//! of the work-precision report ([`crate::report::baselines`]).
//!
//! One file per concern, each an [`Observer`]:
//! - [`pass`]: the atmospheric pass window (while any node is inside, plus
//!   `run.post_pass_time_s`);
//! - [`strain`]: peak Green strain per element located between steps, over the run and the
//!   pass; slack events and time; slack-chatter runs; the strain-runaway and slack-chatter
//!   guards;
//! - [`energy`]: energy and angular-momentum drift, the algorithmic energy, the drag-work
//!   balance and the energy-growth guard, sampled every `run.energy_every` steps (never at 0);
//! - [`guards`]: how a run stops ([`Stop`]), the surface-impact guard, step failures;
//! - [`probe`]: the lowest probe altitude;
//! - [`orbit`]: osculating apsides of the centre of mass and the tether line's rate at start
//!   and end;
//! - [`timeseries`]: optional samples every k-th step;
//! - [`summary`]: the [`RunSummary`] they fill in.
//!
//! [`RunObservers`] calls them in a fixed order after every step (pass window, strain, probe,
//! surface, energy, time series), so a run's row does not depend on how it was integrated.

pub mod energy;
pub mod estimated;
pub mod guards;
pub mod orbit;
pub mod pass;
pub mod peak;
pub mod probe;
pub mod strain;
pub mod summary;
pub mod timeseries;

pub use guards::Stop;
pub use peak::{Peak, WindowPeak};
pub use strain::StrainObserver;
pub use summary::{Assessment, RunSummary, Status};
pub use timeseries::TimeSeries;

use crate::V3;
use crate::planet::Planet;
use crate::stepper::{AlgorithmicEnergy, State, Stepper};

/// The energy functions an observer may ask of the integrated system at the current sample.
pub trait Energetics {
    /// Mechanical energy [J].
    fn energy(&self) -> f64;
    /// The energy the scheme does not increase, in parts ([`Stepper::algorithmic_energy`]).
    fn algorithmic_energy(&self) -> AlgorithmicEnergy;
    /// The size of the step (or sub-step) that produced the current accelerations [s].
    fn last_dt(&self) -> f64;
    /// Energy relative to the centre of mass plus strain energy [J].
    fn internal_energy(&self) -> f64;
    /// Angular momentum about the planet's centre [kg m²/s].
    fn angular_momentum(&self) -> V3;
}

/// A stepper and the state it advanced, as [`Energetics`].
pub struct Bound<'a, S: Stepper>(pub &'a S, pub &'a State);

impl<S: Stepper> Energetics for Bound<'_, S> {
    fn energy(&self) -> f64 {
        self.0.energy(self.1)
    }
    fn algorithmic_energy(&self) -> AlgorithmicEnergy {
        self.0.algorithmic_energy(self.1)
    }
    fn last_dt(&self) -> f64 {
        self.1.last_dt
    }
    fn internal_energy(&self) -> f64 {
        self.0.internal_energy(self.1)
    }
    fn angular_momentum(&self) -> V3 {
        self.0.angular_momentum(self.1)
    }
}

/// What the observers see of a run at one sample (t = 0, then after every step).
pub struct Sample<'a> {
    /// Steps taken.
    pub step: u64,
    /// Time [s].
    pub t: f64,
    /// Time since the previous sample [s] (the nominal step).
    pub dt: f64,
    /// Node positions [m].
    pub x: &'a [V3],
    /// Node velocities [m/s].
    pub v: &'a [V3],
    /// Element strains.
    pub strain: &'a [f64],
    /// Corrector passes of the step (0 at t = 0 and for the baselines).
    pub iterations: u32,
    /// Work of the step in force evaluations ([`crate::stepper::StepInfo::evaluations`]).
    pub evaluations: u32,
    /// Whether any node was inside the atmosphere during the step.
    pub inside: bool,
    /// Work of the drag forces over the step [J].
    pub drag_work: f64,
    /// Work of the tether's material damping over the step [J].
    pub damping_work: f64,
    /// Whether the previous sample lay in the pass window (set by [`RunObservers`]).
    pub pass_prev: bool,
    /// Whether this sample lies in the pass window (set by [`RunObservers`]).
    pub pass_now: bool,
    /// The system's energy functions at this sample.
    pub system: &'a dyn Energetics,
}

/// An observer of a run.
pub trait Observer {
    /// Sees the state at t = 0; a guard may stop the run before its first step.
    fn start(&mut self, _s: &Sample<'_>) -> Result<(), Stop> {
        Ok(())
    }
    /// Sees the state after a step; a guard may stop the run.
    fn after_step(&mut self, s: &Sample<'_>) -> Result<(), Stop>;
    /// Writes what it measured into the summary; `last` is the final sample.
    fn finish(&self, last: &Sample<'_>, out: &mut RunSummary);
}

/// What the observers of one run need to know of its scene.
#[derive(Debug, Clone)]
pub struct ObserveConfig<'s> {
    /// The planet (surface shape for altitudes and the surface guard).
    pub planet: Planet,
    /// Node masses [kg] (centre of mass).
    pub masses: &'s [f64],
    /// Radius orbit altitudes are measured from [m].
    pub altitude_reference_radius: f64,
    /// Time after the last atmosphere exit still counted as the pass [s].
    pub post_pass_time: f64,
    /// Whether the scene has an aerodynamic model (drag work and the energy balance).
    pub aero_active: bool,
    /// Steps the run is to take (the last one is always an energy and time-series sample).
    pub steps: u64,
    /// Steps between energy samples (0: energy not observed).
    pub energy_every: u32,
    /// Energy-growth guard as a fraction of the energy scale (≤ 0: off).
    pub energy_growth_limit: f64,
    /// Smallest energy scale of the energy guard [J].
    pub energy_floor: f64,
    /// Strain-runaway guard (Green strain; ≤ 0: off).
    pub strain_runaway_limit: f64,
    /// Slack-chatter guard in consecutive steps (0: off).
    pub slack_chatter_steps: u32,
    /// `omega_exact·dt`, quoted by the slack-chatter guard.
    pub omega_dt_exact: f64,
    /// Whether peaks are located between samples by a parabola (equal spacing) or only
    /// sampled.
    pub locate_peaks: bool,
    /// Young's modulus [Pa] (peak stress).
    pub youngs_modulus: f64,
    /// Material strain limit.
    pub strain_limit: f64,
    /// Material tensile strength [Pa].
    pub tensile_strength: f64,
    /// Time-series interval in steps (0: none).
    pub timeseries_every: u32,
    /// Snap-load windows: lengths after the last exit from the atmosphere [s].
    pub snap_windows_s: Vec<f64>,
    /// Tether mass [kg] (the mass benefit of the propellant equivalence).
    pub tether_mass: f64,
    /// The rocket the propellant equivalence compares with, and the deployer's mass.
    pub mission: &'s crate::mission::MissionSpec,
}

/// Every observer of a run, called in a fixed order.
pub struct RunObservers {
    aero_active: bool,
    iterations_sum: u64,
    iterations_max: u64,
    evaluations_sum: u64,
    drag_work: f64,
    damping_work: f64,
    pass: pass::PassWindow,
    /// Strain peaks, slack events and the strain guards.
    pub strain: StrainObserver,
    probe: probe::ProbeAltitude,
    surface: guards::SurfaceGuard,
    energy: energy::EnergyObserver,
    orbit: orbit::OrbitObserver,
    series: Option<TimeSeries>,
}

impl RunObservers {
    /// The observers of a run with this configuration and number of elements.
    pub fn new(c: &ObserveConfig<'_>, elements: usize) -> Self {
        RunObservers {
            aero_active: c.aero_active,
            iterations_sum: 0,
            iterations_max: 0,
            evaluations_sum: 0,
            drag_work: 0.0,
            damping_work: 0.0,
            pass: pass::PassWindow::new(c.post_pass_time),
            strain: StrainObserver::with_guards(elements, c),
            probe: probe::ProbeAltitude::new(c.planet),
            surface: guards::SurfaceGuard::new(c.planet),
            energy: energy::EnergyObserver::new(c),
            orbit: orbit::OrbitObserver::new(c),
            series: (c.timeseries_every > 0)
                .then(|| TimeSeries::every(c.timeseries_every, c.steps)),
        }
    }

    /// Observes t = 0: every observer records its start, then the first guard that trips (a
    /// node below the surface) stops the run before its first step.
    pub fn start(&mut self, s: &Sample<'_>) -> Result<(), Stop> {
        let results = [
            self.strain.start(s),
            self.probe.start(s),
            self.energy.start(s),
            self.orbit.start(s),
            self.series.as_mut().map_or(Ok(()), |ts| ts.start(s)),
            self.surface.start(s),
        ];
        results.into_iter().collect()
    }

    /// Observes the state after a step: sets the pass flags of `s`, then calls every observer
    /// in order; the first guard that trips stops the run.
    pub fn after_step(&mut self, mut s: Sample<'_>) -> Result<(), Stop> {
        self.iterations_sum += s.iterations as u64;
        self.evaluations_sum += s.evaluations as u64;
        self.iterations_max = self.iterations_max.max(s.iterations as u64);
        self.drag_work += s.drag_work;
        self.damping_work += s.damping_work;
        (s.pass_prev, s.pass_now) = self.pass.update(s.t, s.dt, s.inside);
        self.strain.after_step(&s)?;
        self.probe.after_step(&s)?;
        self.surface.after_step(&s)?;
        self.energy.after_step(&s)?;
        if let Some(ts) = self.series.as_mut() {
            ts.after_step(&s)?;
        }
        Ok(())
    }

    /// Whether the last sample lay in the pass window.
    pub fn in_pass(&self) -> bool {
        self.pass.in_pass()
    }

    /// The summary of everything observed; `last` is the final sample, `stop` how the run
    /// ended (`None`: it reached its end). The run driver adds its own columns (steps, step,
    /// counters, wall time).
    pub fn finish(self, last: &Sample<'_>, stop: Option<Stop>) -> (RunSummary, Option<TimeSeries>) {
        let mut out = RunSummary::empty();
        if let Some(stop) = stop {
            out.status = stop.status;
            out.status_detail = stop.detail;
        }
        out.end_time = last.t;
        out.steps = last.step;
        self.pass.finish(last, &mut out);
        self.strain.finish(last, &mut out);
        self.probe.finish(last, &mut out);
        self.energy.finish(last, &mut out);
        self.orbit.finish(last, &mut out);
        out.drag_work = self.drag_work;
        out.internal_damping_work = self.damping_work;
        // The balance of the non-conservative work: drag in a pass, material damping.
        let has_drag = self.aero_active && !out.pass_start.is_nan();
        let work = self.drag_work + self.damping_work;
        out.energy_balance_rel = if has_drag || self.damping_work != 0.0 {
            (out.energy_end - out.energy_start - work) / work.abs()
        } else {
            f64::NAN
        };
        out.corrector_iterations_mean = if last.step > 0 {
            self.iterations_sum as f64 / last.step as f64
        } else {
            0.0
        };
        out.corrector_iterations_max = self.iterations_max;
        out.force_evaluations_per_step = if last.step > 0 {
            self.evaluations_sum as f64 / last.step as f64
        } else {
            0.0
        };
        (out, self.series)
    }
}
