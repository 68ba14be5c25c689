"""The plant's `sel[1..40]` input for a controller of your own: which copy of its coil each
amplifier drives (docs/design.md section 3.2; docs/cosim.md, "Your own controller").

Each of the 40 amplifiers is multiplexed onto the same coil in the four quadrants (1: (+,+),
2: (-,+), 3: (-,-), 4: (+,-) of the stator), translated copies 350 mm apart. The plant's
coupling tables cover, per amplifier, only the copy nearest the plate, so `sel[k]` must name that
quadrant (the plant refuses another with an fmi2Error naming the amplifier); near the line where
two copies are equally near either is accepted within the tables' 2.1 mm margin, which is what
lets our controller add a 0.5 mm hysteresis. 0 disconnects an amplifier.

The rule is `CoilArray::active_coils` (`dlpm/src/geometry/coil_array.rs`), asked of the `dlpm`
tool (`dlpm geometry --pose ... --json`) rather than written again here, so that ties (the
plate exactly halfway between two copies) fall the same way as in the plant. The tool is
`artefacts.dlpm_tool`'s: `$DLPM_BIN`, else the installed package's, else `dlpm` on the PATH,
else the checkout's build.
"""
import json
import subprocess

from .artefacts import dlpm_tool

N_AMPLIFIERS = 40
# Any height inside the stroke: the active coils depend on x and y only (m).
_Z_M = 0.008


def _geometry(x_m, y_m, dlpm_bin=None):
    out = subprocess.run([str(dlpm_tool(dlpm_bin)), "geometry", "--pose", f"{x_m},{y_m},{_Z_M},0,0,0", "--json"],
                         check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def coil_centre(amplifier, quadrant, dlpm_bin=None):
    """(x, y) of the centre of the coil that `amplifier` (1..40) drives when set to `quadrant`
    (1..4), m, stator frame (coil id 40·(quadrant − 1) + amplifier)."""
    if not 1 <= amplifier <= N_AMPLIFIERS or quadrant not in (1, 2, 3, 4):
        raise ValueError(f"expected amplifier 1..{N_AMPLIFIERS} and quadrant 1..4, got {amplifier}, {quadrant}")
    coil = {c["id"]: c for c in _geometry(0.0, 0.0, dlpm_bin)["coils"]}[N_AMPLIFIERS * (quadrant - 1) + amplifier]
    return tuple(coil["center"][:2])


def nearest_copy(x_m, y_m, dlpm_bin=None):
    """`sel[1..40]` for the plate's centre of mass at (x_m, y_m) (m, stator frame): per amplifier
    the quadrant of the copy the coil array's rule makes active. A list of 40 ints."""
    return [(c - 1) // N_AMPLIFIERS + 1 for c in _geometry(x_m, y_m, dlpm_bin)["active_coils"]]
