/* libdemfem: the continuum share of 2d elements that a band end crosses, integrated exactly
 * by moment fitting (see demfem_weighted_fe.h, demfem_wfe_cut_weights). */
#include "demfem_weighted_fe.h"

#include <math.h>
#include <string.h>

#include "demfem_element.h"

/* a point of the reference plane and its s (affine in xi on an affine element) */
typedef struct {
  double xi[2], s;
} cut_vertex;

/* the part of polygon p[n] with sign * (s - c) >= 0 (Sutherland-Hodgman, one edge) */
static int clip(const cut_vertex *p, int n, double c, double sign, cut_vertex *out)
{
  int m = 0;
  for (int k = 0; k < n; ++k) {
    const cut_vertex *a = &p[k], *b = &p[(k + 1) % n];
    const double da = sign * (a->s - c), db = sign * (b->s - c);
    if (da >= 0) out[m++] = *a;
    if ((da >= 0) != (db >= 0)) {
      const double t = da / (da - db);
      cut_vertex v;
      for (int i = 0; i < 2; ++i) v.xi[i] = a->xi[i] + t * (b->xi[i] - a->xi[i]);
      v.s = c;
      out[m++] = v;
    }
  }
  return m;
}

/* monomials xi^a eta^b of the element's integrand space: Q4 a, b <= 2 (9), T3 a + b <= 2 (6) */
static int monomials(demfem_elem_type type, const double *xi, double *p)
{
  int n = 0;
  for (int b = 0; b <= 2; ++b)
    for (int a = 0; a <= 2; ++a) {
      if (type == DEMFEM_T3 && a + b > 2) continue;
      p[n++] = pow(xi[0], a) * pow(xi[1], b);
    }
  return n;
}

/* b[k] += int over polygon p[n] of (1 - w(s)) p_k, with w one polynomial of degree <= 3 on it:
 * fan triangles, each by the collapsed (Duffy) 6 x 6 Gauss rule (exact for degree <= 10) */
static void integrate_piece(demfem_elem_type type, const cut_vertex *p, int n,
                            demfem_weight_profile profile, double s0, double s1, double *b)
{
  /* Gauss-Legendre on [0, 1] */
  static const double g[6] = {0.03376524289842397, 0.16939530676686776, 0.38069040695840151,
                              0.61930959304159849, 0.83060469323313224, 0.96623475710157603};
  static const double gw[6] = {0.08566224618958487, 0.18038078652406947, 0.23395696728634569,
                               0.23395696728634569, 0.18038078652406947, 0.08566224618958487};
  double pk[9];
  for (int t = 1; t + 1 < n; ++t) {
    const cut_vertex *A = &p[0], *B = &p[t], *C = &p[t + 1];
    const double area2 = fabs((B->xi[0] - A->xi[0]) * (C->xi[1] - A->xi[1]) -
                              (B->xi[1] - A->xi[1]) * (C->xi[0] - A->xi[0]));
    if (area2 == 0.0) continue;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) {
        const double u = g[i], v = g[j], wt = gw[i] * gw[j] * u * area2;
        double xi[2];
        for (int d = 0; d < 2; ++d)
          xi[d] = A->xi[d] + u * (B->xi[d] - A->xi[d]) + u * v * (C->xi[d] - B->xi[d]);
        const double s = A->s + u * (B->s - A->s) + u * v * (C->s - B->s);
        const double cw = 1.0 - demfem_weight_profile_eval(profile, s, s0, s1);
        const int nk = monomials(type, xi, pk);
        for (int k = 0; k < nk; ++k) b[k] += wt * cw * pk[k];
      }
  }
}

/* Cholesky solve of the SPD system A[n][n] x = b in place; 0 if A is not SPD */
static int cholesky_solve(double *A, int n, double *b)
{
  for (int j = 0; j < n; ++j) {
    double d = A[j * n + j];
    for (int k = 0; k < j; ++k) d -= A[j * n + k] * A[j * n + k];
    if (!(d > 1e-12 * fabs(A[j * n + j]) + 1e-300)) return 0;
    A[j * n + j] = sqrt(d);
    for (int i = j + 1; i < n; ++i) {
      double v = A[i * n + j];
      for (int k = 0; k < j; ++k) v -= A[i * n + k] * A[j * n + k];
      A[i * n + j] = v / A[j * n + j];
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < i; ++k) b[i] -= A[i * n + k] * b[k];
    b[i] /= A[i * n + i];
  }
  for (int i = n - 1; i >= 0; --i) {
    for (int k = i + 1; k < n; ++k) b[i] -= A[k * n + i] * b[k];
    b[i] /= A[i * n + i];
  }
  return 1;
}

