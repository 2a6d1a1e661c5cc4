# geomhair strands for Blender (3.4, Debian's build): File > Import > geomhair strands and
# File > Export > geomhair strands, reading and writing through the geomhair Python module (the
# library's own readers and writers: .hair .ply .data .usda and every other format it knows).
#
# Install: Edit > Preferences > Add-ons > Install... this file, enable "Import-Export: geomhair
# strands", and, unless geomhair is installed into Python's path (cmake --install), set the
# add-on's "geomhair module folder" to <build>/python.
#
# Strands become a hair Curves object (the type Blender's hair tools work on). geomhair's files
# are Y-up (metres); Blender is Z-up: points (x, y, z) are imported as (x, -z, y) and exported
# back. With a head mesh (a file read by geomhair, or a mesh object of the scene) the curves are
# attached to it as Blender's "Add Empty Hair" does: surface, surface UV map and each curve's
# surface_uv_coordinate, so that sculpting, Add/Density brushes and the "Deform Curves on Surface"
# node work.

bl_info = {
    "name": "geomhair strands",
    "author": "geomhair",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > geomhair strands, File > Export > geomhair strands",
    "description": "Hair strands (.hair .ply .data .usda ...) as hair Curves objects, through the geomhair module",
    "category": "Import-Export",
}

import os
import sys
import time

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, FloatProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

ADDON = __name__


# ------------------------------------------------------------------------------------------
# The geomhair module


def geomhair_module():
    """The geomhair Python module (from the add-on's folder setting, GEOMHAIR_PYTHONPATH or sys.path)."""
    folders = []
    addon = bpy.context.preferences.addons.get(ADDON)
    if addon is not None and getattr(addon.preferences, "module_path", ""):
        folders.append(bpy.path.abspath(addon.preferences.module_path))
    if os.environ.get("GEOMHAIR_PYTHONPATH"):
        folders.append(os.environ["GEOMHAIR_PYTHONPATH"])
    for folder in folders:
        if folder and folder not in sys.path:
            sys.path.insert(0, folder)
    try:
        import geomhair
    except ImportError as e:
        raise RuntimeError(
            "the geomhair Python module is not found (%s): build it (cmake --build build --target geomhair_python) and set "
            "the add-on's 'geomhair module folder' to build/python, or install it (cmake --install build)" % e)
    return geomhair


class GeomhairPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON
    module_path: StringProperty(name="geomhair module folder", subtype="DIR_PATH",
                                description="The folder holding the geomhair package (<build>/python); empty: Python's path")

    def draw(self, context):
        self.layout.prop(self, "module_path")


# ------------------------------------------------------------------------------------------
# Axes


def file_to_blender(points, up):
    """File coordinates (Y-up or Z-up) to Blender's Z-up, float64."""
    p = np.asarray(points, dtype=np.float64)
    if up == "Z":
        return p.copy()
    return np.stack([p[:, 0], -p[:, 2], p[:, 1]], axis=1)


def blender_to_file(points, up):
    p = np.asarray(points, dtype=np.float64)
    if up == "Z":
        return p.copy()
    return np.stack([p[:, 0], p[:, 2], -p[:, 1]], axis=1)


# ------------------------------------------------------------------------------------------
# Curves objects


def _select_only(obj):
    view_layer = bpy.context.view_layer
    if bpy.context.object is not None and bpy.context.object.mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    for o in view_layer.objects.selected:
        o.select_set(False)
    obj.select_set(True)
    view_layer.objects.active = obj


def _sized_by_mesh(name, counts, points, collection):
    """An object to convert to Curves: a mesh whose edges chain each strand's points, with a
    geometry-nodes "Mesh to Curve" modifier (Blender converts it in C++, keeping the strands' order)."""
    n = int(counts.sum())
    last = np.cumsum(counts) - 1
    keep = np.ones(n, dtype=bool)
    keep[last] = False
    first = np.arange(n, dtype=np.int32)[keep]
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(n)
    mesh.vertices.foreach_set("co", np.ascontiguousarray(points, dtype=np.float32).ravel())
    mesh.edges.add(len(first))
    mesh.edges.foreach_set("vertices", np.stack([first, first + 1], axis=1).ravel())
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    collection.objects.link(obj)
    tree = bpy.data.node_groups.new("geomhair mesh to curve", "GeometryNodeTree")
    tree.inputs.new("NodeSocketGeometry", "Geometry")
    tree.outputs.new("NodeSocketGeometry", "Geometry")
    into, out, convert = (tree.nodes.new(t) for t in ("NodeGroupInput", "NodeGroupOutput", "GeometryNodeMeshToCurve"))
    tree.links.new(into.outputs[0], convert.inputs[0])
    tree.links.new(convert.outputs[0], out.inputs[0])
    obj.modifiers.new("geomhair", "NODES").node_group = tree
    return obj, [mesh, tree]


