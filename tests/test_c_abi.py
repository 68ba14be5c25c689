"""The exported C functions against the official FMI 2.0 and FMI 3.0 headers that fmpy ships.

For each FMU, a C file includes fmpy's `fmi2Functions.h` and then a header generated from our
Rust signatures (`fmi2/src/cdecl.rs`, written by `cargo xtask dist` into target/fmi2-abi/). A
prototype that disagrees with the header's declaration is a 'conflicting types' error; each
symbol is also assigned to the header's function type with incompatible pointer types as errors,
and the program is linked against the FMU's shared library and run. The FMI 3.0 functions of the
same library (`fmi3/src/cdecl.rs`, `target/fmi2-abi/<id>.fmi3.h`) are checked the same way
against `fmi3Functions.h`, all 75 of them."""
import os
import pathlib
import subprocess
import zipfile

import fmpy
import pytest

FUNCTIONS = """GetTypesPlatform GetVersion SetDebugLogging Instantiate FreeInstance SetupExperiment
EnterInitializationMode ExitInitializationMode Terminate Reset GetReal GetInteger GetBoolean GetString
SetReal SetInteger SetBoolean SetString GetFMUstate SetFMUstate FreeFMUstate SerializedFMUstateSize
SerializeFMUstate DeSerializeFMUstate GetDirectionalDerivative SetRealInputDerivatives
GetRealOutputDerivatives DoStep CancelStep GetStatus GetRealStatus GetIntegerStatus GetBooleanStatus
GetStringStatus""".split()

# every function of fmi3Functions.h, in its order
FUNCTIONS3 = """GetVersion SetDebugLogging InstantiateModelExchange InstantiateCoSimulation
InstantiateScheduledExecution FreeInstance EnterInitializationMode ExitInitializationMode EnterEventMode
Terminate Reset GetFloat32 GetFloat64 GetInt8 GetUInt8 GetInt16 GetUInt16 GetInt32 GetUInt32 GetInt64
GetUInt64 GetBoolean GetString GetBinary GetClock SetFloat32 SetFloat64 SetInt8 SetUInt8 SetInt16
SetUInt16 SetInt32 SetUInt32 SetInt64 SetUInt64 SetBoolean SetString SetBinary SetClock
GetNumberOfVariableDependencies GetVariableDependencies GetFMUState SetFMUState FreeFMUState
SerializedFMUStateSize SerializeFMUState DeserializeFMUState GetDirectionalDerivative
GetAdjointDerivative EnterConfigurationMode ExitConfigurationMode GetIntervalDecimal
GetIntervalFraction GetShiftDecimal GetShiftFraction SetIntervalDecimal SetIntervalFraction
SetShiftDecimal SetShiftFraction EvaluateDiscreteStates UpdateDiscreteStates EnterContinuousTimeMode
CompletedIntegratorStep SetTime SetContinuousStates GetContinuousStateDerivatives GetEventIndicators
GetContinuousStates GetNominalsOfContinuousStates GetNumberOfEventIndicators
GetNumberOfContinuousStates EnterStepMode GetOutputDerivatives DoStep ActivateModelPartition""".split()

HEADERS = pathlib.Path(fmpy.__file__).parent / "c-code"
ABI_DIR = pathlib.Path(os.environ.get("DLPM_ABI_DIR", pathlib.Path(__file__).parent.parent / "target" / "fmi2-abi"))


