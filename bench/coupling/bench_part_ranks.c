/* Iterations of the distributed coupling operators against the rank count (not a test).
 * The problem of bench_coupling.c (2d Q4, n x n unit cells, particles for x < 0.75 n, nodes
 * x < 0.25 n + 0.5 prescribed, ghosts up to 0.75 n, linear weight) and its 3d analogue (H8,
 * n x n/2 x n/2 cells), its nodes owned by P ranks played by threads (test_ranks.h) in slabs
 * along x or across (along the last axis), or scattered.  Per P: the GMRES iterations of the
 * fit's G solve, of the pull-back's, and of the consistent mass solve (max over the
 * groups), and the CPU time of one step (fit + ghosts + pull-back + mass solve; the second
 * step: the first carries what a method sets up at its first solve, shown apart) of the
 * busiest rank: its own work, without its waits (the threads sleep in the barriers), so
 * meaningful also with more ranks than cores.
 * With "band" (2dband, 3dband) the particles cover only a coupling band, as in bench/coupled
 * and fix demfem's usual zone: 4 prescribed layers (x < 4.5) and 6 of ghosts (to 10.5).
 * Usage: bench_part_ranks [2d|3d|2dband|3dband] [schur|gmres] n P1 P2 ... */
#include "test_ranks.h" /* (first: it selects POSIX) */

#include <time.h>

#include "demfem_coupling_part.h"
#include "test_coupling_part_common.h"

static int method; /* of the solves: DEMFEM_DSOLVE_SCHUR or DEMFEM_DSOLVE_GMRES */

static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t); /* a rank's own work: not its waits in the barriers */
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

typedef struct job {
  part_view v;
  double s0, s1;
  int it_fit, it_pull, it_mass;
  double t_step, t_first;
  char msg[DEMFEM_ERROR_MESSAGE_SIZE];
} job;

static void run(tr_rank *me, void *arg)
{
  job *j = (job *)arg + me->rank;
  part_view *v = &j->v;
  const tc_problem *p = v->p;
  const int nd = p->ndof, dim = p->g.dim;
  demfem_comm comm = tr_comm(me);
  demfem_csr_view F = {v->nfit, v->fptr, v->fcol, v->fval}, G = {v->nghost, v->gptr, v->gcol, v->gval};
  demfem_coupling_part *c = NULL;
  demfem_error err;
  const size_t nf = (size_t)v->nfit + 1, ng = (size_t)v->nghost + 1, nl = (size_t)v->n_local + 1;
  double *fm = calloc(nf, 8), *fi = calloc(nf, 8), *gm = calloc(ng, 8), *gi = calloc(ng, 8), *gw = calloc(ng, 8);
  double *nm = calloc(nl, 8), *ni = calloc(nl, 8);
  double *q = calloc(nf * nd, 8), *u = calloc(nl * nd, 8), *gq = calloc(ng * nd, 8), *fx = calloc(nf * nd, 8);
  double *fn = calloc(nl * nd, 8);
  for (int32_t i = 0; i < v->nfit; ++i) fm[i] = 1.0, fi[i] = 0.1;
  for (int32_t i = 0; i < v->nghost; ++i) {
    const double x = p->X[(size_t)p->ghost[v->ghost_row[i]] * dim];
    gm[i] = 1.0, gi[i] = 0.1, gw[i] = demfem_weight_profile_eval(DEMFEM_WEIGHT_LINEAR, x, j->s0, j->s1);
  }
  for (int32_t l = 0; l < v->n_owned; ++l) { /* as bench_coupling.c: 1 - w at the support's far end */
    double Y[3];
    tc_grid_coords(&p->g, v->node[l], Y);
    nm[l] = 9.0 * (1.0 - demfem_weight_profile_eval(DEMFEM_WEIGHT_LINEAR, Y[0] + 1.0, j->s0, j->s1));
    ni[l] = 0.1 * nm[l];
  }
  if (demfem_coupling_part_create(v->n_owned, v->n_local, nd, dim, method, v->role, &F, &G, &comm, &c, &err) ||
      demfem_coupling_part_set_mass(c, DEMFEM_MASS_CONSISTENT, fm, fi, NULL, gm, gi, gw, nm, ni, NULL, &err)) {
    snprintf(j->msg, sizeof j->msg, "%s", err.message);
    return; /* (the other ranks then wait: the bench stops on the first error) */
  }
  for (int32_t i = 0; i < v->nfit; ++i)
    for (int k = 0; k < nd; ++k) q[(size_t)i * nd + k] = sin(0.7 * (double)(v->fit_row[i] * nd + k));
  for (int32_t l = 0; l < v->n_local; ++l)
    for (int k = 0; k < nd; ++k) u[(size_t)l * nd + k] = cos(0.3 * (double)(v->node[l] * nd + k));
  for (int step = 0; step < 2; ++step) { /* (the second is timed: the first sets up what a method sets up lazily) */
    double t0 = now();
    if (demfem_coupling_part_fit(c, q, u, NULL, &err) == DEMFEM_OK) j->it_fit = demfem_coupling_part_iterations(c);
    demfem_coupling_part_ghosts(c, u, gq, &err);
    if (demfem_coupling_part_pullback(c, q, gq, u, fx, fn, &err) == DEMFEM_OK)
      j->it_pull = demfem_coupling_part_iterations(c);
    if (demfem_coupling_part_mass_solve(c, fx, fn, fx, fn, &err) == DEMFEM_OK)
      j->it_mass = demfem_coupling_part_mass_iterations(c);
    else {
      snprintf(j->msg, sizeof j->msg, "%s", err.message);
      break;
    }
    j->t_step = now() - t0;
    if (step == 0) j->t_first = j->t_step;
  }
  free(fm), free(fi), free(gm), free(gi), free(gw), free(nm), free(ni), free(q), free(u), free(gq), free(fx), free(fn);
  demfem_coupling_part_destroy(c);
}

