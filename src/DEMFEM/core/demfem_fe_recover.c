/* libdemfem: nodal stress by superconvergent patch recovery (see
 * demfem_fe_stress_recover in demfem_fe.h).
 *
 * O. C. Zienkiewicz and J. Z. Zhu, "The superconvergent patch recovery and a
 * posteriori error estimates. Part 1: The recovery technique", Int. J. Numer.
 * Methods Eng. 33 (1992) 1331-1364: a linear polynomial is fitted by least
 * squares to the stresses at superconvergent sampling points around a node;
 * boundary nodes take their values from the patches of interior nodes that
 * contain them, which keeps the recovery second order up to the boundary.
 * Sampling points:
 *  - Q4, H8: the element centroids, where the gradient of a bilinear
 *    (trilinear) solution is superconvergent (J. Barlow, "Optimal stress
 *    locations in finite element models", Int. J. Numer. Methods Eng. 10
 *    (1976) 243-251); the 2x2 Gauss points are not, and a fit to them is
 *    first order at the boundary;
 *  - T3, T4: the centroids of the interior facets (edges, faces), with the
 *    mean of the stresses of the two elements that share the facet: the
 *    averaged gradient of linear triangles is superconvergent at edge
 *    midpoints on regular meshes (N. Levine, "Superconvergent recovery of
 *    the gradient from piecewise linear finite-element approximations", IMA
 *    J. Numer. Anal. 5 (1985) 407-427), while the element centroids are not.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "demfem_fe.h"

#define NCOMP 18 /* 9 stress + 9 couple-stress components */

typedef struct patch_fit {
  double c[4][NCOMP]; /* coefficients of 1, (x - xa)/h, ... per component */
  double xa[3], h;
} patch_fit;

/* Least-squares linear fit to the values v of the sampling points list[n],
 * centred at xa and scaled by the patch size h; returns 0 when the normal
 * matrix is (near) singular (too few or collinear points). */
static int fit_patch(int dim, const int32_t *list, int32_t n, const double *xs, const double *vs,
                     const double *xa, patch_fit *p)
{
  int nb = dim + 1;
  double h = 0;
  for (int32_t k = 0; k < n; ++k)
    for (int d = 0; d < dim; ++d) {
      double r = fabs(xs[(size_t)list[k] * dim + d] - xa[d]);
      h = r > h ? r : h;
    }
  if (!(h > 0)) return 0;
  double A[4][4] = {{0}}, B[4][NCOMP] = {{0}};
  for (int32_t k = 0; k < n; ++k) {
    size_t e = (size_t)list[k];
    double P[4] = {1, 0, 0, 0};
    for (int d = 0; d < dim; ++d) P[1 + d] = (xs[e * dim + d] - xa[d]) / h;
    for (int i = 0; i < nb; ++i) {
      for (int j = 0; j < nb; ++j) A[i][j] += P[i] * P[j];
      for (int c = 0; c < NCOMP; ++c) B[i][c] += P[i] * vs[e * NCOMP + c];
    }
  }  /* Cholesky A = L L^T in place; a pivot below 1e-10 of the largest diagonal
   * means the points do not determine a linear field (e.g. collinear) */
  double amax = 0;
  for (int i = 0; i < nb; ++i) amax = A[i][i] > amax ? A[i][i] : amax;
  for (int j = 0; j < nb; ++j) {
    double s = A[j][j];
    for (int k = 0; k < j; ++k) s -= A[j][k] * A[j][k];
    if (!(s > 1e-10 * amax)) return 0;
    A[j][j] = sqrt(s);
    for (int i = j + 1; i < nb; ++i) {
      double t = A[i][j];
      for (int k = 0; k < j; ++k) t -= A[i][k] * A[j][k];
      A[i][j] = t / A[j][j];
    }
  }
  for (int c = 0; c < NCOMP; ++c) {
    double y[4];
    for (int i = 0; i < nb; ++i) {
      double t = B[i][c];
      for (int k = 0; k < i; ++k) t -= A[i][k] * y[k];
      y[i] = t / A[i][i];
    }
    for (int i = nb - 1; i >= 0; --i) {
      double t = y[i];
      for (int k = i + 1; k < nb; ++k) t -= A[k][i] * p->c[k][c];
      p->c[i][c] = t / A[i][i];
    }
  }
  for (int d = 0; d < dim; ++d) p->xa[d] = xa[d];
  p->h = h;
  return 1;
}

