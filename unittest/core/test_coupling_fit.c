/* Fit and ghost operators of demfem_coupling: affine fields are fitted
 * exactly on linear elements (1d bar, T3, Q4, T4, H8), the fit equals a dense
 * least-squares solve, ghosts follow the FE interpolation, and a singular fit
 * matrix is reported with the node and its fit-particle count. */
#include "demfem_test.h"
#include "test_coupling_common.h"

static void affine(int dim, int ndof, const double *coef, const double *X, double *u)
{
  for (int k = 0; k < ndof; ++k) {
    u[k] = coef[k * 4];
    for (int d = 0; d < dim; ++d) u[k] += coef[k * 4 + 1 + d] * X[d];
  }
}

static void test_affine(int which)
{
  tc_problem p;
  demfem_coupling *c = NULL;
  demfem_error err;
  tc_setup_case(which, &p);
  int dim = p.g.dim, nd = p.ndof;
  demfem_code rc = demfem_coupling_create(p.nn, nd, p.ntrans, p.role, &p.Cfit, &p.Cgh, &c, &err);
  CHECK(rc == DEMFEM_OK);
  if (rc != DEMFEM_OK) {
    fprintf(stderr, "%s: %s\n", tc_case_name(which), err.message);
    tc_problem_free(&p);
    return;
  }
  CHECK(p.nfit > 0 && p.nghost > 0);
  double coef[6 * 4];
  for (int i = 0; i < 6 * 4; ++i) coef[i] = tc_randu();
  double *q = calloc((size_t)p.nfit * nd, sizeof(double)), *u = calloc((size_t)p.nn * nd, sizeof(double));
  double *gq = calloc((size_t)p.nghost * nd + 1, sizeof(double)), res[6], scale = 0.0;
  for (int i = 0; i < p.nfit; ++i) affine(dim, nd, coef, p.X + (size_t)p.fit[i] * dim, q + (size_t)i * nd);
  for (int a = 0; a < p.nn; ++a) {
    double Y[3];
    tc_grid_coords(&p.g, a, Y);
    if (p.role[a] == DEMFEM_NODE_FREE)
      affine(dim, nd, coef, Y, u + (size_t)a * nd);
    else
      for (int k = 0; k < nd; ++k) u[(size_t)a * nd + k] = 1e30; /* must be overwritten */
  }
  rc = demfem_coupling_apply(c, q, u, gq, &err);
  CHECK(rc == DEMFEM_OK);
  rc = demfem_coupling_fit(c, q, u, res, &err);
  CHECK(rc == DEMFEM_OK);
  double emax_node = 0.0, emax_ghost = 0.0, rmax = 0.0;
  for (int a = 0; a < p.nn; ++a) {
    double Y[3], ua[6];
    tc_grid_coords(&p.g, a, Y);
    affine(dim, nd, coef, Y, ua);
    for (int k = 0; k < nd; ++k) {
      emax_node = fmax(emax_node, fabs(u[(size_t)a * nd + k] - ua[k]));
      scale = fmax(scale, fabs(ua[k]));
    }
  }
  for (int i = 0; i < p.nghost; ++i) {
    double ua[6];
    affine(dim, nd, coef, p.X + (size_t)p.ghost[i] * dim, ua);
    for (int k = 0; k < nd; ++k) emax_ghost = fmax(emax_ghost, fabs(gq[(size_t)i * nd + k] - ua[k]));
  }
  for (int k = 0; k < nd; ++k) rmax = fmax(rmax, res[k]);
  printf("%s: %d nodes (%d prescribed), %d fit, %d ghosts: affine fit max |D^ - u| = %.2e, "
         "residual max|Q'| = %.2e, ghosts max err = %.2e (field scale %.2f)\n",
         tc_case_name(which), p.nn, demfem_coupling_num_prescribed(c), p.nfit, p.nghost, emax_node, rmax, emax_ghost,
         scale);
  CHECK(emax_node < 1e-12 * scale);
  CHECK(rmax < 1e-12 * scale);
  CHECK(emax_ghost < 1e-12 * scale);

  /* random fields: fit equals the dense least-squares solution, ghosts equal
   * sum_a N_a(X) u_a evaluated here from the shape functions. */
  tc_dense_B db;
  tc_dense_B_build(&p, &db);
  for (int i = 0; i < p.nfit * nd; ++i) q[i] = tc_randu();
  for (int a = 0; a < p.nn * nd; ++a) u[a] = tc_randu();
  double *u0 = malloc(sizeof(double) * (size_t)p.nn * nd);
  memcpy(u0, u, sizeof(double) * (size_t)p.nn * nd);
  rc = demfem_coupling_apply(c, q, u, gq, &err);
  CHECK(rc == DEMFEM_OK);
  double efit = 0.0, efree = 0.0, egh = 0.0;
  for (int k = 0; k < nd; ++k) {
    for (int j = 0; j < db.np; ++j) {
      const double *row = db.B + (size_t)(p.nfit + p.nghost + db.nf + j) * db.nx;
      double v = 0.0;
      for (int i = 0; i < p.nfit; ++i) v += row[i] * q[(size_t)i * nd + k];
      for (int a = 0; a < db.nf; ++a) v += row[p.nfit + a] * u0[(size_t)db.fnode[a] * nd + k];
      efit = fmax(efit, fabs(v - u[(size_t)db.pnode[j] * nd + k]));
    }
    for (int a = 0; a < db.nf; ++a)
      efree = fmax(efree, fabs(u0[(size_t)db.fnode[a] * nd + k] - u[(size_t)db.fnode[a] * nd + k]));
  }
  for (int i = 0; i < p.nghost; ++i) {
    int nodes[8];
    double N[8];
    int nen = tc_grid_shape(&p.g, p.X + (size_t)p.ghost[i] * dim, nodes, N);
    for (int k = 0; k < nd; ++k) {
      double v = 0.0;
      for (int b = 0; b < nen; ++b) v += N[b] * u[(size_t)nodes[b] * nd + k];
      egh = fmax(egh, fabs(v - gq[(size_t)i * nd + k]));
    }
  }
  printf("%s: random fields: |D^ - dense least squares| = %.2e, free rows changed by %.2e, "
         "|ghost - sum N_a u_a| = %.2e\n",
         tc_case_name(which), efit, efree, egh);
  CHECK(efit < 1e-11);
  CHECK(efree == 0.0);
  CHECK(egh < 1e-14);
  tc_dense_B_free(&db);
  free(u0);
  free(q);
  free(u);
  free(gq);
  demfem_coupling_destroy(c);
  tc_problem_free(&p);
}

