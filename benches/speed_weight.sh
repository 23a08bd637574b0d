#!/usr/bin/env bash
# Why the eagle's cruise loses speed with the paper's speed weight (docs/validation.md section 5,
# issue 13 item 3): eagle_quick flown on the CPU backend (f64, deterministic) with copies of the
# bird file and the scene that differ in one thing each, then each wingbeat's end speed, mean
# speed, duration, verified E and stop reason from wingbeats.json and flight.csv.
#
#   bash benches/speed_weight.sh [OUT] [VARIANT...]   # needs target/release/wingfarm; ≈ 70 min
#
# Variants (default: all):
#   files     the bird file as shipped (w_v = 100 = 10 × Table 2), the scene's stop rules
#   paper     w_v = 10 (Table 2), the scene's stop rules
#   full      w_v = 10, the default stop rule only (30 generations without improvement; the
#             scene's: 8, or converged), which no wingbeat reaches: each spends its 640
#   x4        w_v = 10, the default stop rule, 2 560 evaluations per wingbeat
#   short     w_v = 10, the scene's stop rules, wingbeats of 0.25–0.30 s (the bird file: 0.25–0.5)
#   mean      w_v = 10, the scene's stop rules, E_v on the wingbeat's mean velocity (v_sample = "mean")
#   files_mean  w_v = 100, the scene's stop rules, v_sample = "mean"
#   files_x4  w_v = 100, the default stop rule, 2 560 evaluations per wingbeat
#   files_mean_x4  w_v = 100, v_sample = "mean", the default stop rule, 2 560 per wingbeat
#   mean_x4   w_v = 10, v_sample = "mean", the default stop rule, 2 560 per wingbeat
#   eagle_flight, eagle_flight_mean  the full flight (scenes/flights/eagle_flight.toml, its own
#             optimizer settings) with the bird file, and with it at v_sample = "mean" (≈ 8 min each)
#   speeds    not a flight: the first wingbeat of eagle_cruise.toml at w_v = 10 started at (and
#             asked for) V = 9 … 15 m/s, `optimize --budget 1000`, seeds 1–3: its speed change,
#             end vertical speed and verified E (≈ 10 min)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bin="$PWD/target/release/wingfarm"
[ -x "$bin" ] || { echo "error: benches/speed_weight.sh: no $bin (cargo build --release)" >&2; exit 2; }
out="${1:-target/speed_weight}"
shift || true
variants=("$@")
((${#variants[@]})) || variants=(files paper full x4 short mean files_mean files_x4 files_mean_x4 mean_x4 eagle_flight eagle_flight_mean speeds)
mkdir -p "$out/birds" "$out/flights"
bird=scenes/birds/eagle.toml
scene=scenes/flights/eagle_quick.toml
grep -q '^v = 100.0$' "$bird" || { echo "error: $bird: expected its speed weight line 'v = 100.0'" >&2; exit 2; }
grep -q '^duration_max = 0.5$' "$bird" || { echo "error: $bird: expected 'duration_max = 0.5'" >&2; exit 2; }
cp "$bird" "$out/birds/files.toml"
sed 's/^v = 100.0$/v = 10.0/' "$bird" > "$out/birds/paper.toml"
sed 's/^duration_max = 0.5$/duration_max = 0.3/' "$out/birds/paper.toml" > "$out/birds/short.toml"
grep -q '^g_u = 0.1$' "$bird" || { echo "error: $bird: expected its weights line 'g_u = 0.1'" >&2; exit 2; }
sed 's/^g_u = 0.1$/g_u = 0.1\nv_sample = "mean"/' "$out/birds/paper.toml" > "$out/birds/mean.toml"
sed 's/^g_u = 0.1$/g_u = 0.1\nv_sample = "mean"/' "$bird" > "$out/birds/files_mean.toml"
# A flight scene: eagle_quick with another bird file and, optionally, its [optimize.population]
# replaced by one with only the population and the budget (so the default stop rule).
flight() { # name bird [max_evaluations]
    local f="$out/flights/$1.toml"
    if [ $# -ge 3 ]; then
        sed -e "s#^bird = .*#bird = \"../birds/$2.toml\"#" -e '/^\[optimize.population\]/,$d' "$scene" > "$f"
        printf '[optimize.population]\npopulation = 16\nmax_evaluations = %s\n' "$3" >> "$f"
    else
        sed "s#^bird = .*#bird = \"../birds/$2.toml\"#" "$scene" > "$f"
    fi
}
flight files files
sed 's#^bird = .*#bird = "../birds/files.toml"#' scenes/flights/eagle_flight.toml > "$out/flights/eagle_flight.toml"
sed 's#^bird = .*#bird = "../birds/files_mean.toml"#' scenes/flights/eagle_flight.toml > "$out/flights/eagle_flight_mean.toml"
flight paper paper
flight full paper 640
flight x4 paper 2560
flight files_x4 files 2560
flight files_mean_x4 files_mean 2560
flight mean_x4 mean 2560
flight short short
flight mean mean
flight files_mean files_mean
cruise=scenes/flights/eagle_cruise.toml
grep -q '^velocity = \[12.0, 0.0, 0.0\]' "$cruise" && grep -q '^speeds = \[12.0, 12.0, 12.0\]' "$cruise" ||
    { echo "error: $cruise: expected its 12 m/s start velocity and path speeds" >&2; exit 2; }
for speed in 9 10 11 12 13 14 15; do
    sed -e "s/^velocity = \[12.0, 0.0, 0.0\]/velocity = [$speed.0, 0.0, 0.0]/" \
        -e "s/^speeds = \[12.0, 12.0, 12.0\]/speeds = [$speed.0, $speed.0, $speed.0]/" \
        -e 's#^bird = .*#bird = "../birds/paper.toml"#' "$cruise" > "$out/flights/cruise_$speed.toml"
done
for v in "${variants[@]}"; do
    if [ "$v" = speeds ]; then
        for seed in 1 2 3; do
            for speed in 9 10 11 12 13 14 15; do
                "$bin" optimize "$out/flights/cruise_$speed.toml" --backend cpu --population 16 \
                    --budget 1000 --seed "$seed" --json > "$out/cruise_${speed}_$seed.json"
                python3 - "$out/cruise_${speed}_$seed.json" "$speed" "$seed" <<'PY'
import json, math, sys
d = json.load(open(sys.argv[1]))
v = d["verified"]
u = v["end_velocity"]
print(f"speeds: V = {sys.argv[2]} m/s, seed {sys.argv[3]}: speed change "
      f"{math.hypot(u[0], u[1]) - float(sys.argv[2]):+.3f} m/s, end vertical speed {u[2]:+.3f} m/s, "
      f"verified E {v['energy']:.2f}")
PY
            done
        done
        continue
    fi
    [ -f "$out/flights/$v.toml" ] || { echo "error: unknown variant '$v' (files paper full x4 short mean files_mean files_x4 files_mean_x4 mean_x4 eagle_flight eagle_flight_mean speeds)" >&2; exit 2; }
    rm -rf "$out/$v"
    start=$(date +%s)
    # A flight that cannot follow its path ends early with a non-zero status; its wingbeats are
    # still summarised.
    status=0
    "$bin" fly "$out/flights/$v.toml" --backend cpu --out "$out/$v" > "$out/$v.log" 2>&1 || status=$?
    [ -f "$out/$v/wingbeats.json" ] || { echo "error: $v: fly failed (status $status), see $out/$v.log" >&2; exit 1; }
    ((status == 0)) || echo "$v: fly ended with status $status: $(tail -1 "$out/$v.log")"
    python3 - "$out/$v/wingbeats.json" "$v" "$(($(date +%s) - start))" <<'PY'
import csv, json, math, os, sys
d = json.load(open(sys.argv[1]))
w = d["wingbeats"]
speed = [math.hypot(*b["verified"]["end_velocity"][:2]) for b in w]
# The trunk's horizontal speed over each wingbeat, from the flight's trajectory (flight.csv).
rows = [(float(r["t"]), math.hypot(float(r["vx"]), float(r["vy"])))
        for r in csv.DictReader(open(os.path.join(os.path.dirname(sys.argv[1]), "flight.csv")))]
within = [[v for t, v in rows if b["t_start"] <= t <= b["t_end"]] for b in w]
s = d["summary"]
print(f"{sys.argv[2]}: {s['wingbeats']} wingbeats, {s['evaluations']} evaluations, {sys.argv[3]} s; "
      f"off the path {s['path_deviation']['mean_m']:.2f} / {s['path_deviation']['max_m']:.2f} m, "
      f"mean verified E {s['verified_energy_mean']:.1f}")
print("  end speed, m/s: " + ", ".join(f"{x:.2f}" for x in speed))
print("  mean speed, m/s (min–max): " + ", ".join(f"{sum(x) / len(x):.2f} ({min(x):.2f}–{max(x):.2f})" for x in within))
print("  duration, s:    " + ", ".join(f"{b['t_end'] - b['t_start']:.3f}" for b in w))
print("  verified E:     " + ", ".join(f"{b['verified']['energy']:.1f}" for b in w))
print("  E_v (raw):      " + ", ".join(f"{b['verified']['terms']['v']:.3f}" for b in w))
print("  stopped:        " + ", ".join(b["stopped"] for b in w))
PY
done
