"""The recording process of the crash test: records a real episode forever, reporting progress on stdout,
until the test kills it with SIGKILL. Usage: python crash_recorder.py DATABASE_URL DATA_DIR CHUNK_STEPS [process]
("process": chunks are written by the chunk writer process, as live sessions do)"""

from __future__ import annotations

import sys

import simdata

from vrdagger.data.database import Database
from vrdagger.data.store import EpisodeStore


def main() -> None:
    url, data_dir, chunk = sys.argv[1], sys.argv[2], int(sys.argv[3])
    chunk_process = sys.argv[4:] == ["process"]
    database = Database(url)
    store = EpisodeStore(data_dir)

    def report(step: int) -> None:
        writer = recorder_box[0].writer
        print(f"{recorder_box[0].id} {step} {writer.n_committed}", flush=True)

    recorder_box = []
    original = simdata.EpisodeRecorder

    class Boxed(original):  # keep a handle on the recorder to report its progress
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            recorder_box.append(self)

    simdata.EpisodeRecorder = Boxed
    simdata.record(
        store,
        database,
        10**6,
        human_from=20,
        chunk_steps=chunk,
        finish=False,
        on_step=report,
        task_id=None,
        kind="demo",
        chunk_process=chunk_process,
    )


if __name__ == "__main__":
    main()
