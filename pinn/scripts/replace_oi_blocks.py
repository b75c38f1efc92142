"""Replace the optimal interpolation's blocks of a committed study with a rerun's.

Usage: python3 pinn/scripts/replace_oi_blocks.py STUDY RERUN

STUDY holds a `pinn study --method oi,pinn` run; RERUN the same cases rerun with
`--method oi` after a change to the interpolation alone. The PINN reads none of the
interpolation's settings, so its blocks stand; each case's `result.json` and `recon.json`
get the rerun's `oi` block after checking that the two runs flew the same flight and scored the same baselines. Then run
`pinn study --merge STUDY --out STUDY` to rewrite the summary. Files are replaced whole
(written to a temporary name, then renamed).
"""

import filecmp
import json
import os
import sys

BASELINES = ("profile_of_true_wind", "profile_of_estimates", "plane_mean_of_truth")


def write_json(path, value):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(value, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)


def main(study, rerun):
    cases = sorted(d for d in os.listdir(study) if os.path.isdir(os.path.join(study, d)))
    if not cases:
        sys.exit(f"{study}: no case directories")
    for case in cases:
        old_dir, new_dir = os.path.join(study, case), os.path.join(rerun, case)
        if not os.path.isdir(new_dir):
            sys.exit(f"{new_dir}: missing (the rerun must cover every case of {study})")
        if not filecmp.cmp(os.path.join(old_dir, "flight.csv"), os.path.join(new_dir, "flight.csv"), shallow=False):
            sys.exit(f"{case}: flight.csv differs between {study} and {rerun}")
        old = json.load(open(os.path.join(old_dir, "result.json")))
        new = json.load(open(os.path.join(new_dir, "result.json")))
        for k in BASELINES + ("case", "noise", "estimator", "regime", "observations"):
            if old.get(k) != new.get(k):
                sys.exit(f"{case}: result.json field {k} differs between the runs")
        old["oi"] = new["oi"]
        write_json(os.path.join(old_dir, "result.json"), old)
        old_r = json.load(open(os.path.join(old_dir, "recon.json")))
        new_r = json.load(open(os.path.join(new_dir, "recon.json")))
        old_r["reconstruction"]["oi"] = new_r["reconstruction"]["oi"]
        write_json(os.path.join(old_dir, "recon.json"), old_r)
        print(f"{case}: oi block replaced")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
