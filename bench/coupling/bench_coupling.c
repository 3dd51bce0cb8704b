/* Cost of the coupling operators per time step (not a test).
 * 2d Q4 grid n x n of unit cells, particles on a jittered lattice of spacing
 * 0.33 (about 9 per cell) for x < 0.75 n, nodes x < s0 = 0.25 n + 0.5
 * prescribed, ghosts in [s0, 0.75 n), linear weight across the ghosts;
 * 3 components (2d micropolar).  One step = fit + ghosts + pull-back + mass
 * solve.  Per n two rows: "whole", demfem_coupling (the replicated zone), and
 * "part", demfem_coupling_part on one rank (the distributed operators, whose
 * communication is then nothing).  Usage: bench_coupling [consistent|lumped] n1 n2 ... */
#define _POSIX_C_SOURCE 199309L
#include <time.h>

#include "demfem_coupling_part.h"
#include "test_coupling_common.h"

static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t); /* CPU time: less sensitive to the load of a shared machine */
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* one rank: nothing to exchange or reduce */
static int no_halo(void *ctx, double *x, int nval) { (void)ctx, (void)x, (void)nval; return 1; }
static int no_reduce(void *ctx, double *v, int n) { (void)ctx, (void)v, (void)n; return 1; }

/* the step of demfem_coupling_part on one rank, on the same problem and state */
static int time_part(const tc_problem *p, int opt, const double *fm, const double *fi, const double *gm,
                     const double *gi, const double *gw, const double *nm, const double *ni, double *t)
{
  demfem_comm comm = {NULL, no_halo, no_reduce, no_reduce, 0, 1};
  demfem_coupling_part *c = NULL;
  demfem_error err;
  double t0 = now();
  if (demfem_coupling_part_create(p->nn, p->nn, 3, 2, DEMFEM_DSOLVE_SCHUR, p->role, &p->Cfit, &p->Cgh, &comm, &c, &err) ||
      demfem_coupling_part_set_mass(c, opt ? DEMFEM_MASS_LUMPED : DEMFEM_MASS_CONSISTENT, fm, fi, NULL, gm, gi, gw,
                                    nm, ni, NULL, &err)) {
    fprintf(stderr, "%s\n", err.message);
    return -1;
  }
  t[4] = now() - t0;
  double *q = calloc(3 * (size_t)p->nfit, 8), *u = calloc(3 * (size_t)p->nn, 8), *gq = calloc(3 * (size_t)p->nghost, 8);
  double *fx = calloc(3 * (size_t)p->nfit, 8), *fn = calloc(3 * (size_t)p->nn, 8);
  int32_t iter = 0;
  for (size_t i = 0; i < 3 * (size_t)p->nfit; ++i) q[i] = sin(0.7 * (double)i);
  for (size_t i = 0; i < 3 * (size_t)p->nn; ++i) u[i] = cos(0.3 * (double)i);
  const int reps = 20;
  for (int r = 0; r < reps; ++r) {
    double a = now();
    demfem_coupling_part_fit(c, q, u, NULL, &err);
    double b = now();
    demfem_coupling_part_ghosts(c, u, gq, &err);
    double cc = now();
    demfem_coupling_part_pullback(c, q, gq, u, fx, fn, &err);
    double d = now();
    if (demfem_coupling_part_mass_solve(c, fx, fn, fx, fn, &err)) {
      fprintf(stderr, "%s\n", err.message);
      return -1;
    }
    double e = now();
    if (demfem_coupling_part_mass_iterations(c) > iter) iter = demfem_coupling_part_mass_iterations(c);
    t[0] += (b - a) / reps, t[1] += (cc - b) / reps, t[2] += (d - cc) / reps, t[3] += (e - d) / reps;
  }
  free(q), free(u), free(gq), free(fx), free(fn);
  demfem_coupling_part_destroy(c);
  return (int)iter;
}

