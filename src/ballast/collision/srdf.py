"""An SRDF's disabled collision pairs (MoveIt's ``<disable_collisions>``), :doc:`/guide/collisions`."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

__all__ = ["read_srdf"]


def read_srdf(path: str | Path) -> tuple[tuple[str, str, str], ...]:
    """The ``<disable_collisions link1= link2= reason=/>`` entries of an SRDF.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    tuple of (link1, link2, reason)
        Each pair once, as the file gives it (``reason`` empty where it gives none).

    Raises
    ------
    ValueError
        The file cannot be read, is not XML, its root is not ``<robot>``, or an entry
        lacks a link.
    """
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except OSError as exc:
        raise ValueError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    except ET.ParseError as exc:
        raise ValueError(f"{path}: not an SRDF: the XML does not parse ({exc})") from None
    if root.tag != "robot":
        raise ValueError(f"{path}: not an SRDF: its root element is <{root.tag}>, not <robot>")
    pairs = []
    for k, entry in enumerate(root.iter("disable_collisions")):
        a, b = entry.get("link1"), entry.get("link2")
        if not a or not b:
            raise ValueError(f"{path}: disable_collisions entry {k} needs link1 and link2")
        pairs.append((a, b, entry.get("reason", "")))
    return tuple(pairs)
