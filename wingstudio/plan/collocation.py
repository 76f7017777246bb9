"""Hermite–Simpson direct collocation (as Drake's ``DirectCollocation``) solved by IPOPT.

Decision variables ``w = [x_0 … x_{N−1}, u_0 … u_{N−1}, h]``: the plan state and input at N knots
and one time step (final time ``T = (N−1)·h`` free within the problem's bounds). On interval k,
with the input first-order hold and a servo joint's acceleration ``A_k = (u_{k+1} − u_k)/h``::

    f_k = f(x_k, u_k, A_k),  f_k+1 = f(x_{k+1}, u_{k+1}, A_k)
    x_c = (x_k + x_{k+1})/2 + h/8·(f_k − f_k+1),  u_c = (u_k + u_{k+1})/2
    defect_k = x_{k+1} − x_k − h/6·(f_k + 4 f(x_c, u_c, A_k) + f_k+1) = 0

with ``f`` the simulator's own dynamics (:class:`wingstudio.plan.dynamics.PlanarDynamics`). Each
defect depends on two knots and h, so the constraint Jacobian is block-sparse; its blocks come
from forward differences of ``f`` at the knots and midpoints, chained through ``x_c``. IPOPT (CasADi
``nlpsol``) sees the defects as an external function with that sparse Jacobian and a
limited-memory Hessian. The initial state, the final box, the path and input boxes and the ground
are variable bounds. Cost: ``∫ Σ w_u u² dt`` (trapezoidal) ``+ (x_N − x*)ᵀ diag(w_f) (x_N − x*)``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal, overload

import casadi as ca
import numpy as np

from .dynamics import DynamicsSample, PlanarDynamics
from .problem import Problem, start_problem

__all__ = ["Plan", "PlanError", "Transcription", "solve"]


class PlanError(RuntimeError):
    """The solver found no plan; the message says what was asked and how far off it stayed."""

    last_point: np.ndarray | None = None
    """The decision vector IPOPT stopped at (set by :func:`solve`)."""


class Cancelled(PlanError):
    """The caller's progress callback asked to stop."""


@dataclass
class Plan:
    """A solved trajectory: knots ``t_s`` (N), plan states (N×n_x), inputs (N×n_u), in plan names
    and signs (pitch nose up), with the solver's report."""

    t_s: np.ndarray
    states: np.ndarray
    inputs: np.ndarray
    state_names: list[str]
    input_names: list[str]
    xdot: np.ndarray          # the dynamics at each knot (from its interval): Hermite slopes
    cost: float
    iterations: int
    violation: float          # the largest constraint violation (defects and bounds)
    success: bool
    status: str
    solve_time_s: float
    problem: Problem | None = None

    @property
    def final_time_s(self) -> float:
        return float(self.t_s[-1])

    def _interval(self, t: float) -> tuple[int, float, float]:
        t = min(max(t, 0.0), self.final_time_s)
        h = float(self.t_s[1] - self.t_s[0])
        k = min(int(t / h), len(self.t_s) - 2)
        return k, (t - self.t_s[k]) / h, h

    def state_at(self, t_s: float) -> np.ndarray:
        """The plan state at ``t_s`` by cubic Hermite interpolation of knots and slopes."""
        k, s, h = self._interval(t_s)
        x0, x1 = self.states[k], self.states[k + 1]
        d0, d1 = self.xdot[k] * h, self.xdot[k + 1] * h
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        x: np.ndarray = h00 * x0 + h10 * d0 + h01 * x1 + h11 * d1
        return x

    def input_at(self, t_s: float) -> np.ndarray:
        """The plan input at ``t_s`` (first-order hold)."""
        k, s, _ = self._interval(t_s)
        u: np.ndarray = (1 - s) * self.inputs[k] + s * self.inputs[k + 1]
        return u


