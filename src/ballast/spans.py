"""Spans: the stretches of time where a plan falls short, each with its reason.

Every check in ballast is a boolean mask over the samples; :func:`mask_spans` turns one
into :class:`Span` records with a detail written from the stretch's own samples (its
peak, say), so that no check builds its spans by hand. Stretches of one check less than
:data:`MERGE_GAP` apart are one span: a motion that grazes a limit sample by sample is
one failure, not dozens.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["MERGE_GAP", "Span", "mask_spans"]

MERGE_GAP = 0.05  # [s] stretches of one check closer than this are one span


@dataclass(frozen=True)
class Span:
    """A time span over which the plan fails a requirement.

    Attributes
    ----------
    reason : str
        Why: one of :data:`ballast.planner.feasibility.REASONS` for a plan
        (``"prohibitive"``, ``"not_converged"``, ``"joint_speed"``, ...), or an e-stop
        response's ``"outside_valid"`` and ``"tipped"``.
    t_start, t_end : float
        [s]
    detail : str
        A sentence for a human.
    """

    reason: str
    t_start: float
    t_end: float
    detail: str

    def as_dict(self) -> dict[str, Any]:
        return {"reason": self.reason, "t_start": self.t_start, "t_end": self.t_end,
                "detail": self.detail}


def mask_spans(reason: str, mask: np.ndarray, t: np.ndarray,
               detail: str | Callable[[int, int], str]) -> list[Span]:
    """One :class:`Span` per run of True in ``mask``, runs less than :data:`MERGE_GAP`
    apart merged.

    Parameters
    ----------
    reason : str
    mask : (N,) bool array
        Where the check fails.
    t : (N,) array
        The samples' times [s].
    detail : str or callable
        The span's sentence, or ``detail(a, b) -> str`` written from the (merged) run's
        first and last sample indices ``a``, ``b`` (inclusive), e.g. to name its peak.

    Returns
    -------
    list of Span
        In time order.
    """
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(m.astype(np.int8)))
    starts, ends = edges[::2], edges[1::2] - 1  # inclusive sample indices of each run
    if len(starts) > 1:  # merge runs whose gap (end to next start) is below MERGE_GAP
        keep = np.concatenate([[True], t[starts[1:]] - t[ends[:-1]] >= MERGE_GAP])
        starts, ends = starts[keep], np.concatenate([ends[np.flatnonzero(keep)[1:] - 1],
                                                     ends[-1:]])
    out = []
    for a, b in zip(starts, ends, strict=True):
        a, b = int(a), int(b)
        text = detail if isinstance(detail, str) else detail(a, b)
        out.append(Span(reason, float(t[a]), float(t[b]), text))
    return out
