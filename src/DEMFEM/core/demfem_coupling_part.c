/* libdemfem: one rank's part of the coupling operators (see demfem_coupling_part.h).
 *
 * The prescribed nodes have a compact numbering of their own: the owned ones
 * first (in local order), then the halo ones; G's rows and the solves live
 * there.  Its halo exchange goes through the caller's node exchange on a
 * scratch node array (only the prescribed rows are meaningful there).
 * Each rank's rows are split by demfem_rows, as in demfem_coupling.c: fit rows
 * into A (prescribed columns, compact index) and C (free columns, local node),
 * ghost rows into gP and gF.  The coupled nodes (prescribed, or under a row)
 * have a numbering of their own too, for the mass system.
 */
#include "demfem_coupling_part.h"
#include "demfem_rows.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The consistent mass solve of a group of components (one mass class, the same held DOFs):
 * the saddle-point system on the coupled nodes, two unknowns per node (slot 0: a_d of a free
 * node or p of a prescribed one; slot 1: l of a prescribed node, unused for a free one). */
typedef struct mass_group {
  int cls, ncomp, comp[3];
  demfem_dsolve *K;
} mass_group;

struct demfem_coupling_part {
  int32_t no, nl, n_fit, n_ghost, np, npo;
  int ndof, ntrans, method; /* (of the solves: demfem_dsolve.h) */
  int32_t *pos;   /* [nl] compact index of a prescribed node, -1 for a free one */
  int32_t *pnode; /* [np] the local node of a compact index */
  int32_t nc, nco; /* coupled local nodes, the owned ones first */
  int32_t *cpos;   /* [nl] index among the coupled nodes, or -1 */
  int32_t *cnode;  /* [nc] */
  demfem_rows A, C, gP, gF;
  demfem_dsolve *G;
  demfem_comm user, compact, coupled; /* the caller's exchange; its use on the two numberings */
  double *full;                       /* [nl][2 DEMFEM_DSOLVE_NCOL_MAX] scratch of those */
  double *b, *x;                      /* [npo][ndof], [np][ndof] */
  double *misfit;                     /* [n_fit][ndof] q - C d of the fit, for its residual */
  /* the mass: per class (translations, rotations) the weighted masses */
  int mass_set, option, ncls, diagonal, ngroups;
  int32_t coupled_held, mass_iter;
  double *mq[2], *mg[2], *md[2]; /* [n_fit], [n_ghost], [nl] */
  char *held;                    /* [nl][ndof] */
  double *lump_q, *lump_d;       /* lumped: [n_fit][ndof], [nco][ndof] */
  mass_group groups[DEMFEM_DSOLVE_NCOL_MAX];
  double *kb, *kx; /* [2 nco][3], [2 nc][3] */
};

static void *xcalloc(size_t n, size_t size) { return calloc(n ? n : 1, size); }

static void mass_free(demfem_coupling_part *cp)
{
  for (int k = 0; k < 2; ++k) {
    free(cp->mq[k]);
    free(cp->mg[k]);
    free(cp->md[k]);
    cp->mq[k] = cp->mg[k] = cp->md[k] = NULL;
  }
  for (int g = 0; g < cp->ngroups; ++g) demfem_dsolve_destroy(cp->groups[g].K);
  free(cp->held);
  free(cp->lump_q);
  free(cp->lump_d);
  free(cp->kb);
  free(cp->kx);
  cp->held = NULL;
  cp->lump_q = cp->lump_d = cp->kb = cp->kx = NULL;
  cp->ngroups = 0;
  cp->mass_set = 0;
}

void demfem_coupling_part_destroy(demfem_coupling_part *cp)
{
  if (!cp) return;
  mass_free(cp);
  demfem_dsolve_destroy(cp->G);
  free(cp->cpos);
  free(cp->cnode);
  free(cp->pos);
  free(cp->pnode);
  demfem_rows_free(&cp->A);
  demfem_rows_free(&cp->C);
  demfem_rows_free(&cp->gP);
  demfem_rows_free(&cp->gF);
  free(cp->full);
  free(cp->b);
  free(cp->x);
  free(cp->misfit);
  free(cp);
}

int32_t demfem_coupling_part_num_fit(const demfem_coupling_part *cp) { return cp ? cp->n_fit : 0; }
int32_t demfem_coupling_part_num_ghosts(const demfem_coupling_part *cp) { return cp ? cp->n_ghost : 0; }
int32_t demfem_coupling_part_iterations(const demfem_coupling_part *cp)
{
  return cp ? demfem_dsolve_iterations(cp->G) : 0;
}
const int32_t *demfem_coupling_part_coupled_nodes(const demfem_coupling_part *cp, int32_t *n)
{
  *n = cp ? cp->nco : 0;
  return cp ? cp->cnode : NULL;
}

