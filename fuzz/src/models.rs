//! What the targets know of their models, shared by the FMI 2.0 and FMI 3.0 targets of one
//! library: the policies (what is kept away from the fuzzer because it is slow, not wrong) and
//! the models' own checks of the canonical run.

use crate::engine::{output, Abi, Outputs, Policy, StepCap, Target};

/// Dahlquist: nothing to keep away.
pub const DAHLQUIST_POLICY: Policy = Policy {
    restricted_reals: &[],
    restricted_ints: &[],
    file_params: &[],
    step_cap: None,
};

/// The plant: `realism` stays off — on, the plant asks for coupling tables of scattered
/// magnets (per `seed`) and of a plate with another modulus and corner mass, a table build of
/// minutes inside one input (the fuzzer ran into one: an input past the 120 s timeout). The
/// damping ratio is set only to its default or to values initialisation must refuse (it was
/// part of the table key; kept so). The `config` file only to files that must be refused. Its
/// step costs the same whatever its length (one exact discretisation of the held inputs): no
/// step cap.
pub const PLANT_POLICY: Policy = Policy {
    restricted_reals: &[("zeta", &[0.01, 1.0, 1.5, -0.1, f64::NAN, f64::INFINITY])],
    restricted_ints: &[("realism", &[0])],
    file_params: &["config"],
    step_cap: None,
};

/// The controller computes every sample (T_s = 0.1 ms) of a step, one by one, up to
/// `max_samples` (`fmu_controller::MAX_SAMPLES_PER_STEP`, 10⁵: 10 s): an accepted step longer
/// than 1 ms becomes 1 ms (10 samples). Longer steps run no other code (the same sample, more
/// often); steps beyond the limit (with a margin for the grid tolerance of 1e-6 T_s), ∞, NaN,
/// negative ones stay as fuzzed, and are refused at once. (A function of the limit, not the
/// FMU crate's constant: this library links no FMU crate, each target links its own.)
pub const fn controller_policy(max_samples: f64) -> Policy {
    Policy {
        restricted_reals: &[],
        restricted_ints: &[],
        file_params: &["config"],
        step_cap: Some(StepCap {
            above_s: 1e-3,
            up_to_s: max_samples * 1e-4 * (1.0 + 1e-3),
        }),
    }
}

/// Dahlquist's x(t) = x0·exp(k·t) with the defaults x0 = 1, k = −1: exact to rounding after
/// the canonical three steps of 0.1 s (three factors exp(k·h)).
pub fn dahlquist_exact(out: &[(String, f64)]) {
    let x = output(out, "x");
    let exact = (-0.3f64).exp();
    assert!(
        (x - exact).abs() <= 4.0 * f64::EPSILON * exact,
        "x(0.3) = {x}, exact {exact}"
    );
}

/// Step of the plant's canonical run, s.
pub const PLANT_H_S: f64 = 1e-4;

/// The plant with zero currents (the defaults) after one step of [`PLANT_H_S`] from z at
/// nominal levitation (`fmu_plant::nominal_z_m()`): no current, no force from the coils (no
/// iron), so free fall from rest, Δz = −g·h²/2 (within 1 %).
pub fn plant_free_fall(out: &[(String, f64)], nominal_z_m: f64) {
    let dz = output(out, "q[3]") - nominal_z_m;
    let expect = -0.5 * 9.81 * PLANT_H_S * PLANT_H_S;
    assert!(
        (dz - expect).abs() <= 0.01 * expect.abs(),
        "z after one step of free fall moved {dz} m, expected {expect} m"
    );
}

/// The Dahlquist targets: a fresh instance every input (cheap), checked after every input
/// against the canonical run of three steps of 0.1 s and the exact solution.
pub const fn dahlquist<A: Abi + 'static>(abi: &'static A) -> Target<A> {
    Target {
        abi,
        policy: DAHLQUIST_POLICY,
        check_every: 1,
        steps: 3,
        h_s: 0.1,
        keep_alive: false,
        base_prologue: false,
        physics: Some(dahlquist_exact),
    }
}

/// The plant targets: the base instance and an instance kept alive (the tables stay loaded),
/// the fresh-instance check every 64th input (the canonical run: defaults — nominal
/// levitation, realism off —, zero currents, one step; then the free fall, `physics`, which
/// needs the FMU crate's nominal z).
pub const fn plant<A: Abi + 'static>(abi: &'static A, physics: fn(&Outputs)) -> Target<A> {
    Target {
        abi,
        policy: PLANT_POLICY,
        check_every: 64,
        steps: 1,
        h_s: PLANT_H_S,
        keep_alive: true,
        base_prologue: true,
        physics: Some(physics),
    }
}

/// The controller targets: the base instance and an instance kept alive, the fresh-instance
/// check (defaults, two samples of 0.1 ms) every 16th input, the step cap of
/// [`controller_policy`].
pub const fn controller<A: Abi + 'static>(abi: &'static A, max_samples: f64) -> Target<A> {
    Target {
        abi,
        policy: controller_policy(max_samples),
        check_every: 16,
        steps: 2,
        h_s: 1e-4,
        keep_alive: true,
        base_prologue: true,
        physics: None,
    }
}
