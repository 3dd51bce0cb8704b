/* Elements crossed by a band end (demfem_wfe_cut_weights): the fitted rule integrates
 * (1 - w) p exactly for every p of the element's integrand space, against references built
 * here independently of the library's clipping:
 *  - an axis-aligned Q4 rectangle and a profile along x: the integral separates into 1d
 *    integrals, done by Gauss-Legendre on the pieces between the band ends;
 *  - a sheared parallelogram Q4 and a T3 with an oblique direction: a fine composite rule
 *    (200 x 200 subcells with 3x3 Gauss, error O(cell^2) from the cells the kink crosses),
 *    to 1e-7;
 *  - through the weighted FE: the lumped mass of a fitted Q4 equals int (1 - w) N_a;
 *  - 3d: an axis-aligned H8 box and a sheared parallelepiped whose band direction is normal to
 *    two of its edges (s depends on xi alone: separable references, to 1e-14; the fitted
 *    lumped mass of the box), and an oblique direction on the parallelepiped against a
 *    composite rule (2x2x2 Gauss on 40^3 and 80^3 subcells: its error falls as cell^3 from the
 *    cells the kink crosses, so the fitted moments must agree with it to within that);
 *  - not crossed -> NONE, c untouched; a non-parallelogram Q4, a non-parallelepiped H8, a T4
 *    (no rule with 10 points), too few points -> POINTWISE; bad input. */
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

/* through the weighted FE: the lumped mass of node 0 of an axis-aligned box element [0, 2] x
 * ... whose s is x, fitted at order 3, equals rho int (1 - w) N_0 dV = rho |J| int (1 - w)
 * (1 - xi)/2 dxi (the other factors of N_0 integrate to 1) */