/* the halo of a numbering of some local nodes (node[k], the owned ones first): through the
 * caller's exchange of node rows */
static int sub_halo(demfem_coupling_part *cp, int32_t n, int32_t nown, const int32_t *node, double *x, int nval)
{
  for (int32_t k = 0; k < nown; ++k)
    memcpy(cp->full + (size_t)node[k] * nval, x + (size_t)k * nval, (size_t)nval * sizeof(double));
  if (!cp->user.halo(cp->user.ctx, cp->full, nval)) return 0;
  for (int32_t k = nown; k < n; ++k)
    memcpy(x + (size_t)k * nval, cp->full + (size_t)node[k] * nval, (size_t)nval * sizeof(double));
  return 1;
}
static int compact_halo(void *ctx, double *x, int nval)
{
  demfem_coupling_part *cp = ctx;
  return sub_halo(cp, cp->np, cp->npo, cp->pnode, x, nval);
}
static int coupled_halo(void *ctx, double *x, int nval)
{
  demfem_coupling_part *cp = ctx;
  return sub_halo(cp, cp->nc, cp->nco, cp->cnode, x, nval);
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

/* Matrix entries (row, column, value) of a solver's rows, grown */
typedef struct coo_t {
  int32_t n, cap, *row, *col;
  double *val;
} coo_t;

static int coo_add(coo_t *m, int32_t r, int32_t c, double v)
{
  if (m->n == m->cap) {
    int32_t cap = m->cap ? 2 * m->cap : 1024;
    int32_t *row = realloc(m->row, sizeof(int32_t) * (size_t)cap), *col;
    double *val;
    if (!row) return 0;
    m->row = row;
    col = realloc(m->col, sizeof(int32_t) * (size_t)cap);
    if (!col) return 0;
    m->col = col;
    val = realloc(m->val, sizeof(double) * (size_t)cap);
    if (!val) return 0;
    m->val = val;
    m->cap = cap;
  }
  m->row[m->n] = r, m->col[m->n] = c, m->val[m->n++] = v;
  return 1;
}

/* The solver of the rows m (owned unknowns: n_owned rows of width unknowns, columns among
 * n_local rows'): the entries sorted into CSR by row (demfem_dsolve sums the duplicates) */
static demfem_code create_solver(const demfem_coupling_part *cp, int32_t n_owned, int32_t n_local, int width,
                                 const coo_t *m, const demfem_comm *comm, demfem_dsolve **out, demfem_error *err)
{
  const int32_t nr = n_owned * width;
  int32_t *ptr = xcalloc((size_t)nr + 2, sizeof(int32_t)), *col = xcalloc((size_t)m->n, sizeof(int32_t));
  double *val = xcalloc((size_t)m->n, sizeof(double));
  demfem_code rc;
  if (!ptr || !col || !val) {
    rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling part: out of memory");
  } else {
    for (int32_t e = 0; e < m->n; ++e) ptr[m->row[e] + 2]++; /* (ptr + 1 is each row's next slot) */
    for (int32_t r = 0; r < nr; ++r) ptr[r + 2] += ptr[r + 1];
    for (int32_t e = 0; e < m->n; ++e) col[ptr[m->row[e] + 1]] = m->col[e], val[ptr[m->row[e] + 1]++] = m->val[e];
    rc = demfem_dsolve_create(n_owned, n_local, width, cp->method, ptr, col, val, comm, out, err);
  }
  free(ptr), free(col), free(val);
  return rc;
}

/* The rows of G = A^T A of the owned prescribed nodes, and its solver.  A prescribed node
 * that no fit particle touches is named here. */
static demfem_code setup_G(demfem_coupling_part *cp, demfem_error *err)
{
  const demfem_rows *A = &cp->A;
  coo_t m = {0, 0, NULL, NULL, NULL};
  char *touched = xcalloc((size_t)cp->npo, 1);
  demfem_code rc = DEMFEM_OK;
  int ok = touched != NULL;
  for (int32_t r = 0; r < cp->n_fit && ok; ++r)
    for (int32_t e = A->ptr[r]; e < A->ptr[r + 1] && ok; ++e) {
      const int32_t a = A->col[e];
      if (a >= cp->npo) continue;
      touched[a] = 1;
      for (int32_t e2 = A->ptr[r]; e2 < A->ptr[r + 1] && ok; ++e2) ok = coo_add(&m, a, A->col[e2], A->val[e] * A->val[e2]);
    }
  if (!ok) {
    rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling part: out of memory");
    goto done;
  }
  for (int32_t a = 0; a < cp->npo; ++a)
    if (!touched[a]) {
      rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                            "coupling part: no fit particle touches prescribed local node %d: its least-squares "
                            "fit (G) is singular",
                            cp->pnode[a]);
      goto done;
    }
  rc = create_solver(cp, cp->npo, cp->np, 1, &m, &cp->compact, &cp->G, err);
  if (rc == DEMFEM_ERR_SINGULAR)
    rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                          "coupling part: the least-squares fit (G) of this rank's %d prescribed nodes is singular: "
                          "too few fit particles, or fit particles on a line",
                          cp->npo);
