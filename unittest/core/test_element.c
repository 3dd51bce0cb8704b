/* Element kernels: shape functions, quadrature, stiffness/force consistency,
 * zero-energy mode count of one distorted element (rigid modes only), mass,
 * loads, material checks. */
#include <stdlib.h>
#include <string.h>

#include "demfem_element.h"
#include "demfem_test.h"

/* Cyclic Jacobi eigenvalues of a symmetric n x n matrix (destroys A). */
static void jacobi_eig(int n, double *A, double *ev)
{
  for (int sweep = 0; sweep < 100; ++sweep) {
    double off = 0, tot = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        tot += A[i * n + j] * A[i * n + j];
        if (i != j) off += A[i * n + j] * A[i * n + j];
      }
    if (off <= 1e-30 * tot) break;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) {
        double apq = A[p * n + q];
        if (fabs(apq) < 1e-300) continue;
        double th = 0.5 * (A[q * n + q] - A[p * n + p]) / apq;
        double t = (th >= 0 ? 1 : -1) / (fabs(th) + sqrt(th * th + 1));
        double c = 1 / sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < n; ++k) {
          double akp = A[k * n + p], akq = A[k * n + q];
          A[k * n + p] = c * akp - s * akq;
          A[k * n + q] = s * akp + c * akq;
        }
        for (int k = 0; k < n; ++k) {
          double apk = A[p * n + k], aqk = A[q * n + k];
          A[p * n + k] = c * apk - s * aqk;
          A[q * n + k] = s * apk + c * aqk;
        }
      }
  }
  for (int i = 0; i < n; ++i) ev[i] = A[i * n + i];
}

/* distorted single elements (positive Jacobian) */
static const double X_T3[] = {0.1, -0.05, 1.2, 0.1, 0.3, 0.9};
static const double X_Q4[] = {0.0, 0.0, 1.3, 0.1, 1.1, 0.9, -0.2, 1.2};
static const double X_T4[] = {0, 0, 0, 1.1, 0.1, -0.1, 0.2, 0.9, 0.1, 0.1, 0.2, 1.3};
static const double X_H8[] = {0,   0,   0,   1.1, 0.1, 0.05, 1.2, 1.0, -0.1, -0.1, 0.9,  0.1,
                              0.1, 0.0, 1.0, 0.9, 0.2, 1.1,  1.1, 1.2, 0.9,  0.05, 1.05, 1.2};

static const double *elem_x(demfem_elem_type t)
{
  return t == DEMFEM_T3 ? X_T3 : t == DEMFEM_Q4 ? X_Q4 : t == DEMFEM_T4 ? X_T4 : X_H8;
}

static demfem_material mat_generic(void)
{
  demfem_material m = {.lambda = 1.3, .mu = 0.9, .kappa = 0.4, .alpha = 0.2, .beta = 0.35,
                       .gamma = 0.1, .rho = 2.0, .j = 0.05};
  return m;
}

