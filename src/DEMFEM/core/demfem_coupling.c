/* libdemfem: coupling operators (see demfem_coupling.h and
 * doc/src/libdemfem_coupling.rst).
 *
 * Internally every operator is scalar (one component at a time) on contiguous
 * vectors:
 *   q[n_fit]    fit particles          d[n_f]      free nodes (free positions)
 *   p[n_p]      prescribed nodes       g[n_ghost]  ghosts
 *   x[n_x]      free DOFs, x = (q, d), n_x = n_fit + n_f
 * The free nodes in the support of a fit particle or a ghost come first
 * (free positions 0 .. n_fc - 1): M_eff couples only the first
 * n_xc = n_fit + n_fc DOFs of x, and is diagonal (the nodes' own masses) on
 * the rest, so the mass operators and the PCG run on that prefix only.
 * N_fit is split into A (prescribed columns, indexed by prescribed position)
 * and C (free columns, by free position); N_ghost into gP and gF likewise.
 * With K x = A^T (q - C d) (n_p), the slaved DOFs are
 *   p = G^-1 K x,      g = gF d + gP p.
 * The components of one class (translations, rotations) share their mass, so
 * the mass operators and solves take all of them at once ("columns", at most
 * NCOL_MAX): one pass over the matrices and one multi-column G or KKT solve for
 * all the columns.
 */
#include "demfem_coupling.h"
#include "demfem_rows.h"
#include "demfem_threads.h"

#include <cholmod.h>
#include <klu.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>


typedef struct solver_t {
  cholmod_factor *L;
  cholmod_dense *X, *Y, *E;    /* cholmod_solve2 workspace, one column */
  cholmod_dense *Xn, *Yn, *En; /* ... several columns */
  int32_t n;
} solver_t;

/* One class of components sharing a mass (translations, rotations). */
typedef struct mass_class {
  double *mq; /* [n_fit] weighted masses */
  double *md; /* [n_nodes] */
  double *mg; /* [n_ghost] */
  int diagonal;
  /* consistent: PCG on M_eff, preconditioned by M_ss */
  double *minv; /* [n_x] 1 / own mass of the DOFs outside the ghost-coupled block (0 inside) */
  int32_t nc;   /* free nodes in the support of a ghost with mass: the block of M_ss that is not diagonal */
  int32_t *cpos; /* [n_x] -> index in that block or -1 */
  int32_t *cx;   /* [nc] x-index */
  double *cw;    /* [nc] work */
  solver_t Mss;  /* factor of that block of M_ss */
  /* the preconditioner when prescribed nodes carry mass: the sparse KKT system of M_eff (kkt_setup), LU-factored */
  klu_symbolic *ks;
  klu_numeric *kn;
  int32_t nk; /* its size, n_xc + 2 n_p */
  double *kb; /* [ncol_max][nk] right-hand sides and solutions, column-major */
  int32_t k;    /* active prescribed nodes (reported only) */
  int32_t last_iter; /* iterations (refinement passes + PCG) of the last consistent solve, max over columns */
  /* lumped */
  double *lump; /* [n_x] row sums */
} mass_class;

#define NCOL_MAX 3 /* components in a class: 3 translations or 3 rotations in 3d */
#ifdef __GNUC__
#define ALWAYS_INLINE __attribute__((always_inline))
#else
#define ALWAYS_INLINE
#endif
/* x-space scratch [n_x]: per column b, a and the residual of mass_solve; z, p, M p of PCG */
#define NTX (3 * NCOL_MAX + 3)

struct demfem_coupling {
  int32_t n_nodes, n_fit, n_ghost, n_p, n_f, n_x;
  int32_t n_fc, n_xc; /* free nodes under a fit particle or a ghost; n_xc = n_fit + n_fc */
  int ndof, ntrans;
  int32_t *pnode, *ppos, *fnode, *fpos, *pcount;
  demfem_rows A, C, gP, gF;
  demfem_rows gPt; /* gP transposed: rows = prescribed positions, col = ghost */
  cholmod_common cm;
  int cm_started;
  klu_common kc;
  solver_t G;
  /* scratch */
  int ncol_max; /* the larger class: max(ntrans, ndof - ntrans) */
  double *s_pn; /* [ndof][n_p] column-major, multi-component G solves */
  double *s_nd; /* [ndof] */
  double *t_p, *t_g; /* [ncol_max][n_p], [ncol_max][n_ghost]: op_mass */
  double *t_x[NTX];
  int mass_set;
  demfem_mass_option option;
  int ncls;
  mass_class cls[2];
  int32_t last_iter; /* iterations of the last mass_solve (max over components) */
};

/* ------------------------------------------------------------------------ */

static void *xcalloc(size_t n, size_t size) { return calloc(n ? n : 1, size); }

static void solver_free(cholmod_common *cm, solver_t *s)
{
  if (s->L) cholmod_free_factor(&s->L, cm);
  if (s->X) cholmod_free_dense(&s->X, cm);
  if (s->Y) cholmod_free_dense(&s->Y, cm);
  if (s->E) cholmod_free_dense(&s->E, cm);
  if (s->Xn) cholmod_free_dense(&s->Xn, cm);
  if (s->Yn) cholmod_free_dense(&s->Yn, cm);
  if (s->En) cholmod_free_dense(&s->En, cm);
}

/* Solve L b = b in place (n may be 0). */
static int solver_solve(cholmod_common *cm, solver_t *s, double *b)
{
  cholmod_dense B;
  if (s->n == 0) return 1;
  B.nrow = (size_t)s->n;
  B.ncol = 1;
  B.nzmax = (size_t)s->n;
  B.d = (size_t)s->n;
  B.x = b;
  B.z = NULL;
  B.xtype = CHOLMOD_REAL;
  B.dtype = CHOLMOD_DOUBLE;
  {
    demfem_threads_guard g = demfem_threads_serial_begin();
    int ok = cholmod_solve2(CHOLMOD_A, s->L, &B, NULL, &s->X, NULL, &s->Y, &s->E, cm);
    demfem_threads_serial_end(g);
    if (!ok) return 0;
  }
  memcpy(b, s->X->x, (size_t)s->n * sizeof(double));
  return 1;
}

/* Solve for ncol columns in place, b column-major [ncol][n]. */
static int solver_solve_n(cholmod_common *cm, solver_t *s, double *b, int ncol)
{
  cholmod_dense B;
  if (ncol == 1) return solver_solve(cm, s, b);
  if (s->n == 0 || ncol == 0) return 1;
  B.nrow = (size_t)s->n;
  B.ncol = (size_t)ncol;
  B.nzmax = (size_t)s->n * (size_t)ncol;
  B.d = (size_t)s->n;
  B.x = b;
  B.z = NULL;
  B.xtype = CHOLMOD_REAL;
  B.dtype = CHOLMOD_DOUBLE;
  {
    demfem_threads_guard g = demfem_threads_serial_begin();
    int ok = cholmod_solve2(CHOLMOD_A, s->L, &B, NULL, &s->Xn, NULL, &s->Yn, &s->En, cm);
    demfem_threads_serial_end(g);
    if (!ok) return 0;
  }
  memcpy(b, s->Xn->x, (size_t)s->n * (size_t)ncol * sizeof(double));
  return 1;
}

/* Factor the symmetric (upper) triplet T with simplicial LDL^T and check the
 * pivots: on return *bad = -1 if every pivot D_jj > tol * A_jj (A_jj > 0),
 * else the original index of the first offending column. */
static demfem_code factor_spd(cholmod_common *cm, cholmod_triplet *T, solver_t *s, double tol,
                              int32_t *bad, demfem_error *err)
{
  cholmod_sparse *S = cholmod_triplet_to_sparse(T, T->nnz, cm);
  int32_t n = (int32_t)T->nrow, j;
  double *diag;
  *bad = -1;
  s->n = n;
  if (!S) return demfem_error_set(err, DEMFEM_ERR_INTERNAL, "CHOLMOD: triplet_to_sparse failed (status %d)", cm->status);
  diag = xcalloc((size_t)n, sizeof(double));
  if (!diag) {
    cholmod_free_sparse(&S, cm);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling: out of memory");
  }
  {
    const int *Sp = S->p, *Si = S->i;
    const double *Sx = S->x;
    for (j = 0; j < n; ++j)
      for (int e = Sp[j]; e < Sp[j + 1]; ++e)
        if (Si[e] == j) diag[j] += Sx[e];
  }
  {
    demfem_threads_guard g = demfem_threads_serial_begin();
    s->L = cholmod_analyze(S, cm);
    if (s->L) cholmod_factorize(S, s->L, cm);
    demfem_threads_serial_end(g);
  }
  if (!s->L) {
    free(diag);
    cholmod_free_sparse(&S, cm);
    return demfem_error_set(err, DEMFEM_ERR_INTERNAL, "CHOLMOD: analyze failed (status %d)", cm->status);
  }
  cholmod_free_sparse(&S, cm);
  if (cm->status < CHOLMOD_OK) {
    free(diag);
    return demfem_error_set(err, DEMFEM_ERR_INTERNAL, "CHOLMOD: factorize failed (status %d)", cm->status);
  }
  {
    const int *Perm = s->L->Perm, *Lp = s->L->p;
    const double *Lx = s->L->x;
    int32_t ncol = (int32_t)s->L->n;
    if (cm->status == CHOLMOD_NOT_POSDEF && (int32_t)s->L->minor < ncol) ncol = (int32_t)s->L->minor;
    for (j = 0; j < ncol; ++j) {
      int32_t orig = Perm ? Perm[j] : j;
      double dj = s->L->is_ll ? Lx[Lp[j]] * Lx[Lp[j]] : Lx[Lp[j]];
      if (!(diag[orig] > 0.0) || !(dj > tol * diag[orig])) {
        *bad = orig;
        break;
      }
    }
    if (*bad < 0 && ncol < (int32_t)s->L->n) *bad = Perm ? Perm[ncol] : ncol;
  }
  free(diag);
  return DEMFEM_OK;
}

