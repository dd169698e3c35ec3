"""kombu's filesystem transport, with messages written and taken atomically.

kombu's own ``_put`` creates the message file and then writes it, so a worker polling the
folder can take the file while it is still empty and die on the JSON it cannot decode (we
saw it under the tests' load). Here a message is written under a name consumers ignore and
renamed into place; a consumer renames it into a folder on the same file system before
reading, so two consumers can never both take one message.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path
from queue import Empty
from time import monotonic
from typing import Any

from kombu.transport import filesystem
from kombu.utils.encoding import bytes_to_str, str_to_bytes
from kombu.utils.json import dumps, loads


class Channel(filesystem.Channel):
    def _put(self, queue: Any, message: Any, **kwargs: Any) -> None:  # type: ignore[override]
        name = f"{round(monotonic() * 1000)}_{uuid.uuid4()}.{queue}.msg"
        folder = Path(self.data_folder_out)
        partial = folder / f".{name}.part"  # "<empty>.<name>.part": not any queue's file
        partial.write_bytes(str_to_bytes(dumps(message)))
        os.replace(partial, folder / name)

    def _get(self, queue: Any, timeout: Any = None) -> Any:
        wanted = f"{queue}.msg"
        folder = Path(self.data_folder_in)
        taking = Path(self.processed_folder)
        for name in sorted(os.listdir(folder)):
            if name.partition(".")[2] != wanted:
                continue
            mine = taking / f"{uuid.uuid4().hex}-{name}"
            try:
                os.rename(folder / name, mine)  # atomic: only one consumer wins it
            except OSError:
                continue  # another consumer took it first
            payload = mine.read_bytes()
            mine.unlink()
            return loads(bytes_to_str(payload))
        raise Empty()


class Transport(filesystem.Transport):
    Channel = Channel
