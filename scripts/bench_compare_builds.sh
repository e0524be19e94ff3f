#!/usr/bin/env bash
# Before/after of a change that must not cost speed or memory (e.g. a refactoring): runs the
# `convexstitch stitch` of two builds on the sets of bench_stitch.sh and bench_large.sh,
# alternating the two builds run by run so that both see the same machine load, and writes a
# Markdown table of median wall time and median peak RSS per set and build (GNU time), plus
# whether the two builds' outputs are byte-identical.
#
#   scripts/bench_compare_builds.sh --before DIR --after DIR [--out DIR] [--runs N]
#                                   [--threads T] [--sets LIST]
#
#   --before DIR, --after DIR  build folders holding app/convexstitch; --after (or --before)
#                  must also hold bench/bench_make_synthetic_set (-DCONVEXSTITCH_BUILD_BENCH=ON),
#                  which generates the synthetic sets once into OUT/sets
#   --out DIR      outputs, logs and results.md (default /tmp/convexstitch-bench-compare); never
#                  inside the repo
#   --runs N       runs per build and set (default 3), alternating before, after, before, ...
#   --threads T    --threads of every run (default 2)
#   --sets LIST    comma-separated subset of arches,roofs,graf,budapest,dfm,synthetic,mp9,mp20
#                  (default all; budapest and dfm need ../shared/data and are skipped without it)
#
# Each run is `convexstitch stitch FILES -o OUT --threads T --report R --quiet` with the defaults
# of bench_stitch.sh (JPEG out) for its sets and of bench_large.sh (--tiled TIFF out) for mp9,
# mp20.
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BEFORE=""
AFTER=""
OUT=/tmp/convexstitch-bench-compare
RUNS=3
THREADS=2
SETS="arches,roofs,graf,budapest,dfm,synthetic,mp9,mp20"
DATA="$REPO/../shared/data"

while [[ $# -gt 0 ]]; do
  case "$1" in
    --before) BEFORE="$2"; shift 2 ;;
    --after) AFTER="$2"; shift 2 ;;
    --out) OUT="$2"; shift 2 ;;
    --runs) RUNS="$2"; shift 2 ;;
    --threads) THREADS="$2"; shift 2 ;;
    --sets) SETS="$2"; shift 2 ;;
    -h|--help) sed -n '2,24p' "$0"; exit 0 ;;
    *) echo "bench_compare_builds.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[[ -n "$BEFORE" && -n "$AFTER" ]] || { echo "bench_compare_builds.sh: --before and --after are required" >&2; exit 2; }
