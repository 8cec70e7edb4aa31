"""The endpoint (:doc:`/guide/task`, :doc:`/guide/level3`): its task in O' (:mod:`.task`) or in the world
(:mod:`.world_task`), the force on it (:mod:`.force`), and the task's null space
(:mod:`.null_space`)."""
