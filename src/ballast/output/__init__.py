"""A plan's outputs: its files (:mod:`.io`), its figures (:mod:`.plots`, matplotlib,
imported only when drawn) and the names, units and digits they share (:mod:`.labels`)."""
