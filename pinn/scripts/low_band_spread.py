"""Usage: python3 pinn/scripts/low_band_spread.py FLIGHT.csv [FLIGHT.csv ...]

Why the swarm's sigma_u is high in the lowest band (pinn/README.md, "What the swarm measured
about the turbulence"). Each FLIGHT.csv is a study case's flight log (e.g.
pinn/results/oi-none/*/flight.csv), which carries the true wind at every vehicle sample.

With perfect observations, the true wind at the vehicles once a second (as the interpolation
conditions on): its along-wind standard deviation per 200 m band about a cubic in height fitted
to all of it by least squares (as the interpolation's mean part is, over 0-1000 m), and about a
straight line fitted in each band alone. If the cubic's residual is above the line's in a band,
the spread there is the cubic's misfit to the mean, not turbulence."""
import sys
import numpy as np

BANDS = range(0, 1000, 200)

print("case            " + "".join(f"{lo:>4}-{lo + 200:<4} m cubic / line  " for lo in BANDS))
for path in sys.argv[1:]:
    d = np.genfromtxt(path, delimiter=",", names=True)
    keep = (np.abs(d["t"] - np.round(d["t"])) < 1e-6) & (-d["d"] > 5.0)
    h = -d["d"][keep]
    w = np.stack([d["wind_n"][keep], d["wind_e"][keep]], 1)
    x = h / 500.0 - 1.0
    basis = np.stack([np.ones_like(x), x, (3 * x**2 - 1) / 2, (5 * x**3 - 3 * x) / 2], 1)
    mean = basis @ np.linalg.lstsq(basis, w, rcond=None)[0]
    r = w - mean
    speed = np.hypot(mean[:, 0], mean[:, 1])
    u = (r[:, 0] * mean[:, 0] + r[:, 1] * mean[:, 1]) / speed
    cells = []
    for lo in BANDS:
        b = (h >= lo) & (h < lo + 200)
        line = np.stack([np.ones(b.sum()), h[b]], 1)
        about_line = u[b] - line @ np.linalg.lstsq(line, u[b], rcond=None)[0]
        cells.append(f"{u[b].std():>13.2f} / {about_line.std():.2f}  ")
    print(f"{path.split('/')[-2]:<16}" + "".join(cells))
