# SPDX-License-Identifier: Apache-2.0
# Copyright Contributors to the gkdenoise project.
"""The gkdenoise Blender extension, end to end, with bpy 4.2 from PyPI.

Builds a tiny Cycles shot around testdata/cloud.vdb (32x24, 4 spp, an
animated camera), enables the add-on from scripts/blender/gkdenoise_blender,
renders and denoises two frames through its operator, and checks what it
leaves beside Blender's output; then the failures a user can cause, the
command line, the exporter's VDB paths, and the extension zip.

    GK_GKRENDER_BIN=build/bin/gkrender GK_GKDENOISE_BIN=build/bin/gkdenoise \\
        .venv-interop/bin/python tests/blender/test_blender_addon.py -v

ctest runs it as `blender_addon` (tests/blender/run_blender_tests.sh), and
skips it when no Python with bpy is found.
"""

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import tomllib
import unittest
import zipfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCRIPTS = os.path.join(ROOT, "scripts", "blender")
PACKAGE_DIR = os.path.join(SCRIPTS, "gkdenoise_blender")
WORK = tempfile.mkdtemp(prefix="gk_blender_addon_")
# Before bpy is imported: installs and preferences go here, not to ~/.config.
os.environ["BLENDER_USER_RESOURCES"] = os.path.join(WORK, "blender_user")
sys.path.insert(0, SCRIPTS)

import bpy  # noqa: E402  (first: it puts addon_utils on sys.path)
import addon_utils  # noqa: E402
from mathutils import Vector  # noqa: E402

from gkdenoise_blender import pipeline, shot  # noqa: E402
from gkdenoise_blender.export_scene import write_scene  # noqa: E402

GKRENDER = os.path.abspath(os.environ.get("GK_GKRENDER_BIN",
                                          os.path.join(ROOT, "build", "bin", "gkrender")))
GKDENOISE = os.path.abspath(os.environ.get("GK_GKDENOISE_BIN",
                                           os.path.join(ROOT, "build", "bin", "gkdenoise")))
ADDON = "gkdenoise_blender"
SHOT = os.path.join(WORK, "shot")
RENDER_DIR = os.path.join(SHOT, "render")
BLEND = os.path.join(SHOT, "shot.blend")
FRAMES = (1, 2)


