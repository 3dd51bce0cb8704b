/* Elements crossed by a band end (demfem_wfe_cut_weights): the fitted rule integrates
 * (1 - w) p exactly for every p of the element's integrand space, against references built
 * here independently of the library's clipping:
 *  - an axis-aligned Q4 rectangle and a profile along x: the integral separates into 1d
 *    integrals, done by Gauss-Legendre on the pieces between the band ends;
 *  - a sheared parallelogram Q4 and a T3 with an oblique direction: a fine composite rule
 *    (200 x 200 subcells with 3x3 Gauss, error O(cell^2) from the cells the kink crosses),
 *    to 1e-7;
 *  - through the weighted FE: the lumped mass of a fitted Q4 equals int (1 - w) N_a;
 *  - not crossed -> NONE, c untouched; H8, a non-parallelogram Q4, too few points -> POINTWISE;
 *    bad input. */
#include <stdlib.h>
#include <string.h>

static const double PI = 3.14159265358979323846;

#include "demfem_element.h"
#include "demfem_test.h"
#include "demfem_weighted_fe.h"

static const double S0 = 0.7, S1 = 2.9;

static double cw(demfem_weight_profile p, double s) { return 1.0 - demfem_weight_profile_eval(p, s, S0, S1); }

/* int_{-1}^{1} (1 - w(x0 + (xi + 1) hx / 2)) xi^a dxi, 10-point Gauss on each piece */
static double ref_1d(demfem_weight_profile p, double x0, double hx, int a)
{
  static double g[10], gw[10];
  static int init = 0;
  if (!init) { /* Gauss-Legendre by Newton on P_10 */
    for (int i = 0; i < 10; ++i) {
      double x = cos(PI * (i + 0.75) / 10.5), dp = 0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = x;
        for (int k = 2; k <= 10; ++k) {
          double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
          p0 = p1, p1 = p2;
        }
        dp = 10 * (x * p1 - p0) / (x * x - 1);
        x -= p1 / dp;
      }
      g[i] = x, gw[i] = 2 / ((1 - x * x) * dp * dp);
    }
    init = 1;
  }
  double cuts[4] = {-1, 0, 0, 1};
  int n = 1;
  for (int k = 0; k < 2; ++k) {
    double s = k ? S1 : S0, xi = 2 * (s - x0) / hx - 1;
    if (xi > -1 && xi < 1 && !(p == DEMFEM_WEIGHT_STEP && k == 1)) cuts[n++] = xi;
  }
  cuts[n++] = 1;
  double sum = 0;
  for (int k = 0; k + 1 < n; ++k) {
    double m = 0.5 * (cuts[k] + cuts[k + 1]), h = 0.5 * (cuts[k + 1] - cuts[k]);
    for (int i = 0; i < 10; ++i) {
      double xi = m + h * g[i];
      sum += h * gw[i] * cw(p, x0 + (xi + 1) * hx / 2) * pow(xi, a);
    }
  }
  return sum;
}

/* one-element mesh */
static demfem_mesh *one(demfem_elem_type type, const double *X, int nn)
{
  demfem_mesh *m = NULL;
  int32_t conn[8];
  for (int a = 0; a < nn; ++a) conn[a] = a;
  demfem_error err;
  CHECK(demfem_mesh_create(type, nn, X, 1, conn, &m, &err) == DEMFEM_OK);
  return m;
}

/* max over monomials of |sum c w p - reference| with the reference by subcells (2d, any
 * element): physical point from the isoparametric map, s = X . dir */
