#!/usr/bin/env python3
"""The block problem of issue 9 solved by DOLFINx (Debian 12's python3-dolfinx 0.5.2), the peer
that jobs/bench-block.sh compares against.

The same problem as bench-block.sh's scenes: a 100 mm cube of classic Neo-Hookean
    Psi = mu/2 (|F|^2 - 3) - mu ln J + lambda/2 (ln J)^2,  E 10 kPa (0.01 MPa), nu 0.45,
face x = 0 clamped, face x = 100 moved 50 mm along +x (ux only, free laterally), P1 tets from
create_box (n^3 cells x 6 tets, the same mesh as softdeca's box mesher). PETSc's SNES (newtonls,
backtracking line search, rtol 1e-9 on the residual) on DOLFINx's assembled residual and
Jacobian, as DOLFINx's own SNES tests drive it: DOLFINx's NewtonSolver has no line search, and
from rest it diverges at 82,944 tets. The whole load in one solve (--load-steps N: N equal steps,
each from the last converged state; halved load steps only where SNES fails), CG + GAMG (KSP
rtol 1e-6) with the rigid body modes as GAMG's near null space, as DOLFINx's elasticity demos set
it, and GAMG's Chebyshev smoothers with softdeca's eigenvalue estimate (20 iterations, safety
factor 1.2): with PETSc's defaults the whole load did not converge at 82,944 tets. Further
arguments are PETSc options (prefix peer_, e.g. -peer_snes_monitor).

    mpirun -np R python3 jobs/peer-dolfinx-block.py --cells 16 [--load-steps N] [--out FILE.json] [PETSc options]

Prints and writes: tets, ranks, Newton iterations, load steps, the solve's wall seconds (forms
compiled before the clock starts), process CPU seconds summed over ranks, and the reaction force
on x = 100 in N. Not part of the test suite: python3-dolfinx is not a project dependency.
"""
import argparse
import json
import sys
import time

import numpy as np
import ufl
from dolfinx import fem, la, mesh
from dolfinx.fem.petsc import (apply_lifting, assemble_matrix, assemble_vector, create_matrix,
                               create_vector, set_bc)
from mpi4py import MPI
from petsc4py import PETSc


def rigid_body_modes(V):
    """The six rigid body modes of a P1 vector space, orthonormalised: GAMG's near null space."""
    index_map = V.dofmap.index_map
    bs = V.dofmap.index_map_bs
    n_local = index_map.size_local
    x = V.tabulate_dof_coordinates()[:n_local]
    basis = [la.create_petsc_vector(index_map, bs) for _ in range(6)]
    with ExitStackOfArrays(basis) as b:
        for k in range(3):
            b[k][k::3] = 1.0  # translations
        b[3][0::3], b[3][1::3] = -x[:, 1], x[:, 0]  # rotations
        b[4][0::3], b[4][2::3] = x[:, 2], -x[:, 0]
        b[5][2::3], b[5][1::3] = x[:, 1], -x[:, 2]
    la.orthonormalize(basis)
    return PETSc.NullSpace().create(vectors=basis)


class ExitStackOfArrays:
    """Opens the local arrays of several PETSc vectors for writing."""

    def __init__(self, vectors):
        self.vectors = vectors

    def __enter__(self):
        self.arrays = [v.getArray() for v in self.vectors]
        return self.arrays

    def __exit__(self, *exc):
        for v, a in zip(self.vectors, self.arrays):
            v.setArray(a)
        return False


