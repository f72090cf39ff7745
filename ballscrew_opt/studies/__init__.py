"""Studies: pipelines that plan, build a controller, simulate and score.

The layer above the simulator (docs/architecture.md, "Layers"): a study may import
planning, control, simulation, identification and the solve pipeline; nothing below
imports a study.

* :mod:`~ballscrew_opt.studies.simulate` -- the ``bsopt simulate`` pipeline (plan,
  controller, plant set, caps, run), Table 1 and the plan comparisons.
* :mod:`~ballscrew_opt.studies.tune` -- ``bsopt tune``: a search over the controller
  settings and the plan margin on the vertex plants.
* :mod:`~ballscrew_opt.studies.adapt` -- ``bsopt adapt``: K moves back and forth,
  each identifying the box and re-planning on it, with a closed-loop certificate.
"""
