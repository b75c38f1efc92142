"""Usage: python3 pinn/scripts/vehicle_error_model.py FLIGHT.csv ESTIMATES.csv [FLIGHT.csv ESTIMATES.csv ...]

Does a vehicle's slowly varying estimate error follow its airspeed? (pinn/docs/oi.md, "Which
bias".) A constant specific-force error f on a vehicle (an accelerometer or tilt bias) reaches
the drag inversion's wind as J^-1 f, J = c (|V| I + V V^T / |V|) the Jacobian of the drag
c |V| V: larger where the airspeed is low, so not the constant per vehicle the prior has.

FLIGHT.csv is a flight log with the true wind (`sim-host fly ... --noise typical`),
ESTIMATES.csv its replay through the core (`sim-host replay --log FLIGHT.csv --noise typical`).
Per vehicle, once a second after 20 s: the horizontal error's slow part (a 30 s running mean)
and its RMS about a constant (the prior's per-vehicle term), about J^-1 f alone and about both,
the airspeed taken from the estimate as the interpolation would."""
import sys
import numpy as np

C_XY = 0.017027  # the paper's airframe: rho C_d,xy / (2 m), 1/m
WINDOW = 30


def rms(r):
    return np.sqrt(np.mean(np.square(r)))


args = sys.argv[1:]
if not args or len(args) % 2:
    sys.exit(__doc__)
print("flight  uas  slow RMS  about a constant  about J^-1 f  about both  (m/s)")
for flight, estimates in zip(args[::2], args[1::2]):
    f = np.genfromtxt(flight, delimiter=",", names=True)
    e = np.genfromtxt(estimates, delimiter=",", names=True)
    if len(f) != len(e) or np.any(f["t"] != e["t"]) or np.any(f["uas"] != e["uas"]):
        sys.exit(f"{estimates}: rows do not match {flight} (replay that log)")
    keep = (f["t"] >= 20) & (np.abs(f["t"] - np.round(f["t"])) < 1e-6)
    for uas in np.unique(f["uas"][keep]):
        k = keep & (f["uas"] == uas)
        err = np.stack([e["est_n"][k] - f["wind_n"][k], e["est_e"][k] - f["wind_e"][k]], 1)
        v = np.stack([f[c][k] - e[x][k] for c, x in (("vn", "est_n"), ("ve", "est_e"), ("vd", "est_d"))], 1)
        speed = np.linalg.norm(v, axis=1)
        jinv = np.array([np.linalg.inv(C_XY * (s * np.eye(2) + np.outer(h[:2], h[:2]) / s)) for h, s in zip(v, speed)])
        kernel = np.ones(WINDOW) / WINDOW
        slow = np.stack([np.convolve(err[:, i], kernel, mode="same") for i in range(2)], 1)[WINDOW:-WINDOW]
        a = jinv[WINDOW:-WINDOW].reshape(-1, 2)
        y = slow.reshape(-1)
        const = np.tile(np.eye(2), (len(slow), 1))
        fits = []
        for x in (const, a, np.hstack([a, const])):
            beta = np.linalg.lstsq(x, y, rcond=None)[0]
            fits.append(rms(y - x @ beta))
        print(f"{flight.split('/')[-1]:<7} {int(uas):>3}  {rms(slow):8.3f}  {fits[0]:16.3f}  {fits[1]:12.3f}  {fits[2]:10.3f}")