def build_scene():
    """testdata/cloud.vdb beside the .blend, a sun, a moving camera: 32x24, 4 spp."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    os.makedirs(SHOT, exist_ok=True)
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 4
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.use_denoising = False
    scene.render.resolution_x, scene.render.resolution_y = 32, 24
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.render.image_settings.file_format = "OPEN_EXR_MULTILAYER"
    scene.render.filepath = os.path.join(RENDER_DIR, "shot_")
    layer = scene.view_layers[0]
    layer.cycles.use_pass_volume_direct = True
    layer.cycles.use_pass_volume_indirect = True
    add_volume(scene)
    add_sun(scene)
    add_camera(scene)
    scene.frame_start, scene.frame_end = FRAMES[0], FRAMES[-1]
    bpy.ops.wm.save_as_mainfile(filepath=BLEND)
    return scene


def add_volume(scene):
    vdb = os.path.join(SHOT, "cloud.vdb")
    shutil.copy(os.path.join(ROOT, "testdata", "cloud.vdb"), vdb)
    volume = bpy.data.volumes.new("Cloud")
    volume.filepath = vdb
    obj = bpy.data.objects.new("Cloud", volume)
    scene.collection.objects.link(obj)
    material = bpy.data.materials.new("Cloud")
    material.use_nodes = True
    nodes = material.node_tree.nodes
    nodes.clear()
    principled = nodes.new("ShaderNodeVolumePrincipled")
    principled.inputs["Density"].default_value = 30.0
    output = nodes.new("ShaderNodeOutputMaterial")
    material.node_tree.links.new(principled.outputs["Volume"], output.inputs["Volume"])
    volume.materials.append(material)


def add_sun(scene):
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", "SUN"))
    sun.data.energy = 3.0
    scene.collection.objects.link(sun)
    sun.rotation_euler = Vector((-0.5, 0.3, -1.0)).to_track_quat("-Z", "Y").to_euler()


def add_camera(scene):
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    camera.data.angle = math.radians(50)
    scene.collection.objects.link(camera)
    scene.camera = camera
    for frame, x in zip(FRAMES, (0.3, 0.6)):
        camera.location = (x, -3.4, 0.5)
        camera.rotation_euler = (Vector((0.1, 0, 0.2)) - camera.location).to_track_quat(
            "-Z", "Y").to_euler()
        camera.keyframe_insert("location", frame=frame)
        camera.keyframe_insert("rotation_euler", frame=frame)


def raise_error(error):
    raise error


def addon_preferences():
    return bpy.context.preferences.addons[ADDON].preferences


def files_of(frame, output_dir=""):
    return pipeline.frame_files(frame, os.path.join(RENDER_DIR, f"shot_{frame:04d}.exr"),
                                output_dir)


def exr_header(path):
    return pipeline.read_exr_header(path)


def write_failing_program(name, message):
    path = os.path.join(WORK, "fake", name)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(f"#!/bin/sh\necho \"{message}\" >&2\nexit 3\n")
    os.chmod(path, 0o755)
    return path


class FakeLayout:
    """Records what a draw function asks for; prop() checks the property exists."""

    def __init__(self):
        self.labels, self.operators = [], []

    def __getattr__(self, name):  # column, row, box, separator...
        return lambda *args, **kwargs: self

    def prop(self, data, name, **_):
        getattr(data, name)

    def label(self, text="", **_):
        self.labels.append(text)

    def operator(self, idname, **_):
        self.operators.append(idname)
        return type("OperatorProperties", (), {})()


class Drawn:
    """Stands for a Panel, a Menu or the preferences: a layout and attributes."""

    def __init__(self, **attributes):
        self.layout = FakeLayout()
        self.__dict__.update(attributes)


class PreferencesSet:
    """Sets the add-on's program paths for a block, and puts them back."""

    def __init__(self, **paths):
        self.paths = paths

    def __enter__(self):
        preferences = addon_preferences()
        self.saved = {k: getattr(preferences, k) for k in self.paths}
        for key, value in self.paths.items():
            setattr(preferences, key, value)

    def __exit__(self, *_):
        for key, value in self.saved.items():
            setattr(addon_preferences(), key, value)


