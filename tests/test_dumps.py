"""granflow.dumps: conventions, edge cases and error messages of the dump reader."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from granflow.analysis.synthetic import SynthFrame, frame_text, write_dump, write_per_frame

import granflow.analysis.dumpindex as dumpindex
from granflow.analysis.dumps import DumpSeries, describe_paths, read_frames
from granflow.core.errors import DumpError

LO, HI = (-0.02, -0.01, 0.0), (0.02, 0.03, 0.08)


def make_frames(counts=(5, 9, 0, 3), seed=1, tilt=None, time=False) -> list[SynthFrame]:
    rng = np.random.default_rng(seed)
    out = []
    for k, n in enumerate(counts):
        lo, hi = np.array(LO), np.array(HI)
        p = lo + rng.random((n, 3)) * (hi - lo)
        data = {"id": rng.permutation(np.arange(1, 5000))[:n].astype(float), "type": np.ones(n),
                "x": p[:, 0], "y": p[:, 1], "z": p[:, 2], "vx": rng.normal(size=n),
                "radius": np.full(n, 0.001), "mass": np.full(n, 1e-5)}
        out.append(SynthFrame(1000 * k, data, LO, HI, tilt=tilt, time=0.02 * k if time else None))
    return out


def assert_same(frame, synth: SynthFrame, tol=1e-9):
    assert frame.timestep == synth.timestep
    assert frame.natoms == synth.natoms
    for name, col in synth.data.items():
        np.testing.assert_allclose(frame.column(name), col, atol=tol, rtol=0)


def test_multi_frame_file_round_trip(tmp_path):
    frames = make_frames()
    p = write_dump(tmp_path / "dump.all", frames)
    s = DumpSeries(p)
    assert len(s) == 4
    assert list(s.natoms) == [5, 9, 0, 3]
    assert list(s.timesteps) == [0, 1000, 2000, 3000]
    for fr, syn in zip(s, frames):
        assert_same(fr, syn)
        assert fr.box.lo == LO and fr.box.hi == HI and fr.box.tilt is None
        assert fr.box.boundary == ("pp", "pp", "ff")
        assert fr.coords == "x"
    assert s[-1].timestep == 3000
    assert len(s[1:3]) == 2 and s[1:3][0].timestep == 1000


def test_gzip_equals_plain(tmp_path):
    frames = make_frames()
    a = DumpSeries(write_dump(tmp_path / "d.txt", frames))
    b = DumpSeries(write_dump(tmp_path / "d.gz", frames, gz=True))
    assert len(a) == len(b) == 4
    for fa, fb in zip(a, b):
        np.testing.assert_array_equal(fa.data, fb.data)
    # random access backwards in a gzip stream
    np.testing.assert_array_equal(b[3].data, a[3].data)
    np.testing.assert_array_equal(b[0].data, a[0].data)


def test_gzip_detected_by_magic_not_name(tmp_path):
    p = write_dump(tmp_path / "dump.noext", make_frames(), gz=True)
    assert len(DumpSeries(p)) == 4


def test_one_file_per_frame_sorted_by_timestep(tmp_path):
    frames = make_frames(counts=(4, 4, 6, 2, 8, 1, 3, 5, 7, 2, 9))  # timesteps 0..10000: dump.10000 sorts before dump.2000
    write_per_frame(tmp_path, frames)
    s = DumpSeries(str(tmp_path / "dump.*"))
    assert list(s.timesteps) == [f.timestep for f in frames]
    for fr, syn in zip(s, frames):
        assert_same(fr, syn)


def test_list_of_paths_and_globs(tmp_path):
    frames = make_frames()
    write_per_frame(tmp_path, frames[:2], stem="a")
    write_per_frame(tmp_path, frames[2:], stem="b")
    s = DumpSeries([tmp_path / "a.1000", str(tmp_path / "b.*"), tmp_path / "a.0"])
    assert list(s.timesteps) == [0, 1000, 2000, 3000]


def test_shuffled_columns_mapped_by_name(tmp_path):
    frames = make_frames()
    order = ["mass", "z", "vx", "id", "radius", "x", "type", "y"]
    s = DumpSeries(write_dump(tmp_path / "d", frames, order=order))
    assert s[0].columns[:3] == ("mass", "z", "vx")
    for fr, syn in zip(s, frames):
        assert_same(fr, syn)


@pytest.mark.parametrize("coords", ["xs", "xu", "xsu"])
def test_coordinate_conventions_normalised(tmp_path, coords):
    frames = make_frames()
    s = DumpSeries(write_dump(tmp_path / "d", frames, coords=coords))
    for fr, syn in zip(s, frames):
        assert fr.coords == coords
        assert_same(fr, syn, tol=1e-9)


def test_scaled_triclinic_box(tmp_path):
    tilt = (0.004, -0.002, 0.003)
    frames = make_frames(tilt=tilt)
    s = DumpSeries(write_dump(tmp_path / "d", frames, coords="xs"))
    fr = s[1]
    assert fr.box.tilt == pytest.approx(tilt)
    assert fr.box.lo == pytest.approx(LO) and fr.box.hi == pytest.approx(HI)
    assert_same(fr, frames[1], tol=1e-9)


def test_time_item_and_units(tmp_path):
    frames = make_frames(time=True)
    text = "ITEM: UNITS\nsi\n" + "".join(frame_text(f) for f in frames)
    p = tmp_path / "d"
    p.write_text(text)
    s = DumpSeries(p)
    assert [f.time for f in s] == pytest.approx([0.0, 0.02, 0.04, 0.06])


def test_columns_selection_and_missing_column(tmp_path):
    p = write_dump(tmp_path / "d", make_frames(), coords="xs")
    fr = DumpSeries(p, columns=["id", "z"])[1]
    assert fr.columns == ("id", "z")
    with pytest.raises(DumpError, match=r"missing column.*omegax"):
        DumpSeries(p, columns=["id", "omegax"])[0]
    with pytest.raises(DumpError, match="no column 'fx'"):
        fr.column("fx")


def test_truncated_last_frame_warns_and_is_skipped(tmp_path):
    frames = make_frames(counts=(5, 9, 7))
    text = "".join(frame_text(f) for f in frames)
    cuts = (len(text) - 30, len(text) - 2, text.rindex("ITEM: BOX") + 12, text.rindex("ITEM: TIMESTEP") + 16,
            text.rindex("ITEM: ATOMS") + 15)
    for cut in cuts:
        p = tmp_path / f"cut{cut}"
        p.write_text(text[:cut])
        with pytest.warns(UserWarning, match="truncated last frame"):
            s = DumpSeries(p)
        assert len(s) == 2
        assert_same(s[1], frames[1])
    # an empty last frame whose ATOMS line is cut short is truncated too
    text = "".join(frame_text(f) for f in make_frames(counts=(3, 0)))
    p = tmp_path / "cut_empty"
    p.write_text(text[:-10])
    with pytest.warns(UserWarning, match="truncated last frame"):
        assert len(DumpSeries(p)) == 1


def test_a_dump_with_only_a_truncated_frame_is_refused_by_name(tmp_path):
    from granflow.analysis.repose import repose_from_dumps
    from granflow.core.errors import AnalysisError

    p = tmp_path / "only.dump"
    p.write_text(frame_text(make_frames(counts=(9,))[0])[:-20])
    with pytest.warns(UserWarning, match="truncated last frame"), \
            pytest.raises(AnalysisError, match=f"^{p}: no complete frames$"):
        repose_from_dumps(str(p), "y", (0.0, 0.0), 0.03)
    assert describe_paths(["a", "b", "c", "d"]) == "a, b and 2 more" and describe_paths([]) == "no dump files"


def test_complete_file_gives_no_warning(tmp_path):
    p = write_dump(tmp_path / "d", make_frames())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert len(DumpSeries(p)) == 4


def test_wrong_atom_count_in_middle_frame_names_line(tmp_path):
    text = "".join(frame_text(f) for f in make_frames(counts=(5, 9, 3)))
    lines = text.splitlines(keepends=True)
    k = [i for i, ln in enumerate(lines) if ln.startswith("ITEM: NUMBER")][1]
    lines[k + 1] = "10\n"
    p = tmp_path / "bad"
    p.write_text("".join(lines))
    with pytest.raises(DumpError, match=r"bad:\d+: timestep 1000: NUMBER OF ATOMS says 10"):
        DumpSeries(p)


def test_non_numeric_value_names_file_and_line(tmp_path):
    text = "".join(frame_text(f) for f in make_frames(counts=(5, 4)))
    lines = text.splitlines(keepends=True)
    k = len(lines) - 2
    lines[k] = lines[k].replace(" ", " abc ", 1)
    p = tmp_path / "bad2"
    p.write_text("".join(lines))
    s = DumpSeries(p)
    with pytest.raises(DumpError, match=rf"bad2:{k + 1}: expected 8 values, got 9"):
        s[1]
    lines[k] = "1 1 0.1 0.2 nanx 0.1 0.001 1e-5\n"
    p.write_text("".join(lines))
    with pytest.raises(DumpError, match=rf"bad2:{k + 1}: non-numeric"):
        DumpSeries(p)[1]


@pytest.mark.parametrize("content", [b"hello world\n1 2 3\n", b"", b"\x00\x01\x02\xff" * 10,
                                     b"# time_s mass_kg count\n0 0 0\n"])
def test_non_dump_file_is_a_clear_error(tmp_path, content):
    p = tmp_path / "x.dat"
    p.write_bytes(content)
    with pytest.raises(DumpError, match="not a LAMMPS/LIGGGHTS dump file"):
        DumpSeries(p)


def test_missing_file_and_unknown_item(tmp_path):
    with pytest.raises(DumpError, match="no such dump file"):
        DumpSeries(tmp_path / "nope.*")
    p = tmp_path / "d"
    p.write_text(frame_text(make_frames()[0]).replace("ITEM: BOX BOUNDS", "ITEM: BOX SIZE"))
    with pytest.raises(DumpError, match="d:5: unknown dump item 'ITEM: BOX SIZE"):
        DumpSeries(p)


def test_padded_format_falls_back_to_whitespace_parser(tmp_path):
    frames = make_frames()
    p = write_dump(tmp_path / "d", frames, fmt="%14.8e")
    text = p.read_text().replace(" \n", "\n").replace(" ", "   ")
    text = text.replace("ITEM:   ", "ITEM: ").replace("   ", " ")  # keep header words single-spaced
    # make atom lines padded: two spaces between numbers, leading space
    out = []
    for ln in text.splitlines():
        out.append(ln if ln.startswith("ITEM") or len(ln.split()) < 8 else "  " + "  ".join(ln.split()))
    p.write_text("\n".join(out) + "\n")
    s = DumpSeries(p)
    for fr, syn in zip(s, frames):
        assert_same(fr, syn, tol=1e-7)


def test_index_survives_tiny_read_chunks(tmp_path, monkeypatch):
    frames = make_frames(counts=(5, 9, 0, 3, 12))
    p = write_dump(tmp_path / "d", frames)
    ref = [f.data.copy() for f in DumpSeries(p)]
    for chunk in (7, 13, 64, 101):
        monkeypatch.setattr(dumpindex, "_CHUNK", chunk)
        s = DumpSeries(p)
        assert list(s.natoms) == [5, 9, 0, 3, 12]
        for a, fr in zip(ref, s):
            np.testing.assert_array_equal(a, fr.data)


def test_read_frames_slicing_and_progress(tmp_path, capsys):
    p = write_dump(tmp_path / "d", make_frames(counts=(1, 2, 3, 4, 5, 6)))
    got = [f.natoms for f in read_frames(p, start=1, stop=6, step=2)]
    assert got == [2, 4, 6]
    got = [f.natoms for f in read_frames(p, columns=["x"], progress=True)]
    assert got == [1, 2, 3, 4, 5, 6]
    assert "frame" in capsys.readouterr().err


def test_to_pandas_keeps_integer_ids(tmp_path):
    fr = DumpSeries(write_dump(tmp_path / "d", make_frames()))[1]
    df = fr.to_pandas()
    assert df["id"].dtype == np.int64 and df["x"].dtype == np.float64
    assert list(df.columns) == list(fr.columns) and len(df) == 9


def test_empty_frame_has_columns_and_no_rows(tmp_path):
    fr = DumpSeries(write_dump(tmp_path / "d", make_frames()))[2]
    assert fr.natoms == 0 and fr.data.shape == (0, 8)
    assert fr.column("x").size == 0


def test_memory_of_index_is_small(tmp_path):
    # the index holds offsets, not data: reading frame k touches only its byte range
    frames = make_frames(counts=(2000, 3, 2000))
    p = write_dump(tmp_path / "d", frames)
    s = DumpSeries(p)
    fi = s.index[1]
    raw = Path(p).read_bytes()[fi.data_start:fi.data_end]
    assert raw.count(b"\n") == 3
    assert_same(s[1], frames[1])


# Frames of at least 1000 atoms go through the Arrow parser, on reading threads.
BIG = (1500, 0, 2200, 1800, 1200, 2500)


@pytest.mark.parametrize("gz", [False, True])
def test_large_frames_read_ahead_equal_sequential(tmp_path, gz):
    frames = make_frames(counts=BIG, seed=4)
    p = write_dump(tmp_path / ("big.gz" if gz else "big.txt"), frames, gz=gz)
    seq = list(DumpSeries(p, workers=1))
    par = list(DumpSeries(p, workers=3))
    assert [f.natoms for f in par] == list(BIG)
    for a, b, syn in zip(seq, par, frames):
        assert_same(b, syn)
        np.testing.assert_array_equal(a.data, b.data)
    # a backwards jump in a gzip file reopens it; a stopped iteration leaves nothing open
    s = DumpSeries(p)
    assert s[3].natoms == 1800 and s[0].natoms == 1500
    it = iter(s)
    next(it)
    it.close()
    assert s._fh is None


@pytest.mark.parametrize("trailing", [" \n", "\n"])
def test_large_frame_with_or_without_trailing_space_and_nan(tmp_path, trailing):
    fr = make_frames(counts=(1200,), seed=5)[0]
    fr.data["vx"][7] = np.nan
    text = frame_text(fr).replace(" \n", "\n").replace("\n", trailing)
    text = text.replace(trailing, "\n", 1)  # header lines keep plain ends: only atom lines matter here
    p = tmp_path / "nan.txt"
    p.write_text(text)
    got = DumpSeries(p)[0]
    assert got.natoms == 1200 and np.isnan(got.column("vx")[7])
    np.testing.assert_allclose(np.delete(got.column("vx"), 7), np.delete(fr.data["vx"], 7), atol=1e-9)


def test_large_frame_error_comes_in_order_with_file_and_line(tmp_path):
    text = "".join(frame_text(f) for f in make_frames(counts=(1100, 1300, 1000), seed=6))
    lines = text.splitlines(keepends=True)
    atoms = [i for i, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS")]
    k = atoms[1] + 500
    lines[k] = lines[k].replace(" ", " 1.0.0 ", 1)
    p = tmp_path / "bad3"
    p.write_text("".join(lines))
    seen = []
    with pytest.raises(DumpError, match=rf"bad3:{k + 1}: expected 8 values, got 9"):
        for f in DumpSeries(p, workers=2):
            seen.append(f.natoms)
    assert seen == [1100]


def test_large_frames_read_right_without_importing_pandas(tmp_path):
    """Frames of thousands of atoms go through Arrow's parser, chunk by chunk, read in place:
    the values round-trip, and no pandas (half a second of import) is loaded for it."""
    import subprocess
    import sys

    frames = make_frames(counts=(4000, 2500), seed=3)
    p = write_dump(tmp_path / "dump.big", frames)
    for fr, syn in zip(DumpSeries(p), frames):
        assert_same(fr, syn)
    code = ("import sys; from granflow.analysis.dumps import DumpSeries; "
            f"s = DumpSeries({str(p)!r}); n = sum(f.natoms for f in s); "
            "print(n, 'pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["6500", "False"]
