"""The master's per-process caches: an FMU's modelDescription is parsed once per version of the
file (a run after another then costs milliseconds, not the parse and schema check again), and a
rewritten FMU is read afresh."""
import os
import shutil

from dlpm_cosim import master


def test_the_model_description_is_parsed_once_per_file_version(dist_dir, tmp_path):
    fmu = tmp_path / "DLPMController.fmu"
    shutil.copy(dist_dir / "DLPMController.fmu", fmu)
    first = master.model_description(fmu)
    assert master.model_description(str(fmu)) is first
    assert first.coSimulation.modelIdentifier == "DLPMController"
    # the same path, another version of the file (what `cargo xtask dist` does): parsed again
    st = fmu.stat()
    os.utime(fmu, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))
    again = master.model_description(fmu)
    assert again is not first
    assert [v.name for v in again.modelVariables] == [v.name for v in first.modelVariables]
    assert master.model_description(fmu) is again