/* ------------------------------------------------------------------------ */
/* Transposition of split rows.                                              */

static int transpose_csr(const demfem_rows *m, int32_t n_rows, int32_t n_cols, demfem_rows *t)
{
  int32_t nnz = m->ptr[n_rows];
  int32_t *next;
  t->ptr = xcalloc((size_t)n_cols + 1, sizeof(int32_t));
  t->col = xcalloc((size_t)nnz, sizeof(int32_t));
  t->val = xcalloc((size_t)nnz, sizeof(double));
  next = xcalloc((size_t)n_cols + 1, sizeof(int32_t));
  if (!t->ptr || !t->col || !t->val || !next) {
    free(next);
    return 0;
  }
  for (int32_t e = 0; e < nnz; ++e) t->ptr[m->col[e] + 1]++;
  for (int32_t j = 0; j < n_cols; ++j) t->ptr[j + 1] += t->ptr[j];
  memcpy(next, t->ptr, (size_t)n_cols * sizeof(int32_t));
  for (int32_t i = 0; i < n_rows; ++i)
    for (int32_t e = m->ptr[i]; e < m->ptr[i + 1]; ++e) {
      int32_t pos = next[m->col[e]]++;
      t->col[pos] = i;
      t->val[pos] = m->val[e];
    }
  free(next);
  return 1;
}

/* ------------------------------------------------------------------------ */
/* Mass operators, for ncol columns of one class: x[k], out[k] the x-space    */
/* vectors of column k (pointers: a solve drops its converged columns).      */

/* p = G^-1 A^T (q - C d), p column-major [ncol][n_p]. */
ALWAYS_INLINE static inline int op_fit_n(demfem_coupling *c, const int ncol, const double *const *xp, double *p)
{
  const double *x[NCOL_MAX];
  for (int k = 0; k < ncol; ++k) x[k] = xp[k];
  const int32_t nf = c->n_fit, np = c->n_p;
  memset(p, 0, (size_t)ncol * (size_t)np * sizeof(double));
  for (int32_t i = 0; i < nf; ++i) {
    double v[NCOL_MAX];
    for (int k = 0; k < ncol; ++k) v[k] = x[k][i];
    for (int32_t e = c->C.ptr[i]; e < c->C.ptr[i + 1]; ++e) {
      const double cv = c->C.val[e];
      const int32_t a = nf + c->C.col[e];
      for (int k = 0; k < ncol; ++k) v[k] -= cv * x[k][a];
    }
    for (int32_t e = c->A.ptr[i]; e < c->A.ptr[i + 1]; ++e) {
      const double av = c->A.val[e];
      double *pj = p + c->A.col[e];
      for (int k = 0; k < ncol; ++k) pj[(size_t)k * np] += av * v[k];
    }
  }
  return solver_solve_n(&c->cm, &c->G, p, ncol);
}

/* out = M_eff x = B^T M_w B x for one class on the coupled prefix [n_xc] (no
 * aliasing): p = G^-1 K x, g = gF d + gP p; then with the weighted masses
 * z = G^-1 (m_p p + gP^T m_g g) (in p), w = A z,
 * out_q = m_q q + w,  out_d = m_d d + gF^T m_g g - C^T w.
 * Inlined for each column count (op_mass_n), so that the loops over the
 * columns unroll. */
ALWAYS_INLINE static inline int op_mass_ncol(demfem_coupling *c, const mass_class *m, const int ncol,
                                             const double *const *xp, double *const *outp)
{
  const double *x[NCOL_MAX];
  double *out[NCOL_MAX];
  for (int k = 0; k < ncol; ++k) x[k] = xp[k], out[k] = outp[k];
  const int32_t nf = c->n_fit, np = c->n_p, ng = c->n_ghost;
  double *p = c->t_p, *g = c->t_g;
  if (!op_fit_n(c, ncol, x, p)) return 0;
  for (int32_t i = 0; i < ng; ++i) {
    double v[NCOL_MAX];
    for (int k = 0; k < ncol; ++k) v[k] = 0.0;
    for (int32_t e = c->gF.ptr[i]; e < c->gF.ptr[i + 1]; ++e) {
      const double gv = c->gF.val[e];
      const int32_t a = nf + c->gF.col[e];
      for (int k = 0; k < ncol; ++k) v[k] += gv * x[k][a];
    }
    for (int32_t e = c->gP.ptr[i]; e < c->gP.ptr[i + 1]; ++e) {
      const double gv = c->gP.val[e];
      const double *pj = p + c->gP.col[e];
      for (int k = 0; k < ncol; ++k) v[k] += gv * pj[(size_t)k * np];
    }
    for (int k = 0; k < ncol; ++k) g[(size_t)k * ng + i] = m->mg[i] * v[k];
  }
  for (int k = 0; k < ncol; ++k) {
    for (int32_t j = 0; j < np; ++j) p[(size_t)k * np + j] *= m->md[c->pnode[j]];
    for (int32_t a = 0; a < c->n_fc; ++a) out[k][nf + a] = m->md[c->fnode[a]] * x[k][nf + a];
  }
  for (int32_t i = 0; i < ng; ++i) {
    for (int32_t e = c->gP.ptr[i]; e < c->gP.ptr[i + 1]; ++e) {
      const double gv = c->gP.val[e];
      double *pj = p + c->gP.col[e];
      for (int k = 0; k < ncol; ++k) pj[(size_t)k * np] += gv * g[(size_t)k * ng + i];
    }
    for (int32_t e = c->gF.ptr[i]; e < c->gF.ptr[i + 1]; ++e) {
      const double gv = c->gF.val[e];
      const int32_t a = nf + c->gF.col[e];
      for (int k = 0; k < ncol; ++k) out[k][a] += gv * g[(size_t)k * ng + i];
    }
  }
  if (!solver_solve_n(&c->cm, &c->G, p, ncol)) return 0;
  for (int32_t i = 0; i < nf; ++i) {
    double w[NCOL_MAX];
    for (int k = 0; k < ncol; ++k) w[k] = 0.0;
    for (int32_t e = c->A.ptr[i]; e < c->A.ptr[i + 1]; ++e) {
      const double av = c->A.val[e];
      const double *zj = p + c->A.col[e];
      for (int k = 0; k < ncol; ++k) w[k] += av * zj[(size_t)k * np];
    }
    for (int k = 0; k < ncol; ++k) out[k][i] = m->mq[i] * x[k][i] + w[k];
    for (int32_t e = c->C.ptr[i]; e < c->C.ptr[i + 1]; ++e) {
      const double cv = c->C.val[e];
      const int32_t a = nf + c->C.col[e];
      for (int k = 0; k < ncol; ++k) out[k][a] -= cv * w[k];
    }
  }
  return 1;
}

static int op_mass_n(demfem_coupling *c, const mass_class *m, int ncol, const double *const *x,
                     double *const *out)
{
  switch (ncol) {
  case 1: return op_mass_ncol(c, m, 1, x, out);
  case 2: return op_mass_ncol(c, m, 2, x, out);
  default: return op_mass_ncol(c, m, 3, x, out);
  }
}

/* out = M_eff x on the whole x-space [n_x]: op_mass_n, and the own masses of
 * the uncoupled free nodes. */
static int op_mass_all_n(demfem_coupling *c, const mass_class *m, int ncol, const double *const *x,
                         double *const *out)
{
  for (int k = 0; k < ncol; ++k)
    for (int32_t a = c->n_fc; a < c->n_f; ++a) out[k][c->n_fit + a] = m->md[c->fnode[a]] * x[k][c->n_fit + a];
  return op_mass_n(c, m, ncol, x, out);
}

