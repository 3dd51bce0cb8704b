/* libdemfem: the distributed sparse solve (demfem_dsolve.h) on 1 to 5 ranks played by
 * threads, against a dense LU solve of the whole matrix: a symmetric positive definite
 * grid operator, a symmetric indefinite saddle-point system (two unknowns per row) and an
 * unsymmetric convection-diffusion operator, and uncoupled 2 x 2 blocks (no rank's rows reach
 * its halo: one block solve); owners in slabs and scattered; both methods (the interface
 * Schur complement and block-Jacobi GMRES).  The solution
 * on every rank's owned and halo rows, several right-hand sides at once (one zero, one of
 * size 1e-300), one iteration on one rank (Schur: always); the errors. */
#include "test_ranks.h" /* (first: it selects POSIX) */

#include "demfem_dsolve.h"
#include "demfem_test.h"
#include "test_coupling_common.h"

static int method; /* DEMFEM_DSOLVE_SCHUR or DEMFEM_DSOLVE_GMRES: every case runs with both */

#define NX 11
#define NY 8
#define NN (NX * NY)
#define NCOL 3

enum { SPD, SADDLE, UNSYMMETRIC, BLOCKS }; /* BLOCKS: a saddle point per node, no coupling between nodes */

typedef struct problem {
  int width, n; /* unknowns per node, unknowns */
  double *A;    /* dense [n][n] */
  double *b;    /* [n][NCOL] */
  double *x;    /* the dense solution [n][NCOL] */
} problem;

static int node_of(int i, int j) { return j * NX + i; }

static void add(problem *p, int r, int c, double v) { p->A[(size_t)r * p->n + c] += v; }