class SnesProblem:
    """Residual and Jacobian callbacks of PETSc's SNES on DOLFINx forms, with the Dirichlet values
    lifted into the residual (DOLFINx's tests, NonlinearPDE_SNESProblem)."""

    def __init__(self, residual, jacobian, u, bcs):
        self.L, self.a, self.u, self.bcs = fem.form(residual), fem.form(jacobian), u, bcs

    def F(self, snes, x, b):
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        x.copy(self.u.vector)
        self.u.vector.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        with b.localForm() as b_local:
            b_local.set(0.0)
        assemble_vector(b, self.L)
        apply_lifting(b, [self.a], bcs=[self.bcs], x0=[x], scale=-1.0)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        set_bc(b, self.bcs, x, -1.0)

    def J(self, snes, x, A, P):
        A.zeroEntries()
        assemble_matrix(A, self.a, bcs=self.bcs)
        A.assemble()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=16, help="cells per edge (16: 24,576 tets; 24: 82,944)")
    parser.add_argument("--load-steps", type=int, default=1,
                        help="equal load steps, each Newton solve started from the last converged state "
                             "(halved where SNES fails); 1 = the whole load at once")
    parser.add_argument("--out", help="JSON file for the figures")
    args, petsc_args = parser.parse_known_args()  # the rest: PETSc options (-peer_snes_monitor, ...)
    for i, word in enumerate(petsc_args):
        if word.startswith("-") and not word[1:2].isdigit():
            value = petsc_args[i + 1] if i + 1 < len(petsc_args) and not petsc_args[i + 1].startswith("-") else None
            PETSc.Options()[word[1:]] = value if value is not None else ""
    if not 1 <= args.cells <= 64:
        print(f"peer-dolfinx-block: --cells {args.cells} outside [1, 64]", file=sys.stderr)
        return 2
    if not 1 <= args.load_steps <= 64:
        print(f"peer-dolfinx-block: --load-steps {args.load_steps} outside [1, 64]", file=sys.stderr)
        return 2
    comm = MPI.COMM_WORLD
    n = args.cells
    domain = mesh.create_box(comm, [np.zeros(3), np.full(3, 100.0)], [n, n, n], mesh.CellType.tetrahedron)
    V = fem.VectorFunctionSpace(domain, ("CG", 1))
    u = fem.Function(V)
    v = ufl.TestFunction(V)

    E, nu = 0.01, 0.45  # MPa
    mu = E / (2 * (1 + nu))
    lmbda = E * nu / ((1 + nu) * (1 - 2 * nu))
    F = ufl.variable(ufl.Identity(3) + ufl.grad(u))
    lnJ = ufl.ln(ufl.det(F))
    psi = mu / 2 * (ufl.inner(F, F) - 3) - mu * lnJ + lmbda / 2 * lnJ**2
    P = ufl.diff(psi, F)
    residual = ufl.inner(P, ufl.grad(v)) * ufl.dx

    fdim = domain.topology.dim - 1
    xmin = mesh.locate_entities_boundary(domain, fdim, lambda x: np.isclose(x[0], 0.0))
    xmax = mesh.locate_entities_boundary(domain, fdim, lambda x: np.isclose(x[0], 100.0))
    clamp = fem.dirichletbc(np.zeros(3, dtype=PETSc.ScalarType),
                            fem.locate_dofs_topological(V, fdim, xmin), V)
    pull_value = fem.Constant(domain, PETSc.ScalarType(0.0))
    pull = fem.dirichletbc(pull_value, fem.locate_dofs_topological(V.sub(0), fdim, xmax), V.sub(0))

    jacobian = ufl.derivative(residual, u, ufl.TrialFunction(V))
    problem = SnesProblem(residual, jacobian, u, [clamp, pull])  # compiles the forms (JIT, cached)
    b_vec, A = create_vector(problem.L), create_matrix(problem.a)
    A.setNearNullSpace(rigid_body_modes(V))
    snes = PETSc.SNES().create(comm)
    snes.setFunction(problem.F, b_vec)
    snes.setJacobian(problem.J, A)
    snes.setType("newtonls")
    snes.setOptionsPrefix("peer_")
    PETSc.Options()["peer_snes_linesearch_type"] = "bt"
    # Newton goes on with the direction CG had where it meets negative curvature, as DOLFINx's
    # NewtonSolver does (it does not check the KSP): SNES would stop there.
    PETSc.Options()["peer_snes_max_linear_solve_fail"] = 1000
    # GAMG's Chebyshev smoothers as softdeca sets them (set_default_linear_solver_options): a
    # 20-iteration eigenvalue estimate and a 1.2 safety factor. With PETSc's defaults (estimate
    # from the first set-up, factor 1.1) CG stopped with DIVERGED_INDEFINITE_PC near the full
    # load at 82,944 tets and the line search stalled at a residual of 1e-3 to 1e-4.
    for key, value in (("peer_pc_gamg_esteig_ksp_max_it", "20"), ("peer_mg_levels_ksp_chebyshev_esteig", "0,0.2,0,1.2")):
        if not PETSc.Options().hasName(key):
            PETSc.Options()[key] = value
    snes.setTolerances(rtol=1e-9, atol=1e-12, max_it=50)
    ksp = snes.getKSP()
    ksp.setType("cg")
    ksp.setTolerances(rtol=1e-6)
    ksp.getPC().setType("gamg")
    snes.setFromOptions()
    x = u.vector.copy()

    comm.Barrier()
    wall0, cpu0 = time.perf_counter(), time.process_time()
    newton_its, load_steps, done, step = 0, 0, 0.0, 1.0 / args.load_steps
    u_saved = u.x.array.copy()
    while done < 1.0 - 1e-12:
        s = min(1.0, done + step)
        if s > 1.0 - 1e-9:  # equal steps that sum to 1 up to rounding end on the full load
            s = 1.0
        pull_value.value = 50.0 * s
        u.x.array[:] = u_saved
        u.vector.copy(x)  # the last converged state: the first Newton step lifts the new Dirichlet values
        snes.solve(None, x)
        its, converged = snes.getIterationNumber(), snes.getConvergedReason() > 0
        x.copy(u.vector)
        u.vector.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        newton_its += its
        if converged:
            done, load_steps = s, load_steps + 1
            u_saved[:] = u.x.array
        else:
            step /= 2
            u.x.array[:] = u_saved
            if step < 1e-3:
                break
    wall = time.perf_counter() - wall0
    cpu = comm.allreduce(time.process_time() - cpu0, op=MPI.SUM)

    # Reaction on x = 100: the x-component of the assembled residual without the pull's BC,
    # summed over the pulled face's dofs.
    r = fem.petsc.assemble_vector(fem.form(residual))
    r.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    pulled = fem.locate_dofs_topological(V.sub(0), fdim, xmax)
    owned = pulled[pulled < V.dofmap.index_map.size_local * V.dofmap.index_map_bs]
    reaction = comm.allreduce(float(np.sum(r.array[owned])), op=MPI.SUM)
    tets = domain.topology.index_map(3).size_global
    figures = {"peer": "dolfinx", "version": __import__("dolfinx").__version__, "tets": tets,
               "ranks": comm.size, "converged": done >= 1.0 - 1e-12, "newton_iterations": newton_its,
               "load_steps": load_steps, "load_steps_asked": args.load_steps, "solve_seconds": wall, "solve_cpu_seconds": cpu,
               "reaction_x_N": reaction}
    if comm.rank == 0:
        print(json.dumps(figures))
        if args.out:
            with open(args.out, "w") as f:
                json.dump(figures, f, indent=2)
    return 0 if figures["converged"] else 1


if __name__ == "__main__":
    sys.exit(main())
