#!/usr/bin/env python3
"""The PINN's turbulence-prior weight that the observations' noise and the estimated covariance
imply, from one study case (pinn/docs/defaults.md, "The prior's weight against the noise").

Read as a posterior, the PINN's loss is
    mean_i sum_c w_ic r_ic^2  +  lambda * mean_j sum_c u'_jc^2
with w the observations' 1/sigma^2 normalised to mean 1. A Gaussian posterior over N independent
observations of noise s_ic and a turbulent part of variance sigma_t^2 spread over N_eff
independent volumes has, divided by N and multiplied by s_bar^2 = 1 / mean(1/s^2),
    lambda_c = s_bar_c^2 N_eff / (N sigma_t^2).
Every input is what the optimal interpolation estimated from the observations (its noise
scales times the estimator's stated 1-sigma, sigma(z) times its scale, L, the advection) and
what the case flew; the one assumption is the independent volume, 8 pi L^3 (the integral of an
exponential correlation exp(-r/L) over space), over the advected box
(210 m + |A| T) x 210 m x 1000 m.

usage: implied_turbulence_weight.py RESULT_JSON ESTIMATES_CSV
  RESULT_JSON    a case's result.json of `pinn study --method oi,...`
  ESTIMATES_CSV  `sim-host replay` of that case's flight.csv with the same estimator
"""
import csv
import json
import math
import sys


def main(result_path, estimates_path):
    with open(result_path) as f:
        result = json.load(f)
    est = result["oi"]["estimated"]
    p = est["params"]
    scales = [p["noise_scale"], p["noise_scale"], p["vertical_noise_scale"]]
    with open(estimates_path) as f:
        rows = list(csv.DictReader(f))
    stated = [
        [float(r[k]) for k in ("sigma_n", "sigma_e", "sigma_d")]
        for r in rows
        if all(math.isfinite(float(r[k])) for k in ("sigma_n", "sigma_e", "sigma_d"))
    ]
    if not stated:
        sys.exit(f"{estimates_path}: no row with a finite sigma_n, sigma_e, sigma_d")
    times = [float(r["t"]) for r in rows]
    duration = max(times) - min(times)
    speed = math.hypot(*est["advection"])
    length = p["length_scale"]
    n_eff = (210.0 + speed * duration) * 210.0 * 1000.0 / (8.0 * math.pi * length**3)
    n_obs = result["oi"]["n_conditioned"]
    sigma_t = {
        "horizontal": p["sigma_scale"] * sum(est["sigma"]["horizontal"]) / len(est["sigma"]["horizontal"]),
        "vertical": p["vertical_sigma_scale"] * sum(est["sigma"]["vertical"]) / len(est["sigma"]["vertical"]),
    }
    print(f"{result_path}: {n_obs} observations conditioned on (one per s), flight {duration:.0f} s, "
          f"advection {speed:.2f} m/s, L {length:.1f} m -> N_eff {n_eff:.1f}")
    for c, name in enumerate("NED"):
        s_bar2 = 1.0 / (sum(1.0 / (s[c] * scales[c]) ** 2 for s in stated) / len(stated))
        st = sigma_t["vertical" if c == 2 else "horizontal"]
        lam = s_bar2 * n_eff / (n_obs * st**2)
        print(f"  U_{name}: s_bar {math.sqrt(s_bar2):.3f} m/s, sigma_t {st:.3f} m/s -> lambda {lam:.1e}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
