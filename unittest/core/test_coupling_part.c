/* libdemfem: the coupling operators on distributed nodes (demfem_coupling_part.h), on 1 to
 * 5 ranks played by threads, against demfem_coupling on the whole problem (itself tested
 * against the paper's dense B in test_coupling_fit.c): the fit (prescribed values and the
 * residual), the ghosts and the pull-back, on every rank's owned and halo rows, for a bar,
 * Q4, T3, H8 and T4 grid, nodes owned in slabs (along x or across) or scattered; one iteration on one
 * rank; both solve methods.  Also the errors. */
#include "test_ranks.h" /* (first: it selects POSIX) */

#include "demfem_coupling_part.h"
#include "demfem_held.h"
#include "demfem_test.h"
#include "test_coupling_part_common.h"

#define TOL 1e-12

static int method; /* of the solves (demfem_dsolve.h): every case runs with both */

typedef struct rank_view {
  part_view pv;
  /* inputs and outputs */
  double *q, *u, *res, *gq, *ff, *gf, *nf, *fx, *nfx;
  demfem_code rc;
  int32_t iters, nco, *cnode; /* (a copy of the coupled nodes) */
  char msg[DEMFEM_ERROR_MESSAGE_SIZE];
} rank_view;

/* the global inputs, and demfem_coupling's answers */
typedef struct global {
  const tc_problem *p;
  int *owner;
  double *q, *u, *gq, *res, *ff, *gf, *nf, *fx, *nfx;
} global;

/* rank r's view and its inputs: its rows and owned nodes (the halo's node values must come
 * from the owners) */
static void make_view(const global *G, int r, rank_view *v)
{
  const tc_problem *p = G->p;
  const int nd = p->ndof;
  memset(v, 0, sizeof(*v));
  part_view_make(p, G->owner, r, &v->pv);
  v->q = calloc((size_t)(v->pv.nfit + 1) * nd, sizeof(double));
  v->ff = calloc((size_t)(v->pv.nfit + 1) * nd, sizeof(double));
  v->fx = calloc((size_t)(v->pv.nfit + 1) * nd, sizeof(double));
  v->gq = calloc((size_t)(v->pv.nghost + 1) * nd, sizeof(double));
  v->gf = calloc((size_t)(v->pv.nghost + 1) * nd, sizeof(double));
  v->u = calloc((size_t)(v->pv.n_local + 1) * nd, sizeof(double));
  v->nf = calloc((size_t)(v->pv.n_local + 1) * nd, sizeof(double));
  v->nfx = calloc((size_t)(v->pv.n_local + 1) * nd, sizeof(double));
  v->res = calloc((size_t)nd, sizeof(double));
  for (int32_t i = 0; i < v->pv.nfit; ++i)
    for (int k = 0; k < nd; ++k) {
      v->q[i * nd + k] = G->q[v->pv.fit_row[i] * nd + k];
      v->ff[i * nd + k] = G->ff[v->pv.fit_row[i] * nd + k];
    }
  for (int32_t i = 0; i < v->pv.nghost; ++i)
    for (int k = 0; k < nd; ++k) v->gf[i * nd + k] = G->gf[v->pv.ghost_row[i] * nd + k];
  for (int32_t l = 0; l < v->pv.n_owned; ++l)
    for (int k = 0; k < nd; ++k) {
      v->u[l * nd + k] = p->role[v->pv.node[l]] == DEMFEM_NODE_FREE ? G->u[v->pv.node[l] * nd + k] : 0.0;
      v->nf[l * nd + k] = G->nf[v->pv.node[l] * nd + k];
    }
  for (int32_t l = v->pv.n_owned; l < v->pv.n_local; ++l) /* stale halo values: the fit must exchange */
    for (int k = 0; k < nd; ++k) v->u[l * nd + k] = 1e3;
}

