/* Explicit dynamics: energy conservation without damping (Q4 and H8),
 * dynamic relaxation (C = a M) converging to the CHOLMOD static solution,
 * and the critical time step (stable just below, unstable just above). */
#include <stdlib.h>
#include <string.h>

#include "demfem_fe.h"
#include "demfem_test.h"

static const demfem_material MAT = {.lambda = 2.0, .mu = 1.0, .kappa = 0.5, .alpha = 0.1, .beta = 0.05,
                                    .gamma = 0.02, .rho = 1.0, .j = 0.05};

static demfem_mesh *make_mesh(demfem_elem_type t)
{
  demfem_mesh *m = NULL;
  /* small meshes: the sanitizer build runs this test too */
  int32_t n[3] = {12, 4, 3};
  if (t == DEMFEM_H8 || t == DEMFEM_T4) n[0] = 6, n[1] = 2, n[2] = 2;
  double lo[3] = {0, 0, 0}, hi[3] = {3, 1, 0.75};
  double g[3] = {2.0, 1.0, 1.0}; /* graded along x: non-uniform h */
  demfem_mesh_create_box(t, n, lo, hi, g, &m, NULL);
  return m;
}

static void clamp(demfem_fe *fe)
{
  for (int c = 0; c < demfem_fe_ndof_per_node(fe); ++c) demfem_fe_fix_set(fe, "xlo", c, 0.0, NULL);
}

/* smooth initial displacement, rotation and velocity, clamped at x = 0 (nd DOFs per node) */
static void initial_state(demfem_dyn *dyn, const double *x, int32_t nn, int dim, int nd)
{
  double *u = demfem_dyn_u(dyn), *v = demfem_dyn_v(dyn);
  for (int32_t i = 0; i < nn; ++i) {
    const double *xi = x + i * dim;
    double s = xi[0] / 3.0;
    u[i * nd + 1] = 0.01 * s * s;
    u[i * nd] = 0.004 * s * xi[1];
    u[i * nd + nd - 1] = 0.003 * s;
    v[i * nd + 1] = 0.002 * sin(3 * s);
    if (dim == 3) u[i * nd + 2] = 0.005 * s * s * xi[1];
  }
}

