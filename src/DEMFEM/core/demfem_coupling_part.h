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
 * forms the rows of its owned prescribed nodes, and G^-1 is applied by the
 * distributed GMRES of demfem_dsolve.h, preconditioned by each rank's own
 * block (the inverse on one rank: one iteration).  The results agree with
 * demfem_coupling's to the solve's tolerance (DEMFEM_DSOLVE_TOL), whatever
 * the rank count.
 *
 * Communication: comm's halo callback exchanges node arrays [n_local][nval]
 * (the owners' rows to their halo copies); sums and maxima of a few values
 * per solve iteration.  Every function below is collective over the ranks of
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
 * DEMFEM_DSOLVE_NCOL_MAX).  Local (no communication): the caller must agree on the verdict
 * over the ranks.  DEMFEM_ERR_SINGULAR, naming the local node, when the rows of this rank's
 * prescribed nodes in G are singular (a prescribed node that no fit particle touches, or too
 * few fit particles); DEMFEM_ERR_ARG for bad sizes or indices. */
demfem_code demfem_coupling_part_create(int32_t n_owned, int32_t n_local, int ndof, int ntrans,
                                        const int *node_role, const demfem_csr_view *N_fit,
                                        const demfem_csr_view *N_ghost, const demfem_comm *comm,
                                        demfem_coupling_part **cp, demfem_error *err);
void demfem_coupling_part_destroy(demfem_coupling_part *cp);

int32_t demfem_coupling_part_num_fit(const demfem_coupling_part *cp);
int32_t demfem_coupling_part_num_ghosts(const demfem_coupling_part *cp);
/* Iterations of the last G solve (fit or pull-back). */
int32_t demfem_coupling_part_iterations(const demfem_coupling_part *cp);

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
 * that has the row), node_fx's owned rows (free: the generalized force; prescribed: 0;
 * halo rows not written).  Outputs must not alias inputs. */
demfem_code demfem_coupling_part_pullback(demfem_coupling_part *cp, const double *fit_f,
                                          const double *ghost_f, const double *node_f,
                                          double *fit_fx, double *node_fx, demfem_error *err);

#ifdef __cplusplus
}
#endif
#endif
