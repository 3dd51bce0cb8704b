/* libdemfem: one rank's part of the coupling operators (see demfem_coupling_part.h).
 *
 * The prescribed nodes have a compact numbering of their own: the owned ones
 * first (in local order), then the halo ones; G's rows and the solves live
 * there.  Its halo exchange goes through the caller's node exchange on a
 * scratch node array (only the prescribed rows are meaningful there).
 * Each rank's rows are split as in demfem_coupling.c: fit rows into A
 * (prescribed columns, compact index) and C (free columns, local node), ghost
 * rows into gP and gF.
 */
#include "demfem_coupling_part.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct split_t {
  int32_t *ptr, *col;
  double *val;
} split_t;

struct demfem_coupling_part {
  int32_t no, nl, n_fit, n_ghost, np, npo;
  int ndof;
  int32_t *pos;   /* [nl] compact index of a prescribed node, -1 for a free one */
  int32_t *pnode; /* [np] the local node of a compact index */
  split_t A, C, gP, gF;
  demfem_dsolve *G;
  demfem_comm user, compact; /* the caller's exchange, and its use on the compact numbering */
  double *full;              /* [nl][ndof] scratch of the compact exchange */
  double *b, *x;             /* [npo][ndof], [np][ndof] */
};

static void *xcalloc(size_t n, size_t size) { return calloc(n ? n : 1, size); }

static void split_free(split_t *m)
{
  free(m->ptr);
  free(m->col);
  free(m->val);
}

void demfem_coupling_part_destroy(demfem_coupling_part *cp)
{
  if (!cp) return;
  demfem_dsolve_destroy(cp->G);
  free(cp->pos);
  free(cp->pnode);
  split_free(&cp->A);
  split_free(&cp->C);
  split_free(&cp->gP);
  split_free(&cp->gF);
  free(cp->full);
  free(cp->b);
  free(cp->x);
  free(cp);
}

int32_t demfem_coupling_part_num_fit(const demfem_coupling_part *cp) { return cp ? cp->n_fit : 0; }
int32_t demfem_coupling_part_num_ghosts(const demfem_coupling_part *cp) { return cp ? cp->n_ghost : 0; }
int32_t demfem_coupling_part_iterations(const demfem_coupling_part *cp)
{
  return cp ? demfem_dsolve_iterations(cp->G) : 0;
}

/* the compact numbering's halo: through the caller's exchange of node rows */
static int compact_halo(void *ctx, double *x, int nval)
{
  demfem_coupling_part *cp = ctx;
  for (int32_t k = 0; k < cp->npo; ++k)
    memcpy(cp->full + (size_t)cp->pnode[k] * nval, x + (size_t)k * nval, (size_t)nval * sizeof(double));
  if (!cp->user.halo(cp->user.ctx, cp->full, nval)) return 0;
  for (int32_t k = cp->npo; k < cp->np; ++k)
    memcpy(x + (size_t)k * nval, cp->full + (size_t)cp->pnode[k] * nval, (size_t)nval * sizeof(double));
  return 1;
}
static int compact_sum(void *ctx, double *v, int n)
{
  demfem_coupling_part *cp = ctx;
  return cp->user.sum(cp->user.ctx, v, n);
}
static int compact_max(void *ctx, double *v, int n)
{
  demfem_coupling_part *cp = ctx;
  return cp->user.max(cp->user.ctx, v, n);
}

static demfem_code check_rows(const char *name, const demfem_csr_view *m, int32_t nl, demfem_error *err)
{
  if (!m || m->n_rows == 0) return DEMFEM_OK;
  if (m->n_rows < 0 || !m->row_ptr || m->row_ptr[0] != 0)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling part: %s: bad row count or row_ptr", name);
  for (int32_t i = 0; i < m->n_rows; ++i)
    if (m->row_ptr[i + 1] < m->row_ptr[i])
      return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling part: %s: row_ptr decreases at row %d", name, i);
  for (int32_t e = 0; e < m->row_ptr[m->n_rows]; ++e)
    if (m->cols[e] < 0 || m->cols[e] >= nl || !isfinite(m->vals[e]))
      return demfem_error_set(err, DEMFEM_ERR_ARG,
                              "coupling part: %s: entry %d (local node %d) is outside [0, %d) or not finite", name, e,
                              m->cols[e], nl);
  return DEMFEM_OK;
}

