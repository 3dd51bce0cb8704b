/* libdemfem: micropolar element kernels (see demfem_element.h). */
#include "demfem_element.h"

#include <math.h>
#include <string.h>

int demfem_ndof_per_node(int dim) { return dim == 2 ? 3 : dim == 3 ? 6 : 0; }

/* ------------------------------------------------------------ shapes */

static const double Q4S[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
static const double H8S[8][3] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                 {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};

demfem_code demfem_shape(demfem_elem_type type, const double *xi, double *N, double *dN)
{
  switch (type) {
    case DEMFEM_T3:
      if (N) {
        N[0] = 1 - xi[0] - xi[1];
        N[1] = xi[0];
        N[2] = xi[1];
      }
      if (dN) {
        const double d[6] = {-1, -1, 1, 0, 0, 1};
        memcpy(dN, d, sizeof d);
      }
      return DEMFEM_OK;
    case DEMFEM_Q4:
      for (int a = 0; a < 4; ++a) {
        double sx = 1 + Q4S[a][0] * xi[0], sy = 1 + Q4S[a][1] * xi[1];
        if (N) N[a] = 0.25 * sx * sy;
        if (dN) {
          dN[2 * a] = 0.25 * Q4S[a][0] * sy;
          dN[2 * a + 1] = 0.25 * Q4S[a][1] * sx;
        }
      }
      return DEMFEM_OK;
    case DEMFEM_T4:
      if (N) {
        N[0] = 1 - xi[0] - xi[1] - xi[2];
        N[1] = xi[0];
        N[2] = xi[1];
        N[3] = xi[2];
      }
      if (dN) {
        const double d[12] = {-1, -1, -1, 1, 0, 0, 0, 1, 0, 0, 0, 1};
        memcpy(dN, d, sizeof d);
      }
      return DEMFEM_OK;
    case DEMFEM_H8:
      for (int a = 0; a < 8; ++a) {
        double s0 = 1 + H8S[a][0] * xi[0], s1 = 1 + H8S[a][1] * xi[1], s2 = 1 + H8S[a][2] * xi[2];
        if (N) N[a] = 0.125 * s0 * s1 * s2;
        if (dN) {
          dN[3 * a] = 0.125 * H8S[a][0] * s1 * s2;
          dN[3 * a + 1] = 0.125 * H8S[a][1] * s0 * s2;
          dN[3 * a + 2] = 0.125 * H8S[a][2] * s0 * s1;
        }
      }
      return DEMFEM_OK;
  }
  return DEMFEM_ERR_ARG;
}

/* ------------------------------------------------------------ quadrature */

static int gauss_1d(int n, double *x, double *w)
{
  switch (n) {
    case 1:
      x[0] = 0;
      w[0] = 2;
      return 1;
    case 2: {
      double a = 0.57735026918962576451;
      x[0] = -a, x[1] = a;
      w[0] = w[1] = 1;
      return 1;
    }
    case 3: {
      double a = 0.77459666924148337704;
      x[0] = -a, x[1] = 0, x[2] = a;
      w[0] = w[2] = 5.0 / 9, w[1] = 8.0 / 9;
      return 1;
    }
    case 4: {
      double a = 0.33998104358485626480, b = 0.86113631159405257522;
      double wa = 0.65214515486254614263, wb = 0.34785484513745385737;
      x[0] = -b, x[1] = -a, x[2] = a, x[3] = b;
      w[0] = wb, w[1] = wa, w[2] = wa, w[3] = wb;
      return 1;
    }
    case 5: {
      double a = 0.53846931010568309104, b = 0.90617984593866399280;
      double w0 = 0.56888888888888888889, wa = 0.47862867049936646804,
             wb = 0.23692688505618908751;
      x[0] = -b, x[1] = -a, x[2] = 0, x[3] = a, x[4] = b;
      w[0] = wb, w[1] = wa, w[2] = w0, w[3] = wa, w[4] = wb;
      return 1;
    }
  }
  return 0;
}

demfem_code demfem_quadrature(demfem_elem_type type, int order, int *npts, double *xi, double *w,
                              demfem_error *err)
{
  if (!npts || !xi || !w) return demfem_error_set(err, DEMFEM_ERR_ARG, "quadrature: NULL argument");
  double g[5], gw[5];
  switch (type) {
    case DEMFEM_Q4:
    case DEMFEM_H8: {
      if (!gauss_1d(order, g, gw))
        return demfem_error_set(err, DEMFEM_ERR_UNSUPPORTED,
                                "quadrature: %s order %d (supported 1..5 points per direction)",
                                demfem_elem_name(type), order);
      int n = 0;
      if (type == DEMFEM_Q4) {
        for (int j = 0; j < order; ++j)
          for (int i = 0; i < order; ++i, ++n) {
            xi[2 * n] = g[i], xi[2 * n + 1] = g[j];
            w[n] = gw[i] * gw[j];
          }
      } else {
        for (int k = 0; k < order; ++k)
          for (int j = 0; j < order; ++j)
            for (int i = 0; i < order; ++i, ++n) {
              xi[3 * n] = g[i], xi[3 * n + 1] = g[j], xi[3 * n + 2] = g[k];
              w[n] = gw[i] * gw[j] * gw[k];
            }
      }
      *npts = n;
      return DEMFEM_OK;
    }
    case DEMFEM_T3:
      if (order == 1) {
        xi[0] = xi[1] = 1.0 / 3;
        w[0] = 0.5;
        *npts = 1;
      } else if (order == 2) {
        const double p[3][2] = {{1.0 / 6, 1.0 / 6}, {2.0 / 3, 1.0 / 6}, {1.0 / 6, 2.0 / 3}};
        for (int q = 0; q < 3; ++q) {
          xi[2 * q] = p[q][0], xi[2 * q + 1] = p[q][1];
          w[q] = 1.0 / 6;
        }
        *npts = 3;
      } else if (order == 3 || order == 4) {
        /* Dunavant degree 4, 6 points */
        const double a = 0.445948490915965, wa = 0.223381589678011 / 2;
        const double b = 0.091576213509771, wb = 0.109951743655322 / 2;
        const double p[6][2] = {{a, a}, {1 - 2 * a, a}, {a, 1 - 2 * a},
                                {b, b}, {1 - 2 * b, b}, {b, 1 - 2 * b}};
        for (int q = 0; q < 6; ++q) {
          xi[2 * q] = p[q][0], xi[2 * q + 1] = p[q][1];
          w[q] = q < 3 ? wa : wb;
        }
        *npts = 6;
      } else {
        return demfem_error_set(err, DEMFEM_ERR_UNSUPPORTED, "quadrature: T3 order %d (1..4)", order);
      }
      return DEMFEM_OK;
    case DEMFEM_T4:
      if (order == 1) {
        xi[0] = xi[1] = xi[2] = 0.25;
        w[0] = 1.0 / 6;
        *npts = 1;
      } else if (order == 2) {
        const double a = 0.58541019662496845446, b = 0.13819660112501051518;
        const double p[4][3] = {{b, b, b}, {a, b, b}, {b, a, b}, {b, b, a}};
        for (int q = 0; q < 4; ++q) {
          for (int d = 0; d < 3; ++d) xi[3 * q + d] = p[q][d];
          w[q] = 1.0 / 24;
        }
        *npts = 4;
      } else {
        return demfem_error_set(err, DEMFEM_ERR_UNSUPPORTED, "quadrature: T4 order %d (1..2)", order);
      }
      return DEMFEM_OK;
  }
  return demfem_error_set(err, DEMFEM_ERR_ARG, "quadrature: invalid element type %d", (int)type);
}

/* ------------------------------------------------------------ geometry */

/* dN_dx[npe][dim] from dN_dxi and xe; returns det J. */
static inline double map_derivs(int dim, int npe, const double *restrict xe,
                                const double *restrict dNxi, double *restrict dNx)
{
  if (dim == 2) {
    double J00 = 0, J01 = 0, J10 = 0, J11 = 0; /* J[i][j] = dx_j/dxi_i */
    for (int a = 0; a < npe; ++a) {
      J00 += dNxi[2 * a] * xe[2 * a];
      J01 += dNxi[2 * a] * xe[2 * a + 1];
      J10 += dNxi[2 * a + 1] * xe[2 * a];
      J11 += dNxi[2 * a + 1] * xe[2 * a + 1];
    }
    double det = J00 * J11 - J01 * J10, id = 1.0 / det;
    double I00 = J11 * id, I01 = -J01 * id, I10 = -J10 * id, I11 = J00 * id;
    for (int a = 0; a < npe; ++a) {
      double g0 = dNxi[2 * a], g1 = dNxi[2 * a + 1];
      dNx[2 * a] = I00 * g0 + I01 * g1;
      dNx[2 * a + 1] = I10 * g0 + I11 * g1;
    }
    return det;
  }
  double J[3][3] = {{0}};
  for (int a = 0; a < npe; ++a)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) J[i][j] += dNxi[3 * a + i] * xe[3 * a + j];
  double c00 = J[1][1] * J[2][2] - J[1][2] * J[2][1];
  double c01 = J[1][2] * J[2][0] - J[1][0] * J[2][2];
  double c02 = J[1][0] * J[2][1] - J[1][1] * J[2][0];
  double det = J[0][0] * c00 + J[0][1] * c01 + J[0][2] * c02, id = 1.0 / det;
  double I[3][3];
  I[0][0] = c00 * id;
  I[1][0] = c01 * id;
  I[2][0] = c02 * id;
  I[0][1] = (J[0][2] * J[2][1] - J[0][1] * J[2][2]) * id;
  I[1][1] = (J[0][0] * J[2][2] - J[0][2] * J[2][0]) * id;
  I[2][1] = (J[0][1] * J[2][0] - J[0][0] * J[2][1]) * id;
  I[0][2] = (J[0][1] * J[1][2] - J[0][2] * J[1][1]) * id;
  I[1][2] = (J[0][2] * J[1][0] - J[0][0] * J[1][2]) * id;
  I[2][2] = (J[0][0] * J[1][1] - J[0][1] * J[1][0]) * id;
  for (int a = 0; a < npe; ++a)
    for (int j = 0; j < 3; ++j)
      dNx[3 * a + j] =
          I[j][0] * dNxi[3 * a] + I[j][1] * dNxi[3 * a + 1] + I[j][2] * dNxi[3 * a + 2];
  return det;
}

