//! Units known to the layer. Each unit becomes a `<Unit>` in `UnitDefinitions` (with its SI base
//! exponents where it has integer ones) and a `<SimpleType>` that Real variables declare as their
//! `declaredType`: that is how FMI 2.0 gives a variable its unit when the schema types in use
//! carry the unit on the type rather than on the variable.

/// A unit: its FMI name, the quantity (also the name of its SimpleType) and its SI base
/// exponents (kg, m, s, A, rad); `None` when not expressible with integer exponents.
#[derive(Clone, Copy, Debug)]
pub struct Unit {
    pub name: &'static str,
    pub quantity: &'static str,
    pub base: Option<[i32; 5]>,
}

/// All units the models may use.
pub const UNITS: &[Unit] = &[
    Unit {
        name: "s",
        quantity: "Time",
        base: Some([0, 0, 1, 0, 0]),
    },
    Unit {
        name: "Hz",
        quantity: "Frequency",
        base: Some([0, 0, -1, 0, 0]),
    },
    Unit {
        name: "m",
        quantity: "Length",
        base: Some([0, 1, 0, 0, 0]),
    },
    Unit {
        name: "m/s",
        quantity: "Velocity",
        base: Some([0, 1, -1, 0, 0]),
    },
    Unit {
        name: "m/s2",
        quantity: "Acceleration",
        base: Some([0, 1, -2, 0, 0]),
    },
    Unit {
        name: "m/s3",
        quantity: "Jerk",
        base: Some([0, 1, -3, 0, 0]),
    },
    Unit {
        name: "m/s4",
        quantity: "Snap",
        base: Some([0, 1, -4, 0, 0]),
    },
    Unit {
        name: "rad",
        quantity: "Angle",
        base: Some([0, 0, 0, 0, 1]),
    },
    Unit {
        name: "A",
        quantity: "Current",
        base: Some([0, 0, 0, 1, 0]),
    },
    Unit {
        name: "N",
        quantity: "Force",
        base: Some([1, 1, -2, 0, 0]),
    },
    Unit {
        name: "N.m",
        quantity: "Torque",
        base: Some([1, 2, -2, 0, 0]),
    },
    Unit {
        name: "kg",
        quantity: "Mass",
        base: Some([1, 0, 0, 0, 0]),
    },
    Unit {
        name: "kg.m2",
        quantity: "Inertia",
        base: Some([1, 2, 0, 0, 0]),
    },
    Unit {
        name: "N/m",
        quantity: "Stiffness",
        base: Some([1, 0, -2, 0, 0]),
    },
    Unit {
        name: "N.s/m",
        quantity: "Damping",
        base: Some([1, 0, -1, 0, 0]),
    },
    Unit {
        name: "1/s",
        quantity: "InverseTime",
        base: Some([0, 0, -1, 0, 0]),
    },
    Unit {
        name: "1",
        quantity: "Dimensionless",
        base: Some([0, 0, 0, 0, 0]),
    },
    // Coordinates of mass-normalised modes: displacement = Φ·q_f with Φ in 1/sqrt(kg).
    Unit {
        name: "m.kg0.5",
        quantity: "ModalCoordinate",
        base: None,
    },
    // Modal forces F_f = Φᵀ F_M, eq. (9).
    Unit {
        name: "N/kg0.5",
        quantity: "ModalForce",
        base: None,
    },
];

pub fn lookup(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|u| u.name == name)
}