/* m's rows split by the role of their columns: P (compact prescribed index), F (local node) */
static int split_rows(const demfem_coupling_part *cp, const demfem_csr_view *m, split_t *P, split_t *F)
{
  const int32_t n = m ? m->n_rows : 0, nnz = n ? m->row_ptr[n] : 0;
  int32_t np = 0, nf = 0;
  P->ptr = xcalloc((size_t)n + 1, sizeof(int32_t));
  F->ptr = xcalloc((size_t)n + 1, sizeof(int32_t));
  P->col = xcalloc((size_t)nnz, sizeof(int32_t));
  F->col = xcalloc((size_t)nnz, sizeof(int32_t));
  P->val = xcalloc((size_t)nnz, sizeof(double));
  F->val = xcalloc((size_t)nnz, sizeof(double));
  if (!P->ptr || !F->ptr || !P->col || !F->col || !P->val || !F->val) return 0;
  for (int32_t i = 0; i < n; ++i) {
    for (int32_t e = m->row_ptr[i]; e < m->row_ptr[i + 1]; ++e) {
      const int32_t a = m->cols[e];
      if (m->vals[e] == 0.0) continue;
      if (cp->pos[a] >= 0)
        P->col[np] = cp->pos[a], P->val[np++] = m->vals[e];
      else
        F->col[nf] = a, F->val[nf++] = m->vals[e];
    }
    P->ptr[i + 1] = np;
    F->ptr[i + 1] = nf;
  }
  return 1;
}

/* The rows of G = A^T A of the owned prescribed nodes (duplicates summed by demfem_dsolve),
 * and its solver.  A prescribed node that no fit particle touches is named here. */
static demfem_code setup_G(demfem_coupling_part *cp, demfem_error *err)
{
  const split_t *A = &cp->A;
  int32_t *ptr = xcalloc((size_t)cp->npo + 1, sizeof(int32_t)), *next = NULL, *col = NULL;
  double *val = NULL;
  demfem_code rc = DEMFEM_OK;
  if (!ptr) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling part: out of memory");
  for (int32_t r = 0; r < cp->n_fit; ++r)
    for (int32_t e = A->ptr[r]; e < A->ptr[r + 1]; ++e)
      if (A->col[e] < cp->npo) ptr[A->col[e] + 1] += A->ptr[r + 1] - A->ptr[r];
  for (int32_t a = 0; a < cp->npo; ++a) {
    if (ptr[a + 1] == 0) {
      free(ptr);
      return demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                              "coupling part: no fit particle touches prescribed local node %d: its least-squares "
                              "fit (G) is singular",
                              cp->pnode[a]);
    }
    ptr[a + 1] += ptr[a];
  }
  next = xcalloc((size_t)cp->npo + 1, sizeof(int32_t));
  col = xcalloc((size_t)ptr[cp->npo], sizeof(int32_t));
  val = xcalloc((size_t)ptr[cp->npo], sizeof(double));
  if (!next || !col || !val) {
    rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling part: out of memory");
    goto done;
  }
  memcpy(next, ptr, (size_t)cp->npo * sizeof(int32_t));
  for (int32_t r = 0; r < cp->n_fit; ++r)
    for (int32_t e = A->ptr[r]; e < A->ptr[r + 1]; ++e) {
      const int32_t a = A->col[e];
      if (a >= cp->npo) continue;
      for (int32_t e2 = A->ptr[r]; e2 < A->ptr[r + 1]; ++e2) {
        col[next[a]] = A->col[e2];
        val[next[a]++] = A->val[e] * A->val[e2];
      }
    }
  rc = demfem_dsolve_create(cp->npo, cp->np, 1, ptr, col, val, &cp->compact, &cp->G, err);
  if (rc == DEMFEM_ERR_SINGULAR)
    rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                          "coupling part: the least-squares fit (G) of this rank's %d prescribed nodes is singular: "
                          "too few fit particles, or fit particles on a line",
                          cp->npo);
done:
  free(ptr);
  free(next);
  free(col);
  free(val);
  return rc;
}

