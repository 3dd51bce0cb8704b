#include "demfem_spectrum.h"

#include <fftw3.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* pi to double precision (M_PI is not C11) */
static const double DEMFEM_SPECTRUM_PI = 3.14159265358979323846;

struct demfem_spectrum {
  int nbins, nvalues;
  double lo, hi;
  double *line;     /* nbins * (1 + nvalues) */
  double *g;        /* nbins, FFT input */
  fftw_complex *G;  /* nbins/2 + 1, FFT output */
  fftw_plan plan;
};

demfem_code demfem_spectrum_create(int nbins, double lo, double hi, int nvalues, demfem_spectrum **sp,
                                   demfem_error *err)
{
  if (!sp) return demfem_error_set(err, DEMFEM_ERR_ARG, "spectrum: NULL output pointer");
  *sp = NULL;
  if (nbins < 2) return demfem_error_set(err, DEMFEM_ERR_ARG, "spectrum: %d bins (need at least 2)", nbins);
  if (!(isfinite(lo) && isfinite(hi) && lo < hi))
    return demfem_error_set(err, DEMFEM_ERR_ARG, "spectrum: range [%g, %g) is empty or not finite", lo, hi);
  if (nvalues < 1) return demfem_error_set(err, DEMFEM_ERR_ARG, "spectrum: %d values (need at least 1)", nvalues);
  demfem_spectrum *s = calloc(1, sizeof *s);
  if (!s) return demfem_error_set(err, DEMFEM_ERR_ALLOC, "spectrum: out of memory");
  s->nbins = nbins, s->nvalues = nvalues, s->lo = lo, s->hi = hi;
  s->line = calloc((size_t) nbins * (size_t) (1 + nvalues), sizeof(double));
  s->g = fftw_malloc(sizeof(double) * (size_t) nbins);
  s->G = fftw_malloc(sizeof(fftw_complex) * (size_t) (nbins / 2 + 1));
  if (s->line && s->g && s->G) s->plan = fftw_plan_dft_r2c_1d(nbins, s->g, s->G, FFTW_ESTIMATE);
  if (!s->plan) {
    demfem_spectrum_destroy(s);
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "spectrum: out of memory for %d bins", nbins);
  }
  *sp = s;
  return DEMFEM_OK;
}

void demfem_spectrum_destroy(demfem_spectrum *sp)
{
  if (!sp) return;
  if (sp->plan) fftw_destroy_plan(sp->plan);
  fftw_free(sp->g);
  fftw_free(sp->G);
  free(sp->line);
  free(sp);
}

void demfem_spectrum_clear(demfem_spectrum *sp)
{
  memset(sp->line, 0, sizeof(double) * (size_t) demfem_spectrum_line_size(sp));
}

int demfem_spectrum_add(demfem_spectrum *sp, double s, double m, const double *f)
{
  if (!(s >= sp->lo && s < sp->hi)) return 0;
  int b = (int) ((s - sp->lo) / (sp->hi - sp->lo) * sp->nbins);
  if (b >= sp->nbins) b = sp->nbins - 1; /* s just below hi, rounded up */
  double *row = sp->line + (size_t) b * (size_t) (1 + sp->nvalues);
  row[0] += m;
  for (int v = 0; v < sp->nvalues; v++) row[1 + v] += m * f[v];
  return 1;
}

double *demfem_spectrum_line(demfem_spectrum *sp)
{
  return sp->line;
}

int demfem_spectrum_line_size(const demfem_spectrum *sp)
{
  return sp->nbins * (1 + sp->nvalues);
}

int demfem_spectrum_nk(const demfem_spectrum *sp)
{
  return sp->nbins / 2 + 1;
}

double demfem_spectrum_wavenumber(const demfem_spectrum *sp, int j)
{
  return 2.0 * DEMFEM_SPECTRUM_PI * j / (sp->hi - sp->lo);
}

demfem_code demfem_spectrum_energy(demfem_spectrum *sp, double *E, demfem_error *err)
{
  const int n = sp->nbins, nv = sp->nvalues, nk = n / 2 + 1;
  for (int b = 0; b < n; b++) {
    const double *row = sp->line + (size_t) b * (size_t) (1 + nv);
    int finite = isfinite(row[0]);
    for (int v = 0; v < nv; v++) finite = finite && isfinite(row[1 + v]);
    const double from = sp->lo + b * (sp->hi - sp->lo) / n;
    if (!finite)
      return demfem_error_set(err, DEMFEM_ERR_ARG, "spectrum: bin %d (from s = %g) has a non-finite mass or value",
                              b, from);
    if (row[0] < 0.0)
      return demfem_error_set(err, DEMFEM_ERR_ARG, "spectrum: bin %d (from s = %g) has a negative mass %g", b, from,
                              row[0]);
  }
  for (int v = 0; v < nv; v++) {
    for (int b = 0; b < n; b++) {
      const double *row = sp->line + (size_t) b * (size_t) (1 + nv);
      sp->g[b] = row[0] > 0.0 ? row[1 + v] / sqrt(row[0]) : 0.0;
    }
    fftw_execute(sp->plan);
    for (int j = 0; j < nk; j++) {
      const double cj = (j == 0 || 2 * j == n) ? 1.0 : 2.0;
      E[(size_t) j * nv + v] = 0.5 * cj * (sp->G[j][0] * sp->G[j][0] + sp->G[j][1] * sp->G[j][1]) / n;
    }
  }
  return DEMFEM_OK;
}
