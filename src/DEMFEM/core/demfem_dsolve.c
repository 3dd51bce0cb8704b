/* libdemfem: distributed sparse solve (see demfem_dsolve.h).
 *
 * SCHUR: the interface Schur complement (below, schur_setup and schur_solve; Saad,
 * Iterative Methods for Sparse Linear Systems, 2nd ed., SIAM 2003, section 14.2).
 * GMRES: right-preconditioned restarted GMRES (Saad and Schultz, SIAM J. Sci. Stat.
 * Comput. 7 (1986) 856; Saad, op. cit., sections 6.5 and 9.3.2): A M^-1 t = b, x = M^-1 t, M the
 * block diagonal of A over the ranks.  Arnoldi by classical Gram-Schmidt
 * applied twice (one reduction per pass instead of one per vector), Givens
 * rotations for the least-squares problem.  The columns advance in lockstep;
 * a column whose estimate has converged stops growing its basis.  Every
 * decision is taken on reduced values, so all ranks take the same path.
 */
#include "demfem_dsolve.h"

#include <klu.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NC DEMFEM_DSOLVE_NCOL_MAX
#define MR DEMFEM_DSOLVE_RESTART

struct demfem_dsolve {
  int32_t no, nl; /* owned and local unknowns */
  int width;
  int32_t *ptr, *col;
  double *val;
  klu_common kc;
  klu_symbolic *ks;
  klu_numeric *kn;
  demfem_comm comm;
  int32_t last_iter;
  int halo_refs; /* some rank's rows reference its halo (max over the ranks; -1: not known yet) */
  int method;
  struct schur_t *sc; /* DEMFEM_DSOLVE_SCHUR: set up at the first solve */
  /* work, sized for NC columns: V [MR + 1][no][NC], Z = M^-1 V [MR][no][NC]; z [nl][NC]; w, r
   * [no][NC]; kb [NC][no] */
  double *V, *Z, *z, *w, *r, *kb;
};

static void *xcalloc(size_t n, size_t size) { return calloc(n ? n : 1, size); }

/* ---- the interface Schur complement (DEMFEM_DSOLVE_SCHUR) ----
 * The unknowns of the owned rows (width each) any of whose matrix rows references the halo
 * are this rank's interface B, the others its interior I (their matrix rows reference owned
 * unknowns only).  With the interiors eliminated,
 *   S x_B = b_B - sum_r A_BI^r (A_II^r)^-1 b_I^r,  S = A_BB - sum_r A_BI^r (A_II^r)^-1 A_IB^r,
 * S over the union of the interfaces, assembled once and LU-factored on every rank (it is
 * small when the ranks' parts meet along lines or thin sheets); then x_I = A_II^-1 (b_I -
 * A_IB x_B).  Exact: no iteration.  Needs the matrix's structure symmetric (an unknown
 * referenced by another rank's rows references that rank's unknowns). */
typedef struct schur_t {
  int32_t ni, nb, ntot, off; /* interior and interface unknowns; the interfaces' total, our offset */
  int32_t *pos;              /* [no]: index among the interior (>= 0) or -1 - index among the interface */
  int32_t *inode, *bnode;    /* [ni], [nb]: the owned unknown */
  klu_symbolic *ks, *Ss; /* the interior block A_II, and S */
  klu_numeric *kn, *Sn;
  double *kb, *g, *gt; /* [NC][ni] work; [ntot][NC] the interfaces' values, and work */
} schur_t;

static void schur_free(demfem_dsolve *s)
{
  schur_t *c = s->sc;
  if (!c) return;
  if (c->kn) klu_free_numeric(&c->kn, &s->kc);
  if (c->ks) klu_free_symbolic(&c->ks, &s->kc);
  if (c->Sn) klu_free_numeric(&c->Sn, &s->kc);
  if (c->Ss) klu_free_symbolic(&c->Ss, &s->kc);
  free(c->pos), free(c->inode), free(c->bnode), free(c->kb), free(c->g), free(c->gt);
  free(c);
  s->sc = NULL;
}

void demfem_dsolve_destroy(demfem_dsolve *s)
{
  if (!s) return;
  schur_free(s);
  if (s->kn) klu_free_numeric(&s->kn, &s->kc);
  if (s->ks) klu_free_symbolic(&s->ks, &s->kc);
  free(s->ptr);
  free(s->col);
  free(s->val);
  free(s->V);
  free(s->Z);
  free(s->z);
  free(s->w);
  free(s->r);
  free(s->kb);
  free(s);
}

typedef struct entry {
  int32_t col;
  double val;
} entry;

static int by_col(const void *a, const void *b)
{
  const int32_t x = ((const entry *)a)->col, y = ((const entry *)b)->col;
  return (x > y) - (x < y);
}

/* The rows of a CSR matrix (columns in any order, duplicates allowed) sorted by column with
 * the duplicates summed, into new arrays *ptr[n + 1], *col, *val.  0 if out of memory. */
