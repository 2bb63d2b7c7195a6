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
    for system, colour, label in ((open_loop, "tab:red", "open loop $\\tilde G$"),
                                  (closed_loop, "tab:blue", "closed loop $\\tilde G_{cl}$")):
        sv = singular_values(system.A, system.B, system.C, system.D, omega)
        db = 20.0 * np.log10(np.maximum(sv, 1e-300))
        for k in range(db.shape[1]):
            ax.semilogx(omega, db[:, k], color=colour, lw=1.2,
                        label=label if k == 0 else None)
    ax.axhline(0.0, color="0.4", lw=0.8, ls="--")
    ax.plot([peak.peak_frequency], [peak.db], "o", color="tab:blue")
    ax.annotate(f"peak {peak.db:.1f} dB at {peak.peak_frequency:.2f} rad/s",
                (peak.peak_frequency, peak.db), textcoords="offset points",
                xytext=(-40, -22), color="tab:blue")
    ax.set_xlabel("frequency [rad/s]")
    ax.set_ylabel("singular values [dB]")
    ax.set_title(f"Sigma plot ({closed_loop.name}); x and y channels coincide")
    ax.set_ylim(max(ax.get_ylim()[0], -200.0), ax.get_ylim()[1])
    ax.grid(True, which="both", lw=0.3)
    ax.legend()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
