"""The experiment: Table I of the paper and the data-timing figure, reproduced by `vrdagger experiment`.

presets (paper / quick / tiny) -> plan (every job, in order) -> runner (jobs through real Celery workers,
resumable: `run_state`) -> calibration of the initial-state ranges, BC training, method rounds (`method_rounds`),
evaluation, the uncertainty-signal check (`signal_check`) -> report (`report`, `plots`). docs/experiment.md.
"""
