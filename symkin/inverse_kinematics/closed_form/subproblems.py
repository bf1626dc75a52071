"""The canonical subproblems of closed-form inverse kinematics, written once for three backends.

Paden--Kahan subproblems 1--3 and IK-Geo's subproblem 4 (Elias & Wen, "IK-Geo: Unified Robot
Inverse Kinematics Using Subproblem Decomposition", 2022), for a rotation ``Rot(k, theta)``
about a unit axis ``k`` (Rodrigues), vectors as 3-tuples:

* :func:`sp1` -- circle and point: ``Rot(k, theta) p1 = p2``, one solution
  ``theta = atan2(k . (p1 x p2), p1 . p2 - (k . p1)(k . p2))``;
* :func:`sp2` -- two circles: ``Rot(k1, theta1) Rot(k2, theta2) p1 = p2`` (IK-Geo writes
  ``Rot(k2, theta2) p1 = Rot(k1, -theta1) p2``), up to two solutions: ``theta2`` by SP4
  (``k1 . Rot(k2, theta2) p1 = k1 . p2``), then ``theta1`` by SP1;
* :func:`sp3` -- circle and sphere: ``|Rot(k, theta) p1 - p2|^2 = d2``, up to two;
  :func:`sp3_planar` measures the distance in the plane normal to ``k`` (the elbow of a
  planar 2R);
* :func:`sp4` -- circle and plane: ``h . Rot(k, theta) p = d``, up to two; it reduces to
  :func:`trig` ``A cos(theta) + B sin(theta) = C`` with ``A = h . p - (k . h)(k . p)``,
  ``B = h . (k x p)``, ``C = d - (k . h)(k . p)``, solved as
  ``theta = atan2(B, A) + atan2(+-sqrt(A^2 + B^2 - C^2), C)`` (two ``atan2`` for both branches, one
  where ``A`` and ``B`` are constants; the rotation's cosine and sine come from
  ``(A C - B s, B C + A s)``, ``s = +-sqrt(...)``, without calling ``cos``/``sin``);
* :func:`line_sphere` -- the prismatic analogue of SP3: ``|x + t v - o|^2 = d2``, a quadratic.

Every function takes a *backend* ``B`` first and uses only ``+ - * /`` on its scalars and
``B``'s methods, so the same code

* solves numerically with Python floats (:class:`~.float_backend.FloatBackend`),
* writes the textbook derivation with SymPy (:class:`~.sympy_backend.SympyBackend`, printed by
  ``symkin.report.ik_derivation``),
* writes C (:class:`~.c_backend.CBackend`, exported by ``symkin.codegen.ik_all``).

What a backend must provide is written once, as the abstract class :class:`~.backend.Backend`.

Branches are ``for s in B.signs(label)`` loops (``s`` = +1, -1); a branch without a real
solution is dropped by ``if not B.require(cond): continue`` (or ``return`` in a generator);
work only some targets need is ``B.when(cond, compute, fallback)`` (an ``if`` in the C).
Where a subproblem has a continuum of solutions (its input lies on the rotation axis:
``A = B = 0`` in :func:`trig`, a zero projection in :func:`sp1`) the representative
``theta = 0`` is chosen and :meth:`Backend.note <.backend.Backend.note>` records it; where the two branches of a
square root meet (discriminant zero: arm stretched, workspace boundary) that is noted too.
"""
from __future__ import annotations

#: a squared length below TINY * scale^2 counts as zero (a point on the axis: a continuum)
TINY = 1e-20
#: a wrist whose axes are this close to aligned (|sin|^2 of the angle between them) is at its
#: singularity: the representative of the continuum then misses the target by at most pi * 1e-13
#: (radians; times the arm's size in metres), below the solver's tolerance; farther, both
#: branches are solved (their angles to ~1e-16 / |sin|, which the sum of the aligned joints absorbs)
WRIST_TINY = 1e-26
#: a discriminant above -REL * (A^2 + B^2) is a real root (rounding), clamped to zero
REL = 1e-10
#: a discriminant below MEET * (A^2 + B^2): the two branches coincide (noted)
MEET = 1e-12


# ----------------------------------------------------------------------------
# 3-vectors and 3x3 matrices as tuples, for any scalar type


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


def norm2(a):
    return dot(a, a)


def rotate(k, c, s, v):
    """``Rot(k, theta) v`` with ``c = cos(theta)``, ``s = sin(theta)`` (Rodrigues)."""
    kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2]
    f = kv - kv * c
    return (v[0] * c + (k[1] * v[2] - k[2] * v[1]) * s + k[0] * f,
            v[1] * c + (k[2] * v[0] - k[0] * v[2]) * s + k[1] * f,
            v[2] * c + (k[0] * v[1] - k[1] * v[0]) * s + k[2] * f)


