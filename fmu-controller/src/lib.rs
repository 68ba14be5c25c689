//! fmu-controller (work in progress)
