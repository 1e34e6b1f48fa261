"""drivers.dynamixel overrides dynamixel_sdk internals: the pinned SDK range is the one they were
written against, and the installed SDK still has the methods and code they replace.

A new SDK release fails these tests until its source has been re-read against the overrides
(then widen the pin in pyproject.toml and update :data:`SDK_CODE`).
"""

from __future__ import annotations

import hashlib
import inspect
import io
import textwrap
import tokenize
import tomllib
from collections.abc import Callable
from importlib import metadata
from pathlib import Path

import pytest
from dynamixel_sdk import PortHandler, Protocol2PacketHandler
from packaging.requirements import Requirement
from packaging.version import Version

from drivers.dynamixel import MonotonicPortHandler, StuffingPacketHandler

ROOT = Path(__file__).resolve().parents[1]

#: Fingerprints (:func:`code_fingerprint`) of the SDK code the driver copies or relies on, as in
#: dynamixel-sdk 4.0.5 and 4.1.0: ``txPacket`` is copied by StuffingPacketHandler.txPacket, and
#: ``clearPort`` (called by it) must discard stale input - in 4.0.3 it flushed output instead.
SDK_CODE = {
    "Protocol2PacketHandler.txPacket": (Protocol2PacketHandler.txPacket, "c47dec422e002137"),
    "PortHandler.clearPort": (PortHandler.clearPort, "e75c42069a622f67"),
}

_LAYOUT = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENDMARKER}


def code_fingerprint(fn: Callable[..., object]) -> str:
    """First 16 hex digits of the SHA-256 of ``fn``'s source tokens, without comments and layout."""
    source = textwrap.dedent(inspect.getsource(fn))
    tokens = [t.string for t in tokenize.generate_tokens(io.StringIO(source).readline) if t.type not in _LAYOUT]
    return hashlib.sha256(" ".join(tokens).encode()).hexdigest()[:16]


def sdk_requirement() -> Requirement:
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    (req,) = [Requirement(r) for r in data["project"]["dependencies"] if Requirement(r).name == "dynamixel-sdk"]
    return req


def test_sdk_has_an_upper_bound_and_the_installed_sdk_is_inside_it() -> None:
    spec = sdk_requirement().specifier
    assert any(s.operator in ("<", "<=", "==", "~=") for s in spec), f"dynamixel-sdk {spec} has no upper bound"
    assert Version("4.1.0") in spec and Version("4.0.5") in spec
    assert Version("4.2") not in spec and Version("4.0.3") not in spec
    assert Version(metadata.version("dynamixel-sdk")) in spec


@pytest.mark.parametrize("name", sorted(SDK_CODE))
def test_sdk_code_the_driver_copies_is_unchanged(name: str) -> None:
    fn, expected = SDK_CODE[name]
    assert code_fingerprint(fn) == expected, (
        f"dynamixel_sdk's {name} is not the code drivers/dynamixel.py was written against: re-read it"
    )


def signature_mismatch(ours: Callable[..., object], theirs: Callable[..., object]) -> str | None:
    """Why ``ours`` cannot stand in for ``theirs`` (None if it can): the SDK's parameters must come
    first, with the same names and kinds, and any parameter added after them needs a default."""
    a = list(inspect.signature(ours).parameters.values())
    b = list(inspect.signature(theirs).parameters.values())
    if [(p.name, p.kind) for p in a[: len(b)]] != [(p.name, p.kind) for p in b]:
        return f"parameters {[p.name for p in a]} do not start with the SDK's {[p.name for p in b]}"
    extra = [p.name for p in a[len(b) :] if p.default is inspect.Parameter.empty]
    return f"added parameters without a default: {extra}" if extra else None


@pytest.mark.parametrize("cls", [StuffingPacketHandler, MonotonicPortHandler], ids=lambda c: c.__name__)
def test_overrides_match_the_sdk_signatures(cls: type) -> None:
    base = cls.__mro__[1]
    assert base.__module__.startswith("dynamixel_sdk")
    overridden = [n for n, v in vars(cls).items() if callable(v) and hasattr(base, n)]
    assert overridden, f"{cls.__name__} overrides nothing of {base.__name__}"
    bad = {n: why for n in overridden if (why := signature_mismatch(getattr(cls, n), getattr(base, n)))}
    assert bad == {}


def test_signature_check_detects_a_changed_sdk_method() -> None:
    def sdk(self, port, txpacket): ...

    def renamed(self, port, packet): ...

    def extra(self, port, txpacket, timeout): ...

    def compatible(self, port, txpacket, timeout=1.0): ...

    assert signature_mismatch(renamed, sdk) is not None
    assert signature_mismatch(extra, sdk) is not None
    assert signature_mismatch(compatible, sdk) is None
