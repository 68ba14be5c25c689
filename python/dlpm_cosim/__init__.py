"""Master-side glue for the DLPM FMUs: a plain fmpy co-simulation master (`master`), the
deformation post-processing of the paper (`analysis`, eqs. (14) and (15)), written once and
used by the experiments and the tests."""
