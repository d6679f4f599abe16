"""Reading a model zip's container safely: which members, how large, read within limits.

A model zip (stable-baselines3's ``model.zip`` plus ``uavmulti.json``) is checked before any
member is decompressed: the file's size, a small central directory (from the end record, before
:mod:`zipfile` parses it), the archive starting at byte 0 (a truncated file can expose a zip
stored inside it), only the expected member names, once each, no encryption, and every
member's declared size within :data:`MAX_MODEL_BYTES` (:data:`MAX_METADATA_BYTES` for
``uavmulti.json``), their sum too. A member is then read up to its declared size and one byte
more, so one that decompresses to more than its header says is refused while it is read.
Every refusal is a one-line :class:`ModelFileError` naming the file. Used by
:mod:`uavmulti.rl.loader`; see ``docs/security.md``. The names of the members (and the metadata
layout version) are defined here, at the bottom of the model modules: :mod:`uavmulti.rl.artifacts`
writes what :mod:`uavmulti.rl.loader` reads, and both import them from here.
"""

from __future__ import annotations

import lzma
import struct
import zipfile
import zlib
from collections import Counter
from pathlib import Path

from .learners import MARL_ALGOS, SB3_PPO

__all__ = [
    "METADATA_NAME",
    "METADATA_FORMAT",
    "ModelFileError",
    "MAX_MODEL_BYTES",
    "MAX_METADATA_BYTES",
    "MARL_KINDS",
    "PPO_KINDS",
    "MAX_NETWORK_PARAMETERS",
    "MODEL_KINDS",
    "MODEL_MEMBERS",
    "WEIGHTS_NAME",
    "fail",
    "open_model_zip",
    "read_member",
]

#: Name of the metadata file inside a model zip (written by :mod:`uavmulti.rl.artifacts`).
METADATA_NAME = "uavmulti.json"
#: The metadata's ``kind`` of a model by the learner that trained it (``TrainConfig.algo``).
MODEL_KINDS = (
    {"dqn": "uavmulti-dqn"}
    | {algo: f"uavmulti-{algo}" for algo in SB3_PPO}
    | {
        # BenchMARL's learners (:mod:`uavmulti.rl.marl`): one shared network, ``marl_network``
        algo: f"uavmulti-{algo}"
        for algo in MARL_ALGOS
    }
)
#: The kinds of the PPO learners' models (an actor-critic: :func:`uavmulti.rl.loader.load_ppo_model`).
PPO_KINDS = frozenset(MODEL_KINDS[a] for a in SB3_PPO)
#: The kinds of BenchMARL's learners' models (:mod:`uavmulti.rl.marl_loader`).
MARL_KINDS = frozenset(MODEL_KINDS[a] for a in MARL_ALGOS)
#: Version of the metadata layout (fields added later are optional: a reader must not need them).
METADATA_FORMAT = 1
#: Largest model file, largest decompressed member, largest sum of decompressed members.
MAX_MODEL_BYTES = 256 * 2**20
#: Largest ``uavmulti.json``.
MAX_METADATA_BYTES = 2**20
#: Most parameters the network named by a model's metadata may have (2**25, about 33.5 M: the
#: Q-network and its target network in float32 fill the 256 MiB a weights member may hold;
#: the presets' networks have under a million).
MAX_NETWORK_PARAMETERS = 2**25
#: The network's tensors.
WEIGHTS_NAME = "policy.pth"
#: Members a model zip may hold (SB3's and ours); only the metadata and the weights are read.
MODEL_MEMBERS = frozenset(
    (METADATA_NAME, WEIGHTS_NAME, "data", "policy.optimizer.pth", "pytorch_variables.pth")
    + ("_stable_baselines3_version", "system_info.txt")
)
_COMPRESSION = {zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED, zipfile.ZIP_BZIP2, zipfile.ZIP_LZMA}
# what a damaged zip member can raise while it is decompressed
_READ_ERRORS = (zipfile.BadZipFile, EOFError, OSError, zlib.error, lzma.LZMAError) + (
    NotImplementedError,
    RuntimeError,
    ValueError,
    struct.error,
)
_END_RECORD = 22  # bytes of a zip's end-of-central-directory record


class ModelFileError(ValueError):
    """A file that is not a loadable model; the message is one line naming the file."""


