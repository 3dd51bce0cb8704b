/* Tests of demfem_weighted_fe: the continuum share (1 - w) of fix demfem's
 * energy partition, integrated at quadrature points.
 *  - c = 1 everywhere reproduces demfem_fe_internal_force / lumped_mass;
 *  - c = 1/2 everywhere (every element "blended": the point-by-point kernel)
 *    gives exactly half of the fast full-rule kernel;
 *  - random c: F(c) + F(1 - c) = F(1)  (the two shares add up to the whole);
 *  - a linear weight: total weighted mass = rho int (1 - w) dV in closed form
 *    (the full rule integrates it exactly on affine elements);
 *  - energy = 1/2 U.F >= 0, rigid translations give no force;
 * *  - non-finite weights are rejected;
 *  - body load: c = 1 equals demfem_fe_body_load; a linear c gives the
 *    resultant b int c dV and the first moment b int c x dV in closed form;
 *  - initial stress: c = 1 and a uniform sigma0 give the boundary tractions
 *    sigma0 n (divergence theorem, demfem_fe_face_load on every face); a
 *    linear c gives zero resultant and sum_a Y_a (x) F0_a = sigma0 int c dV;
 *    a lithostatic sigma0 (div sigma0 + b = 0) balances the body load at
 *    every interior node; a non-finite component is rejected. */
#include <stdlib.h>
#include <string.h>

#include "demfem_fe.h"
#include "demfem_test.h"
#include "demfem_weighted_fe.h"

static double urand(unsigned *s)
{
  *s = *s * 1103515245u + 12345u;
  return ((*s >> 8) & 0xffffff) / (double)0x1000000;
}

static double maxabs(const double *a, size_t n)
{
  double m = 0;
  for (size_t i = 0; i < n; ++i)
    if (fabs(a[i]) > m) m = fabs(a[i]);
  return m;
}

/* the models on a graded box [lo, hi] (4 x 3 x 2 elements, affine) */
static const double lo[3] = {1.0, -2.0, 0.5}, hi[3] = {5.0, 1.0, 2.5};
static const demfem_material mat = {2.0, 1.5, 0.7, 0.3, 0.9, 0.4, 3.0, 0.05};

static int create_box(demfem_elem_type type, demfem_mesh **mesh, demfem_fe **fe, demfem_wfe **W)
{
  int32_t n[3] = {4, 3, 2};
  double grade[3] = {1.7, 0.6, 1.3};
  demfem_error err;
  *fe = NULL, *W = NULL;
  CHECK(demfem_mesh_create_box(type, n, lo, hi, grade, mesh, &err) == DEMFEM_OK);
  if (!*mesh) return 0;
  CHECK(demfem_fe_create(*mesh, &mat, fe, &err) == DEMFEM_OK);
  CHECK(demfem_wfe_create(*mesh, &mat, 2, W, &err) == DEMFEM_OK);
  return *fe && *W;
}

