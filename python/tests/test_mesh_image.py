# Meshes, crest lines, 2D orientations and skeletons, against analytic truth and the CLI.
import numpy as np
import pytest

import geomhair


def ellipsoid(a=1.0, b=0.8, c=0.6, n=48):
    """A latitude-longitude ellipsoid mesh (V, F)."""
    th = np.linspace(0, np.pi, n + 1)[1:-1]
    ph = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False)
    T, P = np.meshgrid(th, ph, indexing="ij")
    V = np.stack([a * np.sin(T) * np.cos(P), b * np.sin(T) * np.sin(P), c * np.cos(T)], axis=-1).reshape(-1, 3)
    V = np.vstack([V, [[0, 0, c], [0, 0, -c]]])
    top, bottom = len(V) - 2, len(V) - 1
    m = 2 * n
    F = []
    for i in range(n - 2):
        for j in range(m):
            a0, a1 = i * m + j, i * m + (j + 1) % m
            b0, b1 = a0 + m, a1 + m
            F += [[a0, b0, b1], [a0, b1, a1]]
    for j in range(m):
        F.append([top, j, (j + 1) % m])
        last = (n - 2) * m
        F.append([bottom, last + (j + 1) % m, last + j])
    return V, np.array(F, dtype=np.int32)


@pytest.mark.parametrize("ext", [".obj", ".ply", ".off"])
def test_mesh_round_trip(tmp_path, ext):
    V, F = ellipsoid(n=8)
    UV = np.stack([V[:, 0] * 0.5 + 0.5, V[:, 1] * 0.5 + 0.5], axis=1) if ext != ".off" else None
    geomhair.write_mesh(tmp_path / ("m" + ext), V, F, UV)
    m = geomhair.read_mesh(tmp_path / ("m" + ext))
    assert m["F"].dtype == np.int32 and np.array_equal(m["F"], F)
    assert np.allclose(m["V"], V, atol=1e-6)
    if UV is not None:
        assert np.allclose(m["UV"], UV, atol=1e-6)
    else:
        assert m["UV"] is None


def test_mesh_errors(tmp_path):
    (tmp_path / "broken.ply").write_text("ply\nformat ascii 1.0\nelement vertex 3\n")
    with pytest.raises(geomhair.Error) as e:
        geomhair.read_mesh(tmp_path / "broken.ply")
    assert str(tmp_path / "broken.ply") in e.value.where
    V, F = ellipsoid(n=4)
    with pytest.raises(ValueError, match="face index"):
        geomhair.crest_lines(V, F + len(V))


def test_crest_lines_match_cli(tmp_path, cli):
    V, F = ellipsoid()
    geomhair.write_mesh(tmp_path / "e.obj", V, F)
    m = geomhair.read_mesh(tmp_path / "e.obj")
    ours = geomhair.crest_lines(m["V"], m["F"])
    cli("crest-lines", tmp_path / "e.obj", "-o", tmp_path / "l.ply", "--json", tmp_path / "l.json", "--quiet")
    theirs = cli.json(tmp_path / "l.json")
    assert ours["vertices"] == theirs["vertices"] == len(V)
    lines = theirs["lines"]
    assert len(lines) == len(ours["counts"]) > 0
    assert [l["points"] for l in lines] == ours["counts"].tolist()
    assert [l["type"] for l in lines] == ["ridge" if t == 0 else "ravine" for t in ours["type"]]
    assert np.allclose([l["strength"] for l in lines], ours["strength"], rtol=1e-9)
    assert np.allclose([l["length"] for l in lines], ours["length"], rtol=1e-9)
    assert ours["points"].shape == (ours["counts"].sum(), 3)
    o = ours["orientations"]
    assert o["positions"].shape == o["directions"].shape and len(o["weights"]) == len(o["line_ids"])
    assert np.allclose(np.linalg.norm(o["directions"], axis=1), 1)
    # the points lie on the ellipsoid
    p = ours["points"]
    r = (p[:, 0] / 1.0) ** 2 + (p[:, 1] / 0.8) ** 2 + (p[:, 2] / 0.6) ** 2
    assert np.abs(r - 1).max() < 0.01


@pytest.mark.parametrize("phi_deg", [0, 30, 75])
def test_orientations_2d_of_stripes(phi_deg):
    # Stripes whose wave vector points at phi: the lines run at phi + 90 degrees.
    phi = np.radians(phi_deg)
    y, x = np.mgrid[0:96, 0:96].astype(np.float64)
    image = 0.5 + 0.5 * np.cos(2 * np.pi * (x * np.cos(phi) + y * np.sin(phi)) / 8.0)
    r = geomhair.orientations_2d(image.astype(np.float32), "ridge")
    assert r["strength"].shape == (96, 96) and r["strength"].dtype == np.float32
    theta = r["orientation"][16:-16, 16:-16]
    strong = r["strength"][16:-16, 16:-16] > 0.5 * r["strength"].max()
    assert strong.sum() > 100
    expected = (phi + np.pi / 2) % np.pi
    d = np.abs((theta[strong] - expected + np.pi / 2) % np.pi - np.pi / 2)
    assert np.degrees(np.median(d)) < 2.0


def test_skeleton_matches_cli(tmp_path, cli):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    img = np.zeros((40, 100), dtype=np.uint8)
    img[18:23, 10:90] = 1  # a bar 5 px thick: its skeleton is a horizontal path
    img[5:35, 60:64] = 1   # crossed by a vertical one
    plt.imsave(tmp_path / "b.png", img, cmap="gray", vmin=0, vmax=1)
    ours = geomhair.skeleton(img)
    cli("skeleton", tmp_path / "b.png", "-o", tmp_path / "p.json", "--quiet")
    theirs = cli.json(tmp_path / "p.json")
    theirs.pop("path_settings")
    assert {k: v for k, v in ours.items() if k not in ("skeleton", "angle")} == theirs
    assert ours["skeleton"].shape == img.shape and ours["skeleton"].sum() == theirs["skeleton_pixels"]
    assert len(theirs["paths"]) >= 1
    angle = ours["angle"]
    horizontal = angle[20, 20:50]
    assert np.all(np.isfinite(horizontal)) and np.abs(np.sin(horizontal)).max() < 0.1


def test_orient2d_matches_cli(tmp_path, cli):
    s = geomhair.synthetic_scan("straight", 2, strands=300, voxel=0.008)
    V, F = s["scan"]["V"], s["scan"]["F"]
    geomhair.write_mesh(tmp_path / "scan.ply", V, F)
    m = geomhair.read_mesh(tmp_path / "scan.ply")
    ours = geomhair.orient2d(m["V"], m["F"], views=3, size=96)
    cli("orient2d", tmp_path / "scan.ply", "-o", tmp_path / "o.ply", "--views", 3, "--size", 96, "--quiet")
    theirs = geomhair.read_mesh(tmp_path / "o.ply")
    assert len(ours["positions"]) == len(theirs["V"]) > 0
    assert np.allclose(ours["positions"], theirs["V"], atol=1e-6)
    assert np.allclose(np.linalg.norm(ours["directions"], axis=1), 1)