/* ------------------------------------------------------------------------ */

demfem_code demfem_coupling_create(int32_t n_nodes, int ndof, int ntrans, const int *node_role,
                                   const demfem_csr_view *N_fit, const demfem_csr_view *N_ghost,
                                   demfem_coupling **cpl, demfem_error *err)
{
  demfem_coupling *c;
  demfem_code rc;
  cholmod_triplet *T = NULL;
  int32_t *mark = NULL;

  if (!cpl) return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling: cpl is NULL");
  *cpl = NULL;
  if (n_nodes < 0 || ndof < 1 || ntrans < 1 || ntrans > ndof)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling: bad sizes n_nodes = %d, ndof = %d, ntrans = %d", n_nodes,
                            ndof, ntrans);
  if (ntrans > NCOL_MAX || ndof - ntrans > NCOL_MAX)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling: %d translations and %d rotations (at most %d of each)",
                            ntrans, ndof - ntrans, NCOL_MAX);
  if (n_nodes > 0 && !node_role) return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling: node_role is NULL");
  for (int32_t a = 0; a < n_nodes; ++a)
    if (node_role[a] != DEMFEM_NODE_FREE && node_role[a] != DEMFEM_NODE_PRESCRIBED)
      return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling: node %d has role %d (expected %d free or %d prescribed)",
                              a, node_role[a], DEMFEM_NODE_FREE, DEMFEM_NODE_PRESCRIBED);
  if ((rc = demfem_rows_check("coupling", "N_fit", N_fit, n_nodes, err)) != DEMFEM_OK) return rc;
  if ((rc = demfem_rows_check("coupling", "N_ghost", N_ghost, n_nodes, err)) != DEMFEM_OK) return rc;

  c = calloc(1, sizeof *c);
  if (!c) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling: out of memory");
  c->n_nodes = n_nodes;
  c->ndof = ndof;
  c->ntrans = ntrans;
  c->n_fit = N_fit ? N_fit->n_rows : 0;
  c->n_ghost = N_ghost ? N_ghost->n_rows : 0;
  c->ppos = xcalloc((size_t)n_nodes, sizeof(int32_t));
  c->fpos = xcalloc((size_t)n_nodes, sizeof(int32_t));
  c->pnode = xcalloc((size_t)n_nodes, sizeof(int32_t));
  c->fnode = xcalloc((size_t)n_nodes, sizeof(int32_t));
  mark = xcalloc((size_t)n_nodes, sizeof(int32_t));
  if (!c->ppos || !c->fpos || !c->pnode || !c->fnode || !mark) goto oom;
  for (int pass = 0; pass < 2; ++pass) {
    const demfem_csr_view *m = pass ? N_ghost : N_fit;
    for (int32_t e = 0; m && m->n_rows > 0 && e < m->row_ptr[m->n_rows]; ++e)
      if (m->vals[e] != 0.0) mark[m->cols[e]] = 1;
  }
  for (int32_t a = 0; a < n_nodes; ++a) {
    c->ppos[a] = c->fpos[a] = -1;
    if (node_role[a] == DEMFEM_NODE_PRESCRIBED) {
      c->ppos[a] = c->n_p;
      c->pnode[c->n_p++] = a;
    } else if (mark[a]) {
      c->fpos[a] = c->n_f;
      c->fnode[c->n_f++] = a;
    }
  }
  c->n_fc = c->n_f;
  for (int32_t a = 0; a < n_nodes; ++a)
    if (node_role[a] != DEMFEM_NODE_PRESCRIBED && !mark[a]) {
      c->fpos[a] = c->n_f;
      c->fnode[c->n_f++] = a;
    }
  free(mark);
  mark = NULL;
  c->n_x = c->n_fit + c->n_f;
  c->n_xc = c->n_fit + c->n_fc;
  if (!demfem_rows_split(N_fit, c->ppos, c->fpos, &c->A, &c->C) || !demfem_rows_split(N_ghost, c->ppos, c->fpos, &c->gP, &c->gF)) goto oom;
  if (!transpose_csr(&c->gP, c->n_ghost, c->n_p, &c->gPt)) goto oom;

  /* scratch */
  c->ncol_max = ntrans > ndof - ntrans ? ntrans : ndof - ntrans;
  c->s_pn = xcalloc((size_t)c->n_p * (size_t)ndof, sizeof(double));
  c->s_nd = xcalloc((size_t)ndof, sizeof(double));
  c->t_p = xcalloc((size_t)c->n_p * (size_t)c->ncol_max, sizeof(double));
  c->t_g = xcalloc((size_t)c->n_ghost * (size_t)c->ncol_max, sizeof(double));
  if (!c->s_pn || !c->s_nd || !c->t_p || !c->t_g) goto oom;
  for (int s = 0; s < NTX; ++s)
    if (!(c->t_x[s] = xcalloc((size_t)c->n_x, sizeof(double)))) goto oom;

  /* fit particles per prescribed node */
  c->pcount = xcalloc((size_t)c->n_p, sizeof(int32_t));
  mark = xcalloc((size_t)c->n_p, sizeof(int32_t));
  if (!c->pcount || !mark) goto oom;
  for (int32_t j = 0; j < c->n_p; ++j) mark[j] = -1;
  for (int32_t i = 0; i < c->n_fit; ++i)
    for (int32_t e = c->A.ptr[i]; e < c->A.ptr[i + 1]; ++e)
      if (mark[c->A.col[e]] != i) {
        mark[c->A.col[e]] = i;
        c->pcount[c->A.col[e]]++;
      }
  free(mark);
  mark = NULL;

  cholmod_start(&c->cm);
  c->cm_started = 1;
  klu_defaults(&c->kc);
  /* KKT pivots within 0.1 of the column's largest (KLU's default 1e-3 prefers
   * the diagonal): less growth, so one refinement pass of the mass solve, not
   * two, reaches 1e-14 (97 % of the solves on examples/coupled-penetration;
   * 1.0 makes the factors 4x larger) */
  c->kc.tol = 0.1;
  c->cm.print = 0;
  c->cm.error_handler = NULL;
  c->cm.supernodal = CHOLMOD_SIMPLICIAL;
  c->cm.final_ll = 0;

  /* G = A^T A (upper triangle), factored once. */
  if (c->n_p > 0) {
    size_t nz = 0;
    int32_t bad;
    for (int32_t j = 0; j < c->n_p; ++j)
      if (c->pcount[j] == 0) {
        rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                              "coupling: the fit normal matrix G is singular: prescribed node %d is touched by 0 fit "
                              "particles (a prescribed node needs free particles under it for the least-squares fit)",
                              c->pnode[j]);
        goto fail;
      }
    for (int32_t i = 0; i < c->n_fit; ++i) {
      size_t len = (size_t)(c->A.ptr[i + 1] - c->A.ptr[i]);
      nz += len * len;
    }
    T = cholmod_allocate_triplet((size_t)c->n_p, (size_t)c->n_p, nz, 1, CHOLMOD_REAL, &c->cm);
    if (!T) goto oom;
    for (int32_t i = 0; i < c->n_fit; ++i)
      for (int32_t e1 = c->A.ptr[i]; e1 < c->A.ptr[i + 1]; ++e1)
        for (int32_t e2 = c->A.ptr[i]; e2 < c->A.ptr[i + 1]; ++e2) {
          int32_t j1 = c->A.col[e1], j2 = c->A.col[e2];
          if (j1 > j2) continue;
          ((int *)T->i)[T->nnz] = j1;
          ((int *)T->j)[T->nnz] = j2;
          ((double *)T->x)[T->nnz] = c->A.val[e1] * c->A.val[e2];
          T->nnz++;
        }
    rc = factor_spd(&c->cm, T, &c->G, DEMFEM_COUPLING_PIVOT_TOL, &bad, err);
    cholmod_free_triplet(&T, &c->cm);
    if (rc != DEMFEM_OK) goto fail;
    if (bad >= 0) {
      rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                            "coupling: the fit normal matrix G = N_QDhat^T N_QDhat is not positive definite at prescribed "
                            "node %d, touched by %d fit particle%s: too few free particles under it, or placed so "
                            "that the least-squares fit of the nodes is not unique",
                            c->pnode[bad], c->pcount[bad], c->pcount[bad] == 1 ? "" : "s");
      goto fail;
    }
  }
  *cpl = c;
  return DEMFEM_OK;

oom:
  rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling: out of memory");
fail:
  free(mark);
  if (T) cholmod_free_triplet(&T, &c->cm);
  demfem_coupling_destroy(c);
  return rc;
}

