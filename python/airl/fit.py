"""Fitting the models' speed law to logged driving (a car of your own, a foreign simulator).

The longitudinal law (``VehicleParams.longitudinal_force``: drive or brake from the
throttle, minus drag and rolling resistance) is linear in its four parameters once the
throttle and the speed are known. So least squares on logged (v_x, throttle, dv_x/dt)
gives them directly; ``fit_speed_law`` returns a ``VehicleParams`` with the fitted values and
the residual, and refuses data that cannot determine a parameter (no braking, no speed).
The fit is bounded least squares (scipy's ``lsq_linear``): each parameter within ``bounds``,
by default the physical ranges ``VehicleParams`` accepts, so a real log whose unbounded fit
would give a negative drag gets the nearest law that a car can have, and the result says
which parameters ended at a bound.
"""

from __future__ import annotations

from typing import Any

import numpy as np

FITTED = ("max_drive_force", "max_brake_force", "drag", "rolling_resistance")
#: The default bounds of the fit: the ranges ``VehicleParams`` accepts (rust/dynamics/params.rs).
BOUNDS = {"max_drive_force": (0.0, 1e6), "max_brake_force": (0.0, 1e6), "drag": (0.0, 1e3), "rolling_resistance": (0.0, 1.0)}


def speed_law_terms(v_x: np.ndarray, throttle: np.ndarray, params: Any) -> np.ndarray:
    """The regressors (N, 4) whose weights are ``FITTED``: the law's force is their weighted
    sum. Each is the Rust law itself with that parameter 1 and the other three 0, so the
    smooth sign and g live in one place (``rust/dynamics/params.rs``)."""
    import airl

    cols = []
    for name in FITTED:
        unit = airl.VehicleParams(**{**params.to_dict(), **{n: float(n == name) for n in FITTED}})
        cols.append([unit.longitudinal_force(float(u), float(v)) for u, v in zip(throttle, v_x)])
    return np.array(cols, np.float64).T


def fit_speed_law(v_x: Any, throttle: Any, accel: Any = None, dt: float | None = None, params: Any = None,
                  bounds: dict[str, tuple[float, float]] | None = None) -> tuple[Any, dict]:
    """Fits ``FITTED`` of ``params`` (default ``VehicleParams()``; its mass is kept) to logged
    forward speeds ``v_x`` (m/s) and throttles in [-1, 1], with the measured forward
    acceleration ``accel`` (m/s^2), or from ``v_x`` by finite differences when ``dt`` (s) is
    given instead. ``bounds`` maps a fitted parameter to its (low, high) (default ``BOUNDS``;
    those not given keep theirs). Returns the new params and ``{"rms": ..., "samples": ...,
    "at_bound": [...]}``: the rms of the acceleration residual and the parameters the bounds
    held. A ValueError names what the data cannot determine, or a bad bound."""
    import airl

    params = params or airl.VehicleParams()
    v, u = np.asarray(v_x, np.float64).ravel(), np.asarray(throttle, np.float64).ravel()
    if accel is None:
        if dt is None or not dt > 0:
            raise ValueError("accel or dt: give the measured acceleration, or the sample period dt > 0 to difference v_x")
        a = np.diff(v) / dt
        v, u = 0.5 * (v[1:] + v[:-1]), u[:-1]  # the throttle held over each interval
    else:
        a = np.asarray(accel, np.float64).ravel()
    if not (len(v) == len(u) == len(a)) or len(v) < 8:
        raise ValueError(f"v_x, throttle, accel: expected equal lengths of at least 8 samples, got {len(v)}, {len(u)}, {len(a)}")
    if not (np.isfinite(v).all() and np.isfinite(u).all() and np.isfinite(a).all()):
        raise ValueError("v_x, throttle, accel: expected finite numbers")
    if np.abs(u).max() > 1.0:
        raise ValueError("throttle: expected values in [-1, 1]")
    X = speed_law_terms(v, u, params) / params.mass
    for j, name in enumerate(FITTED):
        if np.abs(X[:, j]).max() < 1e-6:
            need = {"max_drive_force": "some throttle > 0", "max_brake_force": "some braking (throttle < 0) while moving",
                    "drag": "some speed", "rolling_resistance": "some speed"}[name]
            raise ValueError(f"{name}: the data cannot determine it; it needs {need}")
    lo, hi = _bounds(bounds)
    from scipy.optimize import lsq_linear

    w = lsq_linear(X, a, bounds=(lo, hi), method="bvls").x
    at_bound = [n for n, x, l, h in zip(FITTED, w, lo, hi) if np.isclose(x, l, rtol=0, atol=1e-9) or np.isclose(x, h, rtol=1e-9)]
    fitted = airl.VehicleParams(**{**params.to_dict(), **{n: float(x) for n, x in zip(FITTED, w)}})
    return fitted, {"rms": float(np.sqrt(np.mean((X @ w - a) ** 2))), "samples": int(len(a)), "at_bound": at_bound}


def _bounds(bounds: Any) -> tuple[np.ndarray, np.ndarray]:
    """``BOUNDS`` with ``bounds`` over it, checked, as two arrays in ``FITTED``'s order."""
    if bounds is None:
        bounds = {}
    if not isinstance(bounds, dict):
        raise TypeError(f"bounds: expected a dict of parameter -> (low, high), got {type(bounds).__name__}")
    unknown = sorted(set(bounds) - set(FITTED))
    if unknown:
        raise ValueError(f"bounds: {unknown[0]!r} is not fitted; the fitted parameters are {', '.join(FITTED)}")
    merged = {**BOUNDS, **bounds}
    lo, hi = [], []
    for name in FITTED:
        try:
            low, high = (float(x) for x in merged[name])
        except (TypeError, ValueError):
            raise ValueError(f"bounds[{name!r}]: expected (low, high) numbers, got {merged[name]!r}") from None
        dlo, dhi = BOUNDS[name]
        if not (dlo <= low < high <= dhi):
            raise ValueError(f"bounds[{name!r}]: expected {dlo:g} <= low < high <= {dhi:g} (the range VehicleParams takes), got {merged[name]!r}")
        lo.append(low)
        hi.append(high)
    return np.array(lo), np.array(hi)
