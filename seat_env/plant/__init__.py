"""The plant: the jitted equation of motion (:mod:`.kernel`) and the catalogue of optional
effects it can carry (:mod:`.effects`)."""
