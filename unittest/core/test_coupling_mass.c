/* Effective mass of demfem_coupling against a dense reference
 * M_eff = B^T M_w B built here from eqs. 49-54: the exact operator, the
 * consistent solve (PCG), the lumped row sums, the diagonal step case,
 * and zero-mass errors. */
#include "demfem_test.h"
#include "test_coupling_common.h"

static double get_x(const tc_problem *p, const tc_dense_B *db, const double *fit, const double *node, int i, int k)
{
  return i < p->nfit ? fit[(size_t)i * p->ndof + k] : node[(size_t)db->fnode[i - p->nfit] * p->ndof + k];
}

/* the lumped reference: the row sum, and for the rotations not below the diagonal of M_ss */
static double lumped_ref(const tc_problem *p, const tc_dense_B *db, const masses *M, const double *A, int i, int k)
{
  double rs = 0.0;
  for (int j = 0; j < db->nx; ++j) rs += A[(size_t)i * db->nx + j];
  return k < p->ntrans ? rs : fmax(rs, (i < p->nfit ? tc_mss_diag_rot(p, M, 1, i) : tc_mss_diag_rot(p, M, 0, db->fnode[i - p->nfit])));
}

static void test_case(int which, int step, int zero_x2)
{
  tc_problem p;
  demfem_coupling *c = NULL;
  demfem_error err;
  masses M;
  tc_setup_case(which, &p);
  const int nd = p.ndof, nfit = p.nfit, nn = p.nn;
  CHECK(demfem_coupling_create(nn, nd, p.ntrans, p.role, &p.Cfit, &p.Cgh, &c, &err) == DEMFEM_OK);
  if (!c) return;
  masses_make(&p, step, &M);
  if (zero_x2) /* free nodes at x = 2 without mass of their own: their inertia comes from the ghosts */
    for (int a = 0; a < nn; ++a) {
      double Y[3] = {0, 0, 0};
      tc_grid_coords(&p.g, a, Y);
      if (Y[0] == 2.0) M.nm[a] = M.ni[a] = 0.0;
    }
  tc_dense_B db;
  tc_dense_B_build(&p, &db);
  const int nx = db.nx;
  double *Me[2] = {tc_dense_meff(&p, &db, &M, 0), nd > p.ntrans ? tc_dense_meff(&p, &db, &M, 1) : NULL};
  size_t sq = (size_t)nfit * nd + 1, su = (size_t)nn * nd;
  double *rq = calloc(sq, 8), *ru = calloc(su, 8), *aq = calloc(sq, 8), *au = calloc(su, 8);
  for (size_t i = 0; i < sq; ++i) rq[i] = tc_randu();
  for (size_t i = 0; i < su; ++i) ru[i] = tc_randu();

  for (int opt = 0; opt < 2; ++opt) {
    demfem_code rc = demfem_coupling_set_mass(c, opt ? DEMFEM_MASS_LUMPED : DEMFEM_MASS_CONSISTENT, M.fm, M.fi, M.fw,
                                              M.gm, M.gi, M.gw, M.nm, M.ni, &err);
    CHECK(rc == DEMFEM_OK);
    if (rc != DEMFEM_OK) {
      fprintf(stderr, "%s\n", err.message);
      continue;
    }
    CHECK(demfem_coupling_mass_is_diagonal(c) == step);
    /* exact operator */
    CHECK(demfem_coupling_mass_apply(c, rq, ru, aq, au, &err) == DEMFEM_OK);
    double eop = 0.0, mop = 0.0, esol = 0.0, msol = 0.0, eres = 0.0, offd = 0.0, diag = 0.0;
    for (int k = 0; k < nd; ++k) {
      const double *A = Me[k < p.ntrans ? 0 : 1];
      for (int i = 0; i < nx; ++i) {
        double v = 0.0;
        for (int j = 0; j < nx; ++j) v += A[(size_t)i * nx + j] * get_x(&p, &db, rq, ru, j, k);
        eop = fmax(eop, fabs(v - get_x(&p, &db, aq, au, i, k)));
        mop = fmax(mop, fabs(v));
      }
    }
    for (int cl = 0; cl < (Me[1] ? 2 : 1); ++cl)
      for (int i = 0; i < nx; ++i)
        for (int j = 0; j < nx; ++j) {
          if (i == j)
            diag = fmax(diag, Me[cl][(size_t)i * nx + j]);
          else
            offd = fmax(offd, fabs(Me[cl][(size_t)i * nx + j]));
        }
    /* solve */
    CHECK(demfem_coupling_mass_solve(c, rq, ru, aq, au, &err) == DEMFEM_OK);
    const int iters = demfem_coupling_mass_iterations(c);
    if (opt == 0) { /* the consistent solve is bitwise reproducible (fix demfem runs it on every rank) */
      double *aq2 = calloc(sq, 8), *au2 = calloc(su, 8);
      CHECK(demfem_coupling_mass_solve(c, rq, ru, aq2, au2, &err) == DEMFEM_OK);
      CHECK(memcmp(aq, aq2, sq * 8) == 0 && memcmp(au, au2, su * 8) == 0);
      CHECK(step ? iters == 0 : iters >= 1 && iters < 100); /* step: M_eff diagonal, a division */
      free(aq2), free(au2);
    } else {
      CHECK(iters == 0);
    }
    for (int k = 0; k < nd; ++k) {
      const double *A = Me[k < p.ntrans ? 0 : 1];
      double *ref = calloc((size_t)nx, 8);
      for (int i = 0; i < nx; ++i) {
        if (opt == 0) {
          ref[i] = get_x(&p, &db, rq, ru, i, k);
        } else {
          ref[i] = get_x(&p, &db, rq, ru, i, k) / lumped_ref(&p, &db, &M, A, i, k);
        }
      }
      if (opt == 0) CHECK(tc_dense_solve(nx, A, 1, ref));
      for (int i = 0; i < nx; ++i) {
        esol = fmax(esol, fabs(ref[i] - get_x(&p, &db, aq, au, i, k)));
        msol = fmax(msol, fabs(ref[i]));
      }
      if (opt == 0)
        for (int i = 0; i < nx; ++i) {
          double v = -get_x(&p, &db, rq, ru, i, k);
          for (int j = 0; j < nx; ++j) v += A[(size_t)i * nx + j] * get_x(&p, &db, aq, au, j, k);
          eres = fmax(eres, fabs(v));
        }
      free(ref);
    }
    for (int a = 0; a < nn; ++a)
      if (p.role[a] == DEMFEM_NODE_PRESCRIBED)
        for (int k = 0; k < nd; ++k) CHECK(au[(size_t)a * nd + k] == 0.0);
    printf("%s%s %s %s: nx = %d, active prescribed = %d, max offdiag/diag of M_eff = %.2e; |M x - dense| = %.2e "
           "(|M x| %.2f); |a - dense solve| = %.2e (|a| %.2f)",
           tc_case_name(which), zero_x2 ? " (massless free nodes at x = 2)" : "", step ? "step" : "linear", opt ? "lumped" : "consistent", nx,
           demfem_coupling_num_active_prescribed(c), offd / diag, eop, mop, esol, msol);
    if (opt == 0) printf("; |M_eff a - r| = %.2e, iterations %d", eres, iters);
    printf("\n");
    CHECK(eop < 1e-13 * mop);
    CHECK(esol < 1e-12 * msol);
    if (opt == 0) CHECK(eres < 1e-13);
    if (step) CHECK(offd == 0.0);
    else CHECK(offd > 1e-3 * diag);
  }
  free(rq), free(ru), free(aq), free(au);
  free(Me[0]), free(Me[1]);

  /* zero-mass DOFs */
  if (which == 1 && !zero_x2) {
    double keep = M.fm[0];
    M.fm[0] = 0.0;
    demfem_code rc = demfem_coupling_set_mass(c, DEMFEM_MASS_CONSISTENT, M.fm, M.fi, M.fw, M.gm, M.gi, M.gw, M.nm,
                                              M.ni, &err);
    printf("zero mass, fit particle 0 (%s): %s\n", step ? "step" : "linear", err.message);
    CHECK(rc == DEMFEM_ERR_SINGULAR);
    CHECK(strstr(err.message, "fit particle 0") != NULL);
    CHECK(demfem_coupling_mass_is_diagonal(c) == -1);
    M.fm[0] = keep;
    /* the free nodes at x = 4 have no particle and no ghost in their support */
    int a4 = -1;
    for (int a = 0; a < nn; ++a) {
      double Y[3];
      tc_grid_coords(&p.g, a, Y);
      if (Y[0] == 4.0 && a4 < 0) a4 = a;
    }
    M.nm[a4] = 0.0;
    for (int opt = 0; opt < 2; ++opt) {
      char expect[64];
      rc = demfem_coupling_set_mass(c, opt ? DEMFEM_MASS_LUMPED : DEMFEM_MASS_CONSISTENT, M.fm, M.fi, M.fw, M.gm,
                                    M.gi, M.gw, M.nm, M.ni, &err);
      printf("zero mass, node %d (%s, %s): %s\n", a4, step ? "step" : "linear", opt ? "lumped" : "consistent",
             err.message);
      CHECK(rc == DEMFEM_ERR_SINGULAR);
      snprintf(expect, sizeof expect, "free node %d ", a4);
      CHECK(strstr(err.message, expect) != NULL);
    }
    M.fm[0] = -1.0;
    CHECK(demfem_coupling_set_mass(c, DEMFEM_MASS_LUMPED, M.fm, M.fi, M.fw, M.gm, M.gi, M.gw, M.nm, M.ni, &err) ==
          DEMFEM_ERR_ARG);
  }
  masses_free(&M);
  tc_dense_B_free(&db);
  demfem_coupling_destroy(c);
  tc_problem_free(&p);
}

