"""The drive-train terms of each joint, written once for every engine: friction and the reflected
motor (rotor) inertia.

Friction (the torque the drive must add to move the joint; ``tau`` includes it, Pinocchio's
``rnea`` does not)::

    tau_f = fv qd + fc+ [qd > 0] - fc- [qd < 0] + offset

with ``fc- = fc+`` unless the joint gives ``coulomb_negative`` (Corke's asymmetric Puma values),
the exact (discontinuous) sign, ``sign(0) = 0``, so its derivative in ``qd`` is ``fv`` away from
``qd = 0``. The Robotics Toolbox's ``friction()`` returns the opposite sign (the torque friction
exerts on the joint). A mimic joint's own friction and motor are not modelled: its master's are.

Reflected motor inertia ``r^2 Jm`` adds to the diagonal of ``M``. A multi-DoF joint's motor inertia and
friction act on each of its velocity coordinates, the same on each (the chain's member bodies carry
them, :mod:`symkin.kinematics.chain`); its motor inertia is the kinetic energy ``I_a |v_j|^2 / 2``, whose
velocity product in the body-frame velocity (a free-flyer's ``I_a (w x v)``, a planar joint's) is
:func:`armature_coriolis` -- MuJoCo's ``armature`` of a free joint (docs/conventions.md).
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


# ----------------------------------------------------------------------------
# the velocity product of a multi-DoF joint's motor inertia


def _armature_joints(chain, unit=False):
    """``(I_a, k0, columns)`` of every multi-DoF joint whose motor inertia has a velocity product: its
    ``I_a`` (1 with ``unit``: the regressor's column of a joint with a drive), its first velocity
    coordinate and the columns of its ``S`` (integer lists). Those are the joints whose ``S`` mixes
    linear and angular motion (free-flyer, planar); a ball joint's product is zero."""
    from ..joints import motion_subspace
    E = chain.E
    for i in range(chain.nb):
        m = chain.multi[i]
        if m is None or m[1] != 0:
            continue
        cols = [[int(x) for x in S] for S in motion_subspace(m[0])]
        if not any(any(c[:3]) for c in cols) or not any(any(c[3:]) for c in cols):
            continue
        if unit:
            if chain.driven[i]:
                yield 1, chain.coord[i], cols
            continue
        a = chain.gear_ratio[i] ** 2 * chain.motor_inertia[i]
        if not E.is_zero(a):
            yield a, chain.coord[i], cols


def _combine(cols, x, part):
    """``sum_c cols[c][part] x[c]`` (3 entries), skipping the zero coefficients."""
    out = []
    for r in range(3):
        terms = [x[c] if cols[c][part + r] == 1 else -x[c] for c in range(len(cols)) if cols[c][part + r]]
        out.append(sum(terms[1:], terms[0]) if terms else 0)
    return out


def _triple(u, w, b):
    """``u . (w x b)`` of an integer ``u``, ``b`` and an engine ``w``, skipping zero terms."""
    cross = [(1, 2), (2, 0), (0, 1)]
    out = 0
    for r, (i, j) in enumerate(cross):
        if not u[r]:
            continue
        t = []
        if b[j]:
            t.append(u[r] * b[j] * w[i] if u[r] * b[j] != 1 else w[i])
        if b[i]:
            t.append(-u[r] * b[i] * w[j] if -u[r] * b[i] != 1 else w[j])
        for x in t:
            out = x if isinstance(out, int) and out == 0 else out + x
    return out


def armature_coriolis(chain, qd, unit=False) -> dict:
    """The entries ``(r, c) -> C_a[r][c]`` of the Coriolis matrix of the motor inertias: a multi-DoF joint's
    ``I_a`` is the kinetic energy ``I_a |S v_j|^2 / 2`` of its velocity (MuJoCo's ``armature``: ``P^T P = I``
    for the free joint's ``qvel = P v``), whose equation in the body-frame velocity ``v_j`` is
    ``I_a (v_j' + S^T [w_j x v_lin; 0])`` (``[v_lin; w_j] = S v_j``): ``C_a[r][c] = I_a S_r^T [w_j x S_c,lin; 0]``,
    skew (``M``'s ``I_a`` is constant, so ``Mdot - 2C`` stays skew). The free-flyer's ``I_a (w x v_b)``, the
    planar joint's ``I_a w_z (-v_y, v_x)``; zero for 1-DoF and ball joints."""
    out = {}
    for a, k0, cols in _armature_joints(chain, unit):
        x = [qd[k0 + c] for c in range(len(cols))]
        w = _combine(cols, x, 3)
        for r, Sr in enumerate(cols):
            for c, Sc in enumerate(cols):
                t = _triple(Sr[:3], w, Sc[:3])
                if not (isinstance(t, int) and t == 0):
                    out[(k0 + r, k0 + c)] = t if a == 1 else a * t
    return out


def armature_bias(chain, qd, unit=False) -> list:
    """``C_a qd`` (:func:`armature_coriolis`) per coordinate (0 where there is none)."""
    out = [0] * chain.n
    for (r, c), x in armature_coriolis(chain, qd, unit).items():
        out[r] = out[r] + x * qd[c]
    return out


def armature_bias_jacobian(chain, qd) -> dict:
    """``d (C_a qd) / d qd`` as entries ``(r, c) -> value``: ``C_a[r][c] + I_a S_r^T [S_c,ang x v_lin; 0]``."""
    out = dict(armature_coriolis(chain, qd))
    for a, k0, cols in _armature_joints(chain):
        x = [qd[k0 + c] for c in range(len(cols))]
        v = _combine(cols, x, 0)
        for r, Sr in enumerate(cols):
            for c, Sc in enumerate(cols):
                # u . (S_c,ang x v) = -u . (v x S_c,ang)
                t = _triple(Sr[:3], v, Sc[3:])
                if not (isinstance(t, int) and t == 0):
                    key = (k0 + r, k0 + c)
                    out[key] = out.get(key, 0) - a * t
    return out


def plus(xs, ys) -> list:
    """``xs + ys`` entry by entry, leaving an entry alone where ``ys`` has the integer 0 (no ``+ 0`` in a graph)."""
    return [x if isinstance(y, int) and y == 0 else x + y for x, y in zip(xs, ys)]


def add_entries(E, X, entries):
    """``X + entries`` for a nested-list ``X`` (in place; returned)."""
    for (r, c), x in entries.items():
        X[r][c] = X[r][c] + x
    return X
