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
//! - [`work`]: corrector passes and force evaluations per step;
//! - [`summary`]: the [`RunSummary`] row, the concatenation of their records, each of which
//!   declares its own columns ([`crate::column`]).
//!
//! [`RunObservers`] calls them in a fixed order after every step (pass window, strain, probe,
//! surface, energy, time series), so a run's row does not depend on how it was integrated.

pub mod aerobraking;
pub mod energy;
pub mod estimated;
pub mod guards;
pub mod heating;
pub mod orbit;
pub mod pass;
pub mod passes;
pub mod peak;
pub mod probe;
pub mod strain;
pub mod summary;
pub mod timeseries;
pub mod work;

pub use guards::Stop;
pub use peak::{Peak, WindowPeak};
pub use strain::StrainObserver;
pub use summary::{Assessment, Outcome, Status, SummaryLayout};
pub use timeseries::TimeSeries;

use crate::V3;
use crate::planet::Planet;
use crate::stepper::{AlgorithmicEnergy, State, Stepper};

use crate::column::{ColumnSpec, Columns, Value, specs_of, values_of};
use summary::Part;

/// Everything a run reports; one row of `summary.parquet` or of a campaign table. It holds no
/// output of its own: each part is the record of the observer that measured it, declared with
/// its columns in that observer's file, and the fields stand in table order
/// ([`RunSummary::specs`], [`RunSummary::values`]: the run table's summary columns are the
/// concatenation of the parts' columns). Units are SI.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// How the run ended, and the scene's size (this file).
    pub outcome: Outcome,
    /// Strain peaks and slack ([`strain`]).
    pub strain: strain::StrainRecord,
    /// The atmospheric pass window ([`pass`]).
    pub pass: pass::PassRecord,
    /// The snap-load windows ([`strain`], `run.snap_windows_s`).
    pub windows: peak::SnapWindows,
    /// Apsides of the centre of mass and the propellant equivalence ([`orbit`]).
    pub orbit: orbit::OrbitRecord,
    /// The probe's lowest altitude ([`probe`]).
    pub probe: probe::ProbeRecord,
    /// Tether temperatures and probe heating ([`heating`]; columns when the layout has
    /// heating).
    pub heating: heating::HeatingRecord,
    /// Energy, angular momentum and the non-conservative work ([`energy`]).
    pub energy: energy::EnergyRecord,
    /// The tether line's inertial rate ([`orbit`]).
    pub attitude: orbit::AttitudeRecord,
    /// The integrator's work: steps, step, corrector passes, counters, wall time
    /// ([`work`]).
    pub work: work::WorkRecord,
    /// The totals of a multi-pass run ([`passes`]; columns when the layout has
    /// `[aerobraking]`).
    pub campaign: passes::CampaignRecord,
    /// The run's own error estimate, accuracy target and chaotic spread, when the scene asked
    /// for them ([`crate::run::assess`]; columns in [`estimated`]).
    pub assessment: Option<Assessment>,
}

/// A fixed group of columns of a part of the row (no layout).
macro_rules! fixed_columns {
    ($($t:ty),* $(,)?) => {$(
        impl Columns for $t {
            type Layout = SummaryLayout;
            fn specs(_: &SummaryLayout) -> Vec<ColumnSpec> {
                specs_of(<$t>::COLUMNS)
            }
            fn values(&self, _: &SummaryLayout, out: &mut Vec<Value>) {
                values_of(<$t>::COLUMNS, self, out)
            }
        }
        impl Part for $t {
            fn blank() -> Self {
                <$t>::empty()
            }
        }
    )*};
}

fixed_columns!(
    summary::Outcome,
    strain::StrainRecord,
    pass::PassRecord,
    orbit::OrbitRecord,
    probe::ProbeRecord,
    energy::EnergyRecord,
    orbit::AttitudeRecord,
    work::WorkRecord,
);

