/* libdemfem: the coupling operators of fix demfem (Regueiro, IMECE2007-42717,
 * eqs. 46-65; doc/src/demfem_formulation.rst, sections 3-9).
 *
 * Purely algebraic: the caller (fix demfem, or a test) has already located
 * the particles in the mesh and evaluated the shape functions.  Nothing here
 * knows about elements, LAMMPS or MPI.
 *
 * Degrees of freedom.  Every node and every particle carries `ndof` scalar
 * components, of which the first `ntrans` are translations and the rest
 * rotations, at most 3 of each (2d: ndof = 3, ntrans = 2: ux, uy, phi_z;
 * 3d: ndof = 6, ntrans = 3;  a 1d bar: ndof = ntrans = 1).  All components use the same
 * scalar shape functions N_a, so every operator below is one scalar operator
 * applied component by component.
 *
 *   nodes      n_nodes, each FREE (D, an unknown of the integrator) or
 *              PRESCRIBED (D^, slaved to the fit particles by least squares)
 *   fit        the free particles that lie in an element with at least one
 *              prescribed node (the set A_fit of demfem_formulation.rst,
 *              sections 3 and 6); rows of N_fit
 *   ghosts     particles in the overlap, slaved to the FE field; rows of N_ghost
 *
 * Free particles that are not fit particles are not known to this object:
 * their row of B is the identity, their effective mass is w m (resp. w I) and
 * the caller integrates them directly (it must reject w m = 0 itself).
 *
 * Free DOFs   x = (Q_fit, D)          Q_fit: [n_fit][ndof], D: free rows of a nodal array
 * All DOFs    y = (Q_fit, Q^, D, D^)  y = B x, with (eqs. 49-54, written as operators)
 *     D^ = G^-1 N_QD^^T (Q_fit - N_QD D),   G = N_QD^^T N_QD^       (eqs. 50, 53, 54)
 *     Q^ = N_Q^D D + N_Q^D^ D^                                      (eqs. 46, 49, 51, 52)
 * N_QD^ / N_QD are N_fit restricted to prescribed / free columns, N_Q^D^ /
 * N_Q^D the same for N_ghost.  B and G^-1 are never formed: G is factored
 * once (CHOLMOD, sparse) and B, B^T are applied as sparse products and
 * triangular solves.  Cost per application: linear in nnz(N_fit) + nnz(N_ghost)
 * + n_nodes (+ the fill of the sparse factor of G).
 *
 * Array layouts: row-major [rows][ndof], 0-based indices, doubles in the
 * caller's units (LAMMPS units in fix demfem; nothing is converted).
 *   fit arrays    [n_fit][ndof]     row i = row i of N_fit
 *   ghost arrays  [n_ghost][ndof]   row g = row g of N_ghost
 *   node arrays   [n_nodes][ndof]   all nodes; which rows are read or written
 *                                   (free or prescribed) is stated per function
 * CSR matrices: row_ptr[n_rows+1], cols[nnz] (node indices), vals[nnz]
 * (N_a(X_alpha)); duplicate (row, col) entries are summed.
 *
 * The object is not thread-safe (it holds CHOLMOD workspace): use one object
 * per thread.  Roles and shape-function values are fixed for the object's
 * lifetime; if roles change, destroy and create again.
 */
#ifndef DEMFEM_COUPLING_H
#define DEMFEM_COUPLING_H

#include <stdint.h>

#include "demfem_contact_types.h"
#include "demfem_error.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { DEMFEM_NODE_FREE = 0, DEMFEM_NODE_PRESCRIBED = 1 };

/* A borrowed CSR matrix (the coupling object copies what it needs). */
typedef struct demfem_csr_view {
  int32_t n_rows;
  const int32_t *row_ptr; /* [n_rows + 1], row_ptr[0] = 0, nondecreasing */
  const int32_t *cols;    /* [nnz] column (node) indices in [0, n_nodes) */
  const double *vals;     /* [nnz] shape-function values N_a(X) */
} demfem_csr_view;

typedef struct demfem_coupling demfem_coupling;

/* Relative pivot tolerance of the Cholesky factorization of G: a pivot
 * L_jj^2 < DEMFEM_COUPLING_PIVOT_TOL * G_jj (the column is linearly dependent
 * on the others to 6 digits) is reported as singular. */
#define DEMFEM_COUPLING_PIVOT_TOL 1e-12