def fail(path: Path, what: str) -> ModelFileError:
    """The one-line error ``model <path>: <what>`` (whitespace folded, at most 400 characters)."""
    text = " ".join(str(what).split())
    return ModelFileError(f"model {path}: {text if len(text) <= 400 else text[:397] + '...'}")


def _check_end_record(path: Path) -> None:
    """The zip's end record, before :mod:`zipfile` parses the directory: a handful of members
    in a small directory (a crafted directory of millions of entries would cost gigabytes)."""
    with path.open("rb") as fh:
        fh.seek(max(0, path.stat().st_size - (_END_RECORD + 2**16)))
        tail = fh.read()
    at = tail.rfind(b"PK\x05\x06")
    if at < 0 or len(tail) - at < _END_RECORD:
        return  # zipfile says what is wrong
    entries, dir_size = struct.unpack_from("<HI", tail, at + 10)
    if entries > 2 * len(MODEL_MEMBERS) or dir_size > MAX_METADATA_BYTES:
        raise fail(path, f"not a model zip (a directory of {entries} members, {dir_size} bytes)")


def open_model_zip(path: Path) -> zipfile.ZipFile:
    """``path`` opened as a zip whose directory passed every check above (the caller closes it)."""
    if not path.is_file():
        raise fail(path, "no such file")
    size = path.stat().st_size
    if size > MAX_MODEL_BYTES:
        raise fail(path, f"file of {size} bytes, over the {MAX_MODEL_BYTES} bytes a model may have")
    _check_end_record(path)
    try:
        zf = zipfile.ZipFile(path)
    except _READ_ERRORS as exc:
        raise fail(path, f"not a model zip (truncated or not a zip file: {exc})") from None
    try:
        _check_directory(zf, path)
    except BaseException:
        zf.close()
        raise
    return zf


def _check_directory(zf: zipfile.ZipFile, path: Path) -> None:
    """Members: only the expected names, once each, plain compression, sizes within limits."""
    infos = zf.infolist()
    # a model zip starts at byte 0; an archive found further in is another zip stored inside a
    # truncated file (SB3 stores the weights, themselves zips, uncompressed) or has data before it
    if not infos or min(i.header_offset for i in infos) != 0:
        raise fail(path, "not a model zip (truncated, or data before the archive)")
    names = [i.filename for i in infos]
    for name in names:
        if name not in MODEL_MEMBERS:
            raise fail(path, f"unexpected member {name!r} (a model holds only {_members()})")
    dup = sorted(n for n, k in Counter(names).items() if k > 1)
    if dup:
        raise fail(path, f"member {dup[0]!r} appears more than once")
    for required in (METADATA_NAME, WEIGHTS_NAME):
        if required not in names:
            raise fail(path, f"not a uavmulti model (no {required} inside)")
    total = 0
    for info in infos:
        if info.flag_bits & 0x1:
            raise fail(path, f"member {info.filename!r} is encrypted")
        if info.compress_type not in _COMPRESSION:
            raise fail(
                path, f"member {info.filename!r}: unsupported compression {info.compress_type}"
            )
        limit = MAX_METADATA_BYTES if info.filename == METADATA_NAME else MAX_MODEL_BYTES
        if info.file_size > limit:
            raise fail(
                path,
                f"member {info.filename!r} decompresses to {info.file_size} bytes, over the "
                f"limit of {limit}",
            )
        total += info.file_size
    if total > MAX_MODEL_BYTES:
        raise fail(
            path, f"members decompress to {total} bytes in all, over the limit of {MAX_MODEL_BYTES}"
        )


def _members() -> str:
    return ", ".join(sorted(MODEL_MEMBERS))


def read_member(zf: zipfile.ZipFile, name: str, path: Path) -> bytes:
    """The bytes of member ``name``; never more than its declared size (checked above) + 1."""
    info = zf.getinfo(name)
    try:
        with zf.open(info) as fh:
            data = fh.read(info.file_size + 1)
    except _READ_ERRORS as exc:
        raise fail(path, f"member {name!r} is damaged or truncated ({exc})") from None
    if len(data) != info.file_size:
        raise fail(
            path,
            f"member {name!r} decompresses to {'more' if len(data) > info.file_size else 'less'} "
            f"than the {info.file_size} bytes its header declares",
        )
    return data
