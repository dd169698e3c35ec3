"""The embedded broker: messages cross processes whole and exactly once, however producers
and consumers interleave (kombu's own filesystem transport let a consumer read a file its
producer had created but not yet written)."""

from __future__ import annotations

import multiprocessing
from pathlib import Path
from queue import Empty

from kombu import Connection

TRANSPORT = "workers.filesystem_broker:Transport"


def _connection(folder: Path) -> Connection:
    options = {
        "data_folder_in": str(folder / "queue"),
        "data_folder_out": str(folder / "queue"),
        "processed_folder": str(folder / "processed"),
        "polling_interval": 0.001,
    }
    return Connection("filesystem://", transport=TRANSPORT, transport_options=options)


def _produce(folder: Path, start: int, count: int) -> None:
    with _connection(folder) as connection:
        queue = connection.SimpleQueue("jobs")
        for number in range(start, start + count):
            queue.put({"n": number, "padding": "x" * 5000})
        queue.close()


def _consume(folder: Path, results: multiprocessing.Queue, idle_s: float) -> None:  # type: ignore[type-arg]
    got = []
    with _connection(folder) as connection:
        queue = connection.SimpleQueue("jobs")
        while True:
            try:
                message = queue.get(timeout=idle_s)
            except Empty:
                break
            assert len(message.payload["padding"]) == 5000
            got.append(message.payload["n"])
            message.ack()
        queue.close()
    results.put(got)


def test_messages_arrive_whole_and_once_across_processes(tmp_path: Path) -> None:
    for sub in ("queue", "processed"):
        (tmp_path / sub).mkdir()
    context = multiprocessing.get_context("spawn")
    results = context.Queue()
    consumers = [context.Process(target=_consume, args=(tmp_path, results, 3.0)) for _ in range(3)]
    producers = [context.Process(target=_produce, args=(tmp_path, i * 300, 300)) for i in range(2)]
    for process in consumers + producers:
        process.start()
    received = [n for _ in consumers for n in results.get(timeout=60)]
    for process in consumers + producers:
        process.join(30)
        assert process.exitcode == 0
    assert sorted(received) == list(range(600))
