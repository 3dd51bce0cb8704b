/* Private helper of the libdemfem C tests: ranks played by threads in one process, and
 * the demfem_comm callbacks between them (halo rows from their owners' arrays, sums and
 * maxima in rank order).  Each rank runs fn(rank, arg) on its own thread; the main thread
 * checks the results after tr_run returns (CHECK is not thread-safe). */
#ifndef TEST_RANKS_H
#define TEST_RANKS_H

/* (pthread barriers are POSIX: include this header before any other) */
#ifndef _POSIX_C_SOURCE
#define _POSIX_C_SOURCE 200809L
#endif

#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "demfem_dsolve.h"

#define TR_MAX_RANKS 8

typedef struct tr_world tr_world;

/* One rank's side: its halo rows' owners and their rows there (set by the test). */
typedef struct tr_rank {
  tr_world *world;
  int rank;
  int32_t n_owned, n_local;
  const int *halo_owner;   /* [n_local - n_owned] */
  const int32_t *halo_row; /* [n_local - n_owned] the row in the owner's local numbering */
  int calls;               /* halo exchanges and reductions made */
} tr_rank;

struct tr_world {
  int nranks;
  pthread_barrier_t bar;
  tr_rank ranks[TR_MAX_RANKS];
  double *published[TR_MAX_RANKS];
  double *buf[TR_MAX_RANKS]; /* each rank's contribution to a reduction, grown by its rank */
  int cap[TR_MAX_RANKS];
};

static inline void tr_world_init(tr_world *w, int nranks)
{
  memset(w, 0, sizeof *w);
  w->nranks = nranks;
  for (int r = 0; r < TR_MAX_RANKS; ++r) w->ranks[r].world = w, w->ranks[r].rank = r;
}

/* rank r's rows: n_owned, n_local, and its halo rows' owners and rows there */
static inline void tr_set_rank(tr_world *w, int r, int32_t n_owned, int32_t n_local, const int *halo_owner,
                               const int32_t *halo_row)
{
  w->ranks[r].n_owned = n_owned;
  w->ranks[r].n_local = n_local;
  w->ranks[r].halo_owner = halo_owner;
  w->ranks[r].halo_row = halo_row;
}

static inline int tr_halo(void *ctx, double *x, int nval)
{
  tr_rank *me = ctx;
  tr_world *w = me->world;
  w->published[me->rank] = x;
  pthread_barrier_wait(&w->bar);
  for (int32_t l = me->n_owned; l < me->n_local; ++l) {
    const int32_t h = l - me->n_owned;
    memcpy(x + (size_t)l * nval, w->published[me->halo_owner[h]] + (size_t)me->halo_row[h] * nval,
           (size_t)nval * sizeof(double));
  }
  pthread_barrier_wait(&w->bar);
  me->calls++;
  return 1;
}

static inline int tr_reduce(tr_rank *me, double *v, int n, int is_max)
{
  tr_world *w = me->world;
  if (n > w->cap[me->rank]) {
    double *b = realloc(w->buf[me->rank], sizeof(double) * (size_t)n);
    if (!b) return 0;
    w->buf[me->rank] = b, w->cap[me->rank] = n;
  }
  memcpy(w->buf[me->rank], v, (size_t)n * sizeof(double));
  pthread_barrier_wait(&w->bar);
  for (int i = 0; i < n; ++i) {
    double a = w->buf[0][i];
    for (int r = 1; r < w->nranks; ++r)
      a = is_max ? (w->buf[r][i] > a ? w->buf[r][i] : a) : a + w->buf[r][i];
    v[i] = a;
  }
  pthread_barrier_wait(&w->bar);
  me->calls++;
  return 1;
}

static inline int tr_sum(void *ctx, double *v, int n) { return tr_reduce(ctx, v, n, 0); }
static inline int tr_max(void *ctx, double *v, int n) { return tr_reduce(ctx, v, n, 1); }

static inline demfem_comm tr_comm(tr_rank *me)
{
  demfem_comm c = {me, tr_halo, tr_sum, tr_max, me->rank, me->world ? me->world->nranks : 1};
  return c;
}

typedef struct tr_job {
  tr_world *world;
  int rank;
  void (*fn)(tr_rank *, void *);
  void *arg;
} tr_job;

static inline void *tr_thread(void *p)
{
  tr_job *j = p;
  j->fn(&j->world->ranks[j->rank], j->arg);
  return NULL;
}

/* Run fn on every rank of w (w->ranks[r] filled in by the caller, world and rank set here). */
static inline void tr_run(tr_world *w, void (*fn)(tr_rank *, void *), void *arg)
{
  pthread_t th[TR_MAX_RANKS];
  tr_job jobs[TR_MAX_RANKS];
  pthread_barrier_init(&w->bar, NULL, (unsigned)w->nranks);
  for (int r = 0; r < w->nranks; ++r) {
    w->ranks[r].world = w;
    w->ranks[r].rank = r;
    w->ranks[r].calls = 0;
    jobs[r] = (tr_job){w, r, fn, arg};
    pthread_create(&th[r], NULL, tr_thread, &jobs[r]);
  }
  for (int r = 0; r < w->nranks; ++r) pthread_join(th[r], NULL);
  pthread_barrier_destroy(&w->bar);
  for (int r = 0; r < w->nranks; ++r) free(w->buf[r]), w->buf[r] = NULL, w->cap[r] = 0;
}

#endif
