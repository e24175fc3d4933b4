"""Nothing half-written: every output goes to a temporary file beside it, then is renamed.

A write that fails (or is interrupted) midway leaves the old file, if any, exactly as it was,
and no temporary file behind (the command line turns SIGTERM and SIGHUP into exceptions for that). A
process killed outright (SIGKILL) cannot clean up: its old
file is still intact and the only leftover is the hidden temporary ``.NAME.*.tmp``, never a
partial file under the final name.
"""

from __future__ import annotations

import ast
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import apfnav
from apfnav import builtin, simulate
from apfnav.io import atomic

SRC = Path(apfnav.__file__).parent
OLD = "the old contents\n"


def listing(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


def test_a_write_replaces_the_file_and_leaves_nothing_else(tmp_path: Path) -> None:
    out = tmp_path / "deep" / "er" / "result.json"
    atomic.atomic_write_text(out, "new\n")
    assert out.read_text() == "new\n"
    assert listing(out.parent) == ["result.json"]
    atomic.atomic_write_bytes(out, b"\x00\x01")
    assert out.read_bytes() == b"\x00\x01"
    assert listing(out.parent) == ["result.json"]


def test_a_failure_after_partial_output_keeps_the_old_file(tmp_path: Path) -> None:
    out = tmp_path / "figure.png"
    out.write_text(OLD)
    with pytest.raises(OSError, match="disk full"), atomic.atomic_path(out) as tmp:
        tmp.write_bytes(b"\x89PNG half a picture")
        assert tmp.parent == out.parent and tmp.name.startswith(".figure.png.")
        raise OSError("disk full")
    assert out.read_text() == OLD
    assert listing(tmp_path) == ["figure.png"]


def test_a_failing_sync_keeps_the_old_result(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the whole JSON is written to the temporary file, then the disk fails at fsync
    out = tmp_path / "result.json"
    out.write_text(OLD)
    result = simulate(builtin("paper-1"), iterations=3)

    def broken_fsync(fd: int) -> None:
        assert os.fstat(fd).st_size == len(result.to_json().encode())
        raise OSError("I/O error")

    monkeypatch.setattr(atomic.os, "fsync", broken_fsync)
    with pytest.raises(OSError, match="I/O error"):
        result.save(out)
    assert out.read_text() == OLD
    assert listing(tmp_path) == ["result.json"]


WRITER = textwrap.dedent(
    """
    import os, sys, time
    from apfnav.io import atomic
    from apfnav.io.signals import exit_on_signals

    exit_on_signals()  # what the apfnav command does at start-up

    def stall(fd):  # the data is in the temporary file; hang before it is renamed
        print("writing", flush=True)
        time.sleep(60)

    os.fsync = stall
    atomic.atomic_write_text(sys.argv[1], "new contents " * 100_000)
    """
)


@pytest.mark.parametrize(
    "sig",
    [signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGKILL],
    ids=lambda s: signal.Signals(s).name,
)
def test_a_process_killed_mid_write_leaves_the_old_file(tmp_path: Path, sig: int) -> None:
    out = tmp_path / "result.json"
    out.write_text(OLD)
    proc = subprocess.Popen(
        [sys.executable, "-c", WRITER, str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    assert proc.stdout is not None
    assert proc.stdout.readline() == "writing\n"
    temps = [p for p in tmp_path.iterdir() if p.name != "result.json"]
    assert len(temps) == 1 and temps[0].stat().st_size == len("new contents ") * 100_000
    proc.send_signal(sig)
    proc.wait(timeout=30)
    proc.stdout.close()
    assert out.read_text() == OLD
    left = [n for n in listing(tmp_path) if n != "result.json"]
    if sig != signal.SIGKILL:  # KeyboardInterrupt / SystemExit: the temporary file is removed
        assert left == []
    else:  # no clean-up is possible; the leftover is hidden and never the final name
        assert len(left) == 1 and left[0].startswith(".result.json.") and left[0].endswith(".tmp")


# --------------------------------------------------------------------------------------------
# Every output of the package goes through apfnav.io.atomic
# --------------------------------------------------------------------------------------------
_RAW_WRITERS = {"write_text", "write_bytes", "savetxt", "savez", "tofile", "dump"}


def _raw_writes(tree: ast.AST) -> list[str]:
    """Calls that write a file other than through ``apfnav.io.atomic`` (line: call)."""
    found: list[str] = []

    def visit(node: ast.AST, inside_atomic: bool) -> None:
        if isinstance(node, ast.With):
            inside_atomic = inside_atomic or any(
                isinstance(item.context_expr, ast.Call)
                and getattr(
                    item.context_expr.func, "id", getattr(item.context_expr.func, "attr", "")
                )
                == "atomic_path"
                for item in node.items
            )
        if isinstance(node, ast.Call):
            name = getattr(node.func, "id", getattr(node.func, "attr", ""))
            mode = next((k.value for k in node.keywords if k.arg == "mode"), None)
            if name == "open" and len(node.args) > 1:
                mode = node.args[1]
            writes_open = (
                name == "open"
                and isinstance(mode, ast.Constant)
                and any(c in str(mode.value) for c in "wax+")
            )
            if name == "savefig" and _to_memory(node):
                pass  # rendered into an in-memory buffer: no file is written
            elif (writes_open or name in _RAW_WRITERS or name == "savefig") and not inside_atomic:
                found.append(f"{node.lineno}: {name}")
        for child in ast.iter_child_nodes(node):
            visit(child, inside_atomic)

    visit(tree, False)
    return found


def _to_memory(call: ast.Call) -> bool:
    """``savefig(io.BytesIO())`` or ``savefig(buf := io.BytesIO())``."""
    target = call.args[0] if call.args else None
    if isinstance(target, ast.NamedExpr):
        target = target.value
    return isinstance(target, ast.Call) and getattr(
        target.func, "attr", getattr(target.func, "id", "")
    ) in ("BytesIO", "StringIO")


def test_the_checker_sees_raw_writes() -> None:
    sample = textwrap.dedent(
        """
        open(p, "w").write(x)
        Path(p).write_text(x)
        fig.savefig(p)
        with atomic_path(p) as tmp:
            fig.savefig(tmp, format="png")
            open(tmp, "wb").write(b)
        open(p).read()
        fig.savefig(buf := io.BytesIO(), format="svg")
        """
    )
    assert _raw_writes(ast.parse(sample)) == ["2: open", "3: write_text", "4: savefig"]


def test_no_module_writes_a_file_except_through_atomic() -> None:
    offenders = {}
    for path in sorted(SRC.rglob("*.py")):
        if path.name != "atomic.py":
            found = _raw_writes(ast.parse(path.read_text("utf-8")))
            if found:
                offenders[path.name] = found
    assert offenders == {}