class Transcription:
    """The collocation NLP of ``problem`` on ``dynamics`` (see the module docstring)."""

    def __init__(self, dynamics: PlanarDynamics, problem: Problem) -> None:
        self.dyn = dynamics
        self.problem = problem
        self.N = problem.knots
        self.nx, self.nu = dynamics.n_x, dynamics.n_u
        self.n_w = self.N * (self.nx + self.nu) + 1
        self.n_g = (self.N - 1) * self.nx
        self._build_bounds()
        self._build_pattern()
        self._cache: dict[bytes, tuple[np.ndarray, np.ndarray | None,
                                       tuple[DynamicsSample, DynamicsSample]]] = {}

    # --- layout -------------------------------------------------------------------------------

    def unpack(self, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        N, nx, nu = self.N, self.nx, self.nu
        X = w[:N * nx].reshape(N, nx)
        U = w[N * nx:N * (nx + nu)].reshape(N, nu)
        return X, U, float(w[-1])

    def pack(self, X: np.ndarray, U: np.ndarray, h: float) -> np.ndarray:
        return np.concatenate([np.ravel(X), np.ravel(U), [h]])

    def _build_bounds(self) -> None:
        p, dyn, N = self.problem, self.dyn, self.N
        names, inames = dyn.state_names, dyn.input_names
        x_lo = np.full(self.nx, -np.inf)
        x_hi = np.full(self.nx, np.inf)
        for name, (lo, hi) in dyn.joint_bounds().items():
            i = names.index(name)
            x_lo[i], x_hi[i] = lo, hi
        for name, (lo, hi) in p.bounds.items():
            i = p.resolve(names, "bounds", name)
            x_lo[i], x_hi[i] = max(x_lo[i], lo), min(x_hi[i], hi)
            if x_lo[i] > x_hi[i]:
                raise p._err(f"bounds.{name}", f"[{lo:g}, {hi:g}] does not overlap the joint's "
                             f"URDF limits")
        if p.ground_z_m is not None:
            x_lo[1] = max(x_lo[1], p.ground_z_m)
        u_lo, u_hi = dyn.sim.input_limits()
        u_lo = np.concatenate([np.full(dyn.n_a, -np.inf), u_lo[dyn.direct_inputs]])
        u_hi = np.concatenate([np.full(dyn.n_a, np.inf), u_hi[dyn.direct_inputs]])
        for name, vmax in dyn.joint_rate_limits().items():
            if math.isfinite(vmax) and vmax > 0:
                i = inames.index(name)
                u_lo[i], u_hi[i] = -vmax, vmax
        for name, (lo, hi) in p.input_bounds.items():
            i = p.resolve(inames, "inputs.bounds", name)
            u_lo[i], u_hi[i] = max(u_lo[i], lo), min(u_hi[i], hi)
        x0 = np.zeros(self.nx)
        for name, value in p.initial.items():
            x0[p.resolve(names, "initial", name)] = value
        bad = (x0 < x_lo - 1e-12) | (x0 > x_hi + 1e-12)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise p._err(f"initial.{names[i]}", f"{x0[i]:g} is outside its bounds "
                         f"[{x_lo[i]:g}, {x_hi[i]:g}]")
        xf_lo, xf_hi = x_lo.copy(), x_hi.copy()
        for name, (lo, hi) in p.final_bounds.items():
            i = p.resolve(names, "final.bounds", name)
            xf_lo[i], xf_hi[i] = max(xf_lo[i], lo), min(xf_hi[i], hi)
        self.x_target = np.zeros(self.nx)
        for name, value in p.final_target.items():
            self.x_target[p.resolve(names, "final.target", name)] = value
        self.q_final = np.zeros(self.nx)
        for name, value in p.final_weights.items():
            self.q_final[p.resolve(names, "final.weights", name)] = value
        self.r_input = np.zeros(self.nu)
        for name, value in p.input_weights.items():
            self.r_input[p.resolve(inames, "inputs.weights", name)] = value
        t_lo, t_hi = p.final_time_s
        t_lo = t_lo if t_lo > 0 else 1e-3 * t_hi
        X_lo, X_hi = np.tile(x_lo, (N, 1)), np.tile(x_hi, (N, 1))
        X_lo[0] = X_hi[0] = x0
        X_lo[-1], X_hi[-1] = xf_lo, xf_hi
        self.x0, self.x_lo, self.x_hi, self.u_lo, self.u_hi = x0, x_lo, x_hi, u_lo, u_hi
        self.lbw = self.pack(X_lo, np.tile(u_lo, (N, 1)), t_lo / (N - 1))
        self.ubw = self.pack(X_hi, np.tile(u_hi, (N, 1)), t_hi / (N - 1))

    def _build_pattern(self) -> None:
        """The Jacobian's structural nonzeros: defect k against x_k, x_k+1, u_k, u_k+1, h."""
        N, nx, nu = self.N, self.nx, self.nu
        rows, cols = [], []
        for k in range(N - 1):
            r = np.arange(k * nx, (k + 1) * nx)
            c = np.concatenate([np.arange(k * nx, (k + 2) * nx),
                                N * nx + np.arange(k * nu, (k + 2) * nu), [self.n_w - 1]])
            rr, cc = np.meshgrid(r, c, indexing="ij")
            rows.append(rr.ravel())
            cols.append(cc.ravel())
        self._rows, self._cols = np.concatenate(rows), np.concatenate(cols)
        order = np.lexsort((self._rows, self._cols))          # column-major (CCS) order
        self._ccs_pos = np.empty_like(order)
        self._ccs_pos[order] = np.arange(order.size)
        colind = np.searchsorted(self._cols[order], np.arange(self.n_w + 1))
        self.sparsity = ca.Sparsity(self.n_g, self.n_w, colind.tolist(),
                                    self._rows[order].tolist())

    # --- defects and their Jacobian -----------------------------------------------------------

    def servo_accelerations(self, U: np.ndarray, h: float) -> np.ndarray:
        """Each interval's prescribed servo-joint accelerations (N−1 × n_a)."""
        na = self.dyn.n_a
        A: np.ndarray = (U[1:, :na] - U[:-1, :na]) / h
        return A

    @overload
    def defects(self, w: np.ndarray, jacobian: Literal[False] = False) -> np.ndarray: ...
    @overload
    def defects(self, w: np.ndarray, jacobian: Literal[True]) -> tuple[np.ndarray, np.ndarray]: ...
    def defects(self, w: np.ndarray, jacobian: bool = False) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """The (N−1)·n_x defects, and with ``jacobian`` the nonzeros in pattern order.

        The last point's values are kept: CasADi asks for the Jacobian several times an
        iteration (for the constraints and again for the Lagrangian's gradient), and IPOPT asks
        for the Jacobian at the point whose defects its line search accepted: the knots' and
        midpoints' dynamics of those defects start the Jacobian's differences."""
        key = np.asarray(w, float).tobytes()
        cached = self._cache.get(key)
        if cached is None or (jacobian and cached[1] is None):
            cached = self._defects(np.asarray(w, float), jacobian,
                                   None if cached is None else cached[2])
            self._cache = {key: cached}
        g, values, _ = cached
        if jacobian:
            assert values is not None  # computed with the Jacobian above
            return g.copy(), values.copy()
        return g.copy()

    def _defects(self, w: np.ndarray, jacobian: bool,
                 base: tuple[DynamicsSample, DynamicsSample] | None = None
                 ) -> tuple[np.ndarray, np.ndarray | None, tuple[DynamicsSample, DynamicsSample]]:
        """The defects and, with ``jacobian``, the Jacobian's nonzeros (else None), and the
        knots' and midpoints' samples; ``base``: those samples made at ``w`` already."""
        X, U, h = self.unpack(w)
        A = self.servo_accelerations(U, h)
        A_pad = np.vstack([A, A[-1:]])
        knots = self.dyn.sample(X, U, jacobian, None if base is None else base[0])
        fL = knots.f(A_pad)[:-1]                    # f(x_k, u_k, A_k)
        fR = knots.f(np.vstack([A[:1], A]))[1:]     # f(x_k+1, u_k+1, A_k)
        Xc = 0.5 * (X[:-1] + X[1:]) + h / 8 * (fL - fR)
        Uc = 0.5 * (U[:-1] + U[1:])
        mids = self.dyn.sample(Xc, Uc, jacobian, None if base is None else base[1])
        fC = mids.f(A)
        g = X[1:] - X[:-1] - h / 6 * (fL + 4 * fC + fR)
        if not jacobian:
            return g.ravel(), None, (knots, mids)
        return g.ravel(), self._jacobian_values(knots, mids, A, X, U, h, fL, fR, fC), (knots, mids)

    def _jacobian_values(self, knots: DynamicsSample, mids: DynamicsSample, A: np.ndarray,
                         X: np.ndarray, U: np.ndarray, h: float, fL: np.ndarray, fR: np.ndarray,
                         fC: np.ndarray) -> np.ndarray:
        nx, nu, na = self.nx, self.nu, self.dyn.n_a
        eye = np.eye(nx)
        # dA/du_k = −P/h, dA/du_k+1 = +P/h, dA/dh = −A/h (P selects the servo rates)
        P = np.zeros((na, nu))
        P[:, :na] = np.eye(na)
        fz_k = knots.f_z(np.vstack([A, A[-1:]]))[:-1]
        fz_k1 = knots.f_z(np.vstack([A[:1], A]))[1:]
        fz_c = mids.f_z(A)
        blocks = []
        for k in range(self.N - 1):
            SL, SR, SC = knots.S[k], knots.S[k + 1], mids.S[k]
            dA = {"uk": -P / h, "uk1": P / h, "h": -A[k][:, None] / h}
            # d f_L, d f_R with respect to (x_k, x_k+1, u_k, u_k+1, h)
            dfL = [fz_k[k][:, :nx], np.zeros((nx, nx)), fz_k[k][:, nx:] + SL @ dA["uk"],
                   SL @ dA["uk1"], SL @ dA["h"]]
            dfR = [np.zeros((nx, nx)), fz_k1[k][:, :nx], SR @ dA["uk"],
                   fz_k1[k][:, nx:] + SR @ dA["uk1"], SR @ dA["h"]]
            dxc = [0.5 * eye + h / 8 * (dfL[0] - dfR[0]), 0.5 * eye + h / 8 * (dfL[1] - dfR[1]),
                   h / 8 * (dfL[2] - dfR[2]), h / 8 * (dfL[3] - dfR[3]),
                   (fL[k] - fR[k])[:, None] / 8 + h / 8 * (dfL[4] - dfR[4])]
            duc = [np.zeros((nu, nx)), np.zeros((nu, nx)), 0.5 * np.eye(nu), 0.5 * np.eye(nu),
                   np.zeros((nu, 1))]
            dA_list = [np.zeros((na, nx)), np.zeros((na, nx)), dA["uk"], dA["uk1"], dA["h"]]
            Fx, Fu = fz_c[k][:, :nx], fz_c[k][:, nx:]
            dfC = [Fx @ dxc[i] + Fu @ duc[i] + SC @ dA_list[i] for i in range(5)]
            d = [-h / 6 * (dfL[i] + 4 * dfC[i] + dfR[i]) for i in range(5)]
            d[0] = d[0] - eye
            d[1] = d[1] + eye
            d[4] = d[4] - (fL[k] + 4 * fC[k] + fR[k])[:, None] / 6
            blocks.append(np.hstack(d).ravel())
        values = np.empty(self._rows.size)
        values[self._ccs_pos] = np.concatenate(blocks)
        return values

    # --- cost ---------------------------------------------------------------------------------

    def cost_expression(self, w: ca.MX) -> ca.MX:
        N, nx, nu = self.N, self.nx, self.nu
        h = w[-1]
        U = ca.reshape(w[N * nx:N * (nx + nu)], nu, N)
        R = ca.DM(self.r_input)
        L = ca.mtimes(R.T, U**2)                    # 1×N running cost at the knots
        running = h * (ca.sum2(L) - 0.5 * (L[0] + L[N - 1]))
        e = w[(N - 1) * nx:N * nx] - ca.DM(self.x_target)
        return running + ca.dot(ca.DM(self.q_final) * e, e)

    def cost(self, w: np.ndarray) -> float:
        X, U, h = self.unpack(w)
        L = (U**2) @ self.r_input
        e = X[-1] - self.x_target
        return float(h * (L.sum() - 0.5 * (L[0] + L[-1])) + e @ (self.q_final * e))

    def straight_line_guess(self) -> np.ndarray:
        """States interpolated linearly from the initial state to the final target clipped to the
        final box, zero inputs, and the time a straight flight at the initial speed takes."""
        xf = np.clip(self.x_target, self.lbw[(self.N - 1) * self.nx:self.N * self.nx],
                     self.ubw[(self.N - 1) * self.nx:self.N * self.nx])
        s = np.linspace(0.0, 1.0, self.N)[:, None]
        X = (1 - s) * self.x0 + s * xf
        base = self.dyn.n_q
        speed = float(np.hypot(self.x0[base], self.x0[base + 1]))
        dist = float(np.hypot(*(xf[:2] - self.x0[:2])))
        t_lo, t_hi = self.lbw[-1] * (self.N - 1), self.ubw[-1] * (self.N - 1)
        T = min(max(dist / speed if speed > 0 else 0.5 * t_hi, t_lo), t_hi)
        return self.pack(X, np.zeros((self.N, self.nu)), T / (self.N - 1))

    def guess_from(self, plan: Plan) -> np.ndarray:
        """A first guess from another problem's plan of the same aircraft: its states and inputs
        at this problem's knots (the plan's own knots when the counts agree), its final time
        clipped to this problem's bounds."""
        t_lo, t_hi = self.lbw[-1] * (self.N - 1), self.ubw[-1] * (self.N - 1)
        T = min(max(plan.final_time_s, t_lo), t_hi)
        t = np.linspace(0.0, plan.final_time_s, self.N)
        X = np.array([plan.state_at(s) for s in t])
        U = np.array([plan.input_at(s) for s in t])
        return self.pack(X, U, T / (self.N - 1))


class _Defects(ca.Callback):
    """The defects as a CasADi external function with a sparse Jacobian (see :class:`_Jacobian`)."""

    def __init__(self, tr: Transcription) -> None:
        ca.Callback.__init__(self)
        self.tr = tr
        self.construct("defects", {"enable_fd": False})

    def get_n_in(self) -> int:
        return 1

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.tr.n_w, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.tr.n_g, 1)

    def eval(self, arg: Sequence[ca.DM]) -> list[ca.DM]:
        return [ca.DM(self.tr.defects(np.asarray(arg[0]).ravel()))]

    def has_jacobian(self) -> bool:
        return True

    def get_jacobian(self, name: str, inames: Sequence[str], onames: Sequence[str],
                     opts: Mapping[str, Any]) -> _Jacobian:
        self._jac = _Jacobian(name, self.tr, opts)
        return self._jac


