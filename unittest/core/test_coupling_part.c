/* libdemfem: the coupling operators on distributed nodes (demfem_coupling_part.h), on 1 to
 * 5 ranks played by threads, against demfem_coupling on the whole problem (itself tested
 * against the paper's dense B in test_coupling_fit.c): the fit (prescribed values and the
 * residual), the ghosts and the pull-back, on every rank's owned and halo rows, for a bar,
 * Q4, T3, H8 and T4 grid, nodes owned in slabs (along x or across) or scattered; one iteration on one
 * rank.  Also the errors. */
#include "test_ranks.h" /* (first: it selects POSIX) */

#include "demfem_coupling_part.h"
#include "demfem_test.h"
#include "test_coupling_common.h"

#define TOL 1e-12

/* node owners: slabs along x (the prescribed nodes, x < 1.5, on few ranks), slabs along the
 * last axis (every rank has some), scattered */
enum { ALONG, ACROSS, SCATTERED };
static const char *pattern_names[] = {"slabs along x", "slabs across", "scattered"};

typedef struct rank_view {
  const tc_problem *p;
  int32_t n_owned, n_local, *node; /* local -> global node */
  int *role, *halo_owner;
  int32_t *halo_row;
  int32_t nfit, nghost, *fit_row, *ghost_row; /* this rank's rows: their global row index */
  int32_t *fptr, *fcol, *gptr, *gcol;
  double *fval, *gval;
  /* inputs and outputs */
  double *q, *u, *res, *gq, *ff, *gf, *nf, *fx, *nfx;
  demfem_code rc;
  int32_t iters;
  char msg[DEMFEM_ERROR_MESSAGE_SIZE];
} rank_view;

/* the global inputs, and demfem_coupling's answers */
typedef struct global {
  const tc_problem *p;
  int *owner;
  double *q, *u, *gq, *res, *ff, *gf, *nf, *fx, *nfx;
} global;

static void rows_of_rank(const tc_problem *p, const int *owner, int r, int ghosts, int32_t *local_of, rank_view *v)
{
  const int32_t n = ghosts ? p->nghost : p->nfit;
  const int32_t *ptr = ghosts ? p->gh_ptr : p->fit_ptr, *col = ghosts ? p->gh_col : p->fit_col;
  const double *val = ghosts ? p->gh_val : p->fit_val;
  int32_t *rows = calloc((size_t)n + 1, sizeof(int32_t)), *rp = calloc((size_t)n + 1, sizeof(int32_t));
  int32_t *rc = calloc((size_t)ptr[n] + 1, sizeof(int32_t)), nr = 0;
  double *rv = calloc((size_t)ptr[n] + 1, sizeof(double));
  for (int32_t i = 0; i < n; ++i) {
    int held = 0;
    for (int32_t e = ptr[i]; e < ptr[i + 1]; ++e) held |= owner[col[e]] == r;
    if (!held) continue;
    rows[nr] = i;
    rp[nr + 1] = rp[nr];
    for (int32_t e = ptr[i]; e < ptr[i + 1]; ++e) {
      rc[rp[nr + 1]] = local_of[col[e]];
      rv[rp[nr + 1]++] = val[e];
    }
    ++nr;
  }
  if (ghosts)
    v->nghost = nr, v->ghost_row = rows, v->gptr = rp, v->gcol = rc, v->gval = rv;
  else
    v->nfit = nr, v->fit_row = rows, v->fptr = rp, v->fcol = rc, v->fval = rv;
}

