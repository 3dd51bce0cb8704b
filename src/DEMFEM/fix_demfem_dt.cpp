/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem -- the critical time step of the
   coupled system (doc/src/demfem_formulation.rst, section 10).

   Velocity Verlet is stable for dt < 2 / omega_max, omega_max^2 the largest
   eigenvalue of M^-1 K over the free DOFs x = (free particles, fit
   particles, free nodes): M the mass the integrator inverts (M_eff, or with
   `mass lumped` its row sums, the rotational ones floored at the DOF's own
   inertia (demfem_formulation.rst, section 9), and w m, w I of the other
   free particles), K
   = B^T K_y B the stiffness of all DOFs pulled back through the slaving map
   (the weighted continuum stiffness K_c and the weighted contact stiffness of
   every particle, ghosts and fit particles included).  K is applied matrix
   free: K_c by the FE kernel, the contacts by central differences of the
   pair style's elastic forces around the current state.  Lanczos on
   K M^-1, self-adjoint in the M^-1 inner product (one mass solve and one K
   product per iteration, nothing stored but five vectors), gives Ritz
   values that approach lambda_max from below; the estimate adds the
   residual bound of the largest one.  Free particles are distributed (local
   indices); the fit and node blocks are replicated like the rest of the FE
   state.
------------------------------------------------------------------------- */

#include "fix_demfem.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "update.h"
#include "utils.h"

#include "pair_demfem_granular.h"

#include "demfem_coupling.h"
#include "demfem_held.h"
#include "demfem_weighted_fe.h"

#include <algorithm>
#include <cmath>

using namespace LAMMPS_NS;

namespace {
// Lanczos stops when the residual bound rho of the largest Ritz value theta is below
// LANCZOS_TOL theta and theta grew by less than rho over the last LANCZOS_WINDOW iterations
// (no higher eigenvalue is emerging), after at least LANCZOS_MINIT iterations
constexpr int LANCZOS_MINIT = 20;
constexpr int LANCZOS_MAXIT = 100;
constexpr int LANCZOS_WINDOW = 10;
constexpr double LANCZOS_TOL = 1e-2;
constexpr double FD_STEP = 1e-6;        // largest particle displacement, in minimum radii

// deterministic start components in (-0.5, 0.5), from a global index of the DOF
double start_value(double key)
{
  const double s = std::sin(12.9898 * key + 78.233) * 43758.5453;
  return s - std::floor(s) - 0.5;
}

// the largest eigenvalue of the symmetric tridiagonal matrix (a[0..m-1], b[0..m-2]) by
// bisection on the Sturm count
double tridiag_max_eig(const std::vector<double> &a, const std::vector<double> &b)
{
  const int m = (int) a.size();
  double lo = a[0], hi = a[0];
  for (int k = 0; k < m; k++) {
    const double r = (k > 0 ? std::fabs(b[k - 1]) : 0.0) + (k < m - 1 ? std::fabs(b[k]) : 0.0);
    lo = std::min(lo, a[k] - r);
    hi = std::max(hi, a[k] + r);
  }
  auto count_below = [&](double x) {    // eigenvalues < x: negative pivots of T - x I
    int n = 0;
    double d = 1.0;
    for (int k = 0; k < m; k++) {
      d = a[k] - x - (k > 0 ? b[k - 1] * b[k - 1] / d : 0.0);
      if (d == 0.0) d = -1e-300;
      if (d < 0.0) n++;
    }
    return n;
  };
  for (int it = 0; it < 200 && hi - lo > 1e-15 * std::max(std::fabs(lo), std::fabs(hi)); it++) {
    const double mid = 0.5 * (lo + hi);
    if (count_below(mid) == m) hi = mid; else lo = mid;
  }
  return hi;
}

// the last component of the unit eigenvector of that matrix for its eigenvalue theta, by two
// steps of inverse iteration (Thomas algorithm on T - theta' I, theta' just above theta)
double tridiag_last_component(const std::vector<double> &a, const std::vector<double> &b,
                              double theta)
{
  const int m = (int) a.size();
  const double shift = theta * (1.0 + 1e-10) + 1e-300;
  std::vector<double> s(m, 1.0), c(m), d(m);
  for (int pass = 0; pass < 2; pass++) {
    // forward elimination of (T - shift I) y = s, then back substitution
    c[0] = (m > 1 ? b[0] : 0.0) / (a[0] - shift);
    d[0] = s[0] / (a[0] - shift);
    for (int k = 1; k < m; k++) {
      const double den = (a[k] - shift) - b[k - 1] * c[k - 1];
      c[k] = (k < m - 1 ? b[k] : 0.0) / den;
      d[k] = (s[k] - b[k - 1] * d[k - 1]) / den;
    }
    s[m - 1] = d[m - 1];
    for (int k = m - 2; k >= 0; k--) s[k] = d[k] - c[k] * s[k + 1];
    double n2 = 0.0;
    for (double v : s) n2 += v * v;
    const double inv = 1.0 / std::sqrt(n2);
    for (double &v : s) v *= inv;
  }
  return s[m - 1];
}
}    // namespace

