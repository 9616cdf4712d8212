"""The split of a forward drive's fuel against its bound (hcvt_mj.bound.gap, validation/gap.py):
a drive that burns the bound's own rates differs from it nowhere; fuel put into one known second
shows up in that second's phase and the bound's mode there, and nowhere else; the braking parts
classify hand-built samples as their torques and speeds say."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hcvt_mj.bound.gap import PHASES, braking, by_mode, by_phase
from hcvt_mj.bound.optimum import MODES, fuel_bound
from hcvt_mj.paper.cycles import load_cycle
from hcvt_mj.paper.params import default_design

CYCLE = load_cycle("udds").segment(0.0, 80.0)       # a stop, the first hill, part of the second


@pytest.fixture(scope="module")
def bound():
    return fuel_bound(CYCLE, default_design("paper"), "cvt", "paper")


def _as_samples(b):
    """The bound's own rates as a forward drive's samples (each step's start and rate)."""
    d = b.demand
    return d.t - 0.5 * d.h, b.rate


def test_the_bound_against_itself_differs_nowhere(bound) -> None:
    t, rate = _as_samples(bound)
    for parts in (by_phase(CYCLE, t, rate, bound), by_mode(t, rate, bound)):
        assert [p.name for p in parts[:-1]] in (list(PHASES), list(MODES))
        for p in parts:
            # (1e-9 g: the same steps summed in another order)
            assert abs(p.diff_g) < 1e-9, p
        assert parts[-1].forward_g == pytest.approx(bound.fuel_kg * 1e3, rel=1e-12)
        assert sum(p.forward_g for p in parts[:-1]) == pytest.approx(parts[-1].forward_g, rel=1e-12)
    work = by_phase(CYCLE, t, rate, bound, bound.Te * bound.we)
    for p in work:
        assert p.forward_kj == pytest.approx(p.reference_kj, rel=1e-12, abs=1e-9), p
    # the engine's positive work over the whole segment: the bound's torque times speed
    assert work[-1].forward_kj == pytest.approx(
        float(np.sum(np.maximum(bound.Te, 0.0) * bound.we * bound.demand.h)) / 1e3, rel=1e-12)
    # 10 kW more for the second 25-26 s (an acceleration): 10 kJ there and nowhere else
    power = bound.Te * bound.we + np.where((t >= 25.0) & (t < 26.0), 1e4, 0.0)
    more = {p.name: p.forward_kj - p.reference_kj for p in by_phase(CYCLE, t, rate, bound, power)}
    assert more["accel"] == pytest.approx(10.0, rel=1e-9)
    assert abs(more["stop"]) + abs(more["cruise"]) + abs(more["decel"]) < 1e-9


# seconds of UDDS's schedule and their phases as its speeds say: 5-6 s at a standstill; 25-26 s
# 6.39 -> 7.56 m/s; 37-38 s -1.25 m/s; 75-76 s 11.13 -> 11.18 m/s
@pytest.mark.parametrize("second, phase", [(5.5, "stop"), (25.5, "accel"), (37.5, "decel"),
                                           (75.5, "cruise")])
def test_fuel_in_one_second_lands_in_its_phase_and_mode(bound, second: float, phase: str) -> None:
    t, rate = _as_samples(bound)
    extra = rate.copy()
    k = np.flatnonzero((t >= second - 0.5) & (t < second + 0.5))      # the second's 4 steps
    extra[k] += 2.5e-3                      # kg/s over 1 s: 2.5 g
    got = {p.name: p.diff_g for p in by_phase(CYCLE, t, extra, bound)}
    assert got[phase] == pytest.approx(2.5, rel=1e-9)
    assert all(abs(g) < 1e-9 for name, g in got.items() if name not in (phase, "all"))
    modes = {MODES[m] for m in bound.mode[k]}
    by = {p.name: p.diff_g for p in by_mode(t, extra, bound)}
    assert sum(by[m] for m in modes) == pytest.approx(2.5, rel=1e-9)
    assert all(abs(g) < 1e-9 for name, g in by.items() if name not in modes | {"all"})


def test_braking_parts_follow_the_torque_and_speed() -> None:
    Tm, cut, idle_rate = 27.0, 136.0, 1.3e-4
    # ten samples 0.1 s apart: 3 part throttle, 2 motoring below the cut, 1 positive, 2 cut, and
    # 2 not braking (one unlocked, one with the driver pushing)
    Te = np.array([-10.0, -1.0, -26.0, -Tm, -Tm, 5.0, -Tm, -Tm, -5.0, -5.0])
    we = np.array([150.0, 150.0, 150.0, 120.0, 130.0, 150.0, 150.0, 140.0, 150.0, 150.0])
    locked = np.array([True] * 8 + [False, True])
    slowing = np.array([True] * 9 + [False])
    rate = np.arange(1, 11) * 1e-4                   # kg/s, each sample its own
    t = 0.1 * np.arange(10)
    got = {p.name: p for p in braking(t, rate, locked, slowing, Te, we, Tm, cut, idle_rate)}
    g = rate * 0.1 * 1e3
    for name, idx in (("part throttle", [0, 1, 2]), ("motoring below the cut", [3, 4]),
                      ("positive torque", [5]), ("fuel cut", [6, 7]), ("all", range(8))):
        idx = list(idx)
        assert got[name].seconds == pytest.approx(0.1 * len(idx), rel=1e-12), name
        assert got[name].forward_g == pytest.approx(g[idx].sum(), rel=1e-12), name
        assert got[name].reference_g == pytest.approx(idle_rate * 0.1 * len(idx) * 1e3, rel=1e-12)


@pytest.mark.parametrize("t, rate", [([0.0], [1e-4]), ([0.0, 0.0], [1e-4, 1e-4]),
                                      ([0.0, 1.0], [1e-4, math.nan])])
def test_bad_samples_are_refused(bound, t, rate) -> None:
    with pytest.raises(ValueError, match="forward drive"):
        by_mode(t, rate, bound)


def test_the_command_refuses_another_cars_strategy(capsys) -> None:
    from validation.gap import main
    with pytest.raises(SystemExit) as e:
        main(["udds", "--transmission", "stock", "--strategy", "efficient"])
    assert e.value.code == 2
    assert "not the stock car's" in capsys.readouterr().err


def test_the_states_add_up_to_each_phase_and_hold_their_own_fuel(bound) -> None:
    from hcvt_mj.bound.gap import by_state
    t, rate = _as_samples(bound)
    names = ("a", "b", "c", "d")
    state = bound.mode.copy()                  # any labelling of the steps
    pushing = bound.Te > 0.0
    extra = rate.copy()
    k = np.flatnonzero((t >= 37.0) & (t < 38.0))        # a second of deceleration (above)
    state[k], pushing[k] = 1, True
    extra[k] += 2.5e-3                                  # 2.5 g in state b, pushing
    split = by_state(CYCLE, t, extra, state, names, pushing)
    phases = {p.name: p.forward_g for p in by_phase(CYCLE, t, extra, bound)}
    for p, states in split.items():
        assert sum(g for _, g, _ in states.values()) == pytest.approx(phases[p], rel=1e-12), p
        assert all(0.0 <= gp <= g + 1e-12 for _, g, gp in states.values()), p
    plain = by_state(CYCLE, t, rate, state, names, pushing)
    assert split["decel"]["b"][1] - plain["decel"]["b"][1] == pytest.approx(2.5, rel=1e-9)
    assert split["decel"]["b"][2] - plain["decel"]["b"][2] == pytest.approx(2.5, rel=1e-9)


def test_the_running_difference_ends_at_the_whole_and_steps_where_the_fuel_was_put(bound) -> None:
    from hcvt_mj.bound.gap import cumulative
    t, rate = _as_samples(bound)
    extra = rate.copy()
    extra[(t >= 25.0) & (t < 26.0)] += 2.5e-3                 # 2.5 g in the second 25-26 s
    ends, run, phase = cumulative(CYCLE, t, extra, bound)
    assert ends[-1] == pytest.approx(CYCLE.duration) and phase.size == run.size == ends.size
    whole = {p.name: p.diff_g for p in by_phase(CYCLE, t, extra, bound)}["all"]
    assert run[-1] == pytest.approx(whole, rel=1e-12)
    assert np.all(np.abs(run[ends <= 25.0]) < 1e-9)            # nothing before it
    assert np.all(np.abs(run[ends >= 26.0] - 2.5) < 1e-9)      # all of it after


def test_the_command_writes_the_figure(tmp_path, capsys) -> None:
    from validation.gap import main
    stem = tmp_path / "gap"
    assert main(["udds", "--model", "quasistatic", "--figure", str(stem)]) == 0
    assert f"figure: {stem}.png, {stem}.svg" in capsys.readouterr().out
    svg = (tmp_path / "gap.svg").read_text()
    assert (tmp_path / "gap.png").stat().st_size > 10_000 and 'id="gap"' in svg and 'id="speed"' in svg
