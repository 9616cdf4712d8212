"""The fuel-optimal bound of a drive line on a cycle, by dynamic programming over the quasi-static car.

Numpy only (never mujoco); stands on :mod:`hcvt_mj.quasistatic`.

* :mod:`~hcvt_mj.bound.dp`: the dynamic programme over the whole cycle (least fuel);
* :mod:`~hcvt_mj.bound.optimum`: the car's states and costs put to it,
  :func:`~hcvt_mj.bound.optimum.fuel_bound`;
* :mod:`~hcvt_mj.bound.feedforward`: the bound's schedule as the gear and engine speed the forward
  cars' ``optimal`` strategy follows.
* :mod:`~hcvt_mj.bound.gap`: a forward drive's fuel against its bound's, split by the trace's
  phase, the bound's mode and the drive's braking (``python -m validation.gap``).

docs/optimum.md describes the method and what the bound leaves out.
"""
