"""plan_many: many plans on threads give exactly the plans made one by one."""

import numpy as np

import ballast


def test_plan_many_on_threads_equals_plans_made_one_by_one():
    names = ["paper", "emergency-stop", "bend", "paper", "emergency-stop", "paper",
             "bend", "paper"]  # >= 4 per thread: the pool runs
    scenarios = [ballast.load_scenario(n) for n in names]
    plans = ballast.plan_many(scenarios, workers=2, progress=False)
    for sc, got in zip(scenarios, plans, strict=True):
        want = ballast.plan(sc)
        assert got.scenario.name == sc.name and got.iterations == want.iterations
        np.testing.assert_array_equal(got.q, want.q)
        np.testing.assert_array_equal(got.zmp, want.zmp)
        assert got.feasible and np.abs(got.zmp - got.zmp_target).max() <= sc.solver.tolerance
