"""Contact geometry of the reference case: S1002 wheels on 50E3 rails at 1:40, gauge 1435 mm.

Plots the rolling radius difference and the contact positions on wheel and rail over lateral shift
(-10 ... 10 mm), marks the flange contact jump of the approaching wheel and prints the equivalent conicity.

    python examples/reference_geometry.py [OUTDIR]
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from contact import TrackSetup
from contact.geometry import ContactGeometry, equivalent_conicity
from corrsim.figures import contact as plots


def main(outdir="out"):
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    geo = ContactGeometry(TrackSetup())
    table = geo.table(np.round(np.arange(-100, 101) * 1e-4, 10))
    dr = table.rolling_radius_difference
    jump = int(np.argmax(np.diff(dr)))
    cone = equivalent_conicity(geo, 0.003)

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    plots.contact_table_figure(table, ax1)
    ax1.set_title("S1002 on 50E3, 1:40, gauge 1435 mm")
    y = table.lateral_shift * 1e3
    ax2.plot(y, table.primary("wheel_lateral")[:, 1] * 1e3, label="right wheel S")
    ax2.plot(y, table.primary("rail_lateral")[:, 1] * 1e3, label="right rail u")
    ax2.plot(y, table.primary("wheel_lateral")[:, 0] * 1e3, "--", label="left wheel S")
    ax2.set_xlabel("lateral shift (mm)")
    ax2.set_ylabel("contact position (mm)")
    ax2.legend()
    ax2.grid(True)
    fig.tight_layout()
    fig.savefig(outdir / "reference_geometry.png", dpi=120)
    plt.close(fig)
    result = {"largest_dr_jump_at_shift": float(table.lateral_shift[jump]),
              "dr_jump": float(dr[jump + 1] - dr[jump]), **cone}
    print(f"largest jump of dr: {result['dr_jump'] * 1e3:.2f} mm between "
          f"{table.lateral_shift[jump] * 1e3:.1f} and {table.lateral_shift[jump + 1] * 1e3:.1f} mm of shift")
    print(f"equivalent conicity at 3 mm: {cone['harmonic']:.4f} (harmonic), {cone['secant']:.4f} (secant)")
    return result


if __name__ == "__main__":
    main(*sys.argv[1:])
