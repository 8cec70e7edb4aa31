"""The planner (the paper's Fig. 2).

- :mod:`.problem`: the problem built once, a :class:`~.problem.Setting` per robot and a
  :class:`~.problem.Drive` per drive, and the values handed in, a
  :class:`~.problem.Baseline` and a :class:`~.problem.Start`;
- :mod:`.core`: :func:`~.core.plan_motion`, the steps in order, and
  :func:`~.core.keep_better`;
- :mod:`.feasibility`: the spans where a plan falls short;
- :mod:`.result`: the :class:`~.result.Plan`.
"""
