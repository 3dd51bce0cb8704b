/* demfem_spectrum: the energy of a sinusoid in its bin (closed form), the
 * Nyquist bin, Parseval's identity with unequal and empty bins (even and odd
 * bin counts), the additivity of lines (what the MPI reduction relies on), and
 * the argument errors. */
#include <math.h>
#include <stdlib.h>

#include "demfem_spectrum.h"
#include "demfem_test.h"

static const double PI = 3.14159265358979323846;

/* sum_j E_j[v] over all wavenumbers */
static double sum_energy(const double *E, int nk, int nv, int v)
{
  double s = 0.0;
  for (int j = 0; j < nk; j++) s += E[j * nv + v];
  return s;
}

/* A cos(k0 s + phi) on a lattice of 3 points per bin (mass 0.5 each, spread
 * inside the bin): the energy 1/2 M_total A^2 / 2 lands in bin j0, and a value
 * 2 A sin(...) in the second column gets 4 times as much. */
static void test_sinusoid(void)
{
  const int n = 64, j0 = 5;
  const double lo = -3.0, hi = 29.0, A = 1e-3, phi = 0.7, m = 0.5;
  demfem_spectrum *sp = NULL;
  CHECK(demfem_spectrum_create(n, lo, hi, 2, &sp, NULL) == DEMFEM_OK);
  const double ds = (hi - lo) / n, k0 = 2.0 * PI * j0 / (hi - lo);
  CHECK_NEAR(demfem_spectrum_wavenumber(sp, j0), k0, 1e-15);
  CHECK(demfem_spectrum_nk(sp) == n / 2 + 1);
  double mtot = 0.0;
  for (int b = 0; b < n; b++)
    for (int p = 0; p < 3; p++) {
      /* all points of a bin at its centre: the bin mean is the sample there */
      const double s = lo + (b + 0.5) * ds;
      const double f[2] = {A * cos(k0 * s + phi), 2.0 * A * sin(k0 * s + phi)};
      CHECK(demfem_spectrum_add(sp, s, m, f) == 1);
      mtot += m;
    }
  const int nk = demfem_spectrum_nk(sp);
  double *E = malloc(sizeof(double) * (size_t) nk * 2);
  CHECK(demfem_spectrum_energy(sp, E, NULL) == DEMFEM_OK);
  const double expect = 0.5 * mtot * A * A / 2.0;
  CHECK_NEAR(E[j0 * 2 + 0], expect, 1e-12 * expect);
  CHECK_NEAR(E[j0 * 2 + 1], 4.0 * expect, 4e-12 * expect);
  for (int j = 0; j < nk; j++)
    if (j != j0) CHECK(E[j * 2 + 0] < 1e-24 * expect && E[j * 2 + 1] < 1e-24 * expect);
  free(E);
  demfem_spectrum_destroy(sp);
}

/* (-1)^b: all of it at j = n/2, which is counted once (c = 1) */
static void test_nyquist(void)
{
  const int n = 16;
  demfem_spectrum *sp = NULL;
  CHECK(demfem_spectrum_create(n, 0.0, 8.0, 1, &sp, NULL) == DEMFEM_OK);
  for (int b = 0; b < n; b++) {
    const double f = (b % 2) ? -2.0 : 2.0;
    demfem_spectrum_add(sp, 0.25 + 0.5 * b, 1.5, &f);
  }
  double E[9];
  CHECK(demfem_spectrum_energy(sp, E, NULL) == DEMFEM_OK);
  const double expect = 0.5 * (1.5 * n) * 4.0;
  CHECK_NEAR(E[8], expect, 1e-13 * expect);
  CHECK_NEAR(sum_energy(E, 9, 1, 0), expect, 1e-13 * expect);
  demfem_spectrum_destroy(sp);
}

/* Random points and masses, some bins empty: sum_j E_j = 1/2 sum_b M_b fbar_b^2
 * with fbar_b, M_b computed here from the points; and two half-sets binned
 * separately, lines summed, give the same energies. */
