/* libdemfem: point location (uniform grid + inverse isoparametric maps).
 * See demfem_locate.h. */
#include "demfem_locate.h"

#include "demfem_element.h"

#include <float.h>
#include <stdint.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

struct demfem_locator {
  const demfem_mesh *mesh;
  demfem_elem_type type;
  int dim, npe;
  int32_t num_elems;
  double lo[3], inv_h[3]; /* grid origin and inverse cell size */
  int32_t n[3];           /* cells per axis (1 in unused axes) */
  double box_lo[3], box_hi[3]; /* mesh bounding box, enlarged by the tolerance */
  double *ebox;           /* [num_elems][2][dim] element bounding boxes, enlarged */
  size_t *cell_start;     /* [ncells + 1] */
  int32_t *cell_elems;    /* element lists of the cells, ascending */
};

/* max without the libm call (operands here are never NaN: x passed the
 * bounding-box tests, which reject NaN) */
static inline double dmax(double a, double b) { return a > b ? a : b; }

/* ------------------------------------------------------------------------ */
/* x(xi) and J[i][j] = dx_i/dxi_j of a Q4 (dim 2) or H8 (dim 3) with corner
 * coordinates X[a][dim], from the shape functions of demfem_element.h */
static void iso_map(demfem_elem_type type, int dim, const double *X, const double *xi, double *x,
                    double J[3][3])
{
  double N[8], dN[8 * 3];
  demfem_shape(type, xi, N, dN);
  /* fixed loop bounds per dimension, so the compiler unrolls them */
  if (dim == 2) {
    double x0 = 0, x1 = 0, j00 = 0, j01 = 0, j10 = 0, j11 = 0;
    for (int a = 0; a < 4; ++a) {
      const double *Xa = X + 2 * a, *d = dN + 2 * a;
      x0 += N[a] * Xa[0];
      x1 += N[a] * Xa[1];
      j00 += Xa[0] * d[0];
      j01 += Xa[0] * d[1];
      j10 += Xa[1] * d[0];
      j11 += Xa[1] * d[1];
    }
    x[0] = x0, x[1] = x1;
    J[0][0] = j00, J[0][1] = j01, J[1][0] = j10, J[1][1] = j11;
    return;
  }
  for (int i = 0; i < 3; ++i) {
    x[i] = 0.0;
    for (int j = 0; j < 3; ++j) J[i][j] = 0.0;
  }
  for (int a = 0; a < 8; ++a) {
    const double *Xa = X + 3 * a, *d = dN + 3 * a;
    for (int i = 0; i < 3; ++i) {
      x[i] += N[a] * Xa[i];
      for (int j = 0; j < 3; ++j) J[i][j] += Xa[i] * d[j];
    }
  }
}

/* Solve A y = b (dim 2 or 3) by Cramer's rule; returns 0 if singular. */
static int solve_small(int dim, double A[3][3], const double *b, double *y)
{
  if (dim == 2) {
    double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    if (!(fabs(det) > 0.0) || !isfinite(det)) return 0;
    y[0] = (b[0] * A[1][1] - A[0][1] * b[1]) / det;
    y[1] = (A[0][0] * b[1] - b[0] * A[1][0]) / det;
    return 1;
  }
  double c00 = A[1][1] * A[2][2] - A[1][2] * A[2][1];
  double c01 = A[1][2] * A[2][0] - A[1][0] * A[2][2];
  double c02 = A[1][0] * A[2][1] - A[1][1] * A[2][0];
  double det = A[0][0] * c00 + A[0][1] * c01 + A[0][2] * c02;
  if (!(fabs(det) > 0.0) || !isfinite(det)) return 0;
  double inv[3][3] = {
      {c00, A[0][2] * A[2][1] - A[0][1] * A[2][2], A[0][1] * A[1][2] - A[0][2] * A[1][1]},
      {c01, A[0][0] * A[2][2] - A[0][2] * A[2][0], A[0][2] * A[1][0] - A[0][0] * A[1][2]},
      {c02, A[0][1] * A[2][0] - A[0][0] * A[2][1], A[0][0] * A[1][1] - A[0][1] * A[1][0]}};
  for (int i = 0; i < 3; ++i) y[i] = (inv[i][0] * b[0] + inv[i][1] * b[1] + inv[i][2] * b[2]) / det;
  return 1;
}

