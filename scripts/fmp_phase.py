"""FourierMP generation from any start phase: the thesis's window phases against the estimate.

    python scripts/fmp_phase.py [--quick] [--out lfd-output/fmp_phase.json]

A noisy 8-shape (the lemniscate of Gerono, period 40 samples, noise 0.01), windows of 120
samples taken every 10: the windows' phases are 0, 10, 20 and 30. Each model (``phase``
"window", the thesis's, and "estimate") generates 240 samples from the clean cycle's
point at 20 start phases between the windows' (1, 3, ..., 39), and from the windows'
phases 10 and 30 (0 and 20 are the 8's crossing, where one start point cannot tell the
direction). Reported per model: the RMSE to the clean cycle (median, max) and the lag
(the shift of the clean cycle, within 5 samples, that fits best: max of its magnitude).
``--quick``: 4 start phases.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from _common import script_parser, write_json

from lfd_agents import FourierMP

PERIOD, WINDOW, STRIDE = 40, 120, 10


def eight(t: Any) -> np.ndarray:
    """The clean cycle at times ``t`` (samples), shape (n, 2)."""
    a = 2 * np.pi * np.asarray(t, dtype=float) / PERIOD
    return np.stack([np.sin(a), np.sin(2 * a) / 2], -1)


def rmse_and_lag(model: FourierMP, start: float) -> tuple[float, float]:
    """RMSE of 240 generated samples to the clean cycle and the best-fitting shift."""
    out = model.generate(eight([start])[0], 240)
    rmse = float(np.sqrt(np.mean((out - eight(start + np.arange(240))) ** 2)))
    shifts = np.linspace(-5, 5, 401)
    errors = [np.mean((out - eight(start + s + np.arange(240))) ** 2) for s in shifts]
    return rmse, float(shifts[int(np.argmin(errors))])


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output/fmp_phase.json", jobs=None)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    signal = eight(np.arange(2000)) + 0.01 * rng.normal(size=(2000, 2))
    windows = np.array([signal[s : s + WINDOW] for s in range(0, 2000 - WINDOW, STRIDE)])
    starts = np.arange(4 if args.quick else 20) * 2 + 1
    report: dict[str, Any] = {}
    for phase in ("window", "estimate"):
        model = FourierMP(random_state=args.seed, phase=phase).fit(windows)
        between = [rmse_and_lag(model, float(s)) for s in starts]
        on_window = [rmse_and_lag(model, s)[0] for s in (10.0, 30.0)]
        rmse = np.array([r for r, _ in between])
        report[phase] = {
            "between_median_rmse": float(np.median(rmse)),
            "between_max_rmse": float(rmse.max()),
            "between_max_lag": float(np.max(np.abs([lag for _, lag in between]))),
            "on_window_median_rmse": float(np.median(on_window)),
        }
        print(phase, {k: round(v, 4) for k, v in report[phase].items()})
    return write_json(Path(args.out), report)


if __name__ == "__main__":
    main()
