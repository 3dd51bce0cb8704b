/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem, the absorbing band (keyword absorb).

   Rayleigh damping of the fine-scale motion of the free particles in a band on the particle
   side of the overlap (doc/src/demfem_formulation.rst, section 10.1):

     R = 1/2 sum_alpha gamma(X_alpha) w_alpha (m |v - v^h(X)|^2 + I |omega - omega^h(X)|^2),

   v^h = sum_a N_a(X) V_a the FE interpolation of the nodal velocities (free nodes, and the
   prescribed ones, which the fit slaves to the fit particles).  v - v^h is linear in the free
   velocities xdot, s = P xdot, and the forces are -dR/dxdot = -P^T Gamma M s: -g on the
   particle's own DOFs, +N_a g on the nodes of its element, which the pull-back B^T takes on to
   the free DOFs like a ghost's force.  Their power is -2R <= 0.  A linear velocity field is
   reproduced by the fit and the interpolation, so s = 0: rigid motion and homogeneous strain
   rates are not damped.
------------------------------------------------------------------------- */

#include "fix_demfem.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "group.h"
#include "update.h"

#include "demfem_element.h"
#include "demfem_locate.h"
#include "demfem_mesh.h"
#include "demfem_partition.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

/* ----------------------------------------------------------------------
   absorb G dx dy dz s0 s1 [ramp cubic|linear|step]: gamma = G p(t), t = (X.n - s0)/(s1 - s0),
   p = t^2 (3 - 2t) (cubic, the default), t (linear) or 1 (step) on (0, 1), 0 before, 1 after;
   G = 0 is off, as without the keyword.  At the band's small gamma/omega the step's onset
   reflects little ((gamma/4 omega)^2), and in 1d damping the short waves from the band's start
   reflects less than a slow onset; in 2d the step heats its neighbourhood a little more
   (examples/coupled-wave, "Ramp shape", "Spurious heating"): cubic stays the default.
------------------------------------------------------------------------- */

void FixDEMFEM::parse_absorb(int &iarg, int narg, char **arg)
{
  if (iarg + 7 > narg)
    error->all(FLERR, "Fix demfem: absorb needs 6 values: gamma dx dy dz s0 s1");
  absorb_gamma = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
  for (int d = 0; d < 3; d++) absorb_dir[d] = utils::numeric(FLERR, arg[iarg + 2 + d], false, lmp);
  absorb_s0 = utils::numeric(FLERR, arg[iarg + 5], false, lmp);
  absorb_s1 = utils::numeric(FLERR, arg[iarg + 6], false, lmp);
  if (!(absorb_gamma >= 0.0))
    error->all(FLERR, "Fix demfem: absorb gamma must be >= 0 (1/time units; 0: off), not {}",
               absorb_gamma);
  if (dim == 2) absorb_dir[2] = 0.0;
  const double n = std::sqrt(absorb_dir[0] * absorb_dir[0] + absorb_dir[1] * absorb_dir[1] +
                             absorb_dir[2] * absorb_dir[2]);
  if (!(n > 0.0)) error->all(FLERR, "Fix demfem: absorb direction must be nonzero");
  for (double &c : absorb_dir) c /= n;
  if (!(absorb_s1 > absorb_s0))
    error->all(FLERR, "Fix demfem: absorb needs s0 < s1 (the ramp of gamma from 0 to its "
               "maximum), not s0 = {}, s1 = {}", absorb_s0, absorb_s1);
  iarg += 7;
  if (iarg < narg && strcmp(arg[iarg], "ramp") == 0) {
    if (iarg + 2 > narg) error->all(FLERR, "Fix demfem: absorb ramp needs a shape");
    const std::string shape = arg[iarg + 1];
    if (shape == "cubic")
      absorb_ramp = RAMP_CUBIC;
    else if (shape == "linear")
      absorb_ramp = RAMP_LINEAR;
    else if (shape == "step")
      absorb_ramp = RAMP_STEP;
    else
      error->all(FLERR, "Fix demfem: absorb ramp must be cubic, linear or step, not {}", shape);
    iarg += 2;
  }
}

