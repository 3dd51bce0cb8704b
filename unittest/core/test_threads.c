/* libdemfem: CHOLMOD runs with one thread unless OMP_NUM_THREADS asks for more
 * (core/demfem_threads.h).  CHOLMOD 3's supernodal factorization opens OpenMP
 * regions with a team of 4 whatever the caller's thread count; a static solve
 * of a 40 x 40 Q4 block is large enough for it to do so (without the guard the
 * process has 4 threads afterwards: libgomp keeps its team).  Checked: the
 * solve succeeds and the process has no more threads than before it
 * (Linux, /proc/self/status). */
#define _POSIX_C_SOURCE 200809L /* unsetenv */

#include "demfem_fe.h"
#include "demfem_mesh.h"
#include "demfem_test.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int num_threads(void)
{
  FILE *f = fopen("/proc/self/status", "r");
  char line[256];
  int n = -1;
  if (!f) return -1;
  while (fgets(line, sizeof line, f))
    if (strncmp(line, "Threads:", 8) == 0) n = atoi(line + 8);
  fclose(f);
  return n;
}

int main(void)
{
  unsetenv("OMP_NUM_THREADS");
  const int32_t n[2] = {40, 40};
  const double lo[2] = {0, 0}, hi[2] = {1, 1};
  demfem_mesh *m = NULL;
  demfem_fe *fe = NULL;
  demfem_error err;
  demfem_material mat = {.lambda = 1, .mu = 1, .kappa = 0.5, .beta = 0.1, .rho = 1, .j = 0.1};
  CHECK(demfem_mesh_create_box(DEMFEM_Q4, n, lo, hi, NULL, &m, &err) == DEMFEM_OK);
  CHECK(demfem_fe_create(m, &mat, &fe, &err) == DEMFEM_OK);
  for (int c = 0; c < 3; ++c) CHECK(demfem_fe_fix_set(fe, "ylo", c, 0.0, &err) == DEMFEM_OK);
  CHECK(demfem_fe_fix_set(fe, "yhi", 1, 0.01, &err) == DEMFEM_OK);
  const int before = num_threads();
  double *U = malloc(sizeof(double) * 3 * (size_t)demfem_mesh_num_nodes(m));
  CHECK(demfem_fe_solve_static(fe, NULL, U, &err) == DEMFEM_OK);
  const int after = num_threads();
  printf("threads before the static solve %d, after %d\n", before, after);
  CHECK(before >= 1);
  CHECK(after == before);
  free(U);
  demfem_fe_destroy(fe);
  demfem_mesh_destroy(m);
  return demfem_test_summary("test_threads");
}
