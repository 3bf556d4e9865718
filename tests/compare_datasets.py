#!/usr/bin/python3
"""Checks, with h5py, that a merged dataset file holds exactly the concatenation of a folder's
shards (shard-NNNNN.h5 in index order): every per-grasp dataset equal element for element, and
the same objects table.

  compare_datasets.py MERGED.h5 SHARD_DIR --columns LAYOUT.json [--layout virtual|copy]

LAYOUT.json is the shard's column list (graspflow schema shard --format json).

Exit status 0 if equal, 1 (with the first difference) otherwise. Run it from any folder: the
virtual datasets' source paths are relative to the merged file."""
import argparse
import glob
import json
import os
import sys

import h5py
import numpy as np


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("merged")
    parser.add_argument("shards")
    parser.add_argument("--columns", required=True, help="graspflow schema shard --format json")
    parser.add_argument("--layout", choices=["virtual", "copy"])
    args = parser.parse_args()
    with open(args.columns) as f:
        grasp_datasets = [c["name"] for c in json.load(f)["columns"]]

    shard_files = sorted(glob.glob(os.path.join(args.shards, "shard-*.h5")))
    if not shard_files:
        sys.exit(f"compare_datasets: no shards in {args.shards}")
    shards = [h5py.File(f, "r") for f in shard_files]
    problems = []
    with h5py.File(args.merged, "r") as merged:
        total = sum(int(s.attrs["grasp_count"]) for s in shards)
        if int(merged.attrs["grasp_count"]) != total:
            problems.append(f"grasp_count {merged.attrs['grasp_count']} != {total}")
        for name in grasp_datasets:
            dataset = merged[name]
            if args.layout is not None and dataset.is_virtual != (args.layout == "virtual"):
                problems.append(f"{name}: is_virtual is {dataset.is_virtual}, expected {args.layout}")
            expected = np.concatenate([s[name][()] for s in shards])
            actual = dataset[()]
            if actual.shape != expected.shape or actual.dtype != expected.dtype:
                problems.append(f"{name}: {actual.shape} {actual.dtype} vs {expected.shape} "
                                f"{expected.dtype}")
            elif not np.array_equal(actual, expected):
                row = int(np.argwhere(actual != expected)[0][0])
                problems.append(f"{name}: differs first at row {row}")
        for name in shards[0]["objects"]:
            if not np.array_equal(merged["objects"][name][()], shards[0]["objects"][name][()]):
                problems.append(f"objects/{name} differs")
        for name in ["config", "seed", "schema", "schema_version", "label_protocol"]:
            if merged.attrs[name] != shards[0].attrs[name]:
                problems.append(f"attribute {name} differs")
    for s in shards:
        s.close()
    if problems:
        print(f"compare_datasets: {args.merged} != shards of {args.shards}:", file=sys.stderr)
        for p in problems:
            print("  " + p, file=sys.stderr)
        sys.exit(1)
    print(f"compare_datasets: {args.merged} equals the {len(shard_files)} shards of "
          f"{args.shards} ({total} grasps)")


if __name__ == "__main__":
    main()