double FixDEMFEM::absorb_gamma_at(const double *X) const
{
  const double s = X[0] * absorb_dir[0] + X[1] * absorb_dir[1] + X[2] * absorb_dir[2];
  const double t = (s - absorb_s0) / (absorb_s1 - absorb_s0);
  if (t <= 0.0) return 0.0;
  if (t >= 1.0) return absorb_gamma;
  switch (absorb_ramp) {
    case RAMP_LINEAR: return absorb_gamma * t;
    case RAMP_STEP: return absorb_gamma;
    default: return absorb_gamma * t * t * (3.0 - 2.0 * t);
  }
}

/* ----------------------------------------------------------------------
   gamma at atom i's reference point X (0: not in the band: only free and fit particles are)
------------------------------------------------------------------------- */

double FixDEMFEM::absorb_gamma_of(int i, double *X) const
{
  if (role[i] != ROLE_FREE && role[i] != ROLE_FIT) return 0.0;
  reference_in_box(i, X);
  return absorb_gamma_at(X);
}

/* ----------------------------------------------------------------------
   the band on this rank: the free particles with gamma > 0, their element of band_mesh and
   shape functions at X, located once per particle and rank (X and the roles do not change;
   absorb_setup found every band particle's element, so band_mesh holds it)
------------------------------------------------------------------------- */

void FixDEMFEM::absorb_band(std::vector<AbsorbAtom> &band)
{
  band.clear();
  const int nlocal = atom->nlocal;
  const double *rmass = atom->rmass;
  const double *radius = atom->radius;
  const tagint *tag = atom->tag;
  const auto type = (demfem_elem_type) mesh_type;
  for (int i = 0; i < nlocal; i++) {
    double X[3];
    const double gam = absorb_gamma_of(i, X);
    if (!(gam > 0.0)) continue;
    AbsorbAtom b;
    const auto known = absorb_site.find(tag[i]);
    if (known != absorb_site.end()) {
      b = known->second;
    } else {
      double xi[3];
      demfem_error err;
      if (demfem_locate(band_loc, X, &b.elem, xi, &err) != DEMFEM_OK)
        error->one(FLERR, "Fix demfem {}: atom {} of the absorbing band is not in the band's "
                   "elements: {}", id, tag[i], err.message);
      demfem_shape(type, xi, b.N, nullptr);
      absorb_zone_nodes(b);
      absorb_site[tag[i]] = b;
    }
    b.i = i;
    const double w = pa[i][PA_WEIGHT];
    b.cm = gam * w * rmass[i] / force->ftm2v;
    b.cI = b.cm * inertia_factor * radius[i] * radius[i];
    band.push_back(b);
  }
}

// the Z positions of the nodes of a band particle's element (the band's nodes are in Z; -1
// before Z is set: setup_storage sets those of the sites met by absorb_setup)
void FixDEMFEM::absorb_zone_nodes(AbsorbAtom &b) const
{
  const int32_t *conn = demfem_mesh_connectivity(band_mesh) + (size_t) b.elem * npe;
  for (int a = 0; a < npe; a++) b.zn[a] = zone_index(absorb_nodes[conn[a]]);
}

// the fine-scale velocity s = (v - v^h, omega - omega^h) of a band particle, ndof components
void FixDEMFEM::absorb_fine(const AbsorbAtom &b, double *s) const
{
  const double *v = atom->v[b.i], *omega = atom->omega[b.i];
  for (int d = 0; d < dim; d++) s[d] = v[d];
  if (dim == 2)
    s[2] = omega[2];
  else
    for (int d = 0; d < 3; d++) s[3 + d] = omega[d];
  for (int a = 0; a < npe; a++) {    // (the band's nodes are in Z: stored on its ranks)
    const double *Va = &V[(size_t) zrow[b.zn[a]] * ndof];
    for (int c = 0; c < ndof; c++) s[c] -= b.N[a] * Va[c];
  }
}

/* ----------------------------------------------------------------------
   post_force: the band's forces at the current (half-step) velocities: -g on the particles'
   force and torque, +N_a g into absorb_fz, this rank's share of the forces on Z's nodes (the
   band's nodes are in Z), which pull_back sums over the ranks with Z's FE forces.
------------------------------------------------------------------------- */

