/* Private helper of test_coupling_part.c and bench/coupling/bench_part_ranks.c: one rank's
 * view of a coupled problem of test_coupling_common.h whose nodes are owned by ranks: its
 * local nodes (owned, then the halo: the other nodes of its rows, each group in increasing
 * node number), and the fit and ghost rows whose element has a node it owns, with local
 * columns -- what demfem_coupling_part_create takes. */
#ifndef TEST_COUPLING_PART_COMMON_H
#define TEST_COUPLING_PART_COMMON_H

#include "test_coupling_common.h"
#include "test_ranks.h"

typedef struct part_view {
  const tc_problem *p;
  int32_t n_owned, n_local, *node; /* local -> global node */
  int *role, *halo_owner;
  int32_t *halo_row;
  int32_t nfit, nghost, *fit_row, *ghost_row; /* this rank's rows: their global row index */
  int32_t *fptr, *fcol, *gptr, *gcol;
  double *fval, *gval;
} part_view;

/* node owners: slabs along x (the prescribed nodes, x < 1.5 in the test cases, on few ranks),
 * slabs along the last axis (every rank has some), scattered */
enum { ALONG, ACROSS, SCATTERED };
static const char *pattern_names[] = {"slabs along x", "slabs across", "scattered"};

static inline int *make_owners(const tc_problem *p, int pattern, int nranks)
{
  int *owner = malloc(sizeof(int) * (size_t)p->nn);
  const int axis = pattern == ACROSS ? p->g.dim - 1 : 0; /* (slabs across the band: the last axis) */
  for (int a = 0; a < p->nn; ++a) {
    double Y[3];
    tc_grid_coords(&p->g, a, Y);
    owner[a] = pattern == SCATTERED ? (a * 7 + 3) % nranks
                                    : (int)(Y[axis] / (p->g.n[axis] * p->g.h[axis] + 1e-9) * nranks);
  }
  return owner;
}

static inline void rows_of_rank(const tc_problem *p, const int *owner, int r, int ghosts, int32_t *local_of, part_view *v)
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

static inline void part_view_make(const tc_problem *p, const int *owner, int r, part_view *v)
{
  const int nn = p->nn;
  int32_t *local_of = malloc(sizeof(int32_t) * (size_t)nn), *own_index = malloc(sizeof(int32_t) * (size_t)nn);
  char *in = calloc((size_t)nn, 1);
  memset(v, 0, sizeof(*v));
  v->p = p;
  v->node = malloc(sizeof(int32_t) * (size_t)nn);
  for (int q = 0, k[TR_MAX_RANKS] = {0}; q < nn; ++q) own_index[q] = k[owner[q]]++;
  for (int a = 0; a < nn; ++a)
    if (owner[a] == r) local_of[a] = v->n_owned, v->node[v->n_owned++] = a, in[a] = 1;
  v->n_local = v->n_owned;
  for (int ghosts = 0; ghosts < 2; ++ghosts) { /* the halo: the other nodes of the rows held */
    const int32_t n = ghosts ? p->nghost : p->nfit, *ptr = ghosts ? p->gh_ptr : p->fit_ptr;
    const int32_t *col = ghosts ? p->gh_col : p->fit_col;
    for (int32_t i = 0; i < n; ++i) {
      int held = 0;
      for (int32_t e = ptr[i]; e < ptr[i + 1]; ++e) held |= owner[col[e]] == r;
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
      v->halo_owner[l - v->n_owned] = owner[v->node[l]];
      v->halo_row[l - v->n_owned] = own_index[v->node[l]];
    }
  }
  rows_of_rank(p, owner, r, 0, local_of, v);
  rows_of_rank(p, owner, r, 1, local_of, v);
  free(local_of);
  free(own_index);
  free(in);
}

static inline void part_view_free(part_view *v)
{
  void *ptrs[] = {v->node, v->role, v->halo_owner, v->halo_row, v->fit_row, v->ghost_row,
                  v->fptr, v->fcol, v->gptr, v->gcol, v->fval, v->gval};
  for (size_t i = 0; i < sizeof ptrs / sizeof ptrs[0]; ++i) free(ptrs[i]);
}

#endif
