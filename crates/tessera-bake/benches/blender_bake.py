# Blender's Cycles normal bake, the peer of benches/peer.rs. Run as
#   blender -b --factory-startup -t THREADS --python blender_bake.py -- HIGH.obj LOW.obj OUT.f32 SIZE EXTRUSION MAX_RAY
# Bakes HIGH's tangent-space normals into LOW's UV layout (selected to active, no cage: rays from
# EXTRUSION above LOW, MAX_RAY long), prints "BAKE_SECONDS s" for the bake call alone, and writes
# the float RGBA texels (rows bottom-up, Blender's order) raw to OUT.
import sys
import time

import bpy
import numpy as np

high_path, low_path, out_path, size, extrusion, max_ray = sys.argv[sys.argv.index("--") + 1:]
size = int(size)

bpy.ops.wm.read_factory_settings(use_empty=True)


def load(path):
    bpy.ops.wm.obj_import(filepath=path, forward_axis="Y", up_axis="Z")
    obj = bpy.context.selected_objects[0]
    # Smooth shading with the file's normals (custom split normals need auto smooth in 3.4).
    for p in obj.data.polygons:
        p.use_smooth = True
    obj.data.use_auto_smooth = True
    return obj


high = load(high_path)
low = load(low_path)

scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 1
# Without this the bake writes nothing (Blender 3.4).
scene.cycles.use_denoising = False

image = bpy.data.images.new("bake", size, size, float_buffer=True)
image.colorspace_settings.name = "Non-Color"
material = bpy.data.materials.new("bake")
material.use_nodes = True
node = material.node_tree.nodes.new("ShaderNodeTexImage")
node.image = image
material.node_tree.nodes.active = node
low.data.materials.clear()
low.data.materials.append(material)

bpy.ops.object.select_all(action="DESELECT")
high.select_set(True)
low.select_set(True)
bpy.context.view_layer.objects.active = low

start = time.perf_counter()
bpy.ops.object.bake(
    type="NORMAL",
    normal_space="TANGENT",
    use_selected_to_active=True,
    cage_extrusion=float(extrusion),
    max_ray_distance=float(max_ray),
    margin=16,
)
print("BAKE_SECONDS", time.perf_counter() - start, flush=True)

pixels = np.empty(size * size * 4, dtype=np.float32)
image.pixels.foreach_get(pixels)
pixels.astype("<f4").tofile(out_path)
