/* libdemfem: energy-partition weights of the coupling (see demfem_coupling.h
 * and doc/src/demfem_formulation.rst, section 4). */
#include <math.h>
#include <stddef.h>

#include "demfem_coupling.h"

double demfem_weight_profile_eval(demfem_weight_profile profile, double s, double s0, double s1)
{
  double t;
  if (profile == DEMFEM_WEIGHT_STEP) return s < s0 ? 1.0 : 0.0;
  if (s <= s0) return 1.0;
  if (s >= s1) return 0.0;
  t = (s - s0) / (s1 - s0);
  if (profile == DEMFEM_WEIGHT_LINEAR) return 1.0 - t;
  /* cubic (smoothstep): 1 - (3 t^2 - 2 t^3) = (1 - t)^2 (1 + 2 t) */
  return (1.0 - t) * (1.0 - t) * (1.0 + 2.0 * t);
}

demfem_code demfem_weight_at(demfem_weight_profile profile, int dim, const double *X,
                             const double *dir, double s0, double s1, double *w_particle,
                             double *w_continuum, demfem_error *err)
{
  double len = 0.0, s = 0.0, w;
  if (dim < 1 || dim > 3) return demfem_error_set(err, DEMFEM_ERR_ARG, "weight: dim = %d, expected 1, 2 or 3", dim);
  if (!X || !dir || !w_particle) return demfem_error_set(err, DEMFEM_ERR_ARG, "weight: NULL argument");
  if (profile != DEMFEM_WEIGHT_STEP && profile != DEMFEM_WEIGHT_LINEAR && profile != DEMFEM_WEIGHT_CUBIC)
    return demfem_error_set(err, DEMFEM_ERR_ARG, "weight: unknown profile %d", (int)profile);
  if (!(s0 < s1)) return demfem_error_set(err, DEMFEM_ERR_ARG, "weight: band [s0, s1] = [%g, %g] needs s0 < s1", s0, s1);
  for (int d = 0; d < dim; ++d) len += dir[d] * dir[d];
  len = sqrt(len);
  if (!(len > 0.0) || !isfinite(len)) return demfem_error_set(err, DEMFEM_ERR_ARG, "weight: direction has zero length");
  for (int d = 0; d < dim; ++d) s += X[d] * dir[d];
  w = demfem_weight_profile_eval(profile, s / len, s0, s1);
  *w_particle = w;
  if (w_continuum) *w_continuum = 1.0 - w;
  return DEMFEM_OK;
}

/* mean of the profile over [a, b], a < b, where it is one polynomial of degree <= 3 */
static double piece_mean(demfem_weight_profile profile, double a, double b, double s0, double s1)
{
  const double m = 0.5 * (a + b), h = 0.5 * (b - a) * 0.57735026918962576451; /* 1/sqrt(3) */
  return 0.5 * (demfem_weight_profile_eval(profile, m - h, s0, s1) +
                demfem_weight_profile_eval(profile, m + h, s0, s1));
}

double demfem_segment_weight_profile(demfem_weight_profile profile, double sa, double sb, double s0,
                                     double s1)
{
  double a = fmin(sa, sb), b = fmax(sa, sb), cut[4], sum = 0.0;
  int n = 0;
  if (!(b > a)) return demfem_weight_profile_eval(profile, a, s0, s1);
  cut[n++] = a;
  if (s0 > a && s0 < b) cut[n++] = s0;
  if (s1 > a && s1 < b && profile != DEMFEM_WEIGHT_STEP) cut[n++] = s1;
  cut[n++] = b;
  for (int k = 0; k + 1 < n; ++k) sum += (cut[k + 1] - cut[k]) * piece_mean(profile, cut[k], cut[k + 1], s0, s1);
  return sum / (b - a);
}

