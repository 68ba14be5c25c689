//! fmu-plant (work in progress)
