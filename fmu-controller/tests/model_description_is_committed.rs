//! The committed `modelDescription/DLPMController.xml` (FMI 2.0) and `modelDescription/fmi3/DLPMController.xml`
//! (FMI 3.0) are what the code generates: the variable table is the single source of truth of
//! both. After an intended interface change, regenerate them with
//! `cargo xtask model-descriptions` and review the diff.

fn check(committed_path: &str, generated: String) {
    let committed = std::fs::read_to_string(committed_path)
        .unwrap_or_else(|e| panic!("{committed_path} is missing: {e}"));
    if committed != generated {
        let line = committed
            .lines()
            .zip(generated.lines())
            .position(|(a, b)| a != b)
            .map(|i| i + 1)
            .unwrap_or(0);
        panic!("{committed_path} differs from the generated description (first at line {line}); run `cargo xtask model-descriptions`");
    }
}

#[test]
fn committed_model_description_equals_the_generated_one() {
    check(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../modelDescription/DLPMController.xml"
        ),
        fmu_controller::model_description(),
    );
}

#[test]
fn committed_fmi3_model_description_equals_the_generated_one() {
    check(
        concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../modelDescription/fmi3/DLPMController.xml"
        ),
        fmu_controller::model_description_fmi3(),
    );
}
