"""Kalker's variational method for non-Hertzian, non-steady rolling contact (boundary elements, numba).

Model (Kalker 1990, *Three-dimensional elastic bodies in rolling contact*, ch. 2 and 5; CONTACT user guide):

* half-space bodies of quasi-identical material (shear modulus G, Poisson ratio nu), so the normal and the
  tangential problems decouple;
* a rectangular potential contact area of nx x ny elements of size dx x dy (m), x the rolling direction, with
  piecewise constant pressure p and tangential traction q = (qx, qy) on each element (traction on the upper
  body, Pa);
* influence coefficients of uniform loads on rectangles from the Boussinesq-Cerruti solutions in closed form
  (Love 1929 for the normal part; Johnson 1985, eq. 3.86 for the tangential part), for the two bodies together:

      u_n  = (1 - nu) / (pi G)  * I[1/r] p
      u_x  = 1 / (pi G) * ((1 - nu) I[1/r] + nu I[s^2/r^3]) qx + nu / (pi G) * I[s t/r^3] qy

  with I[.] the integral over the loaded rectangle, s, t the offsets of the field point in x and y;
* normal problem: complementarity p >= 0, e = h + u_n - delta >= 0, p e = 0 on the potential contact area,
  with either the approach delta or the total force sum(p) dx dy prescribed, solved by the conjugate-gradient
  method of Polonsky & Keer (Wear 231, 1999) with force control;
* tangential problem per time step of travelled distance dq (one element, dq = dx): the shift (slip distance)
  of element I is S_I = W_I + u_I - u'_I, where W = dq (xi - phi y, eta + phi x) is the rigid shift from the
  creepages and u' the displacement of the same material particles one step earlier, i.e. the previous
  traction field seen from x + dq (Kalker 1990, ch. 5). Coulomb friction: |q| <= mu p; where |q| < mu p the
  element adheres (S = 0), where S != 0 the traction lies on the bound and opposes S. Steady rolling is the
  limit of equal steps (u' from the current traction); a shift problem (Cattaneo) has u' = 0 and no rolling;
* tangential solvers: for shift and transient problems block Gauss-Seidel over the elements in contact, marching
  from the leading edge, with the exact local 2 x 2 Coulomb problem per element (the scheme of Kalker's TANG /
  CONTACT's ConvexGS family); for steady rolling, whose operator A - A(x + dx) is not symmetric and defeats
  Gauss-Seidel, a semismooth Newton method on the projection form of Coulomb's law
  (:mod:`contact.kalker.newton`).

Sign conventions follow Kalker: the linear theory limit is Fx = -G a b C11 xi. All quantities are SI.

Modules, one concept each: :mod:`~contact.kalker.grid` (the potential contact area),
:mod:`~contact.kalker.influence` (influence coefficients), :mod:`~contact.kalker.normal` (the normal problem's kernels),
:mod:`~contact.kalker.tangential` (the contact set, Gauss-Seidel, the strip-theory start, the dense coupling,
Coulomb's check), :mod:`~contact.kalker.newton` (the one semismooth Newton loop, dense steps),
:mod:`~contact.kalker.krylov` (its matrix-free steps: GMRES and conjugate gradients),
:mod:`~contact.kalker.force` (a prescribed tangential force), :mod:`~contact.kalker.result` (the solution),
:mod:`~contact.kalker.solver` (the solver of one grid and its thresholds), :mod:`~contact.kalker.transient`
(transient rolling). The names below are the package's interface; the solver's thresholds are set on
:mod:`contact.kalker.solver`, where they are read.
"""

from .grid import MAX_GRID_ELEMENTS, Grid, hertz_undeformed_distance
from .influence import Influence
from .result import ADHESION, EXTERIOR, MODES, SLIP, KalkerResult
from .solver import MAX_CONTACT_ELEMENTS, MEMORY_LIMIT, SPIN_OFFSET, KalkerSolver
from .transient import TransientRolling

__all__ = [
    "Grid", "hertz_undeformed_distance", "Influence", "KalkerResult", "KalkerSolver", "TransientRolling",
    "EXTERIOR", "ADHESION", "SLIP", "MODES", "SPIN_OFFSET", "MAX_CONTACT_ELEMENTS", "MEMORY_LIMIT",
    "MAX_GRID_ELEMENTS",
]