static double norm2(int dim, const double *v)
{
  double s = 0.0;
  for (int i = 0; i < dim; ++i) s += v[i] * v[i];
  return sqrt(s);
}

/* Excess of xi over the reference element (<= 0 inside), in natural
 * coordinates; +inf for a NaN xi (never inside). */
static double outside_by(demfem_elem_type type, int dim, const double *xi)
{
  double e = -INFINITY;
  for (int i = 0; i < dim; ++i)
    if (xi[i] != xi[i]) return INFINITY;
  if (type == DEMFEM_T3 || type == DEMFEM_T4) {
    double s = 0.0;
    for (int i = 0; i < dim; ++i) {
      e = dmax(e, -xi[i]);
      s += xi[i];
    }
    e = dmax(e, s - 1.0);
  } else {
    for (int i = 0; i < dim; ++i) e = dmax(e, fabs(xi[i]) - 1.0);
  }
  return e;
}

/* Cheap exact rejection for Q4/H8 before Newton: x(xi) is a convex
 * combination of the nodes on the reference element, so the element lies in
 * {y : n.y <= max_a n.X_a} for any direction n.  With the face normals as
 * directions this is tight (Q4: exact for convex quads).  pad (a length)
 * keeps points within the tolerance from being rejected. */
static int hull_reject(int dim, const double *X, const double *x, double pad)
{
  if (dim == 2) {
    for (int e = 0; e < 4; ++e) {
      const double *a = X + 2 * e, *b = X + 2 * ((e + 1) % 4);
      double n[2] = {b[1] - a[1], a[0] - b[0]};
      double m = -INFINITY;
      for (int k = 0; k < 4; ++k) m = dmax(m, n[0] * X[2 * k] + n[1] * X[2 * k + 1]);
      if (n[0] * x[0] + n[1] * x[1] > m + pad * sqrt(n[0] * n[0] + n[1] * n[1])) return 1;
    }
    return 0;
  }
  static const int face[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                 {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  for (int f = 0; f < 6; ++f) {
    const double *a = X + 3 * face[f][0], *b = X + 3 * face[f][1], *c = X + 3 * face[f][2],
                 *d = X + 3 * face[f][3];
    double p[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]}, q[3] = {d[0] - b[0], d[1] - b[1], d[2] - b[2]};
    double n[3] = {p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]};
    double m = -INFINITY;
    for (int k = 0; k < 8; ++k) m = dmax(m, n[0] * X[3 * k] + n[1] * X[3 * k + 1] + n[2] * X[3 * k + 2]);
    if (n[0] * x[0] + n[1] * x[1] + n[2] * x[2] > m + pad * norm2(3, n)) return 1;
  }
  return 0;
}

enum { INV_OK = 0, INV_OUTSIDE = 1, INV_NOCONV = 2 };