static void test_parseval_and_additivity(int n)
{
  const int nv = 2, npts = 5 * n;
  const double lo = 1.0, hi = 11.0;
  demfem_spectrum *all = NULL, *a = NULL, *b = NULL;
  CHECK(demfem_spectrum_create(n, lo, hi, nv, &all, NULL) == DEMFEM_OK);
  CHECK(demfem_spectrum_create(n, lo, hi, nv, &a, NULL) == DEMFEM_OK);
  CHECK(demfem_spectrum_create(n, lo, hi, nv, &b, NULL) == DEMFEM_OK);
  double *M = calloc((size_t) n, sizeof(double)), *P = calloc((size_t) n * nv, sizeof(double));
  srand(12345);
  int outside = 0;
  for (int p = 0; p < npts; p++) {
    /* s over [lo - 1, hi + 1): some points outside; bins 2 and 3 left empty */
    double s = lo - 1.0 + (hi - lo + 2.0) * rand() / ((double) RAND_MAX + 1.0);
    const int bin = (int) floor((s - lo) / (hi - lo) * n);
    if (bin == 2 || bin == 3) continue;
    const double m = 0.1 + rand() / (double) RAND_MAX;
    const double f[2] = {rand() / (double) RAND_MAX - 0.5, 3.0 * (rand() / (double) RAND_MAX - 0.3)};
    const int in = demfem_spectrum_add(all, s, m, f);
    demfem_spectrum_add((p % 2) ? a : b, s, m, f);
    CHECK(in == (s >= lo && s < hi));
    if (!in) {
      outside++;
      continue;
    }
    M[bin] += m;
    for (int v = 0; v < nv; v++) P[bin * nv + v] += m * f[v];
  }
  CHECK(outside > 0);
  const int nk = demfem_spectrum_nk(all);
  double *E = malloc(sizeof(double) * (size_t) nk * nv), *E2 = malloc(sizeof(double) * (size_t) nk * nv);
  CHECK(demfem_spectrum_energy(all, E, NULL) == DEMFEM_OK);
  for (int v = 0; v < nv; v++) {
    double direct = 0.0;
    for (int k = 0; k < n; k++)
      if (M[k] > 0.0) direct += 0.5 * P[k * nv + v] * P[k * nv + v] / M[k];
    CHECK_NEAR(sum_energy(E, nk, nv, v), direct, 1e-13 * direct);
  }
  double *la = demfem_spectrum_line(a);
  const double *lb = demfem_spectrum_line(b);
  CHECK(demfem_spectrum_line_size(a) == n * (1 + nv));
  for (int i = 0; i < demfem_spectrum_line_size(a); i++) la[i] += lb[i];
  CHECK(demfem_spectrum_energy(a, E2, NULL) == DEMFEM_OK);
  for (int i = 0; i < nk * nv; i++) CHECK_NEAR(E2[i], E[i], 1e-12 * (E[i] + 1e-300) + 1e-15);
  /* clear empties the line */
  demfem_spectrum_clear(all);
  CHECK(demfem_spectrum_energy(all, E, NULL) == DEMFEM_OK);
  CHECK(sum_energy(E, nk, nv, 0) == 0.0 && sum_energy(E, nk, nv, 1) == 0.0);
  free(M), free(P), free(E), free(E2);
  demfem_spectrum_destroy(all), demfem_spectrum_destroy(a), demfem_spectrum_destroy(b);
}

static void test_errors(void)
{
  demfem_spectrum *sp = (demfem_spectrum *) &sp; /* any non-NULL: create must reset it */
  demfem_error err;
  CHECK(demfem_spectrum_create(1, 0.0, 1.0, 1, &sp, &err) == DEMFEM_ERR_ARG && sp == NULL);
  CHECK(demfem_spectrum_create(8, 1.0, 1.0, 1, &sp, &err) == DEMFEM_ERR_ARG && sp == NULL);
  CHECK(demfem_spectrum_create(8, 2.0, 1.0, 1, &sp, &err) == DEMFEM_ERR_ARG);
  CHECK(demfem_spectrum_create(8, 0.0, INFINITY, 1, &sp, &err) == DEMFEM_ERR_ARG);
  CHECK(demfem_spectrum_create(8, NAN, 1.0, 1, &sp, &err) == DEMFEM_ERR_ARG);
  CHECK(demfem_spectrum_create(8, 0.0, 1.0, 0, &sp, &err) == DEMFEM_ERR_ARG);
  CHECK(demfem_spectrum_create(8, 0.0, 1.0, 1, NULL, &err) == DEMFEM_ERR_ARG);

  CHECK(demfem_spectrum_create(8, 0.0, 1.0, 1, &sp, &err) == DEMFEM_OK);
  const double f = 1.0, bad = NAN;
  CHECK(demfem_spectrum_add(sp, 1.0, 1.0, &f) == 0); /* s = hi is outside */
  CHECK(demfem_spectrum_add(sp, -1e-300, 1.0, &f) == 0);
  CHECK(demfem_spectrum_add(sp, NAN, 1.0, &f) == 0);
  CHECK(demfem_spectrum_add(sp, 0.0, 1.0, &f) == 1); /* s = lo is inside */
  CHECK(demfem_spectrum_add(sp, nextafter(1.0, 0.0), 1.0, &f) == 1);
  double E[5];
  CHECK(demfem_spectrum_energy(sp, E, &err) == DEMFEM_OK);
  CHECK_NEAR(sum_energy(E, 5, 1, 0), 1.0, 1e-15); /* two unit masses at f = 1, in bins 0 and 7 */
  demfem_spectrum_add(sp, 0.3, -5.0, &f);
  CHECK(demfem_spectrum_energy(sp, E, &err) == DEMFEM_ERR_ARG && err.code == DEMFEM_ERR_ARG);
  printf("negative mass: %s\n", err.message);
  demfem_spectrum_clear(sp);
  demfem_spectrum_add(sp, 0.3, 1.0, &bad);
  CHECK(demfem_spectrum_energy(sp, E, &err) == DEMFEM_ERR_ARG);
  printf("NaN value: %s\n", err.message);
  demfem_spectrum_destroy(sp);
  demfem_spectrum_destroy(NULL);
}

int main(void)
{
  test_sinusoid();
  test_nyquist();
  test_parseval_and_additivity(40);
  test_parseval_and_additivity(37);
  test_errors();
  return demfem_test_summary("test_spectrum");
}