static void eval_patch(const patch_fit *p, int dim, const double *x, double *v)
{
  double P[4] = {1, 0, 0, 0};
  for (int d = 0; d < dim; ++d) P[1 + d] = (x[d] - p->xa[d]) / p->h;
  for (int c = 0; c < NCOMP; ++c) {
    double s = 0;
    for (int i = 0; i <= dim; ++i) s += P[i] * p->c[i][c];
    v[c] = s;
  }
}

/* Sampling points: positions x[n][dim], values v[n][NCOMP] (stress, then
 * couple stress), and for each element the points it contributes to a patch
 * (CSR eptr[ne+1], eidx). */
typedef struct samples {
  int32_t n;
  double *x, *v;
  int32_t *eptr, *eidx;
} samples;

typedef struct facet {
  int32_t key[3]; /* sorted node ids (2 in 2d) */
  int32_t elem;
  int f; /* local facet: all vertices but vertex f */
} facet;

static int cmp_facet(const void *a, const void *b)
{
  const facet *p = a, *q = b;
  for (int i = 0; i < 3; ++i)
    if (p->key[i] != q->key[i]) return p->key[i] < q->key[i] ? -1 : 1;
  return 0;
}

/* Q4, H8: one point per element, its centroid */
static demfem_code centroid_samples(const demfem_fe *fe, const double *U, int32_t ne, int dim, samples *S,
                                    demfem_error *err)
{
  double *qs = malloc((size_t)ne * 9 * sizeof *qs), *qm = malloc((size_t)ne * 9 * sizeof *qm);
  S->x = malloc((size_t)ne * dim * sizeof *S->x);
  S->v = malloc((size_t)ne * NCOMP * sizeof *S->v);
  S->eptr = malloc(((size_t)ne + 1) * sizeof *S->eptr);
  S->eidx = malloc(((size_t)ne + 1) * sizeof *S->eidx);
  demfem_code rc = DEMFEM_OK;
  if (!qs || !qm || !S->x || !S->v || !S->eptr || !S->eidx)
    rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "stress_recover: out of memory");
  if (!rc) rc = demfem_fe_stress_centroid(fe, U, qs, qm, S->x, err);
  if (!rc) {
    S->n = ne;
    for (int32_t e = 0; e < ne; ++e) {
      memcpy(S->v + (size_t)e * NCOMP, qs + (size_t)e * 9, 9 * sizeof *qs);
      memcpy(S->v + (size_t)e * NCOMP + 9, qm + (size_t)e * 9, 9 * sizeof *qm);
      S->eptr[e] = e;
      S->eidx[e] = e;
    }
    S->eptr[ne] = ne;
  }
  free(qs);
  free(qm);
  return rc;
}

/* T3, T4: one point per interior facet, its centroid, with the mean stress of
 * the two elements that share it */