demfem_code demfem_elem_geometry(demfem_elem_type type, const double *xe, const double *xi,
                                 double *N, double *dN_dx, double *x, double *detJ,
                                 demfem_error *err)
{
  double Nl[DEMFEM_MAX_NPE], dxi[DEMFEM_MAX_NPE * 3], dx[DEMFEM_MAX_NPE * 3];
  if (demfem_shape(type, xi, Nl, dxi))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "invalid element type %d", (int)type);
  int dim = demfem_elem_dim(type), npe = demfem_elem_num_nodes(type);
  double det = map_derivs(dim, npe, xe, dxi, dx);
  if (N) memcpy(N, Nl, (size_t)npe * sizeof *N);
  if (dN_dx) memcpy(dN_dx, dx, (size_t)npe * dim * sizeof *dN_dx);
  if (x)
    for (int i = 0; i < dim; ++i) {
      x[i] = 0;
      for (int a = 0; a < npe; ++a) x[i] += Nl[a] * xe[a * dim + i];
    }
  if (detJ) *detJ = det;
  if (!(det > 0))
    return demfem_error_set(err, DEMFEM_ERR_MESH, "%s element: Jacobian determinant %g <= 0",
                            demfem_elem_name(type), det);
  return DEMFEM_OK;
}

/* ------------------------------------------------------------ constitutive point kernels */

