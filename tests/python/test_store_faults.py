"""Faults a results store must survive (issue 10): a concurrent --overwrite, a
store replaced under a run, damaged files, a kill during creation, two runs
creating one store. Each goes through the `viscorough` command (in this
process, or a second real one), as a user meets it.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import viscorough.store as store_module
from viscorough.cli import main
from viscorough.store import ResultStore, StoreBusyError, StoreDamagedError, \
    StoreWarning, open_results
from viscorough.study import Study

TINY = Path(__file__).parent / "data" / "tiny_study.toml"
# What a recomputed (or copied) case reproduces bit for bit; timings and the
# solver-call count differ (a copy records 0).
STABLE = ("work", "cycles", "work_max", "omega_max", "peak_at_edge",
          "search_converged", "search_omega", "search_work", "wavelength", "status",
          "h_rms", "m2", "hurst", "seed", "omega")

# A second process that holds a store's lock until killed.
HOLD_LOCK = textwrap.dedent("""
    import sys, time
    from viscorough.store import ResultStore
    from viscorough.study import Study
    store = ResultStore.open(sys.argv[1], Study.from_toml(sys.argv[2]))
    with store.lock():
        print("holding", flush=True)
        time.sleep(600)
""")


def viscorough(capsys, *args) -> tuple:
    """`viscorough ARGS` in this process: (exit status, stdout, stderr)."""
    capsys.readouterr()
    status = main([str(arg) for arg in args])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def study_with(tmp_path: Path, name: str, **replacements) -> Path:
    """The tiny study file with `key = old` lines replaced by `key = new`."""
    text = TINY.read_text()
    for key, (old, new) in replacements.items():
        text = text.replace(f"{key} = {old}", f"{key} = {new}")
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished store of the tiny study (kept intact: tests damage copies)."""
    path = tmp_path_factory.mktemp("finished") / "r.zarr"
    assert main(["run", str(TINY), "-o", str(path), "--serial", "--no-progress"]) == 0
    return path


def assert_same_results(path: Path, reference: Path) -> None:
    ds, expected = open_results(path), open_results(reference)
    for name in STABLE:
        np.testing.assert_array_equal(ds[name].values, expected[name].values,
                                      err_msg=name)


# ----------------------------------------------------------------------------
# Damaged files: refused by figures and export, recomputed by run

def _truncate(file: Path) -> None:
    file.write_bytes(file.read_bytes()[:10])


def _junk(file: Path) -> None:
    file.write_bytes(bytes(range(256)) * 2)  # no blosc header: cannot be decoded


def _swap(file: Path) -> None:
    # A chunk that decodes, of another case: wrong data no decoder can catch.
    shutil.copyfile(file.parent / "0.0.0", file)


# kind: (file damaged, (point, realization) or None for a coordinate, how)
DAMAGE = {
    "deleted W~ chunk": ("work/0.1.0", (0, 1), Path.unlink),
    "deleted cycles chunk": ("cycles/2.0.0", (2, 0), Path.unlink),
    "truncated chunk": ("work_max/1.0", (1, 0), _truncate),
    "junk chunk": ("search_work/2.1.0", (2, 1), _junk),
    "chunk of another case": ("work/1.1.0", (1, 1), _swap),
    "deleted coordinate": ("omega/0", None, Path.unlink),
    "checksums of another case": ("checksum/1.0.0", (1, 0), _swap),
}


@pytest.fixture(params=list(DAMAGE))
def damaged(request, finished, tmp_path) -> tuple:
    """(a damaged copy of the finished store, the file damaged, its case)."""
    file, case, damage = DAMAGE[request.param]
    path = tmp_path / "r.zarr"
    shutil.copytree(finished, path)
    damage(path / file)
    return path, file, case


def test_damaged_store_is_refused_by_figures_and_export(damaged, tmp_path, capsys):
    path, file, case = damaged
    where = f"point {case[0]}, realization {case[1]}: " if case else ""
    for command in (["figures", path, "-o", tmp_path / "figs"],
                    ["export", path, tmp_path / "r.csv"],
                    ["export", path, tmp_path / "r.nc"]):
        status, out, err = viscorough(capsys, *command)
        assert status == 1, (command, out, err)
        assert f"{path} is damaged" in err and f"{where}{file}" in err, err
        assert "Traceback" not in err
    assert not (tmp_path / "r.csv").exists() and not (tmp_path / "r.nc").exists()
    assert not list((tmp_path / "figs").glob("*.png"))
    with pytest.raises(StoreDamagedError, match=file):
        open_results(path)


def test_damaged_cases_are_recomputed_by_run(damaged, finished, capsys):
    path, file, case = damaged
    status, out, err = viscorough(capsys, "run", TINY, "-o", path, "--serial",
                                  "--no-progress")
    assert status == 0, err
    assert "6 of 6 cases" in out
    if case:
        assert "1 finished case(s) failed verification and are recomputed" in err
        assert f"point {case[0]}, realization {case[1]}: {file}" in err
    else:
        assert f"coordinate(s) {file.split('/')[0]} were damaged and are rewritten" \
            in err
    assert_same_results(path, finished)
    # Nothing left to recompute: a second run is silent.
    status, out, err = viscorough(capsys, "run", TINY, "-o", path, "--serial",
                                  "--no-progress")
    assert status == 0 and "note" not in err


