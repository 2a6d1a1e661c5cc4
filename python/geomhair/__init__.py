"""geomhair: hair strands from colourless 3D geometry (Python bindings of the C++ library).

Strands are (points, counts): ``points`` is float32 [N, 3] (every strand's points, root to tip,
one strand after another) and ``counts`` int32 [S] (the points of each strand). Meshes are
dicts with ``V`` float64 [#V, 3], ``F`` int32 [#F, 3] and, when the file has them, ``UV``
[#V, 2] and ``N`` [#V, 3]; functions that take a mesh accept a path, a ``(V, F)`` or
``(V, F, UV)`` tuple, or such a dict.

Long functions release the GIL and take ``progress=callable(stage, done, total, detail)``;
the callable may raise to cancel, and Ctrl-C cancels. Bad input raises :class:`Error` (a
``RuntimeError``) whose ``where`` names the file and place and ``message`` the problem, as the
CLI prints them; bad options raise ``ValueError``.

Functions:
  read_strands(path) -> (points, counts)           every strand format (.hair .ply .data .bin
  write_strands(path, points, counts, ...)          .obj .npy .usda, and what strand_formats() lists)
  read_strand_set(path) -> dict                     with thickness, colours, root UVs, up axis
  strand_info(path) -> dict                         as ``geomhair info --json``
  evaluate(pred, gt, mm_per_unit=1.0) -> dict       as ``geomhair eval --json``
  read_mesh(path) -> dict, write_mesh(path, V, F, UV=None, N=None)
  crest_lines(V, F, ...) -> dict                    as ``geomhair crest-lines``
  orient2d(V, F, ...) -> dict                       multi-view 2D orientations, lifted to 3D
  orientations_2d(image, detector) -> dict          edge strength and orientation of an image
  skeleton(image) -> dict                           as ``geomhair skeleton``
  synth(style, seed, ...) -> (points, counts)       as ``geomhair synth``
  synthetic_scan(style, seed, ...) -> dict          the demo's scan, head, scalp and truth
  scan_mesh(strands, ...) -> dict                   as ``geomhair scan-mesh``
  reconstruct(scan, output, ...) -> dict            as ``geomhair reconstruct`` (same options)
"""

import os as _os

from . import _geomhair
from ._geomhair import (  # noqa: F401  (the public functions)
    Error,
    crest_lines,
    head_proxy_mesh,
    orient2d,
    orientations_2d,
    read_mesh,
    read_strand_set,
    read_strands,
    scan_mesh,
    set_threads,
    skeleton,
    strand_format,
    strand_info,
    synth,
    synthetic_scan,
    threads,
    write_mesh,
    write_strands,
)

__all__ = [
    "Error", "crest_lines", "evaluate", "head_proxy_mesh", "orient2d", "orientations_2d", "read_mesh",
    "read_strand_set", "read_strands", "reconstruct", "reconstruct_options", "scan_mesh", "set_threads",
    "skeleton", "strand_format", "strand_formats", "strand_info", "synth", "synthetic_scan", "threads", "write_mesh",
    "write_strands",
]


def evaluate(pred, gt, mm_per_unit=1.0, *, bidirectional=False, thresholds=None, strand_consistency=True,
             consistency_strands=1000, progress=None):
    """Precision, recall, F1 and strand consistency of ``pred`` against ``gt``.

    ``pred`` and ``gt`` are paths or (points, counts) pairs. ``mm_per_unit`` converts the
    strands' units to millimetres (geomhair's own files are in metres: pass 1000, as
    ``geomhair eval`` defaults to). ``thresholds``: (mm, degrees) pairs, by default the four of
    the literature (2, 20), (3, 30), (4, 40), (4, 90). Returns the dict ``geomhair eval --json``
    writes: ``thresholds`` (a list of {mm, deg, precision, recall, f1, strand_consistency}),
    ``bidirectional``, ``predicted_points``, ``ground_truth_points``, ``consistency_strands``,
    ``seconds``.
    """
    return _geomhair.evaluate(pred, gt, float(mm_per_unit), bidirectional=bool(bidirectional), thresholds=thresholds,
                              strand_consistency=bool(strand_consistency),
                              consistency_strands=int(consistency_strands), progress=progress)


def strand_formats():
    """The strand file extensions read_strands and write_strands know (by name)."""
    known = []
    for ext in ("hair", "ply", "data", "bin", "obj", "npy", "usda", "tfx"):
        try:
            _geomhair.strand_format("x." + ext)
            known.append("." + ext)
        except Error:
            pass
    return known


def reconstruct_options():
    """The options reconstruct() takes (the CLI's, as keywords) with their help."""
    return _geomhair.reconstruct_help()


def _option_tokens(options):
    tokens = []
    for key, value in options.items():
        name = "--" + key.replace("_", "-")
        if value is None or value is False:
            continue
        if value is True:
            tokens.append(name)
            continue
        if isinstance(value, (list, tuple)):
            value = ",".join(str(v) for v in value)
        tokens += [name, str(value)]
    return tokens


def reconstruct(scan, output, *, scalp=None, scale=1.0, progress=None, **options):
    """Reconstructs strands from a colourless hair scan, as ``geomhair reconstruct`` does.

    ``scan`` (and ``scalp``, a mesh with per-vertex UVs) are paths, (V, F[, UV]) tuples or mesh
    dicts; ``output`` is the run's folder (strands.hair/.usda/.ply, orientations, previews,
    checkpoint and report.json are written there, as by the CLI). ``scale`` multiplies the
    inputs' coordinates (the reconstruction works in metres). Every other keyword is a CLI
    option with ``-`` written ``_``: ``iterations=400``, ``strands_per_iter=256``,
    ``latent_sizes=(8, 16, 32)``, ``no_2d=True``, ``threads=2``, ``resume=True`` ... (see
    reconstruct_options()); they are checked exactly as the CLI checks them (ValueError).
    ``threads=T`` sets the thread count for the rest of the process, as set_threads(T) does.
    Returns {"points", "counts", "report" (report.json as a dict), "stopped"}.
    """
    if isinstance(output, _os.PathLike):
        output = _os.fspath(output)
    return _geomhair.reconstruct(scan, scalp, str(output), float(scale), _option_tokens(options), progress)