static void check_mass_node0(const demfem_mesh *m, demfem_weight_profile p, const double *dir, double detJ,
                             const char *what)
{
  demfem_material mat = {0};
  mat.lambda = 1, mat.mu = 1, mat.kappa = 1, mat.alpha = 1, mat.beta = 1, mat.gamma = 1;
  mat.rho = 2.0, mat.j = 0.5;
  demfem_error err;
  demfem_wfe *W = NULL;
  double c[27], M[48];
  int status;
  CHECK(demfem_wfe_create(m, &mat, 3, &W, &err) == DEMFEM_OK);
  CHECK(demfem_wfe_cut_weights(m, 0, 3, p, dir, S0, S1, c, &status, &err) == DEMFEM_OK);
  if (!W || demfem_wfe_set_weights(W, c, &err) != DEMFEM_OK) {
    CHECK(0);
    demfem_wfe_destroy(W);
    return;
  }
  demfem_wfe_lumped_mass(W, M);
  const double ref0 = mat.rho * detJ * 0.5 * (ref_1d(p, 0, 2, 0) - ref_1d(p, 0, 2, 1));
  printf("%s: lumped mass of node 0 %.15f, exact %.15f\n", what, M[0], ref0);
  CHECK_NEAR(M[0], ref0, 1e-14);
  demfem_wfe_destroy(W);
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


/* 3d: max over the 27 monomials of |sum c w p - reference|, the reference by a composite
 * 2x2x2 Gauss rule on M^3 subcells of the reference cube (H8 only) */
static double check_fine_3d(const demfem_mesh *m, int order, demfem_weight_profile p, const double *dir,
                            const double *c, int M)
{
  double xi[DEMFEM_MAX_QP * 3], wq[DEMFEM_MAX_QP];
  const double g2[2] = {-0.57735026918962576451, 0.57735026918962576451};
  int nq;
  demfem_error err;
  demfem_quadrature(DEMFEM_H8, order, &nq, xi, wq, &err);
  const double *X = demfem_mesh_coords(m);
  double fit[27] = {0}, ref[27] = {0};
  for (int q = 0; q < nq; ++q)
    for (int k = 0, cc = 0; cc <= 2; ++cc)
      for (int b = 0; b <= 2; ++b)
        for (int a = 0; a <= 2; ++a, ++k)
          fit[k] += c[q] * wq[q] * pow(xi[3 * q], a) * pow(xi[3 * q + 1], b) * pow(xi[3 * q + 2], cc);
  const double h = 2.0 / M, wt = h * h * h / 8.0;
  for (int i = 0; i < M; ++i)
    for (int j = 0; j < M; ++j)
      for (int l = 0; l < M; ++l)
        for (int u = 0; u < 8; ++u) {
          const double r[3] = {-1 + (i + 0.5 * (1 + g2[u & 1])) * h, -1 + (j + 0.5 * (1 + g2[(u >> 1) & 1])) * h,
                               -1 + (l + 0.5 * (1 + g2[u >> 2])) * h};
          double x[3], N[8];
          demfem_elem_geometry(DEMFEM_H8, X, r, N, NULL, x, NULL, NULL);
          const double f = wt * cw(p, x[0] * dir[0] + x[1] * dir[1] + x[2] * dir[2]);
          const double pa[3] = {1, r[0], r[0] * r[0]}, pb[3] = {1, r[1], r[1] * r[1]},
                       pc[3] = {1, r[2], r[2] * r[2]};
          for (int k = 0, cc = 0; cc <= 2; ++cc)
            for (int b = 0; b <= 2; ++b)
              for (int a = 0; a <= 2; ++a, ++k) ref[k] += f * pa[a] * pb[b] * pc[cc];
        }
  double worst = 0;
  for (int k = 0; k < 27; ++k) worst = fmax(worst, fabs(fit[k] - ref[k]));
  return worst;
}

/* H8 whose s depends on xi alone, s = x0 + (xi + 1) hx / 2 along the band direction: max over
 * the 27 monomials of |fitted - separable reference| (int eta^b deta = 2/(b+1) or 0) */
static double check_separable_3d(const demfem_mesh *m, demfem_weight_profile p, const double *dir,
                                 double x0, double hx, double *cmin, double *cmax)
{
  double c[27], xi[DEMFEM_MAX_QP * 3], wq[DEMFEM_MAX_QP];
  int status, nq;
  demfem_error err;
  CHECK(demfem_wfe_cut_weights(m, 0, 3, p, dir, S0, S1, c, &status, &err) == DEMFEM_OK);
  CHECK(status == DEMFEM_CUT_FITTED);
  demfem_quadrature(DEMFEM_H8, 3, &nq, xi, wq, &err);
  double worst = 0;
  *cmin = 1, *cmax = 0;
  for (int q = 0; q < nq; ++q) *cmin = fmin(*cmin, c[q]), *cmax = fmax(*cmax, c[q]);
  for (int cc = 0; cc <= 2; ++cc)
    for (int b = 0; b <= 2; ++b)
      for (int a = 0; a <= 2; ++a) {
        double fit = 0;
        for (int q = 0; q < nq; ++q)
          fit += c[q] * wq[q] * pow(xi[3 * q], a) * pow(xi[3 * q + 1], b) * pow(xi[3 * q + 2], cc);
        const double ref = ref_1d(p, x0, hx, a) * (b == 1 ? 0.0 : 2.0 / (b + 1)) * (cc == 1 ? 0.0 : 2.0 / (cc + 1));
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
    if (k == 0) check_mass_node0(m, DEMFEM_WEIGHT_LINEAR, ex, 0.75, "Q4 rectangle");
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
  /* 3d: an axis-aligned box [0, 2] x [0, 1] x [0, 1] and a sheared parallelepiped */
  {
    const double H[24] = {0, 0, 0, 2, 0, 0, 2, 1, 0, 0, 1, 0, 0, 0, 1, 2, 0, 1, 2, 1, 1, 0, 1, 1};
    const double e3[3] = {1, 0, 0};
    demfem_mesh *m = one(DEMFEM_H8, H, 8);
    for (int p = 0; p < 3; ++p) {
      double cmin, cmax;
      const double e = check_separable_3d(m, prof[p], e3, 0.0, 2.0, &cmin, &cmax);
      printf("H8 box, %s: max |fitted - exact moment| = %.2e (c in [%.3f, %.3f])\n", name[p], e, cmin, cmax);
      CHECK(e < 1e-14);
    }
    /* through the weighted FE, |J| = 1/4 */
    check_mass_node0(m, DEMFEM_WEIGHT_CUBIC, e3, 0.25, "H8 box");
    double c[27];
    int status;
    demfem_mesh_destroy(m);

    /* edges e1 = (2, 0.3, 0.2), e2 = (0.4, 1.5, 0), e3 = (0.1, 0.2, 1.2) from X0 = (0.1, 0, 0) */
    const double E1[3] = {2, 0.3, 0.2}, E2[3] = {0.4, 1.5, 0}, E3[3] = {0.1, 0.2, 1.2}, O[3] = {0.1, 0, 0};
    const int uvt[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    double P[24];
    for (int a = 0; a < 8; ++a)
      for (int d = 0; d < 3; ++d) P[3 * a + d] = O[d] + uvt[a][0] * E1[d] + uvt[a][1] * E2[d] + uvt[a][2] * E3[d];
    m = one(DEMFEM_H8, P, 8);
    /* n normal to e2 and e3: s = X . n varies with xi only, from O . n over E1 . n */
    double n[3] = {E2[1] * E3[2] - E2[2] * E3[1], E2[2] * E3[0] - E2[0] * E3[2], E2[0] * E3[1] - E2[1] * E3[0]};
    const double nl = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int d = 0; d < 3; ++d) n[d] /= nl;
    const double x0 = O[0] * n[0] + O[1] * n[1] + O[2] * n[2], hx = E1[0] * n[0] + E1[1] * n[1] + E1[2] * n[2];
    for (int p = 0; p < 3; ++p) {
      double cmin, cmax;
      const double e = check_separable_3d(m, prof[p], n, x0, hx, &cmin, &cmax);
      printf("H8 parallelepiped, band normal to two edges, %s: max |fitted - exact moment| = %.2e\n", name[p], e);
      CHECK(e < 1e-14);
    }
    /* an oblique direction: against the composite rule at two resolutions */
    const double dir[3] = {0.8, 0.36, 0.48};
    for (int p = 1; p < 3; ++p) {
      CHECK(demfem_wfe_cut_weights(m, 0, 3, prof[p], dir, S0, S1, c, &status, &err) == DEMFEM_OK);
      CHECK(status == DEMFEM_CUT_FITTED);
      const double e40 = check_fine_3d(m, 3, prof[p], dir, c, 40), e80 = check_fine_3d(m, 3, prof[p], dir, c, 80);
      printf("H8 parallelepiped, oblique, %s: max |fitted - composite moment| = %.2e (40^3 cells), %.2e (80^3)\n",
             name[p], e40, e80);
      /* the composite rule converges to the fitted moments: cell^3 (kink), a factor ~8 */
      CHECK(e80 < 1e-8 && e80 < e40 / 4);
    }
    /* too few points: order 2 (8 < 27) */
    for (int q = 0; q < 27; ++q) c[q] = 7;
    CHECK(demfem_wfe_cut_weights(m, 0, 2, DEMFEM_WEIGHT_LINEAR, dir, S0, S1, c, &status, &err) == DEMFEM_OK);
    CHECK(status == DEMFEM_CUT_POINTWISE && c[0] == 7);
    demfem_mesh_destroy(m);
  }
  /* not affine: a trapezoid Q4, an H8 with one corner moved; a T4 (its rules have 1 or 4 points) */
  {
    const double X[8] = {0, 0, 2, 0, 1.6, 1.5, 0.2, 1.5};
    demfem_mesh *m = one(DEMFEM_Q4, X, 4);
    double c[27] = {7};
    int status;
    CHECK(demfem_wfe_cut_weights(m, 0, 3, DEMFEM_WEIGHT_CUBIC, ex, S0, S1, c, &status, &err) == DEMFEM_OK);
    CHECK(status == DEMFEM_CUT_POINTWISE && c[0] == 7);
    demfem_mesh_destroy(m);
    const double H[24] = {0, 0, 0, 2, 0, 0, 2, 1, 0, 0, 1, 0, 0, 0, 1, 2, 0, 1, 2.2, 1, 1, 0, 1, 1};
    const double e3[3] = {1, 0, 0};
    m = one(DEMFEM_H8, H, 8);
    CHECK(demfem_wfe_cut_weights(m, 0, 3, DEMFEM_WEIGHT_CUBIC, e3, S0, S1, c, &status, &err) == DEMFEM_OK);
    CHECK(status == DEMFEM_CUT_POINTWISE && c[0] == 7);
    demfem_mesh_destroy(m);
    const double T[12] = {0, 0, 0, 2, 0, 0, 0, 1, 0, 0, 0, 1};
    m = one(DEMFEM_T4, T, 4);
    CHECK(demfem_wfe_cut_weights(m, 0, 2, DEMFEM_WEIGHT_CUBIC, e3, S0, S1, c, &status, &err) == DEMFEM_OK);
    CHECK(status == DEMFEM_CUT_POINTWISE && c[0] == 7);
    demfem_mesh_destroy(m);
  }
  return demfem_test_summary("test_weighted_fe_cut");
}
