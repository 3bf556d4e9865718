#!/usr/bin/env bash
# Whole-set atomicity of 'graspflow objects'. (1) SIGKILLed at random (seeded) points while it
# replaces a set (--force) or writes a new one, the final folder is always one whole set, the old
# or the new, byte for byte, never a mix. (2) On a full disk (a small tmpfs) a new set leaves
# nothing under its name and a replacement leaves the old set as it was, with no temporary folder
# left behind; once the disk is grown the replacement completes. (3) Without --force an existing
# set is not touched. Needs root (or sudo) to mount the tmpfs.
#   tests/objects_atomic_test.sh GRASPFLOW_BIN [KILL_POINTS]
set -euo pipefail

graspflow=$1
points=${2:-8}
as_root() { if [[ $(id -u) -eq 0 ]]; then "$@"; else sudo "$@"; fi; }
work=$(mktemp -d /tmp/graspflow-objects-atomic-XXXXXX)
mnt=$work/small
cleanup() {
  mountpoint -q "$mnt" && as_root umount "$mnt"
  rm -rf "$work"
}
trap cleanup EXIT
say() { echo "objects_atomic_test: $*"; }
die() { echo "objects_atomic_test: $*" >&2; exit 1; }

cat >"$work/objects.yaml" <<YAML
instances_per_category: 16
unseen_per_category: 1
categories: [box, cylinder, mug, bowl]
YAML
objects=("$graspflow" objects --config "$work/objects.yaml")
start_ms=$(date +%s%3N)
"${objects[@]}" --seed 7 --out "$work/seven" >/dev/null
full_ms=$(($(date +%s%3N) - start_ms))
start_ms=$(date +%s%3N)
"$graspflow" config objects >/dev/null
startup_ms=$(($(date +%s%3N) - start_ms))
"${objects[@]}" --seed 8 --out "$work/eight" >/dev/null
diff -rq "$work/seven" "$work/eight" >/dev/null && die "seeds 7 and 8 gave the same set"
files=$(ls "$work/seven" | wc -l)
say "a set of $files files takes $full_ms ms (startup $startup_ms ms); $points kill points"

# (3) An existing set is refused without --force and left as it was.
cp -a "$work/seven" "$work/kept"
rc=0
"${objects[@]}" --seed 8 --out "$work/kept" >/dev/null 2>"$work/err" || rc=$?
((rc == 1)) || die "replacing without --force exited $rc, expected 1"
grep -q -- "--force" "$work/err" || die "the refusal does not mention --force: $(cat "$work/err")"
diff -r "$work/seven" "$work/kept" >/dev/null || die "the refused run changed the set"

# Is DIR exactly the set of seed 7 or of seed 8 (or, with 'absent', missing)?
whole() {
  local dir=$1 allow_absent=$2
  if [[ ! -e $dir ]]; then
    [[ $allow_absent == absent ]] && { echo "nothing"; return; }
    die "$dir is gone"
  fi
  diff -r "$work/seven" "$dir" >/dev/null 2>&1 && { echo "the old set"; return; }
  diff -r "$work/eight" "$dir" >/dev/null 2>&1 && { echo "the new set"; return; }
  ls "$dir" >&2
  die "$dir is neither the old set nor the new one (a mixed or partial set)"
}

# (1) Kills.
RANDOM=1
declare -A seen=()
for ((k = 0; k < points; k++)); do
  delay_ms=$((startup_ms + RANDOM % (full_ms - startup_ms + 1)))
  rm -rf "$work/run" "$work"/run.*
  if ((k % 2 == 0)); then
    cp -a "$work/seven" "$work/run"
    mode=replace
    "${objects[@]}" --seed 8 --out "$work/run" --force >/dev/null 2>&1 &
  else
    mode=new
    "${objects[@]}" --seed 8 --out "$work/run" >/dev/null 2>&1 &
  fi
  pid=$!
  sleep "$(printf '%d.%03d' $((delay_ms / 1000)) $((delay_ms % 1000)))"
  kill -9 "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  if [[ $mode == replace ]]; then state=$(whole "$work/run" present); else state=$(whole "$work/run" absent); fi
  seen["$mode: $state"]=1
  partial=$(find "$work" -maxdepth 2 -path "$work/run.tmp.*" -type f | wc -l)
  say "kill $((k + 1)) at $delay_ms ms ($mode): the final name holds: $state" \
    "($partial files of a killed temporary folder beside it)"
done
say "outcomes seen: $(printf "[%s] " "${!seen[@]}")"

# (2) A full disk.
total_kb=$(du -sk "$work/seven" | cut -f1)
mkdir "$mnt"
as_root mount -t tmpfs -o size=$((total_kb / 2))k,mode=1777 tmpfs "$mnt"
rc=0
"${objects[@]}" --seed 8 --out "$mnt/new" >/dev/null 2>"$work/err" || rc=$?
((rc == 1)) || die "a new set on a full disk exited $rc, expected 1: $(cat "$work/err")"
grep -qiE 'disk full|no space' "$work/err" || die "the error does not say the disk is full: $(cat "$work/err")"
[[ ! -e $mnt/new ]] || die "a failed new set left $mnt/new: $(ls "$mnt/new")"
leftovers=$(ls "$mnt")
[[ -z $leftovers ]] || die "left behind on the full disk: $leftovers"
say "new set on a full disk: $(cat "$work/err")"

as_root mount -o remount,size=$((total_kb * 3 / 2))k "$mnt"
cp -a "$work/seven" "$mnt/set"
rc=0
"${objects[@]}" --seed 8 --out "$mnt/set" --force >/dev/null 2>"$work/err" || rc=$?
((rc == 1)) || die "a replacement on a full disk exited $rc, expected 1: $(cat "$work/err")"
[[ $(whole "$mnt/set" present) == "the old set" ]] || die "the failed replacement changed the old set"
leftovers=$(ls "$mnt" | grep -v '^set$' || true)
[[ -z $leftovers ]] || die "left behind on the full disk: $leftovers"
say "replacement on a full disk: the old set is intact"

as_root mount -o remount,size=$((total_kb * 4))k "$mnt"
"${objects[@]}" --seed 8 --out "$mnt/set" --force >/dev/null
[[ $(whole "$mnt/set" present) == "the new set" ]] || die "the replacement did not complete"
[[ $(ls "$mnt") == set ]] || die "left beside the set: $(ls "$mnt")"
say "disk grown: the replacement completed, nothing left beside it"
