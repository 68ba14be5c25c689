"""The assembled system in the two standard packagings fmpy runs:

- an SSP 1.0 file (`SystemStructure.ssd` + both FMUs under `resources/`), run by
  `fmpy.ssp.simulation.simulate_ssp`. fmpy's SSP runner steps every component over
  [t_k, t_k + h] with the connector values of t_k, then copies outputs to inputs (Jacobi): the
  plant's currents are one sample old, as with `master.run`. Before the first exchange its
  connectors hold 0, so during the first step the plant sees i = 0 and sel = 0 (amplifiers
  disconnected): the plate falls freely for 100 us (0.05 um), then the loop takes over.
- a container FMU (fmpy's `container_fmu`), one FMU that `fmpy simulate` runs. Its bundled
  binary steps the components in order (parallelDoStep false) and applies the connections
  after each step: the controller (first) sees y(t_k) and its new currents reach the plant
  (second) within the same step, i.e. no sample of delay beyond the controller's own. The
  container sets the controller's `comm_delay` to 0 to match (exposed as `controller.comm_delay`).

Connections (docs/design.md section 5): plant y[1..9] -> controller y[1..9]; controller i[1..40] ->
plant i[1..40]; controller sel[1..40] -> plant sel[1..40]; plant offset_meas[1..6] -> controller
offset_meas[1..6] (the eddy-current reading of the metrology offset).
"""
import pathlib
import shutil
import tempfile
import zipfile
from xml.sax.saxutils import quoteattr

from fmpy import read_model_description

N_Y, N_I, N_OFFSET = 9, 40, 6


def connections():
    """(start element, start connector, end element, end connector, type)."""
    out = [("plant", f"y[{k}]", "controller", f"y[{k}]", "Real") for k in range(1, N_Y + 1)]
    out += [("controller", f"i[{k}]", "plant", f"i[{k}]", "Real") for k in range(1, N_I + 1)]
    out += [("controller", f"sel[{k}]", "plant", f"sel[{k}]", "Integer") for k in range(1, N_I + 1)]
    out += [("plant", f"offset_meas[{k}]", "controller", f"offset_meas[{k}]", "Real") for k in range(1, N_OFFSET + 1)]
    return out


def ssd_text(stop_time=1.0):
    conns = connections()
    connectors = {"plant": [], "controller": []}
    for a, ca, b, cb, typ in conns:
        connectors[a].append((ca, "output", typ))
        connectors[b].append((cb, "input", typ))
    # unconnected outputs, so that a runner records them (fmpy's result holds the connectors)
    for name in [f"zaux[{k}]" for k in range(1, 26)] + [f"q[{k}]" for k in range(1, 7)] + ["gap"]:
        connectors["plant"].append((name, "output", "Real"))
    for name in [f"qhat[{k}]" for k in range(1, 7)] + [f"r[{k}]" for k in range(1, 7)]:
        connectors["controller"].append((name, "output", "Real"))
    sources = {"plant": "resources/DLPMPlant.fmu", "controller": "resources/DLPMController.fmu"}
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"',
        '    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="DLPM">',
        '  <ssd:System name="DLPM" description="Double layer planar motor: plant and overactuated controller">',
        "    <ssd:Elements>",
    ]
    # controller first: the order fmpy's runner steps them in (irrelevant for its Jacobi scheme)
    for comp in ("controller", "plant"):
        lines.append(
            f'      <ssd:Component name="{comp}" type="application/x-fmu-sharedlibrary" source="{sources[comp]}">'
        )
        lines.append("        <ssd:Connectors>")
        for name, kind, typ in connectors[comp]:
            lines.append(f"          <ssd:Connector name={quoteattr(name)} kind=\"{kind}\"><ssc:{typ}/></ssd:Connector>")
        lines.append("        </ssd:Connectors>")
        lines.append("      </ssd:Component>")
    lines.append("    </ssd:Elements>")
    lines.append("    <ssd:Connections>")
    for a, ca, b, cb, _ in conns:
        lines.append(
            f"      <ssd:Connection startElement=\"{a}\" startConnector={quoteattr(ca)} endElement=\"{b}\" endConnector={quoteattr(cb)}/>"
        )
    lines.append("    </ssd:Connections>")
    lines.append("  </ssd:System>")
    lines.append(f'  <ssd:DefaultExperiment startTime="0.0" stopTime="{stop_time}"/>')
    lines.append("</ssd:SystemStructureDescription>")
    return "\n".join(lines) + "\n"


