/* Held DOFs in the coupled mass solve (demfem_held): the solution must have
 * zero held entries and M a = r at every other free DOF (the constrained
 * system M a = r - E mu, E^T a = 0), checked with demfem_coupling_mass_apply
 * (itself checked against a dense B^T M_w B in test_coupling_mass); in 2d
 * also against the dense reduced system M_ff a_f = r_f, M assembled column by
 * column.  Held DOFs next to the massive ghosts are coupled,
 * those far from them are not; the step weight and the lumped option need
 * no constrained solve at all. */
#include "demfem_held.h"
#include "demfem_test.h"
#include "test_coupling_common.h"

/* index of free DOF i (fit DOFs first, then the free nodes' DOFs) in the
 * (fit, node) array pair */
typedef struct dofmap {
  int n;
  int *is_fit; /* 1: fit array, 0: node array */
  int *at;     /* index in that array */
} dofmap;

static void dofmap_build(const tc_problem *p, dofmap *m)
{
  int nd = p->ndof, cap = (p->nfit + p->nn) * nd;
  m->n = 0;
  m->is_fit = malloc((size_t)cap * sizeof(int));
  m->at = malloc((size_t)cap * sizeof(int));
  for (int i = 0; i < p->nfit * nd; ++i) m->is_fit[m->n] = 1, m->at[m->n++] = i;
  for (int a = 0; a < p->nn; ++a)
    if (p->role[a] == DEMFEM_NODE_FREE)
      for (int k = 0; k < nd; ++k) m->is_fit[m->n] = 0, m->at[m->n++] = a * nd + k;
}

/* the lumped rotational rows are not below the diagonal of M_ss: raise the row sums
 * yq[n_fit][nd], yu[nn][nd] there */
static void lumped_floor(const tc_problem *p, const masses *M, double *yq, double *yu)
{
  const int nd = p->ndof;
  for (int k = p->ntrans; k < nd; ++k) {
    for (int i = 0; i < p->nfit; ++i) yq[i * nd + k] = fmax(yq[i * nd + k], tc_mss_diag_rot(p, M, 1, i));
    for (int a = 0; a < p->nn; ++a)
      if (p->role[a] == DEMFEM_NODE_FREE) yu[a * nd + k] = fmax(yu[a * nd + k], tc_mss_diag_rot(p, M, 0, a));
  }
}