/* 2d: from H[k][l] = u_l,k (4), phi, g[l] = phi,l -> sigma (4, row-major 2x2), m (2) */
static inline void stress2d(const demfem_material *restrict mt, const double *restrict H, double phi,
                            const double *restrict g, double *restrict s, double *restrict m)
{
  double e00 = H[0], e01 = H[1] - phi, e10 = H[2] + phi, e11 = H[3];
  double lt = mt->lambda * (e00 + e11), mk = mt->mu + mt->kappa, mu = mt->mu;
  s[0] = lt + (mk + mu) * e00;
  s[1] = mk * e01 + mu * e10;
  s[2] = mk * e10 + mu * e01;
  s[3] = lt + (mk + mu) * e11;
  m[0] = mt->beta * g[0];
  m[1] = mt->beta * g[1];
}

/* 3d: H[k][l] = u_l,k (9), phi (3), G[k][l] = phi_k,l (9) -> sigma (9), m (9) */
static inline void stress3d(const demfem_material *restrict mt, const double *restrict H,
                            const double *restrict p, const double *restrict G,
                            double *restrict s, double *restrict m)
{
  double e[9];
  e[0] = H[0], e[4] = H[4], e[8] = H[8];
  e[1] = H[1] - p[2], e[3] = H[3] + p[2];
  e[5] = H[5] - p[0], e[7] = H[7] + p[0];
  e[6] = H[6] - p[1], e[2] = H[2] + p[1];
  double lt = mt->lambda * (e[0] + e[4] + e[8]), mk = mt->mu + mt->kappa, mu = mt->mu;
  double at = mt->alpha * (G[0] + G[4] + G[8]), be = mt->beta, ga = mt->gamma;
  for (int k = 0; k < 3; ++k)
    for (int l = 0; l < 3; ++l) {
      s[3 * k + l] = mk * e[3 * k + l] + mu * e[3 * l + k];
      m[3 * k + l] = be * G[3 * k + l] + ga * G[3 * l + k];
    }
  s[0] += lt, s[4] += lt, s[8] += lt;
  m[0] += at, m[4] += at, m[8] += at;
}

/* One quadrature point: f += wd * B^T(sigma, m) for element nodal values u,
 * returns 1/2 wd (sigma:eps + m:kap).  NPE, DIM constant after inlining. */
static inline double qp_force(int dim, int npe, const demfem_material *restrict mt,
                              const double *restrict N, const double *restrict dNx, double wd,
                              const double *restrict u, double *restrict f)
{
  if (dim == 2) {
    double H[4] = {0, 0, 0, 0}, phi = 0, g[2] = {0, 0}, s[4], m[2];
    for (int a = 0; a < npe; ++a) {
      double d0 = dNx[2 * a], d1 = dNx[2 * a + 1];
      const double *ua = u + 3 * a;
      H[0] += d0 * ua[0], H[1] += d0 * ua[1];
      H[2] += d1 * ua[0], H[3] += d1 * ua[1];
      phi += N[a] * ua[2];
      g[0] += d0 * ua[2], g[1] += d1 * ua[2];
    }
    stress2d(mt, H, phi, g, s, m);
    double en = 0.5 * wd *
                (s[0] * H[0] + s[1] * (H[1] - phi) + s[2] * (H[2] + phi) + s[3] * H[3] +
                 m[0] * g[0] + m[1] * g[1]);
    for (int i = 0; i < 4; ++i) s[i] *= wd;
    m[0] *= wd, m[1] *= wd;
    double t = s[2] - s[1];
    for (int a = 0; a < npe; ++a) {
      double d0 = dNx[2 * a], d1 = dNx[2 * a + 1];
      double *fa = f + 3 * a;
      fa[0] += d0 * s[0] + d1 * s[2];
      fa[1] += d0 * s[1] + d1 * s[3];
      fa[2] += d0 * m[0] + d1 * m[1] + N[a] * t;
    }
    return en;
  }
  double H[9] = {0}, p[3] = {0}, G[9] = {0}, s[9], m[9];
  for (int a = 0; a < npe; ++a) {
    const double *d = dNx + 3 * a, *ua = u + 6 * a;
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < 3; ++l) {
        H[3 * k + l] += d[k] * ua[l];
        G[3 * l + k] += d[k] * ua[3 + l];
      }
    for (int l = 0; l < 3; ++l) p[l] += N[a] * ua[3 + l];
  }
  stress3d(mt, H, p, G, s, m);
  double e[9];
  memcpy(e, H, sizeof e);
  e[1] -= p[2], e[3] += p[2], e[5] -= p[0], e[7] += p[0], e[6] -= p[1], e[2] += p[1];
  double en = 0;
  for (int i = 0; i < 9; ++i) en += s[i] * e[i] + m[i] * G[i];
  en *= 0.5 * wd;
  for (int i = 0; i < 9; ++i) s[i] *= wd, m[i] *= wd;
  double t[3] = {s[7] - s[5], s[2] - s[6], s[3] - s[1]};
  for (int a = 0; a < npe; ++a) {
    const double *d = dNx + 3 * a;
    double *fa = f + 6 * a;
    for (int l = 0; l < 3; ++l) {
      fa[l] += d[0] * s[l] + d[1] * s[3 + l] + d[2] * s[6 + l];
      fa[3 + l] += d[0] * m[3 * l] + d[1] * m[3 * l + 1] + d[2] * m[3 * l + 2] + N[a] * t[l];
    }
  }
  return en;
}