static void mass_class_free(demfem_coupling *c, mass_class *m)
{
  free(m->mq);
  free(m->md);
  free(m->mg);
  solver_free(&c->cm, &m->Mss);
  if (m->kn) klu_free_numeric(&m->kn, &c->kc);
  if (m->ks) klu_free_symbolic(&m->ks, &c->kc);
  free(m->kb);
  free(m->minv);
  free(m->cpos);
  free(m->cx);
  free(m->cw);
  free(m->lump);
  memset(m, 0, sizeof *m);
}

void demfem_coupling_destroy(demfem_coupling *c)
{
  if (!c) return;
  for (int k = 0; k < 2; ++k) mass_class_free(c, &c->cls[k]);
  if (c->cm_started) {
    solver_free(&c->cm, &c->G);
    cholmod_finish(&c->cm);
  }
  demfem_rows_free(&c->A);
  demfem_rows_free(&c->C);
  demfem_rows_free(&c->gP);
  demfem_rows_free(&c->gF);
  demfem_rows_free(&c->gPt);
  free(c->pnode);
  free(c->ppos);
  free(c->fnode);
  free(c->fpos);
  free(c->pcount);
  free(c->s_pn);
  free(c->s_nd);
  free(c->t_p);
  free(c->t_g);
  for (int s = 0; s < NTX; ++s) free(c->t_x[s]);
  free(c);
}

int32_t demfem_coupling_num_fit(const demfem_coupling *c) { return c ? c->n_fit : 0; }
int32_t demfem_coupling_num_ghosts(const demfem_coupling *c) { return c ? c->n_ghost : 0; }
int32_t demfem_coupling_num_prescribed(const demfem_coupling *c) { return c ? c->n_p : 0; }
int32_t demfem_coupling_fit_count(const demfem_coupling *c, int32_t node)
{
  if (!c || node < 0 || node >= c->n_nodes || c->ppos[node] < 0) return 0;
  return c->pcount[c->ppos[node]];
}

/* ------------------------------------------------------------------------ */

static demfem_code solve_failed(const demfem_coupling *c, demfem_error *err)
{
  return demfem_error_set(err, DEMFEM_ERR_INTERNAL, "coupling: CHOLMOD solve failed (status %d)", c->cm.status);
}

/* r = Q_i - sum over the free nodes J of N_J(X_i) D_J: fit particle i's misfit before the
 * prescribed nodes' part (row i of C), all nd components */
static void fit_misfit_free_nodes(const demfem_coupling *c, int32_t i, const double *fit_q,
                                  const double *node_u, double *r)
{
  const int nd = c->ndof;
  const double *q = fit_q + (size_t)i * nd;
  for (int k = 0; k < nd; ++k) r[k] = q[k];
  for (int32_t e = c->C.ptr[i]; e < c->C.ptr[i + 1]; ++e) {
    const double *u = node_u + (size_t)c->fnode[c->C.col[e]] * nd, v = c->C.val[e];
    for (int k = 0; k < nd; ++k) r[k] -= v * u[k];
  }
}

demfem_code demfem_coupling_fit(demfem_coupling *c, const double *fit_q, double *node_u,
                                double *residual_max, demfem_error *err)
{
  const int nd = c ? c->ndof : 0;
  if (!c || (!fit_q && c->n_fit) || (!node_u && c->n_nodes))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling_fit: NULL argument");
  const int32_t np = c->n_p;
  double *rhs = c->s_pn, *r = c->s_nd;
  if (np > 0) {
    /* rhs = N_QD^^T (Q - N_QD D), all components, column-major [nd][np] */
    memset(rhs, 0, sizeof(double) * (size_t)np * (size_t)nd);
    for (int32_t i = 0; i < c->n_fit; ++i) {
      fit_misfit_free_nodes(c, i, fit_q, node_u, r);
      for (int32_t e = c->A.ptr[i]; e < c->A.ptr[i + 1]; ++e) {
        double *out = rhs + c->A.col[e], v = c->A.val[e];
        for (int k = 0; k < nd; ++k) out[(size_t)k * np] += v * r[k];
      }
    }
    if (!solver_solve_n(&c->cm, &c->G, rhs, nd)) return solve_failed(c, err);
    for (int32_t j = 0; j < np; ++j)
      for (int k = 0; k < nd; ++k) node_u[(size_t)c->pnode[j] * nd + k] = rhs[(size_t)k * np + j];
  }
  if (residual_max) {
    for (int k = 0; k < nd; ++k) residual_max[k] = 0.0;
    for (int32_t i = 0; i < c->n_fit; ++i) {
      fit_misfit_free_nodes(c, i, fit_q, node_u, r);
      for (int32_t e = c->A.ptr[i]; e < c->A.ptr[i + 1]; ++e) {
        const double *u = node_u + (size_t)c->pnode[c->A.col[e]] * nd, v = c->A.val[e];
        for (int k = 0; k < nd; ++k) r[k] -= v * u[k];
      }
      for (int k = 0; k < nd; ++k)
        if (fabs(r[k]) > residual_max[k]) residual_max[k] = fabs(r[k]);
    }
  }
  return DEMFEM_OK;
}

demfem_code demfem_coupling_ghosts(const demfem_coupling *c, const double *node_u, double *ghost_q,
                                   demfem_error *err)
{
  if (!c) return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling_ghosts: NULL argument");
  if (c->n_ghost == 0) return DEMFEM_OK;
  if (!node_u || !ghost_q) return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling_ghosts: NULL argument");
  for (int32_t i = 0; i < c->n_ghost; ++i) {
    double *out = ghost_q + (size_t)i * c->ndof;
    for (int k = 0; k < c->ndof; ++k) out[k] = 0.0;
    for (int32_t e = c->gF.ptr[i]; e < c->gF.ptr[i + 1]; ++e) {
      const double *u = node_u + (size_t)c->fnode[c->gF.col[e]] * c->ndof;
      for (int k = 0; k < c->ndof; ++k) out[k] += c->gF.val[e] * u[k];
    }
    for (int32_t e = c->gP.ptr[i]; e < c->gP.ptr[i + 1]; ++e) {
      const double *u = node_u + (size_t)c->pnode[c->gP.col[e]] * c->ndof;
      for (int k = 0; k < c->ndof; ++k) out[k] += c->gP.val[e] * u[k];
    }
  }
  return DEMFEM_OK;
}

demfem_code demfem_coupling_apply(demfem_coupling *c, const double *fit_q, double *node_u,
                                  double *ghost_q, demfem_error *err)
{
  demfem_code rc = demfem_coupling_fit(c, fit_q, node_u, NULL, err);
  if (rc != DEMFEM_OK) return rc;
  return demfem_coupling_ghosts(c, node_u, ghost_q, err);
}

demfem_code demfem_coupling_pullback(demfem_coupling *c, const double *fit_f,
                                     const double *ghost_f, const double *node_f, double *fit_fx,
                                     double *node_fx, demfem_error *err)
{
  const int nd = c ? c->ndof : 0;
  if (!c || (c->n_fit && (!fit_f || !fit_fx)) || (c->n_nodes && (!node_f || !node_fx)))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling_pullback: NULL argument");
  const int32_t np = c->n_p;
  double *z = c->s_pn, *w = c->s_nd;
  /* z = f_D^ + N_Q^D^^T f_Q^ (column-major [nd][np]); free rows = f_D + N_Q^D^T f_Q^ */
  for (int32_t j = 0; j < np; ++j)
    for (int k = 0; k < nd; ++k) z[(size_t)k * np + j] = node_f[(size_t)c->pnode[j] * nd + k];
  for (int32_t a = 0; a < c->n_f; ++a)
    for (int k = 0; k < nd; ++k) node_fx[(size_t)c->fnode[a] * nd + k] = node_f[(size_t)c->fnode[a] * nd + k];
  if (ghost_f)
    for (int32_t g = 0; g < c->n_ghost; ++g) {
      const double *f = ghost_f + (size_t)g * nd;
      for (int32_t e = c->gP.ptr[g]; e < c->gP.ptr[g + 1]; ++e) {
        double *out = z + c->gP.col[e], v = c->gP.val[e];
        for (int k = 0; k < nd; ++k) out[(size_t)k * np] += v * f[k];
      }
      for (int32_t e = c->gF.ptr[g]; e < c->gF.ptr[g + 1]; ++e) {
        double *out = node_fx + (size_t)c->fnode[c->gF.col[e]] * nd, v = c->gF.val[e];
        for (int k = 0; k < nd; ++k) out[k] += v * f[k];
      }
    }
  if (np > 0 && !solver_solve_n(&c->cm, &c->G, z, nd)) return solve_failed(c, err);
  /* w = N_QD^ z;  fit = f_Q + w;  free rows -= N_QD^T w */
  for (int32_t i = 0; i < c->n_fit; ++i) {
    for (int k = 0; k < nd; ++k) w[k] = 0.0;
    for (int32_t e = c->A.ptr[i]; e < c->A.ptr[i + 1]; ++e) {
      const double *zz = z + c->A.col[e];
      double v = c->A.val[e];
      for (int k = 0; k < nd; ++k) w[k] += v * zz[(size_t)k * np];
    }
    for (int k = 0; k < nd; ++k) fit_fx[(size_t)i * nd + k] = fit_f[(size_t)i * nd + k] + w[k];
    for (int32_t e = c->C.ptr[i]; e < c->C.ptr[i + 1]; ++e) {
      double *out = node_fx + (size_t)c->fnode[c->C.col[e]] * nd, v = c->C.val[e];
      for (int k = 0; k < nd; ++k) out[k] -= v * w[k];
    }
  }
  for (int32_t j = 0; j < np; ++j)
    for (int k = 0; k < nd; ++k) node_fx[(size_t)c->pnode[j] * nd + k] = 0.0;
  return DEMFEM_OK;
}

