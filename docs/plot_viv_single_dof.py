"""Plot the one-degree-of-freedom VIV harness (amplitude and frequency ratio against U_r, both
wake models, m* = 2.4 and 10) beside Govardhan & Williamson's lower-branch frequency and the
Strouhal law: documented figures, not targets (docs/physics.md §10).

    python docs/plot_viv_single_dof.py        # writes docs/viv_single_dof.png and prints the table

Part of ``make docs``; the package is imported from this checkout.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    sys.path.insert(0, str(ROOT))
    os.environ.setdefault("MPLCONFIGDIR", tempfile.mkdtemp(prefix="riser_mpl_"))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from riser_ros.model.viv.single_dof import (ElasticCylinders, lower_branch_frequency_ratio,
                                                synchronisation_end)
    ur = np.arange(2.0, 17.01, 0.5)
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    print("model            m*   peak A*  sync end U_r  f/f_n at U_r 9")
    for col, ms in enumerate((2.4, 10.0)):
        for model, style in (("facchinetti", "o-"), ("synchronisation", "s-")):
            r = ElasticCylinders(ms, 0.013 / ms, ur, model).run(150, 60)
            a, fr = r.amplitude(), r.frequency_ratio()
            axes[0, col].plot(ur, a, style, ms=3, label=model)
            axes[1, col].plot(ur, fr, style, ms=3, label=model)
            print(f"{model:15s} {ms:5.1f}  {a.max():6.3f}   {synchronisation_end(ur, a):5.1f}"
                  f"         {fr[np.argmin(abs(ur - 9))]:6.3f}")
        gw = lower_branch_frequency_ratio(ms)
        axes[1, col].axhline(gw, color="k", ls="--", lw=1,
                             label=f"G&W 2000 f*_lower = {gw:.3f}")
        axes[1, col].plot(ur, 0.2 * ur, color="0.6", lw=1, label="Strouhal f = 0.2 U / D")
        axes[1, col].set_ylim(0, 3.5)
        axes[0, col].set_title(f"m* = {ms:g}, m* zeta = 0.013")
        axes[1, col].set_xlabel("U_r = U / (f_n D) [-]")
        axes[0, col].legend(fontsize=7)
        axes[1, col].legend(fontsize=7)
    axes[0, 0].set_ylabel("A* = sqrt(2) RMS(Y) / D [-]")
    axes[1, 0].set_ylabel("f / f_n [-]")
    fig.tight_layout()
    out = ROOT / "docs" / "viv_single_dof.png"
    fig.savefig(out, dpi=110)
    print("wrote", out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
