"""Every pendulum design does what [P97] says nominally: swung up from hanging, caught and
balanced on model (3) in ideal conditions; and, measured, on the rig in implementation
conditions (4096-count encoders, backward differences, +-5 V, 100 Hz)."""

import numpy as np
import pytest

from afc_hil.controllers import CONTROLLERS

from pendulum_loop import run_loop

DESIGNS = ("rip_lqr", "rip_fl", "rip_afl", "rip_iafc", "rip_iafc_known", "rip_dafc_fl", "rip_dafc_lqr")
# designs whose zero dynamics are left alone: the base keeps turning ([P97] Sec. II)
TURNING = ("rip_fl", "rip_afl", "rip_iafc", "rip_iafc_known", "rip_dafc_fl")


@pytest.mark.parametrize("cid", DESIGNS)
def test_swings_up_catches_and_balances_on_model_3_in_ideal_conditions(cid):
    result = run_loop(CONTROLLERS.get(cid)(period=0.001), 6.0, {"model": 1})
    assert result.modes[0] == "swing_up"
    assert 0.0 < result.caught_at < 6.0
    caught = result.t >= result.caught_at
    assert np.all(np.abs(result.x1_wrapped[caught]) < 0.35)  # never lost after the catch
    assert result.balanced(last_s=1.0, tol_rad=0.01)
    tail = result.t > 5.0
    if cid in TURNING:
        assert np.min(np.abs(result.x[tail, 3])) > 0.5  # rad/s
    else:  # LQR and DAFC initialized as LQR bring the base back to where it was caught and hold it
        # (supervisor.base_from_catch, issue 10: the balancing law's x3 is measured from the catch)
        base_at_catch = result.x[np.argmax(caught), 2]
        assert np.max(np.abs(result.x[caught, 2])) < 3.0  # rad (the swing-up turns it ~2.7 rad)
        assert np.max(np.abs(result.x[tail, 2] - base_at_catch)) < 0.2 and np.max(np.abs(result.x[tail, 3])) < 0.1


@pytest.mark.parametrize("cid", DESIGNS)
def test_catches_and_balances_on_the_rig_in_implementation_conditions(cid):
    cls = CONTROLLERS.get(cid)
    params = cls.Params.implementation_defaults() if hasattr(cls.Params, "implementation_defaults") else cls.Params()
    result = run_loop(cls(params, period=0.01), 6.0, {"model": 2}, implementation=True)
    assert result.caught_at < 6.0
    assert result.balanced(last_s=1.0, tol_rad=0.05)
    # inside the amplifier once the catch has settled: no saturation nominally (the catch
    # transient may touch the limit: since issue 10 the base turns at up to 3 rad/s at the catch,
    # and DAFC-LQR's first ticks reach 5 V under some seeds)
    assert np.max(np.abs(result.u[result.t >= result.caught_at + 1.0])) < 5.0
