//! `Dahlquist`: the test model of the `fmi2` layer (not part of the DLPM). Dahlquist's test
//! equation dx/dt = k·x with x(0) = x0 has the analytic solution x(t) = x0·exp(k·(t − t0)); each
//! step multiplies by exp(k·h) (exact for any h), so a co-simulation can be compared with the
//! analytic solution to rounding. It also declares one variable of each FMI type, so that the
//! layer's get/set paths are exercised end to end.

use fmi2::variables::{Boolean, Integer, Real, Str};
use fmi2::{Context, Decl, ModelError, ModelInfo, Slave, TableBuilder, View};
use serde::{Deserialize, Serialize};

pub struct Vars {
    x0: Real,
    k: Real,
    label: Str,
    hold: Boolean,
    x: Real,
    steps: Integer,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct State {
    x: f64,
    steps: i32,
}

pub struct Dahlquist {
    state: State,
}

impl Slave for Dahlquist {
    type Vars = Vars;
    type State = State;

    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "Dahlquist",
            model_identifier: "Dahlquist",
            description: "Test model of the fmi2 layer: dx/dt = k*x, x(0) = x0, propagated exactly (x <- x*exp(k*h))",
            version: env!("CARGO_PKG_VERSION"),
            author: "DLPM co-simulation project",
            default_start_time: 0.0,
            default_stop_time: 10.0,
            default_step_size: 0.1,
            log_categories: &[],
        }
    }

    fn declare(t: &mut TableBuilder) -> Vars {
        Vars {
            x0: t.real(
                "x0",
                Decl::parameter("Initial value x(t0)").range(-1e6, 1e6),
                1.0,
            ),
            k: t.real(
                "k",
                Decl::tunable("Rate k of dx/dt = k*x")
                    .unit("1/s")
                    .range(-1e3, 1e3),
                -1.0,
            ),
            label: t.string(
                "label",
                Decl::parameter(
                    "Free text label (at most 1000 characters); exercises String parameters",
                ),
                "dahlquist",
            ),
            hold: t.boolean(
                "hold",
                Decl::input("When true, x is held (dx/dt = 0) during the step"),
                false,
            ),
            x: t.real("x", Decl::output("State x(t)"), 1.0),
            steps: t.integer("steps", Decl::discrete_output("Number of steps taken"), 0),
        }
    }

    fn initialize(v: &Vars, view: &mut View, _ctx: &mut Context) -> Result<Self, ModelError> {
        let x0 = view.real(v.x0);
        if view.string(v.label).len() > 1000 {
            return Err(ModelError::error(format!(
                "label: expected at most 1000 characters, got {}",
                view.string(v.label).len()
            )));
        }
        view.set_real(v.x, x0);
        view.set_integer(v.steps, 0);
        Ok(Dahlquist {
            state: State { x: x0, steps: 0 },
        })
    }

    fn do_step(
        &mut self,
        v: &Vars,
        view: &mut View,
        _t: f64,
        h: f64,
        _ctx: &mut Context,
    ) -> Result<(), ModelError> {
        if !view.boolean(v.hold) {
            self.state.x *= (view.real(v.k) * h).exp();
        }
        self.state.steps = self.state.steps.saturating_add(1);
        view.set_real(v.x, self.state.x);
        view.set_integer(v.steps, self.state.steps);
        Ok(())
    }

    fn state(&self) -> State {
        self.state.clone()
    }

    fn restore(&mut self, s: &State) {
        self.state = s.clone();
    }
}

fmi2::export_fmu!(Dahlquist);
// The FMI 3.0 ABI of the same model, in the same library (fmi3* symbols beside the fmi2* ones).
fmi3::export_fmu!(Dahlquist);

/// The model description written into `Dahlquist.fmu`.
pub fn model_description() -> String {
    fmi2::description::model_description_xml::<Dahlquist>()
}

/// The FMI 3.0 model description written into the FMI 3.0 `Dahlquist.fmu`.
pub fn model_description_fmi3() -> String {
    fmi3::description::model_description_xml::<Dahlquist>()
}
