"""What every pendulum design shares: angle wrapping, backward-difference rates, the
swing-up laws, parameter checks, and recovery from invalid measurements."""

import dataclasses
import math

import numpy as np
import pytest

from afc_hil.controllers import CONTROLLERS, Reference
from afc_hil.controllers.base import ConfigError
from afc_hil.controllers.rotary_pendulum import PendulumPrior, SupervisorParams, SwingUpParams
from afc_hil.controllers.rotary_pendulum.measurement import BackwardDifference, wrap_angle
from afc_hil.controllers.rotary_pendulum.swing_up import energy_swing_up, paper_swing_up

from pendulum_loop import run_loop

DESIGNS = ("rip_lqr", "rip_fl", "rip_afl", "rip_iafc", "rip_iafc_known", "rip_dafc_fl", "rip_dafc_lqr")


@pytest.mark.parametrize("angle", [0.0, 0.1, -0.1, math.pi, -math.pi, 3 * math.pi, 7.0, -7.0, 100.0])
def test_wrap_angle_lands_in_minus_pi_to_pi_and_keeps_the_direction(angle):
    wrapped = wrap_angle(angle)
    assert -math.pi < wrapped <= math.pi
    assert math.cos(wrapped) == pytest.approx(math.cos(angle), abs=1e-12)
    assert math.sin(wrapped) == pytest.approx(math.sin(angle), abs=1e-12)


def test_backward_difference_is_the_first_order_difference_and_spans_gaps():
    rate = BackwardDifference(0.01)
    assert rate.rate(0, 1.0) == 0.0  # no previous sample
    assert rate.rate(1, 1.02) == pytest.approx(2.0)
    assert rate.rate(4, 1.08) == pytest.approx(2.0)  # ticks 2, 3 missing: divided by 3 Ts
    with pytest.raises(ValueError, match="tick 5"):
        rate.rate(5, math.nan)
    assert rate.rate(6, 1.12) == pytest.approx(2.0)  # the NaN was not stored


def test_implementation_sensors_get_rates_from_the_controller_period():
    controller = CONTROLLERS.get("rip_lqr")(period=0.01)
    for k, angle in enumerate((0.10, 0.11, 0.13)):
        controller.update(k, k * 0.01, {"pend_angle": angle, "base_angle": -angle}, Reference())
    x1, x2, x3, x4 = controller.state
    # caught at k = 0 (|x1| < theta_sw, at rest): the balancing law's base angle is measured
    # from the base at the catch (-0.10 rad; supervisor.base_from_catch, issue 10)
    assert (x1, x3) == pytest.approx((0.13, -0.13 + 0.10))
    assert (x2, x4) == pytest.approx((2.0, -2.0))


@pytest.mark.parametrize("missing", ["pend_angle", "base_angle"])
def test_a_missing_encoder_angle_is_named(missing):
    controller = CONTROLLERS.get("rip_lqr")(period=0.01)
    controller.reset()
    sensors = {"pend_angle": 0.1, "base_angle": 0.0, "pend_rate": 0.0}
    del sensors[missing]
    with pytest.raises(KeyError, match=rf"needs sensor '{missing}' \(got \[.*'pend_rate'\]\)"):
        controller.update(0, 0.0, sensors, Reference())


def test_energy_swing_up_pumps_energy_into_model_3():
    prior = PendulumPrior()
    params = SwingUpParams()
    # hanging, swinging through the bottom: input share of dE/dt = s x2 (-a4 u) with s = -1
    for x2 in (0.5, -0.5, 2.0):
        x = (math.pi - 0.01, x2, 0.0, 0.0)
        u = energy_swing_up(params, prior, x)
        assert -1.0 * x2 * (-prior.a4 * u) > 0
    assert energy_swing_up(params, prior, (math.pi, 0.0, 0.0, 0.0)) != 0.0  # it leaves rest
    assert abs(energy_swing_up(params, prior, (math.pi, 0.0, 0.0, 0.0))) <= params.u_max_v


def test_paper_swing_up_is_the_proportional_law_on_plus_minus_gamma():
    params = SwingUpParams(law="paper")
    assert paper_swing_up(params, PendulumPrior(), (math.pi, 1.0, 0.2, 0.0)) == pytest.approx(0.75 * (1.25 - 0.2))
    assert paper_swing_up(params, PendulumPrior(), (math.pi, -1.0, 0.2, 0.0)) == pytest.approx(0.75 * (-1.25 - 0.2))


def test_catch_switches_mode_at_theta_sw():
    controller = CONTROLLERS.get("rip_lqr")(period=0.001)
    sensors = {"pend_angle": 2 * math.pi + 0.31, "pend_rate": 0.0, "base_angle": 0.0, "base_rate": 0.0}
    controller.update(0, 0.0, sensors, Reference())
    assert controller.mode == "swing_up"
    controller.update(1, 0.001, dict(sensors, pend_angle=2 * math.pi + 0.29), Reference())
    assert controller.mode == "balance" and controller.caught_at_s == 0.001


