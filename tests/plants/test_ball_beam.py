"""BallBeam, eq. (26) of [P97] with the motor and servo of models.md C.2-C.3: the Python
emulator against scipy references (lsim of the linear servo loop, solve_ivp of the ball
and of the current-limited servo), the end stops, and refused values."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import solve_ivp

from plant_emulators.plant import PlantError, make_plant

PITCH_M = 0.01905  # one photodiode unit (0.75 in)
A, B, EPS, C_M, D_M, N = 368.0, 1.0, 0.2, 0.4, 1900.0, 50.0
POLE = 30.0  # C.3: triple pole at -30 1/s
K_P, K_I, K_D = 3 * POLE**2 / D_M, POLE**3 / D_M, (3 * POLE - C_M) / D_M
I_MAX = 2.0


@pytest.fixture
def plant():
    return make_plant("BallBeam")


def record(plant, theta_r, n_steps: int, dt: float) -> np.ndarray:
    """Outputs at k = 0..n_steps (rows), holding theta_r(k) over step k."""
    rows = [plant.outputs()]
    for k in range(n_steps):
        plant.step(float(theta_r(k)), dt)
        rows.append(plant.outputs())
    return np.array(rows)


def test_default_gains_are_the_pole_placement_of_c3(plant):
    p = plant.p
    # s (s + c_m) s + d_m (K_D s^2 + K_P s + K_I) = (s + 30)^3
    char = [1.0, p["c_m"] + p["d_m"] * p["K_D"], p["d_m"] * p["K_P"], p["d_m"] * p["K_I"]]
    np.testing.assert_allclose(np.roots(char), [-POLE] * 3, atol=1e-3)
    assert (round(p["K_P"], 2), round(p["K_I"], 1), round(p["K_D"], 3)) == (1.42, 14.2, 0.047)


def test_small_beam_step_matches_lsim_of_the_linear_servo_loop(plant):
    # Derivative on the measurement: i = K_P e + K_I int(e) - K_D phi', e = N theta_r - phi,
    # so phi/phi_r = d_m (K_P s + K_I) / (s^3 + (c_m + d_m K_D) s^2 + d_m K_P s + d_m K_I).
    step_rad = 0.002  # beam; 0.1 rad of shaft, i <= K_P 0.1 = 0.14 A: no saturation
    plant.reset({"b": 0.0}, {"ball_position": 0.3})
    dt = 0.005
    out = record(plant, lambda k: step_rad, 100, dt)
    t_s = dt * np.arange(101)
    den = [1.0, C_M + D_M * K_D, D_M * K_P, D_M * K_I]
    loop = signal.lti([D_M * K_P, D_M * K_I], den)
    _, shaft_rad, _ = signal.lsim(loop, np.full_like(t_s, N * step_rad), t_s)
    rate_loop = signal.lti([D_M * K_P, D_M * K_I, 0.0], den)
    _, shaft_rate, _ = signal.lsim(rate_loop, np.full_like(t_s, N * step_rad), t_s)
    np.testing.assert_allclose(out[:, 2], shaft_rad / N, atol=1e-6 * step_rad)
    np.testing.assert_allclose(out[:, 3], shaft_rate / N, atol=1e-6 * np.max(np.abs(shaft_rate / N)))
    assert abs(out[-1, 2] - step_rad) < 1e-3 * step_rad  # the integrator removes the error


def test_constant_tilt_accelerates_the_ball_as_eq_26(plant):
    # The servo holds the beam at theta (e = 0, integrator 0), so x1'' = a theta - b tanh(x2/eps).
    theta = 0.01
    plant.reset(x0={"beam_angle": theta, "ball_position": 0.1})
    dt = 0.01
    out = record(plant, lambda k: theta, 50, dt)
    assert np.all(out[:, 2] == pytest.approx(theta, abs=1e-15))
    sol = solve_ivp(lambda t, y: [y[1], A * theta - B * np.tanh(y[1] / EPS)],
                    (0, 0.5), [0.1 / PITCH_M, 0.0], t_eval=dt * np.arange(51), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(out[:, 0], sol.y[0] * PITCH_M, rtol=0, atol=1e-9)
    np.testing.assert_allclose(out[:, 1], sol.y[1] * PITCH_M, rtol=0, atol=1e-9)
    # Once x2 >> eps the friction is the full b: the acceleration is a theta - b.
    velocity = out[:, 1] / PITCH_M
    accel = np.diff(velocity)[-10:] / dt
    friction = B * np.tanh(0.5 * (velocity[-11:-1] + velocity[-10:]) / EPS)
    np.testing.assert_allclose(accel, A * theta - friction, rtol=1e-6)
    assert accel[-1] == pytest.approx(A * theta - B, rel=1e-5)


def test_level_offset_tilts_the_ball_on_a_level_beam(plant):
    plant.reset({"b": 0.0, "level_offset": 0.01}, {"ball_position": 0.3})
    out = record(plant, lambda k: 0.0, 30, 0.01)
    t_s = 0.01 * np.arange(31)
    np.testing.assert_allclose(out[:, 0], 0.3 + 0.5 * A * 0.01 * PITCH_M * t_s**2, atol=1e-12)
    assert np.all(out[:, 2] == 0.0)


@pytest.mark.parametrize("theta, end", [(-0.05, 0.0), (0.05, 0.59055)])
def test_ball_stops_at_the_end_it_rolls_to_and_stays(plant, theta, end):
    plant.reset(x0={"beam_angle": theta, "ball_position": 0.3})
    out = record(plant, lambda k: theta, 300, 0.01)  # reaches the end after ~1.3 s
    at_end = np.flatnonzero(out[:, 0] == end)
    assert at_end.size > 100 and np.all(np.diff(at_end) == 1) and at_end[-1] == 300
    assert np.all(out[at_end, 1] == 0.0)
    assert np.all((out[:, 0] >= 0.0) & (out[:, 0] <= 0.59055))


def test_beam_stops_at_its_limit(plant):
    plant.reset()
    out = record(plant, lambda k: 0.3, 100, 0.01)  # ask for 3x the travel
    assert np.max(out[:, 2]) == 0.1 and out[-1, 2] == 0.1 and out[-1, 3] == 0.0


def servo_oracle(t, y, theta_r):
    """The current-limited servo with back-calculation (T_t = sqrt(T_i T_d)), for scipy."""
    phi, rate, z = y
    e = N * theta_r - phi
    i_u = K_P * e + K_I * z - K_D * rate
    i_a = np.clip(i_u, -I_MAX, I_MAX)
    tracking_time_s = np.sqrt((K_P / K_I) * (K_D / K_P))
    return [rate, -C_M * rate + D_M * i_a, e + (i_a - i_u) / (K_I * tracking_time_s)]


@pytest.mark.parametrize("substep_s, tol_rad", [(1e-3, 2e-6), (1e-4, 1e-8)])
def test_large_step_saturates_the_current_as_the_oracle(plant, substep_s, tol_rad):
    theta_r = 0.08  # 4 rad of shaft: K_P e = 5.7 A, far beyond i_max
    plant.reset({"substep": substep_s}, {"ball_position": 0.3})
    dt = 0.01
    out = record(plant, lambda k: theta_r, 60, dt)
    t_s = dt * np.arange(61)
    sol = solve_ivp(servo_oracle, (0, t_s[-1]), [0.0, 0.0, 0.0], args=(theta_r,), t_eval=t_s,
                    rtol=1e-11, atol=1e-12, max_step=1e-4)
    # RK4 is 4th order on the smooth parts; the current limit's kink costs accuracy, which
    # the finer substep recovers.
    np.testing.assert_allclose(out[:, 2], sol.y[0] / N, rtol=0, atol=tol_rad)
    # While the current is limited, the beam accelerates at no more than d_m i_max / N.
    accel = np.diff(out[:, 3]) / dt
    assert np.max(accel) <= D_M * I_MAX / N * (1 + 1e-9) and np.max(accel) > 0.9 * D_M * I_MAX / N
    linear = signal.lsim(signal.lti([D_M * K_P, D_M * K_I], [1.0, C_M + D_M * K_D, D_M * K_P, D_M * K_I]),
                         np.full_like(t_s, N * theta_r), t_s)[1] / N
    assert np.max(np.abs(out[:, 2] - linear)) > 0.05 * theta_r  # the limit did change the response


@pytest.mark.parametrize(
    "params",
    [{"K_P": -1.0}, {"K_D": -0.01}, {"a": -368.0}, {"beam_length": -0.5}, {"beam_length": 0.0},
     {"eps": 0.0}, {"gear_ratio": 0.0}, {"i_max": 0.0}, {"ball_position_0": 0.7},
     {"beam_angle_0": 0.2}, {"level_offset": float("nan")}, {"level_offset": 0.5},
     {"K_P": 0.0, "K_D": 0.0}],
)
def test_bad_parameters_are_refused(plant, params):
    with pytest.raises(PlantError, match=next(iter(params))):
        plant.reset(params)


def test_bad_input_and_untunable_changes_are_refused(plant):
    with pytest.raises(PlantError, match="beam_angle_ref"):
        plant.step(float("nan"), 0.01)
    with pytest.raises(PlantError, match="K_P"):
        plant.set_parameters({"K_P": 2.0})
    plant.set_parameters({"level_offset": 0.01})
    assert plant.p["level_offset"] == 0.01


# --- the FMUs (FMI 2 and 3) against the Python emulator ----------------------------------

def beam_chirp(amplitude_rad: float, n_steps: int, dt: float) -> np.ndarray:
    """theta_r = A sin(2 pi (0.2 t + 0.4 t^2 / 20)): 0.2 Hz rising to 0.6 Hz over 10 s."""
    t_s = dt * np.arange(n_steps)
    return amplitude_rad * np.sin(2 * np.pi * (0.2 * t_s + 0.4 * t_s**2 / 20.0))


def run_chirp(plant, theta_r: np.ndarray, params: dict, dt: float) -> np.ndarray:
    plant.reset(params)
    return record(plant, lambda k: theta_r[k], len(theta_r), dt)


# amplitude (rad), parameters; the second drives the beam onto its stops and the ball to an end
FMU_CASES = {"nominal": (0.03, {}), "level offset, stops": (0.15, {"level_offset": 0.01})}


@pytest.mark.parametrize("case", FMU_CASES)
def test_fmus_match_the_emulator_over_10_s(fmu_file, case):
    amplitude_rad, params = FMU_CASES[case]
    dt = 0.01
    theta_r = beam_chirp(amplitude_rad, 1000, dt)
    expected = run_chirp(make_plant("BallBeam"), theta_r, params, dt)
    if amplitude_rad > 0.1:  # the stops' branches are compared too
        assert np.count_nonzero(np.abs(expected[:, 2]) == 0.1) > 10
        assert np.count_nonzero((expected[:, 0] == 0.0) | (expected[:, 0] == 0.59055)) > 10
    for version in (2, 3):
        fmu = make_plant("BallBeam", backend=f"fmu{version}", path=fmu_file("BallBeam", version))
        try:
            actual = run_chirp(fmu, theta_r, params, dt)
        finally:
            fmu.close()
        np.testing.assert_allclose(actual, expected, rtol=1e-9, atol=1e-9, err_msg=f"FMI {version}, {case}")


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("params, name", [({"K_P": -1.0}, "K_P"), ({"beam_length": 0.0}, "beam_length"),
                                          ({"eps": 0.0}, "eps"), ({"ball_position_0": 0.7}, "ball_position_0")])
def test_fmus_refuse_bad_parameters(fmu_file, version, params, name):
    fmu = make_plant("BallBeam", backend=f"fmu{version}", path=fmu_file("BallBeam", version))
    try:
        with pytest.raises(PlantError, match=name):
            fmu.reset(params)
        fmu.reset()
        with pytest.raises(PlantError, match="beam_angle_ref"):
            fmu.step(float("nan"), 0.01)
        with pytest.raises(PlantError, match="K_P"):
            fmu.set_parameters({"K_P": 2.0})
    finally:
        fmu.close()


@pytest.mark.parametrize("version", [2, 3])
def test_fmus_pass_fmpy_validation(fmu_file, version):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmu_file("BallBeam", version))) == []