/* ------------------------------------------------------------------------ */
/* Effective mass.
 *
 * Write B = S + T G^-1 K, where S x = (q, gF d, d, 0) is the part that does
 * not go through the fit and T p = (0, gP p, 0, p) injects the prescribed
 * values.  Then
 *   M_eff = M_ss + M_st H K + K^T H M_ts + K^T H M_tt H K,   H = G^-1,
 *   M_ss = S^T M_w S = diag(m_q, m_d) + gF^T m_g gF   (sparse SPD),
 *   M_st = S^T M_w T = gF^T m_g gP,   M_tt = T^T M_w T = m_p + gP^T m_g gP.
 * Only the k "active" prescribed nodes (with mass, or under a ghost with
 * mass) have nonzero columns in M_st, M_tt, so M_eff - M_ss has rank <= 2k.
 * M_eff is never formed (G^-1 is dense).  With k > 0 the consistent solve is
 * iterative refinement with the LU factors of the sparse KKT system of M_eff
 * (kkt_setup), an exact inverse up to round-off: a += KKT^-1 r, then the true
 * residual r = b - M_eff a by op_mass_n (B, M_w, B^T: sparse products and two
 * G solves), on the coupled prefix of x, for all the columns of a class at
 * once; one pass, sometimes two.  Should refinement stall (factors too
 * inaccurate), the column goes on by conjugate gradients preconditioned by the
 * same factors.  With k = 0, M_eff = M_ss: PCG preconditioned by M_ss itself
 * (diagonal, plus the CHOLMOD-factored block of free nodes under ghosts with
 * mass), one iteration.                                                      */

static double own_mass(const demfem_coupling *c, const mass_class *m, int32_t i)
{
  return i < c->n_fit ? m->mq[i] : m->md[c->fnode[i - c->n_fit]];
}

static void name_dof(const demfem_coupling *c, int32_t i, char *buf, size_t size)
{
  if (i < c->n_fit)
    snprintf(buf, size, "fit particle %d (row %d of N_fit)", i, i);
  else
    snprintf(buf, size, "free node %d", c->fnode[i - c->n_fit]);
}

/* m->kb[k] = M_eff^-1 r[k] on the coupled prefix, for ncol columns, by the
 * LU factors of the KKT system (kkt_setup): exact up to round-off */
static int kkt_solve_n(demfem_coupling *c, mass_class *m, int ncol, const double *const *r)
{
  for (int k = 0; k < ncol; ++k) {
    double *kb = m->kb + (size_t)k * m->nk;
    memcpy(kb, r[k], (size_t)c->n_xc * sizeof(double));
    memset(kb + c->n_xc, 0, (size_t)(m->nk - c->n_xc) * sizeof(double));
  }
  return klu_solve(m->ks, m->kn, m->nk, ncol, m->kb, &c->kc);
}

/* v = P^-1 v in place on the coupled prefix [n_xc], P the PCG preconditioner:
 * M_eff itself by the KKT factors if there are any, else M_ss (diagonal
 * outside the ghost-coupled block, CHOLMOD inside) */
static int precondition(demfem_coupling *c, mass_class *m, double *v)
{
  if (m->kn) {
    if (!kkt_solve_n(c, m, 1, (const double *const *)&v)) return 0;
    memcpy(v, m->kb, (size_t)c->n_xc * sizeof(double));
    return 1;
  }
  for (int32_t j = 0; j < m->nc; ++j) m->cw[j] = v[m->cx[j]];
  for (int32_t i = 0; i < c->n_xc; ++i) v[i] *= m->minv[i];
  if (m->nc == 0) return 1;
  if (!solver_solve(&c->cm, &m->Mss, m->cw)) return 0;
  for (int32_t j = 0; j < m->nc; ++j) v[m->cx[j]] = m->cw[j];
  return 1;
}

/* Stopping rule of the consistent solve, on the true residual |b - M a|_max:
 * at most PCG_TOL |b|_max; or, since op_mass_n itself (its G solves) is exact
 * only to round-off and on a large or ill-conditioned system the true residual
 * can stall above PCG_TOL, the round-off floor: a pass (refinement, or a PCG
 * restart) that no longer halves it, below PCG_FLOOR |b|_max.  Fixed operation
 * order: bitwise reproducible.  (unittest/core/test_coupling_floor.c compiles
 * this file with an unreachable PCG_TOL to test the floor.) */
#ifndef PCG_TOL
#define PCG_TOL 1e-14
#endif
#define PCG_FLOOR 1e-12
#define PCG_MAXIT 1000
#define PCG_RESTARTS 4
/* refinement passes before PCG takes over (unittest/core/test_coupling_pcg.c
 * compiles this file with 0, to test PCG with the KKT preconditioner) */
#ifndef REFINE_PASSES
#define REFINE_PASSES 4
#endif

static double max_abs(const double *u, int32_t n)
{
  double s = 0.0;
  for (int32_t i = 0; i < n; ++i) s = fabs(u[i]) > s ? fabs(u[i]) : s;
  return s;
}

static double dot_x(const double *u, const double *v, int32_t n)
{
  double s = 0.0;
  for (int32_t i = 0; i < n; ++i) s += u[i] * v[i];
  return s;
}

/* u *= 2^e, exact: a multiplication when 2^e is a normal double, else ldexp */
static void scale_pow2(double *u, int32_t n, int e)
{
  if (e > -1022 && e < 1024) {
    const double s = ldexp(1.0, e);
    for (int32_t i = 0; i < n; ++i) u[i] *= s;
  } else {
    for (int32_t i = 0; i < n; ++i) u[i] = ldexp(u[i], e);
  }
}

/* One column of a = M_eff^-1 b by preconditioned conjugate gradients on the
 * coupled prefix, from the iterate x with its true residual r = b - M x (norm
 * rnorm, the previous pass's prev_true); z, p, q work.  Stops when the
 * recursive residual is at most stop, then checks the true residual and, if
 * it is above, restarts from the current iterate on it (at most PCG_RESTARTS
 * times); the floor rule above.  Adds its iterations to *iters. */
static demfem_code pcg(demfem_coupling *c, mass_class *m, const char *what, int comp, const double *b,
                       double *x, double *r, double *z, double *p, double *q, double bnorm, double stop,
                       double rnorm, double prev_true, int32_t *iters, demfem_error *err)
{
  const int32_t n = c->n_xc;
  int32_t it = 0;
  for (int pass = 0; pass <= PCG_RESTARTS; ++pass) {
    double rz;
    if (pass > 0) { /* true residual r = b - M x */
      if (!op_mass_n(c, m, 1, (const double *const *)&x, &q)) return solve_failed(c, err);
      for (int32_t i = 0; i < n; ++i) r[i] = b[i] - q[i];
      rnorm = max_abs(r, n);
    }
    if (rnorm <= stop || (rnorm > 0.5 * prev_true && rnorm <= PCG_FLOOR * bnorm)) {
      *iters += it;
      return DEMFEM_OK;
    }
    prev_true = rnorm;
    if (pass == PCG_RESTARTS) break;
    memcpy(z, r, (size_t)n * sizeof(double));
    if (!precondition(c, m, z)) return solve_failed(c, err);
    memcpy(p, z, (size_t)n * sizeof(double));
    rz = dot_x(r, z, n);
    while (rnorm > stop && it < PCG_MAXIT) {
      double pq, alpha, rz1;
      if (!op_mass_n(c, m, 1, (const double *const *)&p, &q)) return solve_failed(c, err);
      pq = dot_x(p, q, n);
      if (!(pq > 0.0) || !(rz > 0.0))
        return demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                                "coupling: consistent M_eff (%s, component %d) is not positive definite: conjugate "
                                "gradients found p.M p = %g, r.M_ss^-1 r = %g at iteration %d",
                                what, comp, pq, rz, it);
      alpha = rz / pq;
      for (int32_t i = 0; i < n; ++i) {
        x[i] += alpha * p[i];
        r[i] -= alpha * q[i];
      }
      ++it;
      rnorm = max_abs(r, n);
      if (rnorm <= stop) break;
      memcpy(z, r, (size_t)n * sizeof(double));
      if (!precondition(c, m, z)) return solve_failed(c, err);
      rz1 = dot_x(r, z, n);
      for (int32_t i = 0; i < n; ++i) p[i] = z[i] + (rz1 / rz) * p[i];
      rz = rz1;
    }
    if (it >= PCG_MAXIT) break;
  }
  return demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                          "coupling: consistent M_eff (%s, component %d): conjugate gradients did not converge in %d "
                          "iterations (relative residual %.2e, target %.0e): M_eff is near singular, check the masses "
                          "and weights, or use mass lumped",
                          what, comp, it, rnorm / bnorm, PCG_TOL);
}

