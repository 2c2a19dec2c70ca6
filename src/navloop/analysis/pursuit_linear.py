"""Linearised leading-point pursuit loop and its terminal error (seed ch. 3, DIGEST §5).

Derivation (docs/terminal-error.md has it in full).  Per axis, the true plant is a double
integrator driven by the commanded acceleration and a disturbance acceleration f,
    r'' = a + f.
The guidance sees the INS estimate r^ = r + dr, v^ = v + dv, where the navigation error
obeys dr'' = da (da: the generalised acceleration error of the inertial system; the INS
starts aligned, dr(0) = dv(0) = 0, so dr = da t^2/2, dv = da t).  The pursuit law
(src/navloop_models/guidance.py) with lead time tau,
    a = 6 (r*(t+tau) - r^)/tau^2 - (4 v^ + 2 v*(t+tau))/tau,
returns the program acceleration a*(t) exactly when r^ = r* and the program is a cubic
(Taylor expansion of r*(t+tau), v*(t+tau)), so for the true error e = r - r*
    e'' + (4/tau) e' + (6/tau^2) e = -(6/tau^2) dr - (4/tau) dv + f,   e(0) = e'(0) = 0,
characteristic polynomial s^2 + 4 s/tau + 6/tau^2, poles (-2 +- i sqrt 2)/tau.
For constant da and f the exact solution is, with x = t/tau and
h(x) = e^(-2x) (cos sqrt2 x + sqrt2 sin sqrt2 x) (the free response from e = 1, e' = 0):
    e(t) = -(da/2) t^2 + (da + f) (tau^2/6) (1 - h(t/tau)).
Its da part is the seed's printed formula term by term; its f part is the seed's
dr^f(t) = f (tau^2/6)(1 - h(t/tau)) for a constant disturbance.

Lead-time rule.  At t = T, e(T) = -da (T^2/2 - G) + f G with G(tau) = (tau^2/6)(1 - h(T/tau)),
which rises monotonically from 0 (tau -> 0) to T^2/2 (tau -> infinity).  If the sign of
f is unknown the worst case is |da| T^2/2 + (|f*| - |da|) G(tau): linear in G, so its
minimum is at an end of the admissible range -- the shape of the seed's rule (fig. 5).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import control
import numpy as np

__all__ = ["closed_form_derivatives", "closed_form_error", "derive_coefficients", "disturbance_gain_m_per_m_s2",
           "formula_check", "formula_corrections", "formula_notes", "free_response", "INPUT_NAMES", "ode_residual",
           "OUTPUT_NAMES", "PRINTED_COEFFICIENTS", "printed_formula_error", "pursuit_loop", "pursuit_poles",
           "recommend_lead_time", "SQRT2", "STATE_NAMES", "terminal_error_clamped_m", "terminal_error_m",
           "worst_case_terminal_error_m"]

SQRT2 = math.sqrt(2.0)

#: states of `pursuit_loop`, in order
STATE_NAMES = ("error_m", "error_rate_m_s", "nav_error_m", "nav_rate_error_m_s")
#: inputs of `pursuit_loop`, in order
INPUT_NAMES = ("delta_a_m_s2", "disturbance_m_s2")
#: outputs of `pursuit_loop`, in order
OUTPUT_NAMES = ("terminal_error_m", "nav_error_m", "estimated_error_m", "accel_correction_m_s2")


def _check_tau(tau_s) -> np.ndarray:
    tau = np.asarray(tau_s, dtype=float)
    if not np.all(np.isfinite(tau)) or np.any(tau <= 0.0):
        raise ValueError(f"lead time tau must be finite and > 0 s, got {tau_s!r}")
    return tau


# ----------------------------------------------------------------------------- the model
def pursuit_loop(tau_s: float) -> control.StateSpace:
    """The linearised pursuit loop with lead time `tau_s` as a python-control state space.

    States (`STATE_NAMES`), per axis, SI:
        error_m             e  = r - r*, true position error relative to the program
        error_rate_m_s      e' = v - v*
        nav_error_m         dr = r^ - r, INS position error (estimate minus truth)
        nav_rate_error_m_s  dv = v^ - v, INS velocity error
    Inputs (`INPUT_NAMES`): da, the INS generalised acceleration error (dv' = da), m/s^2;
    f, the disturbance acceleration on the true plant, m/s^2.
    Outputs (`OUTPUT_NAMES`): e (the terminal error when read at t = T); dr; the error
    the guidance sees, e + dr; and the pursuit correction a - a* = -6(e+dr)/tau^2 - 4(e'+dv)/tau.

    Eigenvalues: (-2 +- i sqrt2)/tau (the pursuit loop) and a double 0 (the INS error
    integrator, which no feedback on the estimate can see).

    Parameters
    ----------
    tau_s : float
        Lead time tau, s (> 0).

    Returns
    -------
    control.StateSpace
        Four states, two inputs, four outputs, named as above.
    """
    tau = float(_check_tau(tau_s))
    k_p, k_d = 6.0 / tau**2, 4.0 / tau
    A = np.array([
        [0.0, 1.0, 0.0, 0.0],
        [-k_p, -k_d, -k_p, -k_d],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, 0.0],
    ])
    B = np.array([[0.0, 0.0], [0.0, 1.0], [0.0, 0.0], [1.0, 0.0]])
    C = np.array([
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [1.0, 0.0, 1.0, 0.0],
        [-k_p, -k_d, -k_p, -k_d],
    ])
    D = np.zeros((4, 2))
    return control.ss(A, B, C, D, states=list(STATE_NAMES), inputs=list(INPUT_NAMES),
                      outputs=list(OUTPUT_NAMES),
                      name="pursuit_tau_" + f"{tau:g}".replace(".", "p") + "s")  # '.' not allowed


def pursuit_poles(tau_s: float) -> np.ndarray:
    """Roots of s^2 + 4 s/tau + 6/tau^2, i.e. (-2 +- i sqrt2)/tau, sorted by imaginary part.

    Parameters
    ----------
    tau_s : float
        Lead time tau, s (> 0).

    Returns
    -------
    numpy.ndarray
        The two complex poles, 1/s.
    """
    tau = float(_check_tau(tau_s))
    return np.sort_complex(np.roots([1.0, 4.0 / tau, 6.0 / tau**2]))


# ------------------------------------------------------------------------ the closed form
def free_response(x) -> np.ndarray:
    """h(x) = e^(-2x)(cos sqrt2 x + sqrt2 sin sqrt2 x): loop response from e=1, e'=0, x = t/tau.

    Parameters
    ----------
    x : float or array_like
        Dimensionless time t/tau.

    Returns
    -------
    numpy.ndarray
        h(x), dimensionless (h(0) = 1).
    """
    x = np.asarray(x, dtype=float)
    return np.exp(-2.0 * x) * (np.cos(SQRT2 * x) + SQRT2 * np.sin(SQRT2 * x))


def disturbance_gain_m_per_m_s2(t_s, tau_s) -> np.ndarray:
    """G(t, tau) = (tau^2/6)(1 - h(t/tau)): the error per unit constant acceleration input.

    The f part of the error is f G; the da part is -da (t^2/2 - G).

    Parameters
    ----------
    t_s : float or array_like
        Time t, s.
    tau_s : float or array_like
        Lead time tau, s (> 0); broadcast against `t_s`.

    Returns
    -------
    numpy.ndarray
        G, m per m/s^2.

    Raises
    ------
    ValueError
        A lead time that is not finite and positive.
    """
    tau = _check_tau(tau_s)
    return tau**2 / 6.0 * (1.0 - free_response(np.asarray(t_s, dtype=float) / tau))


def closed_form_error(t_s, tau_s: float, delta_a: float, f: float = 0.0) -> np.ndarray:
    """True position error e(t) of the linear loop for constant da and f (the derived formula).

        e(t) = -(da/2) t^2 + (da + f)(tau^2/6)(1 - h(t/tau))
             = -(da/2) t^2 + (da/6) tau^2
               - e^(-2t/tau)(da/3) tau^2 (1/2 cos(sqrt2 t/tau) + (1/sqrt2) sin(sqrt2 t/tau))
               + dr^f(t),   dr^f(t) = f (tau^2/6)(1 - h(t/tau)).
    t_s in s (scalar or array), tau_s in s, delta_a and f in m/s^2; returns metres.

    Parameters
    ----------
    t_s : float or array_like
        Time since the start of the loop, s.
    tau_s : float
        Lead time tau, s (> 0).
    delta_a : float
        INS generalised acceleration error da, m/s^2.
    f : float
        Disturbance acceleration on the true plant, m/s^2.

    Returns
    -------
    numpy.ndarray
        e(t), m, shaped like `t_s`.
    """
    t = np.asarray(t_s, dtype=float)
    return -0.5 * delta_a * t**2 + (delta_a + f) * disturbance_gain_m_per_m_s2(t, tau_s)


def closed_form_derivatives(t_s, tau_s: float, delta_a: float, f: float = 0.0):
    """(e, e', e'') of `closed_form_error`, analytically.

    With h'(x) = -3 sqrt2 e^(-2x) sin sqrt2 x and h''(x) = 6 e^(-2x)(sqrt2 sin sqrt2 x - cos sqrt2 x):
        e'  = -da t + (da + f)(tau/sqrt2) e^(-2x) sin sqrt2 x
        e'' = -da   + (da + f) e^(-2x)(cos sqrt2 x - sqrt2 sin sqrt2 x).

    Parameters
    ----------
    t_s : float or array_like
        Time, s.
    tau_s : float
        Lead time tau, s.
    delta_a : float
        INS generalised acceleration error da, m/s^2.
    f : float
        Disturbance acceleration, m/s^2.

    Returns
    -------
    tuple of numpy.ndarray
        (e in m, e' in m/s, e'' in m/s^2), each shaped like `t_s`.
    """
    t = np.asarray(t_s, dtype=float)
    tau = float(_check_tau(tau_s))
    x = t / tau
    decay, c, s = np.exp(-2.0 * x), np.cos(SQRT2 * x), np.sin(SQRT2 * x)
    e = closed_form_error(t, tau, delta_a, f)
    e_dot = -delta_a * t + (delta_a + f) * tau / SQRT2 * decay * s
    e_ddot = -delta_a + (delta_a + f) * decay * (c - SQRT2 * s)
    return e, e_dot, e_ddot


def ode_residual(t_s, tau_s: float, delta_a: float, f: float = 0.0) -> np.ndarray:
    """e'' + 4e'/tau + 6e/tau^2 - (-(6/tau^2) da t^2/2 - (4/tau) da t + f) for the closed form (0 if exact).

    Parameters
    ----------
    t_s : float or array_like
        Time, s.
    tau_s : float
        Lead time tau, s.
    delta_a : float
        INS generalised acceleration error da, m/s^2.
    f : float
        Disturbance acceleration, m/s^2.

    Returns
    -------
    numpy.ndarray
        The residual, m/s^2 (rounding only when the closed form solves the ODE).
    """
    t = np.asarray(t_s, dtype=float)
    tau = float(_check_tau(tau_s))
    e, e_dot, e_ddot = closed_form_derivatives(t, tau, delta_a, f)
    forcing = -6.0 / tau**2 * (0.5 * delta_a * t**2) - 4.0 / tau * (delta_a * t) + f
    return e_ddot + 4.0 / tau * e_dot + 6.0 / tau**2 * e - forcing


def printed_formula_error(t_s, tau_s: float, delta_a: float, disturbance_error_m=0.0) -> np.ndarray:
    """The seed's formula exactly as printed (DIGEST §5):

        dr(t) = -(da/2) t^2 + (da/6) tau^2
                - e^(-2t/tau) (da/3) tau^2 (1/2 cos(sqrt2 t/tau) + (1/sqrt2) sin(sqrt2 t/tau))
                + dr^f(t)
    `disturbance_error_m` is dr^f(t), added as given (scalar or an array like t_s).

    Parameters
    ----------
    t_s : float or array_like
        Time, s.
    tau_s : float
        Lead time tau, s.
    delta_a : float
        INS generalised acceleration error da, m/s^2.
    disturbance_error_m : float or array_like
        dr^f(t), m.

    Returns
    -------
    numpy.ndarray
        dr(t) as printed, m.
    """
    t = np.asarray(t_s, dtype=float)
    tau = float(_check_tau(tau_s))
    w = SQRT2 * t / tau
    return (-(delta_a / 2.0) * t**2 + (delta_a / 6.0) * tau**2
            - np.exp(-2.0 * t / tau) * (delta_a / 3.0) * tau**2
            * (0.5 * np.cos(w) + (1.0 / SQRT2) * np.sin(w))
            + np.asarray(disturbance_error_m, dtype=float))


# -------------------------------------------------------------- derivation and corrections
def derive_coefficients() -> dict[str, float]:
    """Solve the loop ODE for a constant da by undetermined coefficients, independently of the seed.

    In x = t/tau and e = da tau^2 eps(x):  eps'' + 4 eps' + 6 eps = -3 x^2 - 4 x,
    eps(0) = eps'(0) = 0.  Particular part A x^2 + B x + C; free part
    e^(sigma x)(K_c cos omega x + K_s sin omega x) from the roots sigma +- i omega of s^2 + 4s + 6.
    Returns the dimensionless coefficients (of da t^2, da tau t, da tau^2, and the decay rate
    -sigma and frequency omega in units of 1/tau).

    Returns
    -------
    dict of str to float
        quadratic, linear, constant, decay_rate, frequency, cosine, sine.
    """
    # (2A) + 4(2A x + B) + 6(A x^2 + B x + C) = -3x^2 - 4x, matched power by power
    M = np.array([[6.0, 0.0, 0.0], [8.0, 6.0, 0.0], [2.0, 4.0, 6.0]])
    A, B, C = np.linalg.solve(M, np.array([-3.0, -4.0, 0.0]))
    root = np.roots([1.0, 4.0, 6.0])
    sigma, omega = float(root[0].real), float(abs(root[0].imag))
    # eps(0) = C + K_c = 0;  eps'(0) = B + sigma K_c + omega K_s = 0
    K_c = -C
    K_s = -(B + sigma * K_c) / omega
    return {"quadratic": float(A), "linear": float(B), "constant": float(C),
            "decay_rate": -sigma, "frequency": omega, "cosine": float(K_c), "sine": float(K_s)}


#: the printed formula's coefficients, in the units of `derive_coefficients`
PRINTED_COEFFICIENTS = {
    "quadratic": (-0.5, "-(da/2) t^2"),
    "linear": (0.0, "(no term in t)"),
    "constant": (1.0 / 6.0, "+(da/6) tau^2"),
    "decay_rate": (2.0, "e^(-2t/tau)"),
    "frequency": (SQRT2, "cos, sin of sqrt2 t/tau"),
    "cosine": (-(1.0 / 3.0) * 0.5, "-(da/3) tau^2 * 1/2 cos(sqrt2 t/tau) e^(-2t/tau)"),
    "sine": (-(1.0 / 3.0) / SQRT2, "-(da/3) tau^2 * (1/sqrt2) sin(sqrt2 t/tau) e^(-2t/tau)"),
}

_WHY = {
    "quadratic": "the t^2 term must cancel the INS drift forcing -(6/tau^2) da t^2/2",
    "linear": "the t term must balance -(4/tau) da t against 8A/tau",
    "constant": "steady lag of the estimated error, 6C/tau^2 = -2A",
    "decay_rate": "real part of the roots of s^2 + 4 s/tau + 6/tau^2",
    "frequency": "imaginary part of the roots of s^2 + 4 s/tau + 6/tau^2",
    "cosine": "e(0) = 0",
    "sine": "e'(0) = 0",
}


def formula_corrections(tolerance: float = 1e-12) -> list[dict]:
    """Each term of the printed formula that differs from `derive_coefficients`.

    Returns a list of {term, printed, corrected, why}; empty when every term checks out
    (which is what the derivation finds: see `formula_notes` for what the formula leaves implicit).

    Parameters
    ----------
    tolerance : float
        Largest difference of a coefficient from the derived one that counts as agreement.

    Returns
    -------
    list of dict
        As above.
    """
    derived = derive_coefficients()
    out = []
    for term, (printed_value, printed_text) in PRINTED_COEFFICIENTS.items():
        if abs(printed_value - derived[term]) > tolerance:
            out.append({"term": term, "printed": f"{printed_text} (coefficient {printed_value:.12g})",
                        "corrected": f"coefficient {derived[term]:.12g}", "why": _WHY[term]})
    return out


def formula_notes() -> list[dict]:
    """What the printed formula assumes without saying; not errors, but they decide its use.

    Returns
    -------
    list of dict
        {topic, note} per assumption.
    """
    return [
        {"topic": "sign convention",
         "note": "the signs hold for r^ = r + dr with dr'' = +da (INS estimate minus truth); "
                 "with the opposite convention the whole da part changes sign."},
        {"topic": "initial conditions",
         "note": "e(0) = e'(0) = 0 and an INS aligned at t = 0 (dr = da t^2/2); the formula "
                 "satisfies both (checked) and the ODE e'' + 4e'/tau + 6e/tau^2 = "
                 "-(6/tau^2) dr - (4/tau) dv + f."},
        {"topic": "disturbance term",
         "note": "for a constant disturbance acceleration f the printed dr^f(t) is "
                 "f (tau^2/6)(1 - e^(-2t/tau)(cos(sqrt2 t/tau) + sqrt2 sin(sqrt2 t/tau))): "
                 "the same loop response as the da offset, so e(T) = -da T^2/2 + (da + f) G(tau)."},
        {"topic": "what feedback can do",
         "note": "the -(da/2) t^2 drift is the INS error itself: a loop closed on the estimate "
                 "cannot remove it, only offset it by (da/6) tau^2 (the estimated error's steady lag)."},
        {"topic": "end of the maneuver",
         "note": "the formula holds for a fixed lead time up to t = T; navloop's guidance clamps "
                 "the leading point to the terminal point (horizon T - t, floored at the minimum "
                 "horizon), which `terminal_error_clamped_m` models and which removes most of the "
                 "tau dependence of e(T)."},
    ]


# --------------------------------------------------------------------------- the check
def formula_check(taus: Sequence[float] = (2.0, 5.0, 20.0, 60.0),
                  delta_as: Sequence[float] = (1e-3, -2.5e-4, 0.37),
                  n_points: int = 2001,
                  f_ratios: Sequence[float] = (0.0, 0.5, -2.0)) -> dict:
    """python-control's response of `pursuit_loop` against `closed_form_error` over t in [0, 10 tau].

    For each tau, da and f = ratio * da (constant inputs), `control.forced_response` on a
    uniform grid of `n_points`: for a continuous LTI it propagates with exp(A dt) and inputs
    linearly interpolated between samples, which is exact for constant inputs, so the grid
    only chooses where the two are compared.  Errors are relative to max |e| over the window.
    Returns {max_rel_error, max_abs_error, cases (the count), printed_max_rel_error (the
    printed formula with dr^f = f G against the same responses), details (per case)}.

    Parameters
    ----------
    taus : sequence of float
        Lead times, s.
    delta_as : sequence of float
        INS acceleration errors da, m/s^2.
    n_points : int
        Samples of each response (>= 2).
    f_ratios : sequence of float
        Disturbances f as multiples of da.

    Returns
    -------
    dict
        As above.

    Raises
    ------
    ValueError
        `n_points` < 2.
    """
    if n_points < 2:
        raise ValueError(f"n_points must be >= 2, got {n_points}")
    details = []
    for tau in taus:
        system = pursuit_loop(tau)
        t = np.linspace(0.0, 10.0 * tau, n_points)
        for delta_a in delta_as:
            for ratio in f_ratios:
                f = ratio * delta_a
                u = np.vstack([np.full(n_points, delta_a), np.full(n_points, f)])
                simulated = control.forced_response(system, t, u).outputs[0]
                exact = closed_form_error(t, tau, delta_a, f)
                printed = printed_formula_error(t, tau, delta_a, f * disturbance_gain_m_per_m_s2(t, tau))
                scale = float(np.max(np.abs(exact)))
                abs_err = float(np.max(np.abs(simulated - exact)))
                details.append({"tau_s": float(tau), "delta_a_m_s2": float(delta_a), "f_m_s2": float(f),
                                "max_abs_error_m": abs_err, "max_rel_error": abs_err / scale,
                                "printed_max_rel_error": float(np.max(np.abs(simulated - printed))) / scale,
                                "max_abs_terminal_error_m": scale})
    return {"max_rel_error": max(d["max_rel_error"] for d in details),
            "max_abs_error": max(d["max_abs_error_m"] for d in details),
            "cases": len(details),
            "printed_max_rel_error": max(d["printed_max_rel_error"] for d in details),
            "details": details}


# -------------------------------------------------------------- terminal error versus tau
def terminal_error_m(tau_s, duration_s: float, delta_a: float, f: float = 0.0) -> np.ndarray:
    """Signed e(T) of the fixed-lead-time loop, vectorised over tau (m).

    Parameters
    ----------
    tau_s : float or array_like
        Lead time(s) tau, s (> 0).
    duration_s : float
        Time T of the terminal error, s.
    delta_a : float
        INS generalised acceleration error da, m/s^2.
    f : float
        Disturbance acceleration, m/s^2.

    Returns
    -------
    numpy.ndarray
        e(T), m, shaped like `tau_s`.
    """
    return closed_form_error(duration_s, _check_tau(tau_s), delta_a, f)


def worst_case_terminal_error_m(tau_s, duration_s: float, delta_a: float, f_star: float) -> np.ndarray:
    """max over the sign of f (|f| = |f*|) of |e(T)|: |da| (T^2/2 - G) + |f*| G (m).

    Uses T^2/2 - G >= 0, which holds because (1 - h(x))/(3 x^2) < 1 for x > 0.

    Parameters
    ----------
    tau_s : float or array_like
        Lead time(s) tau, s (> 0).
    duration_s : float
        Time T of the terminal error, s.
    delta_a : float
        INS generalised acceleration error da, m/s^2.
    f_star : float
        Magnitude of the disturbance acceleration, m/s^2 (its sign is ignored).

    Returns
    -------
    numpy.ndarray
        max |e(T)|, m, shaped like `tau_s`.
    """
    tau = _check_tau(tau_s)
    G = disturbance_gain_m_per_m_s2(duration_s, tau)
    return abs(delta_a) * (0.5 * duration_s**2 - G) + abs(f_star) * G


def terminal_error_clamped_m(tau_s: float, duration_s: float, delta_a: float, f: float = 0.0,
                             min_horizon_s: float = 2.0) -> float:
    """Signed e(T) when the horizon is clamped as in navloop's PursuitGuidance (m).

    The horizon is tau_h(t) = max(min(tau, T - t), min_horizon_s): a fixed tau until T - tau
    (closed form), then the leading point is the terminal point (horizon T - t, a
    time-varying loop), and for the last `min_horizon_s` a fixed short horizon.  The error
    obeys the same ODE with tau replaced by tau_h(t); integrated with scipy (rtol 1e-10).
    The program's straight extension past T is taken as feed-forward-exact (an approximation
    for the last min_horizon_s).

    Parameters
    ----------
    tau_s : float
        Lead time tau, s (> 0).
    duration_s : float
        Time T of the terminal error, s.
    delta_a : float
        INS generalised acceleration error da, m/s^2.
    f : float
        Disturbance acceleration, m/s^2, with its sign.
    min_horizon_s : float
        The guidance's smallest horizon, s (> 0).

    Returns
    -------
    float
        e(T), m.

    Raises
    ------
    ValueError
        `min_horizon_s` <= 0, or a lead time that is not finite and positive.
    """
    from scipy.integrate import solve_ivp

    tau = float(_check_tau(tau_s))
    T = float(duration_s)
    h_min = float(min_horizon_s)
    if h_min <= 0.0:
        raise ValueError(f"min_horizon_s must be > 0, got {min_horizon_s!r}")
    t_switch = max(T - tau, 0.0)
    e0, e_dot0, _ = closed_form_derivatives(t_switch, tau, delta_a, f)

    def rhs(t, y):
        horizon = max(min(tau, T - t), h_min)
        k_p, k_d = 6.0 / horizon**2, 4.0 / horizon
        dr, dv = 0.5 * delta_a * t**2, delta_a * t
        return [y[1], -k_p * (y[0] + dr) - k_d * (y[1] + dv) + f]

    y = [float(e0), float(e_dot0)]
    knots = sorted({t_switch, max(T - h_min, t_switch), T})
    for a, b in zip(knots[:-1], knots[1:]):
        if b > a:
            y = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=1e-10, atol=1e-12).y[:, -1]
    return float(y[0])


def _minimise_on_grid(objective, tau_min: float, tau_max: float, n_grid: int) -> tuple[float, float]:
    """Global minimum of objective(tau) on [tau_min, tau_max]: log grid, then bounded refinement."""
    from scipy.optimize import minimize_scalar

    grid = np.geomspace(tau_min, tau_max, n_grid)
    values = np.array([float(objective(tau)) for tau in grid])
    i = int(np.argmin(values))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, n_grid - 1)]
    best_tau, best = float(grid[i]), float(values[i])
    if hi > lo:
        res = minimize_scalar(lambda tau: float(objective(tau)), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-9 * hi})
        if res.success and res.fun < best:
            best_tau, best = float(res.x), float(res.fun)
    return best_tau, best


def recommend_lead_time(delta_a: float, f_star: float, T: float,
                        tau_range: tuple[float, float] = (2.0, 60.0), *, n_grid: int = 401) -> dict:
    """The seed's lead-time rule (fig. 5) beside the linear model's optimum over `tau_range`.

    delta_a: INS generalised acceleration error, m/s^2.  f_star: disturbance acceleration on
    the true plant, m/s^2, along the same axis; the rule compares the magnitudes |f*| and
    |da| (both accelerations), the signed optimum also uses its sign (same sign as da means
    the disturbance pushes the aircraft the way the INS drift pretends it goes).  T: time
    of the terminal error, s.

    Rule as the seed prints it: "if f* < da take tau as small as possible; if da dominates,
    the error is least for large tau" -- the two clauses name the same case, so taken
    literally it is `seed_rule_as_printed` (f* < da -> smallest tau, otherwise largest).
    The reading consistent with the second clause and with the model is `seed_rule`:
    no disturbance or da dominates -> the largest tau; f* dominates -> the smallest.
    Optima: `worst_case_optimum` minimises |da|(T^2/2 - G) + |f*| G (sign of f unknown,
    the rule's setting); `signed_optimum` minimises |e(T)| for f = f_star with its sign.

    Parameters
    ----------
    delta_a : float
        INS generalised acceleration error da, m/s^2.
    f_star : float
        Disturbance acceleration f*, m/s^2.
    T : float
        Time of the terminal error, s.
    tau_range : (float, float)
        Admissible lead times (min, max), s.
    n_grid : int
        Points of the logarithmic grid searched before refining.

    Returns
    -------
    dict
        delta_a_m_s2, f_star_m_s2, duration_s, tau_range_s, regime, seed_rule,
        seed_rule_as_printed, worst_case_optimum, signed_optimum (each {lead_time_s,
        terminal_error_m}), whether the rules agree with the worst-case optimum, and
        terminal_error_range_m (worst case at the two ends of `tau_range`).

    Raises
    ------
    ValueError
        A bad `tau_range`, a `T` that is not finite and positive, or non-finite accelerations.
    """
    tau_min, tau_max = (float(v) for v in tau_range)
    if not (math.isfinite(tau_min) and math.isfinite(tau_max)) or tau_min <= 0.0 or tau_max <= tau_min:
        raise ValueError(f"tau_range must satisfy 0 < min < max, got {tau_range!r}")
    if not math.isfinite(T) or T <= 0.0:
        raise ValueError(f"T must be finite and > 0 s, got {T!r}")
    if not (math.isfinite(delta_a) and math.isfinite(f_star)):
        raise ValueError("delta_a and f_star must be finite")
    da, fs = abs(delta_a), abs(f_star)
    if fs == 0.0:
        regime = "no_disturbance"
    elif fs < da:
        regime = "navigation_dominates"
    elif fs > da:
        regime = "disturbance_dominates"
    else:
        regime = "balanced"
    rule_tau = {"no_disturbance": tau_max, "navigation_dominates": tau_max,
                "disturbance_dominates": tau_min, "balanced": None}[regime]
    # the printed clauses speak of a disturbance; with none the seed's first sentence applies
    printed_tau = tau_max if fs == 0.0 else (tau_min if fs < da else tau_max)

    def worst(tau):
        return float(worst_case_terminal_error_m(tau, T, delta_a, f_star))

    def signed(tau):
        return abs(float(terminal_error_m(tau, T, delta_a, f_star)))

    wc_tau, wc_err = _minimise_on_grid(worst, tau_min, tau_max, n_grid)
    s_tau, s_err = _minimise_on_grid(signed, tau_min, tau_max, n_grid)
    span = tau_max - tau_min
    at_end = (lambda tau, end: abs(tau - end) <= 1e-6 * span)
    return {
        "delta_a_m_s2": float(delta_a), "f_star_m_s2": float(f_star), "duration_s": float(T),
        "tau_range_s": [tau_min, tau_max], "regime": regime,
        "seed_rule": {"lead_time_s": rule_tau,
                      "terminal_error_m": None if rule_tau is None else worst(rule_tau),
                      "reading": "no disturbance or |da| > |f*|: largest tau; |f*| > |da|: smallest tau; "
                                 "equal: any tau (the worst-case error does not depend on tau)"},
        "seed_rule_as_printed": {"lead_time_s": printed_tau, "terminal_error_m": worst(printed_tau),
                                 "reading": "f* < da: smallest tau, otherwise largest (the printed "
                                            "first clause; it contradicts the second)"},
        "worst_case_optimum": {"lead_time_s": wc_tau, "terminal_error_m": wc_err},
        "signed_optimum": {"lead_time_s": s_tau, "terminal_error_m": s_err},
        "rule_agrees_with_worst_case_optimum": (True if rule_tau is None
                                                else bool(at_end(wc_tau, rule_tau))),
        "printed_rule_agrees_with_worst_case_optimum": bool(at_end(wc_tau, printed_tau)) or regime == "balanced",
        "terminal_error_range_m": [worst(tau_min), worst(tau_max)],
    }