class _Jacobian(ca.Callback):
    def __init__(self, name: str, tr: Transcription, opts: Mapping[str, Any]) -> None:
        ca.Callback.__init__(self)
        self.tr = tr
        self.construct(name, {"enable_fd": False})

    def get_n_in(self) -> int:
        return 2

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.tr.n_w if i == 0 else self.tr.n_g, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return self.tr.sparsity

    def eval(self, arg: Sequence[ca.DM]) -> list[ca.DM]:
        _, values = self.tr.defects(np.asarray(arg[0]).ravel(), jacobian=True)
        return [ca.DM(self.tr.sparsity, values)]


class _Progress(ca.Callback):
    """IPOPT's per-iteration hook: reports ``iteration, cost, violation`` and honours cancel."""

    def __init__(self, tr: Transcription, report: Callable[[int, float, float], bool | None]) -> None:
        ca.Callback.__init__(self)
        self.tr = tr
        self.report = report
        self.iteration = 0
        self.cancelled = False
        self.construct("progress", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        n = ca.nlpsol_out(i)
        if n in ("f",):
            return ca.Sparsity.scalar()
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.tr.n_w)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self.tr.n_g)
        return ca.Sparsity(0, 0)

    def eval(self, arg: Sequence[ca.DM]) -> list[int]:
        g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
        f = float(arg[ca.nlpsol_out().index("f")])
        stop = self.report(self.iteration, f, float(np.abs(g).max()) if g.size else 0.0)
        self.iteration += 1
        self.cancelled = bool(stop)
        return [1 if stop else 0]


