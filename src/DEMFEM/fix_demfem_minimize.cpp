/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem -- energy minimization: the free
   FE nodal DOFs are extra global minimizer DOFs next to LAMMPS's own (the
   free particle positions).
------------------------------------------------------------------------- */

#include "fix_demfem.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "exceptions.h"
#include "group.h"
#include "min.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include "demfem_coupling.h"

#include <algorithm>
#include <cmath>

using namespace LAMMPS_NS;

/* ----------------------------------------------------------------------
   minimize (doc/src/demfem_formulation.rst, section 12).  The minimized function is Pi = thermo pe =
   sum_c w_c U_c (pair style) + int (1-w) W dV - F_ext.D (this fix, through
   fix_modify energy yes) over the generalized coordinates x = (Q, D): the
   positions of the free particles (LAMMPS's own minimizer DOFs, atom->x) and
   the free nodal DOFs without a bc (extra global DOFs, which LAMMPS keeps
   on every rank: their forces are summed from the owners at every force
   evaluation, a reduction of their number, and each rank moves the DOFs it
   stores).  Slaved DOFs are functions of x as in the dynamics,
   y = B x: before each force evaluation (min_pre_force) the prescribed nodes
   are refitted and the ghost positions set, and the ghosts' halo copies
   re-communicated (the minimizer moved the atoms and communicated before any
   fix hook runs); after it (min_post_force) the forces are pulled back,
   -dPi/dx = B^T f_y: fit particles get their generalized force, free
   particles keep the weighted contact force (not divided by w as in the
   dynamics), ghosts get 0 so that the line search does not move them, and
   the free nodes' generalized forces go into fextra (min_energy).
   Particle rotations are not minimizer DOFs (LAMMPS minimizes positions).
------------------------------------------------------------------------- */

namespace {
/* Min::dmax (min_modify dmax), the largest distance any DOF moves in one line-search step:
   the fix limits its nodal DOFs by the same bound (max_alpha) and warns when it could break
   bonds (init_minimize).  Min has no public accessor for it (29Sep2021 to 2025), so it is read
   through a pointer to member formed in a derived class, which may name the protected member:
   well defined C++.  The only access to Min's protected state. */
struct MinAccess : public Min {
  static double Min::*dmax_ptr() { return &MinAccess::dmax; }
};
double min_dmax(Min *min)
{
  return min->*MinAccess::dmax_ptr();
}
}    // namespace

void FixDEMFEM::init_minimize()
{
  const char *mstyle = update->minimize_style;
  if (!utils::strmatch(mstyle, "^cg") && !utils::strmatch(mstyle, "^sd"))
    error->all(FLERR, "Fix demfem: min_style {} is not supported; use min_style cg or sd (the "
               "free FE nodal DOFs are extra global minimizer DOFs, which LAMMPS's damped-"
               "dynamics styles fire and quickmin and the hftn style do not take)", mstyle);
  if (!thermo_energy)
    error->all(FLERR, "Fix demfem: minimize needs 'fix_modify {} energy yes': the minimized "
               "energy is thermo pe, which must include the fix's weighted FE strain energy "
               "and load potential", id);

  // velocities are not minimizer variables and minimize leaves them as they are: a moving
  // particle would feed the pair style's damping and incremental (history) springs
  double vmax = 0.0, vall;
  double **v = atom->v;
  double **omega = atom->omega;
  for (int i = 0; i < atom->nlocal; i++) {
    if (role[i] < ROLE_FREE) continue;
    for (int d = 0; d < 3; d++)
      vmax = std::max({vmax, std::fabs(v[i][d]), std::fabs(omega[i][d])});
  }
  MPI_Allreduce(&vmax, &vall, 1, MPI_DOUBLE, MPI_MAX, world);
  if (vall > 0.0 && comm->me == 0) {
    std::string zeros;
    for (int k = 0; k < dim * dim + dim; k++) zeros += " 0";
    error->warning(FLERR, "Fix demfem: particles of group {} move (largest |v| or |omega| {}): "
                   "minimize does not change velocities, and the pair style's damping and "
                   "incremental springs would see them; zero the particle and nodal velocities "
                   "first with 'fix_modify {} vaffine{}'", group->names[igroup], vall, id,
                   zeros);
  }

  // a line-search trial step moves every DOF by up to dmax; two bonded neighbours moving
  // apart open the bond by up to 2 dmax, and pair demfem/granular breaks a bond whose gap
  // exceeds half the skin, for good (history), so the minimizer would then relax another,
  // partly broken, packing
  const double dmax = min_dmax(update->minimize);
  if (dmax > 0.25 * neighbor->skin && comm->me == 0)
    error->warning(FLERR, "Fix demfem: min_modify dmax {} exceeds a quarter of the neighbor "
                   "skin {}: a line-search trial step can open a bond of pair demfem/granular "
                   "beyond half the skin and break it; use e.g. min_modify dmax {:.3g}", dmax,
                   neighbor->skin, 0.1 * neighbor->skin);

  // the extra DOFs (in mesh order: row_extra) that this rank stores, owned rows first (the
  // stored rows begin with them)
  min_extra.clear();
  min_stored.clear();
  for (size_t k = 0; k < zslot.size() * ndof; k++) {
    if (row_extra[k] < 0) continue;
    min_extra.push_back(row_extra[k]);
    min_stored.push_back(k);
  }
  nmin_owned = 0;
  for (size_t j = 0; j < min_stored.size() && min_stored[j] < (size_t) nowned * ndof; j++) nmin_owned++;
  min_U0.assign(min_stored.size(), 0.0);
  min_force.assign((size_t) nmin_dofs + 1, 0.0);
  if (comm->me == 0)
    utils::logmesg(lmp, "Fix demfem {}: minimize over the free particle positions and {} free "
                   "nodal DOFs (extra global DOFs; particle rotations are not minimized)\n", id,
                   nmin_dofs);
}