/* x[k] = M_eff^-1 b[k] (consistent) for the ncol columns of one class, the
 * first being component comp0; b[k] is scaled in place, x-space [n_x]. */
static demfem_code solve_consistent(demfem_coupling *c, mass_class *m, const char *what, int comp0, int ncol,
                                    double *const *b, double *const *x, double *const *r, demfem_error *err)
{
  const int32_t n = c->n_x, nxc = c->n_xc;
  double *z = c->t_x[3 * NCOL_MAX], *p = c->t_x[3 * NCOL_MAX + 1], *q = c->t_x[3 * NCOL_MAX + 2];
  double bnorm[NCOL_MAX], rnorm[NCOL_MAX], prev[NCOL_MAX];
  int bexp[NCOL_MAX], ref[NCOL_MAX], nr = 0, cg[NCOL_MAX], ncg = 0; /* columns refined, and by PCG */
  int32_t iters[NCOL_MAX];
  m->last_iter = 0;
  for (int k = 0; k < ncol; ++k) {
    bnorm[k] = max_abs(b[k], n);
    iters[k] = 0;
    for (int32_t i = 0; i < n; ++i) x[k][i] = 0.0;
    if (bnorm[k] == 0.0) continue;
    if (m->diagonal) { /* M_eff = M_ss = diag(own masses): a division, no iteration */
      for (int32_t i = 0; i < n; ++i) x[k][i] = b[k][i] * m->minv[i];
      continue;
    }
    /* M_eff is diagonal beyond the coupled prefix */
    for (int32_t i = nxc; i < n; ++i) x[k][i] = b[k][i] * m->minv[i];
    /* scale b by a power of two (exact) to |b|_max in [0.5, 1): tiny right-hand
     * sides (a wave front's precursor) would otherwise underflow in the products;
     * the tolerance is relative to the whole b */
    frexp(bnorm[k], &bexp[k]);
    scale_pow2(b[k], nxc, -bexp[k]);
    bnorm[k] = ldexp(bnorm[k], -bexp[k]);
    rnorm[k] = max_abs(b[k], nxc);
    prev[k] = INFINITY;
    memcpy(r[k], b[k], (size_t)nxc * sizeof(double));
    if (m->kn)
      ref[nr++] = k;
    else
      cg[ncg++] = k;
  }
  for (int pass = 0; nr > 0; ++pass) {
    const double *rr[NCOL_MAX];
    double *xx[NCOL_MAX], *qq[NCOL_MAX];
    int keep = 0;
    if (pass == REFINE_PASSES) { /* not converged by refinement: PCG from here */
      for (int j = 0; j < nr; ++j) cg[ncg++] = ref[j];
      break;
    }
    for (int j = 0; j < nr; ++j) rr[j] = r[ref[j]], xx[j] = x[ref[j]], qq[j] = r[ref[j]];
    if (!kkt_solve_n(c, m, nr, rr)) return solve_failed(c, err);
    for (int j = 0; j < nr; ++j)
      for (int32_t i = 0; i < nxc; ++i) xx[j][i] += m->kb[(size_t)j * m->nk + i];
    if (!op_mass_n(c, m, nr, (const double *const *)xx, qq)) return solve_failed(c, err);
    for (int j = 0; j < nr; ++j) {
      const int k = ref[j];
      double *rk = r[k];
      for (int32_t i = 0; i < nxc; ++i) rk[i] = b[k][i] - rk[i];
      prev[k] = rnorm[k];
      rnorm[k] = max_abs(rk, nxc);
      ++iters[k];
      if (rnorm[k] <= PCG_TOL * bnorm[k] || (rnorm[k] > 0.5 * prev[k] && rnorm[k] <= PCG_FLOOR * bnorm[k]))
        continue; /* converged, or on the round-off floor */
      if (rnorm[k] > 0.5 * prev[k])
        cg[ncg++] = k; /* refinement stalls (inaccurate factors): PCG from here */
      else
        ref[keep++] = k;
    }
    nr = keep;
  }
  for (int j = 0; j < ncg; ++j) {
    const int k = cg[j];
    demfem_code rc = pcg(c, m, what, comp0 + k, b[k], x[k], r[k], z, p, q, bnorm[k], PCG_TOL * bnorm[k], rnorm[k],
                         prev[k], &iters[k], err);
    if (rc != DEMFEM_OK) return rc;
  }
  for (int k = 0; k < ncol; ++k) {
    if (iters[k] > m->last_iter) m->last_iter = iters[k];
    if (bnorm[k] > 0.0 && !m->diagonal) scale_pow2(x[k], nxc, bexp[k]);
  }
  return DEMFEM_OK;
}

/* The KKT system of M_eff a = r (doc/src/demfem_formulation.rst, section 9):
 * with p = G^-1 K a the prescribed values and l a multiplier,
 *   [ M_ss  M_st  -K^T ] [a]   [r]
 *   [ M_ts  M_tt   G   ] [p] = [0]
 *   [ -K     G     0   ] [l]   [0]
 * is sparse (no G^-1), and eliminating p and l gives M_eff a = r.  It is
 * indefinite, so it is LU-factored (KLU, partial pivoting), once.  Unknowns:
 * a = the coupled prefix [n_xc], then p [n_p], then l [n_p]. */
static void kkt_add(cholmod_triplet *T, int32_t i, int32_t j, double v)
{
  if (v == 0.0) return;
  ((int *)T->i)[T->nnz] = i;
  ((int *)T->j)[T->nnz] = j;
  ((double *)T->x)[T->nnz++] = v;
}

static demfem_code kkt_setup(demfem_coupling *c, mass_class *m, demfem_error *err)
{
  const int32_t nf = c->n_fit, na = c->n_xc, np = c->n_p, ip = na, il = na + np;
  size_t nz = (size_t)na + (size_t)np;
  cholmod_triplet *T;
  cholmod_sparse *S;
  m->nk = na + 2 * np;
  for (int32_t g = 0; g < c->n_ghost; ++g) {
    size_t len = (size_t)(c->gF.ptr[g + 1] - c->gF.ptr[g]) + (size_t)(c->gP.ptr[g + 1] - c->gP.ptr[g]);
    nz += len * len;
  }
  for (int32_t i = 0; i < nf; ++i) {
    size_t la = (size_t)(c->A.ptr[i + 1] - c->A.ptr[i]), lc = (size_t)(c->C.ptr[i + 1] - c->C.ptr[i]);
    nz += 2 * la * (1 + lc) + 2 * la * la;
  }
  T = cholmod_allocate_triplet((size_t)m->nk, (size_t)m->nk, nz, 0, CHOLMOD_REAL, &c->cm);
  m->kb = xcalloc((size_t)m->nk * (size_t)c->ncol_max, sizeof(double));
  if (!T || !m->kb) {
    if (T) cholmod_free_triplet(&T, &c->cm);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling: out of memory (KKT system)");
  }
  /* M_ss, M_st, M_ts, M_tt: own masses, and m_g (gF, gP)^T (gF, gP) of each ghost */
  for (int32_t i = 0; i < na; ++i) kkt_add(T, i, i, own_mass(c, m, i));
  for (int32_t j = 0; j < np; ++j) kkt_add(T, ip + j, ip + j, m->md[c->pnode[j]]);
  for (int32_t g = 0; g < c->n_ghost; ++g) {
    if (m->mg[g] == 0.0) continue;
    for (int pass1 = 0; pass1 < 2; ++pass1) {
      const demfem_rows *M1 = pass1 ? &c->gP : &c->gF;
      for (int32_t e1 = M1->ptr[g]; e1 < M1->ptr[g + 1]; ++e1)
        for (int pass2 = 0; pass2 < 2; ++pass2) {
          const demfem_rows *M2 = pass2 ? &c->gP : &c->gF;
          for (int32_t e2 = M2->ptr[g]; e2 < M2->ptr[g + 1]; ++e2)
            kkt_add(T, (pass1 ? ip : nf) + M1->col[e1], (pass2 ? ip : nf) + M2->col[e2],
                    m->mg[g] * M1->val[e1] * M2->val[e2]);
        }
    }
  }
  /* K = A^T (I, -C) in the rows of l (and -K^T in its columns), G = A^T A */
  for (int32_t i = 0; i < nf; ++i)
    for (int32_t e = c->A.ptr[i]; e < c->A.ptr[i + 1]; ++e) {
      const int32_t j = il + c->A.col[e];
      const double v = c->A.val[e];
      kkt_add(T, j, i, -v);
      kkt_add(T, i, j, -v);
      for (int32_t e2 = c->C.ptr[i]; e2 < c->C.ptr[i + 1]; ++e2) {
        kkt_add(T, j, nf + c->C.col[e2], v * c->C.val[e2]);
        kkt_add(T, nf + c->C.col[e2], j, v * c->C.val[e2]);
      }
      for (int32_t e2 = c->A.ptr[i]; e2 < c->A.ptr[i + 1]; ++e2) {
        kkt_add(T, j, ip + c->A.col[e2], v * c->A.val[e2]);
        kkt_add(T, ip + c->A.col[e2], j, v * c->A.val[e2]);
      }
    }
  S = cholmod_triplet_to_sparse(T, T->nnz, &c->cm);
  cholmod_free_triplet(&T, &c->cm);
  if (!S) return demfem_error_set(err, DEMFEM_ERR_INTERNAL, "CHOLMOD: triplet_to_sparse failed (status %d)", c->cm.status);
  m->ks = klu_analyze((int)m->nk, S->p, S->i, &c->kc);
  if (m->ks) m->kn = klu_factor(S->p, S->i, S->x, m->ks, &c->kc);
  cholmod_free_sparse(&S, &c->cm);
  if (!m->kn) /* singular or out of memory: PCG keeps the M_ss preconditioner */
    if (m->ks) klu_free_symbolic(&m->ks, &c->kc);
  return DEMFEM_OK;
}

