/* libdemfem: one rank's part of the coupling operators of demfem_coupling.h, for
 * nodes distributed over ranks (doc/src/demfem_formulation.rst, section 13).
 *
 * The operators are those of demfem_coupling.h (fit, ghosts, pull-back: paper
 * eqs. 46-65), with the same layouts per row, but each rank holds only:
 *   nodes    its local nodes in demfem_partition's numbering: rows
 *            0 .. n_owned-1 its own, then its halo (nodes of held elements
 *            that other ranks own);
 *   rows     the fit and ghost particles whose element it holds: every rank
 *            that owns a node of the element has the row (rows are
 *            replicated over the element's holders), with the element's
 *            nodes as columns in the local numbering.
 * So every row that touches an owned node is here, and each rank computes the
 * results of its owned nodes from its rows alone ("owner computes"): nothing
 * partial is sent back.  G = N_QD^^T N_QD^ is never whole anywhere: each rank
 * forms the rows of its owned prescribed nodes, and G^-1 is applied by
 * demfem_dsolve.h (the interface Schur complement, direct; or GMRES
 * preconditioned by each rank's own block).  The results agree with
 * demfem_coupling's to round-off (SCHUR) or to the solve's tolerance
 * (GMRES, DEMFEM_DSOLVE_TOL), whatever the rank count.
 *
 * Communication: comm's halo callback exchanges node arrays [n_local][nval]
 * (the owners' rows to their halo copies); sums and maxima of a few values
 * per solve (SCHUR: one sum of the interfaces' values per solve).  Every function below is collective over the ranks of
 * comm (a rank may hold no row and no node: it takes part with nothing).
 *
 * Array layouts: node arrays [n_local][ndof]; fit arrays [n_fit][ndof] and
 * ghost arrays [n_ghost][ndof] over this rank's rows, in its CSR order.
 */
#ifndef DEMFEM_COUPLING_PART_H
#define DEMFEM_COUPLING_PART_H

#include <stdint.h>

#include "demfem_coupling.h"
#include "demfem_dsolve.h"
#include "demfem_error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct demfem_coupling_part demfem_coupling_part;

/* node_role[n_local] (DEMFEM_NODE_FREE or DEMFEM_NODE_PRESCRIBED), the same for a node on
 * every rank that has it; N_fit, N_ghost: this rank's rows (either may have 0 rows or be
 * NULL), columns in [0, n_local).  ndof, ntrans as in demfem_coupling_create (ndof <=
 * DEMFEM_DSOLVE_NCOL_MAX).  method: that of the G and mass solves, DEMFEM_DSOLVE_SCHUR
 * (direct; comm's rank and nranks set) or DEMFEM_DSOLVE_GMRES (demfem_dsolve.h).  Local (no communication): the caller must agree on the verdict
 * over the ranks.  DEMFEM_ERR_SINGULAR, naming the local node, when the rows of this rank's
 * prescribed nodes in G are singular (a prescribed node that no fit particle touches, or too
 * few fit particles); DEMFEM_ERR_ARG for bad sizes or indices. */
demfem_code demfem_coupling_part_create(int32_t n_owned, int32_t n_local, int ndof, int ntrans, int method,
                                        const int *node_role, const demfem_csr_view *N_fit,
                                        const demfem_csr_view *N_ghost, const demfem_comm *comm,
                                        demfem_coupling_part **cp, demfem_error *err);
void demfem_coupling_part_destroy(demfem_coupling_part *cp);

int32_t demfem_coupling_part_num_fit(const demfem_coupling_part *cp);
int32_t demfem_coupling_part_num_ghosts(const demfem_coupling_part *cp);
/* Iterations of the last G solve (fit or pull-back). */
int32_t demfem_coupling_part_iterations(const demfem_coupling_part *cp);
/* The coupled nodes among the owned ones, in increasing local number: the prescribed nodes
 * and the free nodes with a nonzero entry in a fit or ghost row (*n of them).  The
 * pull-back and the mass solve write the owned rows of these nodes only; for every other
 * free node both are the identity (r = f, a = r / m), which the caller applies. */
const int32_t *demfem_coupling_part_coupled_nodes(const demfem_coupling_part *cp, int32_t *n);

/* Fit: in fit_q, node_u's owned free rows; out node_u's prescribed rows D^ (owned and halo),
 * with every halo row exchanged (free ones too): node_u is current on all local rows.
 * residual_max[ndof] (NULL on every rank, or on none): max over all fit particles of
 * |q - u^h(X)| per component after the fit, the same on every rank. */
demfem_code demfem_coupling_part_fit(demfem_coupling_part *cp, const double *fit_q, double *node_u,
                                     double *residual_max, demfem_error *err);

