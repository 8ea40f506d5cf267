"""The simulator: building a scenario's blocks (:mod:`~marinesmc.sim.build`), running them
(:mod:`~marinesmc.sim.runner`: ``simulate``, ``simulate_fleet``) in the compiled closed loop
(:mod:`~marinesmc.sim.loop`), the control update, compile and warm-up, the :class:`~marinesmc.sim.result.Result`,
and a :class:`~marinesmc.sim.plant.Plant` and a runtime :class:`~marinesmc.sim.runtime.Controller` you step
yourself."""
