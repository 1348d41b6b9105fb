"""The joint-limit box, re-exported: it lives in ``wosmanip.box``, below both the robot layer
(``Robot.joint_box``) and the domains, so neither imports the other for it."""

from ..box import Box

__all__ = ["Box"]