/* Ghosts: ghost_q = N_ghost node_u (node_u current on all local rows, e.g. after the fit).
 * Local. */
demfem_code demfem_coupling_part_ghosts(const demfem_coupling_part *cp, const double *node_u,
                                        double *ghost_q, demfem_error *err);

/* y = B x: the fit, then the ghosts. */
demfem_code demfem_coupling_part_apply(demfem_coupling_part *cp, const double *fit_q, double *node_u,
                                       double *ghost_q, demfem_error *err);

/* Pull-back B^T f_y: in fit_f, ghost_f (NULL = 0) over this rank's rows, node_f's owned
 * rows (free and prescribed); out fit_fx over this rank's rows (complete on every rank
 * that has the row), node_fx's owned coupled rows (free: the generalized force;
 * prescribed: 0; other rows not written).  Outputs must not alias inputs. */
demfem_code demfem_coupling_part_pullback(demfem_coupling_part *cp, const double *fit_f,
                                          const double *ghost_f, const double *node_f,
                                          double *fit_fx, double *node_fx, demfem_error *err);

/* ---- The effective mass M_eff = B^T M_w B (demfem_coupling.h, section 4), with held DOFs.
 * Masses as demfem_coupling_set_mass's, over this rank's rows (fit_mass, fit_inertia,
 * fit_weight[n_fit], ghost_*[n_ghost]; weights may be NULL = 1; inertias ignored when ndof
 * == ntrans) and local nodes (node_mass, node_inertia[n_local], already weighted by 1 - w;
 * the owned rows are read).  node_held[n_local * ndof] (NULL: none): nonzero for a held
 * DOF of a free node (its acceleration is 0), the same on every rank that has the node;
 * prescribed nodes' entries are ignored.
 *   DEMFEM_MASS_CONSISTENT: the exact constrained solve, M_eff restricted to the DOFs that
 *     are not held.  As the sparse saddle-point system of doc/src/demfem_formulation.rst,
 *     section 9 (no G^-1 in it), with the fit particles' unknowns eliminated (their masses
 *     are diagonal): per coupled node a_d or p, and the multiplier l of a prescribed node,
 *     solved by demfem_dsolve, one system per group of components with the same mass class
 *     and the same held DOFs.  Diagonal (a division) when no slaved DOF carries mass.
 *   DEMFEM_MASS_LUMPED: the row sums, and for the rotations max(row sum, (M_ss)_ii), as
 *     demfem_coupling's; held entries 0.
 * Collective.  DEMFEM_ERR_ARG for a negative or non-finite mass or a weight outside [0, 1],
 * DEMFEM_ERR_SINGULAR naming the fit row or local node whose effective mass (own weighted
 * mass plus ghosts) is not positive: these checks fail on every rank when they fail on one
 * (the others' message says so).  A lumped row sum <= 0 or a singular block is this rank's
 * verdict: the caller must agree on it over the ranks. */
demfem_code demfem_coupling_part_set_mass(demfem_coupling_part *cp, demfem_mass_option option,
                                          const double *fit_mass, const double *fit_inertia,
                                          const double *fit_weight, const double *ghost_mass,
                                          const double *ghost_inertia, const double *ghost_weight,
                                          const double *node_mass, const double *node_inertia,
                                          const int *node_held, demfem_error *err);

/* 1 if M_eff is diagonal (no slaved DOF carries mass, on any rank), 0 if not, -1 if no mass
 * has been set. */
int demfem_coupling_part_mass_is_diagonal(const demfem_coupling_part *cp);
/* Held DOFs of owned free nodes that M_eff couples to other DOFs (a fit particle or a ghost
 * with mass over the node), summed over the ranks by set_mass. */
int32_t demfem_coupling_part_num_coupled_held(const demfem_coupling_part *cp);
/* Iterations of the last consistent solve (max over the groups; 0 if diagonal or lumped). */
int32_t demfem_coupling_part_mass_iterations(const demfem_coupling_part *cp);

/* M a = r with the held DOFs (a = 0 there), M = M_eff or its lumped rows.  In: fit_r over
 * this rank's rows (the same on every rank that has the row), node_r's owned coupled rows.
 * Out: fit_a over this rank's rows, node_a's owned coupled rows (held and prescribed: 0;
 * other rows not written).  Outputs may alias the inputs.  Collective. */
demfem_code demfem_coupling_part_mass_solve(demfem_coupling_part *cp, const double *fit_r,
                                            const double *node_r, double *fit_a, double *node_a,
                                            demfem_error *err);

#ifdef __cplusplus
}
#endif
#endif
