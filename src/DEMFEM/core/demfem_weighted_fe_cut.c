/* libdemfem: the continuum share of affine elements that a band end crosses, integrated
 * exactly by moment fitting (see demfem_weighted_fe.h, demfem_wfe_cut_weights). */
#include "demfem_weighted_fe.h"

#include <math.h>
#include <string.h>

#include "demfem_element.h"

/* 6-point Gauss-Legendre on [0, 1], for the collapsed rules of the pieces */
static const double g[6] = {0.03376524289842397, 0.16939530676686776, 0.38069040695840151,
                            0.61930959304159849, 0.83060469323313224, 0.96623475710157603};
static const double gw[6] = {0.08566224618958487, 0.18038078652406947, 0.23395696728634569,
                             0.23395696728634569, 0.18038078652406947, 0.08566224618958487};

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

/* monomials of the element's integrand space: Q4 xi^a eta^b, a, b <= 2 (9); T3 a + b <= 2 (6);
 * H8 xi^a eta^b zeta^c, a, b, c <= 2 (27); T4 a + b + c <= 2 (10) */
static int monomials(demfem_elem_type type, const double *xi, double *p)
{
  const int dim = demfem_elem_dim(type), simplex = type == DEMFEM_T3 || type == DEMFEM_T4;
  int n = 0;
  for (int c = 0; c <= (dim == 3 ? 2 : 0); ++c)
    for (int b = 0; b <= 2; ++b)
      for (int a = 0; a <= 2; ++a) {
        if (simplex && a + b + c > 2) continue;
        p[n++] = pow(xi[0], a) * pow(xi[1], b) * (dim == 3 ? pow(xi[2], c) : 1.0);
      }
  return n;
}

/* b[k] += int over polygon p[n] of (1 - w(s)) p_k, with w one polynomial of degree <= 3 on it:
 * fan triangles, each by the collapsed (Duffy) 6 x 6 Gauss rule (exact for degree <= 10) */
static void integrate_piece(demfem_elem_type type, const cut_vertex *p, int n,
                            demfem_weight_profile profile, double s0, double s1, double *b)
{
  double pk[27];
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

/* 3d: a tetrahedron of the reference element, its corners with s */
typedef struct {
  double xi[3], s;
} cut_vertex3;

/* the point of edge a-b where s = c */
static cut_vertex3 edge_point(const cut_vertex3 *a, const cut_vertex3 *b, double c)
{
  const double t = (a->s - c) / (a->s - b->s);
  cut_vertex3 v;
  for (int i = 0; i < 3; ++i) v.xi[i] = a->xi[i] + t * (b->xi[i] - a->xi[i]);
  v.s = c;
  return v;
}

static void set_tet(cut_vertex3 *out, cut_vertex3 a, cut_vertex3 b, cut_vertex3 c, cut_vertex3 d)
{
  out[0] = a, out[1] = b, out[2] = c, out[3] = d;
}

/* a prism with triangles (a, b, c) and (a2, b2, c2), as three tetrahedra */
static int prism(cut_vertex3 *out, cut_vertex3 a, cut_vertex3 b, cut_vertex3 c, cut_vertex3 a2,
                 cut_vertex3 b2, cut_vertex3 c2)
{
  set_tet(out, a, b, c, a2);
  set_tet(out + 4, b, c, a2, b2);
  set_tet(out + 8, c, a2, b2, c2);
  return 3;
}

/* the part of tetrahedron t[4] with sign * (s - c) >= 0, as 0 to 3 tetrahedra out[][4] */
static int clip_tet(const cut_vertex3 *t, double c, double sign, cut_vertex3 *out)
{
  int in[4], ex[4], ni = 0, no = 0;
  for (int k = 0; k < 4; ++k) {
    if (sign * (t[k].s - c) >= 0)
      in[ni++] = k;
    else
      ex[no++] = k;
  }
  if (ni == 0) return 0;
  if (ni == 4) {
    set_tet(out, t[0], t[1], t[2], t[3]);
    return 1;
  }
  if (ni == 1) {
    const cut_vertex3 *p = &t[in[0]];
    set_tet(out, *p, edge_point(p, &t[ex[0]], c), edge_point(p, &t[ex[1]], c), edge_point(p, &t[ex[2]], c));
    return 1;
  }
  if (ni == 3) { /* the tetrahedron less the corner beyond the plane */
    const cut_vertex3 *q = &t[ex[0]];
    return prism(out, t[in[0]], t[in[1]], t[in[2]], edge_point(&t[in[0]], q, c),
                 edge_point(&t[in[1]], q, c), edge_point(&t[in[2]], q, c));
  }
  const cut_vertex3 *p0 = &t[in[0]], *p1 = &t[in[1]], *q0 = &t[ex[0]], *q1 = &t[ex[1]];
  return prism(out, *p0, edge_point(p0, q0, c), edge_point(p0, q1, c), *p1, edge_point(p1, q0, c),
               edge_point(p1, q1, c));
}

/* b[k] += int over tetrahedron t[4] of (1 - w(s)) p_k, w one polynomial of degree <= 3 on it:
 * the collapsed (Duffy) 6 x 6 x 6 Gauss rule, exact for degree <= 9 (monomials of degree 6
 * times a cubic) */
static void integrate_tet(demfem_elem_type type, const cut_vertex3 *t, demfem_weight_profile profile,
                          double s0, double s1, double *b)
{
  double e[3][3];
  for (int d = 0; d < 3; ++d) {
    e[0][d] = t[1].xi[d] - t[0].xi[d];
    e[1][d] = t[2].xi[d] - t[1].xi[d];
    e[2][d] = t[3].xi[d] - t[2].xi[d];
  }
  const double det = fabs(e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                          e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                          e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]));
  if (det == 0.0) return;
  double pk[27];
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 6; ++k) {
        const double u = g[i], uv = g[i] * g[j], uvw = uv * g[k];
        const double wt = gw[i] * gw[j] * gw[k] * u * uv * det;
        double xi[3];
        for (int d = 0; d < 3; ++d) xi[d] = t[0].xi[d] + u * e[0][d] + uv * e[1][d] + uvw * e[2][d];
        const double s = t[0].s + u * (t[1].s - t[0].s) + uv * (t[2].s - t[1].s) + uvw * (t[3].s - t[2].s);
        const double cw = 1.0 - demfem_weight_profile_eval(profile, s, s0, s1);
        const int nk = monomials(type, xi, pk);
        for (int m = 0; m < nk; ++m) b[m] += wt * cw * pk[m];
      }
}