static void setup_world(tr_world *w, const rank_view *v, int nranks)
{
  tr_world_init(w, nranks);
  for (int r = 0; r < nranks; ++r)
    tr_set_rank(w, r, v[r].pv.n_owned, v[r].pv.n_local, v[r].pv.halo_owner, v[r].pv.halo_row);
}

static void free_view(rank_view *v)
{
  void *ptrs[] = {v->q, v->u, v->res, v->gq, v->ff, v->gf, v->nf, v->fx, v->nfx, v->cnode};
  for (size_t i = 0; i < sizeof ptrs / sizeof ptrs[0]; ++i) free(ptrs[i]);
  part_view_free(&v->pv);
}

static void run_rank(tr_rank *me, void *arg)
{
  rank_view *v = (rank_view *)arg + me->rank;
  const tc_problem *p = v->pv.p;
  demfem_comm comm = tr_comm(me);
  demfem_csr_view F = {v->pv.nfit, v->pv.fptr, v->pv.fcol, v->pv.fval}, Gh = {v->pv.nghost, v->pv.gptr, v->pv.gcol, v->pv.gval};
  demfem_coupling_part *cp = NULL;
  demfem_error err;
  v->rc = demfem_coupling_part_create(v->pv.n_owned, v->pv.n_local, p->ndof, p->ntrans, method, v->pv.role, &F, &Gh, &comm, &cp, &err);
  if (!v->rc) v->rc = demfem_coupling_part_fit(cp, v->q, v->u, v->res, &err);
  if (!v->rc) v->iters = demfem_coupling_part_iterations(cp);
  if (!v->rc) v->rc = demfem_coupling_part_ghosts(cp, v->u, v->gq, &err);
  if (!v->rc) v->rc = demfem_coupling_part_pullback(cp, v->ff, v->gf, v->nf, v->fx, v->nfx, &err);
  if (!v->rc) {
    const int32_t *cn = demfem_coupling_part_coupled_nodes(cp, &v->nco);
    v->cnode = malloc(sizeof(int32_t) * (size_t)(v->nco + 1));
    memcpy(v->cnode, cn, sizeof(int32_t) * (size_t)v->nco);
  }
  if (v->rc) snprintf(v->msg, sizeof v->msg, "%s", err.message);
  demfem_coupling_part_destroy(cp);
}

static double max_abs(const double *x, size_t n)
{
  double m = 0.0;
  for (size_t i = 0; i < n; ++i) m = fmax(m, fabs(x[i]));
  return m;
}