@pytest.mark.parametrize("damage, message", [
    (Path.unlink, "its consolidated metadata {file} are missing"),
    (_truncate, "{file} cannot be read (JSONDecodeError"),
])
def test_damaged_consolidated_metadata_is_a_sentence(finished, tmp_path, capsys,
                                                    damage, message):
    path = tmp_path / "r.zarr"
    shutil.copytree(finished, path)
    damage(path / ".zmetadata")
    for command in (["run", TINY, "-o", path, "--serial", "--no-progress"],
                    ["figures", path, "-o", tmp_path / "figs"],
                    ["export", path, tmp_path / "r.csv"]):
        status, out, err = viscorough(capsys, *command)
        assert status == 1, (command, out, err)
        assert f"{path} is damaged: " + message.format(file=path / ".zmetadata") \
            in err, err
        assert "Traceback" not in err


def test_store_format_1_is_read_with_a_note(finished, tmp_path, capsys):
    """A store written before the checksums (format 1) still opens, with a note;
    the checks that need no checksum still refuse a deleted chunk."""
    path = tmp_path / "r.zarr"
    shutil.copytree(finished, path)
    shutil.rmtree(path / "checksum")
    consolidated = json.loads((path / ".zmetadata").read_text())
    metadata = consolidated["metadata"]
    del metadata["checksum/.zarray"], metadata["checksum/.zattrs"]
    for attrs in (metadata[".zattrs"],):
        attrs["store_format"] = 1
        del attrs["store_id"]
    (path / ".zmetadata").write_text(json.dumps(consolidated))
    (path / ".zattrs").write_text(json.dumps(metadata[".zattrs"]))

    status, out, err = viscorough(capsys, "export", path, tmp_path / "r.csv")
    assert status == 0, err
    assert "note:" in err and "store format 1, without per-case checksums" in err
    (path / "work" / "0.1.0").unlink()
    status, out, err = viscorough(capsys, "export", path, tmp_path / "again.csv")
    assert status == 1 and "point 0, realization 1: work/0.1.0 is missing" in err
    status, out, err = viscorough(capsys, "run", TINY, "-o", path, "--serial",
                                  "--no-progress")
    assert status == 0, err
    assert "1 finished case(s) failed verification" in err
    with pytest.warns(StoreWarning, match="store format 1"):
        assert_same_results(path, finished)


def test_resume_by_another_version_is_noted(finished, tmp_path, capsys):
    """The fingerprint covers every setting, not the code: a run resuming cases
    stored by another viscorough version says so."""
    path = tmp_path / "r.zarr"
    shutil.copytree(finished, path)
    consolidated = json.loads((path / ".zmetadata").read_text())
    consolidated["metadata"][".zattrs"]["viscorough_version"] = "0.0.1"
    (path / ".zmetadata").write_text(json.dumps(consolidated))
    (path / "work" / "0.1.0").unlink()  # something to resume
    status, out, err = viscorough(capsys, "run", TINY, "-o", path, "--serial",
                                  "--no-progress")
    assert status == 0, err
    assert f"{path} was created by viscorough 0.0.1, and this is" in err


# ----------------------------------------------------------------------------
# Concurrent runs

@pytest.mark.slow
def test_overwrite_is_refused_while_a_run_writes(tmp_path, capsys):
    """`run --overwrite` of a changed study while a first run writes the store
    (a second real process) is refused; the store holds the first study only."""
    slow = study_with(tmp_path, "slow.toml", steps_per_cycle=(16, 512))
    changed = study_with(tmp_path, "changed.toml", steps_per_cycle=(16, 256))
    path = tmp_path / "o.zarr"
    with subprocess.Popen([sys.executable, "-m", "viscorough", "run", str(slow),
                           "-o", str(path), "--serial", "--no-progress"],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          text=True) as first:
        try:
            lock = path / "viscorough.lock"
            deadline = time.monotonic() + 120
            while first.poll() is None and time.monotonic() < deadline:
                if lock.is_file() and lock.read_text().split()[:1] == [str(first.pid)]:
                    break
                time.sleep(0.02)
            assert first.poll() is None, "the first run ended before the test started"
            store_id = open_results(path).attrs.get("store_id")
            status, out, err = viscorough(capsys, "run", changed, "-o", path,
                                          "--overwrite", "--serial", "--no-progress")
            assert status == 1, out + err
            assert f"in use by process {first.pid}" in err
            _, first_err = first.communicate(timeout=300)
        finally:
            if first.poll() is None:
                first.kill()
    assert first.returncode == 0, first_err
    # Every case's checksum binds it to the study it was written for.
    ds = open_results(path)
    assert ds.attrs["study_fingerprint"] == Study.from_toml(slow).fingerprint()
    assert ds.attrs.get("store_id") == store_id
    assert np.all(ds["status"] == 1)