/* Create the operators.
 *   n_nodes, ndof (>= 1), ntrans (1 <= ntrans <= ndof, ntrans and ndof - ntrans
 *                         at most 3)
 *   node_role[n_nodes]    DEMFEM_NODE_FREE or DEMFEM_NODE_PRESCRIBED
 *   N_fit                 n_fit rows (may have 0 rows when there is no
 *                         prescribed node); must be NULL or 0 rows only if
 *                         there are no prescribed nodes
 *   N_ghost               n_ghost rows (may be NULL: no ghosts)
 * Builds G = N_QD^^T N_QD^ and factors it.  Fails with DEMFEM_ERR_SINGULAR,
 * naming the prescribed node and the number of fit particles touching it, if
 * G is not (numerically) positive definite; DEMFEM_ERR_ARG for bad sizes or
 * indices; DEMFEM_ERR_INTERNAL if CHOLMOD fails otherwise. */
demfem_code demfem_coupling_create(int32_t n_nodes, int ndof, int ntrans, const int *node_role,
                                   const demfem_csr_view *N_fit, const demfem_csr_view *N_ghost,
                                   demfem_coupling **cpl, demfem_error *err);

void demfem_coupling_destroy(demfem_coupling *cpl);

int32_t demfem_coupling_num_fit(const demfem_coupling *cpl);
int32_t demfem_coupling_num_ghosts(const demfem_coupling *cpl);
int32_t demfem_coupling_num_prescribed(const demfem_coupling *cpl);
/* Number of fit particles with a nonzero shape function at node `node`
 * (0 for free nodes). */
int32_t demfem_coupling_fit_count(const demfem_coupling *cpl, int32_t node);

/* ---- 1. Fit (eqs. 48, 50, 53, 54) -------------------------------------
 * In:  fit_q[n_fit][ndof]; node_u[n_nodes][ndof], free rows.
 * Out: node_u prescribed rows = D^ = G^-1 N_QD^^T (Q_fit - N_QD D), one
 *      least-squares fit per component; free rows unchanged.
 *      residual_max[ndof] (may be NULL): max over fit particles of
 *      |Q'| = |q - u^h(X)| per component (eq. 47), after the fit. */
demfem_code demfem_coupling_fit(demfem_coupling *cpl, const double *fit_q, double *node_u,
                                double *residual_max, demfem_error *err);

/* ---- 2. Ghost interpolation (eqs. 43, 45, 46) ---------------------------
 * In:  node_u[n_nodes][ndof], all rows (call demfem_coupling_fit first).
 * Out: ghost_q[n_ghost][ndof] = N_ghost node_u. */
demfem_code demfem_coupling_ghosts(const demfem_coupling *cpl, const double *node_u,
                                   double *ghost_q, demfem_error *err);

/* y = B x: fit, then ghosts.  In: fit_q, node_u free rows.  Out: node_u
 * prescribed rows, ghost_q.  The same call maps velocities or accelerations
 * (B is linear and constant). */
demfem_code demfem_coupling_apply(demfem_coupling *cpl, const double *fit_q, double *node_u,
                                  double *ghost_q, demfem_error *err);

/* ---- 3. Pull-back (eqs. 58-65): generalized forces B^T f_y -------------
 * In:  fit_f[n_fit][ndof], ghost_f[n_ghost][ndof] (may be NULL = 0),
 *      node_f[n_nodes][ndof] (all rows: free and prescribed).
 * Out: fit_fx[n_fit][ndof]   = f_Q + (dD^/dQ)^T (f_D^ + N_Q^D^^T f_Q^)
 *      node_fx[n_nodes][ndof], free rows = f_D + N_Q^D^T f_Q^ + (dD^/dD)^T (...);
 *      prescribed rows are set to 0.
 * Outputs must not alias inputs.  Valid for any forces (conservative or not),
 * by virtual work. */
demfem_code demfem_coupling_pullback(demfem_coupling *cpl, const double *fit_f,
                                     const double *ghost_f, const double *node_f, double *fit_fx,
                                     double *node_fx, demfem_error *err);

