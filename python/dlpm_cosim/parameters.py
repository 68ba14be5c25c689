"""Parameters for fmpy's SSP runner from a plain dict.

`fmpy.ssp.simulation.simulate_ssp(..., parameter_set=...)` wants fmpy's `ParameterSet` object
(a dict fails with AttributeError), sets a parameter only when its component prefix matches
(another prefix is ignored without a word) and sets a Boolean to `value != 0`, so the text
"false" would switch it on. `ssp_parameters` builds that object from `{"plant.x0": 0.05,
"controller.ff_oa": True, ...}` and, given the SSP file, checks every name and value against
the FMUs inside it first.
"""
import difflib
import zipfile


def _variables(ssp):
    """component name -> {variable name: fmpy ModelVariable} of the FMUs in the SSP file."""
    from fmpy import read_model_description
    from fmpy.ssp.ssd import find_components, read_ssd

    out = {}
    with zipfile.ZipFile(ssp) as z:
        for comp in find_components(read_ssd(str(ssp)).system):
            with z.open(comp.source) as f:
                md = read_model_description(f, validate=False)
            out[comp.name] = {v.name: v for v in md.modelVariables}
    return out


def _converted(name, value, var):
    """The value as fmpy's runner sets it for `var`'s type, or ValueError."""
    if var.causality not in ("parameter", "input"):
        raise ValueError(f"{name}: a {var.causality} variable cannot be set")
    if var.type == "String":
        raise ValueError(f"{name}: fmpy's SSP runner cannot set String variables (it raises "
                         "'Unsupported type'); give a config file through the container FMU "
                         "(dist/DLPMSystem.fmu) or dlpm_cosim.master.run instead")
    if var.type == "Boolean":
        if isinstance(value, str):
            if value.lower() not in ("true", "false"):
                raise ValueError(f"{name}: expected a Boolean, got {value!r}")
            value = value.lower() == "true"
        if value not in (True, False, 0, 1):
            raise ValueError(f"{name}: expected a Boolean, got {value!r}")
        return int(bool(value))
    if isinstance(value, str):
        raise ValueError(f"{name}: expected a number for this {var.type} parameter, got the text {value!r}")
    if var.type == "Integer":
        if int(value) != value:
            raise ValueError(f"{name}: expected a whole number, got {value!r}")
        return int(value)
    return float(value)


def ssp_parameters(values, ssp=None):
    """fmpy's `ParameterSet` of `values` (dict: "component.variable" -> value; Booleans as
    True/False, 0/1 or "true"/"false"), for `simulate_ssp(..., parameter_set=...)`:

        from fmpy.ssp.simulation import simulate_ssp
        from dlpm_cosim import ssp_parameters
        r = simulate_ssp("dist/dlpm.ssp", stop_time=0.3, step_size=1e-4,
                         parameter_set=ssp_parameters({"plant.y0": -0.02, "controller.y_ref": -0.02,
                                                       "controller.ff_oa": True}, ssp="dist/dlpm.ssp"))

    With `ssp` (the file's path) a name the file's FMUs do not have is a KeyError naming the
    nearest ones, a value of the wrong kind a ValueError, and each value is converted to its
    variable's type (Booleans to 1/0); without it Booleans become 1/0 and the names are only
    checked for a "component." prefix."""
    from fmpy.ssp.ssd import Parameter, ParameterSet

    known = _variables(ssp) if ssp is not None else None
    params = []
    for name, value in values.items():
        comp, dot, var = name.partition(".")
        if not dot or not var:
            raise KeyError(f"{name!r}: expected 'component.variable', e.g. 'plant.x0'")
        if known is not None:
            if comp not in known:
                raise KeyError(f"{name!r}: no component {comp!r} in {ssp} (it has {sorted(known)})")
            if var not in known[comp]:
                near = difflib.get_close_matches(var, list(known[comp]), n=3)
                raise KeyError(f"{name!r}: {comp} has no variable {var!r}" + (f"; nearest: {near}" if near else ""))
            value = _converted(name, value, known[comp][var])
        elif isinstance(value, bool):
            value = int(value)
        params.append(Parameter(name=name, value=value))
    return ParameterSet(name="dlpm_cosim", parameters=params)