static void test_shape_and_quadrature(void)
{
  demfem_elem_type types[4] = {DEMFEM_T3, DEMFEM_Q4, DEMFEM_T4, DEMFEM_H8};
  for (int it = 0; it < 4; ++it) {
    demfem_elem_type t = types[it];
    int dim = demfem_elem_dim(t), npe = demfem_elem_num_nodes(t);
    double xi[3] = {0.21, 0.13, 0.17}, N[8], dN[24];
    CHECK(demfem_shape(t, xi, N, dN) == DEMFEM_OK);
    double s = 0, ds[3] = {0, 0, 0};
    for (int a = 0; a < npe; ++a) {
      s += N[a];
      for (int d = 0; d < dim; ++d) ds[d] += dN[a * dim + d];
    }
    CHECK_NEAR(s, 1.0, 1e-15);
    for (int d = 0; d < dim; ++d) CHECK_NEAR(ds[d], 0.0, 1e-15);
    /* derivative vs central difference */
    for (int d = 0; d < dim; ++d) {
      double xp[3], xm[3], Np[8], Nm[8], h = 1e-6;
      memcpy(xp, xi, sizeof xp), memcpy(xm, xi, sizeof xm);
      xp[d] += h, xm[d] -= h;
      demfem_shape(t, xp, Np, NULL);
      demfem_shape(t, xm, Nm, NULL);
      for (int a = 0; a < npe; ++a) CHECK_NEAR((Np[a] - Nm[a]) / (2 * h), dN[a * dim + d], 1e-9);
    }
    /* Kronecker property at nodes */
    const double *nodes = NULL;
    static const double q4n[] = {-1, -1, 1, -1, 1, 1, -1, 1};
    static const double t3n[] = {0, 0, 1, 0, 0, 1};
    static const double t4n[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
    static const double h8n[] = {-1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1,
                                 -1, -1, 1,  1, -1, 1,  1, 1, 1,  -1, 1, 1};
    nodes = t == DEMFEM_T3 ? t3n : t == DEMFEM_Q4 ? q4n : t == DEMFEM_T4 ? t4n : h8n;
    for (int b = 0; b < npe; ++b) {
      demfem_shape(t, nodes + b * dim, N, NULL);
      for (int a = 0; a < npe; ++a) CHECK_NEAR(N[a], a == b ? 1.0 : 0.0, 1e-15);
    }
    /* quadrature: volume and exactness of a quadratic monomial */
    double qx[DEMFEM_MAX_QP * 3], qw[DEMFEM_MAX_QP];
    int nq;
    CHECK(demfem_quadrature(t, 2, &nq, qx, qw, NULL) == DEMFEM_OK);
    double vol = 0, mono = 0;
    for (int q = 0; q < nq; ++q) {
      vol += qw[q];
      mono += qw[q] * qx[q * dim] * qx[q * dim + 1];
    }
    double vref = t == DEMFEM_T3 ? 0.5 : t == DEMFEM_Q4 ? 4 : t == DEMFEM_T4 ? 1.0 / 6 : 8;
    /* int xi*eta: 0 on [-1,1]^d; 1/24 on the triangle, 1/120 on the tet */
    double mref = t == DEMFEM_T3 ? 1.0 / 24 : t == DEMFEM_T4 ? 1.0 / 120 : 0;
    CHECK_NEAR(vol, vref, 1e-14);
    CHECK_NEAR(mono, mref, 1e-14);
  }
  double qx[DEMFEM_MAX_QP * 3], qw[DEMFEM_MAX_QP];
  int nq;
  demfem_error err;
  CHECK(demfem_quadrature(DEMFEM_T4, 3, &nq, qx, qw, &err) == DEMFEM_ERR_UNSUPPORTED);
  /* Q4 5x5 integrates x^8 exactly: 2/9 per direction */
  CHECK(demfem_quadrature(DEMFEM_Q4, 5, &nq, qx, qw, NULL) == DEMFEM_OK);
  double s8 = 0;
  for (int q = 0; q < nq; ++q) s8 += qw[q] * pow(qx[2 * q], 8) * pow(qx[2 * q + 1], 2);
  CHECK_NEAR(s8, 2.0 / 9 * 2.0 / 3, 1e-14);
  /* T3 degree-4 rule: int xi^2 eta^2 = 2!2!/6! = 1/180 */
  CHECK(demfem_quadrature(DEMFEM_T3, 4, &nq, qx, qw, NULL) == DEMFEM_OK);
  double s4 = 0;
  for (int q = 0; q < nq; ++q) s4 += qw[q] * pow(qx[2 * q], 2) * pow(qx[2 * q + 1], 2);
  CHECK_NEAR(s4, 1.0 / 180, 1e-13);
}

/* Zero-energy modes of one distorted element: exactly the rigid modes
 * (2d: 2 translations + 1 rotation with phi = macro-rotation; 3d: 3 + 3). */
static void test_eigen_count(void)
{
  demfem_elem_type types[4] = {DEMFEM_T3, DEMFEM_Q4, DEMFEM_T4, DEMFEM_H8};
  demfem_material mat = mat_generic();
  for (int it = 0; it < 4; ++it) {
    demfem_elem_type t = types[it];
    int dim = demfem_elem_dim(t), npe = demfem_elem_num_nodes(t), nd = demfem_ndof_per_node(dim);
    int n = npe * nd;
    double *K = malloc(sizeof(double) * n * n), *A = malloc(sizeof(double) * n * n), ev[48];
    demfem_error err;
    CHECK(demfem_elem_stiffness(t, &mat, elem_x(t), K, &err) == DEMFEM_OK);
    double asym = 0, kmax = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        asym = fmax(asym, fabs(K[i * n + j] - K[j * n + i]));
        kmax = fmax(kmax, fabs(K[i * n + j]));
      }
    CHECK(asym <= 1e-14 * kmax);
    memcpy(A, K, sizeof(double) * n * n);
    jacobi_eig(n, A, ev);
    double emax = 0, emin_nonzero = INFINITY;
    for (int i = 0; i < n; ++i) emax = fmax(emax, ev[i]);
    int nzero = 0, nneg = 0;
    for (int i = 0; i < n; ++i) {
      if (fabs(ev[i]) < 1e-10 * emax)
        nzero++;
      else if (ev[i] < 0)
        nneg++;
      else
        emin_nonzero = fmin(emin_nonzero, ev[i]);
    }
    printf("%s: %d zero eigenvalues (expected %d), smallest nonzero / largest = %.3e\n",
           demfem_elem_name(t), nzero, dim == 2 ? 3 : 6, emin_nonzero / emax);
    CHECK(nzero == (dim == 2 ? 3 : 6));
    CHECK(nneg == 0);
    /* force = K u and energy = 1/2 u K u for a random u */
    double u[48], f[48], Ku[48], en;
    for (int i = 0; i < n; ++i) u[i] = sin(1.7 * i + 0.3);
    CHECK(demfem_elem_force(t, &mat, elem_x(t), u, f, &en, &err) == DEMFEM_OK);
    double uKu = 0, fmaxv = 0;
    for (int i = 0; i < n; ++i) {
      Ku[i] = 0;
      for (int j = 0; j < n; ++j) Ku[i] += K[i * n + j] * u[j];
      uKu += u[i] * Ku[i];
      fmaxv = fmax(fmaxv, fabs(Ku[i]));
    }
    for (int i = 0; i < n; ++i) CHECK_NEAR(f[i], Ku[i], 1e-13 * fmaxv);
    CHECK_NEAR(en, 0.5 * uKu, 1e-13 * fabs(uKu));
    /* the rigid modes are in the null space: translation and rotation */
    double ur[48];
    const double *x = elem_x(t);
    double w[3] = {0.3, -0.7, 0.5};
    for (int a = 0; a < npe; ++a) {
      const double *xa = x + a * dim;
      if (dim == 2) {
        ur[3 * a] = 0.2 - w[2] * xa[1];
        ur[3 * a + 1] = -0.4 + w[2] * xa[0];
        ur[3 * a + 2] = w[2];
      } else {
        double cr[3] = {w[1] * xa[2] - w[2] * xa[1], w[2] * xa[0] - w[0] * xa[2],
                        w[0] * xa[1] - w[1] * xa[0]};
        for (int d = 0; d < 3; ++d) {
          ur[6 * a + d] = 0.1 * (d + 1) + cr[d];
          ur[6 * a + 3 + d] = w[d];
        }
      }
    }
    CHECK(demfem_elem_force(t, &mat, elem_x(t), ur, f, &en, &err) == DEMFEM_OK);
    for (int i = 0; i < n; ++i) CHECK_NEAR(f[i], 0.0, 1e-14 * kmax);
    CHECK_NEAR(en, 0.0, 1e-14 * kmax);
    free(K);
    free(A);
  }
}