static void check_case(int which, int pattern, int nranks)
{
  tc_problem p;
  global G;
  static tr_world world;
  rank_view v[TR_MAX_RANKS];
  demfem_coupling *c;
  demfem_error err;
  tc_setup_case(which, &p);
  const int nd = p.ndof, nn = p.nn;
  G.p = &p;
  G.owner = make_owners(&p, pattern, nranks);
  G.q = calloc((size_t)p.nfit * nd + 1, sizeof(double));
  G.ff = calloc((size_t)p.nfit * nd + 1, sizeof(double));
  G.fx = calloc((size_t)p.nfit * nd + 1, sizeof(double));
  G.gq = calloc((size_t)p.nghost * nd + 1, sizeof(double));
  G.gf = calloc((size_t)p.nghost * nd + 1, sizeof(double));
  G.u = calloc((size_t)nn * nd, sizeof(double));
  G.nf = calloc((size_t)nn * nd, sizeof(double));
  G.nfx = calloc((size_t)nn * nd, sizeof(double));
  G.res = calloc((size_t)nd, sizeof(double));
  for (int i = 0; i < p.nfit * nd; ++i) G.q[i] = tc_randu(), G.ff[i] = tc_randu();
  for (int i = 0; i < p.nghost * nd; ++i) G.gf[i] = tc_randu();
  for (int i = 0; i < nn * nd; ++i) G.u[i] = tc_randu(), G.nf[i] = tc_randu();
  /* the reference */
  CHECK(demfem_coupling_create(nn, nd, p.ntrans, p.role, &p.Cfit, &p.Cgh, &c, &err) == DEMFEM_OK);
  CHECK(demfem_coupling_fit(c, G.q, G.u, G.res, &err) == DEMFEM_OK);
  CHECK(demfem_coupling_ghosts(c, G.u, G.gq, &err) == DEMFEM_OK);
  CHECK(demfem_coupling_pullback(c, G.ff, G.gf, G.nf, G.fx, G.nfx, &err) == DEMFEM_OK);
  demfem_coupling_destroy(c);

  for (int r = 0; r < nranks; ++r) make_view(&G, r, &v[r]);
  setup_world(&world, v, nranks);
  tr_run(&world, run_rank, v);

  const double su = max_abs(G.u, (size_t)nn * nd), sg = max_abs(G.gq, (size_t)p.nghost * nd);
  const double sf = max_abs(G.fx, (size_t)p.nfit * nd), sn = max_abs(G.nfx, (size_t)nn * nd);
  double eu = 0, eg = 0, ef = 0, en = 0, er = 0, eid = 0;
  int32_t rows[2] = {0, 0};
  int written = 1;
  for (int r = 0; r < nranks; ++r) {
    CHECK(v[r].rc == DEMFEM_OK);
    if (v[r].rc) fprintf(stderr, "%s rank %d: %s\n", tc_case_name(which), r, v[r].msg);
    CHECK(v[r].iters == v[0].iters);
    if (nranks == 1 || method == DEMFEM_DSOLVE_SCHUR) CHECK(v[r].iters == 1);
    char *coupled = calloc((size_t)v[r].pv.n_local + 1, 1);
    for (int32_t j = 0; j < v[r].nco; ++j) coupled[v[r].cnode[j]] = 1;
    for (int32_t l = 0; l < v[r].pv.n_local; ++l)
      for (int k = 0; k < nd; ++k) {
        const int a = v[r].pv.node[l];
        eu = fmax(eu, fabs(v[r].u[l * nd + k] - G.u[a * nd + k]));
        if (l >= v[r].pv.n_owned) continue;
        if (coupled[l])
          en = fmax(en, fabs(v[r].nfx[l * nd + k] - G.nfx[a * nd + k]));
        else /* the caller's part: the identity */
          eid = fmax(eid, fabs(G.nf[a * nd + k] - G.nfx[a * nd + k])), written &= v[r].nfx[l * nd + k] == 0.0;
      }
    free(coupled);
    for (int32_t i = 0; i < v[r].pv.nfit; ++i)
      for (int k = 0; k < nd; ++k) ef = fmax(ef, fabs(v[r].fx[i * nd + k] - G.fx[v[r].pv.fit_row[i] * nd + k]));
    for (int32_t i = 0; i < v[r].pv.nghost; ++i)
      for (int k = 0; k < nd; ++k) eg = fmax(eg, fabs(v[r].gq[i * nd + k] - G.gq[v[r].pv.ghost_row[i] * nd + k]));
    for (int k = 0; k < nd; ++k) er = fmax(er, fabs(v[r].res[k] - G.res[k]));
    rows[0] += v[r].pv.nfit, rows[1] += v[r].pv.nghost;
  }
  CHECK(eu <= TOL * su);
  CHECK(eg <= TOL * sg);
  CHECK(ef <= TOL * sf);
  CHECK(en <= TOL * sn);
  CHECK(er <= TOL * su);
  CHECK(eid == 0.0 && written);
  CHECK(rows[0] >= p.nfit && rows[1] >= p.nghost); /* every row on some rank */
  printf("%s, %s, %d ranks: %d iterations; errors (relative) u %.1e, ghosts %.1e, fit_fx %.1e, node_fx %.1e, "
         "residual %.1e\n",
         tc_case_name(which), pattern_names[pattern], nranks, v[0].iters, eu / su, eg / sg, ef / sf,
         en / sn, er / su);
  for (int r = 0; r < nranks; ++r) free_view(&v[r]);
  void *ptrs[] = {G.owner, G.q, G.ff, G.fx, G.gq, G.gf, G.u, G.nf, G.nfx, G.res};
  for (size_t i = 0; i < sizeof ptrs / sizeof ptrs[0]; ++i) free(ptrs[i]);
  tc_problem_free(&p);
}

