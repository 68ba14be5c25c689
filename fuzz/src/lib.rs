//! Drives an FMU's exported FMI 2.0 and FMI 3.0 C functions with call sequences decoded from
//! fuzzer bytes. No equation of the paper here: this checks the `fmi2`/`fmi3` layers'
//! robustness against bad values and bad call order (FMI 2.0 §2.1.3 and FMI 3.0 state
//! machines, FMU states), not memory unsafety that a caller would cause (see
//! [`engine`]).
//!
//! One engine ([`engine`]: decoding, policy, values, oracles, the canonical-run comparison)
//! and two thin front ends ([`fmi2`], [`fmi3`]: function tables, status types, `nValues`,
//! each version's own functions). Each FMU crate exports the same C symbol names, so every
//! target is its own binary and reaches its FMU through tables built by [`api!`] and
//! [`api3!`].
//!
//! Oracles: every call returns one of the version's statuses (a `repr(C)` enum read back as
//! its integer, so an out-of-range value is caught, not undefined behaviour); the process does
//! not abort (libfuzzer-sys turns any panic, even one the layer catches and reports as an
//! error, into a crash: the layer is meant to refuse with errors, never to panic); after the
//! inputs a fresh instance runs a canonical sequence and must reproduce, bit for bit, the
//! outputs it gave before any fuzzing (FMI 3.0: also equal to FMI 2.0's), plus the model's own
//! check (Dahlquist's exact solution, the plant's free fall under gravity).

pub mod engine;
pub mod fmi2;
pub mod fmi3;
pub mod models;

pub use engine::{output, Policy, StepCap, Target};
pub use fmi2::{Api, Fmi2};
pub use fmi3::{Api3, Fmi3};