static int merge_rows(int32_t n, const int32_t *ptr_in, const int32_t *col_in, const double *val_in, int32_t **ptr,
                      int32_t **col, double **val)
{
  const int32_t nnz = ptr_in[n];
  entry *row = xcalloc((size_t)nnz, sizeof(entry));
  *ptr = xcalloc((size_t)n + 1, sizeof(int32_t));
  *col = xcalloc((size_t)nnz, sizeof(int32_t));
  *val = xcalloc((size_t)nnz, sizeof(double));
  if (!row || !*ptr || !*col || !*val) {
    free(row);
    return 0;
  }
  for (int32_t i = 0, m = 0; i < n; ++i) {
    const int32_t len = ptr_in[i + 1] - ptr_in[i];
    for (int32_t k = 0; k < len; ++k) row[k].col = col_in[ptr_in[i] + k], row[k].val = val_in[ptr_in[i] + k];
    qsort(row, (size_t)len, sizeof(entry), by_col);
    for (int32_t k = 0; k < len; ++k) {
      if (m > (*ptr)[i] && (*col)[m - 1] == row[k].col)
        (*val)[m - 1] += row[k].val;
      else
        (*col)[m] = row[k].col, (*val)[m++] = row[k].val;
    }
    (*ptr)[i + 1] = m;
  }
  free(row);
  return 1;
}

/* KLU's factors of a CSR matrix with sorted rows, read as the CSC of its transpose: so it is
 * solved by klu_tsolve (lu_solve).  0 on failure (s->kc.status says why). */
static int lu_factor(demfem_dsolve *s, int32_t n, const int32_t *ptr, const int32_t *col, const double *val,
                     klu_symbolic **ks, klu_numeric **kn)
{
  *ks = klu_analyze(n, (int32_t *)ptr, (int32_t *)col, &s->kc);
  if (*ks) *kn = klu_factor((int32_t *)ptr, (int32_t *)col, (double *)val, *ks, &s->kc);
  return *kn != NULL;
}

/* out[n][ncol] = A^-1 in (A factored by lu_factor; in and out may alias), by way of
 * work[ncol][n] (KLU's column-major right-hand sides) */
static int lu_solve(demfem_dsolve *s, klu_symbolic *ks, klu_numeric *kn, int32_t n, int ncol, const double *in,
                    double *out, double *work)
{
  if (n == 0) return 1;
  for (int32_t i = 0; i < n; ++i)
    for (int k = 0; k < ncol; ++k) work[(size_t)k * n + i] = in[(size_t)i * ncol + k];
  if (!klu_tsolve(ks, kn, n, ncol, work, &s->kc)) return 0;
  for (int32_t i = 0; i < n; ++i)
    for (int k = 0; k < ncol; ++k) out[(size_t)i * ncol + k] = work[(size_t)k * n + i];
  return 1;
}

/* The matrix's rows sorted by column, duplicates summed. */
static demfem_code store_rows(demfem_dsolve *s, const int32_t *row_ptr, const int32_t *cols, const double *vals,
                              demfem_error *err)
{
  if (!merge_rows(s->no, row_ptr, cols, vals, &s->ptr, &s->col, &s->val))
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "dsolve: out of memory");
  return DEMFEM_OK;
}

/* The diagonal block (owned rows and columns), factored for the preconditioner. */
static demfem_code factor_block(demfem_dsolve *s, demfem_error *err)
{
  const int32_t no = s->no, nnz = s->ptr[no];
  int32_t *bp = xcalloc((size_t)no + 1, sizeof(int32_t)), *bi = xcalloc((size_t)nnz, sizeof(int32_t));
  double *bx = xcalloc((size_t)nnz, sizeof(double));
  demfem_code rc = DEMFEM_OK;
  if (!bp || !bi || !bx) {
    rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "dsolve: out of memory");
    goto done;
  }
  for (int32_t i = 0, n = 0; i < no; ++i) {
    for (int32_t e = s->ptr[i]; e < s->ptr[i + 1]; ++e)
      if (s->col[e] < no) bi[n] = s->col[e], bx[n++] = s->val[e];
    bp[i + 1] = n;
  }
  if (no == 0) goto done;
  if (!lu_factor(s, no, bp, bi, bx, &s->ks, &s->kn)) {
    if (s->kc.status == KLU_SINGULAR)
      rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                            "dsolve: the diagonal block of this rank's %d unknowns is singular (unknown %d)", no,
                            (int)s->kc.singular_col);
    else
      rc = demfem_error_set(err, DEMFEM_ERR_INTERNAL, "dsolve: KLU failed (status %d)", s->kc.status);
  }
done:
  free(bp);
  free(bi);
  free(bx);
  return rc;
}

