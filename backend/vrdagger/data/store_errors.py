"""What the episode store raises."""


class StoreError(RuntimeError):
    pass


class EpisodeNotFound(StoreError):
    pass
