"""What the node says: ``/ballast/stability`` (diagnostic_msgs/DiagnosticArray) and the
RViz / Foxglove markers (visualization_msgs/MarkerArray) (:doc:`/guide/node`)."""

from __future__ import annotations

import numpy as np

__all__ = ["ERROR", "OK", "WARN", "diagnostics", "markers"]

OK, WARN, ERROR = 0, 1, 2  # diagnostic_msgs/DiagnosticStatus levels (bytes on the wire)
NAME = "ballast: stability"


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if not np.isfinite(v) else f"{v:.6g}"
    return str(v)


def diagnostics(stamp, level: int, message: str, values: dict, hardware: str):
    """A DiagnosticArray with one status: ``level``, ``message`` and ``values`` (key → value,
    written as text: floats to 6 digits, booleans ``true``/``false``)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    status = DiagnosticStatus(level=bytes([level]), name=NAME, message=message,
                              hardware_id=hardware,
                              values=[KeyValue(key=k, value=_value(v)) for k, v in values.items()])
    out = DiagnosticArray(status=[status])
    out.header.stamp = stamp
    return out


def _loop(points: np.ndarray) -> np.ndarray:
    return np.vstack([points, points[:1]])


def markers(stamp, frame: str, zmp_now, zmp_ahead: np.ndarray, support: np.ndarray,
            valid: np.ndarray, level: int):
    """The ZMP now (a sphere: green OK, amber WARN, red ERROR), its prediction over the horizon
    (a line), the support polygon and the valid region (closed lines), in the base link [m]."""
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker, MarkerArray

    colours = {OK: (0.1, 0.8, 0.2), WARN: (1.0, 0.7, 0.0), ERROR: (0.9, 0.1, 0.1)}

    def marker(ident: int, kind: int, points, rgb, width: float) -> Marker:
        m = Marker(ns="ballast", id=ident, type=kind, action=Marker.ADD)
        m.header.stamp, m.header.frame_id = stamp, frame
        m.pose.orientation.w = 1.0
        m.scale.x = m.scale.y = m.scale.z = width
        m.color.r, m.color.g, m.color.b = rgb
        m.color.a = 1.0
        m.points = [Point(x=float(x), y=float(y), z=0.0) for x, y in points]
        return m

    out = [marker(1, Marker.LINE_STRIP, _loop(support), (0.2, 0.2, 0.2), 0.01),
           marker(2, Marker.LINE_STRIP, _loop(valid), (0.1, 0.5, 0.9), 0.006)]
    ahead = zmp_ahead[np.isfinite(zmp_ahead).all(axis=1)]
    if len(ahead) > 1:
        out.append(marker(3, Marker.LINE_STRIP, ahead, (0.6, 0.3, 0.8), 0.004))
    if zmp_now is not None and np.isfinite(zmp_now).all():
        sphere = marker(0, Marker.SPHERE, [], colours[level], 0.04)
        sphere.pose.position.x, sphere.pose.position.y = float(zmp_now[0]), float(zmp_now[1])
        out.append(sphere)
    return MarkerArray(markers=out)