def _sized_by_legacy_curve(name, counts, collection):
    """An object to convert to Curves: a legacy curve with a poly spline per strand (any count,
    also 0 or 1 point; slower: one Python call per strand and a slow conversion)."""
    legacy = bpy.data.curves.new(name, "CURVE")
    legacy.dimensions = "3D"
    splines = legacy.splines
    for n in counts:
        spline = splines.new("POLY")
        if n > 1:
            spline.points.add(int(n) - 1)
    obj = bpy.data.objects.new(name, legacy)
    collection.objects.link(obj)
    return obj, [legacy]


def new_hair_curves(name, counts, points, radius, collection):
    """A hair Curves object with len(counts) curves of counts[i] points (Blender-space points)."""
    counts = np.asarray(counts, dtype=np.int64)
    # Blender 3.4's Python API cannot size a Curves data-block directly: make an object of another
    # type with the right curve sizes, convert it to Curves, then set the points in one go.
    if len(counts) and counts.min() >= 2:
        obj, scratch = _sized_by_mesh(name, counts, points, collection)
    else:
        obj, scratch = _sized_by_legacy_curve(name, counts, collection)
    _select_only(obj)
    bpy.ops.object.convert(target="CURVES")
    obj = bpy.context.view_layer.objects.active
    for block in scratch:  # the mesh or legacy curve and the node group, no longer used
        if block.users == 0:
            getattr(bpy.data, "node_groups" if isinstance(block, bpy.types.NodeTree) else
                    "meshes" if isinstance(block, bpy.types.Mesh) else "curves").remove(block)
    if obj.type != "CURVES":
        raise RuntimeError("Blender did not convert the strands to a Curves object")
    obj.modifiers.clear()
    curves = obj.data
    offsets = np.empty(len(curves.curves) + 1, dtype=np.int32)
    curves.curve_offset_data.foreach_get("value", offsets)
    if len(curves.curves) != len(counts) or not np.array_equal(np.diff(offsets), counts):
        raise RuntimeError("Blender made %d curves of %d points, expected %d of %d" %
                           (len(curves.curves), len(curves.points), len(counts), int(counts.sum())))
    curves.attributes["position"].data.foreach_set("vector", np.ascontiguousarray(points, dtype=np.float32).ravel())
    r = np.broadcast_to(np.asarray(radius, dtype=np.float32), (len(curves.points),))
    if "radius" not in curves.attributes:
        curves.attributes.new("radius", "FLOAT", "POINT")
    curves.attributes["radius"].data.foreach_set("value", np.ascontiguousarray(r))
    curves.update_tag()
    return obj


def curves_arrays(curves):
    """(points float32 [N, 3], counts int32 [S], radius float32 [N] or None) of a Curves data-block."""
    n = len(curves.points)
    points = np.empty(3 * n, dtype=np.float32)
    curves.attributes["position"].data.foreach_get("vector", points)
    offsets = np.empty(len(curves.curves) + 1, dtype=np.int32)
    curves.curve_offset_data.foreach_get("value", offsets)
    radius = None
    if "radius" in curves.attributes:
        radius = np.empty(n, dtype=np.float32)
        curves.attributes["radius"].data.foreach_get("value", radius)
    return points.reshape(n, 3), np.diff(offsets).astype(np.int32), radius


def mesh_object_from_file(geomhair, path, up, scale, name, collection):
    """A mesh object from any mesh file geomhair reads (per-vertex UVs become the UV map "UVMap")."""
    m = geomhair.read_mesh(path)
    V = file_to_blender(m["V"], up) * scale
    F = np.asarray(m["F"], dtype=np.int32)
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(V))
    mesh.vertices.foreach_set("co", V.astype(np.float32).ravel())
    mesh.loops.add(3 * len(F))
    mesh.loops.foreach_set("vertex_index", F.ravel())
    mesh.polygons.add(len(F))
    mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * len(F), 3, dtype=np.int32))
    mesh.polygons.foreach_set("loop_total", np.full(len(F), 3, dtype=np.int32))
    if m["UV"] is not None:
        uv = mesh.uv_layers.new(name="UVMap")
        uv.data.foreach_set("uv", np.asarray(m["UV"], dtype=np.float32)[F.ravel()].ravel())
    mesh.update()
    mesh.validate()
    obj = bpy.data.objects.new(name, mesh)
    collection.objects.link(obj)
    return obj


