#!/usr/bin/env bash
# The README's flight figures, checked by flying them again (issue 13, item 7).
#
#   docs/check_claims.sh [--all | --only NAME]... [--out DIR] [--no-fly] [--record] [--table]
#
# The claimed figures live in one file, docs/claims.json: per flight its completion, wingbeats,
# evaluations, distance from the path (mean / max, m), verified E (mean / max), the wall time and
# the machine's load it was flown at, and the adapter (`backend` of wingbeats.json) it was flown
# on; and the `params --default` start values of the cruise scenes. The README's Flights table and
# its Quick start sentence are rendered from it (`--table` prints them) and checked against it.
#
# Default: flies the flights marked "ci" (the three quick flights and eagle_flight) with
# `$WINGFARM_BIN fly SCENE --out DIR/NAME` (default target/release/wingfarm; this script builds
# nothing), scores the start values, prints claimed against measured and exits 1 if a claim is
# not reproduced within its tolerance (docs/claims.json, "tolerance"):
# - same adapter as the claim's: completion, wingbeats and evaluations exactly, the distances and
#   E to a relative 1e-9 (`fly` is bit for bit on one scene, seed and backend; the bound only
#   absorbs decimal printing);
# - another adapter, the CPU backend or another CPU (`host`: model and instruction-set flags):
#   their last bits differ, and the optimizer turns a last bit
#   into another sequence of candidates (another realization of the same flight), so completion
#   exactly, wingbeats within ±1 and the distances and E within a factor 3 either way — the spread
#   measured between the CPU backend and llvmpipe on eagle_quick (off the path max 0.05 vs 0.12 m,
#   mean E 22.7 vs 34.3) and between seeds on one wingbeat (E 8–24, docs/validation.md 4a).
# Start values (one f64 wingbeat, no optimizer, any machine): a relative 1e-6.
#
#   --all        every flight of docs/claims.json (the full flights: 30–60 min on 2 cores)
#   --only NAME  just this flight (repeatable); no start values or README check unless named
#   --out DIR    flights go to DIR/NAME (default target/claims; DIR/NAME is replaced)
#   --no-fly     compare the flights already in DIR instead of flying them (their load and CPU
#                time from DIR/NAME.measured.json, written when this script flew them)
#   --record     write the measured figures into docs/claims.json instead of checking them
#                (then `--table` prints the README's rows to paste)
#   --table      print the README rows from docs/claims.json and exit
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
usage="usage: docs/check_claims.sh [--all | --only NAME]... [--out DIR] [--no-fly] [--record] [--table]"
bin="${WINGFARM_BIN:-target/release/wingfarm}"
out="target/claims"
select="ci"
only=()
fly=1
record=0
table=0
while (($#)); do
    case "$1" in
        --all) select="all" ;;
        --only)
            [ $# -ge 2 ] || { echo "error: docs/check_claims.sh: --only needs a flight name ($usage)" >&2; exit 2; }
            only+=("$2"); select="only"; shift ;;
        --out)
            [ $# -ge 2 ] || { echo "error: docs/check_claims.sh: --out needs a folder ($usage)" >&2; exit 2; }
            out="$2"; shift ;;
        --no-fly) fly=0 ;;
        --record) record=1 ;;
        --table) table=1 ;;
        -h | --help) echo "$usage"; exit 0 ;;
        *) echo "error: docs/check_claims.sh: unknown argument '$1' ($usage)" >&2; exit 2 ;;
    esac
    shift
done
if ((!table)) && [ ! -x "$bin" ]; then
    echo "error: docs/check_claims.sh: no wingfarm binary at '$bin' (cargo build --release --bin wingfarm, or set WINGFARM_BIN)" >&2
    exit 2
fi
command -v python3 >/dev/null || { echo "error: docs/check_claims.sh: python3 not found" >&2; exit 2; }

exec python3 - "$bin" "$out" "$select" "$fly" "$record" "$table" "${only[@]}" <<'PY'
import json, math, os, resource, shutil, subprocess, sys, threading, time

bin_, out, select, fly, record, table, *only = sys.argv[1:]
fly, record, table = fly == "1", record == "1", table == "1"
CLAIMS = "docs/claims.json"
claims = json.load(open(CLAIMS))
flights = claims["flights"]
names = [f["name"] for f in flights]
for n in only:
    if n not in names:
        sys.exit(f"error: docs/check_claims.sh: --only {n}: no such flight in {CLAIMS} ({', '.join(names)})")


def m_s(s):
    """A wall time in s as the README writes it: '95 s' or '5 min 23 s'."""
    s = round(s)
    return f"{s} s" if s < 60 else f"{s // 60} min {s % 60} s"


def row(f):
    """The README's Flights table row of flight f."""
    c = f["claim"]
    if "end" not in c:
        return f"| {f['label']} | not re-flown with the current optimizer | | | | | | |"
    done = "complete" if c["end"] == "complete" else f"**{c['end'].replace('_', ' ')}**"
    evaluations = f"{c['evaluations']:,}".replace(",", " ")
    e = c["verified_energy_mean"]
    e = f"{round(e):,}".replace(",", " ") if e >= 100 else f"{e:.1f}"
    return (f"| {f['label']} | {done} | {c['wingbeats']} | {c['flight_time_s']:.2f} s | "
            f"{c['off_path_mean_m']:.2f} / {c['off_path_max_m']:.2f} m | "
            f"{e} | {evaluations} | "
            f"{m_s(c['wall_s'])} (CPU {m_s(c['cpu_s'])}, load {c['load']:.1f}) |")