demfem_code demfem_dsolve_create(int32_t n_owned, int32_t n_local, int width, int method, const int32_t *row_ptr,
                                 const int32_t *cols, const double *vals, const demfem_comm *comm,
                                 demfem_dsolve **out, demfem_error *err)
{
  demfem_dsolve *s;
  demfem_code rc;
  int32_t nnz;
  *out = NULL;
  if (n_owned < 0 || n_local < n_owned || width < 1 || !row_ptr || !comm || !comm->halo || !comm->sum ||
      !comm->max || (method != DEMFEM_DSOLVE_GMRES && method != DEMFEM_DSOLVE_SCHUR))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "dsolve: bad sizes (n_owned %d, n_local %d, width %d) or arguments",
                            n_owned, n_local, width);
  if (row_ptr[0] != 0) return demfem_error_set(err, DEMFEM_ERR_ARG, "dsolve: row_ptr[0] = %d", row_ptr[0]);
  for (int32_t i = 0; i < n_owned * width; ++i)
    if (row_ptr[i + 1] < row_ptr[i]) return demfem_error_set(err, DEMFEM_ERR_ARG, "dsolve: row_ptr decreases at row %d", i);
  nnz = row_ptr[n_owned * width];
  if (nnz > 0 && (!cols || !vals)) return demfem_error_set(err, DEMFEM_ERR_ARG, "dsolve: cols or vals is NULL");
  for (int32_t e = 0; e < nnz; ++e)
    if (cols[e] < 0 || cols[e] >= n_local * width || !isfinite(vals[e]))
      return demfem_error_set(err, DEMFEM_ERR_ARG, "dsolve: entry %d (column %d, value %g) is outside [0, %d) or not finite",
                              e, cols[e], vals[e], n_local * width);
  s = calloc(1, sizeof(*s));
  if (!s) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "dsolve: out of memory");
  s->no = n_owned * width;
  s->nl = n_local * width;
  s->width = width;
  s->comm = *comm;
  s->halo_refs = -1;
  s->method = method;
  klu_defaults(&s->kc);
  s->V = xcalloc((size_t)(MR + 1) * (size_t)s->no * NC, sizeof(double));
  s->Z = xcalloc((size_t)MR * (size_t)s->no * NC, sizeof(double));
  s->z = xcalloc((size_t)s->nl * NC, sizeof(double));
  s->w = xcalloc((size_t)s->no * NC, sizeof(double));
  s->r = xcalloc((size_t)s->no * NC, sizeof(double));
  s->kb = xcalloc((size_t)s->no * NC, sizeof(double));
  if (!s->V || !s->Z || !s->z || !s->w || !s->r || !s->kb) {
    demfem_dsolve_destroy(s);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "dsolve: out of memory");
  }
  rc = store_rows(s, row_ptr, cols, vals, err);
  if (rc == DEMFEM_OK) rc = factor_block(s, err);
  if (rc != DEMFEM_OK) {
    demfem_dsolve_destroy(s);
    return rc;
  }
  *out = s;
  return DEMFEM_OK;
}

int32_t demfem_dsolve_iterations(const demfem_dsolve *s) { return s ? s->last_iter : 0; }

void demfem_dsolve_apply(const demfem_dsolve *s, int ncol, const double *x, double *y)
{
  for (int32_t i = 0; i < s->no; ++i) {
    double acc[NC] = {0};
    for (int32_t e = s->ptr[i]; e < s->ptr[i + 1]; ++e) {
      const double a = s->val[e], *xj = x + (size_t)s->col[e] * ncol;
      for (int k = 0; k < ncol; ++k) acc[k] += a * xj[k];
    }
    for (int k = 0; k < ncol; ++k) y[(size_t)i * ncol + k] = acc[k];
  }
}

/* z[no][ncol] = M^-1 v (owned unknowns); z and v may alias */
static int precondition(demfem_dsolve *s, int ncol, const double *v, double *z)
{
  return lu_solve(s, s->ks, s->kn, s->no, ncol, v, z, s->kb);
}

/* out[k] = this rank's part of u_k . v_k (interleaved [no][ncol]) */
static void dots(const demfem_dsolve *s, int ncol, const double *u, const double *v, double *out)
{
  for (int k = 0; k < ncol; ++k) out[k] = 0.0;
  for (int32_t i = 0; i < s->no; ++i)
    for (int k = 0; k < ncol; ++k) out[k] += u[(size_t)i * ncol + k] * v[(size_t)i * ncol + k];
}

static demfem_code comm_failed(demfem_error *err)
{
  return demfem_error_set(err, DEMFEM_ERR_INTERNAL, "dsolve: a communication callback failed");
}

/* r = b - A x over the owned unknowns (x's halo current); norms[k] = |r_k|_2 (reduced) */
static int residual(demfem_dsolve *s, int ncol, const double *b, const double *x, double *norms)
{
  const size_t n = (size_t)s->no * ncol;
  demfem_dsolve_apply(s, ncol, x, s->r);
  for (size_t i = 0; i < n; ++i) s->r[i] = b[i] - s->r[i];
  dots(s, ncol, s->r, s->r, norms);
  if (!s->comm.sum(s->comm.ctx, norms, ncol)) return 0;
  for (int k = 0; k < ncol; ++k) norms[k] = sqrt(norms[k]);
  return 1;
}

