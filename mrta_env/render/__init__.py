"""Pictures of an episode: pygame frames of a :class:`~mrta_env.sim.views.RenderState`
(:mod:`~mrta_env.render.renderer`), GIF/MP4 files at uniform simulated time
(:mod:`~mrta_env.render.video`), and the project's one colour palette, Okabe-Ito
(:mod:`~mrta_env.render.palette`, which the figures of :mod:`baselines` use too).

May import pygame, Pillow, imageio and :mod:`mrta_env.sim` (records and views only); the
renderer reads snapshots and never touches a world. Imported lazily: ``import mrta_env``
does not load pygame.
"""