class AddonTest(unittest.TestCase):
    """One render of the shot through the add-on, then checks on what it left."""

    @classmethod
    def setUpClass(cls):
        for program in (GKRENDER, GKDENOISE):
            if not os.access(program, os.X_OK):
                raise unittest.SkipTest(f"no program at {program}: build first, or set "
                                        "GK_GKRENDER_BIN and GK_GKDENOISE_BIN")
        cls.scene = build_scene()
        addon_utils.enable(ADDON, default_set=True, handle_error=raise_error)
        preferences = addon_preferences()
        preferences.gkrender_path = GKRENDER
        preferences.gkdenoise_path = GKDENOISE
        cls.result = bpy.ops.gkdenoise.denoise_frames(render=True)

    @classmethod
    def tearDownClass(cls):
        addon_utils.disable(ADDON, default_set=True)

    def test_render_and_denoise_finishes(self):
        self.assertEqual(self.result, {"FINISHED"})

    def test_denoised_frames_lie_beside_blenders_output(self):
        for frame in FRAMES:
            files = files_of(frame)
            self.assertTrue(os.path.isfile(files.beauty), files.beauty)
            self.assertEqual(os.path.dirname(files.denoised), RENDER_DIR)
            self.assertTrue(os.path.isfile(files.denoised), files.denoised)
            self.assertTrue(os.path.isfile(files.scene), files.scene)
            self.assertFalse(os.path.exists(files.guides), "guides are removed by default")

    def test_denoised_frames_keep_the_cycles_layers_and_name_the_filter(self):
        for frame in FRAMES:
            header = exr_header(files_of(frame).denoised)
            channels = set(header["channels"])
            for layer in ("Combined", "VolumeDir", "VolumeInd"):
                self.assertIn(f"ViewLayer.{layer}.R", channels)
            self.assertIn("ViewLayer.Combined.A", channels)
            self.assertIn("ViewLayer.VolumeInd_denoised.R", channels)
            self.assertIn("gkdenoise:filter", header["strings"])

    def test_denoised_pixels_are_finite(self):
        try:
            import numpy
            import OpenEXR
        except ImportError:
            self.skipTest("the OpenEXR and numpy modules are not installed")
        for frame in FRAMES:
            with OpenEXR.File(files_of(frame).denoised, separate_channels=True) as exr:
                channels = exr.channels()
                for name in ("R", "G", "B", "A"):
                    pixels = channels[f"ViewLayer.Combined.{name}"].pixels
                    self.assertEqual(pixels.shape, (24, 32))
                    self.assertTrue(numpy.isfinite(pixels).all(), f"frame {frame} {name}")
                self.assertGreater(channels["ViewLayer.Combined.A"].pixels.max(), 0.1,
                                   "the cloud is in view")

    def test_each_frame_exports_its_own_camera(self):
        cameras = []
        for frame in FRAMES:
            with open(files_of(frame).scene) as f:
                cameras.append(json.load(f)["camera"]["matrix"])
        self.assertNotEqual(cameras[0], cameras[1])

    def test_the_scene_frame_is_restored(self):
        self.assertEqual(self.scene.frame_current, 1)

    def test_render_result_is_saved_and_denoised(self):
        self.scene.frame_set(3)
        try:
            bpy.ops.render.render()
            self.assertEqual(bpy.ops.gkdenoise.denoise_render_result(), {"FINISHED"})
        finally:
            self.scene.frame_set(1)
        self.assertTrue(os.path.isfile(files_of(3).beauty))
        self.assertIn("gkdenoise:filter", exr_header(files_of(3).denoised)["strings"])

    def test_output_dir_and_kept_guides(self):
        output = os.path.join(WORK, "elsewhere")
        settings = self.scene.gkdenoise
        settings.output_dir, settings.keep_guides = output, True
        try:
            self.assertEqual(bpy.ops.gkdenoise.denoise_frames(frames="2"), {"FINISHED"})
        finally:
            settings.output_dir, settings.keep_guides = "", False
        files = files_of(2, output)
        self.assertTrue(os.path.isfile(files.denoised))
        self.assertTrue(os.path.isfile(files.guides))
        self.assertIn("ViewLayer.mask.Y", exr_header(files.guides)["channels"])

    # --- failures a user can cause: one clear error, no traceback ---

    def assert_reported(self, pattern, **operator_arguments):
        with self.assertRaises(RuntimeError) as caught:
            bpy.ops.gkdenoise.denoise_frames(**operator_arguments)
        message = str(caught.exception)
        self.assertNotIn("Traceback", message)
        self.assertRegex(message, pattern)
        return message

    def test_a_bad_gkrender_path_is_reported(self):
        with PreferencesSet(gkrender_path="/nonexistent/gkrender"):
            self.assert_reported(r"^Error: gkdenoise: gkrender not found at "
                                 r"'/nonexistent/gkrender'; correct the path \(Preferences "
                                 r"> Add-ons > gkdenoise", frames="1")

    def test_a_failing_program_is_reported_with_its_message_and_file(self):
        fake = write_failing_program("gkrender", "gkrender: cannot open OpenVDB file 'x'")
        with PreferencesSet(gkrender_path=fake):
            self.assert_reported(r"gkrender failed making '.*shot_0001_guides\.exr' "
                                 r"\(exit 3\): gkrender: cannot open OpenVDB file 'x'",
                                 frames="1")

    def test_a_scene_without_a_volume_is_reported(self):
        volume = bpy.data.objects["Cloud"]
        volume.hide_render = True
        try:
            self.assert_reported(r"the scene has no rendered volume object", frames="1")
        finally:
            volume.hide_render = False

    def test_a_frame_not_rendered_is_reported(self):
        self.assert_reported(r"frame 7: no render at '.*shot_0007\.exr'; render the "
                             r"frames first", frames="7")

    def test_a_misspelled_frame_range_is_reported(self):
        self.assert_reported(r"frames '1-x': '1-x' is not a frame", frames="1-x")

    def test_missing_passes_are_named_and_set_up(self):
        layer = self.scene.view_layers[0]
        layer.cycles.use_pass_volume_indirect = False
        try:
            self.assertIn("the Volume Indirect pass is off (View Layer Properties > "
                          "Passes > Light > Volume)", shot.settings_problems(self.scene))
            self.assert_reported(r"Volume Indirect pass is off", frames="1")
            self.assertEqual(bpy.ops.gkdenoise.setup_passes(), {"FINISHED"})
            self.assertTrue(layer.cycles.use_pass_volume_indirect)
            self.assertEqual(shot.settings_problems(self.scene), [])
        finally:
            layer.cycles.use_pass_volume_indirect = True

    def test_a_dot_in_the_view_layer_name_is_refused_with_a_new_name(self):
        layer = self.scene.view_layers[0]
        layer.name = "Shot.001"
        try:
            self.assertIn("rename it (for example 'Shot_001')",
                          "; ".join(shot.settings_problems(self.scene)))
            self.assert_reported(r"view layer 'Shot\.001' has a '\.' in its name", frames="1")
        finally:
            layer.name = "ViewLayer"

    # --- the UI, drawn into a stand-in layout (no window in the background) ---

    def test_the_panel_draws_its_settings_and_buttons(self):
        from gkdenoise_blender import ui
        panel = Drawn()
        ui.GKDENOISE_PT_output.draw(panel, bpy.context)
        self.assertIn("gkdenoise.denoise_frames", panel.layout.operators)
        self.assertIn("gkdenoise.denoise_render_result", panel.layout.operators)
        self.assertIn("Writes shot_0001_denoised.exr", panel.layout.labels)
        self.assertIn(f"in {RENDER_DIR}", panel.layout.labels)
        menu = Drawn()
        ui.draw_render_menu(menu, bpy.context)
        self.assertEqual(len(menu.layout.operators), 3)

    def test_the_preferences_show_which_programs_they_found(self):
        from gkdenoise_blender import preferences
        drawn = Drawn(gkrender_path=GKRENDER, gkdenoise_path="/nonexistent/gkdenoise")
        preferences.GKDenoisePreferences.draw(drawn, bpy.context)
        self.assertIn(f"Uses {GKRENDER}", drawn.layout.labels)
        self.assertTrue([text for text in drawn.layout.labels
                         if text.startswith("gkdenoise not found at '/nonexistent")])

    def test_invoking_in_the_background_runs_it_through(self):
        result = bpy.ops.gkdenoise.denoise_frames("INVOKE_DEFAULT", frames="1")
        self.assertEqual(result, {"FINISHED"})

    # --- the command line ---

    def run_cli(self, *arguments):
        return subprocess.run([sys.executable, os.path.join(PACKAGE_DIR, "cli.py"),
                               *arguments], capture_output=True, text=True, timeout=300)

    def test_cli_help_teaches_both_forms(self):
        result = self.run_cli("--help")
        self.assertEqual(result.returncode, 0, result.stderr)
        for text in ("blender -b SHOT.blend -P cli.py --", "python cli.py SHOT.blend",
                     "--frames", "--output-dir", "_denoised.exr", "GKDENOISE_BIN_DIR"):
            self.assertIn(text, result.stdout)

    def test_cli_denoises_a_saved_blend(self):
        output = os.path.join(WORK, "cli")
        result = self.run_cli(BLEND, "--frames", "1-2", "--output-dir", output,
                              "--gkrender", GKRENDER, "--gkdenoise", GKDENOISE)
        self.assertEqual(result.returncode, 0, result.stdout + result.stderr)
        for frame in FRAMES:
            self.assertTrue(os.path.isfile(files_of(frame, output).denoised))
        self.assertIn("wrote 2 frame(s)", result.stdout)

    def test_cli_reports_a_missing_program_and_exits_1(self):
        result = self.run_cli(BLEND, "--gkrender", GKRENDER, "--gkdenoise", "/nonexistent/bin")
        self.assertEqual(result.returncode, 1)
        self.assertNotIn("Traceback", result.stderr)
        self.assertIn("gkdenoise_blender: error: gkdenoise not found at '/nonexistent/bin'",
                      result.stderr)

    # --- the exporter ---

    def test_vdb_beside_or_below_the_scene_file_is_relative(self):
        beside = write_scene(self.scene, os.path.join(SHOT, "beside.json"), warn=print)
        self.assertEqual(beside["medium"]["vdb"], "cloud.vdb")
        above = os.path.join(WORK, "above.json")
        self.assertEqual(write_scene(self.scene, above, warn=print)["medium"]["vdb"],
                         "shot/cloud.vdb")
        below = write_scene(self.scene, os.path.join(SHOT, "sub", "below.json"), warn=print)
        self.assertEqual(below["medium"]["vdb"], os.path.join(SHOT, "cloud.vdb"))

    def test_gkrender_reads_a_relative_vdb_from_the_scene_files_folder(self):
        scene_file = os.path.join(SHOT, "portable.json")
        write_scene(self.scene, scene_file, warn=print)
        guides = os.path.join(WORK, "portable_guides.exr")
        result = subprocess.run([GKRENDER, "--scene", scene_file, "--guides-only", "--spp",
                                 "1", "-q", "-o", guides], cwd="/", capture_output=True,
                                text=True)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertTrue(os.path.isfile(guides))

    def test_a_vdb_sequence_exports_each_frames_file(self):
        folder = os.path.join(WORK, "sequence")
        os.makedirs(folder, exist_ok=True)
        for frame in FRAMES:
            shutil.copy(os.path.join(ROOT, "testdata", "cloud.vdb"),
                        os.path.join(folder, f"cloud_{frame:04d}.vdb"))
        scene = bpy.data.scenes.new("Sequence")
        volume = bpy.data.volumes.new("Sequence")
        volume.filepath = os.path.join(folder, "cloud_0001.vdb")
        volume.is_sequence, volume.frame_start, volume.frame_duration = True, 1, 2
        scene.collection.objects.link(bpy.data.objects.new("Sequence", volume))
        scene.collection.objects.link(bpy.data.objects["Camera"])
        scene.camera = bpy.data.objects["Camera"]
        try:
            with bpy.context.temp_override(scene=scene):
                for frame in FRAMES:
                    scene.frame_set(frame)
                    description = write_scene(scene, os.path.join(folder, "s.json"),
                                              warn=lambda _: None)
                    self.assertEqual(description["medium"]["vdb"], f"cloud_{frame:04d}.vdb")
        finally:
            bpy.data.scenes.remove(scene)

    def test_the_old_exporter_import_still_works(self):
        import export_scene  # what bench/interop/run_interop.py does
        description = export_scene.export_scene(self.scene)
        self.assertEqual(description["medium"]["vdb"], os.path.join(SHOT, "cloud.vdb"))
        self.assertEqual(description["camera"]["resolution"], [32, 24])

    # --- the extension zip ---

    def test_zip_has_the_manifest_at_its_top_and_installs(self):
        out = os.path.join(WORK, "zip")
        result = subprocess.run([sys.executable, os.path.join(SCRIPTS, "build-extension"),
                                 "--output-dir", out], capture_output=True, text=True)
        self.assertEqual(result.returncode, 0, result.stderr)
        archive = result.stdout.strip()
        with zipfile.ZipFile(archive) as z:
            names = z.namelist()
            manifest = tomllib.loads(z.read("blender_manifest.toml").decode())
        self.assertIn("__init__.py", names)
        self.assertIn("export_scene.py", names)
        self.assertFalse([n for n in names if "__pycache__" in n])
        self.assertEqual(os.path.basename(archive),
                         f"gkdenoise_blender-{manifest['version']}.zip")
        self.assertEqual(manifest["blender_version_min"], "4.2.0")
        self.assertIn("files", manifest["permissions"])
        self.install(archive)

    def install(self, archive):
        extensions = getattr(bpy.ops, "extensions", None)
        if extensions is None or "package_install_files" not in dir(extensions):
            self.skipTest("this bpy has no bpy.ops.extensions.package_install_files; "
                          "the zip was checked but not installed")
        addon_utils.disable(ADDON, default_set=True)  # one copy registered at a time
        installed = "bl_ext.user_default.gkdenoise_blender"
        try:
            result = bpy.ops.extensions.package_install_files(
                filepath=archive, repo="user_default", enable_on_install=True)
            self.assertEqual(result, {"FINISHED"})
            self.assertIn(installed, bpy.context.preferences.addons)
            self.assertTrue(hasattr(bpy.context.preferences.addons[installed].preferences,
                                    "gkrender_path"))
            self.assertEqual(bpy.ops.gkdenoise.setup_passes(), {"FINISHED"})
        finally:
            addon_utils.disable(installed, default_set=True)
            addon_utils.enable(ADDON, default_set=True, handle_error=raise_error)
            preferences = addon_preferences()
            preferences.gkrender_path, preferences.gkdenoise_path = GKRENDER, GKDENOISE


