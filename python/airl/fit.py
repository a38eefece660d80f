"""Fitting the models' speed law to logged driving (a car of your own, a foreign simulator).

The longitudinal law (``VehicleParams.longitudinal_force``: drive or brake from the
throttle, minus drag and rolling resistance) is linear in its four parameters once the
throttle and the speed are known. So least squares on logged (v_x, throttle, dv_x/dt)
gives them directly; ``fit_speed_law`` returns a ``VehicleParams`` with the fitted values and
the residual, and refuses data that cannot determine a parameter (no braking, no speed).
"""

from __future__ import annotations

from typing import Any

import numpy as np

FITTED = ("max_drive_force", "max_brake_force", "drag", "rolling_resistance")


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


def fit_speed_law(v_x: Any, throttle: Any, accel: Any = None, dt: float | None = None, params: Any = None) -> tuple[Any, dict]:
    """Fits ``FITTED`` of ``params`` (default ``VehicleParams()``; its mass is kept) to logged
    forward speeds ``v_x`` (m/s) and throttles in [-1, 1], with the measured forward
    acceleration ``accel`` (m/s^2), or from ``v_x`` by finite differences when ``dt`` (s) is
    given instead. Returns the new params and ``{"rms": ..., "samples": ...}``, the rms of the
    acceleration residual. A ValueError names what the data cannot determine."""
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
    w, *_ = np.linalg.lstsq(X, a, rcond=None)
    if (w < 0).any():
        bad = [n for n, x in zip(FITTED, w) if x < 0]
        raise ValueError(f"{', '.join(bad)}: fitted negative ({w[[FITTED.index(n) for n in bad]]}); the data do not follow this law")
    fitted = airl.VehicleParams(**{**params.to_dict(), **{n: float(x) for n, x in zip(FITTED, w)}})
    return fitted, {"rms": float(np.sqrt(np.mean((X @ w - a) ** 2))), "samples": int(len(a))}
