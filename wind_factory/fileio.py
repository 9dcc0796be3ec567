"""Writing files so that a reader never sees half of one, and checking a path is writable
before anything is written. Used by the dataset factory (parts, manifest, dataset), and
meant for every other writer of results (reports, flight logs, checkpoints).

    with atomic_path("data/x.parquet") as tmp:   # a temp name beside the target
        df.write_parquet(tmp)                    # on success: os.replace(tmp, target)
    atomic_write_text("reports/r.json", text)

The temp file lives in the target's folder (so the final ``os.replace`` is a rename on one
file system, atomic on POSIX), is named ``.<name>.<pid>-<random>.tmp`` (`is_temp_name`
recognises leftovers of a killed writer), and is removed if the write raises, Ctrl-C
included. An existing target is untouched until the new file is complete.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import tomllib
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

TEMP_SUFFIX = ".tmp"


def temp_name(path: str | os.PathLike) -> Path:
    """A unique temp name beside `path` (hidden, ends in `TEMP_SUFFIX`)."""
    path = Path(path)
    return path.with_name(f".{path.name}.{os.getpid()}-{uuid.uuid4().hex[:8]}{TEMP_SUFFIX}")


def is_temp_name(name: str) -> bool:
    """True for a name `temp_name` makes (a leftover of a writer that was killed)."""
    return name.startswith(".") and name.endswith(TEMP_SUFFIX)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temp path beside `path`; when the block ends without an exception the temp
    file replaces `path` (``os.replace``), otherwise it is removed and `path` is untouched.
    The folder must exist."""
    path = Path(path)
    tmp = temp_name(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def atomic_write_text(path: str | os.PathLike, text: str, *, encoding: str = "utf-8") -> None:
    """Write `text` to `path` atomically (see `atomic_path`)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding=encoding)


def _nearest_existing(p: Path) -> Path:
    p = p.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_writable_file(path: str | os.PathLike) -> None:
    """ValueError (one line) if a file cannot be written at `path`: it is a directory, or
    its folder cannot be created or written. Writes nothing where the folder does not exist
    yet; where it does, a probe file is made and removed (permissions alone do not say
    whether e.g. a read-only mount accepts it)."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{path} is a directory; give a file path")
    parent = path.absolute().parent
    base = _nearest_existing(parent)
    if not base.is_dir():
        raise ValueError(f"cannot write output folder {parent}: {base} is not a directory")
    if not os.access(base, os.W_OK | os.X_OK):
        raise ValueError(f"cannot write output folder {parent}: no write permission on {base}")
    if base == parent:
        try:
            fd, probe = tempfile.mkstemp(prefix=".wf-write-probe-", dir=parent)
            os.close(fd)
            os.unlink(probe)
        except OSError as e:
            raise ValueError(f"cannot write output folder {parent}: {e.strerror}") from None


@dataclass(frozen=True)
class TomlMessages:
    """`read_toml`'s one-line messages: ``str.format`` templates over ``{where}`` (what the
    document is, e.g. "mission file x.toml"), ``{path}`` and ``{reason}``."""
    missing: str = "{where}: no such file"
    invalid: str = "{where}: invalid TOML ({reason})"
    unreadable: str = "{where}: cannot read ({reason})"


TOML_MESSAGES = TomlMessages()
#: the mission and ULog-mapping readers' wording
NOT_VALID_TOML = TomlMessages(invalid="{where}: not valid TOML ({reason})")


def read_toml(path: str | os.PathLike | None = None, *, error: type[Exception], where: str,
              text: str | None = None, messages: TomlMessages = TOML_MESSAGES,
              require_file: bool = False) -> dict[str, Any]:
    """A TOML document as a dict: the file at ``path`` (UTF-8, as TOML requires), or ``text``
    when given. Every failure is raised as ``error`` with one line (`TomlMessages`): a missing
    file (with ``require_file``: anything but a regular file), a file that cannot be read (the
    OS's reason), a document that is not TOML or not UTF-8 (the parser's reason)."""
    def fail(template: str, reason: str = "") -> Exception:
        return error(template.format(where=where, path=path, reason=" ".join(str(reason).split())))

    if text is None:
        p = Path(path)
        if require_file and not p.is_file():
            raise fail(messages.missing)
        try:
            data = p.read_bytes()
        except FileNotFoundError:
            raise fail(messages.missing) from None
        except OSError as e:
            raise fail(messages.unreadable, e.strerror) from None
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as e:
            raise fail(messages.invalid, e) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise fail(messages.invalid, e) from None
