"""The simulated workcell: PyBullet world, Panda arm with a pinocchio model, controllers, teaching.

Modules (import what you need; this package import stays light):

- :mod:`core.robot.world` -- :class:`World` (1 kHz DIRECT PyBullet, table, arm, scene objects)
- :mod:`core.robot.scenes` -- scenes as data: :func:`make_scene`, :data:`SCENES`, YAML lists
- :mod:`core.robot.bodies` -- bodies from the object catalogue (:mod:`core.objects`)
- :mod:`core.robot.arm`, :mod:`core.robot.model` -- the Panda under torque control; pinocchio model
- :mod:`core.robot.control` -- gravity compensation, Cartesian impedance
- :mod:`core.robot.execute` -- :func:`execute_trajectory` with safety monitoring
- :mod:`core.robot.teach` -- :class:`Hand`, :class:`Teleop`, :class:`Recorder`
- :mod:`core.robot.demonstrator` -- :func:`scripted_demo`, :func:`demonstration_set`
- :mod:`core.robot.checks` -- task success checks judged by physics
"""