static void make_view(const global *G, int r, rank_view *v)
{
  const tc_problem *p = G->p;
  const int nn = p->nn, nd = p->ndof;
  int32_t *local_of = malloc(sizeof(int32_t) * (size_t)nn), *own_index = malloc(sizeof(int32_t) * (size_t)nn);
  char *in = calloc((size_t)nn, 1);
  memset(v, 0, sizeof(*v));
  v->p = p;
  v->node = malloc(sizeof(int32_t) * (size_t)nn);
  for (int q = 0, k[TR_MAX_RANKS] = {0}; q < nn; ++q) own_index[q] = k[G->owner[q]]++;
  for (int a = 0; a < nn; ++a)
    if (G->owner[a] == r) local_of[a] = v->n_owned, v->node[v->n_owned++] = a, in[a] = 1;
  v->n_local = v->n_owned;
  for (int ghosts = 0; ghosts < 2; ++ghosts) { /* the halo: the other nodes of the rows held */
    const int32_t n = ghosts ? p->nghost : p->nfit, *ptr = ghosts ? p->gh_ptr : p->fit_ptr;
    const int32_t *col = ghosts ? p->gh_col : p->fit_col;
    for (int32_t i = 0; i < n; ++i) {
      int held = 0;
      for (int32_t e = ptr[i]; e < ptr[i + 1]; ++e) held |= G->owner[col[e]] == r;
      if (held)
        for (int32_t e = ptr[i]; e < ptr[i + 1]; ++e) in[col[e]] |= 2;
    }
  }
  for (int a = 0; a < nn; ++a)
    if (in[a] == 2) local_of[a] = v->n_local, v->node[v->n_local++] = a;
  v->role = malloc(sizeof(int) * (size_t)(v->n_local + 1));
  v->halo_owner = malloc(sizeof(int) * (size_t)(v->n_local + 1));
  v->halo_row = malloc(sizeof(int32_t) * (size_t)(v->n_local + 1));
  for (int32_t l = 0; l < v->n_local; ++l) {
    v->role[l] = p->role[v->node[l]];
    if (l >= v->n_owned) {
      v->halo_owner[l - v->n_owned] = G->owner[v->node[l]];
      v->halo_row[l - v->n_owned] = own_index[v->node[l]];
    }
  }
  rows_of_rank(p, G->owner, r, 0, local_of, v);
  rows_of_rank(p, G->owner, r, 1, local_of, v);
  /* inputs: this rank's rows and owned nodes (the halo's node values must come from the owners) */
  v->q = calloc((size_t)(v->nfit + 1) * nd, sizeof(double));
  v->ff = calloc((size_t)(v->nfit + 1) * nd, sizeof(double));
  v->fx = calloc((size_t)(v->nfit + 1) * nd, sizeof(double));
  v->gq = calloc((size_t)(v->nghost + 1) * nd, sizeof(double));
  v->gf = calloc((size_t)(v->nghost + 1) * nd, sizeof(double));
  v->u = calloc((size_t)(v->n_local + 1) * nd, sizeof(double));
  v->nf = calloc((size_t)(v->n_local + 1) * nd, sizeof(double));
  v->nfx = calloc((size_t)(v->n_local + 1) * nd, sizeof(double));
  v->res = calloc((size_t)nd, sizeof(double));
  for (int32_t i = 0; i < v->nfit; ++i)
    for (int k = 0; k < nd; ++k) {
      v->q[i * nd + k] = G->q[v->fit_row[i] * nd + k];
      v->ff[i * nd + k] = G->ff[v->fit_row[i] * nd + k];
    }
  for (int32_t i = 0; i < v->nghost; ++i)
    for (int k = 0; k < nd; ++k) v->gf[i * nd + k] = G->gf[v->ghost_row[i] * nd + k];
  for (int32_t l = 0; l < v->n_owned; ++l)
    for (int k = 0; k < nd; ++k) {
      v->u[l * nd + k] = p->role[v->node[l]] == DEMFEM_NODE_FREE ? G->u[v->node[l] * nd + k] : 0.0;
      v->nf[l * nd + k] = G->nf[v->node[l] * nd + k];
    }
  for (int32_t l = v->n_owned; l < v->n_local; ++l) /* stale halo values: the fit must exchange */
    for (int k = 0; k < nd; ++k) v->u[l * nd + k] = 1e3;
  free(local_of);
  free(own_index);
  free(in);
}

static void free_view(rank_view *v)
{
  void *ptrs[] = {v->node, v->role, v->halo_owner, v->halo_row, v->fit_row, v->ghost_row, v->fptr, v->fcol, v->gptr,
                  v->gcol, v->fval, v->gval, v->q, v->u, v->res, v->gq, v->ff, v->gf, v->nf, v->fx, v->nfx};
  for (size_t i = 0; i < sizeof ptrs / sizeof ptrs[0]; ++i) free(ptrs[i]);
}

