"""The pmmkit program's allocator settings (pmmkit._malloc): glibc's mallopt where it is
glibc and the user has not set malloc's variables, nothing anywhere else."""

from __future__ import annotations

import subprocess
import sys

import pytest

from pmmkit import _malloc


class _FakeLibc:
    def __init__(self, glibc=True, ok=1):
        self.calls = []
        self.ok = ok
        if glibc:
            self.gnu_get_libc_version = lambda: b"2.99"

    def mallopt(self, param, value):
        self.calls.append((param, value))
        return self.ok


def _loader(lib):
    def load(name):
        assert name is None  # the process's own C library
        return lib
    return load


def test_glibc_gets_both_thresholds(monkeypatch):
    monkeypatch.setattr(sys, "platform", "linux")
    lib = _FakeLibc()
    assert _malloc.tune_allocator({}, loader=_loader(lib)) is True
    assert lib.calls == [(-3, 32 * 2 ** 20), (-1, 64 * 2 ** 20)]


def test_no_op_without_glibc(monkeypatch):
    monkeypatch.setattr(sys, "platform", "linux")
    lib = _FakeLibc(glibc=False)  # e.g. musl: a C library without gnu_get_libc_version
    assert _malloc.tune_allocator({}, loader=_loader(lib)) is False
    assert lib.calls == []

    def missing(name):
        raise OSError("no C library")
    assert _malloc.tune_allocator({}, loader=missing) is False


@pytest.mark.parametrize("platform", ["darwin", "win32"])
def test_no_op_off_linux(monkeypatch, platform):
    monkeypatch.setattr(sys, "platform", platform)
    lib = _FakeLibc()
    assert _malloc.tune_allocator({}, loader=_loader(lib)) is False
    assert lib.calls == []


@pytest.mark.parametrize("env", [{"MALLOC_TRIM_THRESHOLD_": "65536"},
                                 {"MALLOC_MMAP_THRESHOLD_": "131072"},
                                 {"GLIBC_TUNABLES": "glibc.malloc.trim_threshold=0"},
                                 {"PMMKIT_MALLOC": "default"}])
def test_the_users_settings_stand(monkeypatch, env):
    monkeypatch.setattr(sys, "platform", "linux")
    lib = _FakeLibc()
    assert _malloc.tune_allocator(env, loader=_loader(lib)) is False
    assert lib.calls == []


def test_a_refused_mallopt_is_reported(monkeypatch):
    monkeypatch.setattr(sys, "platform", "linux")
    lib = _FakeLibc(ok=0)
    assert _malloc.tune_allocator({}, loader=_loader(lib)) is False


def test_only_the_program_tunes_its_allocator(monkeypatch):
    # main(argv) called from Python leaves the caller's allocator alone
    called = []
    monkeypatch.setattr(_malloc, "tune_allocator", lambda *a, **k: called.append(1))
    from pmmkit.cli import main

    with pytest.raises(SystemExit):
        main(["--version"])
    assert main(["inspect", "--definitely-not-an-option"]) == 2
    assert called == []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_the_real_call_in_a_fresh_process():
    code = ("import os; os.environ.pop('MALLOC_TRIM_THRESHOLD_', None); "
            "from pmmkit._malloc import tune_allocator, _glibc; "
            "print(tune_allocator({}) == (_glibc() is not None))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "True"