def attach_to_surface(hair, surface, snap):
    """Attaches hair curves to a mesh object with a UV map, as Blender's hair tools expect.

    Sets the surface and its UV map, parents the hair to it, and gives each curve the UV of the
    surface point nearest its root (surface_uv_coordinate). With `snap`, each curve is moved so
    that its root lies on that point. Returns the largest root-to-surface distance."""
    from mathutils import Vector
    from mathutils.bvhtree import BVHTree
    from mathutils.geometry import barycentric_transform

    mesh = surface.data
    if not mesh.uv_layers:
        raise RuntimeError("the head mesh '%s' has no UV map (Blender's hair tools need one)" % surface.name)
    uv_name = mesh.uv_layers.active.name if mesh.uv_layers.active else mesh.uv_layers[0].name
    curves = hair.data
    world = hair.matrix_world.copy()
    hair.parent = surface
    hair.matrix_parent_inverse = surface.matrix_world.inverted()
    hair.matrix_world = world
    curves.surface = surface
    curves.surface_uv_map = uv_name

    mesh.calc_loop_triangles()
    tris = mesh.loop_triangles
    coords = [v.co.copy() for v in mesh.vertices]
    tree = BVHTree.FromPolygons(coords, [tuple(t.vertices) for t in tris])
    uv_data = mesh.uv_layers[uv_name].data
    to_surface = surface.matrix_world.inverted() @ hair.matrix_world
    to_hair = to_surface.inverted()

    points, counts, _ = curves_arrays(curves)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    uvs = np.zeros((len(counts), 2), dtype=np.float32)
    worst = 0.0
    moved = points.astype(np.float64)
    for s, i in enumerate(first):
        if counts[s] == 0:
            continue
        root = to_surface @ Vector(points[i])
        location, _normal, index, distance = tree.find_nearest(root)
        if location is None:
            continue
        worst = max(worst, distance)
        t = tris[index]
        a, b, c = (coords[v] for v in t.vertices)
        ua, ub, uc = (Vector((*uv_data[l].uv, 0.0)) for l in t.loops)
        uv = barycentric_transform(location, a, b, c, ua, ub, uc)
        uvs[s] = (uv.x, uv.y)
        if snap:
            offset = np.array(to_hair @ location) - np.array(to_hair @ root)
            moved[i:i + counts[s]] += offset
    if "surface_uv_coordinate" not in curves.attributes:
        curves.attributes.new("surface_uv_coordinate", "FLOAT2", "CURVE")
    curves.attributes["surface_uv_coordinate"].data.foreach_set("vector", uvs.ravel())
    if snap:
        curves.attributes["position"].data.foreach_set("vector", moved.astype(np.float32).ravel())
    curves.update_tag()
    return worst


# ------------------------------------------------------------------------------------------
# Operators

UP_ITEMS = [
    ("AUTO", "Auto", "the file's own up axis when it declares one (.usda), else Y (geomhair's)"),
    ("Y", "Y up", "the file is Y-up (geomhair, most hair data sets)"),
    ("Z", "Z up", "the file is Z-up (like Blender)"),
]


