/* libdemfem (internal): the OpenMP threads of CHOLMOD.
 *
 * CHOLMOD opens OpenMP parallel regions with a fixed team size (4 in CHOLMOD 3,
 * Debian 12), whatever the caller's thread count (OMP_NUM_THREADS,
 * omp_set_num_threads), so inside an MPI rank it would start threads that
 * compete with the other ranks for the cores.  libdemfem therefore runs every
 * CHOLMOD call with one thread, unless the environment variable
 * OMP_NUM_THREADS asks for more than one thread per process; then CHOLMOD
 * chooses its own team size.  The guard sets the OpenMP max-active-levels
 * ICV to 0 (every parallel region gets one thread) around the call and
 * restores it after, so that the caller's own OpenMP regions (e.g. LAMMPS's
 * OPENMP package) are not affected.  Without OpenMP the guard does nothing.
 */
#ifndef DEMFEM_THREADS_H
#define DEMFEM_THREADS_H

#include <stdlib.h>

#ifdef _OPENMP
#include <omp.h>
#endif

typedef struct demfem_threads_guard {
  int levels; /* the max-active-levels ICV before the guard, -1: left alone */
} demfem_threads_guard;

/* 1 if OMP_NUM_THREADS asks for more than one thread (its first entry > 1) */
static inline int demfem_threads_requested(void)
{
  const char *s = getenv("OMP_NUM_THREADS");
  return s && atoi(s) > 1;
}

static inline demfem_threads_guard demfem_threads_serial_begin(void)
{
  demfem_threads_guard g = {-1};
#ifdef _OPENMP
  if (!demfem_threads_requested()) {
    g.levels = omp_get_max_active_levels();
    omp_set_max_active_levels(0);
  }
#endif
  return g;
}

static inline void demfem_threads_serial_end(demfem_threads_guard g)
{
#ifdef _OPENMP
  if (g.levels >= 0) omp_set_max_active_levels(g.levels);
#else
  (void)g;
#endif
}

#endif