demfem_code demfem_wfe_cut_weights(const demfem_mesh *mesh, int32_t e, int order,
                                   demfem_weight_profile profile, const double *dir, double s0,
                                   double s1, double *c, int *status, demfem_error *err)
{
  if (!mesh || !dir || !c || !status) return demfem_error_set(err, DEMFEM_ERR_ARG, "wfe_cut_weights: NULL argument");
  if (e < 0 || e >= demfem_mesh_num_elems(mesh))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "wfe_cut_weights: element %d of %d", (int)e, (int)demfem_mesh_num_elems(mesh));
  if (!(s0 < s1)) return demfem_error_set(err, DEMFEM_ERR_ARG, "wfe_cut_weights: band [%g, %g] needs s0 < s1", s0, s1);
  *status = DEMFEM_CUT_NONE;
  const demfem_elem_type type = demfem_mesh_elem_type(mesh);
  const int dim = demfem_mesh_dim(mesh), npe = demfem_elem_num_nodes(type);
  const int32_t *conn = demfem_mesh_connectivity(mesh) + (size_t)e * npe;
  const double *X = demfem_mesh_coords(mesh);
  double len = 0.0, sn[DEMFEM_MAX_NPE], smin = INFINITY, smax = -INFINITY, size = 0.0;
  for (int d = 0; d < dim; ++d) len += dir[d] * dir[d];
  len = sqrt(len);
  if (!(len > 0.0)) return demfem_error_set(err, DEMFEM_ERR_ARG, "wfe_cut_weights: direction has zero length");
  for (int a = 0; a < npe; ++a) {
    sn[a] = 0.0;
    for (int d = 0; d < dim; ++d) sn[a] += X[(size_t)conn[a] * dim + d] * dir[d] / len;
    smin = fmin(smin, sn[a]);
    smax = fmax(smax, sn[a]);
  }
  const int cut0 = s0 > smin && s0 < smax, cut1 = profile != DEMFEM_WEIGHT_STEP && s1 > smin && s1 < smax;
  if (!cut0 && !cut1) return DEMFEM_OK;
  *status = DEMFEM_CUT_POINTWISE;
  if (type != DEMFEM_T3 && type != DEMFEM_Q4) return DEMFEM_OK;
  /* affine: a Q4 must be a parallelogram (X0 + X2 = X1 + X3) */
  if (type == DEMFEM_Q4) {
    double skew = 0.0;
    for (int d = 0; d < 2; ++d) {
      const double *x0 = X + (size_t)conn[0] * 2, *x1 = X + (size_t)conn[1] * 2;
      const double *x2 = X + (size_t)conn[2] * 2, *x3 = X + (size_t)conn[3] * 2;
      skew = fmax(skew, fabs(x0[d] + x2[d] - x1[d] - x3[d]));
      size = fmax(size, fabs(x2[d] - x0[d]));
    }
    if (skew > 1e-12 * size) return DEMFEM_OK;
  }
  double xi[DEMFEM_MAX_QP * 3], wq[DEMFEM_MAX_QP];
  int nq;
  demfem_code rc = demfem_quadrature(type, order, &nq, xi, wq, err);
  if (rc) return rc;

  /* the reference element with s at its corners, cut into the pieces where w is one polynomial */
  cut_vertex poly[4], p1[8], p2[8], p3[8];
  const double qc[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}, tc[3][2] = {{0, 0}, {1, 0}, {0, 1}};
  const int nc = (type == DEMFEM_Q4) ? 4 : 3;
  for (int a = 0; a < nc; ++a) {
    memcpy(poly[a].xi, type == DEMFEM_Q4 ? qc[a] : tc[a], sizeof poly[a].xi);
    poly[a].s = sn[a];
  }
  double b[9] = {0};
  const int nlo = clip(poly, nc, s0, -1.0, p1); /* s <= s0 */
  integrate_piece(type, p1, nlo, profile, s0, s1, b);
  const int nrest = clip(poly, nc, s0, 1.0, p2); /* s >= s0 */
  if (profile == DEMFEM_WEIGHT_STEP) {
    integrate_piece(type, p2, nrest, profile, s0, s1, b);
  } else {
    const int nmid = clip(p2, nrest, s1, -1.0, p3); /* s0 <= s <= s1 */
    integrate_piece(type, p3, nmid, profile, s0, s1, b);
    const int nhi = clip(p2, nrest, s1, 1.0, p1); /* s >= s1 */
    integrate_piece(type, p1, nhi, profile, s0, s1, b);
  }

  /* y_q = c_q wq_q closest to the pointwise values (in the wq-weighted norm) such that
   * sum_q y_q p_k(xi_q) = b_k for every monomial: y = y0 + D V (V^T D V)^-1 (b - V^T y0),
   * D = diag(wq) */
  double V[DEMFEM_MAX_QP][9], A[81] = {0}, r[9], y0[DEMFEM_MAX_QP];
  int nk = 0;
  for (int q = 0; q < nq; ++q) {
    double Xq = 0.0;
    nk = monomials(type, xi + 2 * q, V[q]);
    /* s at the point: s is affine in xi */
    if (type == DEMFEM_Q4) {
      const double u = 0.5 * (1 + xi[2 * q]), v = 0.5 * (1 + xi[2 * q + 1]);
      Xq = sn[0] + u * (sn[1] - sn[0]) + v * (sn[3] - sn[0]);
    } else {
      Xq = sn[0] + xi[2 * q] * (sn[1] - sn[0]) + xi[2 * q + 1] * (sn[2] - sn[0]);
    }
    y0[q] = (1.0 - demfem_weight_profile_eval(profile, Xq, s0, s1)) * wq[q];
  }
  if (nq < nk) return DEMFEM_OK;
  for (int k = 0; k < nk; ++k) {
    r[k] = b[k];
    for (int q = 0; q < nq; ++q) r[k] -= V[q][k] * y0[q];
    for (int l = 0; l < nk; ++l)
      for (int q = 0; q < nq; ++q) A[k * nk + l] += V[q][k] * wq[q] * V[q][l];
  }
  if (!cholesky_solve(A, nk, r)) return DEMFEM_OK;
  for (int q = 0; q < nq; ++q) {
    double y = y0[q];
    for (int k = 0; k < nk; ++k) y += wq[q] * V[q][k] * r[k];
    c[q] = y / wq[q];
  }
  *status = DEMFEM_CUT_FITTED;
  return DEMFEM_OK;
}
