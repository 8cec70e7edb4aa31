"""MuJoCo as the online loop's plant (SPEC §16): the centre of pressure against the
stabiliser's prediction on paper-online, and the late brake, where the frozen arm lifts a
wheel when its ZMP leaves the support polygon and the online arm keeps every wheel loaded."""

from __future__ import annotations

import json
from functools import partial

import numpy as np
import pytest

from ballast.cli import main

pytest.importorskip("mujoco")


@pytest.fixture(scope="module")
def late_brake(tmp_path_factory):
    out = tmp_path_factory.mktemp("closed-loop") / "late-brake"
    assert main(["online", "late-brake", "--verify", "--out", str(out)]) == 0
    return out


def test_paper_online_cop_is_within_1_mm_rms_of_the_prediction():
    """MuJoCo's CoP against what each cycle predicted for the samples it executed (the
    loop's full-model ZMP, ``OnlineRun.predicted``) and against the executed joints' ZMP
    (plan.csv's): both within 1 mm rms; every wheel loaded."""
    import ballast
    from ballast.online.run import run_online
    from ballast.sim.closed_loop import MujocoPlant

    sc = ballast.load_scenario("paper-online")
    result = run_online(sc, plant_for=partial(MujocoPlant, sc), compare=False)
    ver = result.plant.verification(result)
    cop, predicted = ver.compensated.cop, result.run.predicted
    ok = np.isfinite(cop).all(axis=1) & np.isfinite(predicted).all(axis=1)
    assert ok.mean() > 0.99
    assert np.sqrt(np.mean(np.sum((cop[ok] - predicted[ok]) ** 2, axis=1))) < 1e-3
    s = ver.summary()["compensated"]
    assert s["cop_rms"] < 1e-3
    assert not s["lift_off"] and not s["tipped"]
    assert s["min_wheel_load"] > 50.0  # [N]


def test_late_brake_frozen_lifts_where_predicted_and_online_keeps_every_wheel_loaded(
        late_brake):
    v = json.loads((late_brake / "verify.json").read_text())
    frozen, online = v["frozen"], v["compensated"]
    # the frozen arm's ZMP leaves the support polygon at the brake: a wheel lifts there
    assert frozen["lift_off"] and frozen["predicted_lift_off_time"] is not None
    assert abs(frozen["lift_off_time"] - frozen["predicted_lift_off_time"]) < 0.02  # [s]
    assert frozen["cop_rms_before_lift_off"] < 1e-3
    # the online arm, planned from MuJoCo's state each cycle, keeps all four loaded
    assert not online["lift_off"] and not online["tipped"]
    assert online["min_wheel_load"] > 20.0  # [N]
    assert online["cop_rms"] < 1e-3
    s = json.loads((late_brake / "online.json").read_text())
    assert s["compare"]["frozen"]["tipped"] and not s["tipped"]