/* Full-rule tables for one type: N and dN/dxi at each point. */
typedef struct rule {
  int nq;
  double w[DEMFEM_MAX_QP];
  double xi[DEMFEM_MAX_QP * 3];
  double N[8 * DEMFEM_MAX_NPE];          /* full rules have <= 8 points */
  double dN[8 * DEMFEM_MAX_NPE * 3];
} rule;

static void full_rule(demfem_elem_type type, rule *r)
{
  int dim = demfem_elem_dim(type), npe = demfem_elem_num_nodes(type);
  demfem_quadrature(type, 2, &r->nq, r->xi, r->w, NULL);
  for (int q = 0; q < r->nq; ++q)
    demfem_shape(type, r->xi + q * dim, r->N + q * npe, r->dN + q * npe * dim);
}

static inline double elem_force_kernel(int dim, int npe, const demfem_material *mt, const rule *r,
                                       const double *xe, const double *ue, double *fe,
                                       double *mindet)
{
  double dNx[DEMFEM_MAX_NPE * 3], en = 0;
  for (int q = 0; q < r->nq; ++q) {
    double det = map_derivs(dim, npe, xe, r->dN + q * npe * dim, dNx);
    if (det < *mindet) *mindet = det;
    en += qp_force(dim, npe, mt, r->N + q * npe, dNx, det * r->w[q], ue, fe);
  }
  return en;
}

static demfem_code check_type(demfem_elem_type type, demfem_error *err)
{
  if (demfem_elem_dim(type) == 0)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "invalid element type %d", (int)type);
  return DEMFEM_OK;
}

static demfem_code bad_jac(demfem_elem_type type, double det, demfem_error *err)
{
  return demfem_error_set(err, DEMFEM_ERR_MESH,
                          "%s element: Jacobian determinant %g <= 0 at a quadrature point",
                          demfem_elem_name(type), det);
}

demfem_code demfem_elem_force(demfem_elem_type type, const demfem_material *mat, const double *xe,
                              const double *ue, double *fe, double *energy, demfem_error *err)
{
  if (check_type(type, err)) return DEMFEM_ERR_ARG;
  rule r;
  full_rule(type, &r);
  int dim = demfem_elem_dim(type), npe = demfem_elem_num_nodes(type);
  memset(fe, 0, (size_t)npe * demfem_ndof_per_node(dim) * sizeof *fe);
  double mindet = INFINITY;
  double en = elem_force_kernel(dim, npe, mat, &r, xe, ue, fe, &mindet);
  if (energy) *energy = en;
  if (!(mindet > 0)) return bad_jac(type, mindet, err);
  return DEMFEM_OK;
}

demfem_code demfem_elem_stiffness(demfem_elem_type type, const demfem_material *mat,
                                  const double *xe, double *Ke, demfem_error *err)
{
  if (check_type(type, err)) return DEMFEM_ERR_ARG;
  rule r;
  full_rule(type, &r);
  int dim = demfem_elem_dim(type), npe = demfem_elem_num_nodes(type);
  int nde = npe * demfem_ndof_per_node(dim);
  memset(Ke, 0, (size_t)nde * nde * sizeof *Ke);
  double dNx[DEMFEM_MAX_NPE * 3], unit[DEMFEM_MAX_ELEM_DOF] = {0};
  for (int q = 0; q < r.nq; ++q) {
    double det = map_derivs(dim, npe, xe, r.dN + q * npe * dim, dNx);
    if (!(det > 0)) return bad_jac(type, det, err);
    /* column j = response to unit DOF j at this point (K symmetric) */
    for (int j = 0; j < nde; ++j) {
      unit[j] = 1;
      qp_force(dim, npe, mat, r.N + q * npe, dNx, det * r.w[q], unit, Ke + (size_t)j * nde);
      unit[j] = 0;
    }
  }
  return DEMFEM_OK;
}

demfem_code demfem_elem_mass(demfem_elem_type type, const double *xe, double *lumped,
                             double *consistent, demfem_error *err)
{
  if (check_type(type, err)) return DEMFEM_ERR_ARG;
  rule r;
  full_rule(type, &r);
  int dim = demfem_elem_dim(type), npe = demfem_elem_num_nodes(type);
  double dNx[DEMFEM_MAX_NPE * 3];
  if (lumped) memset(lumped, 0, (size_t)npe * sizeof *lumped);
  if (consistent) memset(consistent, 0, (size_t)npe * npe * sizeof *consistent);
  for (int q = 0; q < r.nq; ++q) {
    double det = map_derivs(dim, npe, xe, r.dN + q * npe * dim, dNx);
    if (!(det > 0)) return bad_jac(type, det, err);
    const double *N = r.N + q * npe;
    double wd = det * r.w[q];
    for (int a = 0; a < npe; ++a) {
      if (lumped) lumped[a] += wd * N[a];
      if (consistent)
        for (int b = 0; b < npe; ++b) consistent[a * npe + b] += wd * N[a] * N[b];
    }
  }
  return DEMFEM_OK;
}

demfem_code demfem_elem_body_load(demfem_elem_type type, const double *xe, const double *b,
                                  const double *c, double *fe, demfem_error *err)
{
  double ml[DEMFEM_MAX_NPE];
  demfem_code rc = demfem_elem_mass(type, xe, ml, NULL, err);
  if (rc) return rc;
  int dim = demfem_elem_dim(type), npe = demfem_elem_num_nodes(type);
  int nd = demfem_ndof_per_node(dim), nrot = nd - dim;
  for (int a = 0; a < npe; ++a) {
    if (b)
      for (int i = 0; i < dim; ++i) fe[a * nd + i] += ml[a] * b[i];
    if (c)
      for (int i = 0; i < nrot; ++i) fe[a * nd + dim + i] += ml[a] * c[i];
  }
  return DEMFEM_OK;
}