/* ---- the effective mass, with held DOFs ---- */

typedef struct mass_case {
  const masses *M;
  const int *held; /* [nn][ndof] */
  int option;
  const double *fr, *nr; /* right-hand sides: [nfit][ndof], [nn][ndof] */
  int bad_rank;          /* >= 0: that rank's first fit row gets the mass bad_mass (the errors) */
  double bad_mass;
} mass_case;

typedef struct mass_view {
  rank_view *v;
  const mass_case *mc;
  double *fm, *fi, *fw, *gm, *gi, *gw, *nm, *ni, *fr, *nr, *fa, *na;
  int *held;
  demfem_code rc;
  int diagonal;
  int32_t iters, coupled_held, nco;
  const int32_t *cnode;
  char msg[DEMFEM_ERROR_MESSAGE_SIZE];
} mass_view;

static void mass_rank(tr_rank *me, void *arg)
{
  mass_view *w = (mass_view *)arg + me->rank;
  rank_view *v = w->v;
  const tc_problem *p = v->pv.p;
  demfem_comm comm = tr_comm(me);
  demfem_csr_view F = {v->pv.nfit, v->pv.fptr, v->pv.fcol, v->pv.fval}, Gh = {v->pv.nghost, v->pv.gptr, v->pv.gcol, v->pv.gval};
  demfem_coupling_part *cp = NULL;
  demfem_error err;
  w->rc = demfem_coupling_part_create(v->pv.n_owned, v->pv.n_local, p->ndof, p->ntrans, method, v->pv.role, &F, &Gh, &comm, &cp, &err);
  if (!w->rc)
    if (me->rank == w->mc->bad_rank && w->v->pv.nfit > 0) w->fm[0] = w->mc->bad_mass;
  if (!w->rc)
    w->rc = demfem_coupling_part_set_mass(cp, (demfem_mass_option)w->mc->option, w->fm, w->fi, w->fw, w->gm, w->gi,
                                          w->gw, w->nm, w->ni, w->held, &err);
  if (!w->rc) w->rc = demfem_coupling_part_mass_solve(cp, w->fr, w->nr, w->fa, w->na, &err);
  if (!w->rc) {
    w->diagonal = demfem_coupling_part_mass_is_diagonal(cp);
    w->iters = demfem_coupling_part_mass_iterations(cp);
    w->coupled_held = demfem_coupling_part_num_coupled_held(cp);
    w->cnode = demfem_coupling_part_coupled_nodes(cp, &w->nco);
    /* (copied: the object is destroyed below) */
    int32_t *copy = malloc(sizeof(int32_t) * (size_t)(w->nco + 1));
    memcpy(copy, w->cnode, sizeof(int32_t) * (size_t)w->nco);
    w->cnode = copy;
  }
  if (w->rc) snprintf(w->msg, sizeof w->msg, "%s", err.message);
  demfem_coupling_part_destroy(cp);
}