static void make_problem(int kind, problem *p)
{
  p->width = kind == SADDLE || kind == BLOCKS ? 2 : 1;
  p->n = NN * p->width;
  p->A = calloc((size_t)p->n * p->n, sizeof(double));
  p->b = calloc((size_t)p->n * NCOL, sizeof(double));
  p->x = calloc((size_t)p->n * NCOL, sizeof(double));
  for (int j = 0; j < NY; ++j)
    for (int i = 0; i < NX; ++i) {
      const int a = node_of(i, j), w = p->width;
      const int nb[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
      add(p, a * w, a * w, 4.1 + 0.3 * tc_rand());
      if (kind == BLOCKS) {
        add(p, a * 2 + 1, a * 2, 1.0 + tc_rand());
        add(p, a * 2, a * 2 + 1, p->A[(size_t)(a * 2 + 1) * p->n + a * 2]);
        continue;
      }
      for (int k = 0; k < 4; ++k) {
        if (nb[k][0] < 0 || nb[k][0] >= NX || nb[k][1] < 0 || nb[k][1] >= NY) continue;
        const int c = node_of(nb[k][0], nb[k][1]);
        if (kind == UNSYMMETRIC)
          add(p, a, c, k == 0 ? -1.8 : -0.4); /* upwind convection along +x */
        else if (c > a) {
          const double v = -1.0 + 0.1 * tc_randu();
          add(p, a * w, c * w, v);
          add(p, c * w, a * w, v);
        }
      }
      if (kind == SADDLE) { /* [K B^T; B 0], B = I + 0.2 (right neighbour) */
        add(p, a * 2 + 1, a * 2, 1.0);
        add(p, a * 2, a * 2 + 1, 1.0);
        if (i + 1 < NX) {
          const int c = node_of(i + 1, j);
          add(p, a * 2 + 1, c * 2, 0.2);
          add(p, c * 2, a * 2 + 1, 0.2);
        }
      }
    }
  for (int u = 0; u < p->n; ++u) {
    p->b[u * NCOL + 0] = tc_randu();
    p->b[u * NCOL + 1] = 0.0;
    p->b[u * NCOL + 2] = 1e-300 * tc_randu();
  }
  {
    double *bb = malloc(sizeof(double) * (size_t)p->n * NCOL);
    for (int u = 0; u < p->n * NCOL; ++u) bb[u] = p->b[u];
    for (int u = 0; u < p->n; ++u) bb[u * NCOL + 2] *= 1e300; /* (the dense solve in range) */
    tc_dense_solve(p->n, p->A, NCOL, bb);
    for (int u = 0; u < p->n; ++u) {
      p->x[u * NCOL + 0] = bb[u * NCOL + 0];
      p->x[u * NCOL + 1] = bb[u * NCOL + 1];
      p->x[u * NCOL + 2] = bb[u * NCOL + 2] * 1e-300;
    }
    free(bb);
  }
}

static void free_problem(problem *p)
{
  free(p->A);
  free(p->b);
  free(p->x);
}

/* one rank's view: owned nodes, then halo nodes, each in increasing node number */
typedef struct view {
  const problem *p;
  int nranks, owner[NN];
  int32_t n_owned, n_local, node[NN], local_of[TR_MAX_RANKS][NN];
  int halo_owner[NN];
  int32_t halo_row[NN];
  int32_t *ptr, *col;
  double *val, *b, *x;
  demfem_code create_rc, solve_rc;
  int32_t iters;
  char msg[DEMFEM_ERROR_MESSAGE_SIZE];
} view;

static void make_view(const problem *p, const int *owner, int nranks, int r, view *v)
{
  const int w = p->width;
  char in[NN] = {0};
  memset(v, 0, sizeof(*v));
  v->p = p;
  v->nranks = nranks;
  memcpy(v->owner, owner, sizeof(v->owner));
  for (int q = 0; q < nranks; ++q) { /* every rank's owned numbering (for the halo rows) */
    int32_t k = 0;
    for (int a = 0; a < NN; ++a) v->local_of[q][a] = owner[a] == q ? k++ : -1;
  }
  for (int a = 0; a < NN; ++a)
    if (owner[a] == r) v->node[v->n_owned++] = a, in[a] = 1;
  v->n_local = v->n_owned;
  for (int a = 0; a < NN; ++a) { /* halo: the nodes the owned rows reference */
    if (in[a]) continue;
    int used = 0;
    for (int32_t l = 0; l < v->n_owned && !used; ++l)
      for (int ku = 0; ku < w; ++ku)
        for (int kc = 0; kc < w; ++kc)
          if (p->A[(size_t)(v->node[l] * w + ku) * p->n + a * w + kc] != 0.0) used = 1;
    if (!used) continue;
    v->halo_owner[v->n_local - v->n_owned] = owner[a];
    v->halo_row[v->n_local - v->n_owned] = v->local_of[owner[a]][a];
    v->node[v->n_local++] = a;
  }
  v->ptr = calloc((size_t)v->n_owned * w + 1, sizeof(int32_t));
  v->col = calloc((size_t)v->n_owned * w * v->n_local * w + 1, sizeof(int32_t));
  v->val = calloc((size_t)v->n_owned * w * v->n_local * w + 1, sizeof(double));
  v->b = calloc((size_t)v->n_owned * w * NCOL + 1, sizeof(double));
  v->x = calloc((size_t)v->n_local * w * NCOL + 1, sizeof(double));
  int32_t nz = 0;
  for (int32_t l = 0; l < v->n_owned; ++l)
    for (int ku = 0; ku < w; ++ku) {
      const int gu = v->node[l] * w + ku;
      for (int32_t m = v->n_local - 1; m >= 0; --m) /* (columns in any order) */
        for (int kc = 0; kc < w; ++kc) {
          const double a = p->A[(size_t)gu * p->n + v->node[m] * w + kc];
          if (a == 0.0) continue;
          v->col[nz] = m * w + kc, v->val[nz++] = a;
        }
      v->ptr[l * w + ku + 1] = nz;
      for (int k = 0; k < NCOL; ++k) v->b[(size_t)(l * w + ku) * NCOL + k] = p->b[gu * NCOL + k];
    }
}

static void free_view(view *v)
{
  free(v->ptr);
  free(v->col);
  free(v->val);
  free(v->b);
  free(v->x);
}

static void solve_rank(tr_rank *me, void *arg)
{
  view *v = (view *)arg + me->rank;
  demfem_comm comm = tr_comm(me);
  demfem_dsolve *s = NULL;
  demfem_error err;
  v->create_rc = demfem_dsolve_create(v->n_owned, v->n_local, v->p->width, method, v->ptr, v->col, v->val, &comm, &s, &err);
  if (v->create_rc) {
    snprintf(v->msg, sizeof v->msg, "%s", err.message);
    return;
  }
  v->solve_rc = demfem_dsolve_solve(s, NCOL, v->b, v->x, &err);
  if (v->solve_rc) snprintf(v->msg, sizeof v->msg, "%s", err.message);
  v->iters = demfem_dsolve_iterations(s);
  demfem_dsolve_destroy(s);
}

static void setup_world(tr_world *w, view *v, int nranks)
{
  tr_world_init(w, nranks);
  for (int r = 0; r < nranks; ++r) tr_set_rank(w, r, v[r].n_owned, v[r].n_local, v[r].halo_owner, v[r].halo_row);
}

static int max_iters[2][4][2][6];

static void check_solve(int kind, int scattered, int nranks)
{
  problem p;
  static tr_world world;
  view v[TR_MAX_RANKS];
  int owner[NN];
  make_problem(kind, &p);
  for (int j = 0; j < NY; ++j)
    for (int i = 0; i < NX; ++i)
      owner[node_of(i, j)] = scattered ? (int)((7 * i + 3 * j + (i * j) % 5) % nranks) : i * nranks / NX;
  for (int r = 0; r < nranks; ++r) make_view(&p, owner, nranks, r, &v[r]);
  setup_world(&world, v, nranks);
  tr_run(&world, solve_rank, v);
  double xmax[NCOL] = {0};
  for (int u = 0; u < p.n; ++u)
    for (int k = 0; k < NCOL; ++k) xmax[k] = fmax(xmax[k], fabs(p.x[u * NCOL + k]));
  for (int r = 0; r < nranks; ++r) {
    CHECK(v[r].create_rc == DEMFEM_OK && v[r].solve_rc == DEMFEM_OK);
    if (v[r].create_rc || v[r].solve_rc) fprintf(stderr, "rank %d: %s\n", r, v[r].msg);
    CHECK(v[r].iters == v[0].iters);
    if (nranks == 1 || kind == BLOCKS || method == DEMFEM_DSOLVE_SCHUR)
      CHECK(v[r].iters == 1); /* (uncoupled blocks: one block solve; SCHUR: direct) */
    double e[NCOL] = {0};
    for (int32_t l = 0; l < v[r].n_local; ++l) /* owned and halo rows */
      for (int ku = 0; ku < p.width; ++ku)
        for (int k = 0; k < NCOL; ++k) {
          const double got = v[r].x[(size_t)(l * p.width + ku) * NCOL + k];
          e[k] = fmax(e[k], fabs(got - p.x[(v[r].node[l] * p.width + ku) * NCOL + k]));
        }
    CHECK(e[0] <= 1e-12 * xmax[0]);
    CHECK(e[1] == 0.0);
    CHECK(e[2] <= 1e-12 * xmax[2] && xmax[2] > 0.0);
    if (e[0] > 1e-12 * xmax[0] || e[2] > 1e-12 * xmax[2])
      fprintf(stderr, "kind %d, %s, %d ranks, rank %d: errors %.3g, %.3g relative\n", kind,
              scattered ? "scattered" : "slabs", nranks, r, e[0] / xmax[0], e[2] / xmax[2]);
    free_view(&v[r]);
  }
  max_iters[method][kind][scattered][nranks] = v[0].iters;
  free_problem(&p);
}

/* ---- errors ---- */

static int32_t two_ptr[2][2] = {{0, 2}, {0, 2}}, two_col[2][2] = {{0, 1}, {0, 1}};
static double two_val[2][2] = {{1.0, 1.0}, {1.0, 1.0}};
static int two_owner[1] = {1}, two_owner1[1] = {0};
static int32_t two_row[1] = {0};
static demfem_code two_rc[2];
static char two_msg[2][DEMFEM_ERROR_MESSAGE_SIZE];
static double two_b[2] = {1.0, 0.0};

/* 2 ranks, one unknown each, A = [1 1; 1 1]: every diagonal block is 1, A is singular */
static void singular_rank(tr_rank *me, void *arg)
{
  (void)arg;
  demfem_comm comm = tr_comm(me);
  demfem_dsolve *s = NULL;
  demfem_error err;
  double x[2];
  demfem_code rc = demfem_dsolve_create(1, 2, 1, method, two_ptr[me->rank], two_col[me->rank], two_val[me->rank], &comm, &s, &err);
  if (rc == DEMFEM_OK) rc = demfem_dsolve_solve(s, 1, &two_b[me->rank], x, &err);
  two_rc[me->rank] = rc;
  snprintf(two_msg[me->rank], sizeof two_msg[0], "%s", err.message);
  demfem_dsolve_destroy(s);
}

static void check_errors(void)
{
  static tr_world world;
  demfem_comm comm = tr_comm(&world.ranks[0]);
  demfem_dsolve *s = NULL;
  demfem_error err;
  int32_t ptr[3] = {0, 2, 3}, col[3] = {0, 5, 1}, colz[3] = {0, 1, 1};
  double val[3] = {1.0, 2.0, 0.0};
  CHECK(demfem_dsolve_create(2, 2, 1, method, ptr, col, val, &comm, &s, &err) == DEMFEM_ERR_ARG && !s);
  CHECK(strstr(err.message, "column 5") != NULL);
  /* row 1's only entry is 0: the diagonal block is singular */
  CHECK(demfem_dsolve_create(2, 2, 1, method, ptr, colz, val, &comm, &s, &err) == DEMFEM_ERR_SINGULAR && !s);
  CHECK(strstr(err.message, "singular") != NULL);
  comm.max = NULL;
  CHECK(demfem_dsolve_create(2, 2, 1, method, ptr, colz, val, &comm, &s, &err) == DEMFEM_ERR_ARG);

  tr_world_init(&world, 2);
  for (int r = 0; r < 2; ++r) tr_set_rank(&world, r, 1, 2, r ? two_owner1 : two_owner, two_row);
  two_col[1][0] = 0, two_col[1][1] = 1; /* rank 1: its own unknown is local 0, the halo 1 */
  tr_run(&world, singular_rank, NULL);
  for (int r = 0; r < 2; ++r) {
    CHECK(two_rc[r] == DEMFEM_ERR_SINGULAR);
    CHECK(strstr(two_msg[r], method == DEMFEM_DSOLVE_GMRES ? "did not converge" : "interface system") != NULL);
  }
  printf("singular A on 2 ranks: %s\n", two_msg[0]);
  if (method != DEMFEM_DSOLVE_SCHUR) return;
  /* an unsymmetric structure: rank 0's row references rank 1's unknown, not the reverse */
  two_val[1][1] = 0.0, two_ptr[1][1] = 1; /* rank 1: its own unknown alone */
  tr_run(&world, singular_rank, NULL);
  CHECK(two_rc[0] == DEMFEM_ERR_ARG && strstr(two_msg[0], "not symmetric") != NULL);
  CHECK(two_rc[1] != DEMFEM_OK && strstr(two_msg[1], "another rank") != NULL);
  printf("unsymmetric structure on 2 ranks: %s / %s\n", two_msg[0], two_msg[1]);
  two_val[1][1] = 1.0, two_ptr[1][1] = 2;
}

int main(void)
{
  const char *names[4] = {"SPD", "saddle point", "unsymmetric", "uncoupled blocks"};
  for (method = DEMFEM_DSOLVE_SCHUR; method <= DEMFEM_DSOLVE_GMRES; ++method) {
    int (*it)[2][6] = max_iters[method];
    for (int kind = 0; kind < 4; ++kind)
      for (int scattered = 0; scattered < 2; ++scattered)
        for (int nranks = 1; nranks <= 5; ++nranks) check_solve(kind, scattered, nranks);
    for (int kind = 0; kind < 4; ++kind)
      for (int scattered = 0; scattered < 2; ++scattered)
        printf("%s, %s, %s: iterations on 1-5 ranks: %d %d %d %d %d\n", method ? "GMRES" : "Schur", names[kind],
               scattered ? "scattered" : "slabs", it[kind][scattered][1], it[kind][scattered][2],
               it[kind][scattered][3], it[kind][scattered][4], it[kind][scattered][5]);
    check_errors();
  }
  return demfem_test_summary("test_dsolve");
}