def solve(dynamics: PlanarDynamics, problem: Problem, guess: np.ndarray | Plan | None = None, *,
          progress: Callable[[int, float, float], bool | None] | None = None,
          max_iter: int = 200, tol: float = 1e-6, print_level: int = 0) -> Plan:
    """Solve ``problem`` on ``dynamics`` from ``guess``: a decision vector, another plan of the
    aircraft (:meth:`Transcription.guess_from`), or by default the plan of the problem's
    ``start_from`` (solved first: a continuation; the plan's iterations and solve time then
    count both solves), else the straight-line guess.

    ``progress(iteration, cost, max|defect|)`` is called every IPOPT iteration; returning True
    stops the solve (:class:`Cancelled`). A failure raises :class:`PlanError` saying what was asked
    and how far from feasible the best point stayed.
    """
    tr = Transcription(dynamics, problem)
    first = None
    if guess is None and problem.start_from is not None:
        earlier = start_problem(problem)
        assert earlier is not None  # start_from is set
        first = solve(dynamics, earlier, progress=progress, max_iter=max_iter, tol=tol,
                      print_level=print_level)
        guess = first
    if guess is None:
        w0 = tr.straight_line_guess()
    elif isinstance(guess, Plan):
        w0 = tr.guess_from(guess)
    else:
        w0 = np.asarray(guess, float)
    wopt, stats, status, elapsed, violation = _ipopt(tr, w0, progress, max_iter, tol, print_level)
    if status == "Maximum_Iterations_Exceeded" and violation <= 1e-6:
        # IPOPT's limited-memory Hessian can stall on a feasible point whose cost no longer
        # moves (measured on the sample glider's perching: cost 328.969 from iteration 40 to 600,
        # never certified); restarted there with a fresh memory it is certified in ~110 more
        again = _ipopt(tr, wopt, progress, max_iter, tol, print_level)
        wopt, status, violation = again[0], again[2], again[4]
        stats = {**again[1], "iter_count": int(stats.get("iter_count", 0))
                 + int(again[1].get("iter_count", 0))}
        elapsed += again[3]
    success = bool(stats.get("success", False)) and violation <= 1e-6
    if not success:
        t_lo, t_hi = problem.final_time_s
        error = PlanError(
            f"{problem.source}: no feasible plan for '{problem.name}' (IPOPT: "
            f"{status.replace('_', ' ').lower()} after {stats.get('iter_count', 0)} iterations): "
            f"the constraints stay violated by {violation:.3g}; with the final time in "
            f"({t_lo:g}, {t_hi:g}] s this aircraft found no way from the initial state into the "
            "final state box. Widen the final time or the final bounds.")
        error.last_point = wopt
        raise error
    plan = _plan(tr, wopt, stats, violation, status, elapsed, problem)
    if first is not None:
        plan.iterations += first.iterations
        plan.solve_time_s += first.solve_time_s
    return plan