demfem_code demfem_face_load(demfem_elem_type type, const double *xf, const double *t,
                             const double *r, double pressure, double *ff, demfem_error *err)
{
  if (check_type(type, err)) return DEMFEM_ERR_ARG;
  int dim = demfem_elem_dim(type), npf = demfem_elem_face_num_nodes(type);
  int nd = demfem_ndof_per_node(dim), nrot = nd - dim;
  /* face rule (exact for linear integrands times affine faces; bilinear quads 2x2) */
  double fxi[4][2], fw[4], fN[4][4], fd[4][4][2];
  int nq;
  const double g = 0.57735026918962576451;
  if (npf == 2) {
    nq = 2;
    for (int q = 0; q < 2; ++q) {
      double s = q ? g : -g;
      fw[q] = 1;
      fN[q][0] = 0.5 * (1 - s), fN[q][1] = 0.5 * (1 + s);
      fd[q][0][0] = -0.5, fd[q][1][0] = 0.5;
    }
  } else if (npf == 3) {
    nq = 3;
    const double p[3][2] = {{1.0 / 6, 1.0 / 6}, {2.0 / 3, 1.0 / 6}, {1.0 / 6, 2.0 / 3}};
    for (int q = 0; q < 3; ++q) {
      fw[q] = 1.0 / 6;
      fN[q][0] = 1 - p[q][0] - p[q][1], fN[q][1] = p[q][0], fN[q][2] = p[q][1];
      fd[q][0][0] = -1, fd[q][0][1] = -1, fd[q][1][0] = 1, fd[q][1][1] = 0, fd[q][2][0] = 0,
      fd[q][2][1] = 1;
    }
  } else {
    nq = 4;
    for (int q = 0; q < 4; ++q) {
      fxi[q][0] = (q == 0 || q == 3) ? -g : g;
      fxi[q][1] = q < 2 ? -g : g;
      fw[q] = 1;
      for (int a = 0; a < 4; ++a) {
        double sx = 1 + Q4S[a][0] * fxi[q][0], sy = 1 + Q4S[a][1] * fxi[q][1];
        fN[q][a] = 0.25 * sx * sy;
        fd[q][a][0] = 0.25 * Q4S[a][0] * sy;
        fd[q][a][1] = 0.25 * Q4S[a][1] * sx;
      }
    }
  }
  for (int q = 0; q < nq; ++q) {
    double n[3] = {0, 0, 0}, da; /* n: area-weighted outward normal */
    if (dim == 2) {
      double tx = 0, ty = 0;
      for (int a = 0; a < 2; ++a) tx += fd[q][a][0] * xf[2 * a], ty += fd[q][a][0] * xf[2 * a + 1];
      n[0] = ty, n[1] = -tx;
      da = sqrt(tx * tx + ty * ty);
    } else {
      double e1[3] = {0, 0, 0}, e2[3] = {0, 0, 0};
      for (int a = 0; a < npf; ++a)
        for (int i = 0; i < 3; ++i) {
          e1[i] += fd[q][a][0] * xf[3 * a + i];
          e2[i] += fd[q][a][1] * xf[3 * a + i];
        }
      n[0] = e1[1] * e2[2] - e1[2] * e2[1];
      n[1] = e1[2] * e2[0] - e1[0] * e2[2];
      n[2] = e1[0] * e2[1] - e1[1] * e2[0];
      da = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    }
    if (!(da > 0))
      return demfem_error_set(err, DEMFEM_ERR_MESH, "degenerate boundary face (zero area)");
    for (int a = 0; a < npf; ++a) {
      double wN = fw[q] * fN[q][a];
      for (int i = 0; i < dim; ++i)
        ff[a * nd + i] += wN * ((t ? t[i] * da : 0) - pressure * n[i]);
      if (r)
        for (int i = 0; i < nrot; ++i) ff[a * nd + dim + i] += wN * r[i] * da;
    }
  }
  return DEMFEM_OK;
}

demfem_code demfem_elem_stress_at(demfem_elem_type type, const demfem_material *mt,
                                  const double *xe, const double *ue, const double *xi, double *sig,
                                  double *m, demfem_error *err)
{
  double N[DEMFEM_MAX_NPE], dNx[DEMFEM_MAX_NPE * 3], det;
  demfem_code rc = demfem_elem_geometry(type, xe, xi, N, dNx, NULL, &det, err);
  if (rc) return rc;
  int dim = demfem_elem_dim(type), npe = demfem_elem_num_nodes(type);
  double S[9] = {0}, M[9] = {0};
  if (dim == 2) {
    double H[4] = {0}, phi = 0, g[2] = {0}, s[4], mm[2];
    for (int a = 0; a < npe; ++a) {
      const double *ua = ue + 3 * a;
      double d0 = dNx[2 * a], d1 = dNx[2 * a + 1];
      H[0] += d0 * ua[0], H[1] += d0 * ua[1], H[2] += d1 * ua[0], H[3] += d1 * ua[1];
      phi += N[a] * ua[2];
      g[0] += d0 * ua[2], g[1] += d1 * ua[2];
    }
    stress2d(mt, H, phi, g, s, mm);
    S[0] = s[0], S[1] = s[1], S[3] = s[2], S[4] = s[3];
    S[8] = mt->lambda * (H[0] + H[3]);
    M[6] = mm[0], M[7] = mm[1];                       /* m_31, m_32 */
    M[2] = mt->gamma * g[0], M[5] = mt->gamma * g[1]; /* m_13, m_23 */
  } else {
    double H[9] = {0}, p[3] = {0}, G[9] = {0};
    for (int a = 0; a < npe; ++a) {
      const double *d = dNx + 3 * a, *ua = ue + 6 * a;
      for (int k = 0; k < 3; ++k)
        for (int l = 0; l < 3; ++l) {
          H[3 * k + l] += d[k] * ua[l];
          G[3 * l + k] += d[k] * ua[3 + l];
        }
      for (int l = 0; l < 3; ++l) p[l] += N[a] * ua[3 + l];
    }
    stress3d(mt, H, p, G, S, M);
  }
  if (sig) memcpy(sig, S, sizeof S);
  if (m) memcpy(m, M, sizeof M);
  return DEMFEM_OK;
}

