"""Level 3 (:doc:`/guide/fastest`, :doc:`/guide/level3`): the drive derived, not given.

- :mod:`.fastest`: the fastest drive along a path that the arm stabilises;
- :mod:`.derived`: the vehicle's motion derived with the arm's from the endpoint's world
  task;
- :mod:`.carry`: the vehicle's motion that carries the endpoint along that task.
"""