/* Natural coordinates of x in the element with corner coordinates X. */
static int inverse_map(demfem_elem_type type, int dim, const double *X, const double *x, double *xi)
{
  if (type == DEMFEM_T3 || type == DEMFEM_T4) {
    double A[3][3], b[3];
    for (int i = 0; i < dim; ++i) {
      b[i] = x[i] - X[i];
      for (int j = 0; j < dim; ++j) A[i][j] = X[(j + 1) * dim + i] - X[i];
    }
    return solve_small(dim, A, b, xi) ? INV_OK : INV_NOCONV;
  }
  /* damped Newton from the element centre: halve the step until the
   * residual decreases, which keeps distorted elements from overshooting */
  double r[3], xx[3], J[3][3], dxi[3], trial[3];
  for (int i = 0; i < dim; ++i) xi[i] = 0.0;
  iso_map(type, dim, X, xi, xx, J);
  for (int i = 0; i < dim; ++i) r[i] = x[i] - xx[i];
  /* residual at round-off: relative to the element size, but not below the
   * rounding of the coordinates themselves (small elements far from 0) */
  double rn = norm2(dim, r), size = 0.0, xmag = 0.0;
  for (int a = 0; a < (dim == 2 ? 4 : 8); ++a)
    for (int i = 0; i < dim; ++i) {
      size = dmax(size, fabs(X[a * dim + i] - X[i]));
      xmag = dmax(xmag, fabs(X[a * dim + i]));
    }
  const double rfloor = 1e-14 * size + 32.0 * DBL_EPSILON * xmag;
  for (int it = 0; it < 60; ++it) {
    if (!solve_small(dim, J, r, dxi)) return outside_by(type, dim, xi) < 0.1 ? INV_NOCONV : INV_OUTSIDE;
    /* converged: Newton converges quadratically, so after a step below 1e-9
     * the error is O(1e-18) (times the element's nonlinearity): take it */
    if (norm2(dim, dxi) < 1e-9 || rn <= rfloor) {
      for (int i = 0; i < dim; ++i) xi[i] += dxi[i];
      return INV_OK;
    }
    double step = 1.0, rn_new = INFINITY, Jt[3][3], rt[3];
    int k;
    for (k = 0; k < 12; ++k, step *= 0.5) {
      for (int i = 0; i < dim; ++i) trial[i] = xi[i] + step * dxi[i];
      iso_map(type, dim, X, trial, xx, Jt);
      for (int i = 0; i < dim; ++i) rt[i] = x[i] - xx[i];
      rn_new = norm2(dim, rt);
      if (rn_new < rn) break;
    }
    /* no decrease along the Newton direction: converged if the residual is
     * at round-off (an ill-conditioned J keeps |dxi| large), else stuck */
    if (k == 12) return rn <= 1e3 * rfloor ? INV_OK : (outside_by(type, dim, xi) < 0.1 ? INV_NOCONV : INV_OUTSIDE);
    for (int i = 0; i < dim; ++i) {
      xi[i] = trial[i];
      r[i] = rt[i];
    }
    memcpy(J, Jt, sizeof J);
    rn = rn_new;
    /* far outside the reference element after the initial steps: the point
     * is outside (the map is one-to-one there only near the element) */
    if (it >= 4 && outside_by(type, dim, xi) > 1.0) return INV_OUTSIDE;
  }
  /* not converged (60 iterations or stagnation): an error only if the point
   * might be inside */
  return outside_by(type, dim, xi) < 0.1 ? INV_NOCONV : INV_OUTSIDE;
}

/* ------------------------------------------------------------------------ */

static int32_t clamp_cell(double v, int32_t n)
{
  if (!(v > 0.0)) return 0; /* also NaN */
  if (v >= (double)n) return n - 1;
  return (int32_t)v;
}