def compile_against_headers(tmp_path, abi_header: str, so: pathlib.Path, fmi=2):
    (tmp_path / "ours.h").write_text(abi_header)
    names = FUNCTIONS if fmi == 2 else FUNCTIONS3
    body = "".join(f"    fmi{fmi}{f}TYPE* p{f} = fmi{fmi}{f};\n    (void)p{f};\n" for f in names)
    version = ("\"%s %s\\n\", fmi2GetVersion(), fmi2GetTypesPlatform()" if fmi == 2
               else "\"%s\\n\", fmi3GetVersion()")
    (tmp_path / "check.c").write_text(
        f'#include "fmi{fmi}Functions.h"\n#include "ours.h"\n#include <stdio.h>\n'
        f"int main(void) {{\n{body}    printf({version});\n    return 0;\n}}\n"
    )
    cmd = ["gcc", "-std=c11", "-Wall", "-Werror=incompatible-pointer-types", "-Werror",
           f"-I{HEADERS}", f"-I{tmp_path}", str(tmp_path / "check.c"), str(so),
           f"-Wl,-rpath,{so.parent}", "-o", str(tmp_path / "check")]
    return subprocess.run(cmd, capture_output=True, text=True)


@pytest.mark.parametrize("name", ["DLPMPlant", "DLPMController", "Dahlquist"])
def test_exported_functions_match_the_official_header(tmp_path, dist_dir, name):
    with zipfile.ZipFile(dist_dir / f"{name}.fmu") as z:
        z.extract(f"binaries/linux64/{name}.so", tmp_path)
    so = tmp_path / "binaries" / "linux64" / f"{name}.so"
    header = (ABI_DIR / f"{name}.h").read_text()
    assert header.count("fmi2") >= len(FUNCTIONS)
    r = compile_against_headers(tmp_path, header, so)
    assert r.returncode == 0, r.stderr
    out = subprocess.run([str(tmp_path / "check")], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["2.0", "default"]


def test_the_check_catches_a_wrong_signature(tmp_path, dist_dir):
    """The same check must fail when one argument type is wrong (here fmi2Boolean as double)."""
    with zipfile.ZipFile(dist_dir / "Dahlquist.fmu") as z:
        z.extract("binaries/linux64/Dahlquist.so", tmp_path)
    so = tmp_path / "binaries" / "linux64" / "Dahlquist.so"
    header = (ABI_DIR / "Dahlquist.h").read_text()
    wrong = header.replace("double communicationStepSize, int noSetFMUStatePriorToCurrentPoint",
                           "double communicationStepSize, double noSetFMUStatePriorToCurrentPoint")
    assert wrong != header
    r = compile_against_headers(tmp_path, wrong, so)
    assert r.returncode != 0
    assert "conflicting types" in r.stderr


@pytest.mark.parametrize("name", ["DLPMPlant", "DLPMController", "Dahlquist"])
def test_exported_fmi3_functions_match_the_official_header(tmp_path, dist_dir, name):
    with zipfile.ZipFile(dist_dir / "fmi3" / f"{name}.fmu") as z:
        z.extract(f"binaries/x86_64-linux/{name}.so", tmp_path)
    so = tmp_path / "binaries" / "x86_64-linux" / f"{name}.so"
    header = (ABI_DIR / f"{name}.fmi3.h").read_text()
    assert header.count("fmi3") >= len(FUNCTIONS3)
    r = compile_against_headers(tmp_path, header, so, fmi=3)
    assert r.returncode == 0, r.stderr
    out = subprocess.run([str(tmp_path / "check")], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["3.0"]


def test_the_fmi3_check_catches_a_wrong_signature(tmp_path, dist_dir):
    """An argument of the wrong width (fmi3Int32 values declared as 64-bit) must fail to compile."""
    with zipfile.ZipFile(dist_dir / "fmi3" / "Dahlquist.fmu") as z:
        z.extract("binaries/x86_64-linux/Dahlquist.so", tmp_path)
    so = tmp_path / "binaries" / "x86_64-linux" / "Dahlquist.so"
    header = (ABI_DIR / "Dahlquist.fmi3.h").read_text()
    wrong = header.replace("size_t nValueReferences, int* values", "size_t nValueReferences, long* values")
    assert wrong != header
    r = compile_against_headers(tmp_path, wrong, so, fmi=3)
    assert r.returncode != 0
    assert "conflicting types" in r.stderr
