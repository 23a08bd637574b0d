#!/usr/bin/env bash
# Seconds from the start of each GPU command to its first scored batch (issue 12, "first result"):
# the first `generation 0` line of `fly BIRD_quick.toml` and `optimize BIRD_cruise.toml`, the
# population-16 row of `bench BIRD_cruise.toml`, and the first batch of `sweep
# benches/sweep_eagle_4096.toml --batch 16`; each command is stopped there. Run it once before
# measuring so that Mesa's shader cache holds the kernels ("cached"), or with
# MESA_SHADER_CACHE_DISABLE=true for cold builds.
#
#   bash benches/first_result.sh            # needs target/release/wingfarm and a Vulkan adapter
#   ROUNDS=1 BIRDS=eagle bash benches/first_result.sh
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bin=target/release/wingfarm
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Runs the command after the pattern until a line of its output matches; prints the seconds.
first() {
    python3 - "$@" <<'PY'
import re, subprocess, sys, time
pattern, cmd = re.compile(sys.argv[1]), sys.argv[2:]
start = time.monotonic()
p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
for line in p.stdout:
    if pattern.search(line):
        print(f"{time.monotonic() - start:6.2f} s  {line.strip()[:90]}")
        p.kill()
        break
else:
    print("no scored batch: " + " ".join(cmd))
p.wait()
PY
}
for round in $(seq "${ROUNDS:-2}"); do
    for bird in ${BIRDS:-eagle raven sparrow}; do
        echo -n "round $round, $bird fly:      "
        first "generation 0" "$bin" fly "scenes/flights/${bird}_quick.toml" --out "$tmp/fly_$bird$round"
        echo -n "round $round, $bird optimize: "
        first "generation 0" "$bin" optimize "scenes/flights/${bird}_cruise.toml" --budget 200
        echo -n "round $round, $bird bench:    "
        first "population +16:" "$bin" bench --scene "scenes/flights/${bird}_cruise.toml" --backend gpu --population 16
    done
    echo -n "round $round, eagle sweep:    "
    first "sweep: [1-9]" "$bin" sweep benches/sweep_eagle_4096.toml --out "$tmp/sweep$round.sqlite" --batch 16
    echo "load $(cut -d' ' -f1 /proc/loadavg)"
done