/* 1d bar, nodes 0..3 at x = 0..3; nodes 0, 1 prescribed. */
static void test_singular(void)
{
  int role[4] = {DEMFEM_NODE_PRESCRIBED, DEMFEM_NODE_PRESCRIBED, DEMFEM_NODE_FREE, DEMFEM_NODE_FREE};
  demfem_coupling *c = NULL;
  demfem_error err;
  demfem_code rc;
  char expect[64];
  /* (a) node 0 has no fit particle: the only fit particle is in element [1,2] */
  {
    int32_t ptr[2] = {0, 2}, col[2] = {1, 2};
    double val[2] = {0.7, 0.3};
    demfem_csr_view fit = {1, ptr, col, val};
    rc = demfem_coupling_create(4, 1, 1, role, &fit, NULL, &c, &err);
    CHECK(rc == DEMFEM_ERR_SINGULAR && c == NULL);
    printf("singular (a): %s\n", err.message);
    CHECK(strstr(err.message, "node 0") != NULL);
    CHECK(strstr(err.message, "0 fit particles") != NULL);
  }
  /* (b) one particle in element [0,1] and one in [1,2]: node 0 touched by 1,
   * node 1 by 2, but G = [[N0^2, N0 N1], [N0 N1, N1^2 + M1^2]] is fine;
   * make it degenerate: both particles in element [0,1] at the same place. */
  {
    int32_t ptr[3] = {0, 2, 4}, col[4] = {0, 1, 0, 1};
    double val[4] = {0.6, 0.4, 0.6, 0.4};
    demfem_csr_view fit = {2, ptr, col, val};
    rc = demfem_coupling_create(4, 1, 1, role, &fit, NULL, &c, &err);
    CHECK(rc == DEMFEM_ERR_SINGULAR && c == NULL);
    printf("singular (b): %s\n", err.message);
    CHECK(strstr(err.message, "node 0") != NULL || strstr(err.message, "node 1") != NULL);
    CHECK(strstr(err.message, "2 fit particles") != NULL);
  }
  /* (c) a single particle for two prescribed nodes of one element */
  {
    int32_t ptr[2] = {0, 2}, col[2] = {0, 1};
    double val[2] = {0.25, 0.75};
    demfem_csr_view fit = {1, ptr, col, val};
    rc = demfem_coupling_create(4, 1, 1, role, &fit, NULL, &c, &err);
    CHECK(rc == DEMFEM_ERR_SINGULAR && c == NULL);
    printf("singular (c): %s\n", err.message);
    CHECK(strstr(err.message, "node 0") != NULL || strstr(err.message, "node 1") != NULL);
    CHECK(strstr(err.message, "touched by 1 fit particle:") != NULL);
  }
  /* (d) the same with two distinct particles: positive definite */
  {
    int32_t ptr[3] = {0, 2, 4}, col[4] = {0, 1, 0, 1};
    double val[4] = {0.25, 0.75, 0.8, 0.2};
    demfem_csr_view fit = {2, ptr, col, val};
    rc = demfem_coupling_create(4, 1, 1, role, &fit, NULL, &c, &err);
    CHECK(rc == DEMFEM_OK && c != NULL);
    CHECK(demfem_coupling_fit_count(c, 0) == 2 && demfem_coupling_fit_count(c, 1) == 2);
    CHECK(demfem_coupling_fit_count(c, 2) == 0);
    demfem_coupling_destroy(c);
  }
  /* (e) 2d Q4: a prescribed node with only particles on the opposite edge of
   * its element (N_a = 0 there) counts 0 particles */
  {
    /* nodes (0,0)=0 (1,0)=1 (0,1)=2 (1,1)=3, node 0 prescribed, 3 particles on
     * the edge x = 1 where N_0 = N_2 = 0 */
    int role2[4] = {DEMFEM_NODE_PRESCRIBED, DEMFEM_NODE_FREE, DEMFEM_NODE_FREE, DEMFEM_NODE_FREE};
    int32_t ptr[4] = {0, 4, 8, 12}, col[12] = {0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3};
    double val[12] = {0, 0.8, 0, 0.2, 0, 0.5, 0, 0.5, 0, 0.1, 0, 0.9};
    demfem_csr_view fit = {3, ptr, col, val};
    rc = demfem_coupling_create(4, 3, 2, role2, &fit, NULL, &c, &err);
    CHECK(rc == DEMFEM_ERR_SINGULAR);
    printf("singular (e): %s\n", err.message);
    snprintf(expect, sizeof expect, "node %d is touched by 0 fit particles", 0);
    CHECK(strstr(err.message, expect) != NULL);
  }
  /* bad input */
  {
    int32_t ptr[2] = {0, 1}, col[1] = {7};
    double val[1] = {1.0};
    demfem_csr_view fit = {1, ptr, col, val};
    rc = demfem_coupling_create(4, 1, 1, role, &fit, NULL, &c, &err);
    CHECK(rc == DEMFEM_ERR_ARG);
    rc = demfem_coupling_create(4, 3, 4, role, &fit, NULL, &c, &err);
    CHECK(rc == DEMFEM_ERR_ARG);
    col[0] = 0; /* a valid N_fit, but 6 rotations: the mass solve takes at most 3 components at once */
    rc = demfem_coupling_create(4, 7, 1, role, &fit, NULL, &c, &err);
    CHECK(rc == DEMFEM_ERR_ARG && strstr(err.message, "1 translations and 6 rotations (at most 3 of each)") != NULL);
    CHECK(c == NULL);
  }
}