static void test_mass_and_loads(void)
{
  demfem_error err;
  demfem_elem_type types[4] = {DEMFEM_T3, DEMFEM_Q4, DEMFEM_T4, DEMFEM_H8};
  for (int it = 0; it < 4; ++it) {
    demfem_elem_type t = types[it];
    int dim = demfem_elem_dim(t), npe = demfem_elem_num_nodes(t), nd = demfem_ndof_per_node(dim);
    double ml[8], mc[64], vol = 0, volc = 0;
    CHECK(demfem_elem_mass(t, elem_x(t), ml, mc, &err) == DEMFEM_OK);
    for (int a = 0; a < npe; ++a) {
      vol += ml[a];
      CHECK(ml[a] > 0);
      double row = 0;
      for (int b = 0; b < npe; ++b) row += mc[a * npe + b];
      CHECK_NEAR(row, ml[a], 1e-14);
      volc += row;
    }
    /* volume by the divergence theorem on the faces would need faces; use
     * known volumes of the simplices instead */
    if (t == DEMFEM_T3) {
      const double *x = X_T3;
      double area = 0.5 * ((x[2] - x[0]) * (x[5] - x[1]) - (x[4] - x[0]) * (x[3] - x[1]));
      CHECK_NEAR(vol, area, 1e-15);
      /* consistent T3 mass: area/12 * (2 on diagonal, 1 off) */
      CHECK_NEAR(mc[0], area / 6, 1e-15);
      CHECK_NEAR(mc[1], area / 12, 1e-15);
    }
    if (t == DEMFEM_Q4) {
      const double *x = X_Q4; /* shoelace */
      double area = 0;
      for (int a = 0; a < 4; ++a) {
        int b = (a + 1) % 4;
        area += 0.5 * (x[2 * a] * x[2 * b + 1] - x[2 * b] * x[2 * a + 1]);
      }
      CHECK_NEAR(vol, area, 1e-14);
    }
    CHECK_NEAR(volc, vol, 1e-14);
    /* body force: total force = b * volume */
    double fe[48] = {0}, b[3] = {1.0, -2.0, 0.5}, c[3] = {0.25, 0.5, -1.0};
    CHECK(demfem_elem_body_load(t, elem_x(t), b, c, fe, &err) == DEMFEM_OK);
    for (int d = 0; d < nd; ++d) {
      double s = 0;
      for (int a = 0; a < npe; ++a) s += fe[a * nd + d];
      double want = (d < dim ? b[d] : c[d - dim]) * vol;
      CHECK_NEAR(s, want, 1e-14);
    }
  }
  /* face loads: 2d edge of length 5 along (3,4); 3d unit square and triangle */
  double xf2[4] = {0, 0, 3, 4}, ff[24] = {0};
  double t2[2] = {1, 2}, r2[1] = {3};
  CHECK(demfem_face_load(DEMFEM_Q4, xf2, t2, r2, 0, ff, &err) == DEMFEM_OK);
  CHECK_NEAR(ff[0] + ff[3], 5.0, 1e-14);
  CHECK_NEAR(ff[1] + ff[4], 10.0, 1e-14);
  CHECK_NEAR(ff[2], 7.5, 1e-14);
  /* pressure p on an edge going in +x (element above it): force p*L in +y */
  double xf3[4] = {0, 0, 2, 0}, fp[6] = {0};
  CHECK(demfem_face_load(DEMFEM_T3, xf3, NULL, NULL, 1.5, fp, &err) == DEMFEM_OK);
  CHECK_NEAR(fp[1] + fp[4], 3.0, 1e-14);
  CHECK_NEAR(fp[0] + fp[3], 0.0, 1e-14);
  /* H8 bottom face (0,3,2,1) of the unit cube: outward -z; pressure pushes +z */
  double xq[12] = {0, 0, 0, 0, 1, 0, 1, 1, 0, 1, 0, 0}, fq[24] = {0};
  CHECK(demfem_face_load(DEMFEM_H8, xq, NULL, NULL, 2.0, fq, &err) == DEMFEM_OK);
  double fz = 0;
  for (int a = 0; a < 4; ++a) fz += fq[6 * a + 2];
  CHECK_NEAR(fz, 2.0, 1e-14);
  for (int a = 0; a < 4; ++a) CHECK_NEAR(fq[6 * a + 2], 0.5, 1e-14);
  /* T4 face (0,2,1) of the unit tet: area 1/2, outward -z */
  double xt[9] = {0, 0, 0, 0, 1, 0, 1, 0, 0}, ft[18] = {0}, tt[3] = {0, 0, 4};
  CHECK(demfem_face_load(DEMFEM_T4, xt, tt, NULL, 0, ft, &err) == DEMFEM_OK);
  CHECK_NEAR(ft[2] + ft[8] + ft[14], 2.0, 1e-14);
  double xdeg[4] = {1, 1, 1, 1};
  CHECK(demfem_face_load(DEMFEM_Q4, xdeg, t2, NULL, 0, ff, &err) == DEMFEM_ERR_MESH);
}