int FixDEMFEM::min_dof()
{
  return nmin_dofs;
}

// Min::setup calls the min_pre_force fixes' setup_pre_force (only in minimize)
void FixDEMFEM::setup_pre_force(int vflag)
{
  if (update->whichflag == 2)
    min_pre_force(vflag);
  else if (contact_segment)
    refresh_segment_reference();
}

void FixDEMFEM::min_setup(int vflag) try
{
  check_ghost_weights();
  setup_reference();
  min_post_force(vflag);
  if (balance_pending) report_balance();
  balance_pending = 0;
} catch (LAMMPSException &) {
  flush_output(lmp);
  throw;
}

void FixDEMFEM::min_pre_force(int /*vflag*/)
{
  refit_positions();
  comm->forward_comm();
  if (contact_segment && (neighbor->ago == 0 || update->setupflag)) refresh_segment_reference();
}

void FixDEMFEM::min_post_force(int /*vflag*/)
{
  double **f = atom->f;
  double **torque = atom->torque;
  const int nlocal = atom->nlocal;

  pull_back();
  row_cache_node = -1;
  // the extra DOFs are global: every rank needs every free node's force, from its owner
  std::fill(min_force.begin(), min_force.end(), 0.0);
  for (int j = 0; j < nmin_owned; j++) min_force[min_extra[j]] = Fx[min_stored[j]];
  MPI_Allreduce(MPI_IN_PLACE, min_force.data(), nmin_dofs, MPI_DOUBLE, MPI_SUM, world);
  for (int i = 0; i < nlocal; i++) {
    if (role[i] == ROLE_GHOST) {
      for (int d = 0; d < 3; d++) f[i][d] = torque[i][d] = 0.0;
    } else if (role[i] == ROLE_FIT) {
      const double *gf = &pa[i][PA_GF];
      for (int d = 0; d < 3; d++) f[i][d] = gf[d], torque[i][d] = gf[3 + d];
    }
  }
}

// the energy is in thermo pe already (fix_modify energy yes, checked in init): return 0
double FixDEMFEM::min_energy(double *fextra)
{
  std::copy_n(min_force.data(), nmin_dofs, fextra);
  return 0.0;
}

void FixDEMFEM::min_store()
{
  for (size_t j = 0; j < min_stored.size(); j++) min_U0[j] = U[min_stored[j]];
}

// every stored copy moves (owner, halo and Z alike: hextra is the same on every rank)
void FixDEMFEM::min_step(double alpha, double *hextra)
{
  for (size_t j = 0; j < min_stored.size(); j++)
    U[min_stored[j]] = min_U0[j] + alpha * hextra[min_extra[j]];
  row_cache_node = -1;
}

// the same limit as for the atoms, dmax (min_modify dmax), on every nodal DOF (a
// microrotation in radians)
double FixDEMFEM::max_alpha(double *hextra)
{
  double hmax = 0.0;
  for (int k = 0; k < nmin_dofs; k++) hmax = std::max(hmax, std::fabs(hextra[k]));
  const double dmax = min_dmax(update->minimize);
  return hmax > 0.0 ? dmax / hmax : 1.0e20;
}
