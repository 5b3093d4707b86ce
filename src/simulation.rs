//! A state with its workspace, ready to step: the setup every driver (run loop, validations,
//! benchmark, tests) needs, in one place.

use crate::case::{self, Case};
use crate::physics::free_surface;
use crate::state::State;
use crate::step::{self, StepError, StepStats, Workspace};

pub struct Simulation<const D: usize> {
    pub state: State<D>,
    pub ws: Workspace<D>,
}

impl<const D: usize> Simulation<D> {
    /// Sorts the particles into cell order and flags the initial free surface.
    pub fn new(mut state: State<D>) -> Result<Self, String> {
        let mut ws = Workspace::new(&state)?;
        step::reorder(&mut state, &mut ws).map_err(|e| e.to_string())?;
        let (threshold, dx) = (state.settings.free_surface_threshold, state.settings.dx);
        free_surface::detect(&mut state.particles, &ws.neighbours.pairs, threshold, dx);
        Ok(Self { state, ws })
    }

    /// Continues a state as it is (a restart): no reordering, so the particle order, and with
    /// it every sum, is that of the run that wrote the checkpoint.
    pub fn resume(state: State<D>) -> Result<Self, String> {
        let ws = Workspace::new(&state)?;
        Ok(Self { state, ws })
    }

    /// Builds the pair list of the current particles where the workspace holds none for them:
    /// a run continued from a checkpoint at its end time takes no step that would build it, and
    /// its totals still sum over the pairs. The particles are not reordered.
    pub fn ensure_pairs(&mut self) -> Result<(), String> {
        let p = &self.state.particles;
        if self.ws.neighbours.pairs.offsets.len() == p.len() + 1 {
            return Ok(());
        }
        self.ws
            .neighbours
            .rebuild(&p.position, &p.kind, &self.state.kernel)
            .map_err(|e| e.to_string())
    }

    /// One step of at most `max_dt`.
    pub fn step(&mut self, max_dt: f64) -> Result<StepStats, StepError> {
        // Run the whole step on a pool thread: the step's many parallel loops then start as local
        // tasks instead of each waking the pool from outside (which dominated small problems).
        let (state, ws) = (&mut self.state, &mut self.ws);
        rayon::scope(|_| step::step(state, ws, max_dt))
    }

    /// Drops what the solvers keep between steps only for speed (the PPE's multigrid
    /// hierarchy, and with it the viscous solve's, which is rebuilt whenever the PPE's is), so
    /// that the next step is the one a run continued from a checkpoint of this state makes.
    pub fn forget_preconditioners(&mut self) {
        self.ws.ppe.forget_hierarchy();
    }

    /// Whether the next step builds its PPE hierarchy anew, so that a run continued from a
    /// checkpoint of this state (which starts without one) makes the same steps.
    pub fn can_stop_exactly(&self) -> bool {
        self.ws
            .ppe
            .will_rebuild_hierarchy(self.state.settings.multigrid_reuse)
    }

    /// Steps until the time reaches `t` exactly (the last step is shortened).
    pub fn advance_to(&mut self, t: f64) -> Result<(), StepError> {
        self.advance_to_with(t, |_, _| {})
    }

    /// `advance_to`, handing every step's figures and the state after it to `each`.
    pub fn advance_to_with(
        &mut self,
        t: f64,
        mut each: impl FnMut(&StepStats, &State<D>),
    ) -> Result<(), StepError> {
        while self.state.time < t * (1.0 - 1e-12) {
            let remaining = t - self.state.time;
            let stats = self.step(remaining)?;
            each(&stats, &self.state);
        }
        Ok(())
    }
}

impl Simulation<2> {
    /// Builds a case and prepares it to step.
    pub fn from_case(case: &Case) -> Result<Self, String> {
        let (state, _) = case::build(case)?;
        Self::new(state)
    }
}