/* ------------------------------------------------------------ fast Q4 / H8 kernels
 *
 * Same arithmetic as qp_force with the 2x2 (2x2x2) Gauss rule, written out
 * for speed: natural-coordinate derivatives of a bilinear (trilinear) field
 * are weighted sums of its edge differences, and the force is the adjoint of
 * that map applied to P = w det J J^-T sigma.  Checked against the generic
 * kernel in unittest/core/test_element.c. */

#if defined(__GNUC__)
#define DEMFEM_INLINE static inline __attribute__((always_inline))
#else
#define DEMFEM_INLINE static inline
#endif

/* Q4 with the four Gauss points as SIMD lanes: each statement is a loop of
 * length 4 that the compiler vectorises even at -O2 (SSE2 pairs). */
DEMFEM_INLINE void q4_fast(const demfem_material *restrict mt, const double *restrict xe,
                           const double *restrict ue, double *restrict fe)
{
#define Q4L for (int q = 0; q < 4; ++q)
  const double g = 0.57735026918962576451;
  const double a = 0.25 * (1 - g), b = 0.25 * (1 + g);
  /* lanes (xi, eta) = (-,-), (+,-), (+,+), (-,+) */
  const double cb[4] = {b, b, a, a}, ct[4] = {a, a, b, b};
  const double cl[4] = {b, a, a, b}, cr[4] = {a, b, b, a};
  const double lam = mt->lambda, mu = mt->mu, mk = mt->mu + mt->kappa, be = mt->beta;
  const double l2 = lam + mk + mu;
  /* edge differences: b = 1-0, t = 2-3 (along xi); l = 3-0, r = 2-1 (along eta) */
  const double xb = xe[2] - xe[0], xt = xe[4] - xe[6], xl = xe[6] - xe[0], xr = xe[4] - xe[2];
  const double yb = xe[3] - xe[1], yt = xe[5] - xe[7], yl = xe[7] - xe[1], yr = xe[5] - xe[3];
  double D[3][4];
  for (int c = 0; c < 3; ++c) {
    D[c][0] = ue[3 + c] - ue[c];
    D[c][1] = ue[6 + c] - ue[9 + c];
    D[c][2] = ue[9 + c] - ue[c];
    D[c][3] = ue[6 + c] - ue[3 + c];
  }
  double J00[4], J01[4], J10[4], J11[4], det[4], I00[4], I01[4], I10[4], I11[4];
  Q4L J00[q] = cb[q] * xb + ct[q] * xt;
  Q4L J01[q] = cb[q] * yb + ct[q] * yt;
  Q4L J10[q] = cl[q] * xl + cr[q] * xr;
  Q4L J11[q] = cl[q] * yl + cr[q] * yr;
  Q4L det[q] = J00[q] * J11[q] - J01[q] * J10[q];
  Q4L {
    /* I = J^-1 scaled by det (w = 1): det * J^-1 = adj(J) */
    I00[q] = J11[q], I01[q] = -J01[q], I10[q] = -J10[q], I11[q] = J00[q];
  }
  double id[4];
  Q4L id[q] = 1.0 / det[q];
  /* physical gradients of the three fields */
  double dx[3][4], dy[3][4];
  for (int c = 0; c < 3; ++c) {
    Q4L {
      const double dxi = cb[q] * D[c][0] + ct[q] * D[c][1], deta = cl[q] * D[c][2] + cr[q] * D[c][3];
      dx[c][q] = (I00[q] * dxi + I01[q] * deta) * id[q];
      dy[c][q] = (I10[q] * dxi + I11[q] * deta) * id[q];
    }
  }
  double N[4][4], phi[4];
  Q4L {
    N[0][q] = 4 * cl[q] * cb[q], N[1][q] = 4 * cr[q] * cb[q];
    N[2][q] = 4 * cr[q] * ct[q], N[3][q] = 4 * cl[q] * ct[q];
  }
  Q4L phi[q] = N[0][q] * ue[2] + N[1][q] * ue[5] + N[2][q] * ue[8] + N[3][q] * ue[11];
  /* stresses times det J (w = 1); H[k][l] = u_l,k */
  double s00[4], s01[4], s10[4], s11[4], m0[4], m1[4], t[4];
  Q4L {
    const double e00 = dx[0][q], e01 = dx[1][q] - phi[q], e10 = dy[0][q] + phi[q], e11 = dy[1][q];
    const double dt = det[q];
    s00[q] = (l2 * e00 + lam * e11) * dt;
    s11[q] = (l2 * e11 + lam * e00) * dt;
    s01[q] = (mk * e01 + mu * e10) * dt;
    s10[q] = (mk * e10 + mu * e01) * dt;
    m0[q] = be * dx[2][q] * dt, m1[q] = be * dy[2][q] * dt;
    t[q] = s10[q] - s01[q];
  }
  /* P_il = sum_k J^-1[k][i] s_kl ; Q_i likewise for m */
  double P00[4], P01[4], P10[4], P11[4], Q0[4], Q1[4];
  Q4L {
    const double i = id[q];
    P00[q] = (I00[q] * s00[q] + I10[q] * s10[q]) * i, P01[q] = (I00[q] * s01[q] + I10[q] * s11[q]) * i;
    P10[q] = (I01[q] * s00[q] + I11[q] * s10[q]) * i, P11[q] = (I01[q] * s01[q] + I11[q] * s11[q]) * i;
    Q0[q] = (I00[q] * m0[q] + I10[q] * m1[q]) * i, Q1[q] = (I01[q] * m0[q] + I11[q] * m1[q]) * i;
  }
  const double *Px[3] = {P00, P01, Q0}, *Py[3] = {P10, P11, Q1};
  for (int c = 0; c < 3; ++c) {
    double Gb = 0, Gt = 0, Gl = 0, Gr = 0;
    Q4L {
      Gb += cb[q] * Px[c][q], Gt += ct[q] * Px[c][q];
      Gl += cl[q] * Py[c][q], Gr += cr[q] * Py[c][q];
    }
    fe[c] = -Gb - Gl;
    fe[3 + c] = Gb - Gr;
    fe[6 + c] = Gt + Gr;
    fe[9 + c] = -Gt + Gl;
  }
  for (int n = 0; n < 4; ++n) {
    double sN = 0;
    Q4L sN += N[n][q] * t[q];
    fe[3 * n + 2] += sN;
  }
#undef Q4L
}

