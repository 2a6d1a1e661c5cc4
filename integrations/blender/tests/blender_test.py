# Runs inside Blender (blender -b --factory-startup --python-exit-code 1 --python THIS -- ARGS):
# the geomhair add-on on the demo's strands. See run_blender_test.py, which makes the inputs.
#
#   --addon-dir D    the folder of geomhair_blender.py
#   --module-dir D   <build>/python (set as the add-on's module folder)
#   --demo D         a `geomhair demo --with-scalp` output folder (strands.*, input/scalp.ply, input/head.ply)
#   --out D          where exports and the picture go
#   --render PNG     render a picture (Cycles, CPU) to PNG
#   --size PX --samples N --radius R
#
# Checks: every import (.hair .ply .usda .data) gives a hair Curves object whose curve and point
# counts and positions are the file's (the .hair parsed here independently); the attached import
# sets the surface, its UV map and per-curve UVs that agree with Blender's own "Snap to Nearest
# Surface"; exports (.hair, .ply) read back to the same strands, bit for bit.

import argparse
import os
import struct
import sys
import time

import bpy
import numpy as np


def args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser()
    p.add_argument("--addon-dir", required=True)
    p.add_argument("--module-dir", required=True)
    p.add_argument("--demo", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--render", default="")
    p.add_argument("--size", type=int, default=128)
    p.add_argument("--samples", type=int, default=8)
    p.add_argument("--radius", type=float, default=0.0006)
    return p.parse_args(argv)


def read_hair(path):
    """(points float32 [N, 3], counts) of a HAIR file, parsed without geomhair (Cem Yuksel's layout)."""
    data = open(path, "rb").read()
    assert data[:4] == b"HAIR", path
    strands, points, flags, default_segments = struct.unpack_from("<4I", data, 4)
    at = 128
    if flags & 1:
        counts = np.frombuffer(data, dtype="<u2", count=strands, offset=at).astype(np.int64) + 1
        at += 2 * strands
    else:
        counts = np.full(strands, default_segments + 1, dtype=np.int64)
    assert flags & 2, "no points array"
    xyz = np.frombuffer(data, dtype="<f4", count=3 * points, offset=at).reshape(points, 3)
    assert counts.sum() == points
    return xyz, counts


def to_blender(p):
    p = np.asarray(p, dtype=np.float64)
    return np.stack([p[:, 0], -p[:, 2], p[:, 1]], axis=1)


def check(condition, what):
    if not condition:
        raise AssertionError(what)
    print("ok:", what)


def main():
    a = args()
    t0 = time.time()
    os.makedirs(a.out, exist_ok=True)
    sys.path.insert(0, a.addon_dir)
    import addon_utils

    bpy.context.preferences.use_preferences_save = False
    addon_utils.enable("geomhair_blender", default_set=True, handle_error=None)
    import geomhair_blender as addon

    bpy.context.preferences.addons["geomhair_blender"].preferences.module_path = a.module_dir
    geomhair = addon.geomhair_module()
    check(os.path.dirname(os.path.dirname(geomhair.__file__)) == os.path.abspath(a.module_dir),
          "the add-on loads geomhair from its module folder setting")

    # A clean scene.
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o)
    truth_file = os.path.join(a.demo, "strands.hair")
    truth, counts = read_hair(truth_file)
    expected = to_blender(truth).astype(np.float32)
    print("demo strands: %d strands, %d points" % (len(counts), len(truth)))

    # Imports: counts and positions against the file.
    for ext, exact in ((".hair", True), (".ply", True), (".data", True), (".usda", False)):
        path = os.path.join(a.demo, "strands" + ext)
        check(bpy.ops.import_curves.geomhair(filepath=path) == {"FINISHED"}, "import " + ext)
        obj = bpy.context.active_object
        check(obj.type == "CURVES" and obj.data.bl_rna.identifier == "Curves", ext + ": a hair Curves object")
        points, got_counts, _ = addon.curves_arrays(obj.data)
        check(len(got_counts) == len(counts) and (got_counts == counts).all(), ext + ": %d curves with the file's point counts"
              % len(counts))
        if exact:
            check(np.array_equal(points, expected), ext + ": positions equal the file's, bit for bit (Y-up to Z-up)")
        else:
            err = float(np.abs(points - expected).max())
            check(err < 1e-6, ext + ": positions within %.1e of the file's (text)" % err)
        if ext == ".hair":
            plain = obj

    # Strands of 1 point take the other way of sizing the curves (a legacy curve).
    odd = os.path.join(a.out, "odd.hair")
    odd_points = np.arange(18, dtype=np.float32).reshape(6, 3) / 10
    geomhair.write_strands(odd, odd_points, np.array([3, 1, 2], dtype=np.int32))
    check(bpy.ops.import_curves.geomhair(filepath=odd) == {"FINISHED"}, "import of strands with 3, 1 and 2 points")
    points, got_counts, _ = addon.curves_arrays(bpy.context.active_object.data)
    check(got_counts.tolist() == [3, 1, 2] and np.array_equal(points, to_blender(odd_points).astype(np.float32)),
          "odd.hair: counts and positions")

    # Exports: read back to the same strands.
    bpy.context.view_layer.objects.active = plain
    for ext in (".hair", ".ply"):
        out = os.path.join(a.out, "exported" + ext)
        check(bpy.ops.export_curves.geomhair(filepath=out) == {"FINISHED"}, "export " + ext)
        back, back_counts = read_hair(out) if ext == ".hair" else geomhair.read_strands(out)
        check(np.array_equal(back_counts, counts) and np.array_equal(back, truth),
              ext + ": the export reads back to the file's strands, bit for bit")

    # Attached to the scalp mesh (with UVs): surface, UV map and per-curve UVs as Blender's own
    # "Snap to Nearest Surface" computes them.
    scalp = os.path.join(a.demo, "input", "scalp.ply")
    check(bpy.ops.import_curves.geomhair(filepath=truth_file, head_path=scalp) == {"FINISHED"}, "import attached to scalp.ply")
    hair = bpy.context.active_object
    curves = hair.data
    check(curves.surface is not None and curves.surface.type == "MESH" and curves.surface_uv_map == "UVMap",
          "the curves' surface is the scalp mesh, with its UV map")
    check(hair.parent == curves.surface, "the hair is parented to its surface")
    ours = np.empty(2 * len(counts), dtype=np.float32)
    curves.attributes["surface_uv_coordinate"].data.foreach_get("vector", ours)
    ours = ours.reshape(-1, 2)
    check(((ours >= -1e-6) & (ours <= 1 + 1e-6)).all(), "root UVs in [0, 1]")
    dist = hair["geomhair_root_distance"]
    check(dist < 0.002, "roots within %.1f µm of the scalp" % (dist * 1e6))
    points_before, _, _ = addon.curves_arrays(curves)
    with bpy.context.temp_override(active_object=hair, object=hair, selected_objects=[hair], selected_editable_objects=[hair]):
        result = bpy.ops.curves.snap_curves_to_surface(attach_mode="NEAREST")
    check(result == {"FINISHED"}, "Blender's Snap to Nearest Surface runs on the attached curves")
    theirs = np.empty(2 * len(counts), dtype=np.float32)
    curves.attributes["surface_uv_coordinate"].data.foreach_get("vector", theirs)
    theirs = theirs.reshape(-1, 2)
    du = float(np.abs(ours - theirs).max())
    check(du < 1e-3, "our root UVs agree with Blender's to %.1e" % du)
    points_after, _, _ = addon.curves_arrays(curves)
    moved = float(np.abs(points_after - points_before).max())
    check(moved < 0.002, "Blender's snap moves the strands by at most %.1f µm" % (moved * 1e6))

    if a.render:
        render(a, addon, geomhair, hair, os.path.join(a.demo, "input", "head.ply"))
    print("blender test: all checks passed in %.1f s" % (time.time() - t0))