static void check_mass(int which, int pattern, int nranks, int option, int step, int bad_rank, double bad_mass)
{
  tc_problem p;
  global G;
  masses M;
  static tr_world world;
  rank_view v[TR_MAX_RANKS];
  mass_view w[TR_MAX_RANKS];
  demfem_coupling *c;
  demfem_held *h = NULL;
  demfem_error err;
  tc_setup_case(which, &p);
  masses_make(&p, step, &M);
  const int nd = p.ndof, nn = p.nn;
  int *held = calloc((size_t)nn * nd, sizeof(int));
  for (int a = 0; a < nn; ++a) { /* every DOF of the free nodes at x = 2, the first one at x = 4 */
    double Y[3];
    tc_grid_coords(&p.g, a, Y);
    if (Y[0] == 2.0)
      for (int k = 0; k < nd; ++k) held[a * nd + k] = 1;
    if (Y[0] == 4.0) held[a * nd] = 1;
  }
  memset(&G, 0, sizeof G);
  G.p = &p;
  G.owner = make_owners(&p, pattern, nranks);
  double *fr = calloc((size_t)p.nfit * nd + 1, 8), *nr = calloc((size_t)nn * nd, 8);
  double *fa = calloc((size_t)p.nfit * nd + 1, 8), *na = calloc((size_t)nn * nd, 8);
  for (int i = 0; i < p.nfit * nd; ++i) fr[i] = tc_randu();
  for (int i = 0; i < nn * nd; ++i) nr[i] = tc_randu();
  /* the reference: demfem_coupling and demfem_held on the whole problem */
  CHECK(demfem_coupling_create(nn, nd, p.ntrans, p.role, &p.Cfit, &p.Cgh, &c, &err) == DEMFEM_OK);
  CHECK(demfem_coupling_set_mass(c, (demfem_mass_option)option, M.fm, M.fi, M.fw, M.gm, M.gi, M.gw, M.nm, M.ni,
                                 &err) == DEMFEM_OK);
  CHECK(demfem_held_create(c, nn, nd, held, &h, &err) == DEMFEM_OK);
  CHECK(demfem_held_mass_solve(h, fr, nr, fa, na, &err) == DEMFEM_OK);
  const int ref_diagonal = demfem_coupling_mass_is_diagonal(c), ref_coupled = demfem_held_num_coupled(h);
  demfem_held_destroy(h);
  demfem_coupling_destroy(c);

  /* the inputs the object does not get are still set for make_view */
  G.q = calloc((size_t)p.nfit * nd + 1, 8), G.ff = calloc((size_t)p.nfit * nd + 1, 8);
  G.gf = calloc((size_t)p.nghost * nd + 1, 8), G.u = calloc((size_t)nn * nd, 8), G.nf = calloc((size_t)nn * nd, 8);
  mass_case mc = {&M, held, option, fr, nr, bad_rank, bad_mass};
  for (int r = 0; r < nranks; ++r) {
    make_view(&G, r, &v[r]);
    mass_view *x = &w[r];
    memset(x, 0, sizeof *x);
    x->v = &v[r];
    x->mc = &mc;
    const int32_t nf = v[r].pv.nfit, ng = v[r].pv.nghost, nl = v[r].pv.n_local;
    x->fm = calloc((size_t)nf + 1, 8), x->fi = calloc((size_t)nf + 1, 8), x->fw = calloc((size_t)nf + 1, 8);
    x->gm = calloc((size_t)ng + 1, 8), x->gi = calloc((size_t)ng + 1, 8), x->gw = calloc((size_t)ng + 1, 8);
    x->nm = calloc((size_t)nl + 1, 8), x->ni = calloc((size_t)nl + 1, 8);
    x->fr = calloc((size_t)(nf + 1) * nd, 8), x->fa = calloc((size_t)(nf + 1) * nd, 8);
    x->nr = calloc((size_t)(nl + 1) * nd, 8), x->na = calloc((size_t)(nl + 1) * nd, 8);
    x->held = calloc((size_t)(nl + 1) * nd, sizeof(int));
    for (int32_t i = 0; i < nf; ++i) {
      const int32_t g = v[r].pv.fit_row[i];
      x->fm[i] = M.fm[g], x->fi[i] = M.fi[g], x->fw[i] = M.fw[g];
      for (int k = 0; k < nd; ++k) x->fr[i * nd + k] = fr[g * nd + k];
    }
    for (int32_t i = 0; i < ng; ++i) {
      const int32_t g = v[r].pv.ghost_row[i];
      x->gm[i] = M.gm[g], x->gi[i] = M.gi[g], x->gw[i] = M.gw[g];
    }
    for (int32_t l = 0; l < nl; ++l) {
      const int a = v[r].pv.node[l];
      for (int k = 0; k < nd; ++k) x->held[l * nd + k] = held[a * nd + k];
      if (l >= v[r].pv.n_owned) continue; /* (the halo's masses and right-hand sides are not read) */
      x->nm[l] = M.nm[a], x->ni[l] = M.ni[a];
      for (int k = 0; k < nd; ++k) x->nr[l * nd + k] = nr[a * nd + k];
    }
  }
  setup_world(&world, v, nranks);
  tr_run(&world, mass_rank, w);
  if (bad_rank >= 0) { /* a bad mass on one rank: set_mass fails on every rank, none waits */
    for (int r = 0; r < nranks; ++r) {
      CHECK(w[r].rc == (r == bad_rank ? (bad_mass < 0.0 ? DEMFEM_ERR_ARG : DEMFEM_ERR_SINGULAR) : DEMFEM_ERR_SINGULAR));
      CHECK(strstr(w[r].msg, r == bad_rank ? "fit" : "another rank") != NULL);
      printf("  bad mass %g on rank %d: rank %d: %s\n", bad_mass, bad_rank, r, w[r].msg);
    }
    goto done;
  }

  const double sf = max_abs(fa, (size_t)p.nfit * nd), sn = max_abs(na, (size_t)nn * nd);
  double ef = 0.0, en = 0.0, eid = 0.0;
  int written = 1;
  for (int r = 0; r < nranks; ++r) {
    CHECK(w[r].rc == DEMFEM_OK);
    if (w[r].rc) {
      fprintf(stderr, "%s rank %d: %s\n", tc_case_name(which), r, w[r].msg);
      continue;
    }
    CHECK(w[r].diagonal == ref_diagonal);
    CHECK(w[r].iters == w[0].iters);
    if ((nranks == 1 || method == DEMFEM_DSOLVE_SCHUR) && option == DEMFEM_MASS_CONSISTENT && !ref_diagonal)
      CHECK(w[r].iters == 1);
    for (int32_t i = 0; i < v[r].pv.nfit; ++i)
      for (int k = 0; k < nd; ++k) ef = fmax(ef, fabs(w[r].fa[i * nd + k] - fa[v[r].pv.fit_row[i] * nd + k]));
    char *coupled = calloc((size_t)v[r].pv.n_local + 1, 1);
    for (int32_t j = 0; j < w[r].nco; ++j) coupled[w[r].cnode[j]] = 1;
    for (int32_t l = 0; l < v[r].pv.n_owned; ++l) {
      const int a = v[r].pv.node[l];
      for (int k = 0; k < nd; ++k) {
        if (coupled[l]) {
          en = fmax(en, fabs(w[r].na[l * nd + k] - na[a * nd + k]));
        } else { /* the caller's part: a = r / m, 0 where held */
          const double m = k < p.ntrans ? M.nm[a] : M.ni[a];
          const double expect = held[a * nd + k] ? 0.0 : nr[a * nd + k] / m;
          eid = fmax(eid, fabs(expect - na[a * nd + k]));
          written &= w[r].na[l * nd + k] == 0.0; /* (not written) */
        }
      }
    }
    free(coupled);
  }
  CHECK(ef <= TOL * sf);
  CHECK(en <= TOL * sn);
  CHECK(eid <= 1e-15 * sn);
  CHECK(written);
  if (option == DEMFEM_MASS_CONSISTENT) CHECK(w[0].coupled_held >= ref_coupled);
  printf("%s %s %s, %s, %d ranks: %s, %d iterations, coupled held %d (reference %d); errors (relative) fit %.1e, "
         "nodes %.1e\n",
         tc_case_name(which), step ? "step" : "linear", option == DEMFEM_MASS_LUMPED ? "lumped" : "consistent",
         pattern_names[pattern], nranks, ref_diagonal ? "diagonal" : "non-diagonal", w[0].iters, w[0].coupled_held,
         ref_coupled, ef / sf, en / sn);
done:
  for (int r = 0; r < nranks; ++r) {
    mass_view *x = &w[r];
    void *ptrs[] = {x->fm, x->fi, x->fw, x->gm, x->gi, x->gw, x->nm, x->ni, x->fr, x->fa, x->nr, x->na, x->held,
                    (void *)x->cnode};
    for (size_t i = 0; i < sizeof ptrs / sizeof ptrs[0]; ++i) free(ptrs[i]);
    free_view(&v[r]);
  }
  void *ptrs[] = {G.owner, G.q, G.ff, G.gf, G.u, G.nf, fr, nr, fa, na, held};
  for (size_t i = 0; i < sizeof ptrs / sizeof ptrs[0]; ++i) free(ptrs[i]);
  masses_free(&M);
  tc_problem_free(&p);
}

