//! The committed `modelDescription/DLPMPlant.xml` is what the code generates: the variable table
//! is the single source of truth. After an intended interface change, regenerate it with
//! `cargo xtask model-descriptions` and review the diff.

#[test]
fn committed_model_description_equals_the_generated_one() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../modelDescription/DLPMPlant.xml"
    );
    let committed =
        std::fs::read_to_string(path).expect("modelDescription/DLPMPlant.xml is missing");
    let generated = fmu_plant::model_description();
    if committed != generated {
        let line = committed
            .lines()
            .zip(generated.lines())
            .position(|(a, b)| a != b)
            .map(|i| i + 1)
            .unwrap_or(0);
        panic!("modelDescription/DLPMPlant.xml differs from the generated description (first at line {line}); run `cargo xtask model-descriptions`");
    }
}
