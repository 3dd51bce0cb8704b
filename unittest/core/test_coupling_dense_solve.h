/* The consistent mass solve of a test problem against the dense solve of M_eff (built from
 * eqs. 49-54 independently of the code, test_coupling_common.h): for the programs that compile
 * demfem_coupling.c with one of its solve parameters changed (test_coupling_floor.c,
 * test_coupling_pcg.c).  Checks that the solve succeeds, equals the dense solve to 1e-12 of the
 * largest entry (as the 1e-14 solves of test_coupling_mass.c do), and is bitwise
 * reproducible; prints `label` and the iterations. */
#ifndef TEST_COUPLING_DENSE_SOLVE_H
#define TEST_COUPLING_DENSE_SOLVE_H

#include "demfem_test.h"
#include "test_coupling_common.h"

static void tc_solve_vs_dense(int which, const char *label)
{
  tc_problem p;
  demfem_coupling *c = NULL;
  demfem_error err;
  masses M;
  tc_setup_case(which, &p);
  const int nd = p.ndof, nfit = p.nfit, nn = p.nn;
  CHECK(demfem_coupling_create(nn, nd, p.ntrans, p.role, &p.Cfit, &p.Cgh, &c, &err) == DEMFEM_OK);
  if (!c) return;
  masses_make(&p, 0, &M);
  CHECK(demfem_coupling_set_mass(c, DEMFEM_MASS_CONSISTENT, M.fm, M.fi, M.fw, M.gm, M.gi, M.gw, M.nm,
                                 M.ni, &err) == DEMFEM_OK);
  tc_dense_B db;
  tc_dense_B_build(&p, &db);
  const int nx = db.nx;
  size_t sq = (size_t)nfit * nd + 1, su = (size_t)nn * nd;
  double *rq = calloc(sq, 8), *ru = calloc(su, 8), *aq = calloc(sq, 8), *au = calloc(su, 8);
  double *aq2 = calloc(sq, 8), *au2 = calloc(su, 8);
  for (size_t i = 0; i < sq; ++i) rq[i] = tc_randu();
  for (size_t i = 0; i < su; ++i) ru[i] = tc_randu();
  demfem_code rc = demfem_coupling_mass_solve(c, rq, ru, aq, au, &err);
  CHECK(rc == DEMFEM_OK);
  if (rc) fprintf(stderr, "%s\n", err.message);
  CHECK(demfem_coupling_mass_solve(c, rq, ru, aq2, au2, &err) == DEMFEM_OK);
  CHECK(memcmp(aq, aq2, sq * 8) == 0 && memcmp(au, au2, su * 8) == 0);
  double worst = 0.0, big = 0.0;
  for (int k = 0; k < nd; ++k) {
    double *A = tc_dense_meff(&p, &db, &M, k < p.ntrans ? 0 : 1), *ref = calloc((size_t)nx, 8);
    for (int i = 0; i < nx; ++i) ref[i] = i < nfit ? rq[(size_t)i * nd + k] : ru[(size_t)db.fnode[i - nfit] * nd + k];
    CHECK(tc_dense_solve(nx, A, 1, ref));
    for (int i = 0; i < nx; ++i) {
      const double got = i < nfit ? aq[(size_t)i * nd + k] : au[(size_t)db.fnode[i - nfit] * nd + k];
      worst = fmax(worst, fabs(got - ref[i]));
      big = fmax(big, fabs(ref[i]));
    }
    free(A), free(ref);
  }
  printf("%s: %s: %d iterations, max |a - dense| = %.2e of %.3g\n",
         tc_case_name(which), label, (int)demfem_coupling_mass_iterations(c), worst, big);
  CHECK(worst <= 1e-12 * big);
  free(rq), free(ru), free(aq), free(au), free(aq2), free(au2);
  tc_dense_B_free(&db);
  masses_free(&M);
  demfem_coupling_destroy(c);
  tc_problem_free(&p);
}

#endif
