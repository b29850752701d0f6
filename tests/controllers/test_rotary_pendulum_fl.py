"""rip_fl: the output error decays with the designed poles; after a swing-up the base
keeps turning (the marginally stable zero dynamics of [P97])."""

import numpy as np
import pytest

from afc_hil.controllers import CONTROLLERS
from afc_hil.controllers.rotary_pendulum import PendulumPrior, SupervisorParams

from pendulum_loop import model3_constants, run_loop

FL = CONTROLLERS.get("rip_fl")
PLANT = dict(J=2.366e-3, C=2.0e-3, K=1.656e-3, tau=0.1428, K_m=8.427, m_p=0.10, l_p=0.15, g=9.81)


def exact_prior():
    return PendulumPrior(**model3_constants(**PLANT))


@pytest.mark.parametrize("poles", [(-6.0, -6.0), (-3.0, -5.0)])
def test_output_error_decays_with_the_designed_poles(poles):
    params = FL.Params(poles=poles, prior=exact_prior(), supervisor=SupervisorParams(start_in_balance=True))
    x10 = 0.05
    result = run_loop(FL(params, period=0.001), 1.5, {"model": 1},
                      {"pend_angle": x10, "pend_rate": 0.0, "base_angle": 0.0, "base_rate": 0.0})
    t, x1 = result.t + 0.001, result.x[:, 0]
    # fit x1[k+1] = c1 x1[k] + c2 x1[k-1] on 10 ms samples (a second-order decay); its
    # roots z = exp(p h) give the poles
    h, y = 0.01, x1[9::10]
    c, *_ = np.linalg.lstsq(np.column_stack([y[1:-1], y[:-2]]), y[2:], rcond=None)
    fitted = np.sort(np.log(np.roots([1.0, -c[0], -c[1]]).astype(complex)).real / h)
    assert fitted == pytest.approx(sorted(poles), rel=0.03, abs=0.1)
    p1, p2 = poles
    if p1 == p2:
        analytic = (x10 - p1 * x10 * t) * np.exp(p1 * t)  # x1(0) = x10, x2(0) = 0
    else:
        analytic = x10 * (p2 * np.exp(p1 * t) - p1 * np.exp(p2 * t)) / (p2 - p1)
    np.testing.assert_allclose(x1, analytic, atol=0.02 * x10)  # within 2 % of x1(0)


def test_after_the_swing_up_the_pendulum_balances_and_the_base_keeps_turning():
    result = run_loop(FL(period=0.001), 6.0, {"model": 1})
    assert result.caught_at < 2.0
    assert result.balanced(last_s=2.0, tol_rad=0.01)
    tail = result.t > 4.0
    base_rate = result.x[tail, 3]
    assert abs(base_rate.mean()) > 1.0  # rad/s: turning, not settling
    assert np.ptp(base_rate) < 0.1 * abs(base_rate.mean())  # at an almost constant rate
    assert abs(result.u[tail].mean()) > 0.05  # settled at a non-zero input


def test_poles_must_be_stable():
    with pytest.raises(ValueError, match="pole p1"):
        FL(FL.Params(poles=(1.0, -3.0)), period=0.001)
    with pytest.raises(ValueError, match="two numbers"):
        FL(FL.Params(poles=(-1.0,)), period=0.001)


@pytest.mark.parametrize("cid, where", [("rip_fl", "fl"), ("rip_afl", "afl"), ("rip_dafc_fl", "dafc")])
def test_every_pole_parameter_names_its_controller(cid, where):
    cls = CONTROLLERS.get(cid)
    with pytest.raises(ValueError, match=f"^{where} poles must be two numbers"):
        cls.Params(poles=(-1.0, -2.0, -3.0))
    with pytest.raises(ValueError, match="pole p2"):
        cls.Params(poles=(-1.0, 0.0))
    c = cls(cls.Params(poles=(-3.0, -5.0)), period=0.01)
    assert (c.alpha1, c.alpha2) == (8.0, 15.0)


def test_fl_law_on_scalars_is_law_4():
    import math

    from afc_hil.controllers.rotary_pendulum.fl import fl_law, fl_voltage

    prior = PendulumPrior()
    for x in [(0.1, -0.5, 2.0, 3.0), (-0.25, 1.0, -1.0, -7.5)]:
        x1, x2, _, x4 = x
        expected = (-prior.alpha(x1, x2, x4) + (-8.0 * x2 - 15.0 * x1)) / prior.beta
        assert fl_voltage(prior, 8.0, 15.0, x) == expected
        assert fl_law(prior.a1, prior.a2, prior.a3, prior.a4, 8.0, 15.0, x1, math.sin(x1), x2, x4) == expected