def render(a, addon, geomhair, hair, head_path):
    from mathutils import Vector

    scene = bpy.context.scene
    for o in list(bpy.data.objects):
        if o.type == "CURVES" and o != hair:
            bpy.data.objects.remove(o)
    curves = hair.data
    r = np.full(len(curves.points), a.radius, dtype=np.float32)
    curves.attributes["radius"].data.foreach_set("value", r)
    head = addon.mesh_object_from_file(geomhair, head_path, "Y", 1.0, "head", scene.collection)
    curves.surface.hide_render = True  # the scalp patch: the head mesh is shown instead

    skin = bpy.data.materials.new("skin")
    skin.use_nodes = True
    skin.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.55, 0.4, 0.33, 1)
    head.data.materials.append(skin)
    hair_mat = bpy.data.materials.new("hair")
    hair_mat.use_nodes = True
    nodes = hair_mat.node_tree.nodes
    for n in list(nodes):
        if n.type != "OUTPUT_MATERIAL":
            nodes.remove(n)
    bsdf = nodes.new("ShaderNodeBsdfHairPrincipled")
    bsdf.parametrization = "MELANIN"
    bsdf.inputs["Melanin"].default_value = 0.55
    bsdf.inputs["Roughness"].default_value = 0.35
    hair_mat.node_tree.links.new(bsdf.outputs[0], nodes["Material Output"].inputs["Surface"])
    curves.materials.append(hair_mat)

    # Camera in front of the face, a little to the side and above; a sun and a soft world.
    lo = np.min(np.array([v.co for v in head.data.vertices]), axis=0)
    hi = np.max(np.array([v.co for v in head.data.vertices]), axis=0)
    centre = Vector(((lo + hi) / 2).tolist())
    extent = float(np.max(hi - lo))
    cam_data = bpy.data.cameras.new("camera")
    cam_data.lens = 60
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    cam.location = centre + Vector((1.1, -2.3, 0.5)) * extent
    cam.rotation_euler = (centre - cam.location).to_track_quat("-Z", "Y").to_euler()
    scene.camera = cam
    sun_data = bpy.data.lights.new("sun", "SUN")
    sun_data.energy = 2.5
    sun = bpy.data.objects.new("sun", sun_data)
    scene.collection.objects.link(sun)
    sun.rotation_euler = (0.8, 0.2, 0.6)
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.05, 0.06, 0.08, 1)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 1.0
    scene.world = world

    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = a.samples
    scene.cycles.use_denoising = False
    scene.render.resolution_x = scene.render.resolution_y = a.size
    scene.render.resolution_percentage = 100
    scene.render.threads_mode = "FIXED"
    scene.render.threads = 2
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = a.render
    t = time.time()
    bpy.ops.render.render(write_still=True)
    check(os.path.exists(a.render), "rendered %s (%d² px, %d samples, Cycles CPU) in %.1f s" %
          (a.render, a.size, a.samples, time.time() - t))
    img = bpy.data.images.load(a.render)
    check(tuple(img.size) == (a.size, a.size), "the picture is %d × %d" % (a.size, a.size))
    px = np.empty(img.size[0] * img.size[1] * img.channels, dtype=np.float32)
    img.pixels.foreach_get(px)
    rgb = px.reshape(-1, img.channels)[:, :3]
    background = np.array([0.05, 0.06, 0.08]) ** (1 / 2.2)
    covered = float((np.abs(rgb - background).max(axis=1) > 0.08).mean())
    check(covered > 0.1, "head and hair cover %.0f%% of the picture" % (100 * covered))


try:
    main()
except Exception:
    import traceback

    traceback.print_exc()
    sys.exit(1)
