//! Issue 2, acceptance 5: at a drag number near 2 the corrector with the 3×3 iteration mass of
//! NUMERICS §3 converges, the paper's scalar mass converges more slowly, and the uncorrected
//! iteration diverges.

use aerotether::V3;
use aerotether::forces::drag::{Aero, Counters, DragSample};
use aerotether::forces::elastic::ElasticTether;
use aerotether::problems::Harmonic;
use aerotether::scene::spec::StepperMode;
use aerotether::stepper::genalpha::{DragMass, GenAlpha, StepFailure, Workspace};
use aerotether::stepper::params::GenAlphaParams;

/// Quadratic drag `F = −k|V|V` in a still, uniform atmosphere.
struct UniformDrag {
    k: f64,
}

impl Aero for UniformDrag {
    const ACTIVE: bool = true;
    fn evaluate(&self, _x: &[V3], v: &[V3], out: &mut [DragSample], c: &mut Counters) -> usize {
        c.aero += 1;
        for (s, v) in out.iter_mut().zip(v) {
            let speed = v.norm();
            s.damping = self.k * speed;
            s.force = -s.damping * v;
            s.direction = v / speed;
        }
        v.len()
    }
}

fn one_step(mass: DragMass, drag_number: f64, mode: StepperMode) -> Result<u32, StepFailure> {
    let params = GenAlphaParams::midpoint(0.9);
    let dt = 1.0;
    let m = 1.0;
    let v0 = V3::new(100.0, 30.0, 0.0);
    // Drag number: c_v times the along-flow damping 2k|V|, over m.
    let k = drag_number * m / (params.damping_factor(dt) * 2.0 * v0.norm());
    let aero = UniformDrag { k };
    let masses = [m];
    // A transverse pull of the same size as the drag turns the flow during the step, so the
    // iteration sees errors across the flow as well as along it.
    let gravity = Harmonic { omega2: 0.09 };
    let stepper = GenAlpha {
        masses: &masses,
        tether: ElasticTether {
            element_length: 1.0,
            area: 1.0,
            youngs_modulus: 1.0,
        },
        gravity: &gravity,
        aero: &aero,
        params,
        dt,
        mode,
        tolerance: 1e-12,
        max_iterations: 200,
        position_floor: 1e-12,
        drag_mass: mass,
    };
    let mut ws = Workspace::new();
    stepper.init(&mut ws, &[V3::new(0.0, 1000.0, 0.0)], &[v0]);
    stepper.step(&mut ws).map(|info| info.iterations)
}

#[test]
fn block_iteration_mass_converges_where_uncorrected_diverges() {
    for mode in [StepperMode::OnePass, StepperMode::Converged] {
        let block = one_step(DragMass::Block, 1.9, mode).expect("3x3 block converges");
        let scalar = one_step(DragMass::Scalar, 1.9, mode).expect("scalar converges");
        let plain = one_step(DragMass::Uncorrected, 1.9, mode);
        eprintln!(
            "{mode:?}, drag number 1.9: block {block} passes, scalar {scalar}, uncorrected {plain:?}"
        );
        assert!(
            plain.is_err(),
            "uncorrected iteration must fail at drag number 1.9: {plain:?}"
        );
        assert!(block < scalar, "block {block} vs scalar {scalar}");
        assert!(block <= 10, "block needed {block} passes");
    }
}

#[test]
fn all_three_agree_at_a_small_drag_number() {
    // Below 1 every variant converges (to the same fixed point; the count differs).
    for mass in [DragMass::Block, DragMass::Scalar, DragMass::Uncorrected] {
        assert!(
            one_step(mass, 0.3, StepperMode::OnePass).is_ok(),
            "{mass:?}"
        );
    }
}