static double check_fine(const demfem_mesh *m, demfem_elem_type type, int order, demfem_weight_profile p,
                         const double *dir, const double *c)
{
  double xi[DEMFEM_MAX_QP * 3], wq[DEMFEM_MAX_QP], g3[3] = {-0.77459666924148337704, 0, 0.77459666924148337704},
                                                   w3[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
  int nq;
  demfem_error err;
  demfem_quadrature(type, order, &nq, xi, wq, &err);
  const double *X = demfem_mesh_coords(m);
  const int M = 200;
  double worst = 0;
  for (int b = 0; b <= 2; ++b)
    for (int a = 0; a <= 2; ++a) {
      if (type == DEMFEM_T3 && a + b > 2) continue;
      double fit = 0, ref = 0;
      for (int q = 0; q < nq; ++q) fit += c[q] * wq[q] * pow(xi[2 * q], a) * pow(xi[2 * q + 1], b);
      for (int i = 0; i < M; ++i)
        for (int j = 0; j < M; ++j)
          for (int u = 0; u < 3; ++u)
            for (int v = 0; v < 3; ++v) {
              double r[2], wt, N[4];
              if (type == DEMFEM_Q4) {
                r[0] = -1 + (i + 0.5 * (1 + g3[u])) * 2.0 / M;
                r[1] = -1 + (j + 0.5 * (1 + g3[v])) * 2.0 / M;
                wt = w3[u] * w3[v] / (M * M);
              } else { /* the unit square onto the triangle: (u, v) -> (u, v (1 - u)) */
                const double uu = (i + 0.5 * (1 + g3[u])) / M, vv = (j + 0.5 * (1 + g3[v])) / M;
                r[0] = uu;
                r[1] = vv * (1 - uu);
                wt = w3[u] * w3[v] * (1 - uu) / (4.0 * M * M);
              }
              double x[2];
              demfem_elem_geometry(type, X, r, N, NULL, x, NULL, NULL);
              ref += wt * cw(p, x[0] * dir[0] + x[1] * dir[1]) * pow(r[0], a) * pow(r[1], b);
            }
      worst = fmax(worst, fabs(fit - ref));
    }
  return worst;
}

int main(void)
{
  const demfem_weight_profile prof[3] = {DEMFEM_WEIGHT_STEP, DEMFEM_WEIGHT_LINEAR, DEMFEM_WEIGHT_CUBIC};
  const char *name[3] = {"step", "linear", "cubic"};
  const double ex[2] = {1.0, 0.0};
  demfem_error err;

  /* axis-aligned rectangle [0, 2] x [0, 1.5] (hx = 2), crossed by s0 = 0.7 (and s1 in the
   * second one, [2.1, 4.1] x [0, 1.5]) */
  for (int k = 0; k < 2; ++k) {
    const double x0 = k ? 2.1 : 0.0, X[8] = {x0, 0, x0 + 2, 0, x0 + 2, 1.5, x0, 1.5};
    demfem_mesh *m = one(DEMFEM_Q4, X, 4);
    for (int p = 0; p < 3; ++p) {
      double c[9] = {0}, xi[27], wq[9];
      int status, nq;
      CHECK(demfem_wfe_cut_weights(m, 0, 3, prof[p], ex, S0, S1, c, &status, &err) == DEMFEM_OK);
      if (k == 1 && p == 0) { /* the step has no end at s1 */
        CHECK(status == DEMFEM_CUT_NONE);
        continue;
      }
      CHECK(status == DEMFEM_CUT_FITTED);
      demfem_quadrature(DEMFEM_Q4, 3, &nq, xi, wq, &err);
      double worst = 0, cmin = 1, cmax = 0;
      for (int b = 0; b <= 2; ++b)
        for (int a = 0; a <= 2; ++a) {
          double fit = 0;
          for (int q = 0; q < nq; ++q) fit += c[q] * wq[q] * pow(xi[2 * q], a) * pow(xi[2 * q + 1], b);
          const double ref = ref_1d(prof[p], x0, 2.0, a) * (b == 1 ? 0.0 : 2.0 / (b + 1));
          worst = fmax(worst, fabs(fit - ref));
        }
      for (int q = 0; q < nq; ++q) cmin = fmin(cmin, c[q]), cmax = fmax(cmax, c[q]);
      printf("Q4 rectangle %d, %s: max |fitted - exact moment| = %.2e (c in [%.3f, %.3f])\n", k, name[p], worst,
             cmin, cmax);
      CHECK(worst < 1e-14);
    }
    /* the same element through the weighted FE: lumped mass = rho int (1 - w) N_a dV */
    if (k == 0) {
      demfem_material mat = {0};
      mat.lambda = 1, mat.mu = 1, mat.kappa = 1, mat.beta = 1, mat.rho = 2.0, mat.j = 0.5;
      demfem_wfe *W = NULL;
      CHECK(demfem_wfe_create(m, &mat, 3, &W, &err) == DEMFEM_OK);
      double c[9], M[12];
      int status;
      CHECK(demfem_wfe_cut_weights(m, 0, 3, DEMFEM_WEIGHT_LINEAR, ex, S0, S1, c, &status, &err) == DEMFEM_OK);
      CHECK(demfem_wfe_set_weights(W, c, &err) == DEMFEM_OK);
      demfem_wfe_lumped_mass(W, M);
      /* N_0 = (1 - xi)(1 - eta)/4: int = (|J| = 0.75) 0.75 * int (1 - w)(1 - xi)/2 dxi * int (1 - eta)/2 deta */
      const double ref0 = 2.0 * 0.75 * 0.5 * (ref_1d(DEMFEM_WEIGHT_LINEAR, 0, 2, 0) - ref_1d(DEMFEM_WEIGHT_LINEAR, 0, 2, 1));
      printf("Q4 rectangle, linear: lumped mass of node 0 %.15f, exact %.15f\n", M[0], ref0);
      CHECK_NEAR(M[0], ref0, 1e-14);
      demfem_wfe_destroy(W);
    }
    demfem_mesh_destroy(m);
  }

  /* a sheared parallelogram and an oblique direction; a T3 */
  {
    const double X[8] = {0, 0, 2, 0.3, 2.8, 1.9, 0.8, 1.6}, dir[2] = {0.8, 0.6};
    const double T[6] = {0, 0, 2.5, 0.4, 0.9, 2.2};
    demfem_mesh *m = one(DEMFEM_Q4, X, 4), *t = one(DEMFEM_T3, T, 3);
    for (int p = 1; p < 3; ++p) {
      double c[9];
      int status;
      CHECK(demfem_wfe_cut_weights(m, 0, 3, prof[p], dir, S0, S1, c, &status, &err) == DEMFEM_OK);
      CHECK(status == DEMFEM_CUT_FITTED);
      double e = check_fine(m, DEMFEM_Q4, 3, prof[p], dir, c);
      printf("Q4 parallelogram, oblique, %s: max |fitted - composite moment| = %.2e\n", name[p], e);
      CHECK(e < 1e-7);
      CHECK(demfem_wfe_cut_weights(t, 0, 3, prof[p], dir, S0, S1, c, &status, &err) == DEMFEM_OK);
      CHECK(status == DEMFEM_CUT_FITTED);
      e = check_fine(t, DEMFEM_T3, 3, prof[p], dir, c);
      printf("T3, oblique, %s: max |fitted - composite moment| = %.2e\n", name[p], e);
      CHECK(e < 1e-7);
    }
    /* too few points: Q4 order 2, T3 order 2 */
    double c[9] = {7, 7, 7, 7, 7, 7, 7, 7, 7};
    int status;
    CHECK(demfem_wfe_cut_weights(m, 0, 2, DEMFEM_WEIGHT_LINEAR, dir, S0, S1, c, &status, &err) == DEMFEM_OK);
    CHECK(status == DEMFEM_CUT_POINTWISE && c[0] == 7);
    CHECK(demfem_wfe_cut_weights(t, 0, 2, DEMFEM_WEIGHT_LINEAR, dir, S0, S1, c, &status, &err) == DEMFEM_OK);
    CHECK(status == DEMFEM_CUT_POINTWISE && c[0] == 7);
    /* not crossed: the band beyond the element */
    CHECK(demfem_wfe_cut_weights(m, 0, 3, DEMFEM_WEIGHT_LINEAR, dir, 10.0, 11.0, c, &status, &err) == DEMFEM_OK);
    CHECK(status == DEMFEM_CUT_NONE && c[0] == 7);
    /* bad input */
    const double zero[2] = {0, 0};
    CHECK(demfem_wfe_cut_weights(m, 0, 3, DEMFEM_WEIGHT_LINEAR, zero, S0, S1, c, &status, &err) == DEMFEM_ERR_ARG);
    CHECK(demfem_wfe_cut_weights(m, 1, 3, DEMFEM_WEIGHT_LINEAR, dir, S0, S1, c, &status, &err) == DEMFEM_ERR_ARG);
    CHECK(demfem_wfe_cut_weights(m, 0, 3, DEMFEM_WEIGHT_LINEAR, dir, S1, S0, c, &status, &err) == DEMFEM_ERR_ARG);
    printf("bad band: %s\n", err.message);
    demfem_mesh_destroy(m);
    demfem_mesh_destroy(t);
  }
  /* not affine: a trapezoid Q4; 3d: one H8 */
  {
    const double X[8] = {0, 0, 2, 0, 1.6, 1.5, 0.2, 1.5};
    demfem_mesh *m = one(DEMFEM_Q4, X, 4);
    double c[27] = {7};
    int status;
    CHECK(demfem_wfe_cut_weights(m, 0, 3, DEMFEM_WEIGHT_CUBIC, ex, S0, S1, c, &status, &err) == DEMFEM_OK);
    CHECK(status == DEMFEM_CUT_POINTWISE && c[0] == 7);
    demfem_mesh_destroy(m);
    const double H[24] = {0, 0, 0, 2, 0, 0, 2, 1, 0, 0, 1, 0, 0, 0, 1, 2, 0, 1, 2, 1, 1, 0, 1, 1};
    const double e3[3] = {1, 0, 0};
    m = one(DEMFEM_H8, H, 8);
    CHECK(demfem_wfe_cut_weights(m, 0, 3, DEMFEM_WEIGHT_CUBIC, e3, S0, S1, c, &status, &err) == DEMFEM_OK);
    CHECK(status == DEMFEM_CUT_POINTWISE && c[0] == 7);
    demfem_mesh_destroy(m);
  }
  return demfem_test_summary("test_weighted_fe_cut");
}
