"""Reading a user's file (a drive cycle, a vehicle file, a sweep file) without trusting it.

One rule for all of them: a regular file only (a FIFO would block ``open()``, a device such as
``/dev/zero`` never end), read at most a bound's worth of bytes (a huge file ends there, before
it fills the memory), UTF-8 text with an optional byte-order mark. Every refusal is one line that
names the file, raised as the caller's own error class.
"""

from __future__ import annotations

import stat
from pathlib import Path


def _size(n: int) -> str:
    """``n`` bytes as people write a limit: 4 MiB, 64 KiB."""
    return f"{n >> 20} MiB" if n >= 1 << 20 and not n % (1 << 20) else f"{n >> 10} KiB"


def read_text(path: str | Path, *, what: str, limit: int, error: type[Exception],
              missing: str = "") -> str:
    """The text of the regular file ``path`` (at most ``limit`` bytes, UTF-8, a BOM dropped), or
    ``error`` with one line: ``"{path}: no such {what}{missing}"``, cannot read it (a directory,
    a FIFO, a device, no permission), larger than the limit, not UTF-8 text. ``what`` names the
    kind of file ("cycle file"); ``missing`` is added to the no-such-file line (a hint)."""
    path = Path(path)
    try:
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):
            raise error(f"{path}: cannot read the {what}: not a regular file (a directory, a FIFO "
                        "or a device)")
        with path.open("rb") as f:
            data = f.read(limit + 1)
    except FileNotFoundError:
        raise error(f"{path}: no such {what}{missing}") from None
    except OSError as e:
        raise error(f"{path}: cannot read the {what}: {e.strerror or e}") from None
    if len(data) > limit:
        raise error(f"{path}: larger than {_size(limit)}; not a {what}")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise error(f"{path}: not UTF-8 text (byte {e.start})") from None