static demfem_code facet_samples(const demfem_fe *fe, const double *U, samples *S, demfem_error *err)
{
  const demfem_mesh *mesh = demfem_fe_mesh(fe);
  demfem_elem_type t = demfem_mesh_elem_type(mesh);
  int dim = demfem_mesh_dim(mesh), npe = dim + 1, nd = demfem_fe_ndof_per_node(fe);
  int32_t ne = demfem_mesh_num_elems(mesh);
  const int32_t *conn = demfem_mesh_connectivity(mesh);
  const double *x = demfem_mesh_coords(mesh);
  size_t nf = (size_t)ne * npe;
  facet *F = malloc((nf + 1) * sizeof *F);
  S->x = malloc((nf / 2 + 1) * dim * sizeof *S->x);
  S->v = malloc((nf / 2 + 1) * NCOMP * sizeof *S->v);
  S->eptr = calloc((size_t)ne + 1, sizeof *S->eptr);
  S->eidx = malloc((nf + 1) * sizeof *S->eidx);
  if (!F || !S->x || !S->v || !S->eptr || !S->eidx) {
    free(F);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "stress_recover: out of memory");
  }
  for (int32_t e = 0; e < ne; ++e)
    for (int f = 0; f < npe; ++f) {
      facet *q = &F[(size_t)e * npe + f];
      int k = 0;
      q->key[2] = -1;
      for (int i = 0; i < npe; ++i)
        if (i != f) q->key[k++] = conn[(size_t)e * npe + i];
      for (int i = 1; i < k; ++i)
        for (int j = i; j > 0 && q->key[j - 1] > q->key[j]; --j) {
          int32_t tmp = q->key[j];
          q->key[j] = q->key[j - 1];
          q->key[j - 1] = tmp;
        }
      q->elem = e;
      q->f = f;
    }
  qsort(F, nf, sizeof *F, cmp_facet);
  demfem_code rc = DEMFEM_OK;
  S->n = 0;
  for (size_t i = 0, j; i < nf && !rc; i = j) {
    for (j = i + 1; j < nf && !cmp_facet(&F[i], &F[j]); ++j) {
    }
    if (j - i != 2) continue; /* boundary facet */
    double *xs = S->x + (size_t)S->n * dim, *vs = S->v + (size_t)S->n * NCOMP;
    memset(xs, 0, dim * sizeof *xs);
    memset(vs, 0, NCOMP * sizeof *vs);
    for (int side = 0; side < 2 && !rc; ++side) {
      const facet *q = &F[i + side];
      const int32_t *c = conn + (size_t)q->elem * npe;
      double xe[12], ue[24], xi[3] = {0, 0, 0}, sg[9], mm[9];
      for (int a = 0; a < npe; ++a) {
        for (int d = 0; d < dim; ++d) xe[a * dim + d] = x[(size_t)c[a] * dim + d];
        for (int d = 0; d < nd; ++d) ue[a * nd + d] = U[(size_t)c[a] * nd + d];
        /* natural coordinates: vertex 0 at the origin, vertex a at unit vector a-1 */
        if (a != q->f && a > 0) xi[a - 1] += 1.0 / dim;
        if (side == 0 && a != q->f)
          for (int d = 0; d < dim; ++d) xs[d] += xe[a * dim + d] / dim;
      }
      rc = demfem_elem_stress_at(t, demfem_fe_elem_material(fe, q->elem), xe, ue, xi, sg, mm, err);
      for (int k = 0; k < 9 && !rc; ++k) {
        vs[k] += 0.5 * sg[k];
        vs[9 + k] += 0.5 * mm[k];
      }
      S->eptr[q->elem + 1]++;
    }
    F[i].f = F[i + 1].f = -1 - (int)S->n; /* mark the pair with its sample */
    S->n++;
  }
  if (!rc) {
    for (int32_t e = 0; e < ne; ++e) S->eptr[e + 1] += S->eptr[e];
    int32_t *fill = malloc(((size_t)ne + 1) * sizeof *fill);
    if (!fill) rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "stress_recover: out of memory");
    if (fill) {
      memcpy(fill, S->eptr, (size_t)ne * sizeof *fill);
      for (size_t i = 0; i < nf; ++i)
        if (F[i].f < 0) S->eidx[fill[F[i].elem]++] = -1 - F[i].f;
      free(fill);
    }
  }
  free(F);
  return rc;
}

