# SPDX-License-Identifier: GPL-3.0-or-later
"""Data-only snapshot files (gipsy_cosim.statefile): every bit back, and nothing but data read."""

from __future__ import annotations

import dataclasses
import pickle
import zipfile

import numpy as np
import pytest

from gipsy_cosim import statefile


@dataclasses.dataclass
class _State:
    time: float
    forces: tuple | None = None


class _Boom:
    """A pickle that would create a file when loaded."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def test_a_snapshot_comes_back_bit_for_bit(tmp_path):
    tree = {
        "x": np.array([0.1, np.nan, -np.inf, 5e-324]),
        "ints": np.arange(6, dtype=np.intc).reshape(2, 3),
        "scalar": np.float64(1 / 3),
        "plain": 1 / 3,
        "big": 2**80,
        "key": (("a", "b"), (b"\x00\x01",)),
        "state": _State(0.25, (np.ones(2), np.zeros((0, 3)))),
        "nums": {3: "three", "$odd": None},
        "nested": [[{"v": None}], True, "s"],
    }
    statefile.dump(tree, tmp_path / "s.npz")
    back = statefile.load(tmp_path / "s.npz")
    assert back["x"].tobytes() == tree["x"].tobytes() and back["ints"].dtype == np.intc
    assert type(back["scalar"]) is np.float64 and back["scalar"] == tree["scalar"]
    assert back["plain"] == tree["plain"] and back["big"] == 2**80
    assert back["key"] == tree["key"]  # tuples stay tuples, bytes stay bytes (a quasi-Newton key)
    assert back["state"].time == 0.25 and np.array_equal(back["state"].forces[0], np.ones(2))
    assert back["nums"] == {3: "three", "$odd": None} and back["nested"] == tree["nested"]
    with pytest.raises(FileExistsError):  # never written over (nor through a link)
        statefile.dump(tree, tmp_path / "s.npz")


def test_objects_are_refused_when_written(tmp_path):
    with pytest.raises(TypeError, match="cannot be stored as data"):
        statefile.dump({"f": open}, tmp_path / "a.npz")
    with pytest.raises(TypeError, match="objects"):
        statefile.dump({"a": np.array([open], dtype=object)}, tmp_path / "b.npz")


def test_a_file_that_would_run_code_is_refused_and_nothing_runs(tmp_path):
    marker = tmp_path / "ran"
    evil = pickle.dumps({"particles": _Boom(marker)})
    (tmp_path / "p.npz").write_bytes(evil)
    with pytest.raises(statefile.StateFileError, match="not a data-only snapshot"):
        statefile.load(tmp_path / "p.npz")
    # an npz whose member is a pickled object array
    np.savez(tmp_path / "o.npz", tree=np.frombuffer(b'{"$a": 0}', np.uint8), a0=np.array([_Boom(marker)]))
    with pytest.raises(statefile.StateFileError, match="Object arrays"):
        statefile.load(tmp_path / "o.npz")
    assert not marker.exists()


@pytest.mark.parametrize(
    ("tree", "why"),
    [
        (b'{"$a": 7}', "does not hold"),
        (b'{"$x": 1}', "unknown tag"),
        (b"[" * 100_000, "JSON|deeply"),
        (b'{"$d": [[1]]}', "pairs"),
    ],
)
def test_a_file_of_the_wrong_structure_is_refused(tmp_path, tree, why):
    np.savez(tmp_path / "w.npz", tree=np.frombuffer(tree, np.uint8))
    with pytest.raises(statefile.StateFileError, match=why):
        statefile.load(tmp_path / "w.npz")


def test_compressed_members_and_links_are_refused(tmp_path):
    np.savez_compressed(tmp_path / "c.npz", tree=np.frombuffer(b"{}", np.uint8))
    with zipfile.ZipFile(tmp_path / "c.npz") as z:
        assert z.infolist()[0].compress_type != zipfile.ZIP_STORED
    with pytest.raises(statefile.StateFileError, match="compressed"):
        statefile.load(tmp_path / "c.npz")
    statefile.dump({}, tmp_path / "ok.npz")
    (tmp_path / "link.npz").symlink_to(tmp_path / "ok.npz")
    with pytest.raises(statefile.StateFileError, match="not a regular file"):
        statefile.load(tmp_path / "link.npz")
