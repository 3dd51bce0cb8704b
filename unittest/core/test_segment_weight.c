/* Segment (bond-integral) contact weights: the exact mean of each profile over a segment
 * against closed-form antiderivatives written here (not the library's Gauss rule), across
 * and between the band ends; symmetry in the end points; the chain partition (the segments of
 * a 1d chain tile the line, so their weights sum to the integral of w); the adaptive rule
 * against the same closed forms, a smooth formula (erf) and a jump; bad input. */
#include "demfem_test.h"
#include "demfem_coupling.h"

#include <math.h>

static const double PI = 3.14159265358979323846;

static const double S0 = 1.25, S1 = 3.75;

/* antiderivative P(s) = int_0^s w of each profile (s0 = S0, s1 = S1) */
static double antiderivative(demfem_weight_profile p, double s)
{
  const double W = S1 - S0;
  if (s <= S0) return s;
  if (p == DEMFEM_WEIGHT_STEP) return S0;
  const double t = fmin((s - S0) / W, 1.0);
  /* int_0^t w(t') W dt': linear 1 - t -> t - t^2/2; cubic 1 - 3t^2 + 2t^3 -> t - t^3 + t^4/2 */
  const double in = (p == DEMFEM_WEIGHT_LINEAR) ? t - 0.5 * t * t : t - t * t * t + 0.5 * t * t * t * t;
  return S0 + W * in;
}

static double exact_mean(demfem_weight_profile p, double a, double b)
{
  return (antiderivative(p, b) - antiderivative(p, a)) / (b - a);
}

typedef struct {
  demfem_weight_profile p;
  int calls;
} prof_ctx;

static double profile_fn(const double *X, void *ctx)
{
  prof_ctx *c = ctx;
  c->calls++;
  return demfem_weight_profile_eval(c->p, X[0], S0, S1);
}

static double gauss_fn(const double *X, void *ctx)
{
  (void)ctx;
  return exp(-X[0] * X[0] - X[1] * X[1]);
}

static double nan_fn(const double *X, void *ctx)
{
  (void)ctx;
  return X[0] > 0.5 ? NAN : 1.0;
}

