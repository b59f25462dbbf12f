"""The closed vocabularies: checked in the database (named CHECK constraints) and in the API."""

ROLES = ("operator", "manager", "admin")  # in rising order: each may do what the ones before it may
CREDENTIAL_KINDS = ("cookie", "headset", "bearer")  # how a signed-in client proves it (models.credentials)
EPISODE_KINDS = ("demo", "rollout", "correction", "hil_correction", "intervention")
EPISODE_STATUSES = ("recording", "finalised", "interrupted")
SEGMENT_ACTORS = ("policy", "human")
DECISIONS = ("picked", "rejected", "discarded")
METHODS = ("corrective", "hil", "bc")  # how a round collects its samples (vrdagger.active.methods)
DIFFICULTIES = ("default", "hard")
JOB_STATUSES = ("pending", "running", "done", "failed")