class PipelineTest(unittest.TestCase):
    """The rules that need no Blender."""

    def test_frame_ranges_read_as_gkrender_reads_them(self):
        self.assertEqual(pipeline.parse_frames("7"), [7])
        self.assertEqual(pipeline.parse_frames("1-4"), [1, 2, 3, 4])
        self.assertEqual(pipeline.parse_frames("1-9x4"), [1, 5, 9])
        self.assertEqual(pipeline.parse_frames("5,3, 3"), [3, 5])
        for bad in ("", "4-1", "a", "1-3x0", "1,,2"):
            with self.assertRaises(pipeline.PipelineError):
                pipeline.parse_frames(bad)

    def test_frame_files_lie_beside_the_render(self):
        files = pipeline.frame_files(12, "/shots/a/render/a_0012.exr")
        self.assertEqual(files.denoised, "/shots/a/render/a_0012_denoised.exr")
        self.assertEqual(files.scene, "/shots/a/render/gkdenoise/a_0012.json")
        self.assertEqual(files.guides, "/shots/a/render/gkdenoise/a_0012_guides.exr")
        moved = pipeline.frame_files(12, "/shots/a/render/a_0012.exr", "/dn")
        self.assertEqual(moved.denoised, "/dn/a_0012_denoised.exr")

    def test_paths_in_scene_files_are_relative_only_below_them(self):
        self.assertEqual(pipeline.path_for_scene_file("/a/b/c.vdb", "/a/s.json"), "b/c.vdb")
        self.assertEqual(pipeline.path_for_scene_file("/a/c.vdb", "/a/s.json"), "c.vdb")
        self.assertEqual(pipeline.path_for_scene_file("/x/c.vdb", "/a/s.json"), "/x/c.vdb")
        self.assertEqual(pipeline.path_for_scene_file("/a/..c.vdb", "/a/s.json"), "..c.vdb")

    def test_a_render_without_the_layers_is_refused_with_the_setting(self):
        not_exr = os.path.join(WORK, "not.exr")
        with open(not_exr, "wb") as f:
            f.write(b"\x89PNG....")
        with self.assertRaisesRegex(pipeline.PipelineError, "OpenEXR MultiLayer"):
            pipeline.check_cycles_render(not_exr, "ViewLayer", 1)
        with self.assertRaisesRegex(pipeline.PipelineError, "frame 4: no render at"):
            pipeline.check_cycles_render(os.path.join(WORK, "none.exr"), "ViewLayer", 4)

    def test_programs_come_from_the_environment_folder(self):
        folder = os.path.dirname(write_failing_program("gkdenoise", "x"))
        saved = os.environ.get(pipeline.BIN_DIR_ENV)
        os.environ[pipeline.BIN_DIR_ENV] = folder
        try:
            self.assertEqual(pipeline.find_program("gkdenoise"),
                             os.path.join(folder, "gkdenoise"))
            with self.assertRaisesRegex(pipeline.PipelineError, "not found in"):
                pipeline.find_program("no-such-program")
        finally:
            if saved is None:
                del os.environ[pipeline.BIN_DIR_ENV]
            else:
                os.environ[pipeline.BIN_DIR_ENV] = saved


def tearDownModule():
    if os.environ.get("GK_KEEP_TEST_FILES"):
        print(f"kept {WORK}", file=sys.stderr)
    else:
        shutil.rmtree(WORK, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()
