"""Sweep the airship's empty mass and look at the final altitude error of each flight.

    pip install ./crates/airship-py        # once, from the repository root
    python examples/python/sweep_mass.py   # a table; a figure too when matplotlib is installed

Each flight is `airship simulate paper_nominal` with /plant/empty_mass_kg overridden. The
controller's nominal model is built from the same plant, so it knows the mass: the hold error
stays at a few micrometres while the thrust needed grows with the weight the balloon does not
carry, until the vertical force saturates (about 11 kg here) and the airship sinks (G is z up).
"""

import numpy as np

import airship

masses_kg = np.linspace(10.0, 12.0, 9)
flights = [airship.simulate("paper_nominal", **{"/plant/empty_mass_kg": float(m)}) for m in masses_kg]

print(f"{'empty mass kg':>14} {'final z error m':>16} {'max thrust N':>13} {'requirements':>13}")
for m, f in zip(masses_kg, flights):
    z_err = f.reference_m[-1, 2] - f.position_m[-1, 2]  # > 0: below the reference
    print(f"{m:14.2f} {z_err:16.3e} {np.nanmax(f.thrust_cmd_n):13.3f} {'pass' if f.passed else 'FAIL: ' + ', '.join(f.failed):>13}")

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("(matplotlib is not installed: no figure)")
else:
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for m, f in zip(masses_kg, flights):
        ax.plot(f.t_s, f.reference_m[:, 2] - f.position_m[:, 2], label=f"{m:.2f} kg")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("altitude error z_ref - z (m)")
    ax.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    fig.savefig("sweep_mass.png", dpi=120)
    print("figure: sweep_mass.png")