demfem_code demfem_coupling_part_create(int32_t n_owned, int32_t n_local, int ndof, int ntrans,
                                        const int *node_role, const demfem_csr_view *N_fit,
                                        const demfem_csr_view *N_ghost, const demfem_comm *comm,
                                        demfem_coupling_part **out, demfem_error *err)
{
  demfem_coupling_part *cp;
  demfem_code rc;
  *out = NULL;
  if (n_owned < 0 || n_local < n_owned || ndof < 1 || ndof > DEMFEM_DSOLVE_NCOL_MAX || ntrans < 1 ||
      ntrans > ndof || ntrans > 3 || ndof - ntrans > 3 || (n_local > 0 && !node_role) || !comm || !comm->halo ||
      !comm->sum || !comm->max)
    return demfem_error_set(err, DEMFEM_ERR_ARG,
                            "coupling part: bad sizes (n_owned %d, n_local %d, ndof %d, ntrans %d) or arguments",
                            n_owned, n_local, ndof, ntrans);
  for (int32_t a = 0; a < n_local; ++a)
    if (node_role[a] != DEMFEM_NODE_FREE && node_role[a] != DEMFEM_NODE_PRESCRIBED)
      return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling part: local node %d has role %d", a, node_role[a]);
  if ((rc = check_rows("N_fit", N_fit, n_local, err)) || (rc = check_rows("N_ghost", N_ghost, n_local, err))) return rc;
  cp = calloc(1, sizeof(*cp));
  if (!cp) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling part: out of memory");
  cp->no = n_owned;
  cp->nl = n_local;
  cp->ndof = ndof;
  cp->n_fit = N_fit ? N_fit->n_rows : 0;
  cp->n_ghost = N_ghost ? N_ghost->n_rows : 0;
  cp->user = *comm;
  cp->compact = (demfem_comm){cp, compact_halo, compact_sum, compact_max};
  cp->pos = xcalloc((size_t)n_local, sizeof(int32_t));
  cp->pnode = xcalloc((size_t)n_local, sizeof(int32_t));
  cp->full = xcalloc((size_t)n_local * ndof, sizeof(double));
  if (!cp->pos || !cp->pnode || !cp->full) goto nomem;
  for (int pass = 0; pass < 2; ++pass) /* owned prescribed nodes first, then the halo's */
    for (int32_t a = pass ? n_owned : 0; a < (pass ? n_local : n_owned); ++a) {
      cp->pos[a] = node_role[a] == DEMFEM_NODE_PRESCRIBED ? cp->np : -1;
      if (cp->pos[a] >= 0) cp->pnode[cp->np++] = a;
      if (!pass) cp->npo = cp->np;
    }
  cp->b = xcalloc((size_t)cp->npo * ndof, sizeof(double));
  cp->x = xcalloc((size_t)cp->np * ndof, sizeof(double));
  if (!cp->b || !cp->x || !split_rows(cp, N_fit, &cp->A, &cp->C) || !split_rows(cp, N_ghost, &cp->gP, &cp->gF))
    goto nomem;
  rc = setup_G(cp, err);
  if (rc != DEMFEM_OK) {
    demfem_coupling_part_destroy(cp);
    return rc;
  }
  *out = cp;
  return DEMFEM_OK;
nomem:
  demfem_coupling_part_destroy(cp);
  return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling part: out of memory");
}

static demfem_code comm_failed(demfem_error *err)
{
  return demfem_error_set(err, DEMFEM_ERR_INTERNAL, "coupling part: a communication callback failed");
}

demfem_code demfem_coupling_part_fit(demfem_coupling_part *cp, const double *fit_q, double *node_u,
                                     double *residual_max, demfem_error *err)
{
  const int nd = cp->ndof;
  demfem_code rc;
  if (!cp->user.halo(cp->user.ctx, node_u, nd)) return comm_failed(err);
  /* b = A^T (q - C d) on the owned prescribed nodes */
  memset(cp->b, 0, (size_t)cp->npo * nd * sizeof(double));
  for (int32_t r = 0; r < cp->n_fit; ++r) {
    double v[DEMFEM_DSOLVE_NCOL_MAX];
    for (int k = 0; k < nd; ++k) v[k] = fit_q[(size_t)r * nd + k];
    for (int32_t e = cp->C.ptr[r]; e < cp->C.ptr[r + 1]; ++e)
      for (int k = 0; k < nd; ++k) v[k] -= cp->C.val[e] * node_u[(size_t)cp->C.col[e] * nd + k];
    for (int32_t e = cp->A.ptr[r]; e < cp->A.ptr[r + 1]; ++e) {
      if (cp->A.col[e] >= cp->npo) continue;
      for (int k = 0; k < nd; ++k) cp->b[(size_t)cp->A.col[e] * nd + k] += cp->A.val[e] * v[k];
    }
  }
  if ((rc = demfem_dsolve_solve(cp->G, nd, cp->b, cp->x, err))) return rc;
  for (int32_t k = 0; k < cp->np; ++k) memcpy(node_u + (size_t)cp->pnode[k] * nd, cp->x + (size_t)k * nd, nd * sizeof(double));
  if (residual_max) {
    for (int k = 0; k < nd; ++k) residual_max[k] = 0.0;
    for (int32_t r = 0; r < cp->n_fit; ++r) {
      double v[DEMFEM_DSOLVE_NCOL_MAX];
      for (int k = 0; k < nd; ++k) v[k] = fit_q[(size_t)r * nd + k];
      for (int32_t e = cp->C.ptr[r]; e < cp->C.ptr[r + 1]; ++e)
        for (int k = 0; k < nd; ++k) v[k] -= cp->C.val[e] * node_u[(size_t)cp->C.col[e] * nd + k];
      for (int32_t e = cp->A.ptr[r]; e < cp->A.ptr[r + 1]; ++e)
        for (int k = 0; k < nd; ++k) v[k] -= cp->A.val[e] * cp->x[(size_t)cp->A.col[e] * nd + k];
      for (int k = 0; k < nd; ++k) residual_max[k] = fmax(residual_max[k], fabs(v[k]));
    }
    if (!cp->user.max(cp->user.ctx, residual_max, nd)) return comm_failed(err);
  }
  return DEMFEM_OK;
}