done:
  free(touched), free(m.row), free(m.col), free(m.val);
  return rc;
}

demfem_code demfem_coupling_part_create(int32_t n_owned, int32_t n_local, int ndof, int ntrans, int method,
                                        const int *node_role, const demfem_csr_view *N_fit,
                                        const demfem_csr_view *N_ghost, const demfem_comm *comm,
                                        demfem_coupling_part **out, demfem_error *err)
{
  demfem_coupling_part *cp;
  demfem_code rc;
  *out = NULL;
  if (n_owned < 0 || n_local < n_owned || ndof < 1 || ndof > DEMFEM_DSOLVE_NCOL_MAX || ntrans < 1 ||
      ntrans > ndof || ntrans > 3 || ndof - ntrans > 3 || (n_local > 0 && !node_role) || !comm || !comm->halo ||
      !comm->sum || !comm->max || (method != DEMFEM_DSOLVE_SCHUR && method != DEMFEM_DSOLVE_GMRES))
    return demfem_error_set(err, DEMFEM_ERR_ARG,
                            "coupling part: bad sizes (n_owned %d, n_local %d, ndof %d, ntrans %d) or arguments",
                            n_owned, n_local, ndof, ntrans);
  for (int32_t a = 0; a < n_local; ++a)
    if (node_role[a] != DEMFEM_NODE_FREE && node_role[a] != DEMFEM_NODE_PRESCRIBED)
      return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling part: local node %d has role %d", a, node_role[a]);
  if ((rc = demfem_rows_check("coupling part", "N_fit", N_fit, n_local, err)) ||
      (rc = demfem_rows_check("coupling part", "N_ghost", N_ghost, n_local, err)))
    return rc;
  cp = calloc(1, sizeof(*cp));
  if (!cp) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling part: out of memory");
  cp->no = n_owned;
  cp->nl = n_local;
  cp->ndof = ndof;
  cp->ntrans = ntrans;
  cp->method = method;
  cp->n_fit = N_fit ? N_fit->n_rows : 0;
  cp->n_ghost = N_ghost ? N_ghost->n_rows : 0;
  cp->user = *comm;
  cp->compact = (demfem_comm){cp, compact_halo, compact_sum, compact_max, comm->rank, comm->nranks};
  cp->coupled = (demfem_comm){cp, coupled_halo, compact_sum, compact_max, comm->rank, comm->nranks};
  cp->pos = xcalloc((size_t)n_local, sizeof(int32_t));
  cp->pnode = xcalloc((size_t)n_local, sizeof(int32_t));
  cp->cpos = xcalloc((size_t)n_local, sizeof(int32_t));
  cp->cnode = xcalloc((size_t)n_local, sizeof(int32_t));
  cp->full = xcalloc((size_t)n_local * 2 * DEMFEM_DSOLVE_NCOL_MAX, sizeof(double));
  if (!cp->pos || !cp->pnode || !cp->cpos || !cp->cnode || !cp->full) goto nomem;
  for (int pass = 0; pass < 2; ++pass) /* owned prescribed nodes first, then the halo's */
    for (int32_t a = pass ? n_owned : 0; a < (pass ? n_local : n_owned); ++a) {
      cp->pos[a] = node_role[a] == DEMFEM_NODE_PRESCRIBED ? cp->np : -1;
      if (cp->pos[a] >= 0) cp->pnode[cp->np++] = a;
      if (!pass) cp->npo = cp->np;
    }
  cp->b = xcalloc((size_t)cp->npo * ndof, sizeof(double));
  cp->x = xcalloc((size_t)cp->np * ndof, sizeof(double));
  cp->misfit = xcalloc((size_t)cp->n_fit * ndof, sizeof(double));
  if (!cp->b || !cp->x || !cp->misfit || !demfem_rows_split(N_fit, cp->pos, NULL, &cp->A, &cp->C) ||
      !demfem_rows_split(N_ghost, cp->pos, NULL, &cp->gP, &cp->gF))
    goto nomem;
  /* the coupled nodes: prescribed, or free with an entry in a row (owned ones first) */
  for (int32_t a = 0; a < n_local; ++a) cp->cpos[a] = node_role[a] == DEMFEM_NODE_PRESCRIBED;
  for (int32_t e = 0; e < cp->C.ptr[cp->n_fit]; ++e) cp->cpos[cp->C.col[e]] = 1;
  for (int32_t e = 0; e < cp->gF.ptr[cp->n_ghost]; ++e) cp->cpos[cp->gF.col[e]] = 1;
  for (int pass = 0; pass < 2; ++pass)
    for (int32_t a = pass ? n_owned : 0; a < (pass ? n_local : n_owned); ++a) {
      cp->cpos[a] = cp->cpos[a] == 1 ? cp->nc : -1;
      if (cp->cpos[a] >= 0) cp->cnode[cp->nc++] = a;
      if (!pass) cp->nco = cp->nc;
    }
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
    double *v = cp->misfit + (size_t)r * nd;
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
    for (int32_t r = 0; r < cp->n_fit; ++r) { /* |q - C d - A x| */
      double *v = cp->misfit + (size_t)r * nd;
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
  for (int32_t c = 0; c < cp->nco; ++c) {
    const int32_t a = cp->cnode[c];
    for (int k = 0; k < nd; ++k) node_fx[(size_t)a * nd + k] = cp->pos[a] >= 0 ? 0.0 : node_f[(size_t)a * nd + k];
  }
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

/* ------------------------------------------------------------------------ */
/* The effective mass                                                        */

int demfem_coupling_part_mass_is_diagonal(const demfem_coupling_part *cp)
{
  return !cp || !cp->mass_set ? -1 : cp->diagonal;
}
int32_t demfem_coupling_part_num_coupled_held(const demfem_coupling_part *cp) { return cp ? cp->coupled_held : 0; }
int32_t demfem_coupling_part_mass_iterations(const demfem_coupling_part *cp) { return cp ? cp->mass_iter : 0; }

static int class_of(const demfem_coupling_part *cp, int comp) { return comp < cp->ntrans ? 0 : 1; }

static int is_held(const demfem_coupling_part *cp, int32_t a, int comp)
{
  return cp->pos[a] < 0 && cp->held[(size_t)a * cp->ndof + comp];
}

static demfem_code check_masses(const char *name, const double *v, int32_t n, int weight, demfem_error *err)
{
  if (n > 0 && !v) return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling part: %s is NULL", name);
  for (int32_t i = 0; i < n; ++i)
    if (!isfinite(v[i]) || v[i] < 0.0 || (weight && v[i] > 1.0))
      return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling part: %s[%d] = %g is not %s", name, i, v[i],
                              weight ? "in [0, 1]" : "finite and >= 0");
  return DEMFEM_OK;
}

/* (M_ss)_aa of an owned free node: its own weighted mass plus m_g N_a^2 of the ghosts over it */
static double mss_diag(const demfem_coupling_part *cp, int k, int32_t a, const double *ghost_sq)
{
  return cp->md[k][a] + ghost_sq[(size_t)k * cp->nl + a];
}

/* The rows of the owned coupled nodes' unknowns (doc/src/demfem_formulation.rst, section 9,
 * with a_q = m_q^-1 (r_q + A l) eliminated):
 *   [ M_dd     M_dp   C^T A          ] [a_d]   [r_d              ]
 *   [ M_pd     M_pp   G              ] [p  ] = [0                ]
 *   [ A^T C    G      -A^T m_q^-1 A  ] [l  ]   [A^T m_q^-1 r_q   ]
 * M = m_d + (gF, gP)^T m_g (gF, gP).  A held free DOF: its row is the identity and its
 * column is dropped (a_d = 0 is known).  Unknown of node n, slot s: 2 cpos[n] + s. */
static demfem_code group_setup(demfem_coupling_part *cp, mass_group *grp, demfem_error *err)
{
  const int k = grp->cls, c0 = grp->comp[0];
  const double *mq = cp->mq[k], *mg = cp->mg[k], *md = cp->md[k];
  coo_t m = {0, 0, NULL, NULL, NULL};
  demfem_code rc = DEMFEM_OK;
  int ok = 1;
#define U(n, s) (2 * cp->cpos[n] + (s))
#define OWNED(n) (cp->cpos[n] < cp->nco)
#define FREE_UNHELD(n) (cp->pos[n] < 0 && !cp->held[(size_t)(n) * cp->ndof + c0])
  for (int32_t g = 0; g < cp->n_ghost && ok; ++g) {
    if (mg[g] == 0.0) continue;
    for (int p1 = 0; p1 < 2; ++p1) {
      const demfem_rows *M1 = p1 ? &cp->gP : &cp->gF;
      for (int32_t e1 = M1->ptr[g]; e1 < M1->ptr[g + 1] && ok; ++e1) {
        const int32_t n1 = p1 ? cp->pnode[M1->col[e1]] : M1->col[e1];
        if (!OWNED(n1) || (!p1 && !FREE_UNHELD(n1))) continue;
        for (int p2 = 0; p2 < 2; ++p2) {
          const demfem_rows *M2 = p2 ? &cp->gP : &cp->gF;
          for (int32_t e2 = M2->ptr[g]; e2 < M2->ptr[g + 1] && ok; ++e2) {
            const int32_t n2 = p2 ? cp->pnode[M2->col[e2]] : M2->col[e2];
            if (!p2 && !FREE_UNHELD(n2)) continue;
            ok = coo_add(&m, U(n1, 0), U(n2, 0), mg[g] * M1->val[e1] * M2->val[e2]);
          }
        }
      }
    }
  }
  for (int32_t r = 0; r < cp->n_fit && ok; ++r) {
    for (int32_t e = cp->C.ptr[r]; e < cp->C.ptr[r + 1] && ok; ++e) {
      const int32_t f = cp->C.col[e];
      if (!OWNED(f) || !FREE_UNHELD(f)) continue;
      for (int32_t e2 = cp->A.ptr[r]; e2 < cp->A.ptr[r + 1] && ok; ++e2)
        ok = coo_add(&m, U(f, 0), U(cp->pnode[cp->A.col[e2]], 1), cp->C.val[e] * cp->A.val[e2]);
    }
    for (int32_t e = cp->A.ptr[r]; e < cp->A.ptr[r + 1] && ok; ++e) {
      const int32_t j = cp->pnode[cp->A.col[e]];
      const double a = cp->A.val[e];
      if (!OWNED(j)) continue;
      for (int32_t e2 = cp->A.ptr[r]; e2 < cp->A.ptr[r + 1] && ok; ++e2) {
        const int32_t j2 = cp->pnode[cp->A.col[e2]];
        const double aa = a * cp->A.val[e2];
        ok = coo_add(&m, U(j, 0), U(j2, 1), aa) && coo_add(&m, U(j, 1), U(j2, 0), aa) &&
             coo_add(&m, U(j, 1), U(j2, 1), -aa / mq[r]);
      }
      for (int32_t e2 = cp->C.ptr[r]; e2 < cp->C.ptr[r + 1] && ok; ++e2)
        if (FREE_UNHELD(cp->C.col[e2])) ok = coo_add(&m, U(j, 1), U(cp->C.col[e2], 0), a * cp->C.val[e2]);
    }
  }
  for (int32_t c = 0; c < cp->nco && ok; ++c) {
    const int32_t n = cp->cnode[c];
    if (cp->pos[n] >= 0)
      ok = coo_add(&m, U(n, 0), U(n, 0), md[n]);
    else
      ok = coo_add(&m, U(n, 0), U(n, 0), FREE_UNHELD(n) ? md[n] : 1.0) && coo_add(&m, U(n, 1), U(n, 1), 1.0);
  }
#undef U
#undef OWNED
#undef FREE_UNHELD
  rc = ok ? create_solver(cp, cp->nco, cp->nc, 2, &m, &cp->coupled, &grp->K, err)
          : demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling part: out of memory (the mass system)");
  if (rc == DEMFEM_ERR_SINGULAR)
    rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                          "coupling part: consistent M_eff: the saddle-point system of this rank's %d coupled nodes is "
                          "singular",
                          cp->nco);
  free(m.row), free(m.col), free(m.val);
  return rc;
}

