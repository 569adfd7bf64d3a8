"""Top-down pictures of scenes, episodes and rollouts (matplotlib, no display needed)."""

from emtp_bench.render.cells import room_colours
from emtp_bench.render.inventory import scene_key
from emtp_bench.render.scene import draw_scene, render_scene

__all__ = ["draw_scene", "render_scene", "room_colours", "scene_key"]
