"""Readers into pandas: a sweep database written by the CLI, the shipped wingbeat database, a
wingbeats.json (hand-made, and one from a real `wingfarm fly`)."""

import hashlib
import json
import subprocess
import sys

import numpy as np

import wingfarm
from conftest import EAGLE_CRUISE, REPO, grid_sweep


def test_read_sweep_matches_the_cli_export(tmp_path, cli):
    spec = grid_sweep(tmp_path, 2, 0.4, 0.6)
    db = tmp_path / "beat.sqlite"
    cli("sweep", spec, "--out", db, "--backend", "cpu")
    points = wingfarm.io.read_sweep(db)
    assert list(points.index) == [0, 1]
    assert points["params.duration"].tolist() == [0.4, 0.6]
    assert points.attrs["format"] == "wingfarm-sweep 1" and points.attrs["points"] == "2"
    assert wingfarm.io.read_sweep_meta(db) == points.attrs
    store = wingfarm.io.read_store(db)
    assert set(store) >= {"meta", "points"} and len(store["points"]) == 2
    csv_out = tmp_path / "beat.csv"
    cli("sweep", "export", db, "--format", "csv", "-o", csv_out)
    import pandas as pd

    exported = pd.read_csv(csv_out, index_col="idx")
    assert list(exported.columns) == list(points.columns)
    assert np.array_equal(exported["energy"].to_numpy(), points["energy"].to_numpy(), equal_nan=True)
    # The farm scores the same points identically (CPU backend, bit for bit).
    flight = wingfarm.Flight.load(EAGLE_CRUISE)
    x = np.tile(flight.start_params(), (2, 1))
    x[:, wingfarm.PARAM_NAMES.index("duration")] = points["params.duration"].to_numpy()
    s = wingfarm.Farm(flight, backend="cpu").evaluate(x)
    ok = s.ok
    assert list(s.status) == list(points["status"]) and ok.any()
    assert np.array_equal(s.energy[ok], points["energy"].to_numpy()[ok])


def test_read_wingbeats_flattens_entries(tmp_path):
    names = wingfarm.PARAM_NAMES
    scored = {"terms": dict(zip(wingfarm.TERM_NAMES, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0])), "energy": 21.0,
              "end_position": [1.0, 2.0, 3.0], "end_velocity": [12.0, 0.0, -0.5]}
    entry = {"index": 0, "seed": 1, "attempts": 1, "t_sim_start": 0.0, "t_start": 0.0, "t_end": 0.3,
             "params": {n: 0.5 for n in names}, "s_start": 0.0, "start_energy": 30.0,
             "optimized": scored, "verified": scored, "gap": {"energy_relative": 0.01},
             "s_end": 3.6, "off_path": 0.1, "below_path": 0.05, "evaluations": 640, "generations": 40,
             "stopped": "budget", "verified_candidates": 4, "verdict": "verified"}
    doc = {"flight": "f.toml", "bird": "eagle", "backend": "cpu", "end": {"status": "done"},
           "wingbeats": [entry, dict(entry, index=1, t_start=0.3)],
           "timing": [{"index": 0, "wall_s": 2.0, "evaluations_per_s": 320.0},
                      {"index": 1, "wall_s": 3.0, "evaluations_per_s": 213.0}]}
    path = tmp_path / "wingbeats.json"
    path.write_text(json.dumps(doc))
    df = wingfarm.io.read_wingbeats(path)
    assert list(df.index) == [0, 1]
    assert df["verified.terms.p"].tolist() == [1.0, 1.0]
    assert df["params.duration"].tolist() == [0.5, 0.5]
    assert df["optimized.end_velocity.z"].tolist() == [-0.5, -0.5]
    assert df["wall_s"].tolist() == [2.0, 3.0]
    assert df.attrs["bird"] == "eagle" and "wingbeats" not in df.attrs


def test_read_database_reads_the_shipped_eagle_database():
    spec = REPO / "scenes" / "databases" / "eagle.toml"
    entries = wingfarm.io.read_database(REPO / "scenes" / "databases" / "eagle.sqlite")
    meta = entries.attrs
    assert meta["format"] == "wingfarm-db 1"
    assert len(entries) > 0 and len(entries) == int(meta["entries"])
    assert list(entries.index) == list(range(len(entries)))
    # The stored spec is the one hashed, and it is the shipped spec file: the database is its build.
    assert meta["spec_sha256"] == hashlib.sha256(meta["spec"].encode()).hexdigest()
    assert meta["spec_sha256"] == hashlib.sha256(spec.read_bytes()).hexdigest()
    params = entries[[f"param.{n}" for n in wingfarm.PARAM_NAMES]].to_numpy()
    assert ((params >= 0) & (params <= 1)).all()
    assert set(entries["status"]) <= {"verified", "gap_exceeded", "diverged"}
    ok = entries[entries["status"] != "diverged"]
    assert np.isfinite(ok["energy"]).all() and len(ok) > 0
    # gap = |E_opt − E_f64| / E_f64 (docs/database.md).
    gap = (ok["energy_optimized"] - ok["energy"]).abs() / ok["energy"]
    assert np.array_equal(gap.to_numpy(), ok["gap"].to_numpy())
    store = wingfarm.io.read_store(REPO / "scenes" / "databases" / "eagle.sqlite")
    assert set(store) == {"meta", "entries"} and len(store["entries"]) == len(entries)


def test_read_wingbeats_reads_a_real_flight(tmp_path, cli):
    # One wingbeat of the quick cruise with a tiny budget (3 s with the release binary).
    quick = REPO / "scenes" / "flights" / "eagle_quick.toml"
    out = tmp_path / "fly"
    cli("fly", quick, "--max-wingbeats", "1", "--backend", "cpu", "--population", "4", "--budget", "8", "--out", out)
    df = wingfarm.io.read_wingbeats(out / "wingbeats.json")
    doc = json.loads((out / "wingbeats.json").read_text())
    raw = doc["wingbeats"][0]
    assert list(df.index) == [0]
    beat = df.loc[0]
    x = np.array([beat[f"params.{n}"] for n in wingfarm.PARAM_NAMES])
    assert x.tolist() == [raw["params"][n] for n in wingfarm.PARAM_NAMES]
    assert beat["verified.energy"] == raw["verified"]["energy"] and beat["wall_s"] > 0
    assert beat["verified.end_position.z"] == raw["verified"]["end_position"][2]
    assert df.attrs["bird"] == doc["bird"] == "eagle" and df.attrs["summary"] == doc["summary"]
    assert "timing" not in df.attrs and "wingbeats" not in df.attrs
    # The first wingbeat's verification is `verify` of its parameters, bit for bit.
    v = wingfarm.verify(wingfarm.Flight.load(quick), x)
    assert v.energy == beat["verified.energy"]
    assert v.terms.tolist() == [beat[f"verified.terms.{n}"] for n in wingfarm.TERM_NAMES]


def test_import_wingfarm_needs_no_pandas():
    # `pip install .` installs numpy only: pandas must wait for the first wingfarm.io call.
    code = "import sys, wingfarm; print('pandas' in sys.modules)"
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "False"