void FixDEMFEM::absorb_forces()
{
  double **f = atom->f;
  double **torque = atom->torque;
  absorb_band(absorb_list);
  std::fill(absorb_fz.begin(), absorb_fz.end(), 0.0);
  for (auto &b : absorb_list) {
    absorb_fine(b, b.s);
    for (int c = 0; c < ndof; c++) b.g[c] = (c < dim ? b.cm : b.cI) * b.s[c];
    for (int d = 0; d < dim; d++) f[b.i][d] -= b.g[d];
    if (dim == 2)
      torque[b.i][2] -= b.g[2];
    else
      for (int d = 0; d < 3; d++) torque[b.i][d] -= b.g[3 + d];
    for (int a = 0; a < npe; a++) {
      double *Fa = &absorb_fz[(size_t) b.zn[a] * ndof];
      for (int c = 0; c < ndof; c++) Fa[c] += b.N[a] * b.g[c];
    }
  }
}

/* ----------------------------------------------------------------------
   after a half kick (and the refit of the slaved velocities): the work of the band's forces
   in it, dt/2 g.(s_before + s_after)/2.  This is exactly the kinetic energy the kick's
   absorbing share removed (the change of 1/2 xdot.M xdot by a force F over a kick is
   dt/2 F.(xdot_before + xdot_after)/2, and F.xdot = -g.s for the absorbing forces).
------------------------------------------------------------------------- */

void FixDEMFEM::absorb_book()
{
  const double half_dt = 0.5 * update->dt;
  double s[6], work = 0.0;
  for (auto &b : absorb_list) {
    absorb_fine(b, s);
    for (int c = 0; c < ndof; c++) {
      work += b.g[c] * 0.5 * (b.s[c] + s[c]);
      b.s[c] = s[c];
    }
  }
  absorbed += half_dt * work;
}

