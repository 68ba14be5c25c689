"""Draw the first flexible mode shapes of the magnet plate like Fig. 4 of the paper.

Called by `dlpm modes --shapes OUT.png` (the script is embedded in the binary and run with the
Python that has matplotlib: $DLPM_PYTHON, ./.venv/bin/python or python3):

    python plot_mode_shapes.py shapes.json OUT.png

shapes.json: {"shapes": [{"index", "frequency_hz", "x_m", "y_m", "w"}], "aux_x_m", "aux_y_m",
"title"}; w is the z deflection of the top surface on the x_m × y_m grid (row-major in y).
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(src: str, dst: str) -> None:
    with open(src) as f:
        data = json.load(f)
    shapes = data["shapes"]
    fig, axes = plt.subplots(
        1, len(shapes), figsize=(4.2 * len(shapes) + 1.0, 4.4), squeeze=False, layout="constrained"
    )
    ax_x, ax_y = np.meshgrid(data["aux_x_m"], data["aux_y_m"])
    for ax, s in zip(axes[0], shapes):
        x = 1e3 * np.asarray(s["x_m"])
        y = 1e3 * np.asarray(s["y_m"])
        w = np.asarray(s["w"]).reshape(len(y), len(x))
        w = w / np.max(np.abs(w))
        cs = ax.contourf(x, y, w, levels=np.linspace(-1, 1, 21), cmap="RdBu_r")
        ax.contour(x, y, w, levels=[0.0], colors="k", linewidths=0.8)
        ax.plot(1e3 * ax_x.ravel(), 1e3 * ax_y.ravel(), "o", mfc="none", mec="k", ms=4)
        ax.set_aspect("equal")
        ax.set_title(f"mode {s['index']}: {s['frequency_hz']:.1f} Hz")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
    fig.colorbar(cs, ax=axes[0].tolist(), shrink=0.8, label="w / max|w|")
    fig.suptitle(data.get("title", ""))
    fig.savefig(dst, dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: plot_mode_shapes.py shapes.json OUT.png")
    main(sys.argv[1], sys.argv[2])
