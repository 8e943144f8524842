//! Issue 2, acceptance 5: at a drag number near 2 the corrector with the 3×3 iteration mass of
//! NUMERICS §3 converges, the paper's scalar mass converges more slowly, and the uncorrected
//! iteration diverges.

use aerotether::V3;
use aerotether::forces::drag::{Aero, Counters, DragSample};
use aerotether::forces::elastic::ElasticTether;
use aerotether::problems::Harmonic;
use aerotether::stepper::{
    Convergence, Corrector, CorrectorSolver, DragMass, GenAlphaParams, Midpoint, Model,
    StepFailure, Stepper, Workspace,
};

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

/// One step at the given drag number: the corrector passes and the end state (x, v).
fn one_step(
    mass: DragMass,
    drag_number: f64,
    corrector: Corrector,
) -> Result<(u32, V3, V3), StepFailure> {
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
    let stepper = Midpoint {
        model: Model {
            masses: &masses,
            tether: ElasticTether {
                element_length: 1.0,
                area: 1.0,
                youngs_modulus: 1.0,
                viscosity: 0.0,
            },
            gravity: &gravity,
            aero: &aero,
        },
        params,
        dt,
        corrector,
        convergence: Convergence {
            tolerance: 1e-12,
            max_iterations: 200,
            position_floor: 1e-12,
            solver: CorrectorSolver::FixedPoint,
        },
        drag_mass: mass,
    };
    let mut ws = Workspace::new();
    stepper.init(&mut ws, &[V3::new(0.0, 1000.0, 0.0)], &[v0]);
    let info = stepper.step(&mut ws)?;
    Ok((info.iterations, ws.state.x[0], ws.state.v[0]))
}

#[test]
fn block_iteration_mass_converges_where_uncorrected_diverges() {
    for mode in [Corrector::OnePass, Corrector::Converged] {
        let block = one_step(DragMass::Block, 1.9, mode)
            .expect("3x3 block converges")
            .0;
        let scalar = one_step(DragMass::Scalar, 1.9, mode)
            .expect("scalar converges")
            .0;
        let plain = one_step(DragMass::Uncorrected, 1.9, mode).map(|r| r.0);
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

/// The iteration mass changes how fast the corrector converges, not where to: below drag
/// number 1 all three reach the same fixed point, to the corrector tolerance (1e-12 relative on
/// the position increment, here ~100 m, so ~1e-10 m), in both correctors.
#[test]
fn all_three_agree_at_a_small_drag_number() {
    for mode in [Corrector::OnePass, Corrector::Converged] {
        let (_, x_ref, v_ref) = one_step(DragMass::Block, 0.3, mode).expect("block converges");
        for mass in [DragMass::Scalar, DragMass::Uncorrected] {
            let (_, x, v) = one_step(mass, 0.3, mode).expect("converges below drag number 1");
            let (dx, dv) = ((x - x_ref).norm(), (v - v_ref).norm());
            eprintln!("{mode:?} {mass:?}: |dx| = {dx:.3e} m, |dv| = {dv:.3e} m/s");
            assert!(
                dx <= 1e-8,
                "{mode:?} {mass:?}: end positions differ by {dx} m"
            );
            assert!(
                dv <= 1e-8,
                "{mode:?} {mass:?}: end velocities differ by {dv} m/s"
            );
        }
    }
}
