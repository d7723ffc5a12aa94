"""An ``.rrd`` file written in all-or-nothing units, so an interrupted run keeps what it finished.

Rerun streams every ``log`` call to its file sink as soon as a chunk fills, so data of an episode
that is cut short would end up in the file. ``RrdWriter`` therefore holds the log calls of the
unit in progress (an episode) in memory and sends them only on ``commit()``, followed by a flush to
the file. ``close()`` drops an uncommitted unit, writes Rerun's footer and renames the temporary
file onto the target path. A Ctrl-C (``KeyboardInterrupt``) that reaches ``close()`` thus leaves a
valid file holding exactly the committed episodes; after a hard kill the committed episodes are on
disk in ``<path>.partial`` (valid, without footer).
"""

from __future__ import annotations

import atexit
import contextlib
import os
import uuid
import weakref
from pathlib import Path
from typing import Any

import rerun as rr
import rerun.blueprint as rrb

#: Writers not yet closed: finalized at interpreter exit (rerun's own exit hooks, registered
#: when rerun was imported above, run after this one), so that a script that never calls
#: ``close()`` still leaves a valid file with its committed episodes, and no warning.
_OPEN: weakref.WeakSet[RrdWriter] = weakref.WeakSet()


@atexit.register
def _close_open_writers() -> None:
    for writer in list(_OPEN):
        try:  # noqa: SIM105 - best effort at exit
            writer.close()
        except Exception:
            pass


class RecordingPathError(OSError):
    """The recording cannot be written at the requested path."""


class RecordingWriteError(RecordingPathError):
    """The file sink stopped taking data (a full disk, a file-size limit): the file holds the
    episodes committed before, readable as ``<path>.partial``."""


#: Seconds a commit waits for Rerun's file sink. A flush takes milliseconds; one that does not end
#: means the sink failed (rerun logs the OS error and then never completes the flush).
FLUSH_TIMEOUT_S = float(os.environ.get("MJNAV_RRD_FLUSH_TIMEOUT", "60"))


def check_output_path(path: str | os.PathLike[str]) -> Path:
    """Check that an ``.rrd`` file can be created at `path`, creating missing parent folders.

    Called before any simulation work, so a bad path fails in milliseconds, not after an hour.

    Args:
        path: Target file; must end in ``.rrd``.

    Returns:
        The path as an absolute ``Path``.

    Raises:
        RecordingPathError: when the suffix is wrong, the path is a folder, or the folder cannot be
            created or written to.
    """
    out = Path(path).expanduser().absolute()
    if out.suffix != ".rrd":
        raise RecordingPathError(
            f"recording path must end in .rrd (the Rerun file format), got {str(path)!r}"
        )
    if out.is_dir():
        raise RecordingPathError(
            f"recording path {str(out)!r} is a directory; give a file name ending in .rrd"
        )
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        probe = out.parent / f".{out.name}.{uuid.uuid4().hex[:8]}.probe"
        with open(probe, "wb"):
            pass
        probe.unlink()
    except OSError as err:
        raise RecordingPathError(
            f"cannot write the recording to {str(out)!r}: {err.strerror or err} "
            "(choose a writable folder with --out)"
        ) from err
    return out


class RrdWriter:
    """One Rerun recording saved to a file, written in committed units (episodes).

    Log calls go to an in-memory buffer with the times current at the call; ``commit()`` sends the
    buffer to the file and flushes it, ``discard()`` drops it. Static data may bypass the buffer
    with ``log(..., static=True, now=True)``.

    Args:
        path: Target ``.rrd`` path (checked with ``check_output_path``).
        application_id: Rerun application id (the viewer groups recordings by it).
        blueprint: Default viewer layout stored in the file.
        recording_name: Human-readable name shown by the viewer.
        recording_id: Rerun's recording id (default: a fresh one). Files that share it open in
            the viewer as one recording (a training run written in several parts).

    Raises:
        RecordingPathError: if the path is not writable.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        application_id: str = "mjnav",
        blueprint: rrb.Blueprint | None = None,
        recording_name: str | None = None,
        recording_id: str | None = None,
    ):
        self.path = check_output_path(path)
        self.partial_path = self.path.with_name(self.path.name + ".partial")
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id or uuid.uuid4())
        self.rec.save(self.partial_path, default_blueprint=blueprint)
        if recording_name:
            self.rec.send_recording_name(recording_name)
        self._times: dict[str, int] = {}
        self._pending: list[tuple[dict[str, int], str, Any, bool]] = []
        self.units = 0
        self.closed = False
        _OPEN.add(self)

    # ------------------------------------------------------------------------- logging

    def set_time(self, **timelines: int) -> None:
        """Set sequence timelines for the following log calls (e.g. ``episode=3, step=120``)."""
        self._times.update({k: int(v) for k, v in timelines.items()})

    def log(self, entity: str, data: Any, *, static: bool = False, now: bool = False) -> None:
        """Queue one archetype (or a list of them) at the current times.

        Args:
            entity: Entity path.
            data: A Rerun archetype, or a list of archetypes for the same entity.
            static: Log as static (timeless) data.
            now: Send immediately instead of buffering (use for static set-up data only).
        """
        if self.closed:
            raise RuntimeError(f"recording {self.path} is closed")
        items = data if isinstance(data, (list, tuple)) else [data]
        for item in items:
            if now:
                self._send(self._times, entity, item, static)
            else:
                self._pending.append((dict(self._times), entity, item, static))

    def _send(self, times: dict[str, int], entity: str, data: Any, static: bool) -> None:
        if not static:
            for name, value in times.items():
                self.rec.set_time(name, sequence=value)
        self.rec.log(entity, data, static=static)

    @property
    def pending(self) -> int:
        """Number of buffered, uncommitted log calls."""
        return len(self._pending)

    def commit(self) -> None:
        """Write the buffered log calls to the file and flush it to disk."""
        pending, self._pending = self._pending, []
        for times, entity, data, static in pending:
            self._send(times, entity, data, static)
        self._flush()
        self.units += 1

    def _flush(self) -> None:
        try:
            self.rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
        except Exception as err:  # rerun raises its own error type on the timeout
            self.closed = True  # the sink is gone: close() must not wait on it again
            # Detach the failed file sink: disconnecting it (at the stream's __del__ too) would
            # wait forever. The file keeps what the sink wrote before it failed.
            with contextlib.suppress(Exception):
                self.rec.memory_recording()
            raise RecordingWriteError(
                f"cannot write the recording {self.partial_path}: Rerun's file sink took no data "
                f"for {FLUSH_TIMEOUT_S:.0f} s (a full disk? rerun's log above says why); the "
                f"{self.units} episodes committed before are in {self.partial_path}"
            ) from err

    def discard(self) -> None:
        """Drop the buffered log calls (an incomplete episode)."""
        self._pending.clear()

    def close(self) -> None:
        """Drop uncommitted data, finalize the file and move it onto ``path`` (idempotent)."""
        if self.closed:
            return
        self.closed = True
        self.discard()
        self.rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
        # disconnect() finalizes the file sink (writes the footer and closes the file).
        self.rec.disconnect()
        os.replace(self.partial_path, self.path)

    def __enter__(self) -> RrdWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
