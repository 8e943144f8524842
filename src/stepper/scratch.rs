//! The buffers each scheme works in, one type per scheme. They sit below both the schemes
//! ([`super::midpoint`], [`super::implicit`]), which read and write them, and the
//! [`super::Workspace`], which owns them: so the workspace need not know the schemes. Buffers
//! are resized, never shrunk, so a workspace reused across runs allocates only when a run has
//! more nodes than any before.

use super::chain::BlockChain;
use crate::V3;
use crate::forces::drag::DragSample;

/// Clears each buffer and resizes it to `len` copies of `value`.
fn resize_all<T: Clone>(buffers: &mut [&mut Vec<T>], len: usize, value: T) {
    for b in buffers {
        b.clear();
        b.resize(len, value.clone());
    }
}

/// The buffers of one mid-point step (`super::Midpoint`). The Newton corrector's cross-step
/// policy is not here but in [`super::newton_stop::NewtonStop`]; the factors it keeps are
/// `tangent`.
#[derive(Debug, Default, Clone)]
pub(crate) struct MidpointScratch {
    /// Position increment of the step being computed [m].
    pub(super) dx: Vec<V3>,
    /// Velocity and acceleration of the iterate.
    pub(super) v1: Vec<V3>,
    pub(super) a1: Vec<V3>,
    /// Forces of the pass, and the conservative part the one-pass corrector evaluates once.
    pub(super) f: Vec<V3>,
    pub(super) f_cons: Vec<V3>,
    /// Mid-step positions and velocities at which drag is evaluated.
    pub(super) xm: Vec<V3>,
    pub(super) vm: Vec<V3>,
    /// Drag samples of the last evaluation.
    pub(super) drag: Vec<DragSample>,
    /// Whether `drag` may hold a non-zero sample (cleared when a pass skips the model).
    pub(super) drag_live: bool,
    /// Start-of-step element vectors and end strains of the pass.
    pub(super) d0: Vec<V3>,
    pub(super) eps1: Vec<f64>,
    /// Viscous stress of each element at the last force evaluation (damped tether only).
    pub(super) visc: Vec<f64>,
    /// One-pass, damped tether: increments `dt·v_n + ½dt²a_n` (the predicted mid-step
    /// velocity) over which the viscous strain rate is taken.
    pub(super) dx_rate: Vec<V3>,
    /// Newton corrector: the tangent and its factors (kept across steps), the residual and the
    /// acceleration update.
    pub(super) tangent: BlockChain,
    pub(super) rhs: Vec<V3>,
    pub(super) delta: Vec<V3>,
}

impl MidpointScratch {
    /// Sizes every buffer for `nodes` nodes.
    pub(super) fn resize(&mut self, nodes: usize) {
        let z = V3::zeros();
        let mut vectors = [
            &mut self.dx,
            &mut self.v1,
            &mut self.a1,
            &mut self.f,
            &mut self.f_cons,
            &mut self.xm,
            &mut self.vm,
            &mut self.dx_rate,
            &mut self.rhs,
            &mut self.delta,
        ];
        resize_all(&mut vectors, nodes, z);
        resize_all(&mut [&mut self.drag], nodes, DragSample::default());
        let elements = nodes.saturating_sub(1);
        resize_all(&mut [&mut self.d0], elements, z);
        resize_all(&mut [&mut self.eps1, &mut self.visc], elements, 0.0);
        self.tangent.resize(nodes);
    }

    /// Marks the drag samples for clearing (after the run driver restored a saved state).
    pub(crate) fn invalidate(&mut self) {
        self.drag_live = true;
    }
}

/// The buffers of one implicit step (`super::Implicit`): state at the generalized mid-point,
/// forces, and the block-tridiagonal tangent.
#[derive(Debug, Default, Clone)]
pub(crate) struct ImplicitScratch {
    /// Position increment, velocity and acceleration of the iterate.
    pub(super) dx: Vec<V3>,
    pub(super) v1: Vec<V3>,
    pub(super) a1: Vec<V3>,
    /// Forces of the iteration.
    pub(super) f: Vec<V3>,
    /// Positions and velocities at the generalized mid-point.
    pub(super) xm: Vec<V3>,
    pub(super) vm: Vec<V3>,
    /// Drag samples of the last evaluation.
    pub(super) drag: Vec<DragSample>,
    /// Start-of-step element vectors.
    pub(super) d0: Vec<V3>,
    /// Viscous stress of each element at the last Newton iteration (damped tether only).
    pub(super) visc: Vec<f64>,
    /// The tangent, Newton's residual and its solution.
    pub(super) tangent: BlockChain,
    pub(super) rhs: Vec<V3>,
    pub(super) delta: Vec<V3>,
}

impl ImplicitScratch {
    /// Sizes every buffer for `nodes` nodes.
    pub(super) fn resize(&mut self, nodes: usize) {
        let z3 = V3::zeros();
        let mut vectors = [
            &mut self.dx,
            &mut self.v1,
            &mut self.a1,
            &mut self.f,
            &mut self.xm,
            &mut self.vm,
            &mut self.rhs,
            &mut self.delta,
        ];
        resize_all(&mut vectors, nodes, z3);
        resize_all(&mut [&mut self.drag], nodes, DragSample::default());
        resize_all(&mut [&mut self.d0], nodes.saturating_sub(1), z3);
        resize_all(&mut [&mut self.visc], nodes.saturating_sub(1), 0.0);
        self.tangent.resize(nodes);
    }

    /// Solves the block-tridiagonal system: `delta = S⁻¹ rhs`. Returns false when a pivot
    /// block is singular.
    pub(super) fn solve(&mut self) -> bool {
        if !self.tangent.factor() {
            return false;
        }
        self.tangent.solve(&mut self.rhs, &mut self.delta);
        true
    }
}
