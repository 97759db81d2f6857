"""The Python front against the command line (the same bits), its errors, its threading.

The CLI binary is found at $AIRSHIP_BIN, or target/release/airship of this repository; the
tests that compare with it fail (they do not skip) when it is missing.
"""

import csv
import json
import math
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import airship

REPO = Path(__file__).resolve().parents[3]


def cli() -> str:
    b = os.environ.get("AIRSHIP_BIN") or str(REPO / "target" / "release" / "airship")
    assert Path(b).is_file(), f"the airship CLI is needed at {b} (cargo build --release, or set AIRSHIP_BIN)"
    return b


def read_csv(path: Path):
    """Header and columns of a CSV written by the CLI: numbers parsed exactly (the CLI writes
    shortest round-trip decimals), an empty field as NaN, text kept."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]

    def value(x: str):
        if x == "":
            return math.nan
        try:
            return float(x)
        except ValueError:
            return x

    cols = {h: [value(r[k]) for r in body] for k, h in enumerate(header)}
    return header, cols


def same_bits(a, b) -> bool:
    """Equal bit for bit (NaN where both are NaN)."""
    a, b = (np.asarray(x, dtype=np.float64) for x in (a, b))
    if a.shape != b.shape:
        return False
    return bool(np.all((a.view(np.uint64) == b.view(np.uint64)) | (np.isnan(a) & np.isnan(b))))


@pytest.fixture(scope="module")
def nominal_cli(tmp_path_factory):
    out = tmp_path_factory.mktemp("nominal")
    subprocess.run([cli(), "--quiet", "simulate", "paper_nominal", "--out", str(out)], check=True)
    return out


def test_flight_is_the_cli_flight_bit_for_bit(nominal_cli):
    f = airship.simulate("paper_nominal")
    header, cols = read_csv(nominal_cli / "timeseries.csv")
    assert f.columns == header
    table = f.table()
    for name in header:
        assert same_bits(table[name], cols[name]), name
    # the named arrays are the same columns
    assert same_bits(f.position_m[:, 2], cols["z_m"])
    assert same_bits(f.rotor_speeds_rad_s[:, 5], cols["rotor_6_rad_s"])
    assert same_bits(f.t_s, cols["t_s"])
    assert f.position_m.shape == (len(cols["t_s"]), 3)
    df = f.to_pandas()
    assert list(df.columns) == header and same_bits(df["thrust_cmd_n"].to_numpy(), cols["thrust_cmd_n"])
    # the summary is summary.json's (but for the wall time)
    cli_summary = json.loads((nominal_cli / "summary.json").read_text())
    py_summary = f.summary
    for k in ("wall_time_s", "version"):
        cli_summary.pop(k, None)
        py_summary.pop(k, None)
    assert py_summary == cli_summary
    assert f.passed and f.failed == [] and f.outcome == "completed"


def test_arrays_are_handed_over_not_copied():
    f = airship.simulate("paper_nominal")
    a = f.position_m
    # NumPy does not own the data: the Rust allocation is its base, and every access gives the same array
    assert not a.flags["OWNDATA"] and a.base is not None
    assert f.position_m is a
    assert a.flags["C_CONTIGUOUS"] and a.dtype == np.float64


def test_overrides_by_json_pointer_are_the_edited_file(tmp_path):
    d = airship.scenario("paper_nominal")
    d["plant"]["empty_mass_kg"] = 11.3
    path = tmp_path / "heavier.json"
    path.write_text(json.dumps(d))
    out = tmp_path / "out"
    subprocess.run([cli(), "--quiet", "simulate", str(path), "--out", str(out)], check=True)
    _, cols = read_csv(out / "timeseries.csv")
    by_pointer = airship.simulate("paper_nominal", **{"/plant/empty_mass_kg": 11.3})
    by_dict = airship.simulate(d)
    by_arg = airship.simulate("paper_nominal", overrides={"/plant/empty_mass_kg": 11.3})
    for f in (by_pointer, by_dict, by_arg):
        assert same_bits(f.position_m[:, 2], cols["z_m"])
    # and it is a different flight from the nominal one
    assert not same_bits(airship.simulate("paper_nominal").position_m[:, 2], cols["z_m"])


def test_seeded_study_is_the_cli_study_bit_for_bit(tmp_path):
    out = tmp_path / "study"
    subprocess.run(
        [cli(), "--quiet", "uq", "paper_uq", "--samples", "24", "--seed", "7", "--threads", "2", "--out", str(out)], check=True
    )
    s = airship.uq("paper_uq", samples=24, seed=7, threads=1, lanes=4, progress=False)
    header, cols = read_csv(out / "stats.csv")
    assert same_bits(s.times_s, cols["t_s"])
    q = s.quantiles([0.025, 0.975])
    for j, v in enumerate(s.variables):
        assert same_bits(s.mean()[:, j], cols[f"{v}_mean"]), v
        assert same_bits(s.std()[:, j], cols[f"{v}_std"]), v
        assert same_bits(s.min()[:, j], cols[f"{v}_min"]), v
        assert same_bits(s.max()[:, j], cols[f"{v}_max"]), v
        assert same_bits(q[0][:, j], cols[f"{v}_q025"]), v
        assert same_bits(q[1][:, j], cols[f"{v}_q975"]), v
    header, cols = read_csv(out / "samples.csv")
    samples = s.samples()
    for name in header:
        if name == "status":
            assert list(samples[name]) == cols[name]
        else:
            assert same_bits(samples[name], cols[name]), name
    assert s.n == 24 and s.seed == 7 and s.ok_count() == 24


def test_kept_trajectory_is_the_realization_flown_alone():
    s = airship.uq("paper_uq", samples=8, seed=11, keep=[3], progress=False)
    t = s.trajectory(3)
    assert t.shape == (len(s.times_s), len(s.variables))
    # its final position is the one the samples table gives for realization 3
    z = s.variables.index("z_m")
    assert t[-1, z] == s.samples()["final_z_m"][3]
    with pytest.raises(ValueError, match="was not kept"):
        s.trajectory(2)
    # a negative or huge index names the argument (the extension's OverflowError named none)
    with pytest.raises(ValueError, match=r"index = -1: out of range: a whole number in 0\.\.="):
        s.trajectory(-1)
    with pytest.raises(ValueError, match="index = 1180591620717411303424: out of range"):
        s.trajectory(2**70)
    with pytest.raises(TypeError, match="index: a whole number, not float"):
        s.trajectory(3.0)


def test_errors_name_the_field_and_the_range(tmp_path):
    with pytest.raises(airship.ScenarioError) as e:
        airship.simulate("paper_nominal", **{"/plant/empty_mass_kg": -1.0})
    assert e.value.field == "plant.empty_mass_kg" and "> 0" in e.value.allowed and "empty_mass_kg" in str(e.value)
    with pytest.raises(airship.ScenarioError, match="/plant/no_such_table/x"):
        airship.simulate("paper_nominal", **{"/plant/no_such_table/x": 1.0})
    with pytest.raises(airship.ScenarioError, match="no built-in scenario named 'paper_nominall'"):
        airship.simulate("paper_nominall")
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x",\n "plant": 3}')
    with pytest.raises(airship.ScenarioError) as e:
        airship.validate(str(bad))
    assert e.value.file == str(bad) and e.value.line == 2
    d = airship.scenario("paper_nominal")
    d["simulation"]["t_final_s"] = 0.0
    with pytest.raises(airship.ScenarioError, match="t_final_s"):
        airship.validate(d)
    # a value JSON cannot hold names its pointer (json's own message named nothing)
    with pytest.raises(airship.ScenarioError) as e:
        airship.simulate("paper_nominal", overrides={"/simulation/t_final_s": float("nan")})
    assert e.value.field == "/simulation/t_final_s" and "a JSON value" in str(e.value)
    with pytest.raises(airship.ScenarioError, match="<dict> = "):
        airship.simulate({"name": "x", "mass": object()})
    with pytest.raises(TypeError, match="JSON Pointers"):
        airship.simulate("paper_nominal", mass=3)
    with pytest.raises(ValueError, match="sampler 'halton'"):
        airship.uq("paper_uq", samples=4, sampler="halton", progress=False)
    with pytest.raises(ValueError, match="out of range"):
        airship.uq("paper_uq", samples=4, keep=[4], progress=False)
    # the library holds the command line's bounds (a million threads used to be accepted here)
    with pytest.raises(airship.ScenarioError) as e:
        airship.uq("paper_uq", samples=4, threads=10**6, progress=False)
    assert e.value.field == "--threads" and "1..=1024" in e.value.allowed
    with pytest.raises(airship.ScenarioError, match="--lanes"):
        airship.uq("paper_uq", samples=4, lanes=9, progress=False)
    # negative counts and seeds name their argument; a bool is not a count
    for kw, needle in [
        ({"samples": -1}, "samples = -1: out of range"),
        ({"seed": -1}, "seed = -1: out of range"),
        ({"threads": -2}, "threads = -2: out of range"),
        ({"lanes": -4}, "lanes = -4: out of range"),
        ({"keep": [1, -1]}, r"keep\[1\] = -1: out of range"),
    ]:
        with pytest.raises(ValueError, match=needle):
            airship.uq("paper_uq", progress=False, **kw)
    with pytest.raises(TypeError, match="samples: a whole number, not bool"):
        airship.uq("paper_uq", samples=True, progress=False)
    # a realization kept twice would be flown and held twice; too many would not fit in memory
    with pytest.raises(ValueError, match=r"keep\[2\]: realization 0 is listed twice"):
        airship.uq("paper_uq", samples=4, keep=[0, 1, 0], progress=False)
    with pytest.raises(ValueError, match="GiB one study may hold: keep at most 6390"):
        airship.uq("paper_uq", samples=10000, keep=range(10000), progress=False)


def test_vtol_scenarios_are_refused_with_the_way_to_run_them():
    vtol = next(n for n in airship.builtins() if airship.scenario(n).get("vehicle") == "vtol")
    with pytest.raises(NotImplementedError, match="airship simulate"):
        airship.simulate(vtol)


def test_the_gil_is_released_while_a_study_flies():
    count = 0
    done = threading.Event()

    def spin():
        nonlocal count
        while not done.is_set():
            count += 1

    t = threading.Thread(target=spin)
    t.start()
    try:
        start = time.perf_counter()
        airship.uq("paper_uq", samples=64, seed=1, threads=1, progress=False)
        elapsed = time.perf_counter() - start
    finally:
        done.set()
        t.join()
    # a Python thread held off by the GIL would count only between chunks; released, it spins
    # at full speed for the whole study (millions of increments a second here)
    assert elapsed > 0.1 and count > 100_000 * elapsed, (count, elapsed)


def test_ctrl_c_stops_a_study_with_keyboard_interrupt():
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        # about 40 s of flying on one thread: stopped well before
        airship.uq("paper_uq", samples=8000, seed=1, threads=1, progress=False, **{"/uq/chunk": 64})
    elapsed = time.perf_counter() - start
    timer.cancel()
    assert elapsed < 10.0, elapsed


def test_progress_reaches_the_total():
    seen = []
    airship.uq("paper_uq", samples=20, seed=2, progress=lambda done, total: seen.append((done, total)))
    assert seen and seen[-1] == (20, 20) and all(a <= b for (a, _), (b, _) in zip(seen, seen[1:]))


def test_optional_packages_are_named_when_missing(monkeypatch):
    import sys

    f = airship.simulate("paper_nominal")
    s = airship.uq("paper_uq", samples=4, seed=1, progress=False)
    monkeypatch.setitem(sys.modules, "pandas", None)  # import pandas now raises ImportError
    monkeypatch.setitem(sys.modules, "xarray", None)
    with pytest.raises(ImportError, match="Flight.to_pandas.. needs pandas"):
        f.to_pandas()
    with pytest.raises(ImportError, match="needs pandas"):
        s.samples_frame()
    with pytest.raises(ImportError, match="needs xarray"):
        s.to_xarray()


def test_xarray_dataset_holds_every_controller_statistic():
    xr = pytest.importorskip("xarray") if os.environ.get("AIRSHIP_NEED_XARRAY") is None else __import__("xarray")
    s = airship.uq("paper_uq_compare", samples=8, seed=5, progress=False)
    ds = s.to_xarray(levels=(0.5,))
    assert list(ds["mean"].dims) == ["controller", "t_s", "variable"]
    assert list(ds.coords["controller"].values) == s.controllers and len(s.controllers) == 2
    for c in s.controllers:
        assert same_bits(ds["mean"].sel(controller=c).values, s.mean(c))
        assert same_bits(ds["q0.5"].sel(controller=c).values, s.quantiles([0.5], c)[0])
