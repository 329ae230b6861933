"""``shems-report``: the findings report, every number computed by the command, split by job:

- :mod:`.config`: what the report runs (:class:`~.config.ReportConfig`: durations, seeds, the study's
  conditions, the sweep's factors) and the constants it quotes (the paper's Table 3) or judges by;
- :mod:`.runs`: running its studies: passive, fuzzy3 (Table 1) and fuzzy9 (Table 2) batch runs of the default
  scenario (:func:`shems_sim.runner.simulate`, evaluated from their logs as ``shems-rms`` does) with the
  constant law at each fuzzy law's mean c_semi; the one-factor-at-a-time study and the input-scale sweep on
  the vectorized engine (:func:`shems_study.engine.run_cases`);
- :mod:`.numbers`: the numbers computed from the runs, one plain dict (``findings.json``) that is the single
  source of every number in the text: Table 3 beside the paper's, the spectral prediction per constant
  c_semi, the 1/3-octave bands where mount damping helps or hurts, the law diagnostics, the study's paired
  decreases with their 95 % Student-t intervals, the sweep;
- :mod:`.figures`: the figures as PNGs;
- :mod:`.text` and :mod:`.sections`: FINDINGS.md, one module per section in an ordered list, each formatting
  the numbers it is given (the summary and the main finding choose their words by the signs of the effects);
- :mod:`.cli`: the command.

Run time of the full report: one to two minutes on two cores (10 s default runs; the study: 11 conditions x
6 seeds x 5 laws of 10 s; the sweep: 5 factors x 3 seeds x 2 laws; the comfort law's test study: 6 conditions x
8 seeds x 6 laws of 8 s, :mod:`shems_study.comfort_study`); the report states its own. ``--quick``
(1 s runs, 2 seeds, two study conditions, two sweep factors, three dampings) takes seconds and is what the
tests run.
"""

from .cli import main, parser

__all__ = ["main", "parser"]
