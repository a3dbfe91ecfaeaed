"""The digital twin: a UR5 in MuJoCo that follows a robot program and reports what it observed.

``robocodraw twin RUN_OR_PROGRAM`` (the ``[twin]`` extra) builds the arm with its link geometry and
joint limits, a table, the board where the board file puts it and a spring-loaded pen on the flange
(:mod:`~robocodraw.twin.model`), drives it along the blended ``movel`` path at the program's speeds
by inverse kinematics per control step (:mod:`~robocodraw.twin.follow`), and reports reach, joint
margins and speeds, singularity distance, collisions and pen contact
(:mod:`~robocodraw.twin.report`); :mod:`~robocodraw.twin.video` renders it offscreen.

Nothing here imports MuJoCo until a twin is built: ``import robocodraw`` never does.
"""