static void test_material_checks(void)
{
  demfem_error err;
  demfem_material m = mat_generic();
  CHECK(demfem_material_check(&m, 3, 1, &err) == DEMFEM_OK);
  CHECK(demfem_material_check(&m, 2, 1, &err) == DEMFEM_OK);
  struct {
    int dim;
    double *field, value;
    const char *cond;
  } cases[] = {
      {3, &m.kappa, -0.1, "kappa > 0"},
      {3, &m.kappa, 0.0, "kappa > 0"},
      {3, &m.mu, -0.3, "2*mu+kappa > 0"},
      {3, &m.lambda, -2.0, "3*lambda+2*mu+kappa > 0"},
      {2, &m.lambda, -2.2, "lambda+mu+kappa/2 > 0"},
      {3, &m.gamma, 0.4, "beta-gamma > 0"},
      {3, &m.gamma, -0.4, "beta+gamma > 0"},
      {3, &m.alpha, -0.5, "3*alpha+beta+gamma > 0"},
      {2, &m.beta, 0.0, "beta > 0"},
      {3, &m.rho, 0.0, "rho > 0"},
      {3, &m.j, -1.0, "j > 0"},
  };
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
    demfem_material save = m;
    *cases[i].field = cases[i].value;
    CHECK(demfem_material_check(&m, cases[i].dim, 1, &err) == DEMFEM_ERR_MATERIAL);
    if (!strstr(err.message, cases[i].cond))
      fprintf(stderr, "case %zu: message '%s' lacks '%s'\n", i, err.message, cases[i].cond);
    CHECK(strstr(err.message, cases[i].cond) != NULL);
    m = save;
  }
  /* 2d ignores alpha and gamma; 3d conditions on them must not fire in 2d */
  m.gamma = 5.0;
  CHECK(demfem_material_check(&m, 2, 0, &err) == DEMFEM_OK);
  /* Forest mapping used by the glide test */
  demfem_material f;
  demfem_material_from_forest(1, 2, 3, 1.1, 0.6, 0.6, &f);
  CHECK(f.lambda == 1 && f.mu == -1 && f.kappa == 6 && f.beta == 1.2 && f.gamma == 0);
}


