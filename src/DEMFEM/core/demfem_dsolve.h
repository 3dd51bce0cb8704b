/* libdemfem: a sparse linear system distributed over ranks by rows, solved by one of two
 * methods:
 *   DEMFEM_DSOLVE_SCHUR  direct, by the Schur complement on the interfaces: each rank
 *                        eliminates its interior unknowns (KLU), the interface system S is
 *                        assembled once and LU-factored on every rank; per solve two interior
 *                        solves, one sum of the interfaces' values and one solve with S.  Exact
 *                        (round-off), no iteration.  Cost and memory grow with the interfaces'
 *                        total (lines in 2d, sheets in 3d), which every rank holds.
 *   DEMFEM_DSOLVE_GMRES  restarted GMRES right-preconditioned by each rank's own diagonal
 *                        block (block Jacobi, KLU): nothing of the interfaces' size anywhere,
 *                        but an iteration costs about one block solve and the iterations grow
 *                        with the rank count (bench/coupling/README.md).
 *
 * No MPI here: the caller passes the communication as callbacks (fix demfem:
 * MPI on the ranks of the coupling zone; a test: threads that play the
 * ranks).  Every rank calls every function below collectively, in the same
 * order, with the same ncol.
 *
 * Numbering (as demfem_partition's): the unknowns come in local rows of
 * `width` unknowns each; rows 0 .. n_owned-1 are this rank's own, rows
 * n_owned .. n_local-1 its halo (other ranks' rows that its matrix rows
 * reference).  Unknown u = row * width + k.  Each rank gives the matrix
 * rows of its own unknowns, with columns among its local unknowns; the
 * global matrix is the union of the owners' rows, and must be nonsingular,
 * as must every rank's diagonal block (its own rows and columns) and, for
 * SCHUR, its interior block (the rows none of whose unknowns' rows reference the halo); SCHUR
 * also needs the structure symmetric (an unknown that references another rank's is
 * referenced by it).  Symmetric or unsymmetric values, definite or indefinite alike.
 *
 * Several right-hand sides (ncol <= DEMFEM_DSOLVE_NCOL_MAX) share the matrix
 * and advance together: one reduction per step for all of them.
 * Vectors are [rows][width][ncol] (row-major, ncol fastest): b over the
 * owned rows, x over all local rows.
 *
 * GMRES's cost per iteration: one product with the local rows, one block solve, one
 * halo exchange, and three sums of ncol (j + 1) values (Gram-Schmidt twice,
 * and a norm), j the iteration's index in its cycle.  When no rank's rows reference its
 * halo (one rank, or blocks that do not couple: found at the first solve) either method
 * is one block solve ("one iteration").
 */
#ifndef DEMFEM_DSOLVE_H
#define DEMFEM_DSOLVE_H

#include <stdint.h>

#include "demfem_error.h"

#ifdef __cplusplus
extern "C" {
#endif

#define DEMFEM_DSOLVE_NCOL_MAX 6
enum { DEMFEM_DSOLVE_SCHUR = 0, DEMFEM_DSOLVE_GMRES = 1 };
/* GMRES: converged when the true residual's 2-norm is at most DEMFEM_DSOLVE_TOL times the
 * right-hand side's, per column; or at the round-off floor: a restart that no longer
 * halves it, below DEMFEM_DSOLVE_FLOOR times |b|. */
#define DEMFEM_DSOLVE_TOL 1e-14
#define DEMFEM_DSOLVE_FLOOR 1e-12
#define DEMFEM_DSOLVE_RESTART 30  /* Krylov vectors per cycle */
#define DEMFEM_DSOLVE_MAXIT 1000  /* iterations of one solve, over its cycles */

/* The communication.  Each callback returns nonzero on success, and must be called by
 * every rank in the same sequence (they are collective). */
typedef struct demfem_comm {
  void *ctx;
  /* x[n_local][nval]: set the halo rows [n_owned, n_local) to their owners' values */
  int (*halo)(void *ctx, double *x, int nval);
  /* v[n]: replace by the sum (resp. maximum) over the ranks, the same on every rank */
  int (*sum)(void *ctx, double *v, int n);
  int (*max)(void *ctx, double *v, int n);
  int rank, nranks; /* this rank among those of the callbacks */
} demfem_comm;

typedef struct demfem_dsolve demfem_dsolve;

/* The owned rows of the matrix, CSR: row_ptr[n_owned * width + 1], cols[nnz] (local
 * unknowns in [0, n_local * width)), vals[nnz]; duplicates are summed.  Copied.  comm is
 * copied (its ctx is borrowed; SCHUR needs its rank and nranks).  method: DEMFEM_DSOLVE_SCHUR
 * or DEMFEM_DSOLVE_GMRES.  Local: no communication (SCHUR sets up at the first solve).  Fails with DEMFEM_ERR_ARG for
 * bad sizes or indices, DEMFEM_ERR_SINGULAR (naming the owned unknown) if the diagonal
 * block is singular.  The caller must agree on the verdict over the ranks. */
demfem_code demfem_dsolve_create(int32_t n_owned, int32_t n_local, int width, int method,
                                 const int32_t *row_ptr, const int32_t *cols, const double *vals,
                                 const demfem_comm *comm, demfem_dsolve **s, demfem_error *err);
void demfem_dsolve_destroy(demfem_dsolve *s);

/* y = A x for the owned rows: x[n_local][width][ncol] with its halo current (not
 * changed), y[n_owned][width][ncol].  Local. */
void demfem_dsolve_apply(const demfem_dsolve *s, int ncol, const double *x, double *y);

/* A x = b.  In: b[n_owned][width][ncol].  Out: x[n_local][width][ncol], the halo rows
 * included (exchanged).  Collective; the same verdict on every rank.  DEMFEM_ERR_SINGULAR
 * if GMRES does not converge in DEMFEM_DSOLVE_MAXIT iterations, or (SCHUR, at the first
 * solve) an interior block or the interface system is singular; DEMFEM_ERR_ARG (SCHUR) if
 * the structure is not symmetric; DEMFEM_ERR_INTERNAL if a callback fails. */
demfem_code demfem_dsolve_solve(demfem_dsolve *s, int ncol, const double *b, double *x,
                                demfem_error *err);

/* Iterations of the last solve: GMRES's (0 for zero right-hand sides); 1 for SCHUR and for
 * uncoupled blocks (one direct solve). */
int32_t demfem_dsolve_iterations(const demfem_dsolve *s);

#ifdef __cplusplus
}
#endif
#endif
