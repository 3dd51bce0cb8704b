/* The conjugate-gradient path of the consistent solve (demfem_coupling.c): the solve refines
 * with the KKT factors and hands a column to PCG (preconditioned by the same factors) only
 * when refinement stalls, which the test problems never make it do.  This program compiles
 * the coupling with no refinement pass, so that every solve with active prescribed nodes runs
 * PCG from zero, and checks on the five problems of test_coupling_mass.c that it equals the
 * dense solve of M_eff to 1e-12 of the largest entry and is bitwise reproducible. */
#define REFINE_PASSES 0
#include "demfem_coupling.c"

#include "test_coupling_dense_solve.h"

int main(void)
{
  for (int which = 0; which < 5; ++which) tc_solve_vs_dense(which, "PCG with the KKT preconditioner");
  return demfem_test_summary("test_coupling_pcg");
}