/* no prescribed node and no fit set: ghosts only; the fit is a no-op */
static void test_no_prescribed(void)
{
  int role[3] = {DEMFEM_NODE_FREE, DEMFEM_NODE_FREE, DEMFEM_NODE_FREE};
  int32_t ptr[3] = {0, 2, 4}, col[4] = {0, 1, 1, 2};
  double val[4] = {0.25, 0.75, 0.5, 0.5}, u[3] = {1.0, 2.0, 4.0}, gq[2], fx[3], f[2] = {1.0, -2.0}, nf[3] = {0, 0, 0};
  demfem_csr_view gh = {2, ptr, col, val};
  demfem_coupling *c = NULL;
  demfem_error err;
  CHECK(demfem_coupling_create(3, 1, 1, role, NULL, &gh, &c, &err) == DEMFEM_OK);
  if (!c) return;
  CHECK(demfem_coupling_num_prescribed(c) == 0 && demfem_coupling_num_fit(c) == 0);
  CHECK(demfem_coupling_apply(c, NULL, u, gq, &err) == DEMFEM_OK);
  CHECK(gq[0] == 1.75 && gq[1] == 3.0);
  CHECK(u[0] == 1.0 && u[1] == 2.0 && u[2] == 4.0);
  CHECK(demfem_coupling_pullback(c, NULL, f, nf, NULL, fx, &err) == DEMFEM_OK);
  CHECK(fx[0] == 0.25 && fx[1] == 0.75 - 1.0 && fx[2] == -1.0);
  demfem_coupling_destroy(c);
}