/* b[k] = int over the reference element of (1 - w) p_k: its tetrahedra (an H8 cube as the six
 * around its diagonal 0-6) clipped at s0 and s1 */
static void integrate_3d(demfem_elem_type type, const double *sn, demfem_weight_profile profile,
                         double s0, double s1, double *b)
{
  static const double hc[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                  {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
  static const double tc[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  static const int cube[6][4] = {{0, 1, 2, 6}, {0, 1, 5, 6}, {0, 3, 2, 6},
                                 {0, 3, 7, 6}, {0, 4, 5, 6}, {0, 4, 7, 6}};
  static const int simplex[1][4] = {{0, 1, 2, 3}};
  const int hex = type == DEMFEM_H8, ntet = hex ? 6 : 1;
  for (int m = 0; m < 27; ++m) b[m] = 0.0;
  for (int k = 0; k < ntet; ++k) {
    cut_vertex3 t[4], lo[12], rest[12], mid[36], hi[36];
    for (int a = 0; a < 4; ++a) {
      const int corner = hex ? cube[k][a] : simplex[0][a];
      memcpy(t[a].xi, hex ? hc[corner] : tc[corner], sizeof t[a].xi);
      t[a].s = sn[corner];
    }
    const int nlo = clip_tet(t, s0, -1.0, lo); /* s <= s0 */
    for (int i = 0; i < nlo; ++i) integrate_tet(type, lo + 4 * i, profile, s0, s1, b);
    const int nrest = clip_tet(t, s0, 1.0, rest); /* s >= s0 */
    for (int i = 0; i < nrest; ++i) {
      if (profile == DEMFEM_WEIGHT_STEP) {
        integrate_tet(type, rest + 4 * i, profile, s0, s1, b);
        continue;
      }
      const int nmid = clip_tet(rest + 4 * i, s1, -1.0, mid); /* s0 <= s <= s1 */
      for (int j = 0; j < nmid; ++j) integrate_tet(type, mid + 4 * j, profile, s0, s1, b);
      const int nhi = clip_tet(rest + 4 * i, s1, 1.0, hi); /* s >= s1 */
      for (int j = 0; j < nhi; ++j) integrate_tet(type, hi + 4 * j, profile, s0, s1, b);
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
  /* affine: a Q4 must be a parallelogram (X0 + X2 = X1 + X3), an H8 a parallelepiped (every
   * corner where the map through corners 0, 1, 3, 4 puts it) */
  if (type == DEMFEM_Q4) {
    double skew = 0.0;
    for (int d = 0; d < 2; ++d) {
      const double *x0 = X + (size_t)conn[0] * 2, *x1 = X + (size_t)conn[1] * 2;
      const double *x2 = X + (size_t)conn[2] * 2, *x3 = X + (size_t)conn[3] * 2;
      skew = fmax(skew, fabs(x0[d] + x2[d] - x1[d] - x3[d]));
      size = fmax(size, fabs(x2[d] - x0[d]));
    }
    if (skew > 1e-12 * size) return DEMFEM_OK;
  } else if (type == DEMFEM_H8) {
    static const int uvt[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                  {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    const double *x0 = X + (size_t)conn[0] * 3, *x1 = X + (size_t)conn[1] * 3;
    const double *x3 = X + (size_t)conn[3] * 3, *x4 = X + (size_t)conn[4] * 3;
    double skew = 0.0;
    for (int a = 0; a < 8; ++a)
      for (int d = 0; d < 3; ++d) {
        const double xa = X[(size_t)conn[a] * 3 + d];
        const double affine = x0[d] + uvt[a][0] * (x1[d] - x0[d]) + uvt[a][1] * (x3[d] - x0[d]) +
                              uvt[a][2] * (x4[d] - x0[d]);
        skew = fmax(skew, fabs(xa - affine));
        size = fmax(size, fabs(xa - x0[d]));
      }
    if (skew > 1e-12 * size) return DEMFEM_OK;
  }
  double xi[DEMFEM_MAX_QP * 3], wq[DEMFEM_MAX_QP];
  int nq;
  demfem_code rc = demfem_quadrature(type, order, &nq, xi, wq, err);
  if (rc) return rc;
  double V[DEMFEM_MAX_QP][27], A[27 * 27] = {0}, r[27], y0[DEMFEM_MAX_QP];
  if (nq < monomials(type, xi, V[0])) return DEMFEM_OK; /* too few points to match the moments */

  /* the reference element with s at its corners, cut into the pieces where w is one polynomial */
  double b[27] = {0};
  if (dim == 3) {
    integrate_3d(type, sn, profile, s0, s1, b);
  } else {
    cut_vertex poly[4], p1[8], p2[8], p3[8];
    const double qc[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}, tc[3][2] = {{0, 0}, {1, 0}, {0, 1}};
    const int nc = (type == DEMFEM_Q4) ? 4 : 3;
    for (int a = 0; a < nc; ++a) {
      memcpy(poly[a].xi, type == DEMFEM_Q4 ? qc[a] : tc[a], sizeof poly[a].xi);
      poly[a].s = sn[a];
    }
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
  }

  /* y_q = c_q wq_q closest to the pointwise values (in the wq-weighted norm) such that
   * sum_q y_q p_k(xi_q) = b_k for every monomial: y = y0 + D V (V^T D V)^-1 (b - V^T y0),
   * D = diag(wq) */
  int nk = 0;
  for (int q = 0; q < nq; ++q) {
    const double *x = xi + dim * q;
    nk = monomials(type, x, V[q]);
    /* s at the point: s is affine in xi */
    double sq;
    if (type == DEMFEM_Q4 || type == DEMFEM_H8) {
      const double u = 0.5 * (1 + x[0]), v = 0.5 * (1 + x[1]);
      sq = sn[0] + u * (sn[1] - sn[0]) + v * (sn[3] - sn[0]);
      if (type == DEMFEM_H8) sq += 0.5 * (1 + x[2]) * (sn[4] - sn[0]);
    } else {
      sq = sn[0] + x[0] * (sn[1] - sn[0]) + x[1] * (sn[2] - sn[0]);
      if (type == DEMFEM_T4) sq += x[2] * (sn[3] - sn[0]);
    }
    y0[q] = (1.0 - demfem_weight_profile_eval(profile, sq, s0, s1)) * wq[q];
  }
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
