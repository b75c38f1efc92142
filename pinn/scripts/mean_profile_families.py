"""Usage: python3 pinn/scripts/mean_profile_families.py TRUTH.nc [TRUTH.nc ...]

What the family of a steady mean profile M(z) can reach against the mean truth, before any
network (pinn/README.md, "Power-law mean profile"). Each TRUTH.nc is a `sim-host wind --out`
export of the paper's box, scored over its first 400 s as metric (c) is.

Per file and horizontal component:
- `gust`: the mean truth against its own time average per height: what no steady profile can
  remove (the paper's slow gust, dU sin(2 pi t / T) added to the speed, is the mean's only time
  dependence);
- for two samples of the wind, `plane` (the full wind averaged over the horizontal grid, then
  over time: a perfect horizontal sample) and `cross5` (the per-height average of what five
  vehicles see climbing the paper's profile, slots at the centre and at (+-50, +-50) m, height
  z reached at t = 10 + 340 z / 1000 s): the sample as it is, the least-squares cubic in
  height through it, and the least-squares power law with linear veer through it
  (U = u_ref (max(z, 10 m) / 10 m)^alpha, gamma = gamma_0 + veer z, the truth's own family).
Prints the mean over files of each, N / E, then each file's N."""
import sys
import numpy as np
import xarray as xr
from scipy.optimize import least_squares

CROSS5 = [(0.0, 0.0), (-50.0, -50.0), (-50.0, 50.0), (50.0, -50.0), (50.0, 50.0)]
Z_REF = 10.0


def rms(a):
    return float(np.sqrt(np.mean(a * a)))


def power_law(p, z):
    u_ref, alpha, gamma0, veer = p
    speed = u_ref * (np.maximum(z, Z_REF) / Z_REF) ** alpha
    gamma = gamma0 + veer * z
    return -speed * np.cos(gamma), -speed * np.sin(gamma)


def fit_power_law(z, n, e):
    start = [np.hypot(n, e).mean() / 2.0, 0.2, np.arctan2(-e.mean(), -n.mean()), 0.0]

    def residual(p):
        fn, fe = power_law(p, z)
        return np.concatenate([fn - n, fe - e])

    return power_law(least_squares(residual, start).x, z)


def cubic(z, y):
    zn = (z - z.mean()) / z.std()
    basis = np.vander(zn, 4)
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return basis @ coef


def main(paths):
    acc = {}

    def add(key, n, e):
        acc.setdefault(key, []).append((n, e))

    for path in paths:
        d = xr.open_dataset(path)
        z, x, y = d.z.values, d.x.values, d.y.values
        t = (d.t.values - d.t.values[0]) / np.timedelta64(1, "s")
        sel = t <= 400.0
        t = t[sel]
        mean = {c: d[f"U_{c}_mean"].values[sel] for c in "NE"}
        mean = {c: m[:, :, 0, 0] if m.ndim == 4 else m for c, m in mean.items()}
        full = {c: d[f"U_{c}"].values[sel] for c in "NE"}
        add("gust (no steady profile removes it)",
            *[rms(mean[c] - mean[c].mean(axis=0, keepdims=True)) for c in "NE"])
        it = [int(np.argmin(abs(t - (10.0 + 340.0 * h / 1000.0)))) for h in z]
        cols = [(int(np.argmin(abs(x - a))), int(np.argmin(abs(y - b)))) for a, b in CROSS5]
        samples = {
            "plane": {c: full[c].mean(axis=(0, 2, 3)) for c in "NE"},
            "cross5": {
                c: np.array([np.mean([full[c][it[k], k, j, i] for i, j in cols])
                             for k in range(len(z))])
                for c in "NE"
            },
        }
        for name, s in samples.items():
            fn, fe = fit_power_law(z, s["N"], s["E"])
            for label, (pn, pe) in {
                "as it is": (s["N"], s["E"]),
                "cubic": (cubic(z, s["N"]), cubic(z, s["E"])),
                "power law + veer": (fn, fe),
            }.items():
                add(f"{name}, {label}", rms(mean["N"] - pn[None]), rms(mean["E"] - pe[None]))
    print(f"{len(paths)} truths; (c) RMSE m/s, mean N / E, then each file's N")
    for key, v in acc.items():
        v = np.array(v)
        print(f"  {key:<38} {v[:, 0].mean():.3f} / {v[:, 1].mean():.3f}   {np.round(v[:, 0], 3)}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