/* duplicate (row, col) entries are summed: split every entry of the Q4 case
 * into two halves and compare with the original */
static void test_duplicates(void)
{
  tc_problem p;
  demfem_coupling *c1 = NULL, *c2 = NULL;
  demfem_error err;
  tc_setup_case(1, &p);
  const int nd = p.ndof;
  int32_t nz = p.fit_ptr[p.nfit], *ptr = calloc((size_t)p.nfit + 1, 4), *col = calloc(2 * (size_t)nz, 4);
  double *val = calloc(2 * (size_t)nz, 8);
  for (int i = 0; i < p.nfit; ++i) {
    ptr[i + 1] = 2 * p.fit_ptr[i + 1];
    for (int e = p.fit_ptr[i]; e < p.fit_ptr[i + 1]; ++e) {
      col[2 * e] = col[2 * e + 1] = p.fit_col[e];
      val[2 * e] = 0.25 * p.fit_val[e];
      val[2 * e + 1] = 0.75 * p.fit_val[e];
    }
  }
  demfem_csr_view dup = {p.nfit, ptr, col, val};
  CHECK(demfem_coupling_create(p.nn, nd, p.ntrans, p.role, &p.Cfit, &p.Cgh, &c1, &err) == DEMFEM_OK);
  CHECK(demfem_coupling_create(p.nn, nd, p.ntrans, p.role, &dup, &p.Cgh, &c2, &err) == DEMFEM_OK);
  if (c1 && c2) {
    double *q = calloc((size_t)p.nfit * nd, 8), *u1 = calloc((size_t)p.nn * nd, 8), *u2 = calloc((size_t)p.nn * nd, 8);
    double *g1 = calloc((size_t)p.nghost * nd, 8), *g2 = calloc((size_t)p.nghost * nd, 8), e = 0.0;
    for (int i = 0; i < p.nfit * nd; ++i) q[i] = tc_randu();
    for (int i = 0; i < p.nn * nd; ++i) u1[i] = u2[i] = tc_randu();
    CHECK(demfem_coupling_apply(c1, q, u1, g1, &err) == DEMFEM_OK);
    CHECK(demfem_coupling_apply(c2, q, u2, g2, &err) == DEMFEM_OK);
    for (int i = 0; i < p.nn * nd; ++i) e = fmax(e, fabs(u1[i] - u2[i]));
    for (int i = 0; i < p.nghost * nd; ++i) e = fmax(e, fabs(g1[i] - g2[i]));
    printf("duplicate CSR entries: max difference %.2e; fit counts %d vs %d at node 0\n", e,
           demfem_coupling_fit_count(c1, 0), demfem_coupling_fit_count(c2, 0));
    CHECK(e < 1e-13);
    CHECK(demfem_coupling_fit_count(c1, 0) == demfem_coupling_fit_count(c2, 0));
    free(q), free(u1), free(u2), free(g1), free(g2);
  }
  demfem_coupling_destroy(c1);
  demfem_coupling_destroy(c2);
  free(ptr), free(col), free(val);
  tc_problem_free(&p);
}

int main(void)
{
  test_no_prescribed();
  test_duplicates();
  for (int w = 0; w < 5; ++w) test_affine(w);
  test_singular();
  return demfem_test_summary("test_coupling_fit");
}
