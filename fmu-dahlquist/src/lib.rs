//! fmu-dahlquist (work in progress)