def rotation_matrix(k, c, s):
    """``Rot(k, theta)`` as a tuple of rows."""
    t = 1 - c
    x, y, z = k
    return ((c + x * x * t, x * y * t - z * s, x * z * t + y * s),
            (x * y * t + z * s, c + y * y * t, y * z * t - x * s),
            (x * z * t - y * s, y * z * t + x * s, c + z * z * t))


def matvec(A, v):
    a, b, c = A
    return (a[0] * v[0] + a[1] * v[1] + a[2] * v[2], b[0] * v[0] + b[1] * v[1] + b[2] * v[2],
            c[0] * v[0] + c[1] * v[1] + c[2] * v[2])


def matmul(A, C):
    c0, c1, c2 = C
    return tuple((a[0] * c0[0] + a[1] * c1[0] + a[2] * c2[0], a[0] * c0[1] + a[1] * c1[1] + a[2] * c2[1],
                  a[0] * c0[2] + a[1] * c1[2] + a[2] * c2[2]) for a in A)


def transpose(A):
    a, b, c = A
    return ((a[0], b[0], c[0]), (a[1], b[1], c[1]), (a[2], b[2], c[2]))


def project(k, v):
    """``v`` minus its component along the unit ``k``."""
    return sub(v, scale(dot(k, v), k))


# ----------------------------------------------------------------------------
# the subproblems


def _trig_roots(B, A, Bc, C, label, size2, disc=None):
    """What both roots of ``A cos + Bc sin = C`` share: ``(degenerate, root, base, half)``, or None
    when there is no real root (see :func:`trig`). ``disc``: ``A^2 + Bc^2 - C^2`` computed by the
    caller without the cancellation of that difference (:func:`unit_discriminant`)."""
    r2 = A * A + Bc * Bc
    degenerate = B.lt(r2, TINY * size2)
    if disc is None:
        disc = r2 - C * C
    ok = B.either(B.both(degenerate, B.lt(C * C, 1e-18 * size2)),
                  B.both(B.negate(degenerate), B.negate(B.lt(disc, -REL * r2))))
    if not B.require(ok):
        return None
    B.note(degenerate, f"{label} is arbitrary (a continuum of solutions); {label} = 0 chosen")
    B.note(B.both(B.negate(degenerate), B.lt(disc, MEET * r2)),
           f"{label}: its two branches meet (a singular configuration)")
    root = B.sqrt(B.fmax(disc, 0))
    base = B.atan2(Bc, A)        # a constant where A and Bc are (an elbow): one atan2 for both branches
    half = B.atan2(root, C)
    return degenerate, root, base, half


def trig(B, A, Bc, C, label, size2=1.0, disc=None):
    """Every ``theta`` with ``A cos(theta) + Bc sin(theta) = C`` (a generator, up to two).

    ``size2`` is the square of the typical size of ``A, Bc, C`` (1 for unit vectors, L^2 when
    they are lengths, L^4 for squared lengths). ``A = Bc = 0`` with ``C = 0``: any angle solves
    it (a continuum; theta = 0 is the representative, noted). ``disc``: see :func:`_trig_roots`.
    """
    shared = _trig_roots(B, A, Bc, C, label, size2, disc)
    if shared is None:
        return
    degenerate, root, base, half = shared
    for s in B.signs(label):
        yield B.trig_angle(A, Bc, C, base, half, s, s * root, degenerate)


def unit_discriminant(h, k, p, v):
    """``A^2 + Bc^2 - C^2`` of SP4 ``h . Rot(k, theta) p = h . v`` for unit ``h``, ``k``, ``p``, ``v``
    (an orientation step: ``v`` is ``p`` carried by a rotation), written without cancellation:
    ``|h x v|^2 - (k . h)^2 - (k . p)^2 + 2 (h . v)(k . h)(k . p)``. The difference
    ``1 - (h . v)^2`` of the plain form loses every digit where ``h . v`` is near +-1 (the wrist
    near its singularity: ``q5 = 1e-9`` came out as 0 or 1e-8); ``|h x v|^2`` keeps them."""
    kh, kp, hv = dot(k, h), dot(k, p), dot(h, v)
    return norm2(cross(h, v)) - kh * kh - kp * kp + 2 * hv * kh * kp


def sp4_first(B, h, k, p, d, label, size2=1.0, disc=None):
    """The ``+`` root of SP4 alone (the caller derives the other), or None without a real root."""
    kh, kp = dot(k, h), dot(k, p)
    A, Bc, C = dot(h, p) - kh * kp, dot(h, cross(k, p)), d - kh * kp
    shared = _trig_roots(B, A, Bc, C, label, size2, disc)
    if shared is None:
        return None
    degenerate, root, base, half = shared
    return B.trig_angle(A, Bc, C, base, half, 1, root, degenerate)


