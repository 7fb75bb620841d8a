"""Pictures of an episode: pygame frames of a :class:`~mrta_env.sim.views.RenderState`
(:mod:`~mrta_env.render.renderer`) and GIF/MP4 files (:mod:`~mrta_env.render.video`).

May import pygame, Pillow, imageio and :mod:`mrta_env.sim` (records and views only); the
renderer reads snapshots and never touches a world. Imported lazily: ``import mrta_env``
does not load pygame.
"""