/* H8 edges: along xi (lo, hi), along eta, along zeta; the sign pattern of
 * the two other natural coordinates of each edge follows from H8S. */
static const int H8E[3][4][2] = {{{0, 1}, {3, 2}, {4, 5}, {7, 6}},
                                 {{0, 3}, {1, 2}, {4, 7}, {5, 6}},
                                 {{0, 4}, {1, 5}, {3, 7}, {2, 6}}};

/* Edge weights W[d][e][q] of the natural derivative along d at Gauss point
 * q (lanes: q bit 0 = xi, bit 1 = eta, bit 2 = zeta sign) and N[a][q]. */
typedef struct h8_tables {
  double W[3][4][8];
  double N[8][8];
} h8_tables;

static void h8_make_tables(h8_tables *T)
{
  const double g = 0.57735026918962576451;
  for (int q = 0; q < 8; ++q) {
    const double xq[3] = {(q & 1) ? g : -g, (q & 2) ? g : -g, (q & 4) ? g : -g};
    for (int d = 0; d < 3; ++d) {
      const int o1 = d == 0 ? 1 : 0, o2 = d == 2 ? 1 : 2;
      for (int e = 0; e < 4; ++e) {
        const int lo = H8E[d][e][0];
        T->W[d][e][q] = 0.125 * (1 + H8S[lo][o1] * xq[o1]) * (1 + H8S[lo][o2] * xq[o2]);
      }
    }
    for (int a = 0; a < 8; ++a)
      T->N[a][q] = 0.125 * (1 + H8S[a][0] * xq[0]) * (1 + H8S[a][1] * xq[1]) * (1 + H8S[a][2] * xq[2]);
  }
}

/* H8 with the eight Gauss points as SIMD lanes (see q4_fast). */
DEMFEM_INLINE void h8_fast(const demfem_material *restrict mt, const h8_tables *restrict T,
                           const double *restrict xe, const double *restrict ue,
                           double *restrict fe)
{
#define H8L for (int q = 0; q < 8; ++q)
  const double lam = mt->lambda, mu = mt->mu, mk = mt->mu + mt->kappa;
  const double al = mt->alpha, be = mt->beta, ga = mt->gamma;
  double DX[3][4][3], DU[3][4][6];
  for (int d = 0; d < 3; ++d)
    for (int e = 0; e < 4; ++e) {
      const int lo = H8E[d][e][0], hi = H8E[d][e][1];
      for (int c = 0; c < 3; ++c) DX[d][e][c] = xe[3 * hi + c] - xe[3 * lo + c];
      for (int c = 0; c < 6; ++c) DU[d][e][c] = ue[6 * hi + c] - ue[6 * lo + c];
    }
  double J[3][3][8];
  for (int d = 0; d < 3; ++d)
    for (int c = 0; c < 3; ++c)
      H8L J[d][c][q] = T->W[d][0][q] * DX[d][0][c] + T->W[d][1][q] * DX[d][1][c] +
                       T->W[d][2][q] * DX[d][2][c] + T->W[d][3][q] * DX[d][3][c];
  double A[3][3][8], det[8], id[8]; /* A = adj(J) = det J^-1 */
  H8L {
    A[0][0][q] = J[1][1][q] * J[2][2][q] - J[1][2][q] * J[2][1][q];
    A[1][0][q] = J[1][2][q] * J[2][0][q] - J[1][0][q] * J[2][2][q];
    A[2][0][q] = J[1][0][q] * J[2][1][q] - J[1][1][q] * J[2][0][q];
    A[0][1][q] = J[0][2][q] * J[2][1][q] - J[0][1][q] * J[2][2][q];
    A[1][1][q] = J[0][0][q] * J[2][2][q] - J[0][2][q] * J[2][0][q];
    A[2][1][q] = J[0][1][q] * J[2][0][q] - J[0][0][q] * J[2][1][q];
    A[0][2][q] = J[0][1][q] * J[1][2][q] - J[0][2][q] * J[1][1][q];
    A[1][2][q] = J[0][2][q] * J[1][0][q] - J[0][0][q] * J[1][2][q];
    A[2][2][q] = J[0][0][q] * J[1][1][q] - J[0][1][q] * J[1][0][q];
    det[q] = J[0][0][q] * A[0][0][q] + J[0][1][q] * A[1][0][q] + J[0][2][q] * A[2][0][q];
  }
  H8L id[q] = 1.0 / det[q];
  /* physical gradients dp[k][c] = d field_c / d x_k */
  double dp[3][6][8];
  for (int c = 0; c < 6; ++c) {
    double dn[3][8];
    for (int d = 0; d < 3; ++d)
      H8L dn[d][q] = T->W[d][0][q] * DU[d][0][c] + T->W[d][1][q] * DU[d][1][c] +
                     T->W[d][2][q] * DU[d][2][c] + T->W[d][3][q] * DU[d][3][c];
    for (int k = 0; k < 3; ++k)
      H8L dp[k][c][q] = (A[k][0][q] * dn[0][q] + A[k][1][q] * dn[1][q] + A[k][2][q] * dn[2][q]) * id[q];
  }
  double p[3][8];
  for (int c = 0; c < 3; ++c) {
    H8L p[c][q] = 0;
    for (int a = 0; a < 8; ++a) H8L p[c][q] += T->N[a][q] * ue[6 * a + 3 + c];
  }
  /* eps_kl = u_l,k + e_lkm phi_m; kap_kl = phi_k,l = dp[l][3+k]; S, M times det */
  double S[3][3][8], M[3][3][8];
  H8L {
    double e[3][3];
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < 3; ++l) e[k][l] = dp[k][l][q];
    e[0][1] -= p[2][q], e[1][0] += p[2][q], e[1][2] -= p[0][q], e[2][1] += p[0][q];
    e[2][0] -= p[1][q], e[0][2] += p[1][q];
    const double dt = det[q], lt = lam * (e[0][0] + e[1][1] + e[2][2]);
    const double at = al * (dp[0][3][q] + dp[1][4][q] + dp[2][5][q]);
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < 3; ++l) {
        S[k][l][q] = (mk * e[k][l] + mu * e[l][k] + (k == l ? lt : 0.0)) * dt;
        M[k][l][q] = (be * dp[l][3 + k][q] + ga * dp[k][3 + l][q] + (k == l ? at : 0.0)) * dt;
      }
  }
  double t[3][8];
  H8L {
    t[0][q] = S[2][1][q] - S[1][2][q];
    t[1][q] = S[0][2][q] - S[2][0][q];
    t[2][q] = S[1][0][q] - S[0][1][q];
  }
  for (int k = 0; k < 48; ++k) fe[k] = 0;
  for (int d = 0; d < 3; ++d)
    for (int c = 0; c < 6; ++c) {
      /* P[d][c] = sum_k J^-1[k][d] (S[k][c] or M[c-3][k]) */
      double P[8];
      if (c < 3)
        H8L P[q] = (A[0][d][q] * S[0][c][q] + A[1][d][q] * S[1][c][q] + A[2][d][q] * S[2][c][q]) * id[q];
      else
        H8L P[q] = (A[0][d][q] * M[c - 3][0][q] + A[1][d][q] * M[c - 3][1][q] +
                    A[2][d][q] * M[c - 3][2][q]) * id[q];
      for (int e = 0; e < 4; ++e) {
        double Gs = 0;
        H8L Gs += T->W[d][e][q] * P[q];
        fe[6 * H8E[d][e][1] + c] += Gs;
        fe[6 * H8E[d][e][0] + c] -= Gs;
      }
    }
  for (int a = 0; a < 8; ++a)
    for (int c = 0; c < 3; ++c) {
      double sN = 0;
      H8L sN += T->N[a][q] * t[c][q];
      fe[6 * a + 3 + c] += sN;
    }
