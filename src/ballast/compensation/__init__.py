"""Compensation (the paper's step 3): the arm motion whose ZMP follows the corrected target.

- :mod:`.linear`: the linearised ZMP equation (eqs. 9–10) and its refinements;
- :mod:`.periodic`: its periodic solution (eqs. 11–13), by the FFT and by recursions;
- :mod:`.loop`: Takanishi's nonlinear loop around them;
- :mod:`.ik`, :mod:`.task_priority`: the arm's inverse kinematics (its mass, a task);
- :mod:`.bspline_lp`: clamped B-splines and a sparse linear programme (level 3, e-stops).
"""
