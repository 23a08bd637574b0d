#!/usr/bin/env bash
# Steering range and push recovery of a database's controller (docs/validation.md section 9,
# "Steering range and pushes"): the bird's quick path (its length, start and speed) bent into
# turns of constant rate and tilted into climbs, and the straight quick path with pushes; each
# flown with `fly --controller` (interpolated and --select best, k = 4, idw) and printed as one
# line. A turn, climb or push counts as followed when the flight completes within 1 m of its
# path at every sample.
#
#   bash docs/steering_range.sh [DB] [OUT]     # default: scenes/databases/eagle.sqlite out/steer
#
# Needs a release build (cargo build --release) and python3.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
db=${1:-scenes/databases/eagle.sqlite}
out=${2:-out/steer}
bin=target/release/wingfarm
mkdir -p "$out/scenes"
bird=$("$bin" db info "$db" --json | python3 -c 'import json,sys; print(json.load(sys.stdin)["bird"])')
quick=scenes/flights/${bird}_quick.toml

# The quick scene with its path replaced: turns at RATE °/s (positive: left) and climbs at
# ANGLE °, as long as the quick path and flown at its speed; the bird file's path made absolute.
python3 - "$quick" "$out/scenes" <<'PY'
import math, os, re, sys
src, dst = sys.argv[1], sys.argv[2]
text = open(src).read()
bird = os.path.abspath(os.path.join(os.path.dirname(src), re.search(r'^bird = "(.*)"', text, re.M).group(1)))
text = re.sub(r'^bird = ".*"', f'bird = "{bird}"', text, flags=re.M)
pos = [float(x) for x in re.search(r'^position = \[(.*)\]', text, re.M).group(1).split(",")]
vel = [float(x) for x in re.search(r'^velocity = \[(.*)\]', text, re.M).group(1).split(",")]
points = re.search(r'^points = \[(.*)\]\s*(#.*)?$', text, re.M).group(1)
last = [float(x) for x in re.findall(r'\[([^\[\]]*)\]', points)[-1].split(",")]
length = math.dist(pos, last)
speed = math.hypot(*vel)
def scene(name, pts):
    body = re.sub(r'^points = .*$', "points = [" + ", ".join(
        "[%.6f, %.6f, %.6f]" % p for p in pts) + "]", text, flags=re.M)
    body = re.sub(r'^speeds = .*$', "speeds = [" + ", ".join(["%.3f" % speed] * len(pts)) + "]", body, flags=re.M)
    open(os.path.join(dst, name + ".toml"), "w").write(body)
n = 8
for rate in [5, 10, 15, 20, 30, 45, 60]:
    for sign, side in [(1, "left"), (-1, "right")]:
        w = math.radians(rate) * sign
        r = speed / abs(w)
        pts = []
        for k in range(n + 1):
            s = length * k / n
            a = s / r
            pts.append((pos[0] + r * math.sin(a), pos[1] + sign * r * (1 - math.cos(a)), pos[2]))
        scene(f"turn_{side}_{rate}", pts)
for angle in [-15, -10, -5, 5, 10, 15]:
    g = math.radians(angle)
    pts = [(pos[0] + length * k / n * math.cos(g), pos[1], pos[2] + length * k / n * math.sin(g)) for k in range(n + 1)]
    scene(f"climb_{angle}", pts)
PY

summary() {  # DIR LABEL
    python3 - "$1" "$2" <<'PY'
import json, sys
d = json.load(open(sys.argv[1] + "/wingbeats.json"))
s = d["summary"]
dev = s["path_deviation"] or {}
ok = d["end"]["status"] == "complete" and dev.get("max_m", 1e9) <= 1.0
print(f"{sys.argv[2]}: {d['end']['status']}, {s['wingbeats']} wingbeats, off the path mean "
      f"{dev.get('mean_m', float('nan')):.2f} / max {dev.get('max_m', float('nan')):.2f} m"
      f"{', followed' if ok else ''}")
PY
}

fly() {  # SCENE LABEL EXTRA...
    local scene=$1 label=$2
    shift 2
    for sel in interpolated best; do
        local dir="$out/${label}_$sel"
        rm -rf "$dir"
        "$bin" fly "$scene" --controller "$db" --select "$sel" --out "$dir" "$@" >/dev/null 2>&1 || true
        summary "$dir" "$label ($sel)"
    done
}

echo "== the quick path as it is"
fly "$quick" straight
echo "== turns (constant rate, °/s; the quick path's length and speed)"
for rate in 5 10 15 20 30 45 60; do
    for side in left right; do
        fly "$out/scenes/turn_${side}_$rate.toml" "turn_${side}_$rate"
    done
done
echo "== climbs (°)"
for angle in -15 -10 -5 5 10 15; do
    fly "$out/scenes/climb_$angle.toml" "climb_$angle"
done
echo "== pushes at t = 0.5 s (m/s, world: sideways and down) on the quick path"
for v in 0.25 0.5 1 2; do
    fly "$quick" "push_side_$v" --push "0.5:0,$v,0"
    fly "$quick" "push_down_$v" --push "0.5:0,0,-$v"
done