demfem_code demfem_locator_create(const demfem_mesh *mesh, demfem_locator **out, demfem_error *err)
{
  if (!out) return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_locator_create: loc is NULL");
  *out = NULL;
  if (!mesh) return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_locator_create: mesh is NULL");
  demfem_locator *L = calloc(1, sizeof *L);
  if (!L) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "demfem_locator_create: out of memory");
  L->mesh = mesh;
  L->type = demfem_mesh_elem_type(mesh);
  L->dim = demfem_mesh_dim(mesh);
  L->npe = demfem_elem_num_nodes(L->type);
  L->num_elems = demfem_mesh_num_elems(mesh);
  const int dim = L->dim, npe = L->npe;
  const int32_t ne = L->num_elems;
  const double *coords = demfem_mesh_coords(mesh);
  const int32_t *conn = demfem_mesh_connectivity(mesh);

  L->ebox = malloc(((size_t)ne * 2 * dim + 1) * sizeof *L->ebox);
  if (!L->ebox) goto nomem;
  double mean_ext[3] = {0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    L->box_lo[i] = INFINITY;
    L->box_hi[i] = -INFINITY;
  }
  for (int32_t e = 0; e < ne; ++e) {
    double *lo = L->ebox + (size_t)e * 2 * dim, *hi = lo + dim;
    for (int i = 0; i < dim; ++i) {
      lo[i] = INFINITY;
      hi[i] = -INFINITY;
    }
    for (int a = 0; a < npe; ++a) {
      const double *x = coords + (size_t)conn[(size_t)e * npe + a] * dim;
      for (int i = 0; i < dim; ++i) {
        lo[i] = fmin(lo[i], x[i]);
        hi[i] = fmax(hi[i], x[i]);
      }
    }
    double diag = 0.0;
    for (int i = 0; i < dim; ++i) diag = fmax(diag, hi[i] - lo[i]);
    /* enlarge by more than the natural-coordinate tolerance maps to */
    double pad = 1e3 * DEMFEM_LOCATE_TOL * diag;
    for (int i = 0; i < dim; ++i) {
      mean_ext[i] += (hi[i] - lo[i]) / ne;
      lo[i] -= pad;
      hi[i] += pad;
      L->box_lo[i] = fmin(L->box_lo[i], lo[i]);
      L->box_hi[i] = fmax(L->box_hi[i], hi[i]);
    }
  }

  /* grid: cells of about the mean element extent, at least ~1 and at most
   * ~4 per element */
  double cells = 1.0;
  for (int i = 0; i < 3; ++i) {
    L->n[i] = 1;
    L->lo[i] = 0.0;
    L->inv_h[i] = 0.0;
  }
  double nd[3] = {1, 1, 1};
  if (ne > 0) {
    for (int i = 0; i < dim; ++i) {
      double ext = L->box_hi[i] - L->box_lo[i];
      nd[i] = mean_ext[i] > 0.0 ? ceil(ext / mean_ext[i]) : 1.0;
      if (!(nd[i] >= 1.0)) nd[i] = 1.0;
      cells *= nd[i];
    }
    /* simplices: a T4 box is ~1/6 of a hex, so bounding-box sized cells
     * would list tens of elements each; refine to about one cell per element */
    if (cells < ne) {
      double f = pow((double)ne / cells, 1.0 / dim);
      cells = 1.0;
      for (int i = 0; i < dim; ++i) {
        nd[i] = ceil(nd[i] * f);
        cells *= nd[i];
      }
    }
    double cap = 4.0 * ne + 16.0;
    if (cells > cap) {
      double f = pow(cap / cells, 1.0 / dim);
      cells = 1.0;
      for (int i = 0; i < dim; ++i) {
        nd[i] = fmax(1.0, floor(nd[i] * f));
        cells *= nd[i];
      }
    }
    for (int i = 0; i < dim; ++i) {
      L->n[i] = (int32_t)nd[i];
      L->lo[i] = L->box_lo[i];
      double ext = L->box_hi[i] - L->box_lo[i];
      L->inv_h[i] = ext > 0.0 ? L->n[i] / ext : 0.0;
    }
  }
  size_t ncells = (size_t)L->n[0] * (size_t)L->n[1] * (size_t)L->n[2];

  /* count, then fill, the element lists of the cells (two passes over the
   * same cell ranges; elements in ascending order within each cell) */
  L->cell_start = calloc(ncells + 1, sizeof *L->cell_start);
  if (!L->cell_start) goto nomem;
  for (int pass = 0; pass < 2; ++pass) {
    for (int32_t e = 0; e < ne; ++e) {
      const double *lo = L->ebox + (size_t)e * 2 * dim, *hi = lo + dim;
      int32_t c0[3] = {0, 0, 0}, c1[3] = {0, 0, 0};
      for (int i = 0; i < dim; ++i) {
        c0[i] = clamp_cell((lo[i] - L->lo[i]) * L->inv_h[i], L->n[i]);
        c1[i] = clamp_cell((hi[i] - L->lo[i]) * L->inv_h[i], L->n[i]);
      }
      for (int32_t k = c0[2]; k <= c1[2]; ++k)
        for (int32_t j = c0[1]; j <= c1[1]; ++j)
          for (int32_t i = c0[0]; i <= c1[0]; ++i) {
            size_t c = ((size_t)k * L->n[1] + j) * L->n[0] + i;
            if (pass == 0) ++L->cell_start[c + 1];
            else L->cell_elems[L->cell_start[c]++] = e;
          }
    }
    if (pass == 0) {
      for (size_t c = 0; c < ncells; ++c) L->cell_start[c + 1] += L->cell_start[c];
      L->cell_elems = malloc((L->cell_start[ncells] + 1) * sizeof *L->cell_elems);
      if (!L->cell_elems) goto nomem;
    } else {
      /* the fill advanced each start to the next cell's start: shift back */
      for (size_t c = ncells; c > 0; --c) L->cell_start[c] = L->cell_start[c - 1];
      L->cell_start[0] = 0;
    }
  }
  *out = L;
  demfem_error_clear(err);
  return DEMFEM_OK;

