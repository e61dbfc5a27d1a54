"""Reference mocap next to a simulated take: import, bone maps, alignment, metrics, CSV, ``compare``.

Modules without bpy (testable anywhere): ``bvh`` (reader and forward kinematics), ``bonemap`` (joint
correspondence maps), ``metrics`` (catch detection, alignment, per-frame errors), ``cli`` (the ``compare``
command). With bpy: ``scene`` (import through Blender's BVH importer, sampling, keyed metric
properties, CSV), ``ui`` (properties, operators and the "Mocap" sub-panel).

The add-on's ``register()`` calls ``mocap.register()`` and ``unregister()`` calls ``mocap.unregister()``.
"""

from __future__ import annotations


def register():
    from . import ui
    ui.register()


def unregister():
    from . import ui
    ui.unregister()