/// The parts of the row in table order: each line names a field and its record type once,
/// for both the declarations and the cells.
macro_rules! parts {
    ($($field:ident: $t:ty),* $(,)?) => {
        impl RunSummary {
            /// The summary columns of `layout`: every part's columns, in field order.
            pub fn specs(layout: &SummaryLayout) -> Vec<ColumnSpec> {
                let mut out = Vec::new();
                $(out.extend(<$t as Columns>::specs(layout));)*
                out
            }

            /// The row's cells in [`RunSummary::specs`] order of `layout`.
            pub fn values(&self, layout: &SummaryLayout) -> Vec<Value> {
                let mut out = Vec::new();
                $(self.$field.values(layout, &mut out);)*
                out
            }

            /// A summary with nothing measured yet: status ok, no detail, NaN measurements,
            /// zero counts, element indices −1. The observers and the run driver fill it in.
            pub fn empty() -> Self {
                RunSummary {
                    $($field: <$t as Part>::blank(),)*
                }
            }
        }
    };
}

parts!(
    outcome: summary::Outcome,
    strain: strain::StrainRecord,
    pass: pass::PassRecord,
    windows: peak::SnapWindows,
    orbit: orbit::OrbitRecord,
    probe: probe::ProbeRecord,
    heating: heating::HeatingRecord,
    energy: energy::EnergyRecord,
    attitude: orbit::AttitudeRecord,
    work: work::WorkRecord,
    campaign: passes::CampaignRecord,
    assessment: Option<Assessment>,
);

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
pub(crate) trait Observer {
    /// Sees the state at t = 0; a guard may stop the run before its first step.
    fn start(&mut self, _s: &Sample<'_>) -> Result<(), Stop> {
        Ok(())
    }
    /// Sees the state after a step; a guard may stop the run.
    fn after_step(&mut self, s: &Sample<'_>) -> Result<(), Stop>;
    /// Writes what it measured into its own part of the summary (its record, whose columns it
    /// declares); `last` is the final sample.
    fn finish(&self, last: &Sample<'_>, out: &mut RunSummary);
}

/// What the observers of one run need to know of its scene.
#[derive(Debug, Clone)]
pub(crate) struct ObserveConfig<'s> {
    /// The planet (surface shape for altitudes and the surface guard).
    pub planet: Planet,
    /// Node masses [kg] (centre of mass).
    pub masses: &'s [f64],
    /// Radius orbit altitudes are measured from [m].
    pub altitude_reference_radius: f64,
    /// Whether the scene has an aerodynamic model (drag work and the energy balance).
    pub aero_active: bool,
    /// Steps the run is to take (the last one is always an energy and time-series sample).
    pub steps: u64,
    /// The pass window and the snap-load windows (`[run]`, whole).
    pub pass: pass::PassSettings,
    /// The energy observer and its guard (`[run]`, whole).
    pub energy: energy::EnergySettings,
    /// The strain guards (`[run]`, whole; the run driver turns the slack-chatter guard off in
    /// the implicit mode).
    pub strain: strain::StrainSettings,
    /// What to record besides the summary (`[output]`, whole).
    pub output: timeseries::OutputSpec,
    /// Smallest energy scale of the energy guard [J].
    pub energy_floor: f64,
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
    /// Tether mass [kg] (the mass benefit of the propellant equivalence).
    pub tether_mass: f64,
    /// The scene's atmosphere and drag (`None` without atmosphere): what the heating observer
    /// reads the air from.
    pub air: Option<&'s crate::forces::drag::AtmosphericDrag>,
    /// The tether's and probe's heating, resolved (`None`: not computed).
    pub heating: Option<&'s crate::forces::heating::TetherHeating>,
    /// `[heating]`, whole.
    pub heating_settings: heating::HeatingSettings,
    /// The rocket the propellant equivalence compares with, and the deployer's mass.
    pub mission: &'s crate::mission::MissionSpec,
}

/// Every observer of a run, called in a fixed order.
pub(crate) struct RunObservers {
    work: work::WorkObserver,
    pass: pass::PassWindow,
    /// Strain peaks, slack events and the strain guards.
    pub strain: StrainObserver,
    probe: probe::ProbeAltitude,
    surface: guards::SurfaceGuard,
    energy: energy::EnergyObserver,
    orbit: orbit::OrbitObserver,
    heating: Option<heating::HeatingObserver>,
    series: Option<TimeSeries>,
}

impl RunObservers {
    /// The observers of a run with this configuration and number of elements.
    pub fn new(c: &ObserveConfig<'_>, elements: usize) -> Self {
        RunObservers {
            work: work::WorkObserver::default(),
            pass: pass::PassWindow::new(c.pass.post_pass_time_s),
            strain: StrainObserver::with_guards(elements, c),
            probe: probe::ProbeAltitude::new(c.planet, c.air),
            surface: guards::SurfaceGuard::new(c.planet),
            energy: energy::EnergyObserver::new(c),
            orbit: orbit::OrbitObserver::new(c),
            heating: match (c.heating, c.air) {
                (Some(h), Some(air)) => {
                    Some(heating::HeatingObserver::new(h, air, &c.heating_settings))
                }
                _ => None,
            },
            series: (c.output.timeseries_every > 0)
                .then(|| TimeSeries::every(c.output.timeseries_every, c.steps)),
        }
    }