static demfem_code class_setup(demfem_coupling *c, mass_class *m, int rotations, demfem_error *err)
{
  const char *what = rotations ? "rotational inertia" : "mass";
  char dof[96];
  int massive_ghost_free = 0;
  m->k = 0;
  for (int32_t j = 0; j < c->n_p; ++j) {
    int active = m->md[c->pnode[j]] != 0.0;
    for (int32_t e = c->gPt.ptr[j]; e < c->gPt.ptr[j + 1] && !active; ++e) active = m->mg[c->gPt.col[e]] != 0.0;
    m->k += active;
  }
  for (int32_t g = 0; g < c->n_ghost && !massive_ghost_free; ++g)
    massive_ghost_free = m->mg[g] != 0.0 && c->gF.ptr[g + 1] > c->gF.ptr[g];
  m->diagonal = m->k == 0 && !massive_ghost_free;

  if (c->option == DEMFEM_MASS_LUMPED) {
    m->lump = xcalloc((size_t)c->n_x, sizeof(double));
    if (!m->lump) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling: out of memory");
    for (int32_t i = 0; i < c->n_x; ++i) c->t_x[0][i] = 1.0;
    if (!op_mass_all_n(c, m, 1, (const double *const *)c->t_x, &m->lump)) return solve_failed(c, err);
    if (rotations) { /* no row below the diagonal of M_ss (section 9) */
      double *dss = c->t_x[1];
      for (int32_t i = 0; i < c->n_x; ++i) dss[i] = own_mass(c, m, i);
      for (int32_t g = 0; g < c->n_ghost; ++g)
        for (int32_t e = c->gF.ptr[g]; e < c->gF.ptr[g + 1]; ++e)
          dss[c->n_fit + c->gF.col[e]] += m->mg[g] * c->gF.val[e] * c->gF.val[e];
      for (int32_t i = 0; i < c->n_x; ++i) m->lump[i] = fmax(m->lump[i], dss[i]);
    }
    for (int32_t i = 0; i < c->n_x; ++i)
      if (!(m->lump[i] > 0.0)) {
        name_dof(c, i, dof, sizeof dof);
        return demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                                "coupling: lumped M_eff: the row sum (effective %s) of %s is %g <= 0 (its own weighted "
                                "%s is %g); use mass consistent or change the weights",
                                what, dof, m->lump[i], what, own_mass(c, m, i));
      }
    return DEMFEM_OK;
  }

  /* M_ss = diag(own masses) + gF^T m_g gF: diagonal outside the block of free
   * nodes under ghosts with mass, which is factored by CHOLMOD */
  m->minv = xcalloc((size_t)c->n_x, sizeof(double));
  m->cpos = xcalloc((size_t)c->n_x, sizeof(int32_t));
  m->cx = xcalloc((size_t)c->n_x, sizeof(int32_t));
  if (!m->minv || !m->cpos || !m->cx) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling: out of memory");
  for (int32_t i = 0; i < c->n_x; ++i) m->cpos[i] = -1;
  m->nc = 0;
  for (int32_t g = 0; g < c->n_ghost; ++g)
    if (m->mg[g] != 0.0)
      for (int32_t e = c->gF.ptr[g]; e < c->gF.ptr[g + 1]; ++e) {
        int32_t i = c->n_fit + c->gF.col[e];
        if (m->cpos[i] < 0) {
          m->cpos[i] = m->nc;
          m->cx[m->nc++] = i;
        }
      }
  for (int32_t i = 0; i < c->n_x; ++i) {
    if (m->cpos[i] >= 0) continue;
    if (!(own_mass(c, m, i) > 0.0)) {
      name_dof(c, i, dof, sizeof dof);
      if (m->diagonal)
        return demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                                "coupling: M_eff is singular: %s has zero effective %s (its own weighted %s is %g and "
                                "no slaved DOF with mass depends on it)",
                                dof, what, what, own_mass(c, m, i));
      return demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                              "coupling: consistent M_eff: %s has no %s of its own (its weighted %s is %g and no ghost "
                              "with %s depends on it); a free DOF whose only inertia comes through the prescribed "
                              "nodes is not supported: check the weights and the FE density/microinertia",
                              dof, what, what, own_mass(c, m, i), what);
    }
    m->minv[i] = 1.0 / own_mass(c, m, i);
  }
  if (m->nc > 0) {
    size_t nz = (size_t)m->nc;
    int32_t bad;
    demfem_code rc;
    cholmod_triplet *T;
    m->cw = xcalloc((size_t)m->nc, sizeof(double));
    if (!m->cw) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling: out of memory");
    for (int32_t g = 0; g < c->n_ghost; ++g)
      if (m->mg[g] != 0.0) {
        size_t len = (size_t)(c->gF.ptr[g + 1] - c->gF.ptr[g]);
        nz += len * len;
      }
    T = cholmod_allocate_triplet((size_t)m->nc, (size_t)m->nc, nz, 1, CHOLMOD_REAL, &c->cm);
    if (!T) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling: out of memory (CHOLMOD)");
    for (int32_t j = 0; j < m->nc; ++j) {
      ((int *)T->i)[T->nnz] = j;
      ((int *)T->j)[T->nnz] = j;
      ((double *)T->x)[T->nnz++] = own_mass(c, m, m->cx[j]);
    }
    for (int32_t g = 0; g < c->n_ghost; ++g) {
      if (m->mg[g] == 0.0) continue;
      for (int32_t e1 = c->gF.ptr[g]; e1 < c->gF.ptr[g + 1]; ++e1)
        for (int32_t e2 = c->gF.ptr[g]; e2 < c->gF.ptr[g + 1]; ++e2) {
          int32_t j1 = m->cpos[c->n_fit + c->gF.col[e1]], j2 = m->cpos[c->n_fit + c->gF.col[e2]];
          if (j1 > j2) continue;
          ((int *)T->i)[T->nnz] = j1;
          ((int *)T->j)[T->nnz] = j2;
          ((double *)T->x)[T->nnz++] = m->mg[g] * c->gF.val[e1] * c->gF.val[e2];
        }
    }
    rc = factor_spd(&c->cm, T, &m->Mss, DEMFEM_COUPLING_PIVOT_TOL, &bad, err);
    cholmod_free_triplet(&T, &c->cm);
    if (rc != DEMFEM_OK) return rc;
    if (bad >= 0) {
      name_dof(c, m->cx[bad], dof, sizeof dof);
      return demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                              "coupling: consistent M_eff: the ghost-coupled block of M_ss is not positive definite at "
                              "%s (own weighted %s %g)",
                              dof, what, own_mass(c, m, m->cx[bad]));
    }
  }
  return m->k > 0 ? kkt_setup(c, m, err) : DEMFEM_OK;
}

