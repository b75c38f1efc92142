"""Usage: python3 pinn/scripts/plane_mean_smoothing.py TRUTH.nc [TRUTH.nc ...]

How far a horizontally uniform field gets by averaging over height (pinn/README.md, "Smooth
mean profile"). Each TRUTH.nc is a `sim-host wind --out` export of the paper's box.

Two profiles per file and component (N, E; U_D's plane mean vanishes in the periodic box):
- `plane`: the full wind averaged over the horizontal grid at each height and time, the best
  profile a perfect horizontal sample gives; in the periodic box it keeps the turbulence's own
  plane mean for the whole mission;
- `cross5`: what five vehicles see climbing the paper's profile (slots at the centre and at
  (+-50, +-50) m, height z reached at t = 10 + 340 z / 1000 s), averaged per height.
Each is scored against the mean (turbulence-free) truth over every height and time, as metric
(c) is: as it is, smoothed by Gaussians of 15-240 m in height, and fitted by least squares with
polynomials in height of degree 1-8. The best of each family per file would be an oracle; the
mean over files of each fixed choice is what a default can expect."""
import sys
import numpy as np
import xarray as xr
from scipy.ndimage import gaussian_filter1d

SIGMAS_M = [15, 30, 60, 120, 240]
DEGREES = range(1, 9)
CROSS5 = [(0.0, 0.0), (-50.0, -50.0), (-50.0, 50.0), (50.0, -50.0), (50.0, 50.0)]


def rms(a):
    return float(np.sqrt(np.mean(a * a)))


def variants(profile, z):
    """The profile (per height, or per time and height) as it is, smoothed and fitted."""
    dz = z[1] - z[0]
    out = {"as is": profile}
    for s in SIGMAS_M:
        out[f"gauss {s} m"] = gaussian_filter1d(profile, s / dz, axis=-1, mode="nearest")
    zn = (z - z.mean()) / z.std()
    for d in DEGREES:
        basis = np.vander(zn, d + 1)
        coef, *_ = np.linalg.lstsq(basis, np.atleast_2d(profile).T, rcond=None)
        out[f"degree {d}"] = (basis @ coef).T.reshape(profile.shape)
    return out


def climb_sample(u, d):
    """The cross5 climb's per-height average of one component (t, z, y, x)."""
    z, x, y = d.z.values, d.x.values, d.y.values
    t = (d.t.values - d.t.values[0]) / np.timedelta64(1, "s")
    it = [int(np.argmin(abs(t - (10.0 + 340.0 * h / 1000.0)))) for h in z]
    cols = [(int(np.argmin(abs(x - n))), int(np.argmin(abs(y - e)))) for n, e in CROSS5]
    return np.array([np.mean([u[it[k], k, j, i] for i, j in cols]) for k in range(len(z))])


def main(paths):
    acc = {}
    for path in paths:
        d = xr.open_dataset(path)
        z = d.z.values
        for c in ["N", "E"]:
            u = d[f"U_{c}"].values
            mean = d[f"U_{c}_mean"].values
            for kind, prof in [("plane", u.mean(axis=(2, 3))), ("cross5", climb_sample(u, d))]:
                for name, p in variants(prof, z).items():
                    err = rms(np.broadcast_to(p, mean.shape) - mean)
                    acc.setdefault((kind, name), {}).setdefault(c, []).append(err)
    print(f"(c) of each profile, m/s, N / E, mean over {len(paths)} files")
    for kind in ["plane", "cross5"]:
        for (k, name), v in acc.items():
            if k == kind:
                print(f"  {kind:6} {name:12} {np.mean(v['N']):.3f} / {np.mean(v['E']):.3f}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