/* y[ni][ncol] = A_II^-1 y in place */
static int interior_solve(demfem_dsolve *s, int ncol, double *y)
{
  return lu_solve(s, s->sc->ks, s->sc->kn, s->sc->ni, ncol, y, y, s->sc->kb);
}

/* A matrix given by its entries (row[e], col[e], val[e]; duplicates summed) LU-factored */
static int factor_entries(demfem_dsolve *s, int32_t n, int32_t nnz, const int32_t *row, const int32_t *col,
                          const double *val, klu_symbolic **ks, klu_numeric **kn)
{
  int32_t *ptr = xcalloc((size_t)n + 1, sizeof(int32_t)), *next = xcalloc((size_t)n + 1, sizeof(int32_t));
  int32_t *ci = xcalloc((size_t)nnz, sizeof(int32_t)), *mp = NULL, *mc = NULL;
  double *cv = xcalloc((size_t)nnz, sizeof(double)), *mv = NULL;
  int ok = ptr && next && ci && cv;
  if (ok) { /* by rows (a counting sort), then sorted and merged */
    for (int32_t e = 0; e < nnz; ++e) ptr[row[e] + 1]++;
    for (int32_t i = 0; i < n; ++i) ptr[i + 1] += ptr[i];
    memcpy(next, ptr, sizeof(int32_t) * (size_t)n);
    for (int32_t e = 0; e < nnz; ++e) ci[next[row[e]]] = col[e], cv[next[row[e]]++] = val[e];
    ok = merge_rows(n, ptr, ci, cv, &mp, &mc, &mv) && lu_factor(s, n, mp, mc, mv, ks, kn);
  }
  free(ptr), free(next), free(ci), free(cv), free(mp), free(mc), free(mv);
  return ok;
}

/* Triplets (row, column, value) of S, grown */
typedef struct triplets {
  int32_t n, cap;
  double *t; /* [cap][3] */
} triplets;

static int trip_add(triplets *T, int32_t i, int32_t j, double v)
{
  if (T->n == T->cap) {
    const int32_t cap = T->cap ? 2 * T->cap : 4096;
    double *t = realloc(T->t, sizeof(double) * 3 * (size_t)cap);
    if (!t) return 0;
    T->t = t, T->cap = cap;
  }
  T->t[3 * T->n] = i, T->t[3 * T->n + 1] = j, T->t[3 * T->n++ + 2] = v;
  return 1;
}

/* This rank's part of the interface set-up, local: the interior block factored and our rows
 * of S as triplets (A_BB, minus A_BI A_II^-1 A_IB, 16 columns of A_IB at a time).  gid: the
 * interface numbers of the local unknowns (-1: interior). */
static demfem_code schur_local(demfem_dsolve *s, const double *gid, triplets *T, demfem_error *err)
{
  schur_t *c = s->sc;
  const int32_t no = s->no;
  int32_t *r = xcalloc((size_t)s->ptr[no], sizeof(int32_t)), *cc = xcalloc((size_t)s->ptr[no], sizeof(int32_t)), n = 0;
  double *v = xcalloc((size_t)s->ptr[no], sizeof(double)), *X = xcalloc((size_t)c->ni * 16, sizeof(double));
  demfem_code rc = DEMFEM_OK;
  c->kb = xcalloc((size_t)c->ni * NC, sizeof(double));
  if (!r || !cc || !v || !X || !c->kb) {
    rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "dsolve: out of memory (interface)");
    goto done;
  }
  for (int32_t i = 0; i < c->ni; ++i)
    for (int32_t e = s->ptr[c->inode[i]]; e < s->ptr[c->inode[i] + 1]; ++e)
      if (c->pos[s->col[e]] >= 0) r[n] = i, cc[n] = c->pos[s->col[e]], v[n++] = s->val[e];
  if (c->ni > 0 && !factor_entries(s, c->ni, n, r, cc, v, &c->ks, &c->kn)) {
    rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR, "dsolve: the interior block of this rank's %d unknowns is singular",
                          c->ni);
    goto done;
  }
  for (int32_t k = 0; k < c->nb; ++k)
    for (int32_t e = s->ptr[c->bnode[k]]; e < s->ptr[c->bnode[k] + 1]; ++e) {
      const int32_t j = s->col[e];
      if (j < no && c->pos[j] >= 0) continue; /* (A_BI) */
      if (gid[j] < 0) {
        rc = demfem_error_set(err, DEMFEM_ERR_ARG,
                              "dsolve: the matrix's structure is not symmetric (an unknown that this rank's rows "
                              "reference does not reference this rank's)");
        goto done;
      }
      if (!trip_add(T, c->off + k, (int32_t)gid[j], s->val[e])) goto nomem;
    }
  for (int32_t k0 = 0; k0 < c->nb && c->ni > 0; k0 += 16) {
    const int nc = c->nb - k0 < 16 ? c->nb - k0 : 16;
    memset(X, 0, sizeof(double) * (size_t)c->ni * 16);
    for (int32_t i = 0; i < c->ni; ++i) /* X = A_IB, columns k0 .. k0 + nc - 1 */
      for (int32_t e = s->ptr[c->inode[i]]; e < s->ptr[c->inode[i] + 1]; ++e) {
        const int32_t q = c->pos[s->col[e]];
        if (q < 0 && -1 - q >= k0 && -1 - q < k0 + nc) X[(size_t)(-1 - q - k0) * c->ni + i] += s->val[e];
      }
    if (!klu_tsolve(c->ks, c->kn, c->ni, nc, X, &s->kc)) {
      rc = demfem_error_set(err, DEMFEM_ERR_INTERNAL, "dsolve: KLU solve failed (status %d)", s->kc.status);
      goto done;
    }
    for (int32_t k = 0; k < c->nb; ++k) /* - A_BI X */
      for (int32_t e = s->ptr[c->bnode[k]]; e < s->ptr[c->bnode[k] + 1]; ++e) {
        const int32_t j = s->col[e];
        if (j >= no || c->pos[j] < 0) continue;
        for (int l = 0; l < nc; ++l) {
          const double x = s->val[e] * X[(size_t)l * c->ni + c->pos[j]];
          if (x != 0.0 && !trip_add(T, c->off + k, c->off + k0 + l, -x)) goto nomem;
        }
      }
  }
  goto done;