/* Row sums of M_eff = B^T M_w B 1, for every component at once: y = B 1, then B^T (M_w y). */
static demfem_code lumped_setup(demfem_coupling_part *cp, const double *ghost_sq, demfem_error *err)
{
  const int nd = cp->ndof;
  double *q = xcalloc((size_t)cp->n_fit * nd, sizeof(double)), *u = xcalloc((size_t)cp->nl * nd, sizeof(double));
  double *g = xcalloc((size_t)cp->n_ghost * nd, sizeof(double)), *fq = xcalloc((size_t)cp->n_fit * nd, sizeof(double));
  double *fg = xcalloc((size_t)cp->n_ghost * nd, sizeof(double)), *fn = xcalloc((size_t)cp->nl * nd, sizeof(double));
  double *fx = xcalloc((size_t)cp->nl * nd, sizeof(double));
  demfem_code rc = DEMFEM_OK;
  cp->lump_q = xcalloc((size_t)cp->n_fit * nd, sizeof(double));
  cp->lump_d = xcalloc((size_t)cp->nco * nd, sizeof(double));
  if (!q || !u || !g || !fq || !fg || !fn || !fx || !cp->lump_q || !cp->lump_d) {
    rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling part: out of memory (lumped mass)");
    goto done;
  }
  for (size_t i = 0; i < (size_t)cp->n_fit * nd; ++i) q[i] = 1.0;
  for (int32_t a = 0; a < cp->nl; ++a)
    for (int c = 0; c < nd; ++c) u[(size_t)a * nd + c] = cp->pos[a] < 0 ? 1.0 : 0.0;
  if ((rc = demfem_coupling_part_apply(cp, q, u, g, err))) goto done;
  for (int c = 0; c < nd; ++c) {
    const int k = class_of(cp, c);
    for (int32_t r = 0; r < cp->n_fit; ++r) fq[(size_t)r * nd + c] = cp->mq[k][r];
    for (int32_t i = 0; i < cp->n_ghost; ++i) fg[(size_t)i * nd + c] = cp->mg[k][i] * g[(size_t)i * nd + c];
    for (int32_t a = 0; a < cp->no; ++a) fn[(size_t)a * nd + c] = cp->md[k][a] * u[(size_t)a * nd + c];
  }
  if ((rc = demfem_coupling_part_pullback(cp, fq, fg, fn, cp->lump_q, fx, err))) goto done;
  for (int c = 0; c < nd; ++c) {
    const int k = class_of(cp, c);
    const char *what = k ? "rotational inertia" : "mass";
    for (int32_t r = 0; r < cp->n_fit; ++r) {
      double *l = &cp->lump_q[(size_t)r * nd + c];
      if (k) *l = fmax(*l, cp->mq[k][r]); /* (no row below the diagonal of M_ss) */
      if (!(*l > 0.0)) {
        rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                              "coupling part: lumped M_eff: the row sum (effective %s) of fit row %d is %g <= 0 (its "
                              "own weighted %s is %g)",
                              what, r, *l, what, cp->mq[k][r]);
        goto done;
      }
    }
    for (int32_t j = 0; j < cp->nco; ++j) {
      const int32_t a = cp->cnode[j];
      double *l = &cp->lump_d[(size_t)j * nd + c];
      *l = fx[(size_t)a * nd + c];
      if (cp->pos[a] >= 0) continue;
      if (k) *l = fmax(*l, mss_diag(cp, k, a, ghost_sq));
      if (!(*l > 0.0)) {
        rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                              "coupling part: lumped M_eff: the row sum (effective %s) of local node %d is %g <= 0 "
                              "(its own weighted %s is %g)",
                              what, a, *l, what, cp->md[k][a]);
        goto done;
      }
    }
  }
