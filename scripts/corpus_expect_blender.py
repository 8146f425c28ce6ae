# What Blender's own importers make of each corpus file, for scripts/corpus-expect: run as
#   blender -b --factory-startup --python scripts/corpus_expect_blender.py -- OUT.json ROOT FILE...
# Each FILE (relative to ROOT) is imported into an empty scene with the importer for its
# format (OBJ: wm.obj_import with no axis conversion; glTF/GLB: import_scene.gltf, whose
# Y-up to Z-up conversion is undone here; PLY, STL: import_mesh.ply, import_mesh.stl); then
# for every mesh object, in world space (matrix_world, the mesh data undeformed: a skin's bind
# pose, a morph's base): triangles after triangulation (loop triangles), how many of them
# have zero area, and the bounds of the corners of those with non-zero area. A failed import
# records its error. The results go to OUT.json, one object per file.
import json
import sys

import bpy
import numpy
from mathutils import Vector

# Blender 3.4's glTF importer uses numpy's `np.bool`, an alias of the builtin `bool` that
# numpy 1.24 (Debian 12's) removed: restore the alias so that the importer runs as upstream's
# bundled numpy would run it.
for name, builtin in [("bool", bool), ("int", int), ("float", float), ("object", object)]:
    if name not in numpy.__dict__:
        setattr(numpy, name, builtin)

argv = sys.argv[sys.argv.index("--") + 1 :]
out_path, root, files = argv[0], argv[1], argv[2:]


def import_file(path):
    lower = path.lower()
    if lower.endswith(".obj"):
        return bpy.ops.wm.obj_import(filepath=path, forward_axis="Y", up_axis="Z")
    if lower.endswith(".gltf") or lower.endswith(".glb"):
        return bpy.ops.import_scene.gltf(filepath=path)
    if lower.endswith(".ply"):
        return bpy.ops.import_mesh.ply(filepath=path)
    return bpy.ops.import_mesh.stl(filepath=path)


def measure(gltf):
    triangles = 0
    zero_area = 0
    lo = [float("inf")] * 3
    hi = [float("-inf")] * 3
    for obj in bpy.context.scene.objects:
        if obj.type != "MESH":
            continue
        mesh = obj.data
        mesh.calc_loop_triangles()
        world = obj.matrix_world
        for tri in mesh.loop_triangles:
            triangles += 1
            if tri.area == 0.0:
                zero_area += 1
                continue
            for v in tri.vertices:
                p = world @ Vector(mesh.vertices[v].co)
                if gltf:
                    p = Vector((p.x, p.z, -p.y))
                for k in range(3):
                    lo[k] = min(lo[k], p[k])
                    hi[k] = max(hi[k], p[k])
    result = {"triangles": triangles, "zero_area": zero_area}
    if triangles > zero_area:
        result["min"] = lo
        result["max"] = hi
    return result


results = {}
for rel in files:
    bpy.ops.wm.read_factory_settings(use_empty=True)
    path = f"{root}/{rel}"
    try:
        status = import_file(path)
        if "FINISHED" not in status:
            results[rel] = {"error": f"import returned {sorted(status)}"}
            continue
    except Exception as e:  # the importer's own refusal: its last line that is not a location
        lines = [l for l in str(e).splitlines() if l.strip() and not l.startswith("Location:")]
        results[rel] = {"error": lines[-1].strip() if lines else repr(e)}
        continue
    gltf = rel.lower().endswith((".gltf", ".glb"))
    results[rel] = measure(gltf)

with open(out_path, "w") as f:
    json.dump(results, f, indent=1, sort_keys=True)