/* The multi-element loop uses hand-written Q4/H8 kernels; they must agree
 * with the generic per-element kernel (and stiffness) on distorted elements. */
static void test_fast_kernels(void)
{
  demfem_elem_type types[4] = {DEMFEM_T3, DEMFEM_Q4, DEMFEM_T4, DEMFEM_H8};
  demfem_material mat = mat_generic();
  for (int it = 0; it < 4; ++it) {
    demfem_elem_type t = types[it];
    int dim = demfem_elem_dim(t), npe = demfem_elem_num_nodes(t), nd = demfem_ndof_per_node(dim);
    int n = npe * nd;
    int32_t conn[8];
    for (int a = 0; a < npe; ++a) conn[a] = a;
    double u[48], f1[48], f2[48] = {0}, e1, e2 = 0, fmaxv = 0;
    for (int i = 0; i < n; ++i) u[i] = cos(0.9 * i + 0.2);
    demfem_error err;
    CHECK(demfem_elem_force(t, &mat, elem_x(t), u, f1, &e1, &err) == DEMFEM_OK);
    demfem_elems_force(t, &mat, NULL, 1, NULL, conn, elem_x(t), u, f2, &e2);
    for (int i = 0; i < n; ++i) fmaxv = fmax(fmaxv, fabs(f1[i]));
    double d = 0;
    for (int i = 0; i < n; ++i) d = fmax(d, fabs(f1[i] - f2[i]));
    printf("%s: fast vs generic kernel max |df| = %.2e (|f| %.2e), energy %.15g vs %.15g\n",
           demfem_elem_name(t), d, fmaxv, e1, e2);
    CHECK(d <= 1e-14 * fmaxv);
    CHECK_NEAR(e1, e2, 1e-14 * fabs(e1));
  }
}

int main(void)
{
  test_fast_kernels();
  test_shape_and_quadrature();
  test_eigen_count();
  test_mass_and_loads();
  test_material_checks();
  return demfem_test_summary("test_element");
}