class ImportGeomhairStrands(bpy.types.Operator, ImportHelper):
    """Import hair strands as a hair Curves object (geomhair's readers)"""
    bl_idname = "import_curves.geomhair"
    bl_label = "Import geomhair strands"
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: StringProperty(default="*.hair;*.ply;*.data;*.usda;*.usd;*.bin;*.obj;*.npy;*.tfx", options={"HIDDEN"})
    up_axis: EnumProperty(name="Up axis", items=UP_ITEMS, default="AUTO")
    scale: FloatProperty(name="Scale", default=1.0, min=1e-9, description="multiply the file's coordinates (metres: 1)")
    radius: FloatProperty(name="Radius", default=0.00005, min=0.0, precision=6,
                          description="strand radius where the file has no thickness")
    head_path: StringProperty(name="Head mesh file", subtype="FILE_PATH",
                              description="a head or scalp mesh with UVs (.ply .obj .off) to import and attach the hair to")
    surface_object: StringProperty(name="Attach to object", description="or: a mesh object of the scene to attach the hair to")
    snap_roots: BoolProperty(name="Snap roots to the surface", default=False,
                             description="move each strand so that its root lies on the head mesh")

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "up_axis")
        layout.prop(self, "scale")
        layout.prop(self, "radius")
        layout.prop(self, "head_path")
        layout.prop_search(self, "surface_object", bpy.data, "objects")
        layout.prop(self, "snap_roots")

    def execute(self, context):
        made = []  # removed again if the import fails half-way
        try:
            t0 = time.perf_counter()
            geomhair = geomhair_module()
            s = geomhair.read_strand_set(self.filepath)
            up = self.up_axis
            if up == "AUTO":
                up = s["up_axis"].upper() if s["up_axis"] else "Y"
            points = file_to_blender(s["points"], up) * self.scale
            radius = self.radius if s["thickness"] is None else np.asarray(s["thickness"]) * 0.5 * self.scale
            name = bpy.path.display_name_from_filepath(self.filepath)
            collection = context.collection or context.scene.collection
            hair = new_hair_curves(name, s["counts"], points, radius, collection)
            made.append(hair)
            hair["geomhair_source"] = self.filepath
            hair["geomhair_up_axis"] = up
            hair["geomhair_scale"] = self.scale
            surface = None
            if self.head_path:
                surface = mesh_object_from_file(geomhair, bpy.path.abspath(self.head_path), up, self.scale, name + "_head",
                                                collection)
                made.append(surface)
            elif self.surface_object:
                surface = bpy.data.objects.get(self.surface_object)
                if surface is None or surface.type != "MESH":
                    raise RuntimeError("no mesh object named '%s'" % self.surface_object)
            if surface is not None:
                worst = attach_to_surface(hair, surface, self.snap_roots)
                hair["geomhair_root_distance"] = worst
            for o in context.view_layer.objects.selected:
                o.select_set(False)
            hair.select_set(True)
            context.view_layer.objects.active = hair
        except Exception as e:  # geomhair.Error names the file and the problem
            for o in made:
                data, kind = o.data, o.type
                bpy.data.objects.remove(o)
                if data is not None and data.users == 0:
                    (bpy.data.hair_curves if kind == "CURVES" else bpy.data.meshes).remove(data)
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "%s: %d strands, %d points in %.2f s" % (self.filepath, len(s["counts"]), len(s["points"]),
                                                                      time.perf_counter() - t0))
        return {"FINISHED"}


class ExportGeomhairStrands(bpy.types.Operator, ExportHelper):
    """Export the active hair Curves object (geomhair's writers; the format from the extension)"""
    bl_idname = "export_curves.geomhair"
    bl_label = "Export geomhair strands"

    filename_ext = ".hair"
    filter_glob: StringProperty(default="*.hair;*.ply", options={"HIDDEN"})
    up_axis: EnumProperty(name="Up axis", items=UP_ITEMS[1:], default="Y")
    world_space: BoolProperty(name="World space", default=True, description="apply the object's transform")
    thickness: BoolProperty(name="Thickness", default=True, description="write 2 × radius as per-point thickness")

    def check(self, context):
        return False  # keep the extension the user typed (.hair or .ply)

    @classmethod
    def poll(cls, context):
        return context.active_object is not None and context.active_object.type == "CURVES"

    def execute(self, context):
        try:
            geomhair = geomhair_module()
            obj = context.active_object
            points, counts, radius = curves_arrays(obj.data)
            p = points.astype(np.float64)
            if self.world_space:
                M = np.array(obj.matrix_world, dtype=np.float64)
                p = p @ M[:3, :3].T + M[:3, 3]
            p = blender_to_file(p, self.up_axis)
            thickness = None
            if self.thickness and radius is not None:
                thickness = radius.astype(np.float64) * 2.0
            geomhair.write_strands(self.filepath, p, counts, thickness=thickness)
        except Exception as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "%s: %d strands, %d points" % (self.filepath, len(counts), len(points)))
        return {"FINISHED"}


def menu_import(self, context):
    self.layout.operator(ImportGeomhairStrands.bl_idname, text="geomhair strands (.hair .ply .data .usda .tfx)")


def menu_export(self, context):
    self.layout.operator(ExportGeomhairStrands.bl_idname, text="geomhair strands (.hair .ply)")


CLASSES = (GeomhairPreferences, ImportGeomhairStrands, ExportGeomhairStrands)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.TOPBAR_MT_file_import.append(menu_import)
    bpy.types.TOPBAR_MT_file_export.append(menu_export)


def unregister():
    bpy.types.TOPBAR_MT_file_export.remove(menu_export)
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)


if __name__ == "__main__":
    register()