nomem:
  demfem_locator_destroy(L);
  return demfem_error_set(err, DEMFEM_ERR_ALLOC, "demfem_locator_create: out of memory");
}

void demfem_locator_destroy(demfem_locator *L)
{
  if (!L) return;
  free(L->ebox);
  free(L->cell_start);
  free(L->cell_elems);
  free(L);
}

demfem_code demfem_locate(const demfem_locator *L, const double *x, int32_t *elem, double *xi,
                          demfem_error *err)
{
  if (elem) *elem = -1;
  if (!L || !x || !elem || !xi) return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_locate: NULL argument");
  const int dim = L->dim, npe = L->npe;
  for (int i = 0; i < dim; ++i)
    if (!(x[i] >= L->box_lo[i] && x[i] <= L->box_hi[i])) /* also rejects NaN */
      goto outside;
  int32_t c[3] = {0, 0, 0};
  for (int i = 0; i < dim; ++i) c[i] = clamp_cell((x[i] - L->lo[i]) * L->inv_h[i], L->n[i]);
  size_t cell = ((size_t)c[2] * L->n[1] + c[1]) * L->n[0] + c[0];
  const double *coords = demfem_mesh_coords(L->mesh);
  const int32_t *conn = demfem_mesh_connectivity(L->mesh);
  int32_t noconv = -1;
  for (size_t k = L->cell_start[cell]; k < L->cell_start[cell + 1]; ++k) {
    int32_t e = L->cell_elems[k];
    const double *lo = L->ebox + (size_t)e * 2 * dim, *hi = lo + dim;
    int in_box = 1;
    for (int i = 0; i < dim; ++i) in_box &= x[i] >= lo[i] && x[i] <= hi[i];
    if (!in_box) continue;
    double X[8 * 3], t[3];
    for (int a = 0; a < npe; ++a)
      memcpy(X + a * dim, coords + (size_t)conn[(size_t)e * npe + a] * dim, (size_t)dim * sizeof *X);
    if (L->type == DEMFEM_Q4 || L->type == DEMFEM_H8) {
      double size = 0.0;
      for (int i = 0; i < dim; ++i) size = dmax(size, hi[i] - lo[i]);
      if (hull_reject(dim, X, x, 1e-8 * size)) continue;
    }
    int rc = inverse_map(L->type, dim, X, x, t);
    if (rc == INV_OK && outside_by(L->type, dim, t) <= DEMFEM_LOCATE_TOL) {
      *elem = e;
      memcpy(xi, t, (size_t)dim * sizeof *xi);
      demfem_error_clear(err);
      return DEMFEM_OK;
    }
    if (rc == INV_NOCONV && noconv < 0) noconv = e;
  }
  if (noconv >= 0)
    return demfem_error_set(err, DEMFEM_ERR_INTERNAL,
                            "demfem_locate: inverse map did not converge in element %d for point "
                            "(%.17g, %.17g, %.17g)",
                            (int)noconv, x[0], x[1], dim == 3 ? x[2] : 0.0);
outside:
  return demfem_error_set(err, DEMFEM_ERR_OUTSIDE, "point (%.17g, %.17g, %.17g) is outside the mesh",
                          x[0], x[1], dim == 3 ? x[2] : 0.0);
}

