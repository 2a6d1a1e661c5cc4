# Strand files: the contract of read_strands / write_strands, every format, attributes, errors.
import numpy as np
import pytest

import geomhair

WRITABLE = [".hair", ".ply", ".data", ".bin", ".obj", ".npy", ".usda"]


def test_contract_types_and_shapes(tmp_path, small_hair):
    points, counts = small_hair
    assert points.dtype == np.float32 and points.ndim == 2 and points.shape[1] == 3
    assert counts.dtype == np.int32 and counts.ndim == 1 and counts.sum() == len(points)
    path = tmp_path / "a.hair"
    assert geomhair.write_strands(str(path), points, counts) is None
    p, c = geomhair.read_strands(path)  # os.PathLike works too
    assert p.dtype == np.float32 and c.dtype == np.int32
    assert np.array_equal(p, points) and np.array_equal(c, counts)


@pytest.mark.parametrize("ext", WRITABLE)
def test_round_trip_every_format(tmp_path, small_hair, ext):
    points, counts = small_hair
    path = tmp_path / ("s" + ext)
    geomhair.write_strands(path, points, counts)
    p, c = geomhair.read_strands(path)
    assert np.array_equal(c, counts)
    # float32 values survive every format exactly (the text formats print enough digits)
    assert np.array_equal(p, points), ext


def test_agrees_with_cli_info(tmp_path, small_hair, cli):
    points, counts = small_hair
    path = tmp_path / "s.ply"
    geomhair.write_strands(path, points, counts)
    cli("info", path, "--json", tmp_path / "info.json")
    theirs = cli.json(tmp_path / "info.json")
    ours = geomhair.strand_info(path)
    assert ours == theirs
    assert theirs["strands"] == len(counts) and theirs["points"] == len(points)
    assert np.allclose(theirs["bounding_box"]["min"], points.min(axis=0), atol=1e-6)


def test_cli_convert_reads_back_identically(tmp_path, small_hair, cli):
    points, counts = small_hair
    geomhair.write_strands(tmp_path / "s.hair", points, counts)
    cli("convert", tmp_path / "s.hair", tmp_path / "s.usda", "--quiet")
    p, c = geomhair.read_strands(tmp_path / "s.usda")
    assert np.array_equal(p, points) and np.array_equal(c, counts)


def test_attributes_round_trip(tmp_path, small_hair):
    points, counts = small_hair
    n = len(points)
    thickness = np.linspace(1e-4, 2e-4, n).astype(np.float32).astype(np.float64)
    colors = np.tile(np.array([[0.25, 0.5, 0.75]]), (n, 1))
    geomhair.write_strands(tmp_path / "s.hair", points, counts, thickness=thickness, colors=colors)
    s = geomhair.read_strand_set(tmp_path / "s.hair")
    assert s["points"].dtype == np.float64 and s["points"].shape == (n, 3)
    assert np.array_equal(s["points"], points.astype(np.float64))
    assert np.array_equal(s["thickness"], thickness)
    assert np.array_equal(s["colors"], colors)
    assert s["transparency"] is None and s["root_uv"] is None
    geomhair.write_strands(tmp_path / "s.usda", points, counts, up_axis="z", meters_per_unit=1.0)
    u = geomhair.read_strand_set(tmp_path / "s.usda")
    assert u["up_axis"] == "z" and u["meters_per_unit"] == 1.0


def test_outputs_are_handed_over_not_copied(tmp_path, small_hair):
    points, counts = small_hair
    geomhair.write_strands(tmp_path / "s.hair", points, counts)
    p, c = geomhair.read_strands(tmp_path / "s.hair")
    assert not c.flags.owndata and c.base is not None  # the library's buffer
    s = geomhair.read_strand_set(tmp_path / "s.hair")
    assert not s["points"].flags.owndata and s["points"].flags.f_contiguous  # Eigen's column-major matrix


def test_errors_carry_the_file_and_the_problem(tmp_path, small_hair):
    missing = tmp_path / "missing.hair"
    with pytest.raises(geomhair.Error) as e:
        geomhair.read_strands(missing)
    assert e.value.where == str(missing) and "cannot open" in e.value.message
    assert isinstance(e.value, RuntimeError) and str(missing) in str(e.value)

    points, counts = small_hair
    geomhair.write_strands(tmp_path / "t.hair", points, counts)
    data = (tmp_path / "t.hair").read_bytes()
    (tmp_path / "cut.hair").write_bytes(data[: len(data) // 2])
    with pytest.raises(geomhair.Error) as e:
        geomhair.read_strands(tmp_path / "cut.hair")
    assert str(tmp_path / "cut.hair") in e.value.where and e.value.message

    with pytest.raises(geomhair.Error, match="unknown strand file extension"):
        geomhair.write_strands(tmp_path / "s.xyz", points, counts)
    with pytest.raises(geomhair.Error, match="sum to"):
        geomhair.write_strands(tmp_path / "s.hair", points, counts[:-1])
    with pytest.raises(ValueError, match="shape"):
        geomhair.write_strands(tmp_path / "s.hair", points[:, :2], counts)
    with pytest.raises(ValueError, match="out of range"):
        geomhair.write_strands(tmp_path / "s.hair", points, -counts)
    assert not (tmp_path / "s.hair").exists()  # nothing half-written


def test_formats_listed():
    formats = geomhair.strand_formats()
    assert set(WRITABLE) <= set(formats)
    assert geomhair.strand_format("x.HAIR") == "hair"