def quick_sentence():
    c = next(f for f in flights if f["name"] == "eagle_quick")["claim"]
    if "end" not in c:
        return "eagle_quick: not re-flown"
    return f"{c['wingbeats']} wingbeats, within {c['off_path_max_m']:.2f} m of the path"


def start_sentence():
    """The README's start values (`params FLIGHT --default`): E of the default wingbeat, then of
    all 0.5, per bird, to 3 significant digits."""
    e = {(os.path.basename(v["scene"]).split("_")[0], v["params"]): v["energy"] for v in claims["start_values"]}
    d = ", ".join(f"{e[b, 'default']:.3g} ({b})" for b in ("eagle", "raven", "sparrow"))
    h = ", ".join(f"{e[b, 'half']:.3g}" for b in ("eagle", "raven", "sparrow"))
    return f"scores E ≈ {d}, against {h} for all 0.5"


def rendered():
    return [row(f) for f in flights] + [quick_sentence(), start_sentence()]


if table:
    print("\n".join(rendered()))
    sys.exit(0)

selected = [f for f in flights if select == "all" or (select == "ci" and f["ci"]) or f["name"] in only]
full = select != "only"
failures = []

# The README agrees with the claims file (rows rendered from it, verbatim).
if full and not record:
    readme = " ".join(open("README.md").read().split())  # a sentence may wrap
    for line in rendered():
        if " ".join(line.split()) not in readme:
            failures.append(f"README.md lacks '{line}' (docs/claims.json); print the rows with docs/check_claims.sh --table")


def loadavg():
    return float(open("/proc/loadavg").read().split()[0])


def fly_one(f):
    """Flies f into out/NAME (replaced), sampling the 1-min load average every 10 s; returns
    wingbeats.json's content, the mean load and the CPU time (user + system, s) it took. Both are
    kept in out/NAME.measured.json, which --no-fly reads back (NaN where a flight has none)."""
    d = os.path.join(out, f["name"])
    measured = d + ".measured.json"
    if fly:
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(out, exist_ok=True)
        samples, done = [loadavg()], threading.Event()

        def sample():
            while not done.wait(10):
                samples.append(loadavg())

        t = threading.Thread(target=sample, daemon=True)
        t.start()
        ru = resource.getrusage(resource.RUSAGE_CHILDREN)
        print(f"flying {f['scene']} -> {d} (log {d}.log) ...", flush=True)
        with open(d + ".log", "w") as log:
            rc = subprocess.run([bin_, "fly", f["scene"], "--out", d], stdout=log, stderr=subprocess.STDOUT).returncode
        done.set()
        t.join()
        load = sum(samples) / len(samples)
        ru2 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = ru2.ru_utime + ru2.ru_stime - ru.ru_utime - ru.ru_stime
        # 0: complete; 1: "the bird cannot follow" (a result: wingbeats.json says so).
        if rc not in (0, 1):
            tail = open(d + ".log").read().strip().splitlines()[-3:]
            sys.exit(f"error: docs/check_claims.sh: {bin_} fly {f['scene']} exited {rc}: " + " / ".join(tail))
        json.dump({"load": load, "cpu_s": cpu}, open(measured, "w"))
    elif os.path.exists(measured):
        m = json.load(open(measured))
        load, cpu = m["load"], m["cpu_s"]
    else:
        load = cpu = math.nan
    path = os.path.join(d, "wingbeats.json")
    if not os.path.exists(path):
        sys.exit(f"error: docs/check_claims.sh: {path} missing (fly it, or drop --no-fly)")
    return json.load(open(path)), load, cpu


def figures(doc, load, cpu):
    s, dev = doc["summary"], doc["summary"]["path_deviation"]
    return {
        "end": doc["end"]["status"],
        "wingbeats": s["wingbeats"],
        "evaluations": s["evaluations"],
        "flight_time_s": s["flight_time_s"],
        "off_path_mean_m": dev["mean_m"],
        "off_path_max_m": dev["max_m"],
        "off_path_t_max_s": dev["t_max"],
        "verified_energy_mean": s["verified_energy_mean"],
        "verified_energy_max": s["verified_energy_max"],
        "wall_s": doc["timing_total"]["run_wall_s"],
        "load": load,
        "cpu_s": cpu,
    }


tol = claims["tolerance"]
rows = []