static void run_type(demfem_elem_type type)
{
  int dim = demfem_elem_dim(type);
  demfem_mesh *mesh = NULL;
  demfem_fe *fe;
  demfem_wfe *W;
  demfem_error err;
  if (!create_box(type, &mesh, &fe, &W)) return;
  int nd = demfem_ndof_per_node(dim);
  int32_t nn = demfem_mesh_num_nodes(mesh), ne = demfem_mesh_num_elems(mesh);
  int nq = demfem_wfe_num_qp(W);
  size_t ndofs = (size_t)nn * nd, ncq = (size_t)ne * nq;
  double *U = malloc(ndofs * sizeof *U), *F0 = malloc(ndofs * sizeof *F0);
  double *F1 = malloc(ndofs * sizeof *F1), *F2 = malloc(ndofs * sizeof *F2);
  double *M0 = malloc(ndofs * sizeof *M0), *M1 = malloc(ndofs * sizeof *M1);
  double *c = malloc(ncq * sizeof *c), *c2 = malloc(ncq * sizeof *c2);
  unsigned seed = 7u + (unsigned)type;
  for (size_t i = 0; i < ndofs; ++i) U[i] = urand(&seed) - 0.5;

  /* c = 1: the plain model */
  double e_ref, e1;
  CHECK(demfem_fe_internal_force(fe, U, F0, &e_ref, &err) == DEMFEM_OK);
  demfem_wfe_force(W, U, F1, &e1);
  double fs = maxabs(F0, ndofs);
  for (size_t i = 0; i < ndofs; ++i) F2[i] = F1[i] - F0[i];
  CHECK(maxabs(F2, ndofs) <= 1e-13 * fs);
  CHECK_NEAR(e1, e_ref, 1e-12 * fabs(e_ref));
  CHECK(demfem_fe_lumped_mass(fe, M0, &err) == DEMFEM_OK);
  demfem_wfe_lumped_mass(W, M1);
  for (size_t i = 0; i < ndofs; ++i) F2[i] = M1[i] - M0[i];
  CHECK(maxabs(F2, ndofs) <= 1e-14 * maxabs(M0, ndofs));
  int32_t nf, nb, nz;
  demfem_wfe_counts(W, &nf, &nb, &nz);
  CHECK(nf == ne && nb == 0 && nz == 0);

  /* c = 1/2: every element through the point-by-point kernel */
  for (size_t i = 0; i < ncq; ++i) c[i] = 0.5;
  CHECK(demfem_wfe_set_weights(W, c, &err) == DEMFEM_OK);
  demfem_wfe_counts(W, &nf, &nb, &nz);
  CHECK(nf == 0 && nb == ne && nz == 0);
  demfem_wfe_force(W, U, F1, &e1);
  for (size_t i = 0; i < ndofs; ++i) F2[i] = F1[i] - 0.5 * F0[i];
  double dev_half = maxabs(F2, ndofs) / fs;
  CHECK(dev_half <= 1e-13);
  CHECK_NEAR(e1, 0.5 * e_ref, 1e-12 * fabs(e_ref));

  /* random c and its complement add up to the whole */
  for (size_t i = 0; i < ncq; ++i) {
    c[i] = urand(&seed);
    c2[i] = 1.0 - c[i];
  }
  CHECK(demfem_wfe_set_weights(W, c, &err) == DEMFEM_OK);
  double ea, eb;
  demfem_wfe_force(W, U, F1, &ea);
  CHECK(ea >= 0);
  CHECK(demfem_wfe_set_weights(W, c2, &err) == DEMFEM_OK);
  demfem_wfe_force(W, U, F2, &eb);
  for (size_t i = 0; i < ndofs; ++i) F2[i] += F1[i] - F0[i];
  double dev_sum = maxabs(F2, ndofs) / fs;
  CHECK(dev_sum <= 1e-13);
  CHECK_NEAR(ea + eb, e_ref, 1e-12 * fabs(e_ref));

  /* rigid translation: no force in blended elements */
  for (int32_t a = 0; a < nn; ++a)
    for (int d = 0; d < nd; ++d) U[(size_t)a * nd + d] = (d < dim) ? 0.3 + d : 0.0;
  demfem_wfe_force(W, U, F1, NULL);
  CHECK(maxabs(F1, ndofs) <= 1e-13 * fs);

  /* linear weight along x over the box: c = (x - lo) / (hi - lo); int c dV = V / 2 */
  const double *xq = demfem_wfe_qp_coords(W);
  for (size_t i = 0; i < ncq; ++i) c[i] = (xq[i * dim] - lo[0]) / (hi[0] - lo[0]);
  for (size_t i = 0; i < ncq; ++i) c[i] = c[i] < 0 ? 0 : c[i] > 1 ? 1 : c[i];
  CHECK(demfem_wfe_set_weights(W, c, &err) == DEMFEM_OK);
  demfem_wfe_lumped_mass(W, M1);
  double vol = 1, mt = 0, mr = 0;
  for (int d = 0; d < dim; ++d) vol *= hi[d] - lo[d];
  for (int32_t a = 0; a < nn; ++a) {
    mt += M1[(size_t)a * nd];
    mr += M1[(size_t)a * nd + nd - 1];
  }
  CHECK_NEAR(mt, mat.rho * 0.5 * vol, 1e-12 * mat.rho * vol);
  CHECK_NEAR(mr, mat.rho * mat.j * 0.5 * vol, 1e-12 * mat.rho * mat.j * vol);

  /* bad weights */
  c[0] = NAN;
  CHECK(demfem_wfe_set_weights(W, c, &err) == DEMFEM_ERR_ARG);
  CHECK(strstr(err.message, "element 0 point 0") != NULL);
  printf("  %s: %d elements x %d points; |F(1/2) - F/2|/|F| = %.2e, |F(c)+F(1-c)-F|/|F| = %.2e\n",
         demfem_elem_name(type), (int)ne, nq, dev_half, dev_sum);

  free(U), free(F0), free(F1), free(F2), free(M0), free(M1), free(c), free(c2);
  demfem_wfe_destroy(W);
  demfem_fe_destroy(fe);
  demfem_mesh_destroy(mesh);
}