#undef H8L
}

/* ------------------------------------------------------------ multi-element loop */

static inline void force_loop(int dim, int npe, const demfem_material *mats,
                              const int32_t *elem_mat, const rule *r, int32_t n, const int32_t *elems, const int32_t *conn,
                              const double *coords, const double *U, double *F, double *energy)
{
  h8_tables T;
  if (dim == 3 && npe == 8) h8_make_tables(&T);
  const int nd = dim == 2 ? 3 : 6;
  double xe[DEMFEM_MAX_NPE * 3], ue[DEMFEM_MAX_ELEM_DOF], fe[DEMFEM_MAX_ELEM_DOF];
  double en = 0, mindet = INFINITY;
  for (int32_t i = 0; i < n; ++i) {
    int32_t e = elems ? elems[i] : i;
    const int32_t *c = conn + (size_t)e * npe;
    const demfem_material *mat = elem_mat ? &mats[elem_mat[e]] : mats;
    for (int a = 0; a < npe; ++a) {
      const double *xa = coords + (size_t)c[a] * dim;
      const double *ua = U + (size_t)c[a] * nd;
      for (int d = 0; d < dim; ++d) xe[a * dim + d] = xa[d];
      for (int d = 0; d < nd; ++d) ue[a * nd + d] = ua[d];
    }
    if (dim == 2 && npe == 4) {
      q4_fast(mat, xe, ue, fe);
    } else if (dim == 3 && npe == 8) {
      h8_fast(mat, &T, xe, ue, fe);
    } else {
      for (int k = 0; k < npe * nd; ++k) fe[k] = 0;
      elem_force_kernel(dim, npe, mat, r, xe, ue, fe, &mindet);
    }
    if (energy)
      for (int k = 0; k < npe * nd; ++k) en += 0.5 * ue[k] * fe[k];
    for (int a = 0; a < npe; ++a) {
      double *Fa = F + (size_t)c[a] * nd;
      for (int d = 0; d < nd; ++d) Fa[d] += fe[a * nd + d];
    }
  }
  if (energy) *energy = en;
}

void demfem_elems_force(demfem_elem_type type, const demfem_material *mat,
                        const int32_t *elem_mat, int32_t n, const int32_t *elems, const int32_t *conn, const double *coords,
                        const double *U, double *F, double *energy)
{
  rule r;
  full_rule(type, &r);
  /* literal dim/npe so that the compiler specialises each loop */
  switch (type) {
    case DEMFEM_T3: force_loop(2, 3, mat, elem_mat, &r, n, elems, conn, coords, U, F, energy); break;
    case DEMFEM_Q4: force_loop(2, 4, mat, elem_mat, &r, n, elems, conn, coords, U, F, energy); break;
    case DEMFEM_T4: force_loop(3, 4, mat, elem_mat, &r, n, elems, conn, coords, U, F, energy); break;
    case DEMFEM_H8: force_loop(3, 8, mat, elem_mat, &r, n, elems, conn, coords, U, F, energy); break;
  }
}
