"""Master-side glue for the DLPM FMUs: a plain fmpy co-simulation master (`master`; any pair
that keeps the FMU interface, a controller of your own too), the SSP and container builders
(`assemble`), parameters for fmpy's SSP runner (`ssp_parameters`), the plant's coil switching
for your own controller (`switching`), the deformation post-processing of the paper
(`analysis`, eqs. (14) and (15)), the experiments (`experiments`, `reproduce`), the robustness
sweeps (`sweep`) and the `dlpm-cosim` command (`cli`).

Where the FMUs and the `dlpm` tool are (the installed package's, or a checkout's build):

    import dlpm_cosim
    dlpm_cosim.fmu_path("plant")      # DLPMPlant.fmu; also "controller", "system", "ssp"
    dlpm_cosim.dlpm_tool()            # the `dlpm` command-line tool
    dlpm_cosim.docs_dir(), dlpm_cosim.examples_dir()   # the user docs and the examples
"""
from .artefacts import dlpm_tool, docs_dir, examples_dir, fmu_path
from .parameters import ssp_parameters

__all__ = ["dlpm_tool", "docs_dir", "examples_dir", "fmu_path", "ssp_parameters"]
