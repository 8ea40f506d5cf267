"""Super-twisting SMC (a block added as a user would add a plugin): its gain condition, its continuous
input and the study against FSMC-FDO and CSMC."""

from __future__ import annotations

import math

import numpy as np
import pytest

import marinesmc
from marinesmc.errors import ScenarioError

STA = {"kind": "super_twisting", "gamma": 2.0, "k1": 3.0, "k2": 4.4}


def _sc(ctrl, **over):
    base = {"name": "sta", "vehicle": {"model": "zhou2024_rov"}, "timing": {"duration": 5.0},
            "reference": {"kind": "step", "value": {"x": 1.0}}, "controller": ctrl}
    return marinesmc.load_scenario(base, over)


def test_levant_gain_condition_is_checked_per_dof():
    L = 4.0
    need = math.sqrt(4 * L * (10.0 + L) / (10.0 - L))
    _sc({**STA, "k2": 10.0, "k1": need * 1.001, "perturbation_bound": L})  # meets it
    with pytest.raises(ScenarioError, match=r"controller\.k1\.x: must be >= 6\.1101"):
        marinesmc.build(_sc({**STA, "k2": 10.0, "k1": need * 0.99, "perturbation_bound": L}))
    with pytest.raises(ScenarioError, match=r"controller\.k2\.x: must exceed perturbation_bound"):
        marinesmc.build(_sc({**STA, "k2": 3.0, "perturbation_bound": L}))


def test_nominal_plant_sliding_variable_follows_the_super_twisting_dynamics():
    """No disturbance, no mismatch: delta = 0, so after one step z = Tc k2 sgn(s0) and s decays; the step
    reference is reached and the integral state z stays bounded by k2 times the time spent off s = 0."""
    res = marinesmc.simulate(_sc(STA))
    s = res.internals["s.x"]
    z = res.internals["z.x"]
    assert abs(s[-1]) < 1e-3 * abs(s[0])
    assert abs(res.eta[-1, 0] - 1.0) < 1e-3
    Tc = res.t[1] - res.t[0]
    assert z[1] == pytest.approx(Tc * 4.4 * np.sign(s[0]), rel=1e-12)
    assert np.all(np.abs(z) <= 4.4 * res.t + 1e-12)


def test_super_twisting_study_chatters_far_less_than_both_papers_controllers():
    scs = marinesmc.load_study("super-twisting-zhou2024-case2", {"timing.duration": 40.0})
    recs = marinesmc.run_many(scs, jobs=1).records

    def v(variant, metric, ch):
        return next(r["value"] for r in recs if r["scenario"].endswith("." + variant) and r["metric"] == metric
                    and r["channel"] == ch)
    assert [r["controller"] for r in recs if r["metric"] == "chattering" and r["channel"] == "X"] == [
        "FSMC-FDO", "CSMC", "STA"]
    for ch in ("X", "Y", "Z", "K", "M", "N"):
        assert v("super-twisting", "chattering", ch) < 0.1 * min(v("fsmc-fdo", "chattering", ch),
                                                                v("csmc", "chattering", ch))
    for d in ("x", "y", "z", "psi"):  # tracks better than CSMC on the case-2 disturbance
        assert v("super-twisting", "rmse", d) < v("csmc", "rmse", d)


def test_z_stops_growing_while_the_actuators_limit_the_command():
    """A surge limit of 20 N the step to x = 5 m saturates: z (logged as used, before its update) grows in
    magnitude at no step whose command was limited; without the limit it keeps integrating k2 sgn(s)."""
    over = {"reference.value": {"x": 5.0}, "timing.duration": 8.0}
    lim = marinesmc.simulate(_sc(STA, **{**over, "actuators.limit": {"X": 20.0}}))
    free = marinesmc.simulate(_sc(STA, **over))
    sat = np.abs(lim.tau_cmd[:, 0]) > 20.0
    assert sat.sum() > 50
    z = lim.internals["z.x"]
    k = np.flatnonzero(sat[:-1] & (z[:-1] != 0.0))
    assert np.all(np.abs(z[k + 1]) <= np.abs(z[k]))
    assert np.abs(z).max() < 0.5 * np.abs(free.internals["z.x"]).max()
