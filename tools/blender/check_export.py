import bpy, sys, json
import numpy
if not hasattr(numpy, "bool"):
    numpy.bool = bool  # Blender 3.4 importer vs numpy 1.24 (Debian 12)
# Imports a physdiff export (.glb or .bvh) into Blender, headless, and compares the world
# positions of the feet (and every other joint) with physdiff's forward kinematics:
#   physdiff info MOTION --positions > ref.json
#   blender -b --python tools/blender/check_export.py -- FILE.glb|FILE.bvh ref.json [PREFIX [SHIFT_Z]]
# PREFIX selects one character of a side-by-side .glb ("physics/", "kinematic/") and SHIFT_Z its
# offset along physdiff's +Z (1.0 for the second character). Prints one JSON line:
# {"file", "frames", "expected_frames", "worst_mm", "worst_foot_mm", "checked", "joints_compared",
#  "skinned_meshes", "skin_moves_mm"} and exits 1 when the frame count differs, no joint was found
# or a foot is off by 1 cm or more. A joint is an object, or a bone where the mannequin's skin
# binds it; skinned_meshes counts the meshes with an armature modifier, skin_moves_mm how far
# their vertices move over the checked frames.
argv = sys.argv[sys.argv.index("--") + 1:]
src, ref_path = argv[0], argv[1]
prefix = argv[2] if len(argv) > 2 else ""
shift_z = float(argv[3]) if len(argv) > 3 else 0.0
ref = json.load(open(ref_path))
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
# The glTF importer turns seconds into frames at the scene's rate: make it the motion's.
scene.render.fps, scene.render.fps_base = int(round(ref["fps"])), 1.0
if src.lower().endswith(".bvh"):
    # Blender 3.4's BVH importer opens with mode "rU", which Python 3.11 no longer accepts.
    import builtins
    _open = builtins.open
    builtins.open = lambda f, mode="r", *a, **k: _open(f, mode.replace("U", ""), *a, **k)
    bpy.ops.import_anim.bvh(filepath=src, update_scene_fps=True, update_scene_duration=True)
    arm = [o for o in bpy.data.objects if o.type == 'ARMATURE'][0]
    action = arm.animation_data.action
    def position(name):
        return arm.matrix_world @ arm.pose.bones[name].head
else:
    bpy.ops.import_scene.gltf(filepath=src)
    objs = {o.name: o for o in bpy.data.objects}
    arms = [o for o in bpy.data.objects if o.type == 'ARMATURE']
    actions = list(bpy.data.actions)
    action = None
    def position(name):
        # A joint node is an object, or a bone where a skin (the mannequin) binds it.
        if prefix + name in objs:
            return objs[prefix + name].matrix_world.translation
        for a in arms:
            b = a.pose.bones.get(prefix + name)
            if b is not None:
                return a.matrix_world @ b.head
        raise KeyError(name)
frames = None
if action is not None:
    lo, hi = action.frame_range
    frames = int(round(hi - lo)) + 1
else:
    lo = min(a.frame_range[0] for a in bpy.data.actions)
    hi = max(a.frame_range[1] for a in bpy.data.actions)
    frames = int(round(hi - lo)) + 1
expected = len(ref["positions"])
fps_ratio = scene.render.fps / scene.render.fps_base / ref["fps"]
skinned = [o for o in bpy.data.objects if o.type == 'MESH' and any(m.type == 'ARMATURE' for m in o.modifiers)]
def skin_vertices():
    out = []
    for o in skinned:
        ev = o.evaluated_get(bpy.context.evaluated_depsgraph_get())
        out += [ev.matrix_world @ v.co for v in ev.to_mesh().vertices]
        ev.to_mesh_clear()
    return out
worst = worst_foot = 0.0
compared = 0
checked = []
first_skin = None
skin_moves = 0.0
for f in sorted(set([0, expected // 3, (2 * expected) // 3, expected - 1])):
    scene.frame_set(int(round(lo + f * fps_ratio)))
    bpy.context.view_layer.update()
    for j, name in enumerate(ref["joints"]):
        try:
            p = position(name)
        except KeyError:
            continue
        x, y, z = ref["positions"][f][j]
        z += shift_z
        # physdiff is +Y up; Blender's importers turn that into +Z up: (x, y, z) -> (x, -z, y).
        d = ((p.x - x) ** 2 + (p.y + z) ** 2 + (p.z - y) ** 2) ** 0.5 * 1000.0
        worst = max(worst, d)
        compared += 1
        if "ankle" in name:
            worst_foot = max(worst_foot, d)
    checked.append(f)
    # How far the skinned meshes' vertices moved since the first checked frame (they deform).
    now = skin_vertices()
    if first_skin is None:
        first_skin = now
    elif now:
        skin_moves = max(skin_moves, max((a - b).length for a, b in zip(now, first_skin)) * 1000.0)
ok = frames == expected and worst_foot < 10.0 and compared > 0
print(json.dumps({"file": src, "frames": frames, "expected_frames": expected, "worst_mm": round(worst, 3),
                  "worst_foot_mm": round(worst_foot, 3), "checked": checked, "joints_compared": compared,
                  "skinned_meshes": len(skinned), "skin_moves_mm": round(skin_moves, 1), "ok": ok}))
sys.exit(0 if ok else 1)
