"""The simulator: building a scenario's blocks (:mod:`~marinesmc.sim.build`), the compiled closed loop
(:mod:`~marinesmc.sim.loop`), the control update, compile and warm-up, the :class:`~marinesmc.sim.result.Result`,
a :class:`~marinesmc.sim.plant.Plant` and a runtime :class:`~marinesmc.sim.runtime.Controller` you step
yourself, and the speed figures (:mod:`~marinesmc.studies.bench`)."""
