"""Reading restitution data files: every malformed or non-physical row is an error naming its line."""

import io

import numpy as np
import pytest

import jaxcontact as jc


def _write(tmp_path, text, name="data.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_reads_comments_header_and_sigma(tmp_path):
    path = _write(
        tmp_path, "# generated from Table 3\n\nv0,restitution,sigma\n0.8,0.9,0.01\n 1.6 , 0.8 , 0.02\n"
    )
    data = jc.load_restitution(path)
    np.testing.assert_array_equal(data.v0, [0.8, 1.6])
    np.testing.assert_array_equal(data.restitution, [0.9, 0.8])
    np.testing.assert_array_equal(data.sigma, [0.01, 0.02])
    assert data.comments == ("generated from Table 3",)


def test_round_trip_with_write_restitution(tmp_path):
    buf = io.StringIO()
    v0, e = np.array([0.5, 1.0, 2.0]), np.array([0.95, 0.9, 0.8])
    jc.write_restitution(buf, v0, e, comments=["not measured"])
    data = jc.load_restitution(_write(tmp_path, buf.getvalue()))
    np.testing.assert_array_equal(data.v0, v0)
    np.testing.assert_array_equal(data.restitution, e)
    assert data.sigma is None and data.comments == ("not measured",)


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "empty file"),
        ("# only a comment\n", "empty file"),
        ("v0,restitution\n", "no data rows"),
        ("velocity,e\n1,0.9\n", ":1: the header must be"),
        ("v0,restitution\n1,0.9\n2\n", ":3: expected 2 fields, got 1"),
        ("v0,restitution\n1,0.9,0.1\n", ":2: expected 2 fields, got 3"),
        ("v0,restitution\n1,abc\n", ":2: restitution is not a number: 'abc'"),
        ("v0,restitution\nnan,0.9\n", ":2: v0 must be finite"),
        ("v0,restitution\n1,inf\n", ":2: restitution must be finite"),
        ("v0,restitution\n0,0.9\n", ":2: v0 must be finite and > 0"),
        ("v0,restitution\n-1,0.9\n", ":2: v0 must be finite and > 0"),
        ("v0,restitution\n1,1.01\n", ":2: restitution must be in [0, 1]"),
        ("v0,restitution\n1,-0.1\n", ":2: restitution must be in [0, 1]"),
        ("# c\nv0,restitution,sigma\n1,0.9,0\n", ":3: sigma must be finite and > 0"),
    ],
)
def test_malformed_files_name_the_line(tmp_path, text, message):
    path = _write(tmp_path, text)
    with pytest.raises(ValueError) as info:
        jc.load_restitution(path)
    assert message in str(info.value)
    assert str(path) in str(info.value)


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such data file"):
        jc.load_restitution(tmp_path / "nope.csv")


def test_bundled_example_is_labelled_generated():
    import pathlib

    path = pathlib.Path(__file__).parent.parent / "data" / "example_LCS_on_SS_generated_from_table3.csv"
    data = jc.load_restitution(path)
    assert data.v0.size == 12 and data.sigma is not None
    assert data.comments[0].startswith("GENERATED, NOT MEASURED")
