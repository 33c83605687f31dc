"""The bottom layer of the project: what every package shares and nothing else.

* :mod:`~truthsim.core.checks`: the input checks (a value that must be a positive number,
  the "did you mean …?" hint for a misspelt name);
* :mod:`~truthsim.core.yaml_files`: YAML reading with one clear error line;
* :mod:`~truthsim.core.signal_names`: the column names of a log, a truth and an estimate;
* :mod:`~truthsim.core.plugins`: the entry-point registry mechanism behind
  ``truthsim.observers`` and ``truthsim.truth_models``.

It imports nothing else of the project (``tests/test_architecture.py`` enforces it), so
``tyres``, ``maneuvers``, ``observers`` and the simulator can all use it.
"""