static void test_case(int which, int step, int lumped)
{
  tc_problem p;
  masses M;
  demfem_coupling *c = NULL;
  demfem_held *h = NULL;
  demfem_error err;
  tc_setup_case(which, &p);
  const int nd = p.ndof, nn = p.nn;
  CHECK(demfem_coupling_create(nn, nd, p.ntrans, p.role, &p.Cfit, &p.Cgh, &c, &err) == DEMFEM_OK);
  masses_make(&p, step, &M);
  CHECK(demfem_coupling_set_mass(c, lumped ? DEMFEM_MASS_LUMPED : DEMFEM_MASS_CONSISTENT, M.fm, M.fi,
                                 M.fw, M.gm, M.gi, M.gw, M.nm, M.ni, &err) == DEMFEM_OK);

  /* held: every DOF of the free nodes at x = 2 (under the massive ghosts) and
     the first component of the nodes at x = 4 (no ghost, no fit in their support) */
  int *held = calloc((size_t)nn * nd, sizeof(int)), nheld = 0;
  for (int a = 0; a < nn; ++a) {
    double Y[3] = {0, 0, 0};
    tc_grid_coords(&p.g, a, Y);
    if (Y[0] == 2.0)
      for (int k = 0; k < nd; ++k) held[a * nd + k] = 1, nheld++;
    if (Y[0] == 4.0) held[a * nd] = 1, nheld++;
  }
  demfem_code rc = demfem_held_create(c, nn, nd, held, &h, &err);
  CHECK(rc == DEMFEM_OK);
  if (rc) {
    fprintf(stderr, "%s\n", err.message);
    return;
  }
  CHECK(demfem_held_num_held(h) == nheld);

  /* the constrained solution is characterised by E^T a = 0 and (M a - r)_i = 0 at every
     free DOF i that is not held (M a = r - E mu): checked with one mass_apply.  M is what
     mass_solve inverts: M_eff (consistent), its row sums (lumped; M_eff x 1 gives them) */
  dofmap m;
  dofmap_build(&p, &m);
  const int n = m.n;
  size_t sq = (size_t)p.nfit * nd + 1, su = (size_t)nn * nd;
  double *rq = calloc(sq, 8), *ru = calloc(su, 8), *aq = calloc(sq, 8), *au = calloc(su, 8);
  double *yq = calloc(sq, 8), *yu = calloc(su, 8), *oq = calloc(sq, 8), *ou = calloc(su, 8);
  for (size_t i = 0; i < sq; ++i) rq[i] = tc_randu();
  for (size_t i = 0; i < su; ++i) ru[i] = tc_randu();
  CHECK(demfem_held_mass_solve(h, rq, ru, aq, au, &err) == DEMFEM_OK);
  if (lumped) {
    for (size_t i = 0; i < sq; ++i) oq[i] = 1.0;
    for (size_t i = 0; i < su; ++i) ou[i] = 1.0;
    CHECK(demfem_coupling_mass_apply(c, oq, ou, yq, yu, &err) == DEMFEM_OK); /* row sums */
    lumped_floor(&p, &M, yq, yu);
    for (size_t i = 0; i < sq; ++i) yq[i] *= aq[i];
    for (size_t i = 0; i < su; ++i) yu[i] *= au[i];
  } else {
    CHECK(demfem_coupling_mass_apply(c, aq, au, yq, yu, &err) == DEMFEM_OK);
  }
  double eres = 0.0, rmax = 0.0, heldmax = 0.0;
  for (int i = 0; i < n; ++i) {
    const double *y = m.is_fit[i] ? yq : yu, *r = m.is_fit[i] ? rq : ru;
    if (!m.is_fit[i] && held[m.at[i]]) continue;
    eres = fmax(eres, fabs(y[m.at[i]] - r[m.at[i]]));
    rmax = fmax(rmax, fabs(r[m.at[i]]));
  }
  for (size_t k = 0; k < su; ++k)
    if (held[k]) heldmax = fmax(heldmax, fabs(au[k]));

  /* and, where it is small enough to form, against the dense reduced system
     M_ff a_f = r_f (held rows and columns removed), M assembled column by column */
  double e = -1.0, amax = 0.0;
  int *keep = malloc((size_t)n * sizeof(int)), nk = 0;
  for (int i = 0; i < n; ++i)
    if (m.is_fit[i] || !held[m.at[i]]) keep[nk++] = i;
  if (n <= 600) {
    double *A = calloc((size_t)n * n, 8), *Ak = malloc((size_t)nk * nk * 8), *ref = malloc((size_t)nk * 8);
    for (int j = 0; j < n; ++j) {
      memset(oq, 0, sq * 8), memset(ou, 0, su * 8);
      (m.is_fit[j] ? oq : ou)[m.at[j]] = 1.0;
      CHECK(demfem_coupling_mass_apply(c, oq, ou, yq, yu, &err) == DEMFEM_OK);
      for (int i = 0; i < n; ++i) A[(size_t)i * n + j] = (m.is_fit[i] ? yq : yu)[m.at[i]];
    }
    if (lumped)
      for (int i = 0; i < n; ++i) {
        double rs = 0.0;
        for (int j = 0; j < n; ++j) rs += A[(size_t)i * n + j], A[(size_t)i * n + j] = 0.0;
        if (m.at[i] % nd >= p.ntrans) rs = fmax(rs, tc_mss_diag_rot(&p, &M, m.is_fit[i], m.at[i] / nd));
        A[(size_t)i * n + i] = rs;
      }
    for (int i = 0; i < nk; ++i) {
      for (int j = 0; j < nk; ++j) Ak[(size_t)i * nk + j] = A[(size_t)keep[i] * n + keep[j]];
      ref[i] = (m.is_fit[keep[i]] ? rq : ru)[m.at[keep[i]]];
    }
    CHECK(tc_dense_solve(nk, Ak, 1, ref));
    e = 0.0;
    for (int i = 0; i < nk; ++i) {
      double a = (m.is_fit[keep[i]] ? aq : au)[m.at[keep[i]]];
      e = fmax(e, fabs(a - ref[i]));
      amax = fmax(amax, fabs(ref[i]));
    }
    CHECK(e < 1e-12 * amax);
    free(A), free(Ak), free(ref);
  }
  /* plain zeroing, for comparison: its residual is wrong wherever a held DOF is coupled */
  double *zq = calloc(sq, 8), *zu = calloc(su, 8), ez = 0.0;
  CHECK(demfem_coupling_mass_solve(c, rq, ru, zq, zu, &err) == DEMFEM_OK);
  for (size_t k = 0; k < su; ++k)
    if (held[k]) zu[k] = 0.0;
  for (int i = 0; i < nk; ++i) {
    const int j = keep[i];
    ez = fmax(ez, fabs((m.is_fit[j] ? zq : zu)[m.at[j]] - (m.is_fit[j] ? aq : au)[m.at[j]]));
  }
  const int nc = demfem_held_num_coupled(h);
  printf("%s %s %s: %d held DOFs, %d coupled; |(M a - r)_free| = %.2e (|r| %.2f), held entries "
         "%.1e; vs dense reduced solve %s%.2e; zeroing instead would be off by %.2e\n",
         tc_case_name(which), step ? "step" : "linear", lumped ? "lumped" : "consistent", nheld, nc,
         eres, rmax, heldmax, e < 0 ? "(not formed, n > 600) " : "", e < 0 ? 0.0 : e, ez);
  CHECK(eres < 1e-12 * rmax);
  CHECK(heldmax == 0.0);
  if (step || lumped) {
    CHECK(nc == 0); /* the solve is diagonal: zeroing is exact */
    CHECK(ez < 1e-12 * rmax);
  } else {
    /* the nodes at x = 2 are coupled through the ghosts, those at x = 4 are not */
    int ncx2 = 0;
    for (int a = 0; a < nn; ++a) {
      double Y[3] = {0, 0, 0};
      tc_grid_coords(&p.g, a, Y);
      if (Y[0] == 2.0) ncx2 += nd;
    }
    CHECK(nc == ncx2);
    CHECK(ez > 1e-3 * rmax);
  }
  /* outputs may alias inputs */
  memcpy(oq, rq, sq * 8), memcpy(ou, ru, su * 8);
  CHECK(demfem_held_mass_solve(h, oq, ou, oq, ou, &err) == DEMFEM_OK);
  CHECK(memcmp(oq, aq, (sq - 1) * 8) == 0 && memcmp(ou, au, su * 8) == 0); /* sq: one pad */

  free(zq), free(zu), free(rq), free(ru), free(aq), free(au), free(yq), free(yu), free(oq), free(ou);
  free(keep), free(m.is_fit), free(m.at), free(held);
  demfem_held_destroy(h);
  masses_free(&M);
  demfem_coupling_destroy(c);
  tc_problem_free(&p);
}

