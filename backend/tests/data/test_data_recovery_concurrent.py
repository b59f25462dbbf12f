"""Recovery run while another recorder is creating and finishing episodes (a backend restarting beside live
workers) leaves every live recording alone, and they all finish intact."""

from __future__ import annotations

import threading

import simdata

from vrdagger.data.models import Episode
from vrdagger.data.recovery import recover_interrupted, verify


def test_recovery_never_touches_live_recordings(store, database):
    finished: list[str] = []
    errors: list[BaseException] = []

    def record_many() -> None:
        try:
            for _ in range(12):
                recorder, _ = simdata.record(store, database, 24, cameras=False, chunk_steps=4)
                finished.append(recorder.id)
        except BaseException as error:  # noqa: BLE001 - reported by the assertion below
            errors.append(error)

    writer = threading.Thread(target=record_many)
    writer.start()
    reports = []
    while writer.is_alive():
        reports.append(recover_interrupted(store, database))
    writer.join()
    assert not errors, errors
    assert reports, "recovery never ran while recording"
    for report in reports:
        assert not (report.salvaged or report.quarantined or report.removed_empty or report.failed), report
    with database.session() as db:
        rows = [db.get(Episode, episode_id) for episode_id in finished]
        assert [(row.status, row.n_steps) for row in rows] == [("finalised", 24)] * 12
    assert verify(store, database).ok