/* ---- 4. Effective mass M_eff = B^T M_w B (demfem_formulation.rst, section 9)
 * M_w is diagonal: per DOF, the weighted mass w m (translations) or w I
 * (rotations) of a particle, or the weighted lumped nodal mass.
 *   fit_mass, fit_inertia[n_fit], fit_weight[n_fit] (NULL = all 1)
 *   ghost_mass, ghost_inertia[n_ghost], ghost_weight[n_ghost] (NULL = all 1);
 *     all three may be NULL when there are no ghosts
 *   node_mass[n_nodes], node_inertia[n_nodes]: the FE lumped mass and
 *     rotational inertia rho j, ALREADY weighted by (1 - w) (the caller
 *     integrates int N_a (1 - w) rho dV); prescribed rows are used too.
 * Inertias are ignored when ndof == ntrans (may be NULL then).
 *
 * DEMFEM_MASS_CONSISTENT: exact M_eff, solved on the exact operator (as
 *   mass_apply) to a relative residual of 1e-14, or to the round-off floor of
 *   the operator itself when that is higher (a pass no longer halves the true
 *   residual) and below 1e-12; not converging otherwise is
 *   DEMFEM_ERR_SINGULAR.  Only the fit particles and the free nodes under fit
 *   particles or ghosts enter the solve (M_eff is the nodes' own masses
 *   elsewhere).  When prescribed nodes carry mass: iterative refinement with
 *   the LU factors of the sparse KKT system of M_eff (KLU, factored here once;
 *   an inverse up to round-off: 1-2 passes), all the components of a class
 *   (translations, rotations) at once, and conjugate gradients preconditioned
 *   by those factors for a component that refinement does not converge; else
 *   conjugate gradients preconditioned by the part M_ss of M_eff that does not
 *   go through the fit (diagonal plus the sparse block of free nodes under
 *   massive ghosts, CHOLMOD).  Cost per pass or iteration linear in fit +
 *   ghosts + those nodes; setup and memory those of sparse factorizations of
 *   mesh-like graphs.
 *   Every fit particle and free node must have a positive
 *   effective mass of its own (own weighted mass, plus ghosts in its support);
 *   otherwise DEMFEM_ERR_SINGULAR naming the DOF.
 * DEMFEM_MASS_LUMPED: the row sums of M_eff, (B^T M_w B 1)_i, for the
 *   translations; for the rotations max(row sum, (M_ss)_ii) (the DOF's own
 *   weighted inertia plus w I N^2 of the ghosts over it).  A lumped value
 *   <= 0 is DEMFEM_ERR_SINGULAR naming the DOF.
 * Zero-mass slaved DOFs (ghosts with w = 0, prescribed nodes with no
 * continuum weight) contribute nothing and cost nothing; with the step
 * weight all slaved masses vanish and M_eff is diagonal. */
typedef enum demfem_mass_option { DEMFEM_MASS_CONSISTENT = 0, DEMFEM_MASS_LUMPED = 1 } demfem_mass_option;

demfem_code demfem_coupling_set_mass(demfem_coupling *cpl, demfem_mass_option option,
                                     const double *fit_mass, const double *fit_inertia,
                                     const double *fit_weight, const double *ghost_mass,
                                     const double *ghost_inertia, const double *ghost_weight,
                                     const double *node_mass, const double *node_inertia,
                                     demfem_error *err);

/* 1 if M_eff is diagonal (no slaved DOF carries mass), 0 if not, -1 if no
 * mass has been set. */
int demfem_coupling_mass_is_diagonal(const demfem_coupling *cpl);
/* 1 if the matrix that demfem_coupling_mass_solve inverts is diagonal (the
 * lumped option, or a diagonal M_eff), 0 if not, -1 if no mass has been set. */
int demfem_coupling_mass_solve_is_diagonal(const demfem_coupling *cpl);
/* Number of prescribed nodes with mass or touched by a massive ghost (the
 * rank of M_eff - M_ss is at most 2 x this, per component). */
int32_t demfem_coupling_num_active_prescribed(const demfem_coupling *cpl);

/* Iterations of the last demfem_coupling_mass_solve: refinement passes plus
 * conjugate-gradient iterations (max over components; 0 for lumped, diagonal
 * M_eff or zero right-hand sides). */
int32_t demfem_coupling_mass_iterations(const demfem_coupling *cpl);

/* Solve M a = r for the free DOFs, M = M_eff (consistent) or its row sums
 * (lumped).  In: fit_r[n_fit][ndof], node_r[n_nodes][ndof] free rows.
 * Out: fit_a, node_a free rows (prescribed rows set to 0).  Outputs may alias
 * the inputs. */
demfem_code demfem_coupling_mass_solve(demfem_coupling *cpl, const double *fit_r,
                                       const double *node_r, double *fit_a, double *node_a,
                                       demfem_error *err);

/* r = M_eff x (always the exact B^T M_w B, whatever the option), for energy
 * bookkeeping and tests.  Same layouts as mass_solve; outputs must not alias
 * inputs. */
demfem_code demfem_coupling_mass_apply(demfem_coupling *cpl, const double *fit_x,
                                       const double *node_x, double *fit_r, double *node_r,
                                       demfem_error *err);