int main(int argc, char **argv)
{
  if (argc < 5) {
    fprintf(stderr, "usage: bench_part_ranks [2d|3d|2dband|3dband] [schur|gmres] n P1 P2 ...\n");
    return 2;
  }
  const int three = strncmp(argv[1], "3d", 2) == 0, band = strstr(argv[1], "band") != NULL, n = atoi(argv[3]);
  method = strcmp(argv[2], "gmres") == 0 ? DEMFEM_DSOLVE_GMRES : DEMFEM_DSOLVE_SCHUR;
  tc_grid g;
  memset(&g, 0, sizeof g);
  g.dim = three ? 3 : 2;
  for (int d = 0; d < g.dim; ++d) g.n[d] = d ? (three ? n / 2 : n) : n, g.h[d] = 1.0;
  /* the particle region over the mesh: all of x < 0.75 n, or (band) only the coupling band,
   * 4 prescribed layers and 6 of ghosts, as in bench/coupled (the mesh starts under it) */
  const double s0 = band ? 4.5 : 0.25 * n + 0.5, s1 = band ? 10.5 : 0.75 * n;
  double plo[3] = {-0.5, 0.0, 0.0}, phi[3] = {s1, g.n[1], g.n[2]};
  tc_problem p;
  tc_build_dense = 0;
  tc_problem_build(&p, &g, three ? 6 : 3, g.dim, plo, phi, three ? 0.5 : 0.33, 0.3, s0, s1);
  printf("%s%s, n = %d: %d nodes, %d fit, %d ghosts; %s\n", three ? "H8" : "Q4", band ? " band" : "", n, p.nn,
         p.nfit, p.nghost,
         method == DEMFEM_DSOLVE_SCHUR ? "interface Schur complement" : "block-Jacobi GMRES");
  printf("%-14s %3s %8s %9s %9s %14s %15s\n", "owners", "P", "fit it", "pull it", "mass it", "step CPU ms",
         "first step ms");
  for (int pattern = ALONG; pattern <= SCATTERED; ++pattern)
    for (int a = 4; a < argc; ++a) {
      const int P = atoi(argv[a]);
      static tr_world world;
      job *jobs = calloc((size_t)P, sizeof(job));
      int *owner = make_owners(&p, pattern, P);
      for (int r = 0; r < P; ++r) part_view_make(&p, owner, r, &jobs[r].v), jobs[r].s0 = s0, jobs[r].s1 = s1;
      tr_world_init(&world, P);
      for (int r = 0; r < P; ++r)
        tr_set_rank(&world, r, jobs[r].v.n_owned, jobs[r].v.n_local, jobs[r].v.halo_owner, jobs[r].v.halo_row);
      tr_run(&world, run, jobs);
      double t = 0.0, t1 = 0.0;
      for (int r = 0; r < P; ++r) {
        if (jobs[r].msg[0]) fprintf(stderr, "rank %d: %s\n", r, jobs[r].msg);
        t = fmax(t, jobs[r].t_step), t1 = fmax(t1, jobs[r].t_first);
      }
      printf("%-14s %3d %8d %9d %9d %14.2f %15.2f\n", pattern_names[pattern], P, jobs[0].it_fit, jobs[0].it_pull,
             jobs[0].it_mass, 1e3 * t, 1e3 * t1);
      for (int r = 0; r < P; ++r) part_view_free(&jobs[r].v);
      free(jobs);
      free(owner);
    }
  tc_problem_free(&p);
  return 0;
}
