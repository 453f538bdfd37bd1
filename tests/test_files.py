"""Output files are written whole or not at all (`jaxcontact._util.files.write_atomic`)."""

import pytest

from jaxcontact._util.files import write_atomic


def test_an_interrupted_write_leaves_no_file_and_keeps_the_old_one(tmp_path):
    path = tmp_path / "out" / "table.csv"

    def fails_halfway(f):
        f.write("v0,restitution\n1.0,")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_atomic(path, fails_halfway)
    assert list(tmp_path.rglob("*")) == [path.parent]  # no file, no temporary left behind
    write_atomic(path, lambda f: f.write("old\n"))
    with pytest.raises(KeyboardInterrupt):
        write_atomic(path, fails_halfway)
    assert path.read_text() == "old\n" and sorted(path.parent.iterdir()) == [path]