int main(int argc, char **argv)
{
  int opt = argc > 1 && strcmp(argv[1], "lumped") == 0;
  tc_build_dense = 0;
  printf("%6s %6s %8s %8s %8s %8s %7s %9s %10s %9s %9s %9s %9s %6s\n", "n", "object", "nodes", "presc", "fit", "ghosts",
         "active", "create_s", "setmass_s", "fit_ms", "ghost_ms", "pull_ms", "solve_ms", "iter");
  for (int arg = 2; arg < argc; ++arg) {
    int n = atoi(argv[arg]);
    tc_grid g;
    memset(&g, 0, sizeof g);
    g.dim = 2, g.n[0] = g.n[1] = n, g.h[0] = g.h[1] = 1.0;
    double s0 = 0.25 * n + 0.5, s1 = 0.75 * n, plo[2] = {-0.5, 0.0}, phi[2] = {s1, n};
    tc_problem p;
    tc_problem_build(&p, &g, 3, 2, plo, phi, 0.33, 0.3, s0, s1);
    demfem_coupling *c = NULL;
    demfem_error err;
    double t0 = now();
    if (demfem_coupling_create(p.nn, 3, 2, p.role, &p.Cfit, &p.Cgh, &c, &err)) {
      fprintf(stderr, "%s\n", err.message);
      return 1;
    }
    double t1 = now();
    double *fm = malloc(8 * (size_t)p.nfit), *fi = malloc(8 * (size_t)p.nfit);
    double *gm = malloc(8 * (size_t)p.nghost), *gi = malloc(8 * (size_t)p.nghost), *gw = malloc(8 * (size_t)p.nghost);
    double *nm = malloc(8 * (size_t)p.nn), *ni = malloc(8 * (size_t)p.nn);
    for (int i = 0; i < p.nfit; ++i) fm[i] = 1.0, fi[i] = 0.1;
    for (int i = 0; i < p.nghost; ++i)
      gm[i] = 1.0, gi[i] = 0.1, gw[i] = demfem_weight_profile_eval(DEMFEM_WEIGHT_LINEAR, p.X[2 * p.ghost[i]], s0, s1);
    for (int a = 0; a < p.nn; ++a) { /* rough int N_a (1 - w): 1 - w at the support's far end */
      double Y[2];
      tc_grid_coords(&g, a, Y);
      nm[a] = 9.0 * (1.0 - demfem_weight_profile_eval(DEMFEM_WEIGHT_LINEAR, Y[0] + 1.0, s0, s1));
      ni[a] = 0.1 * nm[a];
    }
    if (demfem_coupling_set_mass(c, opt ? DEMFEM_MASS_LUMPED : DEMFEM_MASS_CONSISTENT, fm, fi, NULL, gm, gi, gw, nm,
                                 ni, &err)) {
      fprintf(stderr, "%s\n", err.message);
      return 1;
    }
    double t2 = now();
    double *q = calloc(3 * (size_t)p.nfit, 8), *u = calloc(3 * (size_t)p.nn, 8), *gq = calloc(3 * (size_t)p.nghost, 8);
    double *fx = calloc(3 * (size_t)p.nfit, 8), *fn = calloc(3 * (size_t)p.nn, 8), tt[4] = {0, 0, 0, 0};
    int32_t iter = 0;
    /* nonzero, deterministic state, so that the pull-back gives a nonzero
     * right-hand side of the mass solve */
    for (size_t i = 0; i < 3 * (size_t)p.nfit; ++i) q[i] = sin(0.7 * (double)i);
    for (size_t i = 0; i < 3 * (size_t)p.nn; ++i) u[i] = cos(0.3 * (double)i);
    const int reps = 20;
    for (int r = 0; r < reps; ++r) {
      double a = now();
      demfem_coupling_fit(c, q, u, NULL, &err);
      double b = now();
      demfem_coupling_ghosts(c, u, gq, &err);
      double cc = now();
      demfem_coupling_pullback(c, q, gq, u, fx, fn, &err);
      double d = now();
      if (demfem_coupling_mass_solve(c, fx, fn, fx, fn, &err)) {
        fprintf(stderr, "%s\n", err.message);
        return 1;
      }
      double e = now();
      if (demfem_coupling_mass_iterations(c) > iter) iter = demfem_coupling_mass_iterations(c);
      tt[0] += b - a, tt[1] += cc - b, tt[2] += d - cc, tt[3] += e - d;
    }
    printf("%6d %6s %8d %8d %8d %8d %7d %9.3f %10.3f %9.2f %9.2f %9.2f %9.2f %6d\n", n, "whole", p.nn,
           demfem_coupling_num_prescribed(c), p.nfit, p.nghost, demfem_coupling_num_active_prescribed(c), t1 - t0,
           t2 - t1, 1e3 * tt[0] / reps, 1e3 * tt[1] / reps, 1e3 * tt[2] / reps, 1e3 * tt[3] / reps, (int)iter);
    double tp[5] = {0, 0, 0, 0, 0};
    const int piter = time_part(&p, opt, fm, fi, gm, gi, gw, nm, ni, tp);
    if (piter < 0) return 1;
    printf("%6d %6s %8d %8d %8d %8d %7s %9s %10.3f %9.2f %9.2f %9.2f %9.2f %6d\n", n, "part", p.nn,
           demfem_coupling_num_prescribed(c), p.nfit, p.nghost, "", "", tp[4], 1e3 * tp[0], 1e3 * tp[1],
           1e3 * tp[2], 1e3 * tp[3], piter);
    free(fm), free(fi), free(gm), free(gi), free(gw), free(nm), free(ni), free(q), free(u), free(gq), free(fx), free(fn);
    demfem_coupling_destroy(c);
    tc_problem_free(&p);
  }
  return 0;
}