// outputs: the work absorbed so far, and the fine-scale kinetic energy of the band now
double FixDEMFEM::absorbed_work()
{
  double all;
  MPI_Allreduce(&absorbed, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

double FixDEMFEM::absorb_fine_ke()
{
  double ke = 0.0, s[6], all;
  if (absorb_gamma > 0.0 && built) {
    std::vector<AbsorbAtom> band;
    absorb_band(band);
    const double *rmass = atom->rmass, *radius = atom->radius;
    for (const auto &b : band) {
      absorb_fine(b, s);
      const double m = pa[b.i][PA_WEIGHT] * rmass[b.i];
      const double I = m * inertia_factor * radius[b.i] * radius[b.i];
      for (int c = 0; c < ndof; c++) ke += 0.5 * (c < dim ? m : I) * s[c] * s[c];
    }
  }
  MPI_Allreduce(&ke, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all * force->mvv2e;
}

/* ----------------------------------------------------------------------
   at the build: the band's elements (those that hold a band particle, over all ranks, each
   from the rank that counts it) and their nodes, as a mesh of their own with its locator;
   the band's size in the log.  A band particle outside the mesh has no v^h: an error.
   Explicit in time, so warn where gamma dt is not small
------------------------------------------------------------------------- */

void FixDEMFEM::absorb_setup()
{
  absorb_site.clear();
  demfem_locator_destroy(band_loc);
  demfem_mesh_destroy(band_mesh);
  band_loc = nullptr;
  band_mesh = nullptr;
  std::vector<double> Xband, gam;
  std::vector<tagint> tags;
  for (int i = 0; i < atom->nlocal; i++) {
    double X[3];
    const double g = absorb_gamma_of(i, X);
    if (!(g > 0.0)) continue;
    Xband.insert(Xband.end(), X, X + 3);
    gam.push_back(g);
    tags.push_back(atom->tag[i]);
  }
  const std::vector<Located> at = locate_points(Xband);
  release_locator();
  std::vector<double> mine;    // this rank's band particles' elements
  tagint outside = MAXTAGINT;
  std::string msg;
  for (size_t k = 0; k < at.size(); k++) {
    if (at[k].elem >= 0) {
      mine.push_back(at[k].elem);
    } else if (tags[k] < outside) {
      const double *X = &Xband[3 * k];
      outside = tags[k];
      msg = fmt::format("Fix demfem {}: the absorbing band reaches free particles outside the "
                        "mesh (the first is atom {} at reference point ({}, {}, {}), gamma {}), "
                        "where no FE velocity is defined; extend the mesh under the whole band "
                        "or start the ramp of gamma (absorb s0) inside it",
                        id, tags[k], X[0], X[1], X[2], gam[k]);
    }
  }
  error_at_min_tag(FLERR, outside, msg);
  const int n = (int) mine.size();
  std::sort(mine.begin(), mine.end());
  mine.erase(std::unique(mine.begin(), mine.end()), mine.end());
  const std::vector<double> every = allgather(mine);
  std::vector<int> elems(every.begin(), every.end());
  std::sort(elems.begin(), elems.end());
  elems.erase(std::unique(elems.begin(), elems.end()), elems.end());
  // each element from the rank that counts it: its id, its nodes' ids and positions
  const unsigned char *counted = lmesh ? demfem_partition_elem_counted(part) : nullptr;
  const int32_t *lconn = lmesh ? demfem_mesh_connectivity(lmesh) : nullptr;
  const int W = 1 + npe * (1 + dim);
  std::vector<double> records;
  for (int e : elems) {
    const int32_t k = demfem_partition_elem_index(part, e);
    if (k < 0 || !counted[k]) continue;
    records.push_back(e);
    const int32_t *c = lconn + (size_t) k * npe;
    for (int a = 0; a < npe; a++) records.push_back(lnode[c[a]]);
    for (int a = 0; a < npe; a++)
      records.insert(records.end(), &row_X[(size_t) c[a] * dim], &row_X[(size_t) (c[a] + 1) * dim]);
  }
  const std::vector<double> band_elems = allgather(records);
  // the band's mesh: its elements in increasing id, so that a point on a shared face is found
  // in the element the whole mesh's locator gives (the lowest id)
  const std::vector<int> order = record_order(band_elems, W);
  absorb_nodes.clear();
  for (int k : order)
    for (int a = 0; a < npe; a++) absorb_nodes.push_back((int) band_elems[(size_t) k * W + 1 + a]);
  std::sort(absorb_nodes.begin(), absorb_nodes.end());
  absorb_nodes.erase(std::unique(absorb_nodes.begin(), absorb_nodes.end()), absorb_nodes.end());
  std::vector<double> bx(absorb_nodes.size() * dim + 1);
  std::vector<int32_t> bconn(elems.size() * npe + 1);
  for (size_t j = 0; j < order.size(); j++) {
    const double *r = &band_elems[(size_t) order[j] * W];
    for (int a = 0; a < npe; a++) {
      const int32_t b = (int32_t) (std::lower_bound(absorb_nodes.begin(), absorb_nodes.end(),
                                                    (int) r[1 + a]) - absorb_nodes.begin());
      bconn[j * npe + a] = b;
      std::copy_n(r + 1 + npe + a * dim, dim, &bx[(size_t) b * dim]);
    }
  }
  demfem_error err;
  if (!elems.empty() &&
      (demfem_mesh_create((demfem_elem_type) mesh_type, (int32_t) absorb_nodes.size(), bx.data(),
                          (int32_t) elems.size(), bconn.data(), &band_mesh, &err) ||
       demfem_locator_create(band_mesh, &band_loc, &err)))
    lib_error("absorbing band", err.message);
  std::vector<AbsorbAtom> band;
  absorb_band(band);    // (every band particle met: its site)
  int all;
  MPI_Allreduce(&n, &all, 1, MPI_INT, MPI_SUM, world);
  if (comm->me == 0) {
    if (all == 0)
      error->warning(FLERR, "Fix demfem {}: the absorbing band (gamma > 0 for s > {} along "
                     "({}, {}, {})) holds no free particle of group {}", id, absorb_s0,
                     absorb_dir[0], absorb_dir[1], absorb_dir[2], group->names[igroup]);
    else
      utils::logmesg(lmp, "Fix demfem {}: absorbing band: {} free particles, gamma up to {}\n",
                     id, all, absorb_gamma);
  }
}

void FixDEMFEM::absorb_check_dt()
{
  if (absorb_gamma * update->dt > ABSORB_GAMMA_DT && comm->me == 0)
    error->warning(FLERR, "Fix demfem {}: absorb gamma dt = {} exceeds {}: the absorbing "
                   "forces are explicit in time (computed from the half-step velocities) and "
                   "can become unstable; lower gamma or the time step", id,
                   absorb_gamma * update->dt, ABSORB_GAMMA_DT);
}