def make_ssp(dist_dir, out_path, stop_time=1.0):
    """Writes the SSP file (zip: SystemStructure.ssd, resources/*.fmu). Returns its path."""
    dist_dir, out_path = pathlib.Path(dist_dir), pathlib.Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out_path, "w", zipfile.ZIP_STORED) as z:
        z.writestr("SystemStructure.ssd", ssd_text(stop_time))
        for name in ("DLPMPlant.fmu", "DLPMController.fmu"):
            z.write(dist_dir / name, f"resources/{name}")
    return out_path


# The outputs dist/DLPMSystem.fmu exposes, per component. The controller's i and sel are what
# the plant receives (the plant's inputs, connected inside the container, are not exposed:
# its connection would overwrite any value set from outside before the plant steps).
CONTAINER_OUTPUTS = {"plant": ("y", "zaux", "q", "qf", "gap", "W", "Ff"),
                     "controller": ("qhat", "r", "qfhat", "i", "sel", "What", "Ffhat")}


def container_defaults(dist_dir):
    """What `cargo xtask dist` exposes in dist/DLPMSystem.fmu: the outputs CONTAINER_OUTPUTS,
    and every parameter of both FMUs, `config` included (as `plant.x0`, `controller.dist_amp`,
    `controller.config`, ...)."""
    dist_dir = pathlib.Path(dist_dir)
    mds = {"plant": read_model_description(str(dist_dir / "DLPMPlant.fmu")),
           "controller": read_model_description(str(dist_dir / "DLPMController.fmu"))}
    exposed, parameters = [], []
    for comp, md in mds.items():
        for v in md.modelVariables:
            base = v.name.split("[")[0]
            if v.causality == "output" and base in CONTAINER_OUTPUTS[comp]:
                exposed.append((comp, v.name))
            elif v.causality == "parameter" and v.type in ("Real", "Integer", "Boolean", "String"):
                parameters.append((comp, v.name))
    return {"exposed": exposed, "parameters": parameters}


