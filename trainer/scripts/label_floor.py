"""Usage: python3 trainer/scripts/label_floor.py DATASET_DIR (a `sim-host dataset` folder).

Causal smoothing of PERFECT wind knowledge against the paper's label: for each realization that
stayed in the domain, the true wind up to sample k (the log's wind_* columns) through causal
moving means of 1..21 samples, scored against the centred median-21 label at k + 1 (the time
the core's estimate after frame k is scored at), per component and regime, after the first
40 samples of each vehicle (the network's warm-up). The best window per regime and component
is what that smoother family reaches; it is no bound for an estimator that predicts (the
shipped default.bin scores below it in the moderate and high U_D cells)."""
import json, sys, numpy as np
from numpy.lib.stride_tricks import sliding_window_view as sw
root = sys.argv[1]
m = json.load(open(f"{root}/manifest.json"))
acc = {}
for f in m["flights"]:
    if f["summary"]["report"]["domain_exits"]:
        continue
    d = np.genfromtxt(f"{root}/{f['file']}", delimiter=",", names=True)
    for u in np.unique(d["uas"]):
        r = d[d["uas"] == u]
        for c, col in enumerate(["wind_n", "wind_e", "wind_d"]):
            w = r[col]
            pad = np.pad(w, 10, mode="constant", constant_values=np.nan)
            label = np.nanmedian(sw(pad, 21), axis=1)
            for k in range(1, 22):
                cm = np.convolve(w, np.ones(k) / k, mode="full")[: len(w)]
                cm[: k - 1] = np.nan
                e = (cm[:-1] - label[1:])[40:]
                e = e[np.isfinite(e)]
                a = acc.setdefault((f["regime"], c, k), [0.0, 0])
                a[0] += float(np.sum(e * e)); a[1] += e.size
for reg in ["low", "moderate", "high"]:
    row = []
    for c in range(3):
        best = min((np.sqrt(acc[(reg, c, k)][0] / acc[(reg, c, k)][1]), k) for k in range(1, 22))
        raw = np.sqrt(acc[(reg, c, 1)][0] / acc[(reg, c, 1)][1])
        row.append(f"{'NED'[c]}: raw {raw:.3f}, best {best[0]:.3f} (k={best[1]})")
    print(reg, " | ".join(row))
