"""Proving plans in a physics engine (MuJoCo): replay a plan, measure the centre of pressure.

Needs the ``sim`` extra (``pip install 'ballast[sim]'``). Not imported by
``import ballast``.

- :mod:`ballast.sim.model`: an MJCF model generated from a scenario;
- :mod:`ballast.sim.replay`: replay a motion with inverse-dynamics feed-forward and PD,
  and measure wheel loads, the CoP, lift-off and tip-over;
- :mod:`ballast.sim.verify`: the frozen-arm and compensated replays of a plan, side by side.
"""

from __future__ import annotations

from ..exceptions import MissingExtraError


def require_mujoco():
    """Import and return :mod:`mujoco`, or say which extra to install."""
    try:
        import mujoco
    except ImportError:
        raise MissingExtraError(
            "ballast verify needs MuJoCo: pip install 'ballast[sim]'") from None
    return mujoco


from .verify import Verification, verify  # noqa: E402

__all__ = ["Verification", "require_mujoco", "verify"]
