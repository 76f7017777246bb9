"""Estimation on the simulator's own equations: equation error, then output error with multiple
shooting; standard errors from the Fisher information, the correlation matrix, flags.

**Equation error** (:func:`equation_error`): at each sample the measured state (pitch, pitch
rate, the air-relative velocity from airspeed and α, or the ground velocity in still air) and
inputs are put into the simulator and its :meth:`~wingstudio.dynamics.Simulation.accelerations`
are compared with the measured ones: the accelerometer's specific force turned into world axes
plus gravity, and the pitch acceleration by Savitzky–Golay differentiation of the gyro. The
misfit is minimised over the parameters (and accelerometer biases) by Gauss–Newton with
finite-difference Jacobians. Fast, needs no initial state, and robust to turbulence when air
data are logged (the gust is in the measured α); it is biased by noise in the regressors, so it
is the starting point.

**Output error with multiple shooting** (:func:`output_error`): the window is cut into segments
(0.5 s by default); each starts from a node state (the root's six coordinates, decision
variables) and is flown by the simulator's own step through the recorded inputs; the outputs it
passes are compared with the measured ones. Decision variables: the parameters, the node states
and the sensors' constant biases. The nodes are free: a segment need not end where the next
begins, so what the model does not explain (a gust the air data missed, the process noise) moves
the next node rather than the parameters; the largest such defect is reported with each
iteration. The wind along the path, when the log has airspeed, α and ground velocity, is
reconstructed (``v_ground − v_air``) and flown through as a known input, a frozen field
(:class:`~wingstudio.identify.model.MeasuredWind`: the tail meets the gust the wing met l/V
before), so turbulence is measured, not a misfit; without air data the air is taken as still
and the nodes absorb it.
The segments are linearised by finite differences (node states and parameters: one flight per
unknown per segment) at each iteration, the nominal flight being the accepted step's.
Each iteration solves the Gauss–Newton subproblem, Levenberg–Marquardt damped: the nodes are eliminated by
their Schur complement (each touches only its segment) and the bounded step of the parameters
and biases is solved by IPOPT (CasADi ``nlpsol``, as :mod:`wingstudio.plan.collocation`); a
step is kept when the weighted misfit falls. The sensors' noise levels are the map's ``sigma``
or re-estimated from the residuals each iteration.

**Uncertainty.** At the optimum the Fisher information ``M = JᵀWJ`` of every unknown (parameters,
biases, nodes) is inverted and the parameters' block kept (the nodes are nuisance parameters,
marginalised): the Cramér–Rao standard errors. Residuals coloured by turbulence and model error
make those optimistic, so the reported standard errors carry Morelli and Klein's correction for
coloured residuals (``Cov = M⁻¹ (Σ_ij s_i R(i−j) s_jᵀ) M⁻¹`` with R the correlation matrix of
the residual vector, the cross-correlations of outputs sampled together included: once the wind
is made of the air data the outputs share their errors; E. A. Morelli and V. Klein, *Aircraft
System Identification*, AIAA 2006, §5.2 and SIDPAC's ``m_colores``).
A parameter is flagged when the data cannot separate it: a pairwise correlation beyond 0.9 or a
relative standard error beyond 25 %.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from wingstudio.constants import GRAVITY_MPS2
from wingstudio.dynamics import DivergenceError, State

from .mapping import Measured, Measurements
from .model import Built, Flown, MeasuredWind, ReplayModel, fly, outputs_of
from .params import ParameterSet

__all__ = ["Estimate", "FitError", "Replay", "equation_error", "output_error", "measured_wind",
           "replay", "air_data_noise",
           "CORRELATION_FLAG", "RELATIVE_SE_FLAG"]

CORRELATION_FLAG = 0.9
"""Parameters whose estimates correlate beyond this are flagged (the data cannot separate them)."""

RELATIVE_SE_FLAG = 0.25
"""A parameter whose standard error is beyond this fraction of its size (or of 1 for a
parameter near zero) is flagged: the data barely move it."""

Progress = Callable[[str], None]


class FitError(RuntimeError):
    """The fit could not run or went nowhere; the message says why, in one line."""


@dataclass
class Estimate:
    """A method's result: ``values`` and standard errors ``se`` (coloured-residual corrected;
    ``se_white`` the Cramér–Rao ones) of the parameters in ``names``, their ``correlation``,
    ``flagged`` parameters with the reason, the fitted ``biases``, fit statistics by output
    (``rms``, ``theil``: Theil's inequality coefficient), the predicted outputs (``predicted[name]``
    at the measured samples) and the cost history."""

    method: str
    names: list[str]
    values: np.ndarray
    se: np.ndarray
    se_white: np.ndarray
    correlation: np.ndarray
    flagged: dict[str, str]
    biases: dict[str, float]
    rms: dict[str, float]
    theil: dict[str, float]
    predicted: dict[str, np.ndarray]
    sigma: dict[str, float]
    iterations: int
    cost: float
    history: list[float] = field(default_factory=list)
    elapsed_s: float = 0.0
    notes: list[str] = field(default_factory=list)
    """What the reader of the standard errors must know, one line each (a dropped draw)."""


# --- shared -----------------------------------------------------------------------------------


def _dense(data: Measurements, name: str) -> np.ndarray | None:
    """An output on every grid time (interpolated over its samples), or None when it is sparse
    (fewer samples than half the grid) or missing."""
    m = data.outputs.get(name)
    if m is None or len(m.index) < 0.5 * len(data.t_s):
        return None
    dense: np.ndarray = np.interp(np.arange(len(data.t_s)), m.index, m.values)
    return dense


def _lowpass(x: np.ndarray, dt_s: float, cutoff_hz: float) -> np.ndarray:
    nyquist = 0.5 / dt_s
    if cutoff_hz >= 0.9 * nyquist or len(x) < 30:
        return x
    from scipy.signal import butter, filtfilt  # 0.6 s to import: not when the studio opens

    b, a = butter(2, cutoff_hz / nyquist)
    out: np.ndarray = filtfilt(b, a, x, axis=0)
    return out


def measured_wind(data: Measurements, cutoff_hz: float | None = None) -> MeasuredWind | None:
    """The wind along the path, ``v_ground − v_air`` (world x, z), low-passed at ``cutoff_hz``
    when given (by default not: the turbulence above a few hertz moves the accelerometer more than
    the air data's noise does); None without air data (airspeed and α) and ground velocity on
    every sample, and when the wind is nowhere above :data:`STILL_AIR_MPS` (still air: a field
    of rounding errors would be flown at 2.8 times a still-air step's cost). The pitch and the
    ground velocity in it are the kinematically reconstructed ones (:func:`_reconstructed`) when
    the log has the gyro and the accelerometer."""
    V, alpha = _dense(data, "airspeed"), _dense(data, "alpha")
    vx, vz, pitch = _dense(data, "vx"), _dense(data, "vz"), _dense(data, "pitch")
    if V is None or alpha is None or vx is None or vz is None or pitch is None:
        return None
    pitch, vx, vz = _reconstructed(data, pitch, vx, vz)
    gamma = pitch - alpha
    w = np.column_stack([vx - V * np.cos(gamma), vz - V * np.sin(gamma)])
    if float(np.max(np.abs(w))) < STILL_AIR_MPS:
        return None
    return MeasuredWind(data.t_s.copy(), w if cutoff_hz is None else _lowpass(w, data.dt_s, cutoff_hz))


STILL_AIR_MPS = 1e-6
"""A measured wind nowhere above this (m/s) is still air (a simulator's still-air log, whose
air data and ground velocity agree to their rounding: 2·10⁻¹⁵ m/s on the benchmark's)."""

PITCH_RESOLUTION = 1e-4
"""A pitch whose white noise is below this (rad, 0.006°) is taken as exact: a simulator's log."""

RECONSTRUCTION_HZ = 0.2
"""The crossover (Hz) of the kinematic reconstruction: below it the AHRS pitch and the
navigation velocity, above it the integrated gyro and accelerometer."""


def _reconstructed(data: Measurements, pitch: np.ndarray, vx: np.ndarray, vz: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pitch (rad, nose up) and ground velocity (world x, z; m/s) on the grid, reconstructed from
    the kinematics (flight path reconstruction, Morelli & Klein 2006 ch. 10): θ̇ = q integrated
    from the gyro (trapezoid), v̇_W = R_WB f_B + g from the accelerometer (its sample the mean
    specific force over the interval), each anchored to the measured pitch and velocity by a
    zero-phase complementary split at :data:`RECONSTRUCTION_HZ` (the integrals' drift below it,
    the sensors' white noise above it). Unchanged without the gyro or the accelerometer, and
    when the pitch is exact (its white noise, :func:`_white_noise_sd`, below
    :data:`PITCH_RESOLUTION`): the integration's own error (the trapezoid's, some 10⁻⁵ rad a step
    where the elevator steps) is then all the reconstruction would add; on the benchmark's exact
    60 s it moved the largest miss from 6·10⁻⁷ to 1.3·10⁻²."""
    if _white_noise_sd(pitch) < PITCH_RESOLUTION:
        return pitch, vx, vz
    rate = _dense(data, "pitch_rate")
    ax_b, az_b = _dense(data, "accel_x"), _dense(data, "accel_z")
    dt = data.dt_s

    def anchored(integral: np.ndarray, measured: np.ndarray) -> np.ndarray:
        out: np.ndarray = integral + _lowpass(measured - integral, dt, RECONSTRUCTION_HZ)
        return out
    if rate is not None:
        theta = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * dt)])
        pitch = anchored(theta, pitch)
    if ax_b is not None and az_b is not None:
        a_x, a_z = _world_acceleration(pitch, ax_b, az_b)
        ux = np.concatenate([[0.0], np.cumsum(a_x[:-1] * dt)])
        uz = np.concatenate([[0.0], np.cumsum(a_z[:-1] * dt)])
        vx, vz = anchored(ux, vx), anchored(uz, vz)
    return pitch, vx, vz


def _world_acceleration(pitch: np.ndarray, fx_B: np.ndarray, fz_B: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
    """The root's acceleration in the plane of flight (world x forward, z up; m/s²) from the
    accelerometer's specific force ``fx_B``, ``fz_B`` (body x forward, z up) at ``pitch`` (rad,
    nose up): ``R_WB·f_B + g_W``, the inverse of ``model.outputs_of``'s accelerometer."""
    c, s = np.cos(pitch), np.sin(pitch)
    return c * fx_B - s * fz_B, s * fx_B + c * fz_B - GRAVITY_MPS2


def _theil(y: np.ndarray, yhat: np.ndarray) -> float:
    den = math.sqrt(float(np.mean(y * y))) + math.sqrt(float(np.mean(yhat * yhat)))
    return math.sqrt(float(np.mean((y - yhat) ** 2))) / den if den > 0 else 0.0


def _correlation(a: np.ndarray, b: np.ndarray, lags: int) -> np.ndarray:
    """``R_ab(τ) = Σ_k a_k b_{k+τ} / n`` for the lags 0 ≤ τ < ``lags`` (a = b: the
    autocorrelation)."""
    n = len(a)
    return np.array([float(a[:n - k] @ b[k:]) / n for k in range(min(lags, n))])


def _colored_covariance(groups: Sequence[Sequence[tuple[np.ndarray, np.ndarray]]], lags: int
                        ) -> np.ndarray:
    """Morelli & Klein's coloured-residual covariance ``M⁻¹ (Σ_ij s_i R(i−j) s_jᵀ) M⁻¹`` of the
    unknowns wanted, as ``Σ_ij t_i R(i−j) t_jᵀ`` with ``t_i = M⁻¹ s_i`` restricted to them (the
    same product, without the unknowns not wanted). ``R(τ)`` is the residual *vector's*
    correlation matrix, cross-correlations between outputs included (Morelli & Klein 2006 §5.2):
    the outputs of one sample share its errors (the same measured wind drives the
    accelerometer and the gyro residuals; the air data and the ground velocity carry one noise
    once the wind is made of them), and counting them as independent would take one error for
    several. ``groups``: the outputs sampled at the same times, each as (the rows ``t_i`` in time
    order, the weighted residuals); outputs of different groups are taken as uncorrelated."""
    cov: np.ndarray | None = None
    for group in groups:
        for ta, ra in group:
            for tb, rb in group:
                if len(ra) < 3:
                    continue
                R = _correlation(ra, rb, lags)
                term = R[0] * (ta.T @ tb)
                for k in range(1, len(R)):
                    cross = ta[:-k].T @ tb[k:]
                    term += R[k] * (cross + cross.T)
                cov = term if cov is None else cov + term
    if cov is None:
        width = next((t.shape[1] for g in groups for t, _ in g), 0)
        return np.zeros((width, width))
    return cov


def _uncertainty(names: list[str], values: np.ndarray, Minv: np.ndarray, cov: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, str]]:
    p = len(names)
    se_white = np.sqrt(np.maximum(np.diag(Minv)[:p], 0.0))
    se = np.maximum(np.sqrt(np.maximum(np.diag(cov)[:p], 0.0)), se_white)
    d = np.sqrt(np.maximum(np.diag(cov)[:p], 1e-300))
    corr = cov[:p, :p] / np.outer(d, d)
    flagged: dict[str, str] = {}
    for i, n in enumerate(names):
        partners = [names[j] for j in range(p) if j != i and abs(corr[i, j]) > CORRELATION_FLAG]
        if partners:
            flagged[n] = f"correlated beyond {CORRELATION_FLAG:g} with {', '.join(partners)}"
        elif se[i] > RELATIVE_SE_FLAG * max(abs(values[i]), 1.0 if abs(values[i]) > 0.1 else 0.01):
            flagged[n] = f"standard error {se[i]:.3g} is beyond {RELATIVE_SE_FLAG:.0%} of its size"
    return se, se_white, corr, flagged


def _prior_terms(pset: ParameterSet, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(weighted prior residuals, their Jacobian rows) of the parameters that have a prior."""
    rows, J = [], []
    for i, p in enumerate(pset.parameters):
        if p.prior is not None:
            rows.append((theta[i] - p.prior[0]) / p.prior[1])
            e = np.zeros(len(theta))
            e[i] = 1.0 / p.prior[1]
            J.append(e)
    return np.array(rows), np.array(J).reshape(len(rows), len(theta))


# --- equation error ---------------------------------------------------------------------------


EQUATION_STOP_STEPS = 100.0
"""The equation error stops when an accepted step moves no parameter by more than this many of
its finite-difference steps (0.01 on a scale, 1 mm on the CG): it is the output error's start,
and its regressors' bias is larger than that (the benchmark's exact 60 s: elevator 0.37 for
0.7)."""


@dataclass
class _EquationData:
    index: np.ndarray
    states: list[State]
    inputs: np.ndarray
    targets: np.ndarray           # samples × 3: a_x, a_z (world), pitch acceleration (nose up)
    theta: np.ndarray             # pitch (nose up) at the samples
    wind: MeasuredWind | None     # the air data's wind (the states then carry ground velocity)
    airspeed: np.ndarray          # at the samples (m/s), for the frozen field


def _equation_data(model: ReplayModel, data: Measurements, max_samples: int) -> _EquationData:
    dt = data.dt_s
    pitch, rate = _dense(data, "pitch"), _dense(data, "pitch_rate")
    if pitch is None or rate is None:
        raise FitError(f"{data.source}: equation error needs the pitch and pitch rate at every sample")
    V, alpha = _dense(data, "airspeed"), _dense(data, "alpha")
    vx, vz = _dense(data, "vx"), _dense(data, "vz")
    ax_b, az_b = _dense(data, "accel_x"), _dense(data, "accel_z")
    window = max(5, int(round(0.1 / dt)) | 1)
    from scipy.signal import savgol_filter  # 0.6 s to import: not when the studio opens

    def smooth(x: np.ndarray) -> np.ndarray:
        out: np.ndarray = savgol_filter(x, window, 2) if len(x) > window else x
        return out
    if V is not None and alpha is not None:
        gamma = smooth(pitch) - smooth(alpha)
        air = np.column_stack([smooth(V) * np.cos(gamma), smooth(V) * np.sin(gamma)])
    elif vx is not None and vz is not None:
        air = np.column_stack([smooth(vx), smooth(vz)])
    else:
        raise FitError(f"{data.source}: equation error needs airspeed and α, or vx and vz, at every "
                       "sample")
    if ax_b is not None and az_b is not None:
        a_W = np.column_stack(_world_acceleration(pitch, smooth(ax_b), smooth(az_b)))
    elif vx is not None and vz is not None:
        a_W = np.column_stack([savgol_filter(vx, window, 2, deriv=1, delta=dt),
                               savgol_filter(vz, window, 2, deriv=1, delta=dt)])
    else:
        raise FitError(f"{data.source}: equation error needs the accelerometer or vx and vz")
    qdot = savgol_filter(rate, window, 2, deriv=1, delta=dt) if len(rate) > window else np.gradient(rate, dt)
    every = max(1, int(math.ceil(len(pitch) / max_samples)))
    edge = window // 2
    index = np.arange(edge, len(pitch) - edge, every)
    U = np.column_stack([data.inputs[n] for n in model.input_names])
    built = model.build(model.pset.initial)
    wind = measured_wind(data)
    speed = np.hypot(air[:, 0], air[:, 1])
    if wind is not None:   # fly the states at their ground velocity through the measured field
        air = air + wind.at(data.t_s)[:, [0, 2]]
    states = []
    for k in index:
        q = np.concatenate([[0.0, 0.0, -pitch[k]],
                            model.joint_positions(U[k], built)])
        v = np.concatenate([[air[k, 1], air[k, 0], -rate[k]], np.zeros(len(q) - 3)])
        states.append(State(float(data.t_s[k]), q, v))
    targets = np.column_stack([a_W[index, 0], a_W[index, 1], qdot[index]])
    return _EquationData(index, states, U[index], targets, pitch[index], wind, speed[index])


def _equation_predict(model: ReplayModel, built: Built, ed: _EquationData) -> np.ndarray:
    out = np.empty((len(ed.states), 3))
    for k, (state, u) in enumerate(zip(ed.states, ed.inputs, strict=True)):
        if ed.wind is not None:
            ed.wind.advance(state.t_s, 0.0, np.zeros(3), float(ed.airspeed[k]))
        q = state.q.copy()
        q[3:] = model.joint_positions(u, built)
        a = built.sim.accelerations(State(state.t_s, q, state.v), u)
        out[k] = (a[1], a[0], -a[2])
    return out


def equation_error(model: ReplayModel, data: Measurements, progress: Progress | None = None,
                   max_samples: int = 600, iterations: int = 12) -> Estimate:
    """The equation-error estimate of ``model.pset``'s parameters from ``data`` (module
    docstring); accelerometer biases are fitted when ``pset.biases`` names them."""
    started = time.perf_counter()
    say = progress or (lambda _m: None)
    pset = model.pset
    ed = _equation_data(model, data, max_samples)
    p = len(pset.parameters)
    bias_names = [b for b in ("accel_x", "accel_z") if b in pset.biases and b in data.outputs]
    nb = len(bias_names)
    theta = pset.initial.copy()
    bias = np.zeros(nb)
    mu = 1e-3
    history: list[float] = []

    def predict(th: np.ndarray, b: np.ndarray) -> np.ndarray:
        pred = _equation_predict(model, model.build(th, ed.wind), ed)
        c, s = np.cos(ed.theta), np.sin(ed.theta)
        for j, name in enumerate(bias_names):  # a body-axis bias seen in world axes
            ex, ez = (c, s) if name == "accel_x" else (-s, c)
            pred[:, 0] += ex * b[j]
            pred[:, 1] += ez * b[j]
        return pred

    pred = predict(theta, bias)
    sigma = np.maximum(np.std(ed.targets - pred, axis=0), 1e-9)
    for it in range(iterations):
        r = ((ed.targets - pred) / sigma).ravel()
        rp, Jp = _prior_terms(pset, theta)
        cost = 0.5 * (float(r @ r) + float(rp @ rp))
        history.append(cost)
        J = np.empty((r.size, p + nb))
        for i, par in enumerate(pset.parameters):
            h = par.step
            th = theta.copy()
            th[i] = th[i] + h if th[i] + h <= par.upper else th[i] - h
            J[:, i] = ((predict(th, bias) - pred) / sigma).ravel() / (th[i] - theta[i])
        for j in range(nb):
            b = bias.copy()
            b[j] += 1e-3
            J[:, p + j] = ((predict(theta, b) - pred) / sigma).ravel() / 1e-3
        Jfull = np.vstack([J, np.hstack([Jp, np.zeros((len(rp), nb))])]) if len(rp) else J
        rfull = np.concatenate([r, -rp]) if len(rp) else r
        H = Jfull.T @ Jfull
        g = Jfull.T @ rfull
        improved = False
        moved = np.zeros(p)
        for _ in range(8):
            step = np.linalg.solve(H + mu * np.diag(np.diag(H) + 1e-12), g)
            th_new = np.clip(theta + step[:p], pset.lower, pset.upper)
            b_new = bias + step[p:]
            pred_new = predict(th_new, b_new)
            r_new = ((ed.targets - pred_new) / sigma).ravel()
            rp_new, _ = _prior_terms(pset, th_new)
            cost_new = 0.5 * (float(r_new @ r_new) + float(rp_new @ rp_new))
            if cost_new < cost:
                moved = th_new - theta
                theta, bias, pred, mu = th_new, b_new, pred_new, max(mu / 4, 1e-8)
                improved = True
                break
            mu *= 8
        say(f"equation error: iteration {it + 1}, misfit {cost:.6g}"
            + ", ".join(f" {n} {v:.5g}" for n, v in zip(pset.names, theta, strict=True)))
        sigma = np.maximum(np.std(ed.targets - pred, axis=0), 1e-9)
        if (not improved or abs(history[-1] - cost_new) < 1e-9 * max(cost, 1.0)
                or _near(moved, pset, EQUATION_STOP_STEPS)):
            break
    r = ((ed.targets - pred) / sigma)
    J = np.empty((r.size, p + nb))
    for i, par in enumerate(pset.parameters):
        th = theta.copy()
        h = par.step if theta[i] + par.step <= par.upper else -par.step
        th[i] += h
        J[:, i] = ((predict(th, bias) - pred) / sigma).ravel() / h
    for j in range(nb):
        b = bias.copy()
        b[j] += 1e-3
        J[:, p + j] = ((predict(theta, b) - pred) / sigma).ravel() / 1e-3
    M = J.T @ J
    Minv = np.linalg.pinv(M)
    T = J @ Minv
    blocks = [(T[c::3], r[:, c]) for c in range(3)]
    sample_s = data.dt_s * float(ed.index[1] - ed.index[0])
    cov = _colored_covariance([blocks], lags=max(1, int(0.5 / sample_s)))
    se, se_white, corr, flagged = _uncertainty(pset.names, theta, Minv, cov)
    labels = ["accel_x (world)", "accel_z (world)", "pitch acceleration"]
    res = ed.targets - pred
    return Estimate("equation error", pset.names, theta, se, se_white, corr, flagged,
                    dict(zip(bias_names, bias.tolist(), strict=True)),
                    {lb: float(np.sqrt(np.mean(res[:, c] ** 2))) for c, lb in enumerate(labels)},
                    {lb: _theil(ed.targets[:, c], pred[:, c]) for c, lb in enumerate(labels)},
                    {lb: pred[:, c] for c, lb in enumerate(labels)},
                    dict(zip(labels, sigma.tolist(), strict=True)), len(history), history[-1],
                    history, time.perf_counter() - started)


# --- output error with multiple shooting ------------------------------------------------------


@dataclass
class _Segment:
    start: int                    # grid index of the node
    stop: int                     # grid index of the next node (exclusive for the outputs)
    joints_q: np.ndarray
    joints_v: np.ndarray


@dataclass
class _Linear:
    """One segment linearised: outputs (rows), their Jacobians in the node state and the
    parameters."""

    rows: dict[str, np.ndarray]                 # output → predicted values at its samples
    J_x: dict[str, np.ndarray]
    J_p: dict[str, np.ndarray]


_STATE_STEPS = np.array([1e-5, 1e-5, 1e-6, 1e-5, 1e-5, 1e-5])
_FLOWN_STATES = (2, 3, 4, 5)
"""The node states whose sensitivities are flown: θ and the rates. The aircraft flies alike
anywhere in uniform air, and the measured wind is a frozen field about the root (translation
invariant), so a node's z and x move only the z and x outputs, one for one."""


class _Shooting:
    def __init__(self, model: ReplayModel, data: Measurements, segment_s: float,
                 wind: MeasuredWind | None) -> None:
        self.model, self.data, self.wind = model, data, wind
        self.names = [n for n in data.outputs]
        self.U = np.column_stack([data.inputs[n] for n in model.input_names])
        n = len(data.t_s)
        per = max(2, int(round(segment_s / data.dt_s)))
        starts = list(range(0, n - 1, per))
        if len(starts) > 1 and n - 1 - starts[-1] < per // 2:
            starts.pop()
        built = model.build(model.pset.initial)
        self.segments = [_Segment(s, starts[i + 1] if i + 1 < len(starts) else n,
                                  model.joint_positions(self.U[s], built),
                                  np.zeros(len(model.position_names) - 3))
                         for i, s in enumerate(starts)]
        self.samples = {name: m for name, m in data.outputs.items()}
        self._keep = {(name, k): (m.index >= seg.start) & (m.index < seg.stop)
                      for name, m in self.samples.items() for k, seg in enumerate(self.segments)}

    def measured_states(self) -> np.ndarray:
        """The root's state as logged on every grid time (n × 6, :data:`ROOT_STATE`: z, x, θ nose
        down and their rates): positions from x and z where logged (GPS between its fixes,
        linear), else the integrated ground velocity; the ground velocity from vx and vz, else
        from the air data and the measured wind."""
        d = self.data

        def series(name: str) -> np.ndarray | None:
            m = d.outputs.get(name)
            return None if m is None else np.interp(np.arange(len(d.t_s)), m.index, m.values)

        pitch, rate = series("pitch"), series("pitch_rate")
        assert pitch is not None and rate is not None, "the map requires pitch and pitch rate"
        vx, vz, x, z = series("vx"), series("vz"), series("x"), series("z")
        if vx is None or vz is None:
            V, alpha = series("airspeed"), series("alpha")
            assert V is not None, "the map requires airspeed or vx and vz"
            gamma = pitch - (alpha if alpha is not None else 0.0)
            wind = np.zeros((len(d.t_s), 3)) if self.wind is None else self.wind.at(d.t_s)
            vx = V * np.cos(gamma) + wind[:, 0]
            vz = V * np.sin(gamma) + wind[:, 2]
        if x is None:
            x = np.concatenate([[0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * d.dt_s)])
        if z is None:
            z = np.concatenate([[0.0], np.cumsum(0.5 * (vz[1:] + vz[:-1]) * d.dt_s)])
        return np.column_stack([z, x, -pitch, vz, vx, -rate])

    def initial_nodes(self) -> np.ndarray:
        """Each segment's node at the logged state (:meth:`measured_states`)."""
        states = self.measured_states()
        return np.array([states[s.start] for s in self.segments])

    def path(self, built: Built, nodes: np.ndarray) -> np.ndarray:
        """The root's state (n × 6) on every grid time as the model flies each segment from its
        node (the replay the fit compares with the log)."""
        out = np.empty((len(self.data.t_s), 6))
        for k, seg in enumerate(self.segments):
            flown = fly(built, float(self.data.t_s[seg.start]), nodes[k], seg.joints_q,
                        seg.joints_v, self.U[seg.start:seg.stop], self.data.dt_s)
            out[seg.start:seg.stop, :3] = flown.q[:-1, :3]
            out[seg.start:seg.stop, 3:] = flown.v[:-1, :3]
        return out

    def _fly(self, built: Built, k: int, node: np.ndarray,
             joints: tuple[np.ndarray, ...] | None = None
             ) -> tuple[dict[str, np.ndarray], np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """Segment ``k`` flown from ``node`` with the joints starting at ``joints`` (q, v;
        default the segment's kept ones): its outputs, end node state and end joints."""
        seg = self.segments[k]
        U = self.U[seg.start:seg.stop]
        wind = None if self.wind is None else self.wind.rows(seg.start, seg.stop)
        joints_q, joints_v = (seg.joints_q, seg.joints_v) if joints is None else joints
        flown = fly(built, float(self.data.t_s[seg.start]), node, joints_q, joints_v, U,
                    self.data.dt_s)
        body = Flown(flown.q[:-1], flown.v[:-1], flown.a[:-1])
        outs = outputs_of(body, wind, self.names)
        rows = {name: outs[name][self.samples[name].index[self._keep[name, k]] - seg.start]
                for name in self.names}
        end = np.concatenate([flown.q[-1, :3], flown.v[-1, :3]])
        return rows, end, (flown.q[-1, 3:], flown.v[-1, 3:])

    def linearise(self, builds: list[Built], nodes: np.ndarray, steps: np.ndarray,
                  nominal: list[dict[str, np.ndarray]], workers: int = 1) -> list[_Linear]:
        """Each segment's outputs ``nominal`` (flown by :meth:`evaluate` with ``builds[0]`` from
        ``nodes``) and their sensitivities, finite differences of flights (z and x by
        translation, :data:`_FLOWN_STATES`). With ``workers`` > 1 the segments are shared among
        that many forked processes (each a copy of this one: the same flights, the same
        figures)."""
        job = (self, builds, nodes, steps, nominal)
        if workers <= 1 or len(self.segments) < 2:
            return _linearised_segments(job, range(len(self.segments)))
        import multiprocessing

        chunks = [range(len(self.segments))[i::workers] for i in range(workers)]
        global _FORKED_JOB
        _FORKED_JOB = job
        try:
            with multiprocessing.get_context("fork").Pool(workers) as pool:
                parts = pool.map(_forked_segments, chunks)
        finally:
            _FORKED_JOB = None
        out: list[_Linear | None] = [None] * len(self.segments)
        for chunk, part in zip(chunks, parts, strict=True):
            for k, L in zip(chunk, part, strict=True):
                out[k] = L
        return [L for L in out if L is not None]

    def evaluate(self, built: Built, nodes: np.ndarray
                 ) -> tuple[list[dict[str, np.ndarray]], np.ndarray, list[tuple[np.ndarray, ...]]]:
        """Every segment flown from its node: the outputs, the defects (the next node minus
        where the segment ended: the process noise the free nodes absorb) and the joints' start
        of each segment (where the one before ended in this flight; the first's as kept), which
        :meth:`keep` makes the segments' own."""
        rows, defects = [], []
        joints: list[tuple[np.ndarray, ...]] = [(self.segments[0].joints_q, self.segments[0].joints_v)]
        for k in range(len(self.segments)):
            r, end, ended = self._fly(built, k, nodes[k], joints[k])
            rows.append(r)
            if k + 1 < len(self.segments):
                after = self.segments[k + 1]
                if after.start == self.segments[k].stop:
                    defects.append(nodes[k + 1] - end)
                    joints.append((ended[0].copy(), ended[1].copy()))
                else:   # a subset's next segment is further on: its joints as kept
                    joints.append((after.joints_q, after.joints_v))
        return rows, np.array(defects).reshape(-1, 6), joints

    def subset(self, every: int) -> _Shooting:
        """This shooting on every ``every``-th segment only (the same segments, their joints
        kept as one)."""
        sub = copy.copy(self)
        chosen = range(0, len(self.segments), every)
        sub.segments = [self.segments[k] for k in chosen]
        sub._keep = {(name, i): self._keep[name, k] for name in self.samples
                     for i, k in enumerate(chosen)}
        return sub

    def keep(self, joints: list[tuple[np.ndarray, ...]]) -> None:
        """The joints' start of each segment from an accepted :meth:`evaluate`: the sensitivity
        flights and :meth:`path` start there."""
        for seg, (q, v) in zip(self.segments, joints, strict=True):
            seg.joints_q, seg.joints_v = q, v

    def measured(self, name: str, k: int) -> np.ndarray:
        values: np.ndarray = self.samples[name].values[self._keep[name, k]]
        return values


_LinearJob = tuple["_Shooting", list[Built], np.ndarray, np.ndarray, list[dict[str, np.ndarray]]]
_FORKED_JOB: _LinearJob | None = None
"""The linearisation a forked worker of :meth:`_Shooting.linearise` shares (set before the fork)."""


def _forked_segments(segments: range) -> list[_Linear]:
    assert _FORKED_JOB is not None, "set by _Shooting.linearise before it forks"
    return _linearised_segments(_FORKED_JOB, segments)


def _linearised_segments(job: _LinearJob, segments: range) -> list[_Linear]:
    """The segments' linearisations of :meth:`_Shooting.linearise`'s ``job``."""
    shoot, builds, nodes, steps, nominal = job
    out = []
    for k in segments:
        rows = nominal[k]
        J_x = {n: np.zeros((len(r), 6)) for n, r in rows.items()}
        for name, column in (("z", 0), ("x", 1)):
            if name in J_x:
                J_x[name][:, column] = 1.0
        for j in _FLOWN_STATES:
            h = _STATE_STEPS[j] * max(1.0, abs(nodes[k, j]))
            node = nodes[k].copy()
            node[j] += h
            rj, _, _ = shoot._fly(builds[0], k, node)
            for n in rows:
                J_x[n][:, j] = (rj[n] - rows[n]) / h
        J_p = {n: np.empty((len(r), len(steps))) for n, r in rows.items()}
        for i, h in enumerate(steps):
            ri, _, _ = shoot._fly(builds[1 + i], k, nodes[k])
            for n in rows:
                J_p[n][:, i] = (ri[n] - rows[n]) / h
        out.append(_Linear(rows, J_x, J_p))
    return out


@dataclass
class Replay:
    """The log and the model's replay of it at parameter ``values``: the root's state on every
    grid time as logged (``measured``) and as the model flies each segment from the logged state
    at its start (``model``), n × 6 (:data:`~wingstudio.identify.model.ROOT_STATE`); the outputs
    (``outputs[name] = (grid indices of its samples, measured, model)``, SI, WingStudio signs)."""

    t_s: np.ndarray
    values: np.ndarray
    measured: np.ndarray
    model: np.ndarray
    outputs: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]


def replay(model: ReplayModel, data: Measurements, values: Sequence[float] | np.ndarray,
           segment_s: float = 0.5) -> Replay:
    """The model at ``values`` flown through the log (segments of ``segment_s`` from the logged
    states, through the measured wind when the log has air data): what the fit compares."""
    wind = measured_wind(data)
    shoot = _Shooting(model, data, segment_s, wind)
    nodes = shoot.initial_nodes()
    built = model.build(values, wind)
    rows, _, joints = shoot.evaluate(built, nodes)
    shoot.keep(joints)
    outputs = {name: (m.index, m.values, np.concatenate([r[name] for r in rows]))
               for name, m in data.outputs.items()}
    return Replay(data.t_s, np.asarray(values, float), shoot.measured_states(),
                  shoot.path(built, nodes), outputs)


def _weighted_cost(shoot: _Shooting, rows: list[dict[str, np.ndarray]], bias: dict[str, float],
                   sigma: dict[str, float]) -> float:
    total = 0.0
    for k, r in enumerate(rows):
        for n, pred in r.items():
            e = (shoot.measured(n, k) - pred - bias.get(n, 0.0)) / sigma[n]
            total += float(e @ e)
    return 0.5 * total


def output_error(model: ReplayModel, data: Measurements, start: np.ndarray | None = None,
                 progress: Progress | None = None, segment_s: float = 0.5,
                 iterations: int = 16, tolerance: float = 1e-5, workers: int = 1) -> Estimate:
    """The output-error estimate (module docstring) from ``start`` (default the parameters'
    initial values; the equation-error estimate is the usual start); the finite-difference
    Jacobians flown by ``workers`` processes (forked: Linux and macOS). A record of at least
    twice :data:`SUBSET_SEGMENTS` segments is first fitted on every n-th of them only (about
    that many, spread over the record), whose parameters and nodes start the fit of all."""
    started = time.perf_counter()
    say = progress or (lambda _m: None)
    pset = model.pset
    wind = measured_wind(data)
    shoot = _Shooting(model, data, segment_s, wind)
    nodes = shoot.initial_nodes()
    theta = np.clip(pset.initial if start is None else np.asarray(start, float), pset.lower, pset.upper)
    bias_names = [b for b in pset.biases if b in data.outputs]
    bias = dict.fromkeys(bias_names, 0.0)
    fixed_sigma = {n: m.sigma for n, m in data.outputs.items() if m.sigma is not None}
    history: list[float] = []
    say(f"output error: {len(shoot.segments)} segments of {segment_s:g} s, free nodes, "
        f"{sum(len(m.index) for m in data.outputs.values())} samples of {len(shoot.names)} outputs"
        + (", wind from the air data" if wind is not None else ", still air"))
    run = _Run(model, pset, bias_names, fixed_sigma, wind, workers, tolerance, say, history)
    every = len(shoot.segments) // SUBSET_SEGMENTS
    if every >= 2:
        sub = shoot.subset(every)
        first = run.fit(sub, theta, bias, sub.initial_nodes(), iterations,
                        f"output error (every {every}th segment)")
        theta, bias = first.theta, first.bias
        nodes[::every] = first.nodes
    fit = run.fit(shoot, theta, bias, nodes, iterations, "output error")
    history.append(_weighted_cost(shoot, fit.rows, fit.bias, fit.sigma))
    return _output_estimate(shoot, fit.lin, pset, fit.theta, fit.bias, bias_names, fit.sigma,
                            history, started, data, (model, fit.nodes))


SUBSET_SEGMENTS = 20
"""A record of at least twice this many segments is first fitted on about this many of them
(every n-th): the first Gauss–Newton iterations, far from the optimum, linearise a fraction of
the record; the fit of every segment then starts near its optimum and needs one or two
linearisations (the benchmark's exact 60 s: one)."""


@dataclass
class _Point:
    """A point of the output error: parameters, biases, nodes, the segments' outputs flown from
    them, the noise levels and the Jacobians."""

    theta: np.ndarray
    bias: dict[str, float]
    nodes: np.ndarray
    rows: list[dict[str, np.ndarray]]
    sigma: dict[str, float]
    lin: list[_Linear]


@dataclass
class _Run:
    """What every stage of one output error shares (:func:`output_error`)."""

    model: ReplayModel
    pset: ParameterSet
    bias_names: list[str]
    fixed_sigma: dict[str, float]
    wind: MeasuredWind | None
    workers: int
    tolerance: float
    say: Progress
    history: list[float]

    def fit(self, shoot: _Shooting, theta: np.ndarray, bias: dict[str, float], nodes: np.ndarray,
            iterations: int, label: str) -> _Point:
        """Gauss–Newton from ``theta``, ``bias``, ``nodes`` on ``shoot``'s segments: each
        iteration the damped step (:func:`_subproblem`), kept when the misfit falls; the
        Jacobians flown again after a step unless it was within :data:`REUSE_STEPS`; stops on a
        step within ``tolerance`` or one that does not descend."""
        model, pset = self.model, self.pset
        built = model.build(theta, self.wind)
        rows, defects, joints = shoot.evaluate(built, nodes)
        shoot.keep(joints)
        sigma = _sigmas(shoot, rows, bias, self.fixed_sigma)
        lin = _linearised(model, shoot, theta, built, nodes, rows, self.wind, self.workers)
        mu = 1e-4
        for it in range(iterations):
            cost = _weighted_cost(shoot, rows, bias, sigma) + 0.5 * _prior_cost(pset, theta)
            self.history.append(cost)
            accepted = False
            d_theta = np.zeros(len(theta))
            for _ in range(8):
                d_theta, d_bias, d_nodes = _subproblem(shoot, lin, pset, theta, bias,
                                                       self.bias_names, sigma, mu)
                th_new = np.clip(theta + d_theta, pset.lower, pset.upper)
                b_new = {n: bias[n] + d_bias[j] for j, n in enumerate(self.bias_names)}
                nodes_new = nodes + d_nodes
                built_new = model.build(th_new, self.wind)
                rows_new, defects_new, joints = shoot.evaluate(built_new, nodes_new)
                cost_new = (_weighted_cost(shoot, rows_new, b_new, sigma)
                            + 0.5 * _prior_cost(pset, th_new))
                if cost_new < cost:
                    theta, bias, nodes, built, rows, defects = th_new, b_new, nodes_new, \
                        built_new, rows_new, defects_new
                    shoot.keep(joints)
                    mu = max(mu / 10, 1e-9)
                    accepted = True
                    break
                mu *= 10
            self.say(f"{label}: iteration {it + 1}, misfit {cost:.6g}, largest defect "
                     f"{float(np.max(np.abs(defects))) if defects.size else 0.0:.2g}"
                     + ", ".join(f" {n} {v:.5g}" for n, v in zip(pset.names, theta, strict=True)))
            sigma = _sigmas(shoot, rows, bias, self.fixed_sigma)
            if not accepted:
                break    # no descent along the finite-difference Jacobian
            if _near(d_theta, pset, REUSE_STEPS):   # the Jacobians kept, the outputs the new point's
                lin = [replace(L, rows=r) for L, r in zip(lin, rows, strict=True)]
            else:          # the Jacobians at the new point
                lin = _linearised(model, shoot, theta, built, nodes, rows, self.wind, self.workers)
            if bool(np.all(np.abs(d_theta) <= self.tolerance * np.maximum(1.0, np.abs(theta)))):
                break    # a small step: converged (the standard errors' Jacobian within REUSE_STEPS)
        return _Point(theta, bias, nodes, rows, sigma, lin)


REUSE_STEPS = 10.0
"""An accepted step that moves no parameter by more than this many of its finite-difference
steps keeps the Jacobians (the outputs are the new point's): they change over it by about their
own truncation error. The standard errors' Jacobian is then at most this far from the optimum."""


def _near(d_theta: np.ndarray, pset: ParameterSet, steps: float) -> bool:
    """Whether no parameter moved by more than ``steps`` of its finite-difference steps."""
    h = np.array([par.step for par in pset.parameters])
    return bool(np.all(np.abs(d_theta) <= steps * h))


def _linearised(model: ReplayModel, shoot: _Shooting, theta: np.ndarray, built: Built,
                nodes: np.ndarray, rows: list[dict[str, np.ndarray]], wind: MeasuredWind | None,
                workers: int) -> list[_Linear]:
    """The segments' finite-difference Jacobians at ``theta`` and ``nodes`` (``built`` and the
    outputs ``rows`` flown there): each parameter stepped by its ``step`` (down near its upper
    bound)."""
    pset = model.pset
    steps = np.array([par.step for par in pset.parameters])
    steps = np.where(theta + steps > pset.upper, -steps, steps)
    builds = [built] + [model.build(theta + np.eye(len(theta))[i] * steps[i], wind)
                        for i in range(len(theta))]
    return shoot.linearise(builds, nodes, steps, rows, workers)


def _prior_cost(pset: ParameterSet, theta: np.ndarray) -> float:
    rp, _ = _prior_terms(pset, theta)
    return float(rp @ rp)


def _sigmas(shoot: _Shooting, rows: list[dict[str, np.ndarray]], bias: dict[str, float],
            fixed: dict[str, float]) -> dict[str, float]:
    """Each output's noise level: the map's ``sigma``, else the rms residual (floored at 10⁻⁷
    of the output's spread: exact data leave only the arithmetic)."""
    out = {}
    for n in shoot.names:
        if n in fixed:
            out[n] = fixed[n]
            continue
        e = np.concatenate([shoot.measured(n, k) - r[n] - bias.get(n, 0.0) for k, r in enumerate(rows)])
        scale = float(np.std(np.concatenate([shoot.measured(n, k) for k in range(len(rows))])))
        floor = 1e-7 * max(scale, 1e-3)
        out[n] = max(float(np.sqrt(np.mean(e * e))) if len(e) else 1.0, floor)
    return out


def _segment_blocks(shoot: _Shooting, L: _Linear, k: int, bias: dict[str, float],
                    bias_names: list[str], sigma: dict[str, float]
                    ) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
    """Per output of segment ``k``: (name, weighted residuals, weighted Jacobian in the global
    unknowns [θ, biases], weighted Jacobian in the node state)."""
    out = []
    nb = len(bias_names)
    for name, pred in L.rows.items():
        w = 1.0 / sigma[name]
        r = (shoot.measured(name, k) - pred - bias.get(name, 0.0)) * w
        Jb = np.zeros((len(pred), nb))
        if name in bias_names:
            Jb[:, bias_names.index(name)] = 1.0
        out.append((name, r, np.hstack([L.J_p[name], Jb]) * w, L.J_x[name] * w))
    return out


def _subproblem(shoot: _Shooting, lin: list[_Linear], pset: ParameterSet, theta: np.ndarray,
                bias: dict[str, float], bias_names: list[str], sigma: dict[str, float], mu: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Gauss–Newton step, Levenberg–Marquardt damped: the nodes are free (each only in its
    segment's outputs), so the normal equations are block-arrow and the nodes are eliminated
    (Schur complement); the global step [δθ, δb] is the bounded quadratic programme IPOPT solves
    (CasADi ``nlpsol``, as :mod:`wingstudio.plan.collocation`), the nodes' steps follow."""
    p, nb = len(theta), len(bias_names)
    g_n = p + nb
    H_gg = np.zeros((g_n, g_n))
    g_g = np.zeros(g_n)
    node_terms = []
    for k, L in enumerate(lin):
        H_kk, H_kg, g_k = np.zeros((6, 6)), np.zeros((6, g_n)), np.zeros(6)
        for _, r, Jg, Jx in _segment_blocks(shoot, L, k, bias, bias_names, sigma):
            H_gg += Jg.T @ Jg
            g_g += Jg.T @ r
            H_kk += Jx.T @ Jx
            H_kg += Jx.T @ Jg
            g_k += Jx.T @ r
        H_kk += mu * np.diag(np.diag(H_kk)) + 1e-12 * np.eye(6)
        node_terms.append((np.linalg.inv(H_kk), H_kg, g_k))
    rp, Jp = _prior_terms(pset, theta)
    if len(rp):
        H_gg[:p, :p] += Jp.T @ Jp
        g_g[:p] -= Jp.T @ rp
    H_gg += mu * np.diag(np.diag(H_gg)) + 1e-12 * np.eye(g_n)
    H_red, g_red = H_gg.copy(), g_g.copy()
    for inv_kk, H_kg, g_k in node_terms:
        H_red -= H_kg.T @ inv_kk @ H_kg
        g_red -= H_kg.T @ inv_kk @ g_k
    d_global = _bounded_step(H_red, g_red, pset, theta, nb)
    d_nodes = np.array([inv_kk @ (g_k - H_kg @ d_global) for inv_kk, H_kg, g_k in node_terms])
    return d_global[:p], d_global[p:], d_nodes


def _bounded_step(H: np.ndarray, g: np.ndarray, pset: ParameterSet, theta: np.ndarray,
                  nb: int) -> np.ndarray:
    """min ½ δᵀHδ − gᵀδ inside the parameter bounds (IPOPT)."""
    n = len(g)
    x = ca.SX.sym("d", n)
    scale = 1.0 / max(float(np.max(np.abs(np.diag(H)))), 1e-300)
    f = 0.5 * ca.bilin(ca.DM(H * scale), x, x) - ca.dot(ca.DM(g * scale), x)
    lbx, ubx = np.full(n, -np.inf), np.full(n, np.inf)
    p = n - nb
    lbx[:p], ubx[:p] = pset.lower - theta, pset.upper - theta
    solver = ca.nlpsol("gn", "ipopt", {"x": x, "f": f},
                       {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                        "ipopt.max_iter": 200, "ipopt.tol": 1e-12,
                        "ipopt.hessian_constant": "yes"})
    sol = solver(x0=np.clip(np.linalg.lstsq(H, g, rcond=None)[0], lbx, ubx), lbx=lbx, ubx=ubx)
    return np.asarray(sol["x"]).ravel()


def _output_estimate(shoot: _Shooting, lin: list[_Linear], pset: ParameterSet, theta: np.ndarray,
                     bias: dict[str, float], bias_names: list[str], sigma: dict[str, float],
                     history: list[float], started: float, data: Measurements,
                     at: tuple[ReplayModel, np.ndarray]) -> Estimate:
    """Standard errors at the optimum: the Fisher information of every unknown (parameters,
    biases, the free nodes), with Morelli and Klein's coloured-residual correction plus the air
    data's noise flown as wind (:func:`_wind_noise_covariance`; ``at``: the model and the nodes
    of the optimum); the parameters' block of the covariance. The information is summed by
    blocks (a node touches only its segment's rows), and the correction carried by the global
    unknowns' columns of ``S M⁻¹`` only: the covariance of the nodes is not wanted."""
    p, nb, K = len(theta), len(bias_names), len(shoot.segments)
    g_n = p + nb
    M = np.zeros((g_n + 6 * K, g_n + 6 * K))
    segments = []
    for k, L in enumerate(lin):
        blocks = _segment_blocks(shoot, L, k, bias, bias_names, sigma)
        nodes = slice(g_n + 6 * k, g_n + 6 * k + 6)
        for _, _, Jg, Jx in blocks:
            M[:g_n, :g_n] += Jg.T @ Jg
            M[nodes, nodes] += Jx.T @ Jx
            M[:g_n, nodes] += Jg.T @ Jx
        M[nodes, :g_n] = M[:g_n, nodes].T
        segments.append((nodes, blocks))
    rp, Jp = _prior_terms(pset, theta)
    if len(rp):
        M[:p, :p] += Jp.T @ Jp
    Minv = np.linalg.pinv(M)
    T_rows: dict[str, list[np.ndarray]] = {name: [] for name in shoot.names}
    residuals: dict[str, list[np.ndarray]] = {name: [] for name in shoot.names}
    predicted: dict[str, list[np.ndarray]] = {name: [] for name in shoot.names}
    for (nodes, blocks), L in zip(segments, lin, strict=True):
        for name, r, Jg, Jx in blocks:
            T_rows[name].append(Jg @ Minv[:g_n, :g_n] + Jx @ Minv[nodes, :g_n])
            residuals[name].append(r)
            predicted[name].append(L.rows[name] + bias.get(name, 0.0))
    groups: dict[bytes, list[tuple[np.ndarray, np.ndarray]]] = {}
    for nm in shoot.names:   # the outputs sampled at the same grid times
        times = np.concatenate([shoot.samples[nm].index[shoot._keep[nm, k]] for k in range(K)])
        groups.setdefault(times.tobytes(), []).append((np.vstack(T_rows[nm]),
                                                       np.concatenate(residuals[nm])))
    cov = _colored_covariance(list(groups.values()), lags=max(1, int(round(1.0 / data.dt_s))))
    in_wind, notes = _wind_noise_covariance(at[0], shoot, theta, at[1], lin, T_rows, sigma)
    if in_wind is not None:
        cov = cov + in_wind
    se, se_white, corr, flagged = _uncertainty(pset.names, theta, Minv, cov)
    pred_all = {nm: np.concatenate(predicted[nm]) for nm in shoot.names}
    meas_all = {nm: np.concatenate([shoot.measured(nm, k) for k in range(K)]) for nm in shoot.names}
    rms = {nm: float(np.sqrt(np.mean((meas_all[nm] - pred_all[nm]) ** 2))) for nm in shoot.names}
    theil = {nm: _theil(meas_all[nm], pred_all[nm]) for nm in shoot.names}
    return Estimate("output error", pset.names, theta, se, se_white, corr, flagged,
                    {n: float(bias[n]) for n in bias_names}, rms, theil, pred_all, dict(sigma),
                    len(history) - 1, history[-1], history, time.perf_counter() - started, notes)


AIR_DATA_DRAWS = 32
"""Draws of the air data's noise by which :func:`_wind_noise_covariance` propagates it."""

AIR_DATA_RESOLUTION = {"airspeed": 1e-3, "alpha": 1e-4}
"""Noise levels (m/s, rad) below which an air-data sensor is taken as exact: below any pitot's
and vane's resolution (exact synthetic data, a simulator's log)."""


NOISE_SHARE = 0.25
"""A white-noise estimate (:func:`_white_noise_sd`) that is less than this share of the lag-1
third difference's mean square is the gust's roughness, not noise: the turbulence is only
approximately a random walk at the sample scale, and what it departs by leaks into the estimate.
Exact sensors in moderate turbulence (tests/test_identify.py's 8 s flight, seeds 1 and 4): shares
0.016 and 0.085 for α (estimates 5.2·10⁻⁴ and 1.3·10⁻³ rad), −0.09 and 0.062 for the airspeed
(0 and 8.8·10⁻³ m/s), beyond :data:`AIR_DATA_RESOLUTION`; with the sensors' noise (0.3°,
0.15 m/s) 0.43–0.48 and 1.03–1.05."""


def air_data_noise(data: Measurements) -> dict[str, float]:
    """Each air-data sensor's white-noise level (airspeed m/s, α rad; 0 for an exact one): the
    map's ``sigma`` when given, else a difference-based estimate (P. Hall, J. W. Kay, D. M.
    Titterington, *Biometrika* 77, 1990) that separates the noise from the turbulence's own
    roughness. The third difference of white noise has variance C(6, 3) σ² = 20 σ² at any lag; a
    gust, rough at the sample scale (Dryden's spectra fall as ω⁻², a random walk's), adds S at
    lag 1 and 2S at lag 2: ``σ² = (2 V₁ − V₂) / 20`` with ``V_m`` the mean square of the lag-m
    third difference. On tests/test_identify.py's turbulent flight (seed 1): 0.156 m/s and 0.26°
    against the sensors' 0.15 m/s and 0.3°; with exact sensors 0 and 0 (the gust's leak, 0.03°,
    is below :data:`NOISE_SHARE` of the roughness; lag 1 alone: 0.03 m/s and 0.24°, the gust
    taken for noise). A level below :data:`AIR_DATA_RESOLUTION` is 0."""
    out = {}
    for name, resolution in AIR_DATA_RESOLUTION.items():
        m = data.outputs.get(name)
        if m is None:
            continue
        sd = m.sigma if m.sigma is not None else _white_noise_sd(m.values)
        out[name] = sd if sd >= resolution else 0.0
    return out


def _white_noise_sd(x: np.ndarray) -> float:
    """The white-noise level of the samples ``x``: ``√((2 V₁ − V₂) / 20)``
    (:func:`air_data_noise`), 0 when that is below :data:`NOISE_SHARE` of ``V₁``."""
    if len(x) <= 6:
        return 0.0
    v1 = float(np.mean(np.diff(x, 3) ** 2))
    v2 = float(np.mean((x[6:] - 3 * x[4:-2] + 3 * x[2:-4] - x[:-6]) ** 2))
    noise = 2.0 * v1 - v2
    return math.sqrt(noise / 20.0) if noise >= NOISE_SHARE * v1 and noise > 0 else 0.0


def _wind_noise_covariance(model: ReplayModel, shoot: _Shooting, theta: np.ndarray,
                           nodes: np.ndarray, lin: list[_Linear], T_rows: dict[str, list[np.ndarray]],
                           sigma: dict[str, float]) -> tuple[np.ndarray | None, list[str]]:
    """The covariance of the global unknowns that the air data's noise causes through the wind
    the replay flies (errors in variables): the measured wind is ``v_ground − v_air``, so the
    airspeed's and the vane's white noise is flown as a gust the aircraft never met, and no
    residual shows it whole (the free nodes absorb its integral over each segment, and the
    airspeed and α outputs, predicted through the same wind, cancel their own noise). Propagated
    by :data:`AIR_DATA_DRAWS` draws of that noise (:func:`air_data_noise`'s levels, a fixed
    seed): each perturbs the measured airspeed and α, remakes the wind, flies every segment from
    the optimum's nodes, and maps the change of the weighted residuals to the unknowns through
    the rows ``T = J M⁻¹`` of the Gauss–Newton step; the covariance is the draws' mean square.
    A draw whose flight diverges is dropped (and said in the returned notes, one line); with
    every draw dropped, or without a measured wind, or when the air data are exact
    (:func:`air_data_noise`'s 0), None: the covariance without the term."""
    data = shoot.data
    noise = {n: sd for n, sd in air_data_noise(data).items() if sd > 0}
    if shoot.wind is None or not noise:
        return None, []
    rng = np.random.default_rng(0)
    width = next(iter(T_rows.values()))[0].shape[1]
    draws = []
    kept = shoot.wind
    try:
        for _ in range(AIR_DATA_DRAWS):
            delta = {n: rng.standard_normal(len(data.outputs[n].values)) * sd
                     for n, sd in noise.items()}
            outputs = dict(data.outputs)
            for n, d in delta.items():
                m = data.outputs[n]
                outputs[n] = Measured(m.index, m.values + d, m.sigma)
            shoot.wind = measured_wind(replace(data, outputs=outputs))
            try:
                draws.append(_wind_noise_draw(model, shoot, theta, nodes, lin, T_rows, sigma,
                                              delta, width))
            except DivergenceError:
                continue
    finally:
        shoot.wind = kept
    dropped = AIR_DATA_DRAWS - len(draws)
    notes = [] if not dropped else [
        f"the air data's noise flown as wind: {dropped} of {AIR_DATA_DRAWS} draws diverged and "
        + ("were dropped" if draws else "the standard errors are without that term")]
    if not draws:
        return None, notes
    D = np.array(draws)
    cov: np.ndarray = D.T @ D / len(draws)
    return cov, notes


def _wind_noise_draw(model: ReplayModel, shoot: _Shooting, theta: np.ndarray, nodes: np.ndarray,
                     lin: list[_Linear], T_rows: dict[str, list[np.ndarray]],
                     sigma: dict[str, float], delta: dict[str, np.ndarray], width: int
                     ) -> np.ndarray:
    """One draw of :func:`_wind_noise_covariance`: the global unknowns' change that the air
    data's noise ``delta`` (by output, on its samples) causes, every segment flown through the
    wind ``shoot.wind`` made of the perturbed air data."""
    built = model.build(theta, shoot.wind)
    draw = np.zeros(width)
    for k, L in enumerate(lin):
        rows, _, _ = shoot._fly(built, k, nodes[k])
        for n in shoot.names:
            dy = delta[n][shoot._keep[n, k]] if n in delta else 0.0
            draw += T_rows[n][k].T @ ((dy - (rows[n] - L.rows[n])) / sigma[n])
    return draw
