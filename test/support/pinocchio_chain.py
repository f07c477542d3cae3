"""Pinocchio model of the n-link generator's planar arm, built independently of the bond graph."""
import numpy as np
import pinocchio as pin


def pinocchio_arm(lengths, masses, tips=(), g=None):
    """Revolute-z chain of uniform rods along x; gravity along -y (vertical plane)."""
    model = pin.Model()
    parent, placement = 0, pin.SE3.Identity()
    for i, (length, mass) in enumerate(zip(lengths, masses)):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        izz = mass * length ** 2 / 12
        model.appendBodyToJoint(jid, pin.Inertia(mass, np.array([length / 2, 0, 0]),
                                                 np.diag([0.0, izz, izz])), pin.SE3.Identity())
        if i < len(tips):
            model.appendBodyToJoint(jid, pin.Inertia(tips[i], np.array([length, 0, 0]),
                                                     np.zeros((3, 3))), pin.SE3.Identity())
        parent, placement = jid, pin.SE3(np.eye(3), np.array([length, 0, 0]))
    model.gravity.linear[:] = [0, -(g or 0.0), 0]
    return model, model.createData()
