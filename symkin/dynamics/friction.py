"""The drive-train terms of each joint, written once for every engine: friction and the reflected
motor (rotor) inertia.

Friction (the torque the drive must add to move the joint; ``tau`` includes it, Pinocchio's
``rnea`` does not)::

    tau_f = fv qd + fc+ [qd > 0] - fc- [qd < 0] + offset

with ``fc- = fc+`` unless the joint gives ``coulomb_negative`` (Corke's asymmetric Puma values),
the exact (discontinuous) sign, ``sign(0) = 0``, so its derivative in ``qd`` is ``fv`` away from
``qd = 0``. The Robotics Toolbox's ``friction()`` returns the opposite sign (the torque friction
exerts on the joint). A mimic joint's own friction and motor are not modelled: its master's are.

Reflected motor inertia ``r^2 Jm`` adds to the diagonal of ``M``.
"""
from __future__ import annotations


def friction_torque(chain, qd) -> list:
    """``tau_f`` of every coordinate (a list in the chain's engine) at the coordinate rates ``qd``."""
    E = chain.E
    out = []
    for k in range(chain.n):
        b = chain.coordinate_body(k)
        f = chain.viscous[b] * qd[k]
        cp = chain.coulomb[b]
        cn = chain.coulomb_negative[b] if chain.coulomb_negative else None
        if cn is None:
            if not E.is_zero(cp):
                f = f + cp * E.sign(qd[k])
        else:
            s = E.sign(qd[k])
            f = f + E.half * (cp + cn) * s + E.half * (cp - cn) * E.fabs(s)
        off = chain.friction_offset[b] if chain.friction_offset else 0
        if not E.is_zero(off):
            f = f + off
        out.append(f)
    return out


def reflected_inertia(chain) -> list:
    """``r^2 Jm`` of every coordinate (gear ratio ``r``, rotor inertia ``Jm``)."""
    out = []
    for k in range(chain.n):
        b = chain.coordinate_body(k)
        out.append(chain.gear_ratio[b] ** 2 * chain.motor_inertia[b])
    return out


def add_reflected_inertia(chain, M):
    """``M + diag(r^2 Jm)`` for a nested-list ``M`` (in place; returned)."""
    E = chain.E
    for k, a in enumerate(reflected_inertia(chain)):
        if not E.is_zero(a):
            M[k][k] = M[k][k] + a
    return M