/* ----------------------------------------------------------------------
   vectors of the free DOFs: [nlocal][ndof] (free particles, by local index;
   other atoms 0), [nfit][ndof] (fit particles, by slot), [nown_out][ndof]
   (the nodes this rank owns outside Z, in int_nodes order), [nz][ndof] (Z,
   replicated); prescribed and held DOFs 0.  The particles and the owned
   nodes are distributed, the fit particles and Z replicated: no vector is
   of the mesh's size.
------------------------------------------------------------------------- */

size_t FixDEMFEM::dt_offset_fit() const
{
  return (size_t) atom->nlocal * ndof;
}

size_t FixDEMFEM::dt_offset_node() const
{
  return dt_offset_fit() + (size_t) nfit * ndof;
}

size_t FixDEMFEM::dt_offset_zone() const
{
  return dt_offset_node() + (size_t) nown_out * ndof;
}

// the inner product a.b (the distributed blocks summed over the ranks)
double FixDEMFEM::dt_dot(const std::vector<double> &a, const std::vector<double> &b)
{
  const size_t nf = dt_offset_fit(), n0 = dt_offset_node(), nz = dt_offset_zone();
  double mine = 0.0, all, rest = 0.0;
  for (size_t k = 0; k < nf; k++) mine += a[k] * b[k];
  for (size_t k = n0; k < nz; k++) mine += a[k] * b[k];
  MPI_Allreduce(&mine, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  for (size_t k = nf; k < n0; k++) rest += a[k] * b[k];
  for (size_t k = nz; k < a.size(); k++) rest += a[k] * b[k];
  return all + rest;
}

// a = M^-1 r: w m and w I of the free particles, the (held) mass solve of the coupling;
// false, with the reason in why, if that solve fails
bool FixDEMFEM::dt_mass_solve(const std::vector<double> &r, std::vector<double> &a,
                              std::string &why)
{
  const double *rmass = atom->rmass, *radius = atom->radius;
  for (int i = 0; i < atom->nlocal; i++) {
    double *ai = &a[(size_t) i * ndof];
    const double *ri = &r[(size_t) i * ndof];
    for (int d = 0; d < ndof; d++) ai[d] = 0.0;
    if (role[i] != ROLE_FREE) continue;
    const double wm = pa[i][PA_WEIGHT] * rmass[i];
    const double wI = wm * inertia_factor * radius[i] * radius[i];
    for (int d = 0; d < ndof; d++) ai[d] = ri[d] / (d < dim ? wm : wI);
  }
  const size_t o = dt_offset_node();
  for (int j = 0; j < nown_out; j++)
    for (int d = 0; d < ndof; d++)
      a[o + (size_t) j * ndof + d] =
          diagonal_acceleration((size_t) int_rows[j] * ndof + d, r[o + (size_t) j * ndof + d]);
  demfem_error err;
  if (demfem_held_mass_solve(held, r.data() + dt_offset_fit(), r.data() + dt_offset_zone(),
                             a.data() + dt_offset_fit(), a.data() + dt_offset_zone(), &err)) {
    why = zone_message(err.message);
    return false;
  }
  return true;
}

/* ----------------------------------------------------------------------
   kx = K x = B^T K_y B x.  The atoms' x, v, omega, f and torque are
   overwritten (saved and restored by the caller); the displacement d of
   every atom of the group is that of B x, and the contacts' share is
   -(F(+e d) - F(-e d)) / 2e with the springs advanced by +-e d.
------------------------------------------------------------------------- */

void FixDEMFEM::dt_stiffness(const std::vector<double> &xvec, std::vector<double> &kx,
                             const DtState &s0)
{
  const int nlocal = atom->nlocal, nall = nlocal + atom->nghost;
  const size_t nF = (size_t) nfit * ndof, nG = (size_t) nghost * ndof, nZ = znode.size() * ndof;
  const size_t on = dt_offset_node(), oz = dt_offset_zone();
  demfem_error err;

  // y = B x: prescribed nodes and ghosts; then the local nodes' values (owned outside Z from
  // x, Z from y, the halo from its owners)
  std::vector<double> &U1 = dt_work_u, gq(nG + 1);
  std::copy(xvec.begin() + oz, xvec.end(), zu.begin());
  if (demfem_coupling_apply(cpl, xvec.data() + dt_offset_fit(), zu.data(), gq.data(), &err))
    zone_error("critical time step: B x", err.message);
  for (size_t l = 0, j = 0; l < lnode.size(); l++) {
    const int z = zslot[l];
    if (z >= 0)
      std::copy_n(&zu[(size_t) z * ndof], ndof, &U1[l * ndof]);
    else if ((int) l < nowned)
      std::copy_n(&xvec[on + j++ * ndof], ndof, &U1[l * ndof]);
  }
  exchange_halo(U1.data());

  // per-atom displacement and rotation, and the scale of the difference step
  std::vector<double> d((size_t) nlocal * 6, 0.0);
  double big = 0.0;
  for (int i = 0; i < nlocal; i++) {
    const double *src = nullptr;
    if (role[i] == ROLE_FREE) src = &xvec[(size_t) i * ndof];
    if (role[i] == ROLE_FIT) src = &xvec[dt_offset_fit() + (size_t) slot[i] * ndof];
    if (role[i] == ROLE_GHOST) src = &gq[(size_t) slot[i] * ndof];
    if (!src) continue;
    double *di = &d[(size_t) i * 6];
    for (int k = 0; k < dim; k++) di[k] = src[k];
    if (dim == 2)
      di[5] = src[2];
    else
      for (int k = 0; k < 3; k++) di[3 + k] = src[3 + k];
    for (int k = 0; k < 6; k++) big = std::max(big, std::fabs(di[k]) * (k < 3 ? 1.0 : atom->radius[i]));
  }
  double bigall;
  MPI_Allreduce(&big, &bigall, 1, MPI_DOUBLE, MPI_MAX, world);
  const double eps = (bigall > 0.0) ? FD_STEP * s0.rmin / bigall : 0.0;

  // the contacts: central differences of the elastic forces
  std::vector<double> fplus((size_t) nlocal * 6, 0.0);
  auto pair = dynamic_cast<PairDEMFEMGranular *>(force->pair_match("demfem/granular", 1));
  double **x = atom->x, **v = atom->v, **omega = atom->omega, **f = atom->f, **t = atom->torque;
  const double dt = update->dt;
  for (int sign = 1; eps > 0.0 && sign >= -1; sign -= 2) {
    const double e = sign * eps;
    for (int i = 0; i < nlocal; i++) {
      const double *di = &d[(size_t) i * 6];
      for (int k = 0; k < 3; k++) {
        x[i][k] = s0.x[3 * i + k] + e * di[k];
        v[i][k] = e * di[k] / dt;
        omega[i][k] = e * di[3 + k] / dt;
      }
    }
    comm->forward_comm();
    for (int i = 0; i < nall; i++)
      for (int k = 0; k < 3; k++) f[i][k] = t[i][k] = 0.0;
    pair->elastic_step_forces(f, t);
    if (force->newton_pair) comm->reverse_comm();
    for (int i = 0; i < nlocal; i++)
      for (int k = 0; k < 3; k++) {
        double *fi = &fplus[(size_t) i * 6];
        if (sign > 0) {
          fi[k] = f[i][k], fi[3 + k] = t[i][k];
        } else {    // K d = -dF/de
          fi[k] = -(fi[k] - f[i][k]) / (2.0 * eps);
          fi[3 + k] = -(fi[3 + k] - t[i][k]) / (2.0 * eps);
        }
      }
  }
  if (eps == 0.0) std::fill(fplus.begin(), fplus.end(), 0.0);

  // K_y y in slots and free rows, then r = B^T K_y y
  std::fill(kx.begin(), kx.end(), 0.0);
  std::vector<double> buf(nF + nG + nZ + 1, 0.0), sum(nF + nG + nZ + 1, 0.0);
  for (int i = 0; i < nlocal; i++) {
    const double *fi = &fplus[(size_t) i * 6];
    double *dst = nullptr;
    if (role[i] == ROLE_FREE) dst = &kx[(size_t) i * ndof];
    if (role[i] == ROLE_FIT) dst = &buf[(size_t) slot[i] * ndof];
    if (role[i] == ROLE_GHOST) dst = &buf[nF + (size_t) slot[i] * ndof];
    if (!dst) continue;
    for (int k = 0; k < dim; k++) dst[k] = fi[k];
    if (dim == 2)
      dst[2] = fi[5];
    else
      for (int k = 0; k < 3; k++) dst[3 + k] = fi[3 + k];
  }
  // K_c of the owned nodes from the held elements: outside Z B is the identity, Z's forces
  // are summed over their owners with the slots'
  std::vector<double> &Kc = dt_work_f;
  if (lwfe) demfem_wfe_force(lwfe, U1.data(), Kc.data(), nullptr);
  for (int l = 0, j = 0; l < nowned; l++) {
    const int z = zslot[l];
    if (z >= 0)
      std::copy_n(&Kc[(size_t) l * ndof], ndof, &buf[nF + nG + (size_t) z * ndof]);
    else
      std::copy_n(&Kc[(size_t) l * ndof], ndof, &kx[on + (size_t) j++ * ndof]);
  }
  MPI_Allreduce(buf.data(), sum.data(), (int) (nF + nG + nZ), MPI_DOUBLE, MPI_SUM, world);
  if (demfem_coupling_pullback(cpl, sum.data(), sum.data() + nF, sum.data() + nF + nG,
                               kx.data() + dt_offset_fit(), kx.data() + oz, &err))
    zone_error("critical time step: pull-back", err.message);
  for (int j = 0; j < nown_out; j++)
    for (int d = 0; d < ndof; d++)
      if (row_hold[(size_t) int_rows[j] * ndof + d] != HOLD_NONE)
        kx[on + (size_t) j * ndof + d] = 0.0;
  for (size_t z = 0; z < znode.size(); z++)
    for (int d = 0; d < ndof; d++)
      if (row_hold[(size_t) zrow[z] * ndof + d] != HOLD_NONE) kx[oz + z * ndof + d] = 0.0;
}

/* ----------------------------------------------------------------------
   Lanczos on C = K M^-1 (force space, inner product r.M^-1 s): the largest
   Ritz value theta and its residual bound rho; lambda_max of M^-1 K is
   estimated as theta + rho, dt_crit = 2 / sqrt(lambda ftm2v)
------------------------------------------------------------------------- */

std::string FixDEMFEM::estimate_critical_dt()
{
  const double start = MPI_Wtime();
  const int nlocal = atom->nlocal;
  const size_t n = dt_offset_zone() + znode.size() * ndof;

  // the state the differences perturb, restored at the end
  DtState s0;
  s0.x.resize((size_t) 3 * nlocal);
  std::vector<double> v0(s0.x.size()), w0(s0.x.size()), f0(s0.x.size()), t0v(s0.x.size());
  double rmin = INFINITY;
  for (int i = 0; i < nlocal; i++) {
    for (int k = 0; k < 3; k++) {
      s0.x[3 * i + k] = atom->x[i][k];
      v0[3 * i + k] = atom->v[i][k];
      w0[3 * i + k] = atom->omega[i][k];
      f0[3 * i + k] = atom->f[i][k];
      t0v[3 * i + k] = atom->torque[i][k];
    }
    if (role[i] >= ROLE_FREE) rmin = std::min(rmin, atom->radius[i]);
  }
  MPI_Allreduce(&rmin, &s0.rmin, 1, MPI_DOUBLE, MPI_MIN, world);
  dt_work_u.assign(Floc.size(), 0.0);
  dt_work_f.assign(Floc.size(), 0.0);

  // start: deterministic components on every free DOF, keyed by the particles' reference
  // positions and the node numbers (not by atom IDs, which depend on the rank count)
  std::vector<double> vk(n, 0.0), pk(n), vprev(n, 0.0), wk(n), qk(n);
  std::vector<double> fitbuf((size_t) nfit * ndof + 1, 0.0);
  for (int i = 0; i < nlocal; i++) {
    if (role[i] != ROLE_FREE && role[i] != ROLE_FIT) continue;
    const double key = 0.7548776662 * pa[i][PA_X] + 0.5698402910 * pa[i][PA_X + 1] +
        0.4301597090 * pa[i][PA_X + 2];
    double *dst = (role[i] == ROLE_FREE) ? &vk[(size_t) i * ndof] : &fitbuf[(size_t) slot[i] * ndof];
    for (int d = 0; d < ndof; d++) dst[d] = start_value(key * ndof + d);
  }
  MPI_Allreduce(fitbuf.data(), vk.data() + dt_offset_fit(), nfit * ndof, MPI_DOUBLE, MPI_SUM, world);
  auto start_node = [&](int r, double *dst) {    // (stored row r; keyed by its node's DOFs)
    if (row_role[r] == DEMFEM_NODE_PRESCRIBED) return;
    for (int d = 0; d < ndof; d++) {
      const size_t k = (size_t) stored_node(r) * ndof + d;
      if (row_hold[(size_t) r * ndof + d] == HOLD_NONE) dst[d] = start_value(-1.0 - (double) k);
    }
  };
  for (int j = 0; j < nown_out; j++)
    start_node(int_rows[j], &vk[dt_offset_node() + (size_t) j * ndof]);
  for (size_t z = 0; z < znode.size(); z++)
    start_node(zrow[z], &vk[dt_offset_zone() + z * ndof]);
  std::string why;
  bool ok = dt_mass_solve(vk, pk, why);
  double nrm = ok ? std::sqrt(dt_dot(vk, pk)) : 0.0;

  std::vector<double> alpha, beta, thetas;
  double theta = 0.0, rho = 0.0, beta_k = 0.0;
  dt_lanczos_iter = 0;
  for (int it = 0; it < LANCZOS_MAXIT && nrm > 0.0; it++) {
    dt_lanczos_iter++;
    for (size_t k = 0; k < n; k++) vk[k] /= nrm, pk[k] /= nrm;
    dt_stiffness(pk, wk, s0);
    const double a = dt_dot(pk, wk);
    for (size_t k = 0; k < n; k++) wk[k] -= a * vk[k] + beta_k * vprev[k];
    if (!(ok = dt_mass_solve(wk, qk, why))) break;
    beta_k = std::sqrt(std::max(dt_dot(wk, qk), 0.0));
    alpha.push_back(a);
    theta = tridiag_max_eig(alpha, beta);
    rho = beta_k * std::fabs(tridiag_last_component(alpha, beta, theta));
    beta.push_back(beta_k);
    thetas.push_back(theta);
    if (it + 1 >= LANCZOS_MINIT && rho <= LANCZOS_TOL * theta &&
        theta - thetas[it - LANCZOS_WINDOW] <= rho)
      break;
    vprev.swap(vk);
    vk.swap(wk);
    pk.swap(qk);
    nrm = beta_k;
  }

  for (int i = 0; i < nlocal; i++)
    for (int k = 0; k < 3; k++) {
      atom->x[i][k] = s0.x[3 * i + k];
      atom->v[i][k] = v0[3 * i + k];
      atom->omega[i][k] = w0[3 * i + k];
      atom->f[i][k] = f0[3 * i + k];
      atom->torque[i][k] = t0v[3 * i + k];
    }
  comm->forward_comm();
  std::vector<double>().swap(dt_work_u);    // (clear keeps the storage)
  std::vector<double>().swap(dt_work_f);

  const double lam = (theta + rho) * force->ftm2v;
  dt_crit = (ok && lam > 0.0) ? 2.0 / std::sqrt(lam) : INFINITY;
  dt_crit_resid = (theta > 0.0) ? rho / theta : 0.0;
  dt_crit_cost = MPI_Wtime() - start;
  return ok ? std::string() : why;
}

/* ----------------------------------------------------------------------
   at every run: estimate once (the roles are set), then compare
------------------------------------------------------------------------- */

void FixDEMFEM::check_critical_dt()
{
  if (update->whichflag == 2) return;
  if (dt_crit == 0.0) {
    const std::string why = estimate_critical_dt();
    if (!why.empty()) {
      // the estimate is advice: a mass solve that fails on its vectors (a consistent M_eff
      // whose conjugate gradients stall just above their 1e-14 target) must not stop the run
      if (comm->me == 0)
        error->warning(FLERR, "Fix demfem {}: the critical time step of the coupled system "
                       "could not be estimated, the timestep is not checked: {}", id, why);
      return;
    }
    if (comm->me == 0)
      utils::logmesg(lmp, "Fix demfem {}: coupled critical time step {:.6g} (mass {}; Lanczos on "
                     "M_eff^-1 K, {} iterations, residual {:.1e}; {:.3g} s)\n", id, dt_crit,
                     mass_option == DEMFEM_MASS_CONSISTENT ? "consistent" : "lumped",
                     dt_lanczos_iter, dt_crit_resid, dt_crit_cost);
  }
  if (update->dt > dt_crit && comm->me == 0)
    error->warning(FLERR, "Fix demfem {}: timestep {} exceeds the estimated critical time step "
                   "{:.6g} of the coupled system (mass {}): velocity Verlet is unstable there; "
                   "reduce the timestep below {:.6g}{}", id, update->dt, dt_crit,
                   mass_option == DEMFEM_MASS_CONSISTENT ? "consistent" : "lumped", dt_crit,
                   mass_option == DEMFEM_MASS_LUMPED ? ", or use mass consistent" : "");
}