demfem_code demfem_coupling_part_ghosts(const demfem_coupling_part *cp, const double *node_u, double *ghost_q,
                                        demfem_error *err)
{
  const int nd = cp->ndof;
  (void)err;
  for (int32_t g = 0; g < cp->n_ghost; ++g) {
    double *q = ghost_q + (size_t)g * nd;
    for (int k = 0; k < nd; ++k) q[k] = 0.0;
    for (int32_t e = cp->gF.ptr[g]; e < cp->gF.ptr[g + 1]; ++e)
      for (int k = 0; k < nd; ++k) q[k] += cp->gF.val[e] * node_u[(size_t)cp->gF.col[e] * nd + k];
    for (int32_t e = cp->gP.ptr[g]; e < cp->gP.ptr[g + 1]; ++e)
      for (int k = 0; k < nd; ++k) q[k] += cp->gP.val[e] * node_u[(size_t)cp->pnode[cp->gP.col[e]] * nd + k];
  }
  return DEMFEM_OK;
}

demfem_code demfem_coupling_part_apply(demfem_coupling_part *cp, const double *fit_q, double *node_u,
                                       double *ghost_q, demfem_error *err)
{
  demfem_code rc = demfem_coupling_part_fit(cp, fit_q, node_u, NULL, err);
  return rc ? rc : demfem_coupling_part_ghosts(cp, node_u, ghost_q, err);
}

/* l = G^-1 (f_D^ + gP^T f_g) (owned and halo prescribed nodes), w = A l per fit row,
 * fit_fx = f_q + w, node_fx = f_D + gF^T f_g - C^T w on the owned free nodes */
demfem_code demfem_coupling_part_pullback(demfem_coupling_part *cp, const double *fit_f, const double *ghost_f,
                                          const double *node_f, double *fit_fx, double *node_fx, demfem_error *err)
{
  const int nd = cp->ndof;
  demfem_code rc;
  for (int32_t k = 0; k < cp->npo; ++k)
    memcpy(cp->b + (size_t)k * nd, node_f + (size_t)cp->pnode[k] * nd, nd * sizeof(double));
  for (int32_t a = 0; a < cp->no; ++a)
    for (int k = 0; k < nd; ++k)
      node_fx[(size_t)a * nd + k] = cp->pos[a] >= 0 ? 0.0 : node_f[(size_t)a * nd + k];
  if (ghost_f)
    for (int32_t g = 0; g < cp->n_ghost; ++g) {
      const double *f = ghost_f + (size_t)g * nd;
      for (int32_t e = cp->gP.ptr[g]; e < cp->gP.ptr[g + 1]; ++e)
        if (cp->gP.col[e] < cp->npo)
          for (int k = 0; k < nd; ++k) cp->b[(size_t)cp->gP.col[e] * nd + k] += cp->gP.val[e] * f[k];
      for (int32_t e = cp->gF.ptr[g]; e < cp->gF.ptr[g + 1]; ++e)
        if (cp->gF.col[e] < cp->no)
          for (int k = 0; k < nd; ++k) node_fx[(size_t)cp->gF.col[e] * nd + k] += cp->gF.val[e] * f[k];
    }
  if ((rc = demfem_dsolve_solve(cp->G, nd, cp->b, cp->x, err))) return rc;
  for (int32_t r = 0; r < cp->n_fit; ++r) {
    double w[DEMFEM_DSOLVE_NCOL_MAX] = {0};
    for (int32_t e = cp->A.ptr[r]; e < cp->A.ptr[r + 1]; ++e)
      for (int k = 0; k < nd; ++k) w[k] += cp->A.val[e] * cp->x[(size_t)cp->A.col[e] * nd + k];
    for (int k = 0; k < nd; ++k) fit_fx[(size_t)r * nd + k] = fit_f[(size_t)r * nd + k] + w[k];
    for (int32_t e = cp->C.ptr[r]; e < cp->C.ptr[r + 1]; ++e)
      if (cp->C.col[e] < cp->no)
        for (int k = 0; k < nd; ++k) node_fx[(size_t)cp->C.col[e] * nd + k] -= cp->C.val[e] * w[k];
  }
  return DEMFEM_OK;
}