int main(void)
{
  const demfem_weight_profile prof[3] = {DEMFEM_WEIGHT_STEP, DEMFEM_WEIGHT_LINEAR, DEMFEM_WEIGHT_CUBIC};
  const char *name[3] = {"step", "linear", "cubic"};
  demfem_error err;

  /* exact means over segments of length 0.3 .. 1.3 placed everywhere across the band */
  for (int p = 0; p < 3; ++p) {
    double maxerr = 0.0, maxasym = 0.0;
    for (int i = 0; i < 4000; ++i) {
      const double a = -0.5 + i * 1.37e-3, len = 0.3 + 1.0 * ((i * 7) % 11) / 10.0, b = a + len;
      const double beta = demfem_segment_weight_profile(prof[p], a, b, S0, S1);
      const double back = demfem_segment_weight_profile(prof[p], b, a, S0, S1);
      maxerr = fmax(maxerr, fabs(beta - exact_mean(prof[p], a, b)));
      maxasym = fmax(maxasym, fabs(beta - back));
    }
    printf("%s: max |beta - closed form| = %.2e, max |beta(a,b) - beta(b,a)| = %.1e\n", name[p], maxerr, maxasym);
    /* the closed form itself loses eps |P| / (b - a) ~ 4e-15 to cancellation */
    CHECK(maxerr < 1e-14);
    CHECK(maxasym == 0.0);
    /* a zero-length segment is the point value */
    CHECK(demfem_segment_weight_profile(prof[p], 2.0, 2.0, S0, S1) == demfem_weight_profile_eval(prof[p], 2.0, S0, S1));
  }
  /* step: the fraction of the segment on the particle side */
  CHECK_NEAR(demfem_segment_weight_profile(DEMFEM_WEIGHT_STEP, 1.0, 2.0, S0, S1), 0.25, 1e-16);
  /* the mean rule (wi + wj)/2 is off where a kink lies inside: linear, segment [0.75, 1.75]
   * (kink at 1.25): exact 1 - 0.5 * 0.5^2 / 2.5 / 1 = 0.95, mean rule 0.9 */
  CHECK_NEAR(demfem_segment_weight_profile(DEMFEM_WEIGHT_LINEAR, 0.75, 1.75, S0, S1), 0.95, 1e-15);

  /* chain partition: consecutive segments of a chain with spacing d tile [x0, x0 + n d], so
   * d sum beta = int w exactly, whatever the profile and where the band ends fall */
  for (int p = 0; p < 3; ++p) {
    const double d = 0.37, x0 = -0.61;
    const int n = 20;
    double sum = 0.0;
    for (int k = 0; k < n; ++k) sum += d * demfem_segment_weight_profile(prof[p], x0 + k * d, x0 + (k + 1) * d, S0, S1);
    const double exact = antiderivative(prof[p], x0 + n * d) - antiderivative(prof[p], x0);
    printf("%s chain: d sum beta = %.15f, int w = %.15f\n", name[p], sum, exact);
    CHECK_NEAR(sum, exact, 1e-14);
  }

  /* end points in 3d along a direction that is not a unit vector */
  {
    const double dir[3] = {0.0, 3.0, 4.0}, Xa[3] = {9.0, 0.0, 1.0}, Xb[3] = {-2.0, 1.5, 3.0};
    /* s = X . dir / 5: sa = 0.8, sb = (4.5 + 12) / 5 = 3.3 */
    double beta;
    CHECK(demfem_segment_weight(DEMFEM_WEIGHT_CUBIC, 3, Xa, Xb, dir, S0, S1, &beta, &err) == DEMFEM_OK);
    CHECK_NEAR(beta, exact_mean(DEMFEM_WEIGHT_CUBIC, 0.8, 3.3), 1e-15);
    const double zero[3] = {0.0, 0.0, 0.0};
    CHECK(demfem_segment_weight(DEMFEM_WEIGHT_CUBIC, 3, Xa, Xb, zero, S0, S1, &beta, &err) == DEMFEM_ERR_ARG);
    printf("zero direction: %s\n", err.message);
    CHECK(demfem_segment_weight(DEMFEM_WEIGHT_CUBIC, 3, Xa, Xb, dir, S1, S0, &beta, &err) == DEMFEM_ERR_ARG);
    CHECK(demfem_segment_weight(DEMFEM_WEIGHT_CUBIC, 4, Xa, Xb, dir, S0, S1, &beta, &err) == DEMFEM_ERR_ARG);
    CHECK(demfem_segment_weight(DEMFEM_WEIGHT_CUBIC, 3, Xa, NULL, dir, S0, S1, &beta, &err) == DEMFEM_ERR_ARG);
  }

  /* adaptive Simpson: the profiles through a callback, against the closed forms */
  const double tol = 1e-12;
  for (int p = 0; p < 3; ++p) {
    double maxerr = 0.0;
    int maxcalls = 0;
    for (int i = 0; i < 200; ++i) {
      const double a = -0.5 + i * 0.0237, b = a + 1.0;
      const double Xa[2] = {a, 0.3}, Xb[2] = {b, -0.2};
      prof_ctx c = {prof[p], 0};
      double beta;
      int nev;
      CHECK(demfem_segment_weight_adaptive(2, Xa, Xb, profile_fn, &c, tol, &beta, &nev, &err) == DEMFEM_OK);
      CHECK(nev == c.calls);
      maxerr = fmax(maxerr, fabs(beta - exact_mean(prof[p], a, b)));
      if (nev > maxcalls) maxcalls = nev;
    }
    printf("%s adaptive (tol %g): max |beta - closed form| = %.2e, at most %d evaluations\n", name[p], tol,
           maxerr, maxcalls);
    /* a kink or a jump is located to 2^-40 of the segment */
    CHECK(maxerr < (p == 0 ? 2e-12 : 1e-12));
  }
  {
    /* int_0^1 exp(-(t^2 + 0)) dt along x from (0, 0) to (1, 0) = sqrt(pi)/2 erf(1) */
    const double Xa[2] = {0.0, 0.0}, Xb[2] = {1.0, 0.0};
    double beta;
    int nev;
    CHECK(demfem_segment_weight_adaptive(2, Xa, Xb, gauss_fn, NULL, tol, &beta, &nev, &err) == DEMFEM_OK);
    printf("exp(-x^2): beta - sqrt(pi)/2 erf(1) = %.2e with %d evaluations\n", beta - 0.5 * sqrt(PI) * erf(1.0), nev);
    CHECK_NEAR(beta, 0.5 * sqrt(PI) * erf(1.0), 1e-12);
    CHECK(demfem_segment_weight_adaptive(2, Xa, Xb, gauss_fn, NULL, 1e-10, &beta, &nev, &err) == DEMFEM_OK);
    printf("exp(-x^2), tol 1e-10 (fix demfem's): error %.2e with %d evaluations\n", beta - 0.5 * sqrt(PI) * erf(1.0), nev);
    CHECK_NEAR(beta, 0.5 * sqrt(PI) * erf(1.0), 1e-10);
    CHECK(demfem_segment_weight_adaptive(2, Xa, Xb, nan_fn, NULL, tol, &beta, &nev, &err) == DEMFEM_ERR_ARG);
    printf("NaN: %s\n", err.message);
    CHECK(demfem_segment_weight_adaptive(2, Xa, Xb, gauss_fn, NULL, 0.0, &beta, NULL, &err) == DEMFEM_ERR_ARG);
    CHECK(demfem_segment_weight_adaptive(0, Xa, Xb, gauss_fn, NULL, tol, &beta, NULL, &err) == DEMFEM_ERR_ARG);
    CHECK(demfem_segment_weight_adaptive(2, Xa, Xb, NULL, NULL, tol, &beta, NULL, &err) == DEMFEM_ERR_ARG);
  }
  return demfem_test_summary("test_segment_weight");
}