static demfem_code check_array(const char *name, const double *v, int32_t n, int weight,
                               demfem_error *err)
{
  if (n > 0 && !v) return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling_set_mass: %s is NULL", name);
  for (int32_t i = 0; i < n; ++i) {
    if (!isfinite(v[i]) || v[i] < 0.0 || (weight && v[i] > 1.0))
      return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling_set_mass: %s[%d] = %g is not %s", name, i, v[i],
                              weight ? "in [0, 1]" : "finite and >= 0");
  }
  return DEMFEM_OK;
}

demfem_code demfem_coupling_set_mass(demfem_coupling *c, demfem_mass_option option,
                                     const double *fit_mass, const double *fit_inertia,
                                     const double *fit_weight, const double *ghost_mass,
                                     const double *ghost_inertia, const double *ghost_weight,
                                     const double *node_mass, const double *node_inertia,
                                     demfem_error *err)
{
  demfem_code rc;
  int rot;
  if (!c) return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling_set_mass: NULL object");
  if (option != DEMFEM_MASS_CONSISTENT && option != DEMFEM_MASS_LUMPED)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling_set_mass: unknown mass option %d", (int)option);
  rot = c->ndof > c->ntrans;
  if ((rc = check_array("fit_mass", fit_mass, c->n_fit, 0, err)) != DEMFEM_OK) return rc;
  if (fit_weight && (rc = check_array("fit_weight", fit_weight, c->n_fit, 1, err)) != DEMFEM_OK) return rc;
  if ((rc = check_array("ghost_mass", ghost_mass, c->n_ghost, 0, err)) != DEMFEM_OK) return rc;
  if (ghost_weight && (rc = check_array("ghost_weight", ghost_weight, c->n_ghost, 1, err)) != DEMFEM_OK) return rc;
  if ((rc = check_array("node_mass", node_mass, c->n_nodes, 0, err)) != DEMFEM_OK) return rc;
  if (rot) {
    if ((rc = check_array("fit_inertia", fit_inertia, c->n_fit, 0, err)) != DEMFEM_OK) return rc;
    if ((rc = check_array("ghost_inertia", ghost_inertia, c->n_ghost, 0, err)) != DEMFEM_OK) return rc;
    if ((rc = check_array("node_inertia", node_inertia, c->n_nodes, 0, err)) != DEMFEM_OK) return rc;
  }
  for (int k = 0; k < 2; ++k) mass_class_free(c, &c->cls[k]);
  c->mass_set = 0;
  c->option = option;
  c->ncls = rot ? 2 : 1;
  for (int k = 0; k < c->ncls; ++k) {
    mass_class *m = &c->cls[k];
    const double *fm = k ? fit_inertia : fit_mass, *gm = k ? ghost_inertia : ghost_mass;
    const double *nm = k ? node_inertia : node_mass;
    m->mq = xcalloc((size_t)c->n_fit, sizeof(double));
    m->md = xcalloc((size_t)c->n_nodes, sizeof(double));
    m->mg = xcalloc((size_t)c->n_ghost, sizeof(double));
    if (!m->mq || !m->md || !m->mg) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "coupling: out of memory");
    for (int32_t i = 0; i < c->n_fit; ++i) m->mq[i] = (fit_weight ? fit_weight[i] : 1.0) * fm[i];
    for (int32_t i = 0; i < c->n_ghost; ++i) m->mg[i] = (ghost_weight ? ghost_weight[i] : 1.0) * gm[i];
    for (int32_t a = 0; a < c->n_nodes; ++a) m->md[a] = nm[a];
    rc = class_setup(c, m, k, err);
    if (rc != DEMFEM_OK) {
      for (int l = 0; l < 2; ++l) mass_class_free(c, &c->cls[l]);
      return rc;
    }
  }
  c->mass_set = 1;
  return DEMFEM_OK;
}

int demfem_coupling_mass_is_diagonal(const demfem_coupling *c)
{
  if (!c || !c->mass_set) return -1;
  for (int k = 0; k < c->ncls; ++k)
    if (!c->cls[k].diagonal) return 0;
  return 1;
}

int demfem_coupling_mass_solve_is_diagonal(const demfem_coupling *c)
{
  if (!c || !c->mass_set) return -1;
  return c->option == DEMFEM_MASS_LUMPED ? 1 : demfem_coupling_mass_is_diagonal(c);
}

int32_t demfem_coupling_mass_iterations(const demfem_coupling *c) { return c ? c->last_iter : 0; }

int32_t demfem_coupling_num_active_prescribed(const demfem_coupling *c)
{
  int32_t k = 0;
  if (!c || !c->mass_set) return 0;
  for (int l = 0; l < c->ncls; ++l)
    if (c->cls[l].k > k) k = c->cls[l].k;
  return k;
}

/* The columns of class l: components k0 .. k0 + *ncol - 1. */
static int class_columns(const demfem_coupling *c, int l, int *ncol)
{
  *ncol = l ? c->ndof - c->ntrans : c->ntrans;
  return l ? c->ntrans : 0;
}

static void gather_x(const demfem_coupling *c, const double *fit, const double *node, int k0, int ncol,
                     double *const *x)
{
  const int nd = c->ndof;
  for (int k = 0; k < ncol; ++k) {
    for (int32_t i = 0; i < c->n_fit; ++i) x[k][i] = fit[(size_t)i * nd + k0 + k];
    for (int32_t a = 0; a < c->n_f; ++a) x[k][c->n_fit + a] = node[(size_t)c->fnode[a] * nd + k0 + k];
  }
}

static void scatter_x(const demfem_coupling *c, double *const *x, int k0, int ncol, double *fit, double *node)
{
  const int nd = c->ndof;
  for (int k = 0; k < ncol; ++k) {
    for (int32_t i = 0; i < c->n_fit; ++i) fit[(size_t)i * nd + k0 + k] = x[k][i];
    for (int32_t a = 0; a < c->n_f; ++a) node[(size_t)c->fnode[a] * nd + k0 + k] = x[k][c->n_fit + a];
    for (int32_t j = 0; j < c->n_p; ++j) node[(size_t)c->pnode[j] * nd + k0 + k] = 0.0;
  }
}

demfem_code demfem_coupling_mass_solve(demfem_coupling *c, const double *fit_r,
                                       const double *node_r, double *fit_a, double *node_a,
                                       demfem_error *err)
{
  if (!c || (c->n_fit && (!fit_r || !fit_a)) || (c->n_nodes && (!node_r || !node_a)))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling_mass_solve: NULL argument");
  if (!c->mass_set) return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling_mass_solve: no mass set");
  int32_t iter = 0;
  double *const *b = c->t_x, *const *a = c->t_x + NCOL_MAX, *const *r = c->t_x + 2 * NCOL_MAX;
  for (int l = 0; l < c->ncls; ++l) {
    mass_class *m = &c->cls[l];
    int ncol, k0 = class_columns(c, l, &ncol);
    gather_x(c, fit_r, node_r, k0, ncol, b);
    if (c->option == DEMFEM_MASS_LUMPED) {
      for (int k = 0; k < ncol; ++k)
        for (int32_t i = 0; i < c->n_x; ++i) a[k][i] = b[k][i] / m->lump[i];
    } else {
      demfem_code rc = solve_consistent(c, m, l ? "rotational inertia" : "mass", k0, ncol, b, a, r, err);
      if (rc != DEMFEM_OK) return rc;
      if (m->last_iter > iter) iter = m->last_iter;
    }
    scatter_x(c, a, k0, ncol, fit_a, node_a);
  }
  c->last_iter = iter;
  return DEMFEM_OK;
}

demfem_code demfem_coupling_mass_apply(demfem_coupling *c, const double *fit_x,
                                       const double *node_x, double *fit_r, double *node_r,
                                       demfem_error *err)
{
  if (!c || (c->n_fit && (!fit_x || !fit_r)) || (c->n_nodes && (!node_x || !node_r)))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling_mass_apply: NULL argument");
  if (!c->mass_set) return demfem_error_set(err, DEMFEM_ERR_ARG, "coupling_mass_apply: no mass set");
  double *const *x = c->t_x, *const *r = c->t_x + NCOL_MAX;
  for (int l = 0; l < c->ncls; ++l) {
    int ncol, k0 = class_columns(c, l, &ncol);
    gather_x(c, fit_x, node_x, k0, ncol, x);
    if (!op_mass_all_n(c, &c->cls[l], ncol, (const double *const *)x, r)) return solve_failed(c, err);
    scatter_x(c, r, k0, ncol, fit_r, node_r);
  }
  return DEMFEM_OK;
}