/* body load and initial stress on a graded box (affine elements) */
static void run_loads(demfem_elem_type type)
{
  int dim = demfem_elem_dim(type);
  demfem_mesh *mesh = NULL;
  demfem_fe *fe;
  demfem_wfe *W;
  demfem_error err;
  if (!create_box(type, &mesh, &fe, &W)) return;
  int nd = demfem_ndof_per_node(dim);
  int32_t nn = demfem_mesh_num_nodes(mesh), ne = demfem_mesh_num_elems(mesh);
  int nq = demfem_wfe_num_qp(W);
  size_t ndofs = (size_t)nn * nd, ncq = (size_t)ne * nq;
  const double *X = demfem_mesh_coords(mesh), *xq = demfem_wfe_qp_coords(W);
  double *F0 = calloc(ndofs, sizeof *F0), *F1 = calloc(ndofs, sizeof *F1);
  double *c = malloc(ncq * sizeof *c), *sig = malloc(ncq * 9 * sizeof *sig);
  double vol = 1;
  for (int d = 0; d < dim; ++d) vol *= hi[d] - lo[d];
  const double b[3] = {0.7, -1.3, 0.4}, k[3] = {0.25, -0.5, 0.8};

  /* body load, c = 1 */
  CHECK(demfem_fe_body_load(fe, NULL, b, k, F0, &err) == DEMFEM_OK);
  CHECK(demfem_wfe_body_load(W, b, k, F1, &err) == DEMFEM_OK);
  double dev = 0;
  for (size_t i = 0; i < ndofs; ++i) dev = fmax(dev, fabs(F1[i] - F0[i]));
  CHECK(dev <= 1e-14 * maxabs(F0, ndofs));

  /* linear c along x: resultant b int c dV = b V/2, first moment b int c x dV */
  for (size_t i = 0; i < ncq; ++i) c[i] = (xq[i * dim] - lo[0]) / (hi[0] - lo[0]);
  CHECK(demfem_wfe_set_weights(W, c, &err) == DEMFEM_OK);
  memset(F1, 0, ndofs * sizeof *F1);
  CHECK(demfem_wfe_body_load(W, b, NULL, F1, &err) == DEMFEM_OK);
  /* int c x dV / V = (x = lo + L t) int_0^1 t (lo + L t) dt = lo/2 + L/3 */
  const double L = hi[0] - lo[0], cx = vol * (0.5 * lo[0] + L / 3.0);
  double res_dev = 0, mom_dev = 0;
  for (int i = 0; i < dim; ++i) {
    double r = 0, m = 0;
    for (int32_t a = 0; a < nn; ++a) {
      r += F1[(size_t)a * nd + i];
      m += F1[(size_t)a * nd + i] * X[(size_t)a * dim];
    }
    res_dev = fmax(res_dev, fabs(r - b[i] * 0.5 * vol));
    mom_dev = fmax(mom_dev, fabs(m - b[i] * cx));
  }
  CHECK(res_dev <= 1e-13 * vol);
  CHECK(mom_dev <= 1e-13 * fabs(cx));
  for (int32_t a = 0; a < nn; ++a) CHECK(F1[(size_t)a * nd + dim] == 0.0);    /* no couple */

  /* a uniform non-symmetric stress (the skew part loads the microrotations): c = 1 gives
     the boundary tractions t_l = s_kl n_k, i.e. F0 = sum over the faces of the face load */
  double s0[9] = {-2.0, 0.3, 0.0, 0.5, -1.2, 0.0, 0.0, 0.0, 0.0};
  if (dim == 3) {
    double s3[9] = {-2.0, 0.3, -0.2, 0.5, -1.2, 0.35, 0.1, -0.4, -0.8};
    memcpy(s0, s3, sizeof s0);
  }
  for (size_t i = 0; i < ncq; ++i) {
    memcpy(sig + i * 9, s0, sizeof s0);
    c[i] = 1.0;
  }
  CHECK(demfem_wfe_set_weights(W, c, &err) == DEMFEM_OK);
  memset(F0, 0, ndofs * sizeof *F0);
  memset(F1, 0, ndofs * sizeof *F1);
  CHECK(demfem_wfe_prestress_force(W, sig, F1, &err) == DEMFEM_OK);
  static const char *faces[6] = {"xlo", "xhi", "ylo", "yhi", "zlo", "zhi"};
  for (int f = 0; f < 2 * dim; ++f) {
    double nrm[3] = {0, 0, 0}, t[3] = {0, 0, 0};
    nrm[f / 2] = (f % 2) ? 1.0 : -1.0;
    for (int l = 0; l < dim; ++l)
      for (int kk = 0; kk < dim; ++kk) t[l] += s0[3 * kk + l] * nrm[kk];
    CHECK(demfem_fe_face_load(fe, faces[f], t, NULL, 0.0, F0, &err) == DEMFEM_OK);
  }
  /* F1 also has the skew part on the rotations: int N_a t dV with t = -e.s */
  double tz[3] = {s0[7] - s0[5], s0[2] - s0[6], s0[3] - s0[1]};
  double *kk = (dim == 2) ? tz + 2 : tz;
  CHECK(demfem_fe_body_load(fe, NULL, NULL, kk, F0, &err) == DEMFEM_OK);
  dev = 0;
  for (size_t i = 0; i < ndofs; ++i) dev = fmax(dev, fabs(F1[i] - F0[i]));
  CHECK(dev <= 1e-13 * maxabs(F0, ndofs));
  double dev_uniform = dev / maxabs(F0, ndofs);

  /* linear c: zero resultant; sum_a Y_a,j F0_a,l = s_jl int c dV = s_jl V/2 */
  for (size_t i = 0; i < ncq; ++i) c[i] = (xq[i * dim] - lo[0]) / (hi[0] - lo[0]);
  CHECK(demfem_wfe_set_weights(W, c, &err) == DEMFEM_OK);
  memset(F1, 0, ndofs * sizeof *F1);
  CHECK(demfem_wfe_prestress_force(W, sig, F1, &err) == DEMFEM_OK);
  double r_dev = 0, m_dev = 0, smax = maxabs(s0, 9);
  for (int l = 0; l < dim; ++l) {
    double r = 0;
    for (int32_t a = 0; a < nn; ++a) r += F1[(size_t)a * nd + l];
    r_dev = fmax(r_dev, fabs(r));
    for (int j = 0; j < dim; ++j) {
      double m = 0;
      for (int32_t a = 0; a < nn; ++a) m += X[(size_t)a * dim + j] * F1[(size_t)a * nd + l];
      m_dev = fmax(m_dev, fabs(m - s0[3 * j + l] * 0.5 * vol));
    }
  }
  CHECK(r_dev <= 1e-13 * smax * vol);
  CHECK(m_dev <= 1e-13 * smax * vol * hi[0]);

  /* lithostatic: body force b = -g e_y (per volume), sigma0_yy = -g (ytop - y), sigma0_xx =
     sigma0_zz = K0 sigma0_yy; div sigma0 + b = 0, so F0 - Fb vanishes at interior nodes */
  const double g = 1.7, K0 = 0.45, ytop = hi[1];
  for (size_t i = 0; i < ncq; ++i) {
    double sv = -g * (ytop - xq[i * dim + 1]);
    double *s = sig + i * 9;
    memset(s, 0, 9 * sizeof *s);
    s[0] = s[8] = K0 * sv;
    s[4] = sv;
    c[i] = 1.0;
  }
  CHECK(demfem_wfe_set_weights(W, c, &err) == DEMFEM_OK);
  const double bg[3] = {0.0, -g, 0.0};
  memset(F0, 0, ndofs * sizeof *F0);
  memset(F1, 0, ndofs * sizeof *F1);
  CHECK(demfem_wfe_prestress_force(W, sig, F1, &err) == DEMFEM_OK);
  CHECK(demfem_wfe_body_load(W, bg, NULL, F0, &err) == DEMFEM_OK);
  double int_dev = 0;
  int ninterior = 0;
  for (int32_t a = 0; a < nn; ++a) {
    int interior = 1;
    for (int d = 0; d < dim; ++d) {
      double y = X[(size_t)a * dim + d];
      if (fabs(y - lo[d]) < 1e-12 || fabs(y - hi[d]) < 1e-12) interior = 0;
    }
    if (!interior) continue;
    ninterior++;
    for (int d = 0; d < nd; ++d)
      int_dev = fmax(int_dev, fabs(F1[(size_t)a * nd + d] - F0[(size_t)a * nd + d]));
  }
  CHECK(ninterior > 0);
  CHECK(int_dev <= 1e-13 * maxabs(F0, ndofs));

  /* a non-finite component is named */
  sig[9 * nq + 4] = NAN;
  CHECK(demfem_wfe_prestress_force(W, sig, F1, &err) == DEMFEM_ERR_ARG);
  CHECK(strstr(err.message, "component 4 at element 1 point 0") != NULL);

  printf("  %s loads: uniform prestress vs face tractions %.1e; lithostatic balance at %d interior "
         "nodes %.1e (of the nodal body load)\n",
         demfem_elem_name(type), dev_uniform, ninterior, int_dev / maxabs(F0, ndofs));
  free(F0), free(F1), free(c), free(sig);
  demfem_wfe_destroy(W);
  demfem_fe_destroy(fe);
  demfem_mesh_destroy(mesh);
}

int main(void)
{
  run_loads(DEMFEM_T3);
  run_loads(DEMFEM_Q4);
  run_loads(DEMFEM_T4);
  run_loads(DEMFEM_H8);
  run_type(DEMFEM_T3);
  run_type(DEMFEM_Q4);
  run_type(DEMFEM_T4);
  run_type(DEMFEM_H8);
  return demfem_test_summary("test_weighted_fe");
}