    /// Observes t = 0: every observer records its start, then the first guard that trips (a
    /// node below the surface) stops the run before its first step.
    pub fn start(&mut self, s: &Sample<'_>) -> Result<(), Stop> {
        let results = [
            self.work.start(s),
            self.strain.start(s),
            self.probe.start(s),
            self.energy.start(s),
            self.orbit.start(s),
            self.heating.as_mut().map_or(Ok(()), |h| h.start(s)),
            self.series.as_mut().map_or(Ok(()), |ts| ts.start(s)),
            self.surface.start(s),
        ];
        self.sample_temperatures(s, 0);
        results.into_iter().collect()
    }

    /// Observes the state after a step: sets the pass flags of `s`, then calls every observer
    /// in order; the first guard that trips stops the run.
    pub(crate) fn after_step(&mut self, mut s: Sample<'_>) -> Result<(), Stop> {
        self.work.after_step(&s)?;
        self.energy.record_work(&s);
        (s.pass_prev, s.pass_now) = self.pass.update(s.t, s.dt, s.inside);
        self.strain.after_step(&s)?;
        self.probe.after_step(&s)?;
        self.surface.after_step(&s)?;
        self.energy.after_step(&s)?;
        if let Some(h) = self.heating.as_mut() {
            h.after_step(&s)?;
        }
        if let Some(ts) = self.series.as_mut() {
            ts.after_step(&s)?;
            self.sample_temperatures(&s, s.step);
        }
        Ok(())
    }

    /// Adds the heating observer's station temperatures to the time series when it sampled
    /// step `step`.
    fn sample_temperatures(&mut self, s: &Sample<'_>, step: u64) {
        if let (Some(ts), Some(h)) = (self.series.as_mut(), self.heating.as_ref())
            && (step == 0 || ts.samples_at(step))
        {
            let (distance, temperature) = h.temperatures_now(s);
            ts.push_temperatures(distance, &temperature);
        }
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
            out.outcome.status = stop.status;
            out.outcome.status_detail = stop.detail;
        }
        out.outcome.end_time = last.t;
        self.pass.finish(last, &mut out);
        self.strain.finish(last, &mut out);
        self.probe.finish(last, &mut out);
        self.energy.finish(last, &mut out);
        self.orbit.finish(last, &mut out);
        if let Some(h) = &self.heating {
            h.finish(last, &mut out);
        }
        self.work.finish(last, &mut out);
        (out, self.series)
    }
}
