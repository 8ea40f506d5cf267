"""Scenarios and studies: the validated schema, loading with overrides, studies (variants, Monte Carlo,
sweeps) and the built-in ids. Units SI and radians (fields ending in ``_deg`` excepted)."""

from marinesmc.scenario.ids import load_runs, load_scenario, load_study
from marinesmc.scenario.load import apply_overrides, parse_set, scenario_from_dict
from marinesmc.scenario.schema import Scenario
from marinesmc.scenario.studies import Study

__all__ = ["Scenario", "Study", "apply_overrides", "load_runs", "load_scenario", "load_study", "parse_set",
           "scenario_from_dict"]
