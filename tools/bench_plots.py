#!/usr/bin/python3
"""Plots of a refinement benchmark: bench_plots.py RESULTS.json OUT_DIR

Writes OUT_DIR/boxplots.png: one panel per classifier set, one box per sampler x method of the
per-object relative improvement (successes after / before), the objects as points over the boxes
and a dashed line at 1 (no change).
When the rows hold coverage (reference_successes not null), also OUT_DIR/coverage.png: one panel
per classifier set, the pooled success rate against the median coverage across objects, one
point per sampler and method and one for the samples before refinement, a line from "before" to
each method (a method that buys success with coverage points up and to the left).
Each file is written under a temporary name and renamed when complete.
Exit status: 0 done, 2 bad input, 3 matplotlib missing.
"""
import os
import sys

from plot_support import die, load_json, pyplot, save


def load_rows(path):
    doc = load_json(path, "graspflow.bench", "benchmark result")
    rows = doc.get("rows")
    if not isinstance(rows, list):
        die(2, f"{path}: 'rows' is missing or not a list")
    for i, row in enumerate(rows):
        for key in ("sampler", "method", "classifiers", "relative_improvement", "skipped"):
            if not isinstance(row, dict) or key not in row:
                die(2, f"{path}: rows[{i}] has no '{key}'")
        value = row["relative_improvement"]
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
            die(2, f"{path}: rows[{i}].relative_improvement is not a number or null")
    return doc, rows


def coverage_points(path, doc):
    """{classifiers: {sampler: [(label, coverage, success rate)]}} from the summary; before first."""
    summary = doc.get("summary")
    if not isinstance(summary, list):
        die(2, f"{path}: 'summary' is missing or not a list")

    def value(i, entry, key, sub=None):
        v = entry.get(key) if isinstance(entry, dict) else None
        if sub is not None:
            if not isinstance(v, dict) or sub not in v:
                die(2, f"{path}: summary[{i}].{key} has no '{sub}'")
            v = v[sub]
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float))):
            die(2, f"{path}: summary[{i}].{key} is not a number or null")
        return v

    panels = {}
    for i, g in enumerate(summary):
        for key in ("sampler", "classifiers", "method"):
            if not isinstance(g, dict) or key not in g:
                die(2, f"{path}: summary[{i}] has no '{key}'")
        points = panels.setdefault(g["classifiers"], {}).setdefault(g["sampler"], [])
        if not points:
            points.append(("before", value(i, g, "coverage_before", "median"),
                           value(i, g, "success_rate_before")))
        points.append((g["method"], value(i, g, "coverage_after", "median"),
                       value(i, g, "success_rate_after")))
    return panels


def plot_coverage(plt, panels, final):
    count = max(1, len(panels))
    fig, axes = plt.subplots(1, count, figsize=(4.5 * count, 4.5), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    any_point = False
    for ax, (classifiers, samplers) in zip(axes[0], panels.items()):
        for k, (sampler, points) in enumerate(samplers.items()):
            color = colors[k % len(colors)]
            shown = [p for p in points if p[1] is not None and p[2] is not None]
            before = [p for p in shown if p[0] == "before"]
            for j, (label, x, y) in enumerate(shown):
                any_point = True
                if before and label != "before":
                    ax.plot([before[0][1], x], [before[0][2], y], "-", color=color, alpha=0.3)
                ax.plot(x, y, "s" if label == "before" else "o", color=color,
                        label=sampler if j == 0 else None)
                ax.annotate(label, (x, y), textcoords="offset points", xytext=(4, 3), fontsize=7)
        ax.set_xlim(0, 1.05)
        ax.set_ylim(0, 1.05)
        ax.set_title(f"classifiers {classifiers}")
        ax.set_xlabel("coverage (median across objects)")
        ax.set_ylabel("success rate (pooled)")
        if samplers:
            ax.legend(fontsize=8, loc="lower right")
    if not any_point:
        axes[0][0].text(0.5, 0.5, "no object with a reference grasp", ha="center")
    fig.tight_layout()
    save(fig, final)


def main():
    if len(sys.argv) != 3:
        die(2, "usage: bench_plots.py RESULTS.json OUT_DIR")
    path, out_dir = sys.argv[1], sys.argv[2]
    doc, rows = load_rows(path)
    has_coverage = any(isinstance(r, dict) and r.get("reference_successes") is not None
                       for r in rows)
    coverage = coverage_points(path, doc) if has_coverage else None
    plt = pyplot()

    FLOOR = 1 / 32
    # Panels and boxes in order of first appearance, as in the report's tables.
    panels = {}
    for row in rows:
        value = row["relative_improvement"]
        if row["skipped"] or value is None:
            continue
        boxes = panels.setdefault(row["classifiers"], {})
        # Ratios on a log axis; an object that lost every success (ratio 0) is drawn at FLOOR.
        boxes.setdefault(f'{row["sampler"]}\n{row["method"]}', []).append(max(float(value), FLOOR))

    count = max(1, len(panels))
    fig, axes = plt.subplots(1, count, figsize=(4.5 * count, 4.5), squeeze=False)
    if not panels:
        axes[0][0].text(0.5, 0.5, "no object with a relative improvement", ha="center")
    for ax, (classifiers, boxes) in zip(axes[0], panels.items()):
        labels = list(boxes)
        ax.boxplot([boxes[k] for k in labels], labels=labels, showfliers=False)
        for i, label in enumerate(labels, start=1):
            values = boxes[label]
            # Spread the points evenly across the box so overlapping objects stay visible.
            offsets = [0.0] if len(values) == 1 else [
                -0.15 + 0.3 * j / (len(values) - 1) for j in range(len(values))]
            ax.plot([i + o for o in offsets], values, "o", color="black", alpha=0.5, markersize=4)
        ax.axhline(1.0, linestyle="--", color="gray", linewidth=1)
        ax.set_yscale("log", base=2)
        ax.set_title(f"classifiers {classifiers}")
        ax.set_ylabel(f"relative improvement (after / before; 0 drawn at {FLOOR})")
        ax.tick_params(axis="x", labelsize=8)
    fig.tight_layout()

    save(fig, os.path.join(out_dir, "boxplots.png"))
    if coverage is not None:
        plot_coverage(plt, coverage, os.path.join(out_dir, "coverage.png"))


if __name__ == "__main__":
    main()
