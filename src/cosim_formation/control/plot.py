"""The sigma plot of Fig. 12: singular values of the open and the closed loop."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim_formation.control.analysis import Transfer
from cosim_formation.control.norms import HinfNorm, singular_values

#: Frequency grid of the plot, rad/s.
SIGMA_OMEGA = np.logspace(-3, 3, 600)


def plot_sigma(path: str | Path, *, open_loop: Transfer, closed_loop: Transfer,
               peak: HinfNorm, omega: np.ndarray = SIGMA_OMEGA) -> Path:
    """Write a PNG with every singular value of both systems, dB against rad/s (log).

    Parameters
    ----------
    path : str or pathlib.Path
        Output PNG file.
    open_loop, closed_loop : Transfer
        The open-loop G~ and the closed-loop G~_cl (same inputs and outputs).
    peak : HinfNorm
        The closed loop's H-infinity norm, marked on the plot.
    omega : numpy.ndarray, optional
        Frequencies, rad/s, shape (k,).

    Returns
    -------
    pathlib.Path
        The file written.

    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    fig, ax = plt.subplots(figsize=(7.5, 4.5), layout="constrained")
    finite = []
    for system, colour, label in ((open_loop, "tab:red", "open loop $\\tilde G$"),
                                  (closed_loop, "tab:blue", "closed loop $\\tilde G_{cl}$")):
        sv = singular_values(system.A, system.B, system.C, system.D, omega)
        db = 20.0 * np.log10(np.maximum(sv, 1e-300))
        finite.append(db[sv > 0])
        for k in range(db.shape[1]):
            ax.semilogx(omega, db[:, k], color=colour, lw=1.2,
                        label=label if k == 0 else None)
    ax.axhline(0.0, color="0.4", lw=0.8, ls="--")
    # the peak's value goes into the legend, which matplotlib places away from the curves
    ax.plot([peak.peak_frequency], [peak.db], "o", color="tab:blue", ls="",
            label=f"peak {peak.db:.1f} dB at {peak.peak_frequency:.2f} rad/s")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("singular values [dB]")
    ax.set_title(f"Sigma plot ({closed_loop.name}); x and y channels coincide")
    # the range: every singular value drawn and the peak, 10 dB below and above
    shown = np.concatenate(finite)
    shown = np.append(shown[np.isfinite(shown)], peak.db)
    ax.set_ylim(float(shown.min() - 10.0), float(shown.max() + 10.0))
    ax.set_xlim(omega[0], omega[-1])
    ax.grid(True, which="both", lw=0.3)
    ax.legend(loc="best", fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
