"""The FTP-75 runner on the MuJoCo car (hcvt_mj.scenarios.cycle.ftp), on a short FTP of the same structure:
the UDDS's first 140 s, the transient phase ending at its first stop (125 s)."""

from __future__ import annotations

import math

import pytest

from hcvt_mj.paper import ftp
from hcvt_mj.paper.cycles import load_cycle
from hcvt_mj.paper.params import ranger
from hcvt_mj.scenarios.cycle import ftp as runner

TRANSIENT = 125.0    # s: the UDDS stands still from 124 s to 145 s


@pytest.fixture(scope="module")
def short():
    """The short FTP's drives on the stock truck, two processes; (schedules, results)."""
    schedules = ftp.ftp75_schedules(load_cycle("udds").segment(0.0, 140.0), TRANSIENT, None)
    jobs = runner.jobs_for(ranger(), "stock", "paper", "paper", None, None, (), schedules)
    results, _ = runner.run_jobs(jobs, processes=2)
    return schedules, results


def test_the_bags_cut_the_cold_drive_without_losing_any_of_it(short):
    schedules, r = short
    cold, bags = r["cold"]["figures"], r["cold"]["bags"]
    assert (bags["bag1"]["duration_s"], bags["bag2"]["duration_s"]) == (125.0, 15.0)
    # the two bags' distance and fuel add up to the drive's (a float sum: 1e-12 relative)
    assert bags["bag1"]["distance_m"] + bags["bag2"]["distance_m"] == pytest.approx(
        cold["distance_km"] * 1e3, rel=1e-12)
    assert bags["bag1"]["fuel_l"] + bags["bag2"]["fuel_l"] == pytest.approx(cold["fuel_l"], rel=1e-12)
    # bag 2 is the stop: the engine idles (fuel burnt); the car comes to rest a little after the
    # schedule does, by less than the EPA tolerance's 2 mph held for its 1 s (0.89 m)
    assert bags["bag2"]["fuel_l"] > 0 and 0.0 <= bags["bag2"]["distance_m"] < 2 * 0.44704
    # bag 1 drives the schedule's distance (within 1 %, the trace tolerance's order)
    assert bags["bag1"]["distance_m"] == pytest.approx(schedules.hot.distance, rel=0.01)


def test_the_hot_start_drives_bag_1_again_from_the_same_state(short):
    # the soak leaves nothing behind in the model (no thermal state; the car at rest, the engine
    # restarted at idle), and the driver's 0.6 s preview sees the same standstill at the end of
    # the transient phase on both drives: bag 3 is bag 1's warm drive (1e-9 relative: the two
    # processes run the same steps)
    _, r = short
    b1, b3 = r["cold"]["bags"]["bag1"], r["hot"]["bags"]["bag3"]
    assert b3["distance_m"] == pytest.approx(b1["distance_m"], rel=1e-9)
    assert b3["fuel_l"] == pytest.approx(b1["fuel_l"], rel=1e-9)


def test_the_figures_put_the_cold_start_on_bag_1_only(short):
    _, r = short
    f = runner.ftp75_figures(r, 0.20)
    # 1e-15: one product's rounding
    assert f["bags"]["bag1"]["fuel_l"] == pytest.approx(1.2 * f["bags"]["bag1"]["fuel_l_warm"],
                                                        rel=1e-15)
    assert f["bags"]["bag3"]["fuel_l"] == r["hot"]["bags"]["bag3"]["fuel_l"]
    # the cold start costs fuel: the weighted figure below the warm drive's own
    assert f["ftp75_mpg_us"] < f["warm_udds_mpg_us"]
    assert runner.overall(r) == (0, "valid")


