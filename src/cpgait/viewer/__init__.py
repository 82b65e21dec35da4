"""``cpgait view``: watch and steer a walk live in the browser, and replay a finished run.

One concept per module:

* :mod:`.frame`   what a scene shows at one step of a trace (links, support polygon, COM, COP,
  PCRG, feet trails, plot series): numpy only.
* :mod:`.session` the live walk: owns a :class:`~cpgait.pipeline.walk.Walk`, applies the controls
  through the walk's own calls between chunks, keeps a rolling window of its trace. No viser.
* :mod:`.replay`  a finished run folder (trace.csv, metrics.json) or a results-store trial as a
  timeline. No viser.
* :mod:`.scene`   the three.js scene (viser): robot (the MuJoCo model's geometry, posed by
  :mod:`cpgait.backends.mujoco.geometry`, or the kinematic model's links), ground, overlays.
* :mod:`.panel`   the GUI controls and the live plots (viser).
* :mod:`.app`     the server: the loop that steps the session and draws, the replay player.

Only :mod:`.scene`, :mod:`.panel` and :mod:`.app` import viser (the ``[viewer]`` extra); the core
library never imports this package.
"""