case "$OUT" in "$REPO"|"$REPO"/*) echo "bench_compare_builds.sh: --out must not be inside the repo" >&2; exit 2 ;; esac
for b in "$BEFORE" "$AFTER"; do
  [[ -x "$b/app/convexstitch" ]] || { echo "bench_compare_builds.sh: $b/app/convexstitch not built" >&2; exit 2; }
done
GEN="$AFTER/bench/bench_make_synthetic_set"
[[ -x "$GEN" ]] || GEN="$BEFORE/bench/bench_make_synthetic_set"
[[ -x /usr/bin/time ]] || { echo "bench_compare_builds.sh: needs GNU time (/usr/bin/time)" >&2; exit 2; }
mkdir -p "$OUT/sets"

# Generates a synthetic set once (the generator arguments of bench_stitch.sh / bench_large.sh).
generate() {
  local name="$1"; shift
  local dir="$OUT/sets/$name"
  if [[ ! -f "$dir/truth.json" ]]; then
    [[ -x "$GEN" ]] || { echo "bench_compare_builds.sh: no bench_make_synthetic_set for $name" >&2; exit 2; }
    echo "== generating $name" >&2
    rm -rf "$dir"
    "$GEN" "$dir" "$@" --threads "$THREADS" 2> "$OUT/sets/$name.gen.log"
  fi
}

# Prints "EXT|FILES..." for a set, or nothing when its data are missing.
set_spec() {
  local s="$1"
  case "$s" in
    arches) echo "jpg|$REPO/sample_images/arches/JDW_9518.jpg $REPO/sample_images/arches/JDW_9519.jpg $REPO/sample_images/arches/JDW_9520.jpg" ;;
    roofs) echo "jpg|$REPO/sample_images/roofs/roofs1.jpg $REPO/sample_images/roofs/roofs2.jpg" ;;
    graf) echo "jpg|$REPO/sample_images/graf/graf1.png $REPO/sample_images/graf/graf3.png" ;;
    budapest) [[ -d "$DATA/stitching-tutorial" ]] && echo "jpg|$(for i in 1 2 3 4 5 6; do printf '%s ' "$DATA/stitching-tutorial/budapest$i.jpg"; done)" ;;
    dfm) [[ -d "$DATA/skimage-tutorials-pano" ]] && echo "jpg|$DATA/skimage-tutorials-pano/DFM_4209.jpg $DATA/skimage-tutorials-pano/DFM_4210.jpg $DATA/skimage-tutorials-pano/DFM_4211.jpg" ;;
    synthetic)
      generate synthetic --views 7 --width 2400 --height 1600 --hfov 43.6 --yaw-step 12 --pitch 3 \
        --gain 0.08 --format jpg --quality 95
      echo "jpg|$(printf '%s ' "$OUT"/sets/synthetic/view_*.jpg)" ;;
    mp9|mp20)
      local size="--width 2400 --height 1600"
      [[ "$s" == mp20 ]] && size="--width 3600 --height 2400"
      # shellcheck disable=SC2086
      generate "$s" --views 7 $size --hfov 43.6 --yaw-step 8 --pitch 3 --gain 0.08 \
        --texture procedural --texel-px 2 --format jpg --quality 95
      echo "tif|$(printf '%s ' "$OUT"/sets/"$s"/view_*.jpg)" ;;
    *) echo "bench_compare_builds.sh: unknown set $s" >&2; exit 2 ;;
  esac
}

IFS=, read -ra set_list <<< "$SETS"
rm -rf "$OUT/runs"
for s in "${set_list[@]}"; do
  spec="$(set_spec "$s")"
  if [[ -z "$spec" ]]; then echo "== $s: data missing, skipped" >&2; continue; fi
  ext="${spec%%|*}"
  read -ra files <<< "${spec#*|}"
  extra=()
  [[ "$ext" == tif ]] && extra=(--tiled)
  for ((run = 1; run <= RUNS; ++run)); do
    for build in before after; do
      dir="$BEFORE"; [[ "$build" == after ]] && dir="$AFTER"
      rd="$OUT/runs/$s/$build/$run"
      mkdir -p "$rd"
      echo "== $s $build run $run: load $(uptime | sed 's/.*load average: //')" >&2
      rc=0
      /usr/bin/time -v -o "$rd/time" "$dir/app/convexstitch" stitch "${files[@]}" -o "$rd/out.$ext" \
        "${extra[@]}" --threads "$THREADS" --report "$rd/report.json" --quiet \
        > "$rd/stdout" 2> "$rd/stderr" || rc=$?
      echo "$rc" > "$rd/rc"
    done
  done
done

python3 - "$OUT" "$RUNS" "$THREADS" "$BEFORE" "$AFTER" > "$OUT/results.md" <<'PY'
import filecmp, os, statistics, sys

out, runs, threads, before, after = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]

def gnu_time(path):
    wall = rss = None
    for line in open(path):
        line = line.strip()
        if line.startswith("Elapsed (wall clock) time"):
            sec = 0.0
            for p in line.rsplit(": ", 1)[1].split(":"):
                sec = sec * 60 + float(p)
            wall = sec
        elif line.startswith("Maximum resident set size"):
            rss = int(line.rsplit(": ", 1)[1]) / 1024.0
    return wall, rss

print(f"before: `{before}`, after: `{after}`; {runs} runs each, alternating; --threads {threads}")
print()
print("| set | before s | after s | after / before | before peak RSS MB | after peak RSS MB | outputs identical |")
print("| --- | ---: | ---: | ---: | ---: | ---: | --- |")
root = os.path.join(out, "runs")
for s in sorted(os.listdir(root), key=lambda name: ["arches", "roofs", "graf", "budapest", "dfm", "synthetic", "mp9", "mp20"].index(name)):
    stats = {}
    for build in ("before", "after"):
        walls, rsss, rcs = [], [], []
        for r in range(1, runs + 1):
            rd = os.path.join(root, s, build, str(r))
            wall, rss = gnu_time(os.path.join(rd, "time"))
            walls.append(wall)
            rsss.append(rss)
            rcs.append(open(os.path.join(rd, "rc")).read().strip())
        stats[build] = (statistics.median(walls), statistics.median(rsss), rcs)
    identical = True
    for r in range(1, runs + 1):
        for name in os.listdir(os.path.join(root, s, "before", str(r))):
            if not name.startswith("out."):
                continue
            a = os.path.join(root, s, "before", str(r), name)
            b = os.path.join(root, s, "after", str(r), name)
            identical = identical and os.path.exists(b) and filecmp.cmp(a, b, shallow=False)
    (bw, br, brc), (aw, ar, arc) = stats["before"], stats["after"]
    codes = "" if set(brc + arc) == {"0"} else f" (exit codes {brc} / {arc})"
    print(f"| {s} | {bw:.2f} | {aw:.2f} | {aw / bw:.3f} | {br:.0f} | {ar:.0f} | {'yes' if identical else 'NO'}{codes} |")
PY
cat "$OUT/results.md"
