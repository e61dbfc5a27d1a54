"""Catch Motion: physically simulated ball catches baked onto armatures.

The extension root. Everything that touches Blender lives in ``addon/``; the physics lives in
``sim_core/`` and never imports bpy.
"""

from .addon import register, unregister  # noqa: F401
