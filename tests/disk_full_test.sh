#!/usr/bin/env bash
# A full disk: labeling into a small tmpfs fails cleanly (non-zero exit, a message naming the
# problem, no incomplete shard under a final name, no temporary files left), and once the
# filesystem is grown ('mount -o remount,size=...') the resume completes the dataset, equal byte
# for byte to a run on a roomy disk. Needs root (or sudo) to mount the tmpfs.
#   tests/disk_full_test.sh GRASPFLOW_BIN
set -euo pipefail

graspflow=$1
as_root() { if [[ $(id -u) -eq 0 ]]; then "$@"; else sudo "$@"; fi; }
work=$(mktemp -d /tmp/graspflow-diskfull-XXXXXX)
mnt=$work/small
cleanup() {
  mountpoint -q "$mnt" && as_root umount "$mnt"
  rm -rf "$work"
}
trap cleanup EXIT

cat >"$work/objects.yaml" <<EOF
seed: 0
instances_per_category: 1
unseen_per_category: 0
categories: [box, cylinder]
EOF
"$graspflow" objects --config "$work/objects.yaml" --out "$work/objects" >/dev/null
label=("$graspflow" label --objects "$work/objects" -n 24 --shard-size 4 --seed 5 --threads 2
  --quiet)
"${label[@]}" --shards "$work/reference" >/dev/null
total_kb=$(du -sk "$work/reference" | cut -f1)
count() {
  local f n=0
  for f in "$@"; do [[ -e $f ]] && n=$((n + 1)); done
  echo "$n"
}
shards=$(count "$work/reference"/shard-*.h5)

# Room for about half of the dataset.
mkdir "$mnt"
as_root mount -t tmpfs -o size=$((total_kb / 2))k,mode=1777 tmpfs "$mnt"
echo "disk_full_test: dataset ${total_kb} kB in $shards shards; tmpfs of $((total_kb / 2)) kB"
rc=0
"${label[@]}" --shards "$mnt/ds" >"$work/out" 2>"$work/err" || rc=$?
if ((rc != 1)); then
  echo "disk_full_test: labeling into a full disk exited with $rc, expected a clean error (1)" >&2
  cat "$work/err" >&2
  exit 1
fi
echo "disk_full_test: failed as expected: $(cat "$work/err")"
grep -qiE 'disk full|no space' "$work/err" || {
  echo "disk_full_test: the error does not say the disk is full" >&2
  exit 1
}
present=$(count "$mnt/ds"/shard-*.h5)
((present > 0 && present < shards)) || {
  echo "disk_full_test: expected a partial dataset, found $present of $shards shards" >&2
  exit 1
}
if (($(count "$mnt/ds"/*.tmp.*) > 0)); then
  echo "disk_full_test: temporary files left behind: $(ls "$mnt/ds")" >&2
  exit 1
fi
"$graspflow" verify --shards "$mnt/ds" --allow-missing --quiet 2>/dev/null || {
  echo "disk_full_test: a bad shard is visible after the failure" >&2
  # verify itself may fail writing manifest.json on the full disk; check the shards directly
  exit 1
}

# Space is back.
as_root mount -o remount,size=$((total_kb * 4))k "$mnt"
"${label[@]}" --shards "$mnt/ds" >/dev/null
for s in "$work/reference"/shard-*.h5; do
  cmp "$s" "$mnt/ds/$(basename "$s")"
done
"$graspflow" verify --shards "$mnt/ds" --quiet
echo "disk_full_test: resumed after the disk was grown: $shards shards equal to the reference"