@pytest.mark.parametrize("cid", DESIGNS)
def test_invalid_measurements_give_zero_volts_and_the_flag_and_the_controller_recovers(cid):
    cls = CONTROLLERS.get(cid)
    params = dataclasses.replace(cls.Params(), supervisor=SupervisorParams(start_in_balance=True))
    bad = {k: v for k in range(200, 205) for v in (math.nan,)}
    bad.update({205: math.inf})
    start = {"pend_angle": 0.1, "pend_rate": 0.0, "base_angle": 0.0, "base_rate": 0.0}
    result = run_loop(cls(params, period=0.01), 5.0, {"model": 1}, start, corrupt=bad, implementation=True)
    flags = result.diag("invalid_measurement")
    for k in range(200, 206):
        assert result.u[k] == 0.0 and flags[k] == 1.0 and result.modes[k] == "safe"
    assert flags[206] == 0.0 and result.modes[206] == "balance"
    assert all(math.isfinite(v) for d in result.diagnostics for v in d.values())
    assert result.balanced(last_s=1.0, tol_rad=0.05)


@pytest.mark.parametrize(("changes", "name"), [
    ({"a2": -1.0}, "a2"), ({"a4": math.nan}, "a4"), ({"a1": -0.1}, "a1"),
])
def test_bad_prior_is_refused_naming_the_constant(changes, name):
    with pytest.raises(ValueError, match=f"prior constant {name}"):
        PendulumPrior(**changes)


def test_bad_parameters_are_refused_naming_them():
    with pytest.raises(ValueError, match="theta_sw_rad"):
        SupervisorParams(theta_sw_rad=2.0)
    with pytest.raises(ValueError, match="swing_up.law 'pump'"):
        SwingUpParams(law="pump")
    with pytest.raises(ValueError, match="iafc eta_beta"):
        CONTROLLERS.get("rip_iafc").Params(eta_beta=math.nan)
    with pytest.raises(ValueError, match="dafc d_u"):
        CONTROLLERS.get("rip_dafc_fl").Params(d_u=-1.0)
    with pytest.raises(ValueError, match="gamma1"):
        CONTROLLERS.get("rip_afl").Params(gamma1=20.0)
    with pytest.raises(KeyError, match="base_angle"):
        CONTROLLERS.get("rip_lqr")(period=0.01).update(0, 0.0, {"pend_angle": 0.0}, Reference())


def test_from_config_builds_nested_parameters_and_names_unknown_keys():
    cls = CONTROLLERS.get("rip_iafc_known")
    controller = cls.from_config({"eta_alpha": 2.5, "prior": {"a4": 38.1},
                                  "supervisor": {"swing_up": {"law": "paper"}}}, period=0.01)
    assert controller.prior.a4 == 38.1 and controller.params.supervisor.swing_up.law == "paper"
    assert controller.A_beta == [[0.0] * 4] * 5
    with pytest.raises(ConfigError, match="prior.a9"):
        cls.from_config({"prior": {"a9": 1.0}}, period=0.01)


def test_reset_restores_the_initial_parameters():
    controller = CONTROLLERS.get("rip_dafc_fl")(CONTROLLERS.get("rip_dafc_fl").Params(
        supervisor=SupervisorParams(start_in_balance=True)), period=0.001)
    run_loop(controller, 0.3, {"model": 1}, {"pend_angle": 0.2, "pend_rate": 0.0, "base_angle": 0.0, "base_rate": 0.0})
    assert np.abs(np.array(controller.A_u)).max() > 0
    controller.reset()
    assert np.abs(np.array(controller.A_u)).max() == 0


@pytest.mark.parametrize("cid, prefix, name", [("rip_iafc", "iafc", "alpha_half_width"),
                                               ("rip_dafc_fl", "dafc", "half_width")])
@pytest.mark.parametrize("bad", [(1.0, 2.0, 3.0), (1.0, 2.0, 3.0, -1.0), (1.0, math.inf, 3.0, 4.0),
                                 (1.0, True, 3.0, 4.0)])
def test_four_half_widths_are_checked_alike(cid, prefix, name, bad):
    with pytest.raises(ValueError, match=f"^{prefix} {name} must be 4 finite numbers >= 0"):
        CONTROLLERS.get(cid).Params(**{name: bad})


def test_bool_parameters_are_refused():
    with pytest.raises(ValueError, match="iafc k0 must be a finite number > 0"):
        CONTROLLERS.get("rip_iafc").Params(k0=True)
    with pytest.raises(ValueError, match="dafc eta_u must be a finite number >= 0"):
        CONTROLLERS.get("rip_dafc_lqr").Params(eta_u=True)


def test_alpha_bound_is_f_alpha_of_the_adaptive_laws():
    prior = PendulumPrior()
    x1, x2, x4 = -0.2, 1.5, -3.0
    assert prior.alpha_bound(math.sin(x1), x2, x4, 5.0) == (
        prior.a2 * abs(math.sin(x1)) + prior.a1 * abs(x2) + prior.a3 * abs(x4) + 5.0)
    assert prior.alpha_bound(math.sin(x1), x2, x4, 0.0) >= abs(prior.alpha(x1, x2, x4))
