//! fmi2 (work in progress)
