"""The retargeting report table printed by ``rwsdk retarget`` and ``rwsdk demo``: one row per embodiment.

It sits below both the CLI and :mod:`rwsdk.demo`, so neither imports the other for it.
"""

from __future__ import annotations

from typing import Any

REPORT_COLUMNS = (
    ("embodiment", "EMBODIMENT", "{}"),
    ("converged_frames", "CONVERGED", "{}"),
    ("frames", "FRAMES", "{}"),
    ("max_pos_err_m", "MAX_POS_ERR[mm]", "{:.3f}", 1e3),
    ("max_rot_err_rad", "MAX_ROT_ERR[mrad]", "{:.3f}", 1e3),
    ("limit_violations", "LIMIT_VIOL", "{}"),
    ("self_collisions", "SELF_COLL", "{}"),
    ("gripper_switches", "GRIP_SWITCH", "{}"),
    ("ms_per_frame", "MS/FRAME", "{:.3f}"),
)
"""(report key, column header, format[, scale]) per column; errors in [m] and [rad] are shown in [mm] and [mrad]."""


def print_report_table(reports: list[dict[str, Any]]) -> None:
    """Print one row per report (:func:`rwsdk.retargeting.report_for`); an embodiment that failed shows its error."""
    rows = [[c[1] for c in REPORT_COLUMNS]]
    for r in reports:
        if "error" in r:
            rows.append([r["embodiment"], "error: " + r["error"]] + [""] * (len(REPORT_COLUMNS) - 2))
            continue
        row = []
        for key, _, fmt, *scale in REPORT_COLUMNS:
            v = r.get(key)
            row.append("-" if v is None else fmt.format(v * scale[0] if scale else v))
        rows.append(row)
    widths = [max(len(r[i]) for r in rows) for i in range(len(REPORT_COLUMNS))]
    for line in rows:
        print("  ".join(x.ljust(w) for x, w in zip(line, widths)).rstrip())