/* mass lumped where a rotational row sum is negative (heavy prescribed nodes under light fit
 * particles, as on a granular bed): accepted, each rotational row max(row sum, M_ss diagonal);
 * the translations keep their row sums, so a uniform translational acceleration is exact, and
 * the same masses on the translations are refused */
static void test_lumped_negative_row(int which)
{
  tc_problem p;
  demfem_coupling *c = NULL;
  demfem_error err;
  masses M;
  tc_setup_case(which, &p);
  const int nd = p.ndof, nfit = p.nfit, nn = p.nn;
  CHECK(nd > p.ntrans);
  CHECK(demfem_coupling_create(nn, nd, p.ntrans, p.role, &p.Cfit, &p.Cgh, &c, &err) == DEMFEM_OK);
  if (!c) return;
  masses_make(&p, 0, &M);
  for (int a = 0; a < nn; ++a) M.ni[a] *= 200.0;
  tc_dense_B db;
  tc_dense_B_build(&p, &db);
  const int nx = db.nx;
  double *Mt = tc_dense_meff(&p, &db, &M, 0), *Mr = tc_dense_meff(&p, &db, &M, 1);
  double minrow = 1e300, raised = 0.0;
  int nraised = 0;
  for (int i = 0; i < nx; ++i) {
    double rs = 0.0;
    for (int j = 0; j < nx; ++j) rs += Mr[(size_t)i * nx + j];
    minrow = fmin(minrow, rs);
    double floor = i < nfit ? tc_mss_diag_rot(&p, &M, 1, i) : tc_mss_diag_rot(&p, &M, 0, db.fnode[i - nfit]);
    if (rs < floor) nraised++, raised += floor - rs;
  }
  CHECK(minrow < 0.0); /* the case the rule is for */
  CHECK(demfem_coupling_set_mass(c, DEMFEM_MASS_LUMPED, M.fm, M.fi, M.fw, M.gm, M.gi, M.gw, M.nm, M.ni, &err) ==
        DEMFEM_OK);
  /* r = M_eff (a0 1) for the translations, random for the rotations */
  size_t sq = (size_t)nfit * nd + 1, su = (size_t)nn * nd;
  double *rq = calloc(sq, 8), *ru = calloc(su, 8), *aq = calloc(sq, 8), *au = calloc(su, 8);
  const double a0[3] = {0.7, -1.3, 0.4};
  for (int i = 0; i < nx; ++i) {
    double rs = 0.0;
    for (int j = 0; j < nx; ++j) rs += Mt[(size_t)i * nx + j];
    for (int k = 0; k < nd; ++k) {
      double v = k < p.ntrans ? rs * a0[k] : tc_randu();
      if (i < nfit) rq[(size_t)i * nd + k] = v;
      else ru[(size_t)db.fnode[i - nfit] * nd + k] = v;
    }
  }
  CHECK(demfem_coupling_mass_solve(c, rq, ru, aq, au, &err) == DEMFEM_OK);
  double eu = 0.0, er = 0.0, mr = 0.0;
  for (int i = 0; i < nx; ++i)
    for (int k = 0; k < nd; ++k) {
      double a = get_x(&p, &db, aq, au, i, k);
      if (k < p.ntrans) {
        eu = fmax(eu, fabs(a - a0[k]));
      } else {
        double ref = get_x(&p, &db, rq, ru, i, k) / lumped_ref(&p, &db, &M, Mr, i, k);
        er = fmax(er, fabs(a - ref));
        mr = fmax(mr, fabs(ref));
      }
    }
  printf("%s lumped, node inertia x 200: min rotational row sum %.3g, %d of %d rotational rows raised to the M_ss "
         "diagonal (by %.3g in all); |a - a0| for a uniform translational acceleration = %.2e; |a - ref| of the "
         "rotations = %.2e (|ref| %.2f)\n",
         tc_case_name(which), minrow, nraised, nx, raised, eu, er, mr);
  CHECK(nraised > 0);
  CHECK(eu < 1e-13);
  CHECK(er < 1e-13 * mr);
  /* the translations are not floored: the same matrix there is refused */
  demfem_code rc =
      demfem_coupling_set_mass(c, DEMFEM_MASS_LUMPED, M.fi, M.fi, M.fw, M.gi, M.gi, M.gw, M.ni, M.ni, &err);
  printf("the same inertias as masses: %s\n", err.message);
  CHECK(rc == DEMFEM_ERR_SINGULAR);
  CHECK(strstr(err.message, "row sum (effective mass)") != NULL);
  free(rq), free(ru), free(aq), free(au), free(Mt), free(Mr);
  masses_free(&M);
  tc_dense_B_free(&db);
  demfem_coupling_destroy(c);
  tc_problem_free(&p);
}

int main(void)
{
  for (int step = 0; step < 2; ++step) {
    test_case(0, step, 0);
    test_case(1, step, 0);
    test_case(2, step, 0);
    test_case(4, step, 0);
  }
  test_case(1, 0, 1);
  test_lumped_negative_row(1);
  test_lumped_negative_row(4);
  return demfem_test_summary("test_coupling_mass");
}