static void energy_conservation(demfem_elem_type t)
{
  demfem_error err;
  demfem_mesh *m = make_mesh(t);
  demfem_fe *fe = NULL;
  CHECK(demfem_fe_create(m, &MAT, &fe, &err) == DEMFEM_OK);
  clamp(fe);
  int dim = demfem_mesh_dim(m), nd = demfem_fe_ndof_per_node(fe);
  int32_t nn = demfem_mesh_num_nodes(m);
  const double *x = demfem_mesh_coords(m);
  double dtc;
  CHECK(demfem_fe_critical_dt(fe, DEMFEM_DT_POWER, &dtc, &err) == DEMFEM_OK);
  double dt = 0.25 * dtc;
  demfem_dyn *dyn = NULL;
  CHECK(demfem_dyn_create(fe, dt, 0.0, &dyn, &err) == DEMFEM_OK);
  initial_state(dyn, x, nn, dim, nd);
  demfem_dyn_init(dyn, &err);
  int nsteps = t == DEMFEM_H8 ? 4000 : 8000;
  double T, W, E0, Emin = INFINITY, Emax = -INFINITY;
  demfem_dyn_energy(dyn, &T, &W, NULL);
  E0 = T + W;
  /* drift: systematic change of the mean energy between the first and last
   * fifth of the run, compared with the bounded oscillation; and the
   * oscillation band must not grow (second half vs first half) */
  double first = 0, last = 0, band[2][2] = {{INFINITY, -INFINITY}, {INFINITY, -INFINITY}};
  int block = nsteps / 5, nfirst = 0, nlast = 0;
  for (int s = 1; s <= nsteps; ++s) {
    demfem_dyn_step(dyn, 1, &err);
    demfem_dyn_energy(dyn, &T, &W, NULL);
    double E = T + W;
    Emin = fmin(Emin, E), Emax = fmax(Emax, E);
    int h = s > nsteps / 2;
    band[h][0] = fmin(band[h][0], E), band[h][1] = fmax(band[h][1], E);
    if (s <= block) first += E, nfirst++;
    if (s > nsteps - block) last += E, nlast++;
  }
  first /= nfirst, last /= nlast;
  double fluct = (Emax - Emin) / E0, drift = fabs(last - first) / E0;
  double growth = (band[1][1] - band[1][0]) / (band[0][1] - band[0][0]);
  printf("energy %s: dt = 0.25 dt_crit = %.3e, %d steps (t = %.1f): fluctuation (max-min)/E0 = %.2e, "
         "drift |mean(last 20%%) - mean(first 20%%)|/E0 = %.2e, band 2nd/1st half = %.3f\n",
         demfem_elem_name(t), dt, nsteps, demfem_dyn_time(dyn), fluct, drift, growth);
  CHECK(fluct < 1e-2);
  CHECK(drift < 0.05 * fluct);
  CHECK(growth < 1.05);
  /* halving dt: fluctuation falls ~4x (second order), still no drift */
  demfem_dyn_destroy(dyn);
  CHECK(demfem_dyn_create(fe, 0.5 * dt, 0.0, &dyn, &err) == DEMFEM_OK);
  initial_state(dyn, x, nn, dim, nd);
  demfem_dyn_init(dyn, &err);
  double Emin2 = INFINITY, Emax2 = -INFINITY;
  for (int s = 1; s <= 2 * nsteps; ++s) {
    demfem_dyn_step(dyn, 1, &err);
    demfem_dyn_energy(dyn, &T, &W, NULL);
    Emin2 = fmin(Emin2, T + W), Emax2 = fmax(Emax2, T + W);
  }
  double fluct2 = (Emax2 - Emin2) / E0;
  printf("energy %s: dt/2: fluctuation %.2e (ratio %.2f, second order -> 4)\n", demfem_elem_name(t),
         fluct2, fluct / fluct2);
  CHECK(fluct / fluct2 > 3.0 && fluct / fluct2 < 5.0);
  demfem_dyn_destroy(dyn);
  demfem_fe_destroy(fe);
  demfem_mesh_destroy(m);
}

static void dynamic_relaxation(demfem_elem_type t)
{
  demfem_error err;
  demfem_mesh *m = make_mesh(t);
  demfem_fe *fe = NULL;
  CHECK(demfem_fe_create(m, &MAT, &fe, &err) == DEMFEM_OK);
  clamp(fe);
  int dim = demfem_mesh_dim(m);
  int64_t n = demfem_fe_num_dofs(fe);
  double *F = calloc(n, sizeof(double)), *Us = malloc(sizeof(double) * n);
  double tr[3] = {0.0, -0.01, 0.002}, cpl[3] = {0, 0, 0.001};
  CHECK(demfem_fe_face_load(fe, "xhi", tr, cpl + (dim == 2 ? 2 : 0), 0.0, F, &err) == DEMFEM_OK);
  double b[3] = {0.001, 0, 0};
  CHECK(demfem_fe_body_load(fe, NULL, b, NULL, F, &err) == DEMFEM_OK);
  CHECK(demfem_fe_solve_static(fe, F, Us, &err) == DEMFEM_OK);
  /* fundamental frequency from the Rayleigh quotient of the static shape;
   * damping a = 2 w1 (critical for the lowest mode) */
  double *M = malloc(sizeof(double) * n), *KU = malloc(sizeof(double) * n);
  demfem_fe_lumped_mass(fe, M, &err);
  demfem_fe_internal_force(fe, Us, KU, NULL, &err);
  double uKu = 0, uMu = 0, fmaxv = 0, umax = 0;
  for (int64_t i = 0; i < n; ++i) {
    uKu += Us[i] * KU[i], uMu += Us[i] * M[i] * Us[i];
    fmaxv = fmax(fmaxv, fabs(F[i]));
    umax = fmax(umax, fabs(Us[i]));
  }
  double w1 = sqrt(uKu / uMu), dtc;
  demfem_fe_critical_dt(fe, DEMFEM_DT_POWER, &dtc, &err);
  demfem_dyn *dyn = NULL;
  CHECK(demfem_dyn_create(fe, 0.8 * dtc, 2 * w1, &dyn, &err) == DEMFEM_OK);
  demfem_dyn_set_force(dyn, F, &err);
  int64_t steps = 0;
  while (demfem_dyn_residual(dyn) > 1e-11 * fmaxv && steps < 200000) {
    demfem_dyn_step(dyn, 100, &err);
    steps += 100;
  }
  const double *u = demfem_dyn_u(dyn);
  double e = 0;
  for (int64_t i = 0; i < n; ++i) e = fmax(e, fabs(u[i] - Us[i]));
  printf("dynamic relaxation %s: a = 2 w1 = %.3f, %lld steps, residual %.2e (of |F| %.2e), "
         "max |u_DR - u_static| / max|u| = %.2e\n",
         demfem_elem_name(t), 2 * w1, (long long)steps, demfem_dyn_residual(dyn), fmaxv, e / umax);
  CHECK(steps < 200000);
  CHECK(e < 1e-8 * umax);
  free(F), free(Us), free(M), free(KU);
  demfem_dyn_destroy(dyn);
  demfem_fe_destroy(fe);
  demfem_mesh_destroy(m);
}

