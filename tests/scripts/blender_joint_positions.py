"""Imports a COLLADA file into Blender and writes joint positions over time.

Used by tests/core/formats/blender_roundtrip_test.cc to check that Blender
reads posebridge's COLLADA export back exactly. Run as

  blender -b --factory-startup --python blender_joint_positions.py -- \
      REQUEST.json RESULT.json

REQUEST.json: {"dae": PATH, "fps": 25.0, "times_s": [0.0, 0.04, ...]}
RESULT.json:  {"blender_version": "3.4.1", "scene_fps": 25, "scene_fps_base": 1.0,
               "armatures": [NAME, ...],
               "armature_matrix_world": [[4 rows of 4]],
               "rest_heads": {BONE: [x, y, z]},   # armature space
               "samples": [{"time_s": t, "frame": f, "subframe": s,
                            "heads": {BONE: [x, y, z]}}, ...]}
Positions are Blender world space (arm.matrix_world @ pose_bone.head) after
scene.frame_set(), in Blender units (the import keeps metres: the file says
meter="1"). The importer turns Y_UP into Blender's Z_UP through the armature
object's matrix, so a posebridge (x, y, z) is Blender's (x, -z, y).

The scene's frame rate is set to the file's sampling rate *before* the import,
because the importer converts COLLADA times to frames with the scene's fps.
Exits non-zero on any error, with the traceback on stderr.
"""

import json
import math
import os
import sys
import traceback


def scene_fps_for(fps):
    """Blender stores fps as an integer plus a float divisor (fps_base)."""
    fps_int = max(1, int(round(fps)))
    return fps_int, fps_int / fps


def main(argv):
    import bpy  # Only inside Blender.

    if "--" not in argv:
        raise SystemExit("usage: blender -b --python %s -- REQUEST.json RESULT.json"
                         % argv[0])
    args = argv[argv.index("--") + 1:]
    if len(args) != 2:
        raise SystemExit("expected REQUEST.json RESULT.json, got %r" % args)
    with open(args[0], encoding="utf-8") as f:
        request = json.load(f)

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    fps = float(request["fps"])
    scene.render.fps, scene.render.fps_base = scene_fps_for(fps)
    blender_fps = scene.render.fps / scene.render.fps_base

    result = bpy.ops.wm.collada_import(filepath=request["dae"])
    if "FINISHED" not in result:
        raise RuntimeError("collada_import returned %r" % (result,))

    armatures = [o for o in scene.objects if o.type == "ARMATURE"]
    if len(armatures) != 1:
        raise RuntimeError("expected one armature, got %r"
                           % [o.name for o in armatures])
    arm = armatures[0]
    if arm.animation_data is None or arm.animation_data.action is None:
        raise RuntimeError("the armature has no action: animation not imported")

    rest_heads = {b.name: list(b.head_local) for b in arm.data.bones}
    samples = []
    for t in request["times_s"]:
        frame_f = float(t) * blender_fps
        frame = int(math.floor(frame_f + 1e-9))
        subframe = max(0.0, frame_f - frame)
        if subframe < 1e-9:
            subframe = 0.0
        scene.frame_set(frame, subframe=subframe)
        bpy.context.view_layer.update()
        world = arm.matrix_world
        heads = {pb.name: list(world @ pb.head) for pb in arm.pose.bones}
        samples.append({"time_s": t, "frame": frame, "subframe": subframe,
                        "heads": heads})

    out = {
        "blender_version": bpy.app.version_string,
        "scene_fps": scene.render.fps,
        "scene_fps_base": scene.render.fps_base,
        "armatures": [a.name for a in armatures],
        "armature_matrix_world": [list(row) for row in arm.matrix_world],
        "rest_heads": rest_heads,
        "samples": samples,
    }
    with open(args[1], "w", encoding="utf-8") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    try:
        main(sys.argv)
    except SystemExit as e:
        # Blender would swallow a plain SystemExit from --python; keep it fatal.
        sys.stderr.write("blender_joint_positions.py: %s\n" % (e,))
        sys.stderr.flush()
        os._exit(e.code if isinstance(e.code, int) and e.code else 2)
    except BaseException:  # noqa: BLE001 - any failure must fail the test.
        traceback.print_exc()
        sys.stderr.flush()
        os._exit(1)
    sys.stdout.flush()
    os._exit(0)