nomem:
  rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "dsolve: out of memory (interface)");
done:
  free(r), free(cc), free(v), free(X);
  return rc;
}

/* Collective: the interface, its numbering, S assembled on every rank and factored.  Every
 * rank takes the same path: a failure of one rank's local part reaches all of them. */
static demfem_code schur_setup(demfem_dsolve *s, demfem_error *err)
{
  const int32_t no = s->no, P = s->comm.nranks, me = s->comm.rank;
  schur_t *c = calloc(1, sizeof(schur_t));
  double *cnt = xcalloc((size_t)(P > 0 ? P : 1) + 1, sizeof(double)), *gid = xcalloc((size_t)s->nl, sizeof(double));
  double *all = NULL;
  int32_t *trow = NULL, *tcol = NULL;
  double *tval = NULL;
  triplets T = {0, 0, NULL};
  demfem_code rc = DEMFEM_OK;
  s->sc = c;
  if (!c || !cnt || !gid) {
    free(cnt), free(gid);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "dsolve: out of memory (interface)");
  }
  if (P < 1 || me < 0 || me >= P) {
    free(cnt), free(gid);
    return demfem_error_set(err, DEMFEM_ERR_ARG, "dsolve: the interface method needs the rank (%d of %d)", me, P);
  }
  c->pos = xcalloc((size_t)no, sizeof(int32_t));
  c->inode = xcalloc((size_t)no, sizeof(int32_t));
  c->bnode = xcalloc((size_t)no, sizeof(int32_t));
  if (!c->pos || !c->inode || !c->bnode) {
    free(cnt), free(gid);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "dsolve: out of memory (interface)");
  }
  for (int32_t u = 0; u < no; ++u) { /* (a row's unknowns together: a saddle point's stay whole) */
    const int32_t u0 = u - u % s->width;
    int b = 0;
    for (int32_t e = s->ptr[u0]; e < s->ptr[u0 + s->width] && !b; ++e) b = s->col[e] >= no;
    if (b)
      c->pos[u] = -1 - c->nb, c->bnode[c->nb++] = u;
    else
      c->pos[u] = c->ni, c->inode[c->ni++] = u;
  }
  /* the interfaces' numbering: ours after the ranks before us */
  cnt[me] = c->nb;
  if (!s->comm.sum(s->comm.ctx, cnt, P)) goto comm;
  for (int32_t r = 0; r < P; ++r) c->ntot += (int32_t)cnt[r], c->off += r < me ? (int32_t)cnt[r] : 0;
  for (int32_t u = 0; u < s->nl; ++u) gid[u] = -1.0;
  for (int32_t k = 0; k < c->nb; ++k) gid[c->bnode[k]] = c->off + k;
  if (!s->comm.halo(s->comm.ctx, gid, s->width)) goto comm;
  rc = schur_local(s, gid, &T, err);
  /* every rank's triplets on every rank, by sums: the counts (and the failures), then them */
  for (int32_t r = 0; r < P; ++r) cnt[r] = r == me ? T.n : 0.0;
  cnt[P] = rc != DEMFEM_OK;
  if (!s->comm.sum(s->comm.ctx, cnt, P + 1)) goto comm;
  if (cnt[P] > 0.0) {
    if (rc == DEMFEM_OK)
      rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR, "dsolve: the interface set-up failed on another rank");
    goto done;
  }
  {
    int32_t total = 0, mine = 0;
    for (int32_t r = 0; r < P; ++r) mine += r < me ? (int32_t)cnt[r] : 0, total += (int32_t)cnt[r];
    all = xcalloc((size_t)3 * total, sizeof(double));
    trow = xcalloc((size_t)total, sizeof(int32_t)), tcol = xcalloc((size_t)total, sizeof(int32_t));
    tval = xcalloc((size_t)total, sizeof(double));
    c->g = xcalloc((size_t)c->ntot * NC, sizeof(double));
    c->gt = xcalloc((size_t)c->ntot * NC, sizeof(double));
    double lack = !all || !trow || !tcol || !tval || !c->g || !c->gt; /* (every rank must join the sum below) */
    if (!s->comm.sum(s->comm.ctx, &lack, 1)) goto comm;
    if (lack > 0.0) {
      rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "dsolve: out of memory (interface system)");
      goto done;
    }
    if (T.n) memcpy(all + (size_t)3 * mine, T.t, sizeof(double) * 3 * (size_t)T.n);
    if (!s->comm.sum(s->comm.ctx, all, 3 * total)) goto comm;
    for (int32_t e = 0; e < total; ++e)
      trow[e] = (int32_t)all[3 * e], tcol[e] = (int32_t)all[3 * e + 1], tval[e] = all[3 * e + 2];
    if (!factor_entries(s, c->ntot, total, trow, tcol, tval, &c->Ss, &c->Sn))
      rc = demfem_error_set(err, DEMFEM_ERR_SINGULAR, "dsolve: the interface system (%d unknowns) is singular",
                            c->ntot);
  }
  goto done;
