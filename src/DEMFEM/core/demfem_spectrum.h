/* libdemfem: spectral energy of a field along a line, with FFTW.
 *
 * Points (particles or nodes) with a coordinate s along the line, a mass m
 * and nvalues field values f[v] (a velocity component, a displacement, ...)
 * are binned on nbins uniform bins of width ds = (hi - lo)/nbins over
 * lo <= s < hi (points outside are skipped).  Per bin b the line holds
 *   M_b = sum m,   P_b[v] = sum m f[v]            (mass; mass times field)
 * so the bin mean is fbar_b = P_b / M_b, and a line is additive over disjoint
 * sets of points: lines binned by several MPI ranks are summed element by
 * element (a reduction of (1 + nvalues) nbins doubles), then transformed.
 *
 * The transform is that of g_b = P_b / sqrt(M_b) = sqrt(M_b) fbar_b (g_b = 0
 * in empty bins: they act as zero padding).  With G_j = sum_b g_b
 * exp(-2 pi i j b / nbins) (FFTW r2c, j = 0 .. nbins/2), the energy of
 * wavenumber k_j = 2 pi j / (hi - lo) is
 *   E_j[v] = 1/2 c_j |G_j[v]|^2 / nbins,   c_j = 1 for j = 0 and 2 j = nbins, else 2
 * (one-sided), so that by Parseval's identity
 *   sum_j E_j[v] = 1/2 sum_b M_b fbar_b[v]^2
 * exactly: for f = a velocity component, the kinetic energy of the bin-mean
 * motion.  When every occupied bin holds the same mass M, E_j = 1/2 M c_j
 * |Fbar_j|^2 / nbins, the spectrum of the bin-mean field itself; bins of
 * unequal mass modulate it (choose a bin width that is a multiple of the
 * period of the particle arrangement along the line).
 *
 * Units: s, lo, hi in length; k in 1/length; m in mass; E in mass (field
 * units)^2, i.e. energy for a velocity.  Array layouts, row-major:
 *   line[b * (1 + nvalues) + 0] = M_b, line[b * (1 + nvalues) + 1 + v] = P_b[v]
 *   E[j * nvalues + v], j = 0 .. demfem_spectrum_nk() - 1
 * The object owns the line, the FFT plan (FFTW_ESTIMATE: no timing, the same
 * plan on every rank) and its buffers; it is not safe to use one object from
 * two threads at once.
 */
#ifndef DEMFEM_SPECTRUM_H
#define DEMFEM_SPECTRUM_H

#include "demfem_error.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct demfem_spectrum demfem_spectrum;

/* nbins >= 2, lo < hi (finite), nvalues >= 1.  The line starts empty. */
demfem_code demfem_spectrum_create(int nbins, double lo, double hi, int nvalues, demfem_spectrum **sp,
                                   demfem_error *err);
void demfem_spectrum_destroy(demfem_spectrum *sp);

/* Empty the line. */
void demfem_spectrum_clear(demfem_spectrum *sp);

/* Add one point: coordinate s, mass m (>= 0), values f[nvalues].  Returns 1 if
 * the point was binned, 0 if s is outside [lo, hi) (or not finite). */
int demfem_spectrum_add(demfem_spectrum *sp, double s, double m, const double *f);

/* The line, (1 + nvalues) nbins doubles in the layout above: for the caller's
 * reduction over ranks (sum in place). */
double *demfem_spectrum_line(demfem_spectrum *sp);
int demfem_spectrum_line_size(const demfem_spectrum *sp);

/* Number of wavenumbers, nbins/2 + 1, and k_j = 2 pi j / (hi - lo). */
int demfem_spectrum_nk(const demfem_spectrum *sp);
double demfem_spectrum_wavenumber(const demfem_spectrum *sp, int j);

/* E[nk * nvalues] from the current line.  DEMFEM_ERR_ARG if a bin has a
 * negative or non-finite mass or a non-finite sum (the bin is named). */
demfem_code demfem_spectrum_energy(demfem_spectrum *sp, double *E, demfem_error *err);

#ifdef __cplusplus
}
#endif
#endif