demfem_code demfem_segment_weight(demfem_weight_profile profile, int dim, const double *Xa,
                                  const double *Xb, const double *dir, double s0, double s1,
                                  double *beta, demfem_error *err)
{
  double wa, len = 0.0, sa = 0.0, sb = 0.0;
  if (!Xa || !Xb || !dir || !beta) return demfem_error_set(err, DEMFEM_ERR_ARG, "segment weight: NULL argument");
  demfem_code rc = demfem_weight_at(profile, dim, Xa, dir, s0, s1, &wa, NULL, err); /* the checks */
  if (rc) return rc;
  for (int d = 0; d < dim; ++d) {
    len += dir[d] * dir[d];
    sa += Xa[d] * dir[d];
    sb += Xb[d] * dir[d];
  }
  len = sqrt(len);
  *beta = demfem_segment_weight_profile(profile, sa / len, sb / len, s0, s1);
  return DEMFEM_OK;
}

typedef struct adaptive_ctx {
  int dim, nevals, failed;
  const double *Xa, *Xb;
  demfem_weight_fn fn;
  void *ctx;
  double tbad, wbad;
} adaptive_ctx;

static double adaptive_eval(adaptive_ctx *A, double t)
{
  double X[3] = {0.0, 0.0, 0.0};
  for (int d = 0; d < A->dim; ++d) X[d] = A->Xa[d] + t * (A->Xb[d] - A->Xa[d]);
  const double w = A->fn(X, A->ctx);
  A->nevals++;
  if (!isfinite(w) && !A->failed) {
    A->failed = 1;
    A->tbad = t;
    A->wbad = w;
  }
  return A->failed ? 0.0 : w;
}

/* integral over [a, b] given w at a, m = (a+b)/2, b and its Simpson value s */
static double adaptive_simpson(adaptive_ctx *A, double a, double b, double fa, double fm, double fb,
                               double s, double tol, int depth)
{
  const double m = 0.5 * (a + b), lm = 0.5 * (a + m), rm = 0.5 * (m + b);
  const double flm = adaptive_eval(A, lm), frm = adaptive_eval(A, rm);
  const double sl = (m - a) / 6.0 * (fa + 4.0 * flm + fm), sr = (b - m) / 6.0 * (fm + 4.0 * frm + fb);
  const double d = sl + sr - s;
  if (A->failed || depth >= 40 || fabs(d) <= 15.0 * tol) return sl + sr + d / 15.0;
  return adaptive_simpson(A, a, m, fa, flm, fm, sl, 0.5 * tol, depth + 1) +
         adaptive_simpson(A, m, b, fm, frm, fb, sr, 0.5 * tol, depth + 1);
}

demfem_code demfem_segment_weight_adaptive(int dim, const double *Xa, const double *Xb,
                                           demfem_weight_fn fn, void *ctx, double tol,
                                           double *beta, int *nevals, demfem_error *err)
{
  if (dim < 1 || dim > 3) return demfem_error_set(err, DEMFEM_ERR_ARG, "segment weight: dim = %d, expected 1, 2 or 3", dim);
  if (!Xa || !Xb || !fn || !beta) return demfem_error_set(err, DEMFEM_ERR_ARG, "segment weight: NULL argument");
  if (!(tol > 0.0)) return demfem_error_set(err, DEMFEM_ERR_ARG, "segment weight: tolerance %g must be > 0", tol);
  adaptive_ctx A = {dim, 0, 0, Xa, Xb, fn, ctx, 0.0, 0.0};
  const double fa = adaptive_eval(&A, 0.0), fm = adaptive_eval(&A, 0.5), fb = adaptive_eval(&A, 1.0);
  const double v = adaptive_simpson(&A, 0.0, 1.0, fa, fm, fb, (fa + 4.0 * fm + fb) / 6.0, tol, 0);
  if (nevals) *nevals = A.nevals;
  if (A.failed) {
    double X[3] = {0.0, 0.0, 0.0};
    for (int d = 0; d < dim; ++d) X[d] = Xa[d] + A.tbad * (Xb[d] - Xa[d]);
    return demfem_error_set(err, DEMFEM_ERR_ARG, "segment weight: w = %g at (%g, %g, %g) is not finite", A.wbad, X[0], X[1], X[2]);
  }
  *beta = v;
  return DEMFEM_OK;
}
