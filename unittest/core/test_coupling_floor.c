/* The consistent solve's round-off floor (demfem_coupling.c, its stopping rule): the true residual of
 * M_eff a = r cannot fall below the round-off of M_eff's own application, and on a large or
 * ill-conditioned system that floor can lie above the tolerance of 1e-14.  This program
 * compiles the coupling with an unreachable tolerance (1e-30), so that every solve ends on
 * the floor, and checks, on the bar, Q4 and H8 problems of test_coupling_mass.c, that
 *   - the solve succeeds (without the floor rule it stops with "did not converge"),
 *   - its answer equals the dense solve of M_eff (built from eqs. 49-54 independently of the
 *     code) to 1e-12 of the largest entry, as the 1e-14 solves of test_coupling_mass.c do,
 *   - it stays bitwise reproducible. */
#define PCG_TOL 1e-30
#include "demfem_coupling.c"

#include "test_coupling_dense_solve.h"

int main(void)
{
  tc_solve_vs_dense(0, "solve at the round-off floor");
  tc_solve_vs_dense(1, "solve at the round-off floor");
  tc_solve_vs_dense(3, "solve at the round-off floor");
  return demfem_test_summary("test_coupling_floor");
}