done:
  free(q);
  free(u);
  free(g);
  free(fq);
  free(fg);
  free(fn);
  free(fx);
  return rc;
}

demfem_code demfem_coupling_part_set_mass(demfem_coupling_part *cp, demfem_mass_option option,
                                          const double *fit_mass, const double *fit_inertia,
                                          const double *fit_weight, const double *ghost_mass,
                                          const double *ghost_inertia, const double *ghost_weight,
                                          const double *node_mass, const double *node_inertia,
                                          const int *node_held, demfem_error *err)
{
  const int nd = cp->ndof, rot = cp->ndof > cp->ntrans;
  /* [0] a slaved DOF carries mass, [1] a rank failed, then the components' held mismatches */
  double flags[2 + DEMFEM_DSOLVE_NCOL_MAX * DEMFEM_DSOLVE_NCOL_MAX] = {0};
  double counts[2] = {0.0, 0.0}; /* the coupled held DOFs, and the ranks that failed */
  double *ghost_sq = NULL;
  demfem_code rc = DEMFEM_OK;
  /* local checks first; a failure is this rank's, but every rank still joins the reductions
   * below, where all of them learn of it */
  if (option != DEMFEM_MASS_CONSISTENT && option != DEMFEM_MASS_LUMPED)
    rc = demfem_error_set(err, DEMFEM_ERR_ARG, "coupling part: unknown mass option %d", (int)option);
  if (!rc) rc = check_masses("fit_mass", fit_mass, cp->n_fit, 0, err);
  if (!rc && fit_weight) rc = check_masses("fit_weight", fit_weight, cp->n_fit, 1, err);
  if (!rc) rc = check_masses("ghost_mass", ghost_mass, cp->n_ghost, 0, err);
  if (!rc && ghost_weight) rc = check_masses("ghost_weight", ghost_weight, cp->n_ghost, 1, err);
  if (!rc) rc = check_masses("node_mass", node_mass, cp->no, 0, err);
  if (!rc && rot) rc = check_masses("fit_inertia", fit_inertia, cp->n_fit, 0, err);
  if (!rc && rot) rc = check_masses("ghost_inertia", ghost_inertia, cp->n_ghost, 0, err);
  if (!rc && rot) rc = check_masses("node_inertia", node_inertia, cp->no, 0, err);
  mass_free(cp);
  cp->option = option;
  cp->ncls = rot ? 2 : 1;
  cp->held = xcalloc((size_t)cp->nl * nd, 1);
  ghost_sq = xcalloc((size_t)2 * cp->nl, sizeof(double));
  for (int k = 0; k < cp->ncls; ++k) {
    cp->mq[k] = xcalloc((size_t)cp->n_fit, sizeof(double));
    cp->mg[k] = xcalloc((size_t)cp->n_ghost, sizeof(double));
    cp->md[k] = xcalloc((size_t)cp->nl, sizeof(double));
    if (!rc && (!cp->mq[k] || !cp->mg[k] || !cp->md[k]))
      rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling part: out of memory (mass)");
  }
  if (!rc && (!cp->held || !ghost_sq)) rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling part: out of memory (mass)");
  if (!rc) {
    if (node_held)
      for (size_t i = 0; i < (size_t)cp->nl * nd; ++i) cp->held[i] = node_held[i] != 0;
    for (int k = 0; k < cp->ncls; ++k) {
      const double *fm = k ? fit_inertia : fit_mass, *gm = k ? ghost_inertia : ghost_mass;
      const double *nm = k ? node_inertia : node_mass;
      for (int32_t r = 0; r < cp->n_fit; ++r) cp->mq[k][r] = (fit_weight ? fit_weight[r] : 1.0) * fm[r];
      for (int32_t g = 0; g < cp->n_ghost; ++g) cp->mg[k][g] = (ghost_weight ? ghost_weight[g] : 1.0) * gm[g];
      for (int32_t a = 0; a < cp->no; ++a) cp->md[k][a] = nm[a];
      for (int32_t g = 0; g < cp->n_ghost; ++g)
        for (int32_t e = cp->gF.ptr[g]; e < cp->gF.ptr[g + 1]; ++e)
          ghost_sq[(size_t)k * cp->nl + cp->gF.col[e]] += cp->mg[k][g] * cp->gF.val[e] * cp->gF.val[e];
    }
    /* in one reduction: does a slaved DOF carry mass (M_eff not diagonal), and which
     * components of a class differ in their held DOFs */
    for (int k = 0; k < cp->ncls; ++k) {
      for (int32_t j = 0; j < cp->npo; ++j) flags[0] = fmax(flags[0], cp->md[k][cp->pnode[j]] != 0.0);
      for (int32_t g = 0; g < cp->n_ghost; ++g) flags[0] = fmax(flags[0], cp->mg[k][g] != 0.0);
    }
    for (int c1 = 0; c1 < nd; ++c1)
      for (int c2 = 0; c2 < c1; ++c2)
        for (int32_t a = 0; a < cp->no; ++a)
          if (is_held(cp, a, c1) != is_held(cp, a, c2)) flags[2 + c1 * nd + c2] = 1.0;
  }
  flags[1] = rc != DEMFEM_OK;
  if (!cp->user.max(cp->user.ctx, flags, 2 + nd * nd)) goto comm_fail;
  if (flags[1] > 0.0) goto failed;
  cp->diagonal = flags[0] == 0.0;
  /* the owned free nodes' own effective masses, and the coupled held DOFs */
  for (int32_t j = 0; j < cp->nco && !rc; ++j) {
    const int32_t a = cp->cnode[j];
    if (cp->pos[a] >= 0) continue;
    for (int c = 0; c < nd && !rc; ++c) {
      const int k = class_of(cp, c);
      const char *what = k ? "rotational inertia" : "mass";
      if (is_held(cp, a, c)) {
        counts[0] += option == DEMFEM_MASS_CONSISTENT && !cp->diagonal;
        continue;
      }
      if (option == DEMFEM_MASS_CONSISTENT && !(mss_diag(cp, k, a, ghost_sq) > 0.0))
        rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                              "coupling part: consistent M_eff: local node %d has no %s of its own (its weighted %s "
                              "is %g and no ghost with %s depends on it)",
                              a, what, what, cp->md[k][a], what);
    }
  }
  for (int32_t r = 0; r < cp->n_fit && option == DEMFEM_MASS_CONSISTENT && !rc; ++r)
    for (int k = 0; k < cp->ncls && !rc; ++k)
      if (!(cp->mq[k][r] > 0.0))
        rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR, "coupling part: consistent M_eff: fit row %d has no %s of its own (%g)",
                              r, k ? "rotational inertia" : "mass", cp->mq[k][r]);
  counts[1] = rc != DEMFEM_OK;
  if (!cp->user.sum(cp->user.ctx, counts, 2)) goto comm_fail;
  if (counts[1] > 0.0) goto failed;
  cp->coupled_held = (int32_t)counts[0];
  if (option == DEMFEM_MASS_LUMPED) {
    rc = lumped_setup(cp, ghost_sq, err);
  } else if (!cp->diagonal) {
    rc = DEMFEM_OK;
    for (int c = 0; c < nd; ++c) { /* groups: a class's components with the same held DOFs */
      int g = 0;
      while (g < cp->ngroups && !(cp->groups[g].cls == class_of(cp, c) &&
                                  flags[2 + c * nd + cp->groups[g].comp[0]] == 0.0))
        ++g;
      if (g == cp->ngroups) cp->groups[cp->ngroups++] = (mass_group){class_of(cp, c), 0, {0, 0, 0}, NULL};
      cp->groups[g].comp[cp->groups[g].ncomp++] = c;
    }
    cp->kb = xcalloc((size_t)2 * cp->nco * 3, sizeof(double));
    cp->kx = xcalloc((size_t)2 * cp->nc * 3, sizeof(double));
    if (!cp->kb || !cp->kx) goto nomem;
    for (int g = 0; g < cp->ngroups && rc == DEMFEM_OK; ++g) rc = group_setup(cp, &cp->groups[g], err);
  } else {
    rc = DEMFEM_OK;
  }
  free(ghost_sq);
  if (rc != DEMFEM_OK) {
    mass_free(cp);
    return rc;
  }
  cp->mass_set = 1;
  return DEMFEM_OK;