def test_the_label_command_prints_and_writes_both_labels(tmp_path, monkeypatch, capsys):
    # the command end to end on short schedules (the UDDS's first 140 s with the transient
    # phase to its first stop, HWFET's first 60 s): its lines and --json keys
    from hcvt_mj.scenarios.cycle.cli import main

    full_udds = runner.ftp.ftp75_schedules
    monkeypatch.setattr(runner, "load_cycle", lambda name: load_cycle(name).segment(
        0.0, 140.0 if name == "udds" else 60.0))
    monkeypatch.setattr(runner.ftp, "ftp75_schedules", lambda udds: full_udds(udds, TRANSIENT, None))
    out = tmp_path / "label.json"
    assert main(["label", "--transmission", "stock", "--jobs", "1", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "40 CFR 600.209-85" in text and "derived 5-cycle" in text and "real label" in text
    import json
    d = json.loads(out.read_text())
    for key in ("ftp75_mpg_us", "hwfet_mpg_us", "city_label_mpg", "highway_label_mpg"):
        assert math.isfinite(d[key]) and d[key] > 0, key
    assert d["model_year"] == 1997 and "600.209-85" in d["label_rule"]
    assert set(d["labels"]) == {"pre2008", "derived_5cycle"}
    # the 1997 truck's label is the pre-2008 one: 0.90 x FTP-75, 0.78 x HWFET, the city value
    # capped at the highway one (HWFET's first minute, all acceleration, burns more than the city)
    city, hwy = 0.90 * d["ftp75_mpg_us"], 0.78 * d["hwfet_mpg_us"]   # 1e-12: the same products (JSON keeps floats)
    assert d["highway_label_mpg"] == pytest.approx(hwy, rel=1e-12)
    assert d["city_label_mpg"] == pytest.approx(city if round(city) <= round(hwy) else hwy, rel=1e-12)
    assert set(d["bags"]) == {"bag1", "bag2", "bag3"} and d["exit_status"] == 0
    assert d["verdict"]["verdict"] == "valid" and d["verdict"]["flags"] == []
    assert set(d["drives"]) == {"cold", "hot", "hwfet"}


def test_the_verdict_is_the_worst_drives_and_names_it():
    flag = {"name": "pressure", "message": "|P| 1.31 Pmax", "value": 52.5, "limit": 40.0, "unit": "MPa"}
    ok = {"exit_status": 0, "verdict": {"verdict": "valid", "flags": []}}
    out = {"exit_status": 3, "verdict": {"verdict": "outside validity", "flags": [flag]}}
    assert runner.overall({"cold": ok, "hot": out, "hwfet": ok}) == (
        3, "outside validity: hot: outside validity (pressure)")
    assert runner.overall({"cold": ok, "hot": ok}) == (0, "valid")


def test_a_diverged_drive_is_status_2_and_names_the_drive(tmp_path, monkeypatch, capsys):
    import json

    from hcvt_mj.scenarios.cycle import drive as cycle
    from hcvt_mj.scenarios.cycle.cli import main
    from hcvt_mj.run.loop import Diverged

    def diverges(c, *args, **kwargs):
        raise Diverged("simulation diverged before sim time t = 1.000 s: non-finite speed")

    monkeypatch.setattr(cycle, "run_cycle", diverges)     # the drive's own, in this process
    out = tmp_path / "f.json"
    assert main(["ftp75", "--transmission", "stock", "--jobs", "1", "--json", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "the cold drive (ftp75 cold start (bags 1-2))" in err
    assert json.loads(out.read_text())["verdict"]["verdict"] == "diverged"


def test_the_optimal_strategy_drives_each_ftp_drive_on_its_own_bound():
    """`hcvt cycle ftp75 --strategy optimal`: each drive of the FTP (the cold start's bags 1-2,
    the hot start's bag 3) computes the fuel bound of its own schedule and follows it; on the
    short FTP the CVT's two drives are valid and neither burns less than its bound (the bound
    dominates: it sees the whole schedule ahead, the car does not)."""
    from hcvt_mj.bound.optimum import fuel_bound

    design = ranger()
    schedules = ftp.ftp75_schedules(load_cycle("udds").segment(0.0, 140.0), TRANSIENT, None)
    jobs = runner.jobs_for(design, "cvt", "optimal", "paper", None, None, (), schedules)
    results, _ = runner.run_jobs(jobs, processes=2)
    for job in jobs:
        r = results[job["name"]]
        assert r["exit_status"] == 0, (job["name"], r["verdict_lines"])
        assert r["figures"]["fuel_l"] >= fuel_bound(job["cycle"], design, "cvt", "paper").fuel_l