def test_a_store_replaced_after_it_was_opened_is_not_written(tmp_path):
    """Between ResultStore.open and lock (run_study's order), another run may
    replace the store (--overwrite): the first run must not write into it."""
    study = Study.from_toml(TINY)
    other = study.replace(seed=8)
    path = tmp_path / "r.zarr"
    first = ResultStore.open(path, study)
    ResultStore.open(path, other, overwrite=True)
    with pytest.raises(StoreBusyError, match="replaced by another run"):
        with first.lock():
            pass
    # Replaced by a new store of the same study: not the store that was opened.
    first = ResultStore.open(path, other)
    shutil.rmtree(path)
    ResultStore.open(path, other)
    with pytest.raises(StoreBusyError, match="replaced by another run"):
        with first.lock():
            pass
    shutil.rmtree(path)
    with pytest.raises(StoreBusyError, match="was removed"):
        with first.lock():
            pass
    assert not path.exists()


def test_a_live_run_keeps_its_store(tmp_path):
    """While a live process (a second one) holds the store, another run neither
    removes its writes in progress nor deletes the store (--overwrite); once it
    is killed (kill -9), its lock is taken over."""
    study = Study.from_toml(TINY)
    path = tmp_path / "r.zarr"
    ResultStore.open(path, study)
    log = tmp_path / "holder.log"
    with log.open("w") as stderr, subprocess.Popen(
            [sys.executable, "-c", HOLD_LOCK, str(path), str(TINY)],
            stdout=subprocess.PIPE, stderr=stderr, text=True) as holder:
        try:
            assert holder.stdout.readline().strip() == "holding", log.read_text()
            partial = path / "work" / "0.0.0.deadbeef.partial"
            partial.write_bytes(b"a write in progress")
            busy = f"in use by process {holder.pid}"
            with pytest.raises(StoreBusyError, match=busy):
                with ResultStore.open(path, study).lock():
                    pass
            assert partial.exists()
            with pytest.raises(StoreBusyError, match=busy):
                ResultStore.open(path, study.replace(seed=8), overwrite=True)
            assert open_results(path).attrs["study_fingerprint"] == study.fingerprint()
        finally:
            holder.kill()  # kill -9
    with ResultStore.open(path, study).lock():
        assert not partial.exists()


@pytest.mark.parametrize("same_study", [True, False])
def test_two_runs_creating_one_store(tmp_path, monkeypatch, capsys, same_study):
    """Another run creates the store while this one creates it too (it wins the
    rename): this run resumes that store if it holds the same study, and is
    refused with a sentence if not."""
    path = tmp_path / "c.zarr"
    study = Study.from_toml(TINY)
    other = study if same_study else study.replace(seed=8)
    real = store_module._empty_dataset

    def other_run_first(*args):
        monkeypatch.setattr(store_module, "_empty_dataset", real)
        ResultStore.open(path, other)
        return real(*args)

    monkeypatch.setattr(store_module, "_empty_dataset", other_run_first)
    status, out, err = viscorough(capsys, "run", TINY, "-o", path, "--serial",
                                  "--no-progress")
    if same_study:
        assert status == 0, err
        assert "6 of 6 cases" in out
    else:
        assert status == 1
        assert f"{path} holds the results of a different study" in err
        assert "seed: 8 -> 7" in err and "Traceback" not in err
    assert open_results(path).attrs["study_fingerprint"] == other.fingerprint()
    assert not list(tmp_path.glob(".c.zarr.*"))


# ----------------------------------------------------------------------------
# A kill during creation

CREATE_THEN_HANG = textwrap.dedent("""
    import sys, time
    import xarray as xr
    write = xr.Dataset.to_zarr
    def write_then_hang(self, *args, **kwargs):
        write(self, *args, **kwargs)
        print("written", flush=True)
        time.sleep(600)
    xr.Dataset.to_zarr = write_then_hang
    from viscorough.cli import main
    main(sys.argv[1:])
""")


def test_creation_killed_leaves_nothing_behind(tmp_path, capsys):
    """A run killed while it creates the store leaves its temporary folder; the
    next run removes it, but not that of a creation still in progress."""
    path = tmp_path / "c.zarr"
    log = tmp_path / "creator.log"
    with log.open("w") as stderr, subprocess.Popen(
            [sys.executable, "-c", CREATE_THEN_HANG, "run", str(TINY), "-o", str(path),
             "--serial", "--no-progress"], stdout=subprocess.PIPE, stderr=stderr,
            text=True) as creator:
        try:
            assert creator.stdout.readline().strip() == "written", log.read_text()
            [temporary] = tmp_path.glob(".c.zarr.*.creating")
            status, out, err = viscorough(capsys, "run", TINY, "-o", path, "--serial",
                                          "--no-progress")
            assert status == 0, err
            assert temporary.is_dir()  # its creator is alive
        finally:
            creator.kill()  # kill -9
    # And one that an older viscorough left (no lock file beside it).
    older = tmp_path / ".c.zarr.0123456789abcdef0123456789abcdef.creating"
    shutil.copytree(temporary, older)
    status, out, err = viscorough(capsys, "run", TINY, "-o", path, "--serial",
                                  "--no-progress")
    assert status == 0, err
    assert not list(tmp_path.glob(".c.zarr.*"))
