//! A model that panics: the layer must turn the unwind into fmi2Fatal, put the instance in the
//! fatal state (everything but freeing refused) and keep the process alive.

use fmi2::types::*;
use fmi2::variables::Real;
use fmi2::{abi, Context, Decl, ModelError, ModelInfo, Slave, TableBuilder, View};

struct Panicky;

impl Slave for Panicky {
    type Vars = Real;
    type State = ();
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "Panicky",
            model_identifier: "Panicky",
            description: "panics in do_step",
            version: "0",
            author: "test",
            default_start_time: 0.0,
            default_stop_time: 1.0,
            default_step_size: 0.1,
            log_categories: &[],
        }
    }
    fn declare(t: &mut TableBuilder) -> Real {
        t.real("y", Decl::output("output"), 0.0)
    }
    fn initialize(_: &Real, _: &mut View, _: &mut Context) -> Result<Self, ModelError> {
        Ok(Panicky)
    }
    fn do_step(
        &mut self,
        _: &Real,
        _: &mut View,
        _: f64,
        _: f64,
        _: &mut Context,
    ) -> Result<(), ModelError> {
        let v: Vec<f64> = vec![];
        // An out-of-bounds index: the kind of bug the layer must contain.
        let _ = v[std::hint::black_box(3)];
        Ok(())
    }
    fn state(&self) {}
    fn restore(&mut self, _: &()) {}
}

#[test]
fn a_panic_in_the_model_becomes_fatal_and_the_process_lives() {
    let (table, _) = fmi2::description::table_of::<Panicky>();
    let guid = std::ffi::CString::new(fmi2::description::guid::<Panicky>(&table)).unwrap();
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    unsafe {
        let c = abi::instantiate::<Panicky>(
            c"p".as_ptr(),
            fmi2Type::CO_SIMULATION,
            guid.as_ptr(),
            std::ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(
            abi::enter_initialization_mode::<Panicky>(c),
            fmi2Status::fmi2OK
        );
        assert_eq!(
            abi::exit_initialization_mode::<Panicky>(c),
            fmi2Status::fmi2OK
        );
        assert_eq!(
            abi::do_step::<Panicky>(c, 0.0, 0.1, 0),
            fmi2Status::fmi2Fatal
        );
        // Fatal: nothing but freeing is allowed any more.
        assert_eq!(
            abi::do_step::<Panicky>(c, 0.0, 0.1, 0),
            fmi2Status::fmi2Error
        );
        assert_eq!(abi::reset::<Panicky>(c), fmi2Status::fmi2Error);
        abi::free_instance::<Panicky>(c);
    }
}