demfem_code demfem_locate_points(const demfem_locator *L, int64_t n, const double *x,
                                 int32_t *elem, double *xi, int64_t *num_outside, demfem_error *err)
{
  if (num_outside) *num_outside = 0;
  if (!L || n < 0 || (n > 0 && (!x || !elem || !xi)))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_locate_points: NULL argument or n < 0");
  const int dim = L->dim;
  int64_t outside = 0;
  for (int64_t p = 0; p < n; ++p) {
    demfem_code rc = demfem_locate(L, x + (size_t)p * dim, &elem[p], xi + (size_t)p * dim, err);
    if (rc == DEMFEM_ERR_OUTSIDE) {
      for (int i = 0; i < dim; ++i) xi[(size_t)p * dim + i] = 0.0;
      ++outside;
    } else if (rc) {
      if (err) {
        char msg[DEMFEM_ERROR_MESSAGE_SIZE];
        memcpy(msg, err->message, sizeof msg);
        demfem_error_set(err, rc, "point %lld: %.400s", (long long)p, msg);
      }
      return rc;
    }
  }
  if (num_outside) *num_outside = outside;
  demfem_error_clear(err);
  return DEMFEM_OK;
}

demfem_code demfem_locate_rows(const demfem_locator *L, int64_t n, const double *x,
                               int32_t *row_ptr, int32_t *cols, double *vals, demfem_error *err)
{
  if (!L || n < 0 || !row_ptr || (n > 0 && (!x || !cols || !vals)))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_locate_rows: NULL argument or n < 0");
  if ((int64_t)n * L->npe > INT32_MAX)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "demfem_locate_rows: %lld rows overflow int32",
                            (long long)n);
  const int dim = L->dim, npe = L->npe;
  const int32_t *conn = demfem_mesh_connectivity(L->mesh);
  row_ptr[0] = 0;
  for (int64_t p = 0; p < n; ++p) {
    const double *xp = x + (size_t)p * dim;
    int32_t e;
    double xi[3];
    demfem_code rc = demfem_locate(L, xp, &e, xi, err);
    if (rc) {
      char msg[DEMFEM_ERROR_MESSAGE_SIZE];
      if (err) memcpy(msg, err->message, sizeof msg);
      return demfem_error_set(err, rc, "point %lld: %.400s", (long long)p, err ? msg : "");
    }
    demfem_shape(L->type, xi, vals + (size_t)p * npe, NULL);
    for (int a = 0; a < npe; ++a) cols[(size_t)p * npe + a] = conn[(size_t)e * npe + a];
    row_ptr[p + 1] = (int32_t)((p + 1) * npe);
  }
  demfem_error_clear(err);
  return DEMFEM_OK;
}

void demfem_locator_stats(const demfem_locator *L, int32_t *cells, double *mean_per_cell,
                          int32_t *max_per_cell)
{
  size_t ncells = (size_t)L->n[0] * (size_t)L->n[1] * (size_t)L->n[2];
  size_t mx = 0;
  for (size_t c = 0; c < ncells; ++c) {
    size_t m = L->cell_start[c + 1] - L->cell_start[c];
    if (m > mx) mx = m;
  }
  if (cells)
    for (int i = 0; i < L->dim; ++i) cells[i] = L->n[i];
  if (mean_per_cell) *mean_per_cell = ncells ? (double)L->cell_start[ncells] / (double)ncells : 0.0;
  if (max_per_cell) *max_per_cell = (int32_t)mx;
}

/* ------------------------------------------------------------------------ */
unsigned demfem_locate_face_nodes(demfem_elem_type type, const double *xi, double tol)
{
  static const signed char corner[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                           {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
  const int dim = demfem_elem_dim(type), npe = demfem_elem_num_nodes(type);
  unsigned nodes = 0;
  if (type == DEMFEM_T3 || type == DEMFEM_T4) {
    double first = 1.0;
    for (int i = 0; i < dim; ++i) first -= xi[i];
    if (first > tol) nodes |= 1u;
    for (int i = 0; i < dim; ++i)
      if (xi[i] > tol) nodes |= 1u << (i + 1);
    return nodes;
  }
  int side[3] = {0, 0, 0}; /* -1 / +1: xi on that side of the reference element, 0: neither */
  for (int i = 0; i < dim; ++i) side[i] = (xi[i] < -1.0 + tol) ? -1 : (xi[i] > 1.0 - tol) ? 1 : 0;
  for (int a = 0; a < npe; ++a) {
    int on = 1;
    for (int i = 0; i < dim; ++i) on &= (side[i] == 0 || corner[a][i] == side[i]);
    if (on) nodes |= 1u << a;
  }
  return nodes;
}
