#!/usr/bin/python3
"""Reliability diagram of a stability classifier: calibration_plot.py CALIBRATION.json OUT.png

Reads graspflow evaluate stability's calibration file (schema graspflow.calibration) and writes
OUT.png: left, per group of grasps (dataset, near, far), the share held in the shake test against
the mean predicted probability in each bin, with the diagonal of perfect calibration and the
expected calibration error (ECE) in the legend; right, how many predictions fall in each bin (log
scale). Written under a temporary name and renamed when complete.
Exit status: 0 done, 2 bad input, 3 matplotlib missing.
"""
import os
import sys

from plot_support import die, load_json, pyplot, save


def load(path):
    doc = load_json(path, "graspflow.calibration", "calibration file")
    groups = doc.get("groups")
    if not isinstance(groups, list) or not groups:
        die(2, f"{path}: 'groups' is missing, empty or not a list")
    for i, g in enumerate(groups):
        for key in ("name", "grasps", "bins", "expected_calibration_error"):
            if not isinstance(g, dict) or key not in g:
                die(2, f"{path}: groups[{i}] has no '{key}'")
        for k, b in enumerate(g["bins"]):
            for key in ("lower", "upper", "count", "mean_probability", "positive_rate"):
                if not isinstance(b, dict) or key not in b:
                    die(2, f"{path}: groups[{i}].bins[{k}] has no '{key}'")
    return doc


def main():
    if len(sys.argv) != 3:
        die(2, "usage: calibration_plot.py CALIBRATION.json OUT.png")
    doc = load(sys.argv[1])
    out = sys.argv[2]
    plt = pyplot()

    fig, (ax, hist) = plt.subplots(1, 2, figsize=(10, 4.5))
    ax.plot([0, 1], [0, 1], color="0.6", linestyle="--", linewidth=1, label="perfectly calibrated")
    for g in doc["groups"]:
        bins = [b for b in g["bins"] if b["count"] > 0]
        if not bins:
            continue
        ece = g["expected_calibration_error"]
        label = f"{g['name']} ({g['grasps']} grasps, ECE {ece:.3f})" if ece is not None else g["name"]
        ax.plot([b["mean_probability"] for b in bins], [b["positive_rate"] for b in bins],
                marker="o", label=label)
        centres = [(b["lower"] + b["upper"]) / 2 for b in g["bins"]]
        hist.plot(centres, [max(b["count"], 0.5) for b in g["bins"]], marker=".", label=g["name"])
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("mean predicted probability of held")
    ax.set_ylabel("share held in the shake test")
    ax.set_title("Reliability on the unseen objects")
    ax.legend(loc="upper left", fontsize=8)
    hist.set_yscale("log")
    hist.set_xlim(0, 1)
    hist.set_xlabel("predicted probability (bin centre)")
    hist.set_ylabel("grasps in the bin")
    hist.set_title("Predictions per bin")
    hist.legend(fontsize=8)
    fig.suptitle(os.path.basename(str(doc.get("model", ""))), fontsize=9)
    fig.tight_layout()
    save(fig, out)


if __name__ == "__main__":
    main()