/* ---- 5. Energy-partition weights (demfem_formulation.rst, section 4) ----
 * w(X) in [0, 1] is the particles' share of the energy at reference point X,
 * 1 - w the continuum's; the two shares sum to one everywhere, so nothing is
 * counted twice or dropped.  The profile varies along the unit vector
 * dir / |dir|, with s = X . dir / |dir|, across the band [s0, s1] (s0 < s1;
 * s < s0 is the particle side P, s > s1 the continuum side C):
 *   STEP    w = 1 for s < s0, 0 for s >= s0: the paper's sharp split (w = 1 in
 *           P, 0 in O u C, the overlap O being the band)
 *   LINEAR  w = 1, (s1 - s)/(s1 - s0), 0: continuous
 *   CUBIC   w = 1 - (3 t^2 - 2 t^3), t = (s - s0)/(s1 - s0): continuous with
 *           continuous first derivative (zero slope at s0 and s1)
 * Contact weight (the pair style scales each contact's force, torque, energy
 * and virial by it): the mean of the two particles' weights,
 * w_c = (w_i + w_j) / 2 -- the trapezoidal rule of w along the contact
 * segment, exact when w is linear along it -- or the segment weight below. */
typedef enum demfem_weight_profile {
  DEMFEM_WEIGHT_STEP = 0,
  DEMFEM_WEIGHT_LINEAR = 1,
  DEMFEM_WEIGHT_CUBIC = 2
} demfem_weight_profile;

/* w as a function of the coordinate s across the band (no checks; s0 < s1). */
double demfem_weight_profile_eval(demfem_weight_profile profile, double s, double s0, double s1);

/* w at reference point X[dim] along dir[dim].  Fails with DEMFEM_ERR_ARG for
 * dim not in 1..3, |dir| = 0, s0 >= s1 or an unknown profile.  Writes the
 * particle share to *w_particle and, if w_continuum is not NULL, the
 * continuum share 1 - w to *w_continuum. */
demfem_code demfem_weight_at(demfem_weight_profile profile, int dim, const double *X,
                             const double *dir, double s0, double s1, double *w_particle,
                             double *w_continuum, demfem_error *err);

/* Segment (bond-integral) contact weight (demfem_formulation.rst, section 4.1): the mean of w
 * over the reference segment from Xa to Xb,
 *   beta = int_0^1 w(Xa + t (Xb - Xa)) dt,
 * computed from sa = Xa . dir/|dir| and sb = Xb . dir/|dir| as the mean of the profile over
 * [sa, sb] (either order), exactly: the interval is split at s0 and s1, and on each piece,
 * where w is a polynomial of degree <= 3, 2-point Gauss-Legendre is exact.  sa == sb (a
 * segment normal to dir, or of zero length) gives w(sa).  No checks (s0 < s1), as
 * demfem_weight_profile_eval: the pair style calls it for every contact. */
double demfem_segment_weight_profile(demfem_weight_profile profile, double sa, double sb, double s0,
                                     double s1);

/* The same from the end points Xa[dim], Xb[dim], with the checks of demfem_weight_at. */
demfem_code demfem_segment_weight(demfem_weight_profile profile, int dim, const double *Xa,
                                  const double *Xb, const double *dir, double s0, double s1,
                                  double *beta, demfem_error *err);

/* A weight given as a function: w = fn(X[3], ctx) (X[dim..2] = 0).  NaN is a failure. */
typedef double (*demfem_weight_fn)(const double *X, void *ctx);

/* beta of a segment for a weight function, by adaptive Simpson quadrature in t: an interval
 * is accepted when its two halves change the estimate by at most 15 tol_i (tol_i = tol on
 * the whole segment, halved at each split), and the accepted values carry the Richardson
 * term, so the error of beta is about tol or less where w is smooth on the scale of the
 * segment; an interval 2^-40 of the segment long is accepted as it is (a jump of w costs at
 * most 2^-40 of it).  *nevals (if not NULL) counts the calls of fn.  DEMFEM_ERR_ARG for
 * dim not in 1..3, tol <= 0, NULL arguments, or fn returning a value that is not finite
 * (the message gives the point). */
demfem_code demfem_segment_weight_adaptive(int dim, const double *Xa, const double *Xb,
                                           demfem_weight_fn fn, void *ctx, double tol,
                                           double *beta, int *nevals, demfem_error *err);

/* The contact weight (wi + wj) / 2 is demfem_contact_weight() of demfem_contact_types.h,
 * inline because the pair style's force loop calls it for every contact. */

#ifdef __cplusplus
}
#endif
#endif