def sp4(B, h, k, p, d, label, size2=1.0, reverse=False, disc=None):
    """SP4, circle and plane: every ``theta`` with ``h . Rot(k, theta) p = d``
    (``reverse``: ``h . Rot(k, -theta) p = d``). Generator, up to two solutions.
    ``size2``: the square of the size of ``|h| |p|``; ``disc``: see :func:`_trig_roots`."""
    kh, kp = dot(k, h), dot(k, p)
    A = dot(h, p) - kh * kp
    Bc = dot(h, cross(k, p))
    yield from trig(B, A, -Bc if reverse else Bc, d - kh * kp, label, size2, disc)


def sp4_unit(B, h, k, p, v, label):
    """SP4 for unit vectors, ``h . Rot(k, theta) p = h . v`` (``v``: ``p`` carried by the target
    rotation), with the discriminant of :func:`unit_discriminant`. Generator, up to two."""
    yield from sp4(B, h, k, p, dot(h, v), label, disc=unit_discriminant(h, k, p, v))


def sp1(B, k, p1, p2, label, scale2=1.0):
    """SP1, circle and point: ``theta`` with ``Rot(k, theta) p1 = p2`` (``p1``, ``p2`` relative to
    a point on the axis; their components along ``k`` and lengths are assumed equal).

    A vector on the axis (zero projection) leaves ``theta`` free: 0 is chosen, and noted.
    """
    return sp1_flagged(B, k, p1, p2, label, scale2)[0]


def sp1_flagged(B, k, p1, p2, label, scale2=1.0, note=True, tiny=TINY):
    """:func:`sp1` and its condition ``degenerate`` (theta free); ``note=False``: the caller says
    what the free angle means (a wrist singularity) instead of the generic note; ``tiny``: the
    threshold of a zero projection (:data:`WRIST_TINY` for a wrist's unit vectors)."""
    # the projections normal to the unit k as k x p: |k x p|^2 rather than |p|^2 - (k . p)^2, which
    # cancels to rounding noise where p is nearly along k (a wrist 1e-8 rad from its singularity)
    c1, c2 = cross(k, p1), cross(k, p2)
    n1, n2 = norm2(c1), norm2(c2)
    degenerate = B.either(B.lt(n1, tiny * scale2), B.lt(n2, tiny * scale2))
    if note:
        B.note(degenerate, f"{label} is arbitrary (the point lies on its axis: a singularity); {label} = 0 chosen")
    t = B.polar(B.select(degenerate, 0, dot(k, cross(p1, p2))), B.select(degenerate, 1, dot(c1, c2)))
    return t, degenerate


def sp3(B, k, p1, p2, d2, label, scale2=1.0):
    """SP3, circle and sphere: every ``theta`` with ``|Rot(k, theta) p1 - p2|^2 = d2``."""
    yield from sp4(B, p2, k, p1, (dot(p1, p1) + dot(p2, p2) - d2) / 2, label, scale2 * scale2)


def sp3_planar(B, k, p1, p2, d2, label, scale2=1.0):
    """SP3 in the plane normal to ``k``: ``|P(Rot(k, theta) p1 - p2)|^2 = d2`` with ``P`` the
    projection on that plane (the distance between two parallel axes' points, an elbow)."""
    u, v = project(k, p1), project(k, p2)
    yield from sp4(B, v, k, u, (dot(u, u) + dot(v, v) - d2) / 2, label, scale2 * scale2)


def sp2(B, k1, k2, p1, p2, joint1, joint2, scale2=1.0, unit=False):
    """SP2, two circles: every ``(theta1, theta2)`` with ``Rot(k1, theta1) Rot(k2, theta2) p1 = p2``.

    ``theta2`` first, by SP4 (``k1 . Rot(k2, theta2) p1 = k1 . p2``), registered as
    ``joint2`` (``B.angle``), then ``theta1`` by SP1, registered as ``joint1`` (joints are
    opaque to this module but for their ``name``). Generator of ``(theta1, theta2)``.
    ``unit``: ``p1``, ``p2`` are unit vectors (an orientation), the discriminant of SP4 is
    :func:`unit_discriminant`'s.
    """
    disc = unit_discriminant(k1, k2, p1, p2) if unit else None
    for t2 in sp4(B, k1, k2, p1, dot(k1, p2), joint2.name, scale2, disc=disc):
        t2 = B.angle(joint2, t2)
        w = rotate(k2, B.cos(t2), B.sin(t2), p1)
        t1 = B.angle(joint1, sp1(B, k1, w, p2, joint1.name, scale2))
        yield t1, t2


def line_sphere(B, v, x, o, d2, label, scale2=1.0):
    """Every ``t`` with ``|x + t v - o|^2 = d2`` for a unit ``v`` (a prismatic joint's SP3)."""
    w = sub(x, o)
    b = dot(v, w)
    disc = b * b - dot(w, w) + d2
    if not B.require(B.negate(B.lt(disc, -REL * scale2))):
        return
    B.note(B.lt(disc, MEET * scale2), f"{label}: its two branches meet (a singular configuration)")
    root = B.sqrt(B.fmax(disc, 0))
    for s in B.signs(label):
        yield s * root - b