comm:
  rc = comm_failed(err);
done:
  free(cnt), free(gid), free(all), free(trow), free(tcol), free(tval), free(T.t);
  if (rc != DEMFEM_OK) schur_free(s); /* (the next solve sets up again, and fails again) */
  return rc;
}

static demfem_code schur_solve(demfem_dsolve *s, int ncol, const double *b, double *x, demfem_error *err)
{
  demfem_code rc;
  if (!s->sc && (rc = schur_setup(s, err))) return rc;
  schur_t *c = s->sc;
  double *y = s->w; /* [ni][ncol] interior values (w has room for [no][NC]) */
  for (int32_t i = 0; i < c->ni; ++i) memcpy(y + (size_t)i * ncol, b + (size_t)c->inode[i] * ncol, sizeof(double) * ncol);
  if (!interior_solve(s, ncol, y)) return demfem_error_set(err, DEMFEM_ERR_INTERNAL, "dsolve: KLU solve failed (status %d)", s->kc.status);
  memset(c->g, 0, sizeof(double) * (size_t)c->ntot * ncol);
  for (int32_t k = 0; k < c->nb; ++k) { /* g = b_B - A_BI y */
    double *gk = c->g + (size_t)(c->off + k) * ncol;
    memcpy(gk, b + (size_t)c->bnode[k] * ncol, sizeof(double) * ncol);
    for (int32_t e = s->ptr[c->bnode[k]]; e < s->ptr[c->bnode[k] + 1]; ++e) {
      const int32_t j = s->col[e];
      if (j >= s->no || c->pos[j] < 0) continue;
      for (int l = 0; l < ncol; ++l) gk[l] -= s->val[e] * y[(size_t)c->pos[j] * ncol + l];
    }
  }
  if (!s->comm.sum(s->comm.ctx, c->g, c->ntot * ncol)) return comm_failed(err);
  if (!lu_solve(s, c->Ss, c->Sn, c->ntot, ncol, c->g, c->g, c->gt)) /* S x_B = g, on every rank */
    return demfem_error_set(err, DEMFEM_ERR_INTERNAL, "dsolve: KLU solve failed (status %d)", s->kc.status);
  /* x_B, then x_I = A_II^-1 (b_I - A_IB x_B) */
  for (int32_t k = 0; k < c->nb; ++k)
    memcpy(x + (size_t)c->bnode[k] * ncol, c->g + (size_t)(c->off + k) * ncol, sizeof(double) * ncol);
  for (int32_t i = 0; i < c->ni; ++i) {
    double *yi = y + (size_t)i * ncol;
    memcpy(yi, b + (size_t)c->inode[i] * ncol, sizeof(double) * ncol);
    for (int32_t e = s->ptr[c->inode[i]]; e < s->ptr[c->inode[i] + 1]; ++e) {
      const int32_t q = c->pos[s->col[e]];
      if (q >= 0) continue;
      for (int l = 0; l < ncol; ++l) yi[l] -= s->val[e] * x[(size_t)c->bnode[-1 - q] * ncol + l];
    }
  }
  if (!interior_solve(s, ncol, y)) return demfem_error_set(err, DEMFEM_ERR_INTERNAL, "dsolve: KLU solve failed (status %d)", s->kc.status);
  for (int32_t i = 0; i < c->ni; ++i) memcpy(x + (size_t)c->inode[i] * ncol, y + (size_t)i * ncol, sizeof(double) * ncol);
  s->last_iter = 1;
  return s->comm.halo(s->comm.ctx, x, s->width * ncol) ? DEMFEM_OK : comm_failed(err);
}