def _ipopt(tr: Transcription, w0: np.ndarray,
           progress: Callable[[int, float, float], bool | None] | None, max_iter: int, tol: float,
           print_level: int) -> tuple[np.ndarray, dict[str, Any], str, float, float]:
    """One IPOPT run of ``tr`` from ``w0``: (the last point, IPOPT's stats, its return status,
    seconds, the largest defect or bound violation there). Raises :class:`Cancelled` when
    ``progress`` asked to stop."""
    defects = _Defects(tr)
    w = ca.MX.sym("w", tr.n_w)
    nlp = {"x": w, "f": tr.cost_expression(w), "g": defects(w)}
    opts: dict[str, Any] = {"ipopt.hessian_approximation": "limited-memory",
                  "ipopt.max_iter": max_iter, "ipopt.tol": tol,
                  "ipopt.constr_viol_tol": 1e-8, "ipopt.acceptable_tol": 1e-4,
                  "ipopt.acceptable_iter": 5, "ipopt.acceptable_constr_viol_tol": 1e-8,
                  "ipopt.print_level": print_level, "print_time": False,
                  "ipopt.sb": "yes", "ipopt.limited_memory_max_history": 30}
    hook = None
    if progress is not None:
        hook = _Progress(tr, progress)
        opts["iteration_callback"] = hook
    solver = ca.nlpsol("plan", "ipopt", nlp, opts)
    start = time.perf_counter()
    res = solver(x0=w0, lbx=tr.lbw, ubx=tr.ubw, lbg=0.0, ubg=0.0)
    elapsed = time.perf_counter() - start
    stats = solver.stats()
    status = str(stats.get("return_status", "unknown"))
    wopt = np.asarray(res["x"]).ravel()
    g = tr.defects(wopt)
    violation = float(max(np.abs(g).max(), np.maximum(tr.lbw - wopt, 0).max(),
                          np.maximum(wopt - tr.ubw, 0).max()))
    if hook is not None and hook.cancelled:
        raise Cancelled(f"{tr.problem.source}: solve cancelled after {hook.iteration} iterations")
    return wopt, stats, status, elapsed, violation


def _plan(tr: Transcription, w: np.ndarray, stats: dict[str, Any], violation: float, status: str,
          elapsed: float, problem: Problem) -> Plan:
    X, U, h = tr.unpack(w)
    A = tr.servo_accelerations(U, h)
    knots = tr.dyn.sample(X, U)
    xdot = knots.f(np.vstack([A, A[-1:]]))
    return Plan(t_s=h * np.arange(tr.N), states=X.copy(), inputs=U.copy(),
                state_names=list(tr.dyn.state_names), input_names=list(tr.dyn.input_names),
                xdot=xdot, cost=tr.cost(w), iterations=int(stats.get("iter_count", 0)),
                violation=violation, success=True, status=status, solve_time_s=elapsed,
                problem=problem)
