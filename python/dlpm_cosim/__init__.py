"""Master-side glue for the DLPM FMUs: a plain fmpy co-simulation master (`master`; any pair
that keeps the FMU interface, a controller of your own too), the SSP and container builders
(`assemble`), parameters for fmpy's SSP runner (`ssp_parameters`), the plant's coil switching
for your own controller (`switching`), the deformation post-processing of the paper
(`analysis`, eqs. (14) and (15)) and the experiments (`experiments`)."""
from .parameters import ssp_parameters

__all__ = ["ssp_parameters"]
