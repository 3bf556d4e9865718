#!/usr/bin/env bash
# End to end on a real single-node Slurm (tools/slurm-local, which installs it): a 4-task
# 'graspflow slurm label' array over 4 objects and its merge job give a merged file equal to a
# single-process run's data (checked with h5py); a run whose array is cancelled mid-shard
# (scancel) and re-submitted gives the same result, re-running only the unfinished tasks; bad
# input (too many tasks, no Slurm commands) fails cleanly without writing anything; the single
# run's ACRONYM export relabeled by a 'slurm label --acronym' array and its report job gives the
# exported labels back.
#   tests/slurm_e2e_test.sh SOURCE_DIR GRASPFLOW_BIN
set -euo pipefail

src=$1
graspflow=$2
work=$(mktemp -d /tmp/graspflow-slurm-e2e-XXXXXX)
chmod 755 "$work" # munged wants its socket's folders open to all
# A cluster of its own (folder and ports), so a Slurm started by someone else is left alone.
export GRASPFLOW_SLURM_DIR=$work/slurm
GRASPFLOW_SLURM_PORT=$(/usr/bin/python3 -c '
import random, socket
for port in random.sample(range(20000, 30000, 2), 200):
    try:
        for p in (port, port + 1):
            s = socket.socket(); s.bind(("127.0.0.1", p)); s.close()
        print(port); break
    except OSError: pass')
export GRASPFLOW_SLURM_PORT
cleanup() {
  "$src/tools/slurm-local" stop >/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
say() { echo "slurm_e2e_test: $*"; }
die() {
  echo "slurm_e2e_test: $*" >&2
  exit 1
}

"$src/tools/slurm-local" start
eval "$("$src/tools/slurm-local" env)"
export SLURM_CONF

cat >"$work/objects.yaml" <<EOF
seed: 0
instances_per_category: 1
unseen_per_category: 0
categories: [box, cylinder, bottle, mug]
EOF
"$graspflow" objects --config "$work/objects.yaml" --out "$work/objects" >/dev/null
common=(--objects "$work/objects" -n 12 --shard-size 6 --seed 3)  # 48 grasps, 8 shards

"$graspflow" label "${common[@]}" --threads 2 --quiet --shards "$work/single" >/dev/null

# Waits for jobs to leave the queue; fails unless each ended COMPLETED.
wait_jobs() {
  local id state
  for _ in $(seq 600); do
    [[ -z $(squeue -h -j "$(
      IFS=,
      echo "$*"
    )" 2>/dev/null) ]] && break
    sleep 0.2
  done
  for id in "$@"; do
    state=$(scontrol show job "$id" | grep -o 'JobState=[A-Z_]*' | sort -u | tr '\n' ' ')
    [[ $state == "JobState=COMPLETED " ]] || die "job $id ended as: $state"
  done
}
job_ids() { grep -o 'submitted [a-z]* [a-z ]*job [0-9]*' "$1" | grep -o '[0-9]*$'; }

# 1. A 4-task array and its merge job.
"$graspflow" slurm label "${common[@]}" --shards "$work/cluster" --tasks 4 --cpus-per-task 2 \
  --time 10 >"$work/submit1"
cat "$work/submit1"
grep -q 'afterok' "$work/cluster/slurm/label.sbatch" && die "label.sbatch should not depend"
grep -q -- '--array=0-3' "$work/cluster/slurm/label.sbatch" || die "no --array=0-3 in label.sbatch"
grep -q 'SLURM_CPUS_PER_TASK' "$work/cluster/slurm/label.sbatch" || die "threads do not follow SLURM_CPUS_PER_TASK"
mapfile -t ids < <(job_ids "$work/submit1")
((${#ids[@]} == 2)) || die "expected a label and a merge job id, got: ${ids[*]}"
wait_jobs "${ids[@]}"
grep -q "after ${ids[0]} succeeds" "$work/submit1" || die "merge job does not depend on the array"
for t in 0 1 2 3; do
  grep -q '(2 threads)' "$work/cluster/slurm/label-${ids[0]}_$t.out" ||
    die "task $t did not run with SLURM_CPUS_PER_TASK=2 threads"
done
"$graspflow" schema shard --format json > "$work/columns.json"
/usr/bin/python3 "$src/tests/compare_datasets.py" "$work/cluster/dataset.h5" "$work/single" \
  --columns "$work/columns.json" --layout virtual
for s in "$work/single"/shard-*.h5; do cmp "$s" "$work/cluster/$(basename "$s")"; done
say "4-task array + merge equal the single-process run"

# 2. Cancel the array once its first shard is written (tasks are mid-shard or pending), then
#    re-submit: only the unfinished tasks run, and the result is the same.
#    Shards of 150 grasps (about a second each), so running tasks are caught inside a shard.
big=(--objects "$work/objects" -n 300 --shard-size 150 --seed 3) # 1200 grasps, 8 shards
"$graspflow" label "${big[@]}" --threads 2 --quiet --shards "$work/single-big" >/dev/null
"$graspflow" slurm label "${big[@]}" --shards "$work/killed" --tasks 4 --merge-copy \
  --merge-out "$work/killed.h5" >"$work/submit2"
mapfile -t ids < <(job_ids "$work/submit2")
for _ in $(seq 600); do
  compgen -G "$work/killed/shard-*.h5" >/dev/null && break
  sleep 0.05
done
scancel "${ids[0]}" "${ids[1]}"
for _ in $(seq 300); do
  [[ -z $(squeue -h -j "${ids[0]},${ids[1]}" 2>/dev/null) ]] && break
  sleep 0.2
done
present=$(compgen -G "$work/killed/shard-*.h5" | wc -l)
say "cancelled array ${ids[0]} with $present of 8 shards complete"
((present < 8)) || die "the array finished before it could be cancelled"
[[ -e $work/killed.h5 ]] && die "merge ran although the array was cancelled"
mid_shard=0
for log in "$work/killed/slurm/label-${ids[0]}"_*.out; do
  [[ -e $log ]] && ! grep -q '^labeled' "$log" && mid_shard=$((mid_shard + 1))
done
((mid_shard > 0)) || die "no task was cancelled while labeling"
say "$mid_shard task(s) cancelled while labeling a shard"
"$graspflow" verify --shards "$work/killed" --allow-missing --quiet ||
  die "an incomplete shard is visible after scancel"
"$graspflow" slurm label "${big[@]}" --shards "$work/killed" --tasks 4 --merge-copy \
  --merge-out "$work/killed.h5" >"$work/submit3"
cat "$work/submit3"
unfinished=0
for t in 0 1 2 3; do
  [[ -e $work/killed/shard-0000$t.h5 && -e $work/killed/shard-0000$((t + 4)).h5 ]] ||
    unfinished=$((unfinished + 1))
done
grep -q " $unfinished of 4 tasks to run" "$work/submit3" ||
  die "the re-submission should run exactly the $unfinished unfinished tasks"
mapfile -t ids < <(job_ids "$work/submit3")
wait_jobs "${ids[@]}"
/usr/bin/python3 "$src/tests/compare_datasets.py" "$work/killed.h5" "$work/single-big" \
  --columns "$work/columns.json" --layout copy
say "cancelled and re-submitted array equals the single-process run"

# 3. Bad input: clear errors, non-zero exit, nothing written.
if "$graspflow" slurm label "${common[@]}" --shards "$work/too-many" --tasks 9 2>"$work/err"; then
  die "--tasks 9 over 8 shards was accepted"
fi
grep -q 'larger than the dataset' "$work/err" || die "unclear error: $(cat "$work/err")"
[[ -e $work/too-many ]] && die "--tasks 9 wrote $work/too-many"
if env PATH=/nonexistent "$graspflow" slurm label "${common[@]}" --shards "$work/no-slurm" \
  --tasks 2 2>"$work/err"; then
  die "submitted without sbatch on PATH"
fi
grep -q 'install-deps --slurm' "$work/err" || die "unclear error: $(cat "$work/err")"
[[ -e $work/no-slurm ]] && die "a failed submission wrote $work/no-slurm"
env PATH=/nonexistent "$graspflow" slurm label "${common[@]}" --shards "$work/dry" --tasks 2 \
  --dry-run >/dev/null
grep -q -- '--shard-count 2' "$work/dry/slurm/label.sbatch" || die "--dry-run wrote no label script"
"$graspflow" label --objects "$work/objects" -n 12 --shard-size 6 --seed 4 --quiet \
  --shards "$work/other" >/dev/null
if "$graspflow" slurm label "${common[@]}" --shards "$work/other" --tasks 2 2>"$work/err"; then
  die "submitted into a folder of another dataset"
fi
grep -q 'another dataset' "$work/err" || die "unclear error: $(cat "$work/err")"
[[ -e $work/other/slurm ]] && die "scripts written into a folder of another dataset"
say "bad input refused"

# 4. Relabeling ACRONYM files as a job array: the single run's export, relabeled by a 2-task
#    array and its report job, gives the exported labels back (the same shake test).
"$graspflow" export --acronym --shards "$work/single" --objects "$work/objects" \
  --out "$work/acronym" >/dev/null
# The plain shake test (label.yaml), not label --acronym's default robust preset: the labels back.
"$graspflow" slurm label --acronym "$work/acronym" --meshes "$work" --out "$work/relabeled" \
  --config "$src/configs/label.yaml" --tasks 2 --cpus-per-task 2 --time 10 >"$work/submit4"
cat "$work/submit4"
grep -q -- '--task-count 2' "$work/relabeled/slurm/label.sbatch" || die "no --task-count 2 in label.sbatch"
mapfile -t ids < <(job_ids "$work/submit4")
((${#ids[@]} == 2)) || die "expected a label and a report job id, got: ${ids[*]}"
wait_jobs "${ids[@]}"
grep -q "after ${ids[0]} succeeds" "$work/submit4" || die "report job does not depend on the array"
/usr/bin/python3 - "$work/relabeled" <<'PY'
import json, sys
report = json.load(open(sys.argv[1] + "/relabel_report.json"))
assert report["totals"]["files"] == 4 and report["totals"]["complete"] == 4, report["totals"]
PY
"$graspflow" compare --acronym "$work/relabeled" --json "$work/agreement.json" >/dev/null
/usr/bin/python3 -c '
import json, sys
j = json.load(open(sys.argv[1]))
assert j["pooled"]["n"] == 48 and j["pooled"]["agreement"] == 1.0, j["pooled"]' "$work/agreement.json"
say "ACRONYM relabeling as a 2-task array + report job gives the exported labels back"