static void check_errors(void)
{
  tc_problem p;
  static tr_world world;
  demfem_comm comm;
  demfem_coupling_part *cp = NULL;
  demfem_error err;
  tc_setup_case(1, &p);
  tr_world_init(&world, 1);
  comm = tr_comm(&world.ranks[0]);
  /* a prescribed node that no fit particle touches (the far corner) */
  int *role = malloc(sizeof(int) * (size_t)p.nn);
  memcpy(role, p.role, sizeof(int) * (size_t)p.nn);
  role[p.nn - 1] = DEMFEM_NODE_PRESCRIBED;
  CHECK(demfem_coupling_part_create(p.nn, p.nn, p.ndof, p.ntrans, method, role, &p.Cfit, &p.Cgh, &comm, &cp, &err) ==
        DEMFEM_ERR_SINGULAR && !cp);
  CHECK(strstr(err.message, "no fit particle touches prescribed local node") != NULL);
  printf("%s\n", err.message);
  role[p.nn - 1] = 7;
  CHECK(demfem_coupling_part_create(p.nn, p.nn, p.ndof, p.ntrans, method, role, &p.Cfit, &p.Cgh, &comm, &cp, &err) ==
        DEMFEM_ERR_ARG);
  CHECK(demfem_coupling_part_create(3, 3, p.ndof, p.ntrans, method, p.role, &p.Cfit, &p.Cgh, &comm, &cp, &err) ==
        DEMFEM_ERR_ARG); /* columns beyond n_local */
  CHECK(strstr(err.message, "outside [0, 3)") != NULL);
  free(role);
  tc_problem_free(&p);
}

