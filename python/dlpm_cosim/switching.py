"""The plant's `sel[1..40]` input for a controller of your own: which copy of its coil each
amplifier drives (docs/design.md section 3.2; docs/cosim.md, "Your own controller").

Each of the 40 amplifiers is multiplexed onto the same coil in the four quadrants (1: (+,+),
2: (-,+), 3: (-,-), 4: (+,-) of the stator), translated copies 350 mm apart. The plant's
coupling tables cover, per amplifier, only the copy nearest the plate, so `sel[k]` must name that
quadrant (the plant refuses another with an fmi2Error naming the amplifier); near the line where
two copies are equally near either is accepted within the tables' 2.1 mm margin, which is what
lets our controller add a 0.5 mm hysteresis. 0 disconnects an amplifier.

This is the rule of `CoilArray::active_coils` in `dlpm/src/geometry/coil_array.rs`, written
again here from the same layout (no FMU or binary needed); `tests/test_own_controller.py`
checks it against `dlpm geometry --json`.
"""

# The reference coil array (CoilArrayDesign::reference): per quadrant and layer 5 coils across
# the conductors at 70 mm pitch times 4 along them at 87.5 mm, a quadrant 350 mm square.
N_ACROSS, N_ALONG = 5, 4
PITCH_ACROSS_M, PITCH_ALONG_M = 0.070, 0.0875
N_AMPLIFIERS = 2 * N_ACROSS * N_ALONG
# A quadrant's sides as the Rust code computes them (5 * 0.07 is 0.35000000000000003, 4 * 0.0875
# exactly 0.35): the plate at y = 0 is exactly halfway between two copies of amplifiers 9-12,
# and only the same rounding gives the same tie, hence the same quadrant.
_EXT_ACROSS, _EXT_ALONG = N_ACROSS * PITCH_ACROSS_M, N_ALONG * PITCH_ALONG_M


def coil_centre(amplifier, quadrant):
    """(x, y) of the centre of the coil that `amplifier` (1..40) drives when set to `quadrant`
    (1..4), m, stator frame. Amplifiers 1-20 are top-layer coils (conductors along x), 21-40
    bottom-layer coils (conductors along y)."""
    if not 1 <= amplifier <= N_AMPLIFIERS or quadrant not in (1, 2, 3, 4):
        raise ValueError(f"expected amplifier 1..{N_AMPLIFIERS} and quadrant 1..4, got {amplifier}, {quadrant}")
    k = (amplifier - 1) % (N_ACROSS * N_ALONG)
    across = (k // N_ALONG + 0.5) * PITCH_ACROSS_M
    along = (k % N_ALONG + 0.5) * PITCH_ALONG_M
    top = amplifier <= N_ACROSS * N_ALONG
    x, y = (along, across) if top else (across, along)
    ext_x, ext_y = (_EXT_ALONG, _EXT_ACROSS) if top else (_EXT_ACROSS, _EXT_ALONG)
    ox, oy = {1: (0.0, 0.0), 2: (-ext_x, 0.0), 3: (-ext_x, -ext_y), 4: (0.0, -ext_y)}[quadrant]
    return ox + x, oy + y


def nearest_copy(x_m, y_m):
    """`sel[1..40]` for the plate's centre of mass at (x_m, y_m) (m, stator frame): per amplifier
    the quadrant whose copy is nearest in x-y, ties to the lower quadrant. A list of 40 ints."""
    sel = []
    for k in range(1, N_AMPLIFIERS + 1):
        best, best_q = float("inf"), 0
        for q in (1, 2, 3, 4):
            cx, cy = coil_centre(k, q)
            d2 = (cx - x_m) ** 2 + (cy - y_m) ** 2
            if d2 < best:
                best, best_q = d2, q
        sel.append(best_q)
    return sel