def check(name, figure, claimed, measured, kind):
    """One claimed figure against its measurement; kind: 'exact', 'count' (± `wingbeats` on
    another adapter), 'ratio' (relative on the same adapter, a factor on another), 'start'."""
    if kind == "exact":
        ok, t = claimed == measured, "exact"
    elif kind == "count":
        w = tol[adapter_tier]["wingbeats"]
        ok, t = abs(claimed - measured) <= w, "exact" if w == 0 else f"± {w}"
    elif kind == "start":
        r = tol["start_relative"]
        ok, t = abs(measured - claimed) <= r * abs(claimed), f"rel {r:g}"
    elif adapter_tier == "same_adapter":
        r = tol["same_adapter"]["relative"]
        ok, t = abs(measured - claimed) <= r * abs(claimed), f"rel {r:g}"
    else:
        k = tol["other_adapter"]["factor"]
        ok = claimed / k <= measured <= claimed * k
        t = f"× {k:g}"
    fmt = lambda v: v if isinstance(v, str) else (f"{v:.6g}" if isinstance(v, float) else str(v))
    rows.append((name, figure, fmt(claimed), fmt(measured), t, "ok" if ok else "NOT REPRODUCED"))
    if not ok:
        failures.append(f"{name}: {figure} claimed {fmt(claimed)}, measured {fmt(measured)} (tolerance {t})")


def host():
    """This machine's CPU: its model name and a digest of its instruction-set flags (glibc's libm
    and llvmpipe's code generation pick code paths by them, so another CPU may differ in the last
    bits even under the same adapter name)."""
    import hashlib
    model, flags = "?", ""
    for line in open("/proc/cpuinfo"):
        k, _, v = line.partition(":")
        if k.strip() == "model name" and model == "?":
            model = v.strip()
        if k.strip() == "flags" and not flags:
            flags = " ".join(sorted(v.split()))
    return f"{model}, flags {hashlib.sha256(flags.encode()).hexdigest()[:12]}"


adapter_tier = "same_adapter"
for f in selected:
    doc, load, cpu = fly_one(f)
    got = figures(doc, load, cpu)
    if record:
        # The load and CPU time of the flight in out/NAME (NAME.measured.json); a flight without
        # them (flown by hand) keeps the file's.
        kept = {k: f["claim"].get(k, math.nan) for k in ("load", "cpu_s")}
        f["claim"] = got | (kept if math.isnan(load) else {"load": round(load, 1), "cpu_s": round(cpu, 1)})
        f["backend"] = doc["backend"]
        f["host"] = host()
        continue
    c = f["claim"]
    if "end" not in c:
        failures.append(f"{f['name']}: no claim recorded in {CLAIMS} (not re-flown)")
        continue
    same = doc["backend"] == f["backend"] and f.get("host") == host()
    adapter_tier = "same_adapter" if same else "other_adapter"
    if adapter_tier == "other_adapter":
        print(f"note: {f['name']} was claimed on '{f['backend']}' ({f.get('host', '?')}), flown on "
              f"'{doc['backend']}' ({host()}): another realization, checked within "
              f"tolerance.other_adapter", flush=True)
    check(f["name"], "end", c["end"], got["end"], "exact")
    check(f["name"], "wingbeats", c["wingbeats"], got["wingbeats"], "count")
    if adapter_tier == "same_adapter":
        check(f["name"], "evaluations", c["evaluations"], got["evaluations"], "exact")
    for k in ("off_path_mean_m", "off_path_max_m", "verified_energy_mean"):
        check(f["name"], k, c[k], got[k], "ratio")
    rows.append((f["name"], "wall time", m_s(c["wall_s"]), m_s(got["wall_s"]) + ("" if math.isnan(load) else f" (CPU {m_s(cpu)}, load {load:.1f})"), "not checked", ""))

# The README's start values: `params FLIGHT --default` (and every value 0.5), scored by `evaluate`.
if full:
    os.makedirs(out, exist_ok=True)
    for s in claims["start_values"]:
        p = subprocess.run([bin_, "params", s["scene"], "--default"], capture_output=True, text=True, check=True).stdout
        if s["params"] == "half":
            p = "".join(l.split("=")[0] + "= 0.5\n" if "=" in l and not l.startswith("#") else l + "\n" for l in p.splitlines())
        fn = os.path.join(out, f"start_{s['params']}.toml")
        open(fn, "w").write(p)
        r = subprocess.run([bin_, "evaluate", s["scene"], "--params", fn, "--json"], capture_output=True, text=True, check=True)
        e = json.loads(r.stdout)["energy"]
        if record:
            s["energy"] = e
        else:
            check(os.path.basename(s["scene"]), f"start E ({s['params']})", s["energy"], e, "start")

if record:
    open(CLAIMS, "w").write(json.dumps(claims, indent=2, ensure_ascii=False) + "\n")
    print(f"recorded into {CLAIMS}; the README rows: docs/check_claims.sh --table")
    sys.exit(0)

w = [max(len(r[i]) for r in rows + [("flight", "figure", "claimed", "measured", "tolerance", "")]) for i in range(6)]
print()
for r in [("flight", "figure", "claimed", "measured", "tolerance", "")] + rows:
    print("  ".join(x.ljust(w[i]) for i, x in enumerate(r)).rstrip())
if failures:
    print("\nclaims not reproduced (docs/claims.json):", file=sys.stderr)
    for x in failures:
        print(f"  {x}", file=sys.stderr)
    sys.exit(1)
print("\nall claims reproduced")
PY