nomem:
  free(ghost_sq);
  mass_free(cp);
  return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling part: out of memory (mass)");
comm_fail:
  free(ghost_sq);
  mass_free(cp);
  return comm_failed(err);
failed: /* (a check failed here or on another rank) */
  free(ghost_sq);
  mass_free(cp);
  return rc ? rc
            : demfem_error_set(err, DEMFEM_ERR_SINGULAR, "coupling part: the masses' checks failed on another rank");
}

demfem_code demfem_coupling_part_mass_solve(demfem_coupling_part *cp, const double *fit_r, const double *node_r,
                                            double *fit_a, double *node_a, demfem_error *err)
{
  const int nd = cp->ndof;
  if (!cp->mass_set) return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling part: mass_solve before set_mass");
  cp->mass_iter = 0;
  if (cp->option == DEMFEM_MASS_LUMPED || cp->diagonal) {
    for (int32_t r = 0; r < cp->n_fit; ++r)
      for (int c = 0; c < nd; ++c) {
        const size_t i = (size_t)r * nd + c;
        fit_a[i] = fit_r[i] / (cp->option == DEMFEM_MASS_LUMPED ? cp->lump_q[i] : cp->mq[class_of(cp, c)][r]);
      }
    for (int32_t j = 0; j < cp->nco; ++j) {
      const int32_t a = cp->cnode[j];
      for (int c = 0; c < nd; ++c) {
        const size_t i = (size_t)a * nd + c;
        const double m = cp->option == DEMFEM_MASS_LUMPED ? cp->lump_d[(size_t)j * nd + c] : cp->md[class_of(cp, c)][a];
        node_a[i] = cp->pos[a] >= 0 || is_held(cp, a, c) ? 0.0 : node_r[i] / m;
      }
    }
    return DEMFEM_OK;
  }
  for (int gi = 0; gi < cp->ngroups; ++gi) {
    const mass_group *grp = &cp->groups[gi];
    const int nc = grp->ncomp;
    const double *mq = cp->mq[grp->cls];
    demfem_code rc;
    memset(cp->kb, 0, sizeof(double) * (size_t)2 * cp->nco * nc);
    for (int32_t j = 0; j < cp->nco; ++j) {
      const int32_t a = cp->cnode[j];
      if (cp->pos[a] >= 0) continue;
      for (int l = 0; l < nc; ++l)
        if (!is_held(cp, a, grp->comp[l])) cp->kb[(size_t)2 * j * nc + l] = node_r[(size_t)a * nd + grp->comp[l]];
    }
    for (int32_t r = 0; r < cp->n_fit; ++r)
      for (int32_t e = cp->A.ptr[r]; e < cp->A.ptr[r + 1]; ++e) {
        const int32_t a = cp->pnode[cp->A.col[e]];
        if (cp->cpos[a] >= cp->nco) continue;
        for (int l = 0; l < nc; ++l)
          cp->kb[(size_t)(2 * cp->cpos[a] + 1) * nc + l] += cp->A.val[e] * fit_r[(size_t)r * nd + grp->comp[l]] / mq[r];
      }
    if ((rc = demfem_dsolve_solve(grp->K, nc, cp->kb, cp->kx, err))) return rc;
    if (demfem_dsolve_iterations(grp->K) > cp->mass_iter) cp->mass_iter = demfem_dsolve_iterations(grp->K);
    for (int32_t r = 0; r < cp->n_fit; ++r)
      for (int l = 0; l < nc; ++l) {
        const size_t i = (size_t)r * nd + grp->comp[l];
        double v = fit_r[i];
        for (int32_t e = cp->A.ptr[r]; e < cp->A.ptr[r + 1]; ++e)
          v += cp->A.val[e] * cp->kx[(size_t)(2 * cp->cpos[cp->pnode[cp->A.col[e]]] + 1) * nc + l];
        fit_a[i] = v / mq[r];
      }
    for (int32_t j = 0; j < cp->nco; ++j) {
      const int32_t a = cp->cnode[j];
      for (int l = 0; l < nc; ++l) {
        const int c = grp->comp[l];
        node_a[(size_t)a * nd + c] = cp->pos[a] >= 0 || is_held(cp, a, c) ? 0.0 : cp->kx[(size_t)2 * j * nc + l];
      }
    }
  }
  return DEMFEM_OK;
}