static void run_rank(tr_rank *me, void *arg)
{
  rank_view *v = (rank_view *)arg + me->rank;
  const tc_problem *p = v->p;
  demfem_comm comm = tr_comm(me);
  demfem_csr_view F = {v->nfit, v->fptr, v->fcol, v->fval}, Gh = {v->nghost, v->gptr, v->gcol, v->gval};
  demfem_coupling_part *cp = NULL;
  demfem_error err;
  v->rc = demfem_coupling_part_create(v->n_owned, v->n_local, p->ndof, p->ntrans, v->role, &F, &Gh, &comm, &cp, &err);
  if (!v->rc) v->rc = demfem_coupling_part_fit(cp, v->q, v->u, v->res, &err);
  if (!v->rc) v->iters = demfem_coupling_part_iterations(cp);
  if (!v->rc) v->rc = demfem_coupling_part_ghosts(cp, v->u, v->gq, &err);
  if (!v->rc) v->rc = demfem_coupling_part_pullback(cp, v->ff, v->gf, v->nf, v->fx, v->nfx, &err);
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
  G.owner = malloc(sizeof(int) * (size_t)nn);
  for (int a = 0; a < nn; ++a) {
    double Y[3];
    tc_grid_coords(&p.g, a, Y);
    const int axis = pattern == ACROSS ? p.g.dim - 1 : 0; /* (slabs across the band: the last axis) */
    G.owner[a] = pattern == SCATTERED ? (a * 7 + 3) % nranks
                                      : (int)(Y[axis] / (p.g.n[axis] * p.g.h[axis] + 1e-9) * nranks);
  }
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
  memset(&world, 0, sizeof world);
  world.nranks = nranks;
  for (int r = 0; r < nranks; ++r) {
    world.ranks[r].n_owned = v[r].n_owned;
    world.ranks[r].n_local = v[r].n_local;
    world.ranks[r].halo_owner = v[r].halo_owner;
    world.ranks[r].halo_row = v[r].halo_row;
  }
  tr_run(&world, run_rank, v);

  const double su = max_abs(G.u, (size_t)nn * nd), sg = max_abs(G.gq, (size_t)p.nghost * nd);
  const double sf = max_abs(G.fx, (size_t)p.nfit * nd), sn = max_abs(G.nfx, (size_t)nn * nd);
  double eu = 0, eg = 0, ef = 0, en = 0, er = 0;
  int32_t rows[2] = {0, 0};
  for (int r = 0; r < nranks; ++r) {
    CHECK(v[r].rc == DEMFEM_OK);
    if (v[r].rc) fprintf(stderr, "%s rank %d: %s\n", tc_case_name(which), r, v[r].msg);
    CHECK(v[r].iters == v[0].iters);
    if (nranks == 1) CHECK(v[r].iters == 1);
    for (int32_t l = 0; l < v[r].n_local; ++l)
      for (int k = 0; k < nd; ++k) {
        const int a = v[r].node[l];
        eu = fmax(eu, fabs(v[r].u[l * nd + k] - G.u[a * nd + k]));
        if (l < v[r].n_owned) en = fmax(en, fabs(v[r].nfx[l * nd + k] - G.nfx[a * nd + k]));
      }
    for (int32_t i = 0; i < v[r].nfit; ++i)
      for (int k = 0; k < nd; ++k) ef = fmax(ef, fabs(v[r].fx[i * nd + k] - G.fx[v[r].fit_row[i] * nd + k]));
    for (int32_t i = 0; i < v[r].nghost; ++i)
      for (int k = 0; k < nd; ++k) eg = fmax(eg, fabs(v[r].gq[i * nd + k] - G.gq[v[r].ghost_row[i] * nd + k]));
    for (int k = 0; k < nd; ++k) er = fmax(er, fabs(v[r].res[k] - G.res[k]));
    rows[0] += v[r].nfit, rows[1] += v[r].nghost;
  }
  CHECK(eu <= TOL * su);
  CHECK(eg <= TOL * sg);
  CHECK(ef <= TOL * sf);
  CHECK(en <= TOL * sn);
  CHECK(er <= TOL * su);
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

static void check_errors(void)
{
  tc_problem p;
  static tr_world world;
  demfem_comm comm;
  demfem_coupling_part *cp = NULL;
  demfem_error err;
  tc_setup_case(1, &p);
  memset(&world, 0, sizeof world);
  world.nranks = 1;
  comm = tr_comm(&world.ranks[0]);
  /* a prescribed node that no fit particle touches (the far corner) */
  int *role = malloc(sizeof(int) * (size_t)p.nn);
  memcpy(role, p.role, sizeof(int) * (size_t)p.nn);
  role[p.nn - 1] = DEMFEM_NODE_PRESCRIBED;
  CHECK(demfem_coupling_part_create(p.nn, p.nn, p.ndof, p.ntrans, role, &p.Cfit, &p.Cgh, &comm, &cp, &err) ==
        DEMFEM_ERR_SINGULAR && !cp);
  CHECK(strstr(err.message, "no fit particle touches prescribed local node") != NULL);
  printf("%s\n", err.message);
  role[p.nn - 1] = 7;
  CHECK(demfem_coupling_part_create(p.nn, p.nn, p.ndof, p.ntrans, role, &p.Cfit, &p.Cgh, &comm, &cp, &err) ==
        DEMFEM_ERR_ARG);
  CHECK(demfem_coupling_part_create(3, 3, p.ndof, p.ntrans, p.role, &p.Cfit, &p.Cgh, &comm, &cp, &err) ==
        DEMFEM_ERR_ARG); /* columns beyond n_local */
  CHECK(strstr(err.message, "outside [0, 3)") != NULL);
  free(role);
  tc_problem_free(&p);
}

int main(void)
{
  for (int which = 0; which < 5; ++which)
    for (int pattern = ALONG; pattern <= SCATTERED; ++pattern)
      for (int nranks = 1; nranks <= 5; ++nranks) check_case(which, pattern, nranks);
  check_errors();
  return demfem_test_summary("test_coupling_part");
}
