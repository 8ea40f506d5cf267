"""Many runs: the study engine (run, resume, schedule: :mod:`~marinesmc.studies.engine`), executors (process
pool or Dask), tuning with Optuna, the papers' claims and the report."""