demfem_code demfem_dsolve_solve(demfem_dsolve *s, int ncol, const double *b, double *x, demfem_error *err)
{
  const int32_t no = s->no;
  const size_t nv = (size_t)no * ncol;
  /* per column k: H[l][j] at H[(l * MR + j) * NC + k], the rest [l][k] at [l * NC + k] */
  double H[(MR + 1) * MR * NC], g[(MR + 1) * NC], cs[MR * NC], sn[MR * NC], y[MR * NC];
  double h[(MR + 1) * NC], h2[(MR + 1) * NC];
  double bnorm[NC + 1], rnorm[NC], prev[NC];
  int expo[NC], steps[NC], active[NC], done[NC], left = 0;
  double *bs = NULL;
  int32_t it = 0;
  if (ncol < 1 || ncol > NC)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "dsolve: %d right-hand sides (1 .. %d)", ncol, NC);
  s->last_iter = 0;
  memset(x, 0, (size_t)s->nl * ncol * sizeof(double));
  /* each column scaled by a power of two (exact) to max |b| in [0.5, 1): the squares of a
   * tiny right-hand side would underflow */
  for (int k = 0; k < ncol; ++k) bnorm[k] = 0.0;
  for (size_t i = 0; i < nv; ++i) bnorm[i % ncol] = fmax(bnorm[i % ncol], fabs(b[i]));
  /* (at the first solve, in the same reduction: does any rank's row reference its halo?) */
  bnorm[ncol] = 0.0;
  for (int32_t e = 0; s->halo_refs < 0 && e < s->ptr[no]; ++e) bnorm[ncol] = fmax(bnorm[ncol], s->col[e] >= no);
  if (!s->comm.max(s->comm.ctx, bnorm, ncol + (s->halo_refs < 0))) return comm_failed(err);
  if (s->halo_refs < 0) s->halo_refs = bnorm[ncol] > 0.0;
  if (s->halo_refs && s->method == DEMFEM_DSOLVE_SCHUR) return schur_solve(s, ncol, b, x, err);
  if (!s->halo_refs) { /* the blocks are uncoupled: the preconditioner is the inverse */
    if (!precondition(s, ncol, b, x)) return demfem_error_set(err, DEMFEM_ERR_INTERNAL, "dsolve: KLU solve failed (status %d)", s->kc.status);
    s->last_iter = 1;
    return s->comm.halo(s->comm.ctx, x, s->width * ncol) ? DEMFEM_OK : comm_failed(err);
  }
  for (int k = 0; k < ncol; ++k) {
    expo[k] = 0;
    done[k] = !(bnorm[k] > 0.0);
    if (!done[k]) frexp(bnorm[k], &expo[k]);
    left |= !done[k];
    prev[k] = INFINITY;
  }
  if (!left) return s->comm.halo(s->comm.ctx, x, s->width * ncol) ? DEMFEM_OK : comm_failed(err);
  bs = malloc((nv ? nv : 1) * sizeof(double));
  if (!bs) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "dsolve: out of memory");
  for (size_t i = 0; i < nv; ++i) bs[i] = ldexp(b[i], -expo[i % ncol]);
  dots(s, ncol, bs, bs, bnorm);
  if (!s->comm.sum(s->comm.ctx, bnorm, ncol)) goto comm_fail;
  for (int k = 0; k < ncol; ++k) bnorm[k] = sqrt(bnorm[k]);

  for (int cycle = 0;; ++cycle) {
    /* a cycle: the true residual and the convergence test, then up to MR Arnoldi steps */
    if (cycle == 0) { /* x = 0 */
      memcpy(s->r, bs, nv * sizeof(double));
      memcpy(rnorm, bnorm, sizeof rnorm);
    } else if (!residual(s, ncol, bs, x, rnorm))
      goto comm_fail;
    left = 0;
    for (int k = 0; k < ncol; ++k) {
      if (done[k]) continue;
      if (rnorm[k] <= DEMFEM_DSOLVE_TOL * bnorm[k] ||
          (rnorm[k] > 0.5 * prev[k] && rnorm[k] <= DEMFEM_DSOLVE_FLOOR * bnorm[k]))
        done[k] = 1;
      else
        left = 1;
      prev[k] = rnorm[k];
    }
    if (!left) break;
    if (it >= DEMFEM_DSOLVE_MAXIT) {
      int k = 0;
      while (done[k]) ++k;
      free(bs);
      return demfem_error_set(err, DEMFEM_ERR_SINGULAR,
                              "dsolve: GMRES did not converge in %d iterations (right-hand side %d: relative "
                              "residual %.2e, target %.0e)",
                              it, k, rnorm[k] / bnorm[k], DEMFEM_DSOLVE_TOL);
    }
    for (int k = 0; k < ncol; ++k) {
      const double inv = done[k] ? 0.0 : 1.0 / rnorm[k];
      active[k] = !done[k];
      steps[k] = 0;
      g[k] = done[k] ? 0.0 : rnorm[k];
      for (int32_t i = 0; i < no; ++i) s->V[(size_t)i * ncol + k] = s->r[(size_t)i * ncol + k] * inv;
    }
    for (int j = 0; j < MR && it < DEMFEM_DSOLVE_MAXIT; ++j) {
      const double *Vj = s->V + (size_t)j * nv;
      double *Vn = s->V + (size_t)(j + 1) * nv;
      int any = 0;
      if (!precondition(s, ncol, Vj, s->z)) goto klu_fail;
      memcpy(s->Z + (size_t)j * nv, s->z, nv * sizeof(double)); /* (kept: x += Z y, no more solves) */
      if (!s->comm.halo(s->comm.ctx, s->z, s->width * ncol)) goto comm_fail;
      demfem_dsolve_apply(s, ncol, s->z, s->w);
      for (int pass = 0; pass < 2; ++pass) { /* w -= V (V^T w), twice */
        double *hp = pass ? h2 : h;
        for (int l = 0; l <= j; ++l) dots(s, ncol, s->V + (size_t)l * nv, s->w, hp + l * ncol);
        if (!s->comm.sum(s->comm.ctx, hp, (j + 1) * ncol)) goto comm_fail;
        for (int l = 0; l <= j; ++l) {
          const double *Vl = s->V + (size_t)l * nv;
          for (int32_t i = 0; i < no; ++i)
            for (int k = 0; k < ncol; ++k) s->w[(size_t)i * ncol + k] -= hp[l * ncol + k] * Vl[(size_t)i * ncol + k];
        }
      }
      dots(s, ncol, s->w, s->w, h + (j + 1) * ncol);
      if (!s->comm.sum(s->comm.ctx, h + (j + 1) * ncol, ncol)) goto comm_fail;
      ++it;
      for (int k = 0; k < ncol; ++k) {
        const double hn = sqrt(h[(j + 1) * ncol + k]);
        const double inv = (active[k] && hn > 0.0) ? 1.0 / hn : 0.0;
        double a, d;
        for (int32_t i = 0; i < no; ++i) Vn[(size_t)i * ncol + k] = s->w[(size_t)i * ncol + k] * inv;
        if (!active[k]) continue;
#define HH(l, m) H[((l) * MR + (m)) * NC + k]
        for (int l = 0; l <= j; ++l) HH(l, j) = h[l * ncol + k] + h2[l * ncol + k];
        for (int l = 0; l < j; ++l) { /* the earlier rotations on the new column */
          const double t = cs[l * NC + k] * HH(l, j) + sn[l * NC + k] * HH(l + 1, j);
          HH(l + 1, j) = -sn[l * NC + k] * HH(l, j) + cs[l * NC + k] * HH(l + 1, j);
          HH(l, j) = t;
        }
        a = HH(j, j);
        d = hypot(a, hn);
        cs[j * NC + k] = d > 0.0 ? a / d : 1.0;
        sn[j * NC + k] = d > 0.0 ? hn / d : 0.0;
        HH(j, j) = d;
        g[(j + 1) * NC + k] = -sn[j * NC + k] * g[j * NC + k];
        g[j * NC + k] = cs[j * NC + k] * g[j * NC + k];
        steps[k] = j + 1;
        if (fabs(g[(j + 1) * NC + k]) <= DEMFEM_DSOLVE_TOL * bnorm[k] || hn == 0.0)
          active[k] = 0; /* converged by the estimate, or the Krylov space is exhausted */
        else
          any = 1;
      }
      if (!any) break;
    }
    /* x += Z y = M^-1 V y, y = H^-1 g (upper triangular, steps[k] square) */
    memset(s->w, 0, nv * sizeof(double));
    for (int k = 0; k < ncol; ++k) {
      for (int l = steps[k] - 1; l >= 0; --l) {
        double t = g[l * NC + k];
        for (int m = l + 1; m < steps[k]; ++m) t -= HH(l, m) * y[m * NC + k];
        y[l * NC + k] = HH(l, l) != 0.0 ? t / HH(l, l) : 0.0;
      }
#undef HH
      for (int l = 0; l < steps[k]; ++l) {
        const double *Zl = s->Z + (size_t)l * nv;
        for (int32_t i = 0; i < no; ++i) s->w[(size_t)i * ncol + k] += y[l * NC + k] * Zl[(size_t)i * ncol + k];
      }
    }
    for (size_t i = 0; i < nv; ++i) x[i] += s->w[i];
    if (!s->comm.halo(s->comm.ctx, x, s->width * ncol)) goto comm_fail;
  }
  for (size_t i = 0; i < (size_t)s->nl * ncol; ++i) x[i] = ldexp(x[i], expo[i % ncol]);
  free(bs);
  s->last_iter = it;
  return DEMFEM_OK;
comm_fail:
  free(bs);
  return comm_failed(err);
klu_fail:
  free(bs);
  return demfem_error_set(err, DEMFEM_ERR_INTERNAL, "dsolve: KLU solve failed (status %d)", s->kc.status);
}
