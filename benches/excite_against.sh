#!/usr/bin/env bash
# `idim excite` of this checkout against an earlier revision's, in one run: builds REV's
# binary (default 760279f, the design before issue 31: tangent gradients, a 25 s time budget)
# from `git archive` into a cache, then runs the two binaries alternately RUNS times (default
# 5) on each case and prints, per case and binary, the median wall time and the cond and
# ln det of the designs (one line each when every run gave the same design).
#
#   bash benches/excite_against.sh [REV]        RUNS=3 CASES="tx40" bash benches/excite_against.sh
#
# A case is `tx40` (5 harmonics, 10 s, criterion cond), `tx40-logdet`, `tx40-h20` (20
# harmonics), `tx40-1khz` (criterion rate 1 kHz). Nothing else should run on the machine.
# OLD_BIN=path uses REV's binary built elsewhere.
set -euo pipefail
rev=${1:-760279f}
runs=${RUNS:-5}
cases=${CASES:-"tx40 tx40-logdet tx40-h20"}
root=$(git rev-parse --show-toplevel)
cache=${IDIM_BENCH_CACHE:-$HOME/.cache/idim-bench}
src=$cache/src-$rev
# OLD_BIN: REV's binary built elsewhere (skips its build, about 10 minutes on 2 cores).
old=${OLD_BIN:-$cache/target/release/idim}
if [ -z "${OLD_BIN:-}" ]; then
    mkdir -p "$cache"
    if [ ! -f "$src/Cargo.toml" ]; then
        mkdir -p "$src"
        git -C "$root" archive "$rev" | tar -x -C "$src"
    fi
    CARGO_TARGET_DIR=$cache/target cargo build -q --release --bin idim --manifest-path "$src/Cargo.toml"
fi
cargo build -q --release --bin idim --manifest-path "$root/Cargo.toml"
new=$(cargo metadata --format-version 1 --no-deps --manifest-path "$root/Cargo.toml" | python3 -c 'import json,sys; print(json.load(sys.stdin)["target_directory"])')/release/idim

args() {
    case $1 in
        tx40) echo "tx40" ;;
        tx40-logdet) echo "tx40 --criterion logdet" ;;
        tx40-h20) echo "tx40 --harmonics 20" ;;
        tx40-1khz) echo "tx40 --rate 1000" ;;
        *) echo "unknown case $1" >&2; exit 1 ;;
    esac
}

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for c in $cases; do
    for r in $(seq "$runs"); do
        for b in old new; do
            bin=$old; [ $b = new ] && bin=$new
            t0=$(date +%s.%N)
            # shellcheck disable=SC2046
            "$bin" excite $(args "$c") --json "$out/$c-$b-$r.json" > /dev/null 2>&1 || true
            t1=$(date +%s.%N)
            echo "$t0 $t1" > "$out/$c-$b-$r.time"
        done
    done
done
python3 - "$out" "$rev" "$runs" $cases <<'EOF'
import json, statistics, sys, pathlib
out, rev, runs, cases = pathlib.Path(sys.argv[1]), sys.argv[2], int(sys.argv[3]), sys.argv[4:]
for c in cases:
    base = None
    for b, name in (("old", rev), ("new", "this checkout")):
        times, designs = [], []
        for r in range(1, runs + 1):
            t0, t1 = map(float, (out / f"{c}-{b}-{r}.time").read_text().split())
            times.append(t1 - t0)
            p = out / f"{c}-{b}-{r}.json"
            v = json.loads(p.read_text()) if p.exists() else {}
            designs.append((v.get("cond"), v.get("logdet")))
        med = statistics.median(times)
        base = base or med
        conds = sorted({d[0] for d in designs if d[0] is not None})
        logdets = sorted({d[1] for d in designs if d[1] is not None})
        same = "the same design in every run" if len(set(designs)) == 1 else f"{len(set(designs))} different designs"
        print(f"{c:12} {name:14} median {med:7.2f} s ({med / base:.2f}x {rev}'s), cond {', '.join(f'{x:.4f}' for x in conds)}, ln det {', '.join(f'{x:.2f}' for x in logdets)} ({same} of {runs})")
EOF
