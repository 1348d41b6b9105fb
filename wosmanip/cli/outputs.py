"""The output folder of ``wosmanip plan``: whose results it holds, its lock, and the
all-or-nothing write of a run's files."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from ._common import PROG, UsageError, check_dir_creatable
from .timing import write_timed

_RUN_FILES = (
    "path.json",
    "replay.html",
    "verify.json",
    "joint_space.png",
    "trajectory.yaml",
    "trajectory.csv",
)


def _robot_key(robot) -> str:
    """How path.json names ``robot`` (``metadata["robot"]``)."""
    from ..robot import available_robots

    return robot.name if robot.name in available_robots() else str(robot.urdf_path)


def check_out(folder: Path, robot, force: bool) -> None:
    """Check that ``folder`` can take this run's results; remove and create nothing. The files
    of a previous run (``_RUN_FILES``) stay until the new ones are written (``write_run``):
    bad input, a crash or a kill leave them as they were.

    Raises:
        UsageError: the folder cannot be written, or it holds another robot's results (or an
            unreadable path.json) and ``force`` is not set.
    """
    check_dir_creatable(folder)
    previous = folder / "path.json"
    if previous.is_file() and not force:
        try:
            doc = json.loads(previous.read_text())
            theirs = doc.get("metadata", {}).get("robot")
        except (OSError, ValueError, AttributeError):
            theirs = None
        if theirs is None:
            raise UsageError(
                f"--out {folder} holds a path.json that is not a wosmanip result; give another "
                "--out, or --force to replace it"
            )
        if theirs != _robot_key(robot):
            raise UsageError(
                f"--out {folder} holds the results of robot {theirs!r}, not {_robot_key(robot)!r}; "
                "give another --out, or --force to replace them"
            )


#: The lock file of a ``plan --out`` folder: one plan writes into a folder at a time.
LOCK_NAME = ".wosmanip.lock"


class OutLock:
    """Hold the lock of a ``plan --out`` folder for one run (fail fast: a second run into the
    same folder stops at once with one line, exit 2, naming the first run's process).

    The lock is ``fcntl.flock`` on ``folder/.wosmanip.lock``: the kernel drops it when the
    holder exits, killed or not, so a stale file never blocks. On release the file is removed,
    and the folders too that this run created and left empty (bad input leaves nothing).
    """

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.path = folder / LOCK_NAME
        self.created = []  # the folders this run creates, deepest first
        parent = folder
        while not parent.exists() and parent != parent.parent:
            self.created.append(parent)
            parent = parent.parent
        self.fd: int | None = None

    def __enter__(self) -> OutLock:
        import fcntl

        for _ in range(20):  # another run may remove the file (or the folder) meanwhile
            try:
                self.folder.mkdir(parents=True, exist_ok=True)
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except FileNotFoundError:
                continue
            except OSError as exc:
                raise UsageError(f"cannot write into {self.folder}: {exc}") from exc
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = os.read(fd, 64).decode(errors="replace").strip() or "?"
                os.close(fd)
                raise UsageError(
                    f"--out {self.folder} is in use: another wosmanip plan (pid {holder}) is "
                    "writing into it; wait for it to end, or give another --out"
                ) from None
            try:  # the file we locked must still be the one at the path
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
                self.fd = fd
                return self
            os.close(fd)
        raise UsageError(f"cannot lock {self.path}: it keeps being replaced")

    def __exit__(self, *exc_info) -> None:
        if self.fd is None:
            return
        try:
            os.unlink(self.path)
        except OSError:
            pass
        os.close(self.fd)  # releases the lock
        self.fd = None
        for created in self.created:
            try:
                created.rmdir()  # only if empty
            except OSError:
                break


def warn_model_name(path: Path, robot, what: str) -> None:
    """One warning line when a MoveIt scene or request names another robot
    (``robot_model_name``) than the one planned: its obstacles and joint values were made for
    that robot."""
    from ..scene.scene import read_yaml

    try:
        doc = read_yaml(path)
    except Exception:  # the loaders report unreadable files; this is only a hint
        return
    named = doc.get("robot_model_name") if isinstance(doc, dict) else None
    own = {robot.name.lower(), str(robot.model.name).lower()}  # its name, its URDF's name
    if isinstance(named, str) and named and named.lower() not in own:
        print(
            f"{PROG}: warning: {what} {path} was made for robot {named!r} (robot_model_name), "
            f"not {robot.name!r}, which is planned",
            file=sys.stderr,
        )


def write_run(result, robot, folder: Path, *, html: bool) -> list[Path]:
    """Write path.json (and the timed files, and replay.html) into a staging folder inside
    ``folder``, then rename each into place: an interrupted or failed write leaves none of
    them, and the previous run's files as they were. Once renamed, the previous run's files
    this run did not write (``_RUN_FILES``: an old replay or trajectory) are removed, so no
    older result stays beside the new one. Returns the paths written, path.json first."""
    import shutil

    stage = folder / f".wosmanip-{os.getpid()}.partial"
    try:
        stage.mkdir(parents=True, exist_ok=True)
        files = [result.to_json(stage / "path.json")]
        if result.trajectory is not None:
            files += write_timed(result, robot, stage)
        if html:
            from ..replay import write_replay

            files.append(write_replay(result, stage / "replay.html"))
        final = []
        for f in files:
            os.replace(f, folder / f.name)
            final.append(folder / f.name)
        for name in _RUN_FILES:
            if name not in {f.name for f in final}:
                (folder / name).unlink(missing_ok=True)
        return final
    except OSError as exc:
        raise UsageError(f"cannot write {folder}: {exc}") from exc
    finally:
        shutil.rmtree(stage, ignore_errors=True)
