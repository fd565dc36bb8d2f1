import bpy, sys, math
import numpy
if not hasattr(numpy, "bool"):
    numpy.bool = bool  # Blender 3.4 importer vs numpy 1.24 (Debian 12)
# Renders a .glb with Blender (headless, Workbench engine) to check what a person sees:
#   xvfb-run -a blender -b --python tools/blender/render_glb.py -- FILE.glb OUT.png [FRAME]
# at the animation's FRAME (scene frames at the file's 30 fps; default the first).
argv = sys.argv[sys.argv.index("--") + 1:]
src, out = argv[0], argv[1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.context.scene.render.fps = 30
bpy.ops.import_scene.gltf(filepath=src)
bpy.context.scene.frame_set(int(argv[2]) if len(argv) > 2 else 0)
bpy.context.view_layer.update()
objs = [o for o in bpy.data.objects if o.type == 'MESH']
print("meshes", len(objs), "empties", len([o for o in bpy.data.objects if o.type == 'EMPTY']))
import mathutils
lo = mathutils.Vector((1e9,1e9,1e9)); hi = -lo
depsgraph = bpy.context.evaluated_depsgraph_get()
for o in objs:
    ev = o.evaluated_get(depsgraph)
    for c in ev.bound_box:
        w = ev.matrix_world @ mathutils.Vector(c)
        lo = mathutils.Vector(map(min, lo, w)); hi = mathutils.Vector(map(max, hi, w))
print("bounds", tuple(round(x,3) for x in lo), tuple(round(x,3) for x in hi))
cam = bpy.data.cameras.new("cam"); co = bpy.data.objects.new("cam", cam); bpy.context.scene.collection.objects.link(co)
centre = (lo + hi) / 2
co.location = centre + mathutils.Vector((2.2, -3.0, 0.6))
d = centre - co.location
co.rotation_euler = d.to_track_quat('-Z', 'Y').to_euler()
bpy.context.scene.camera = co
light = bpy.data.lights.new("sun", 'SUN'); lo_ = bpy.data.objects.new("sun", light); bpy.context.scene.collection.objects.link(lo_)
lo_.rotation_euler = (0.8, 0.2, 0.5)
s = bpy.context.scene
s.render.engine = 'BLENDER_WORKBENCH'
s.display.shading.light = 'STUDIO'
s.display.shading.color_type = 'MATERIAL'
s.render.resolution_x, s.render.resolution_y = 640, 800
s.render.filepath = out
bpy.ops.render.render(write_still=True)