int main(void)
{
  for (method = DEMFEM_DSOLVE_SCHUR; method <= DEMFEM_DSOLVE_GMRES; ++method) {
    printf("---- %s\n", method == DEMFEM_DSOLVE_SCHUR ? "interface Schur complement" : "block-Jacobi GMRES");
    for (int which = 0; which < 5; ++which)
      for (int pattern = ALONG; pattern <= SCATTERED; ++pattern)
        for (int nranks = 1; nranks <= 5; ++nranks) check_case(which, pattern, nranks);
    for (int which = 0; which < 5; ++which)
      for (int pattern = ALONG; pattern <= SCATTERED; ++pattern)
        for (int nranks = 1; nranks <= 4; nranks += (pattern == ALONG ? 3 : 1))
          for (int option = 0; option < 2; ++option)
            for (int step = 0; step < 2; ++step) check_mass(which, pattern, nranks, option, step, -1, 0.0);
    check_mass(1, SCATTERED, 2, DEMFEM_MASS_CONSISTENT, 0, 1, -1.0); /* (an argument error) */
    check_mass(1, SCATTERED, 3, DEMFEM_MASS_CONSISTENT, 0, 0, 0.0);  /* (a fit row without mass) */
    check_errors();
  }
  return demfem_test_summary("test_coupling_part");
}