demfem_code demfem_fe_stress_recover(const demfem_fe *fe, const double *U, double *sig, double *m,
                                     demfem_error *err)
{
  if (!fe || !U) return demfem_error_set(err, DEMFEM_ERR_ARG, "stress_recover: NULL argument");
  const demfem_mesh *mesh = demfem_fe_mesh(fe);
  demfem_elem_type type = demfem_mesh_elem_type(mesh);
  int dim = demfem_mesh_dim(mesh), npe = demfem_elem_num_nodes(type);
  int32_t nn = demfem_mesh_num_nodes(mesh), ne = demfem_mesh_num_elems(mesh);
  const int32_t *conn = demfem_mesh_connectivity(mesh);
  const double *x = demfem_mesh_coords(mesh);
  samples S = {0, NULL, NULL, NULL, NULL};
  double *acc = calloc((size_t)nn * NCOMP, sizeof *acc), *ls = malloc((size_t)nn * 9 * sizeof *ls);
  double *lm = malloc((size_t)nn * 9 * sizeof *lm);
  int32_t *cnt = calloc((size_t)nn, sizeof *cnt), *ptr = calloc((size_t)nn + 1, sizeof *ptr);
  int32_t *n2e = malloc(((size_t)ne * npe + 1) * sizeof *n2e), *stamp = malloc((size_t)nn * sizeof *stamp);
  int64_t *sstamp = NULL; /* last patch that listed each sampling point */
  int32_t *list = NULL;
  unsigned char *bnd = malloc((size_t)nn + 1);
  demfem_code rc = DEMFEM_OK;
  if (!acc || !ls || !lm || !cnt || !ptr || !n2e || !stamp || !bnd) {
    rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "stress_recover: out of memory");
    goto done;
  }
  rc = type == DEMFEM_Q4 || type == DEMFEM_H8 ? centroid_samples(fe, U, ne, dim, &S, err)
                                             : facet_samples(fe, U, &S, err);
  if (!rc) rc = demfem_fe_stress_nodes(fe, U, ls, lm, err); /* fallback values */
  if (!rc) rc = demfem_mesh_boundary_nodes(mesh, bnd, err);
  if (rc) goto done;
  sstamp = malloc(((size_t)S.n + 1) * sizeof *sstamp);
  list = malloc(((size_t)S.n + 1) * sizeof *list);
  if (!sstamp || !list) {
    rc = demfem_error_set(err, DEMFEM_ERR_ALLOC, "stress_recover: out of memory");
    goto done;
  }
  for (int32_t k = 0; k < S.n; ++k) sstamp[k] = -1;
  /* node -> elements */
  for (size_t k = 0; k < (size_t)ne * npe; ++k) ptr[conn[k] + 1]++;
  for (int32_t a = 0; a < nn; ++a) ptr[a + 1] += ptr[a];
  memcpy(stamp, ptr, (size_t)nn * sizeof *stamp);
  for (int32_t e = 0; e < ne; ++e)
    for (int i = 0; i < npe; ++i) n2e[stamp[conn[(size_t)e * npe + i]]++] = e;
  for (int32_t a = 0; a < nn; ++a) stamp[a] = -1;
  patch_fit p;
  double v[NCOMP];
  /* pass 0: interior patches, for their node and the boundary nodes they
   * contain; pass 1: the nodes left (in no interior patch: a corner, a mesh
   * one element thick) use their own patch and the elements around its nodes */
  for (int pass = 0; pass < 2; ++pass)
    for (int32_t a = 0; a < nn; ++a) {
      if (pass == 0 ? bnd[a] : cnt[a] != 0) continue;
      /* the patch: sampling points of the elements around a */
      int32_t nl = 0;
      int64_t tag = (int64_t)pass * nn + a;
      for (int32_t k = ptr[a]; k < ptr[a + 1]; ++k)
        for (int32_t j = S.eptr[n2e[k]]; j < S.eptr[n2e[k] + 1]; ++j)
          if (sstamp[S.eidx[j]] != tag) sstamp[S.eidx[j]] = tag, list[nl++] = S.eidx[j];
      if (pass == 1) /* one ring of elements more: e.g. a T3 corner whose only element has one interior facet */
        for (int32_t k = ptr[a]; k < ptr[a + 1]; ++k)
          for (int i = 0; i < npe; ++i) {
            int32_t b = conn[(size_t)n2e[k] * npe + i];
            for (int32_t kb = ptr[b]; kb < ptr[b + 1]; ++kb)
              for (int32_t j = S.eptr[n2e[kb]]; j < S.eptr[n2e[kb] + 1]; ++j)
                if (sstamp[S.eidx[j]] != tag) sstamp[S.eidx[j]] = tag, list[nl++] = S.eidx[j];
          }
      if (!fit_patch(dim, list, nl, S.x, S.v, x + (size_t)a * dim, &p)) continue;
      double *r = acc + (size_t)a * NCOMP;
      eval_patch(&p, dim, x + (size_t)a * dim, r);
      cnt[a] = pass == 0 ? 1 : -1; /* -1: an own-patch value, not a sum */
      if (pass == 1) continue;
      for (int32_t k = ptr[a]; k < ptr[a + 1]; ++k)
        for (int i = 0; i < npe; ++i) {
          int32_t b = conn[(size_t)n2e[k] * npe + i];
          if (!bnd[b] || stamp[b] == a) continue;
          stamp[b] = a;
          eval_patch(&p, dim, x + (size_t)b * dim, v);
          for (int c = 0; c < NCOMP; ++c) acc[(size_t)b * NCOMP + c] += v[c];
          cnt[b]++;
        }
    }
  for (int32_t a = 0; a < nn; ++a) {
    double *r = acc + (size_t)a * NCOMP;
    if (cnt[a] > 0) {
      for (int c = 0; c < NCOMP; ++c) r[c] /= cnt[a];
    } else if (cnt[a] == 0) { /* no patch can carry a linear fit: the L2 projection */
      memcpy(r, ls + (size_t)a * 9, 9 * sizeof *r);
      memcpy(r + 9, lm + (size_t)a * 9, 9 * sizeof *r);
    }
    if (sig) memcpy(sig + (size_t)a * 9, r, 9 * sizeof *r);
    if (m) memcpy(m + (size_t)a * 9, r + 9, 9 * sizeof *r);
  }
done:
  free(S.x), free(S.v), free(S.eptr), free(S.eidx), free(sstamp), free(list);
  free(acc), free(ls), free(lm), free(cnt), free(ptr), free(n2e), free(stamp), free(bnd);
  return rc;
}