/* a held DOF on a prescribed node has no effective mass of its own */
static void test_errors(void)
{
  tc_problem p;
  masses M;
  demfem_coupling *c = NULL;
  demfem_held *h = NULL;
  demfem_error err;
  tc_setup_case(1, &p);
  const int nd = p.ndof, nn = p.nn;
  CHECK(demfem_coupling_create(nn, nd, p.ntrans, p.role, &p.Cfit, &p.Cgh, &c, &err) == DEMFEM_OK);
  int *held = calloc((size_t)nn * nd, sizeof(int));
  CHECK(demfem_held_create(c, nn, nd, held, &h, &err) == DEMFEM_ERR_ARG); /* no mass yet */
  CHECK(h == NULL);
  masses_make(&p, 0, &M);
  CHECK(demfem_coupling_set_mass(c, DEMFEM_MASS_CONSISTENT, M.fm, M.fi, M.fw, M.gm, M.gi, M.gw,
                                 M.nm, M.ni, &err) == DEMFEM_OK);
  int a0 = -1;
  for (int a = 0; a < nn && a0 < 0; ++a)
    if (p.role[a] == DEMFEM_NODE_PRESCRIBED) a0 = a;
  held[a0 * nd + 1] = 1;
  CHECK(demfem_held_create(c, nn, nd, held, &h, &err) == DEMFEM_ERR_SINGULAR);
  printf("held prescribed node %d: %s\n", a0, err.message);
  CHECK(strstr(err.message, "prescribed") != NULL);
  CHECK(h == NULL);
  free(held);
  masses_free(&M);
  demfem_coupling_destroy(c);
  tc_problem_free(&p);
}

int main(void)
{
  const int cases[] = {1, 2, 3, 4};
  for (int i = 0; i < 4; ++i)
    for (int step = 0; step < 2; ++step)
      for (int lumped = 0; lumped < 2; ++lumped) test_case(cases[i], step, lumped);
  test_errors();
  return demfem_test_summary("test_coupling_held");
}
