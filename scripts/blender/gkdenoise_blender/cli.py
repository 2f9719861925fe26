# SPDX-License-Identifier: GPL-3.0-or-later
# Copyright Contributors to the gkdenoise project.
"""Denoise a Cycles shot from the command line: the render-farm form of the add-on.

Inside Blender (the .blend is Blender's own argument; ours follow '--'):
    blender -b shot.blend -P cli.py -- --frames 1-10 [--output-dir DIR]
With the bpy module from PyPI (bpy 4.2):
    python cli.py shot.blend --frames 1-10 [--output-dir DIR]
    python -m gkdenoise_blender.cli shot.blend ...      (from scripts/blender)

It does what the add-on's operators do and needs no add-on to be enabled:
the choices the panel keeps in the .blend are arguments here.
"""

import argparse
import importlib
import os
import sys

if __package__:
    from . import pipeline
else:  # run as a file: blender -P cli.py, python cli.py
    sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    from gkdenoise_blender import pipeline

PACKAGE = __package__ or "gkdenoise_blender"
PROG = "gkdenoise_blender"

USAGE = """
  blender -b SHOT.blend -P cli.py -- [--frames RANGE] [--output-dir DIR] [options]
  python cli.py SHOT.blend [--frames RANGE] [--output-dir DIR] [options]"""

EPILOG = f"""\
For each frame it sets the frame, exports the scene as gkrender reads it
(camera, volume, suns, world colour, pixel filter), runs
  gkrender --scene F.json --guides-only --layer-prefix VIEWLAYER -o F_guides.exr
  gkdenoise F.exr F_guides.exr --chappend --denoise -o F_denoised.exr
and leaves:
  <output>/<name>_denoised.exr         the denoised frame (every Cycles layer kept,
                                       header gkdenoise:filter, gkdenoise:params)
  <output>/gkdenoise/<name>.json       the scene gkrender saw at that frame
  <output>/gkdenoise/<name>_guides.exr only with --keep-guides
where <name>.exr is the frame Blender writes (Output Properties > Output) and
<output> is its folder, or --output-dir.

The render must be an OpenEXR MultiLayer file of one view layer with the
Volume Direct and Volume Indirect passes; --render turns those on and renders.

Programs: --gkrender/--gkdenoise, else ${pipeline.BIN_DIR_ENV}/<name>, else PATH.
Exit status: 0 done, 1 a frame could not be denoised (the message names it),
2 bad arguments.

Examples:
  blender -b shot.blend -P cli.py -- --frames 1001-1048 --render
  blender -b shot.blend -P cli.py -- --frames 1-100x4 --output-dir /farm/dn/shot
  python cli.py shot.blend --frames 12 --gkrender /opt/gk/bin/gkrender \\
      --gkdenoise /opt/gk/bin/gkdenoise
"""


def parse_arguments(argv):
    parser = argparse.ArgumentParser(
        prog=PROG, usage=USAGE, description=__doc__.splitlines()[0], epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("blend", nargs="?",
                        help="the .blend to open (with the bpy module; inside Blender, "
                             "give it to blender instead)")
    parser.add_argument("--frames", metavar="RANGE",
                        help="frames as gkrender spells them: 7, 1-48, 1-48x2, 3,5,7 "
                             "(default: the scene's frame range and step)")
    parser.add_argument("--output-dir", metavar="DIR", default="",
                        help="where the denoised frames go (default: beside Blender's "
                             "output)")
    parser.add_argument("--render", action="store_true",
                        help="render each frame with Cycles first, turning on the "
                             "Volume passes and OpenEXR MultiLayer (it says so)")
    parser.add_argument("--scene", metavar="NAME",
                        help="the scene to denoise (default: the file's active scene)")
    parser.add_argument("--object", metavar="NAME", default="",
                        help="the volume object (default: the first rendered volume)")
    parser.add_argument("--gkrender", metavar="PATH", default="",
                        help="the gkrender program, or its folder")
    parser.add_argument("--gkdenoise", metavar="PATH", default="",
                        help="the gkdenoise program, or its folder")
    parser.add_argument("--guide-spp", metavar="N", type=int,
                        default=pipeline.DEFAULT_GUIDE_SPP,
                        help="samples per pixel of gkrender's guides (default "
                             f"{pipeline.DEFAULT_GUIDE_SPP}; 0: the scene's Cycles samples)")
    parser.add_argument("--keep-guides", action="store_true",
                        help="keep gkrender's guide EXRs in the gkdenoise folder")
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="print errors and warnings only")
    args = parser.parse_args(argv)
    if args.guide_spp < 0:
        parser.error(f"--guide-spp {args.guide_spp} must be 0 or more")
    return args


def script_arguments():
    """Our arguments: after '--' inside Blender, all of them under plain Python."""
    bpy = sys.modules.get("bpy")
    if bpy is not None and bpy.app.binary_path:
        return sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    return sys.argv[1:]


def open_scene(args):
    """The scene to denoise, from a saved .blend (its paths are relative to it)."""
    import bpy
    if args.blend:
        if not os.path.isfile(args.blend):
            raise pipeline.PipelineError(f"no .blend file '{args.blend}'")
        try:
            bpy.ops.wm.open_mainfile(filepath=os.path.abspath(args.blend))
        except RuntimeError as error:
            raise pipeline.PipelineError(f"cannot open '{args.blend}': {error}") from None
    if not bpy.data.filepath:
        raise pipeline.PipelineError("no .blend is open: give it to blender (blender -b "
                                     "SHOT.blend -P cli.py -- ...) or, with the bpy "
                                     "module, as the first argument")
    if not args.scene:
        return bpy.context.scene
    if args.scene not in bpy.data.scenes:
        names = ", ".join(scene.name for scene in bpy.data.scenes)
        raise pipeline.PipelineError(f"no scene '{args.scene}' (scenes: {names})")
    return bpy.data.scenes[args.scene]


def run(args):
    programs = pipeline.find_programs(args.gkrender, args.gkdenoise)
    frames = pipeline.parse_frames(args.frames) if args.frames else None
    import bpy  # only after --help has had its say: importing bpy takes a while
    shot = importlib.import_module(".shot", PACKAGE)
    scene = open_scene(args)
    options = pipeline.Options(output_dir=args.output_dir, guide_spp=args.guide_spp,
                               keep_guides=args.keep_guides, object_name=args.object)
    # The exporter and Cycles read the context's scene: make it this one.
    with bpy.context.temp_override(scene=scene):
        job = shot.ShotJob(scene, frames or shot.scene_frames(scene), programs, options,
                           render=args.render)
        run_job(job, args.quiet)


def run_job(job, quiet):
    for change in job.changes:
        print(f"{PROG}: {change}", flush=True)
    try:
        for step in job.steps():
            if not quiet:
                print(f"{PROG}: {step.text} ({step.done}/{job.total})", flush=True)
    finally:
        for warning in job.warnings:  # each names its source: "gkdenoise: warning: ..."
            print(warning, file=sys.stderr)
    if not quiet:
        print(f"{PROG}: wrote {len(job.finished)} frame(s), last "
              f"{job.finished[-1].denoised}", flush=True)


def main(argv=None):
    args = parse_arguments(script_arguments() if argv is None else argv)
    try:
        run(args)
    except pipeline.PipelineError as error:
        if error.details:
            print(error.details.rstrip(), file=sys.stderr)
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
