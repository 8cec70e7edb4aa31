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


def test_a_plan_goes_through_a_process_pool_whole():
    """A plan (tiago-estop: rigid bodies, its measures and the frozen arm's) planned in
    another process comes back through pickling with every column and summary number equal
    to the one planned here, the Force-Angle measure included (its inputs are a closure)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    sc = ballast.load_scenario("tiago-estop")
    here = ballast.plan(sc)
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        there = pool.submit(ballast.plan, sc).result()
    a, b = here.columns(), there.columns()
    assert a.keys() == b.keys() and "force_angle" in a
    for key in a:
        np.testing.assert_allclose(b[key], a[key], rtol=0, atol=1e-9, err_msg=key)
    timing = {"seconds", "stage_seconds"}
    assert {k: v for k, v in there.summary().items() if k not in timing} \
        == {k: v for k, v in here.summary().items() if k not in timing}
