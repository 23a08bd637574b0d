#!/usr/bin/env bash
# The wingbeat database's validation (docs/validation.md section 9): leave-out, controller flights
# of the bird's bundled paths (interpolated, and the best of k + 1 simulated) and the
# database-size curve, each printed as one line.
#
#   bash docs/validate_database.sh [DB] [OUT]     # default: scenes/databases/eagle.sqlite out/dbval
#
# Needs a release build (cargo build --release) and python3 (for reading wingbeats.json).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
db=${1:-scenes/databases/eagle.sqlite}
out=${2:-out/dbval}
bin=target/release/wingfarm
mkdir -p "$out"

summary() {  # DIR LABEL: path deviation, E per wingbeat, wall time from wingbeats.json
    python3 - "$1" "$2" <<'PY'
import json, sys
d = json.load(open(sys.argv[1] + "/wingbeats.json"))
s, t = d["summary"], d["timing_total"]
dev = s["path_deviation"] or {}
n = s["wingbeats"]
ext = sum(1 for w in d["wingbeats"] if (w.get("controller") or {}).get("extrapolated"))
print(f"{sys.argv[2]}: {d['end']['status']}, {n} wingbeats, off the path mean {dev.get('mean_m', float('nan')):.2f} m / "
      f"max {dev.get('max_m', float('nan')):.2f} m, verified E mean {s['verified_energy_mean']:.1f} / max "
      f"{s['verified_energy_max']:.1f}, {s['evaluations']} evaluations, {t['run_wall_s']:.1f} s wall, "
      f"{ext} wingbeats extrapolated")
PY
}

echo "== leave-out (every 10th entry held out)"
"$bin" db holdout "$db" --every 10 --interpolation nearest
"$bin" db holdout "$db" --every 10 --interpolation idw --k 4
"$bin" db holdout "$db" --every 10 --interpolation lwr --k 24

# The database's bird and its bundled paths (the eagle has all five; the raven and the sparrow a
# quick path, a cruise and a full flight).
bird=$("$bin" db info "$db" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["bird"])')
flights=()
for p in quick cruise turn gust flight; do
    [ -f "scenes/flights/${bird}_$p.toml" ] && flights+=("${bird}_$p")
done
curve=${bird}_turn
[ -f "scenes/flights/$curve.toml" ] || curve=${bird}_cruise

echo "== controller flights (k = 4, idw)"
for f in "${flights[@]}"; do
    rm -rf "$out/$f"
    "$bin" fly "scenes/flights/$f.toml" --controller "$db" --out "$out/$f" >/dev/null 2>&1 || true
    summary "$out/$f" "$f"
done

echo "== controller flights choosing the best of k + 1 (--select best; k = 4 and 16, idw)"
for k in 4 16; do
    for f in "${flights[@]}"; do
        rm -rf "$out/${f}_best$k"
        "$bin" fly "scenes/flights/$f.toml" --controller "$db" --select best --k "$k" --out "$out/${f}_best$k" >/dev/null 2>&1 || true
        summary "$out/${f}_best$k" "$f, best of $((k + 1))"
    done
done

echo "== database size ($curve)"
n=$("$bin" db info "$db" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["entries"])')
for m in 16 32 64 128 256 512 1024 2048 4096; do
    [ "$m" -le "$n" ] || continue
    rm -rf "$out/size_$m"
    "$bin" fly "scenes/flights/$curve.toml" --controller "$db" --db-entries "$m" --out "$out/size_$m" >/dev/null 2>&1 || true
    summary "$out/size_$m" "$curve with $m entries"
done