def make_container(dist_dir, out_path, exposed=None, parameters=None, step=1e-4):
    """Writes a container FMU of the pair with fmpy's container_fmu. `exposed`: list of
    (component, variable) outputs to expose (default: the plant's q, zaux, gap and the
    controller's qhat); `parameters`: list of (component, variable) parameters to expose under
    the name `component.variable` (set them when simulating the container)."""
    from fmpy.container_fmu import Configuration
    from fmpy.container_fmu.config import Component, Connection
    from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, ModelVariable, Unknown

    dist_dir, out_path = pathlib.Path(dist_dir), pathlib.Path(out_path)
    files = {"controller": dist_dir / "DLPMController.fmu", "plant": dist_dir / "DLPMPlant.fmu"}
    mds = {k: read_model_description(str(v)) for k, v in files.items()}
    comps = {k: Component(name=k, filename=files[k], modelDescription=mds[k]) for k in ("controller", "plant")}
    var = {k: {v.name: v for v in md.modelVariables} for k, md in mds.items()}

    def typed(v):
        # docs/design.md section 8: the container binary expects Float64/Int32 in connections
        c = ModelVariable(name=v.name, causality=v.causality, variability=v.variability)
        c.type = {"Real": "Float64", "Integer": "Int32"}.get(v.type, v.type)
        c.valueReference = v.valueReference
        return c

    conns = []
    for a, ca, b, cb, _ in connections():
        conns.append(Connection(startElement=comps[a], startConnectors=[typed(var[a][ca])],
                                endElement=comps[b], endConnectors=[typed(var[b][cb])]))
    md = ModelDescription()
    md.fmiVersion = "2.0"
    md.modelName = "DLPMSystem"
    md.guid = "{5c1e4f0e-2b7a-4d8e-9f6a-d1b9a0c00d01}"
    md.instantiationToken = md.guid
    md.description = "DLPM plant + overactuated controller (container of DLPMPlant.fmu and DLPMController.fmu)"
    md.coSimulation = CoSimulation(modelIdentifier="container_fmu")
    md.coSimulation.fixedInternalStepSize = step
    md.coSimulation.canHandleVariableCommunicationStepSize = True
    md.defaultExperiment = DefaultExperiment(startTime="0", stopTime="0.1", stepSize=str(step))
    exposed = exposed or (
        [("plant", f"q[{k}]") for k in range(1, 7)]
        + [("plant", f"zaux[{k}]") for k in range(1, 26)]
        + [("plant", "gap")]
        + [("controller", f"qhat[{k}]") for k in range(1, 7)]
    )
    # The bundled container binary serves value reference 0 as the time (found by trying: without
    # this variable every exposed value came out one reference late), so it comes first and
    # is not mapped to a component.
    t = ModelVariable(name="time", causality="independent", variability="continuous")
    t.type = "Real"
    t.description = "Simulation time"
    md.modelVariables.append(t)
    mappings = {}
    # The container steps the controller first and applies the connections after each step: its
    # currents reach the plant within the same step, no sample of communication delay, which the
    # controller's delay compensation must know (its comm_delay, 1 for a Jacobi master).
    starts = {("controller", "comm_delay"): "0"}
    wanted = list(exposed) + list(parameters or [])
    wanted += [k for k in starts if k not in wanted and k[1] in var[k[0]]]
    for comp, name in wanted:
        src = var[comp][name]
        v = ModelVariable(name=f"{comp}.{name}", causality=src.causality, variability=src.variability)
        v.type = src.type
        v.start = starts.get((comp, name), src.start)
        v.description = src.description
        if src.causality == "output":
            v.initial = "calculated"
            v.start = None
        md.modelVariables.append(v)
        mappings[v] = [(comps[comp], src)]
    # ModelStructure, which fmpy's container writer leaves empty: every output, and as initial
    # unknowns the outputs computed at initialisation (dependencies not given: on every input,
    # as FMI 2.0 reads the absence), so that `fmpy validate` accepts the container
    md.outputs = [Unknown(variable=v) for v in md.modelVariables if v.causality == "output"]
    md.initialUnknowns = [Unknown(variable=v) for v in md.modelVariables
                          if (v.causality == "output" and v.initial in ("approx", "calculated"))
                          or v.causality == "calculatedParameter"]
    config = Configuration(parallelDoStep=False, modelDescription=md,
                           components=[comps["controller"], comps["plant"]],
                           connections=conns, variableMappings=mappings)
    _write_container(config, out_path)
    return out_path


def _write_container(config, out_path):
    """What fmpy's `create_container_fmu` writes (the nested FMUs under resources/<name>/,
    modelDescription.xml with value references 0, 1, ... in variable order, which its binary
    relies on, resources/container.json and the bundled binary), zipped with the coupling
    tables stored: fmpy's own archive step deflates their 67 MB (by 10 %), about 5 s of the
    7.7 s of CPU the whole build took (DLPM FMUs exist for linux64 only, so only that binary)."""
    import fmpy.container_fmu as cfmu
    from fmpy.container_fmu import write_configuration
    from fmpy.model_description import write_model_description

    out_path = pathlib.Path(out_path)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="container-"))
    try:
        for comp in config.components:
            with zipfile.ZipFile(comp.filename) as z:
                z.extractall(tmp / "resources" / pathlib.Path(comp.filename).stem)
        config.modelDescription.coSimulation.modelIdentifier = "container_fmu"
        for i, v in enumerate(config.modelDescription.modelVariables):
            v.valueReference = i
        write_model_description(config.modelDescription, tmp / "modelDescription.xml")
        write_configuration(config, tmp / "resources" / "container.json")
        binary = pathlib.Path(cfmu.__file__).parent / "binaries" / "x86_64-linux" / "container_fmu.so"
        (tmp / "binaries" / "linux64").mkdir(parents=True)
        shutil.copyfile(binary, tmp / "binaries" / "linux64" / "container_fmu.so")
        out_path.parent.mkdir(parents=True, exist_ok=True)
        part = out_path.with_name(out_path.name + ".part")
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED, compresslevel=6) as z:
            for f in sorted(p for p in tmp.rglob("*") if p.is_file()):
                # the coupling tables (doubles) deflate by 10 % for 2 s of CPU each: stored
                kind = zipfile.ZIP_STORED if f.suffix == ".bin" else zipfile.ZIP_DEFLATED
                z.write(f, f.relative_to(tmp).as_posix(), compress_type=kind)
        part.replace(out_path)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