static void critical_dt(demfem_elem_type t)
{
  demfem_error err;
  demfem_mesh *m = make_mesh(t);
  demfem_fe *fe = NULL;
  demfem_fe_create(m, &MAT, &fe, &err);
  clamp(fe);
  double dtp, dtb;
  CHECK(demfem_fe_critical_dt(fe, DEMFEM_DT_POWER, &dtp, &err) == DEMFEM_OK);
  CHECK(demfem_fe_critical_dt(fe, DEMFEM_DT_BOUND, &dtb, &err) == DEMFEM_OK);
  CHECK(dtb <= dtp);
  int64_t n = demfem_fe_num_dofs(fe);
  double growth[2];
  const double fac[2] = {0.99, 1.01};
  for (int k = 0; k < 2; ++k) {
    demfem_dyn *dyn = NULL;
    demfem_dyn_create(fe, fac[k] * dtp, 0.0, &dyn, &err);
    double *u = demfem_dyn_u(dyn);
    for (int64_t i = 0; i < n; ++i) u[i] = 1e-6 * sin(0.37 * i);
    demfem_dyn_init(dyn, &err);
    double T, W, E0;
    demfem_dyn_energy(dyn, &T, &W, NULL);
    E0 = T + W;
    demfem_code rc = demfem_dyn_step(dyn, 600, &err);
    demfem_dyn_energy(dyn, &T, &W, NULL);
    growth[k] = (rc || !isfinite(T + W)) ? INFINITY : (T + W) / E0;
    demfem_dyn_destroy(dyn);
  }
  printf("critical dt %s: power %.4e, Gershgorin bound %.4e (ratio %.2f); energy growth over 600 "
         "steps at 0.99 dt: %.3g, at 1.01 dt: %.3g\n",
         demfem_elem_name(t), dtp, dtb, dtp / dtb, growth[0], growth[1]);
  CHECK(growth[0] < 1.5);
  CHECK(growth[1] > 1e3);
  demfem_fe_destroy(fe);
  demfem_mesh_destroy(m);
}

int main(void)
{
  energy_conservation(DEMFEM_Q4);
  energy_conservation(DEMFEM_H8);
  dynamic_relaxation(DEMFEM_Q4);
  dynamic_relaxation(DEMFEM_H8);
  critical_dt(DEMFEM_Q4);
  critical_dt(DEMFEM_T3);
  critical_dt(DEMFEM_H8);
  return demfem_test_summary("test_fe_dyn");
}
