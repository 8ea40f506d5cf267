"""A plugin controller's feedback kernel is told what the actuators make of its command: the same deliverable
input the simulator logs, at the same step."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import marinesmc

PLUGIN = '''
from typing import Literal

import numpy as np
from numba import njit

from marinesmc.blocks import ControllerSpec, Packed, register_controller


class EchoSpec(ControllerSpec):
    """A constant surge command (N) that logs, through its feedback, the deliverable surge."""

    kind: Literal["{kind}"]
    surge: float = 0.0


def pack(c, ctx):
    return Packed(np.array([c.surge]), np.zeros(1), ["dlv.X", "lim.X"])


@njit(cache=True)
def step(cp, cs, t, Tc, ang, eta, nu, r, rd, rdd, dhat, u_lo, u_hi, MX, VC, u, internals, w1, w2, w3, W):
    for i in range(u.shape[0]):
        u[i] = 0.0
    u[0] = cp[0]


@njit(cache=True)
def feedback(cp, cs, Tc, MX, u_cmd, u_lim, u_dlv, internals, w1):
    internals[0] = u_dlv[0]
    internals[1] = u_lim[0]


register_controller("{kind}", EchoSpec, pack, step, feedback=feedback)
'''


@pytest.mark.slow
def test_a_plugins_feedback_gets_the_limited_and_deliverable_input(tmp_path):
    kind = "echo_feedback"
    (tmp_path / "echo.py").write_text(PLUGIN.replace("{kind}", kind))
    sc = marinesmc.load_scenario("bluerov2-6t-pid-circle", {"plugins": [str(tmp_path / "echo.py")],
                                                           "controller": {"kind": kind, "surge": 500.0,
                                                                          "dofs": ["x", "y", "z", "psi"]},
                                                           "timing.duration": 0.5})
    res = marinesmc.simulate(sc)
    dlv = res.internals["dlv.X"]
    np.testing.assert_array_equal(dlv, res.tau_deliverable[:, 0])
    assert np.all(dlv < 200.0)  # four 40 N thrusters at 45 degrees: at most 113 N of surge
    assert np.all(res.internals["lim.X"] < 500.0) and np.all(res.tau_cmd[:, 0] == 500.0)


def test_a_feedback_kernel_of_the_wrong_arity_is_refused_at_registration():
    from numba import njit

    from marinesmc.blocks import KernelSignatureError, register_controller
    from marinesmc.controllers.pid import PIDSpec, pack, step

    @njit
    def feedback(cp, cs, Tc, u_cmd, u_lim, u_dlv, internals):
        pass

    with pytest.raises(TypeError) as e:  # a feedback defined outside the step's module
        register_controller("pid", PIDSpec, pack, step, feedback=feedback)
    assert "module of its step" in str(e.value)
    feedback.py_func.__module__ = step.py_func.__module__
    with pytest.raises(KernelSignatureError) as e:
        register_controller("pid", PIDSpec, pack, step, feedback=feedback)
    assert "feedback takes 7 arguments; a controller feedback takes 9" in str(e.value)
    assert Path(e.value.filename).name == Path(__file__).name
