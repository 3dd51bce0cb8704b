/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem -- construction, the LAMMPS hooks,
   velocity Verlet of the free particles and free nodes, energies and the
   global outputs.  See fix_demfem.h for the other files of the class.

   Parallel scheme (doc/src/demfem_formulation.rst, section 13): the
   continuum is distributed (owner computes, fix_demfem_dist.cpp); the
   coupling zone is replicated on the ranks that touch it (zcomm).  The ghost
   and fit particles own one "slot" each in global arrays, assigned once by
   sorted atom ID.  Every step each of those ranks writes the slots of the
   atoms it owns and the forces of the zone's nodes it owns, MPI_Allreduce
   (SUM) over zcomm completes the arrays (each entry has exactly one nonzero
   contributor, so the sum is exact), each applies the coupling operators
   and updates the zone redundantly (bitwise the same on all of them), and
   writes back only its own atoms.
------------------------------------------------------------------------- */

#include "fix_demfem.h"

#include "atom.h"
#include "citeme.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "exceptions.h"
#include "force.h"
#include "group.h"
#include "input.h"
#include "memory.h"
#include "modify.h"
#include "pair.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include "pair_demfem_granular.h"

#include "demfem_coupling.h"
#include "demfem_held.h"
#include "demfem_locate.h"
#include "demfem_mesh.h"
#include "demfem_partition.h"
#include "demfem_weighted_fe.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
constexpr int NVEC = 15;
constexpr int NARRCOL = 22;

const char cite_fix_demfem[] =
    "fix demfem command: Regueiro, IMECE2007-42717 (2007)\n\n"
    "@inproceedings{Regueiro2007,\n"
    " author = {R. A. Regueiro},\n"
    " title = {Coupling Particle to Continuum Regions of Particulate Materials},\n"
    " booktitle = {Proceedings of the ASME 2007 International Mechanical Engineering Congress "
    "and Exposition (IMECE2007)},\n"
    " publisher = {ASME},\n"
    " year = 2007,\n"
    " note = {Paper IMECE2007-42717}\n"
    "}\n\n";
}    // namespace

/* ---------------------------------------------------------------------- */

FixDEMFEM::FixDEMFEM(LAMMPS *lmp, int narg, char **arg) try :
    Fix(lmp, narg, arg), mesh(nullptr), mesh_given(0), loc(nullptr), cpl(nullptr),
    held(nullptr), part(nullptr), lmesh(nullptr), lwfe(nullptr), pa(nullptr), role(nullptr),
    slot(nullptr), band_mesh(nullptr), band_loc(nullptr)
{
  if (lmp->citeme) lmp->citeme->add(cite_fix_demfem);
  if (narg < 4) error->all(FLERR, "Illegal fix demfem command: too few arguments");
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "Fix demfem requires atom style sphere (per-atom radius, rmass, omega and "
               "torque); the current atom style is {}", atom->atom_style);

  dim = domain->dimension;
  ndof = (dim == 2) ? 3 : 6;
  nfit = nghost = nprescribed = nfree = 0;
  weight_index = -1;
  e_strain = e_ext = dissipated = ke_prev = absorbed = 0.0;
  built = restart_nodal = 0;
  nowned = nown_out = 0;
  for (int &n : elem_counts) n = 0;
  row_cache_node = -1;
  zcomm = MPI_COMM_NULL;
  zmember = zone_ranks = zone_changes = 0;
  for (double &e : e_local) e = 0.0;
  e_reduced = 0;
  restart_found_elsewhere = 0;
  dt_crit = dt_crit_resid = dt_crit_cost = 0.0;
  dt_lanczos_iter = 0;
  for (double &r : resid) r = 0.0;
  comm_mode = COMM_WEIGHT;
  // the box the reference positions are unwrapped in (set_arrays below; restart() replaces it)
  for (int k = 0; k < 6; k++) h_ref[k] = domain->h[k];
  for (int d = 0; d < 3; d++) boxlo_ref[d] = domain->boxlo[d];

  parse_args(narg, arg);

  reference_packing.measured = false;

  // fix settings
  time_integrate = 1;
  restart_global = 1;
  restart_peratom = 1;
  create_attribute = 1;
  scalar_flag = 1;
  vector_flag = 1;
  size_vector = NVEC;
  array_flag = 1;
  size_array_rows = nn;
  size_array_cols = NARRCOL;
  global_freq = 1;
  extscalar = 1;
  extvector = 0;
  extarray = 0;
  energy_global_flag = 1;
  peratom_flag = 1;
  size_peratom_cols = PA_NCOL;
  peratom_freq = 1;
  dynamic_group_allow = 0;
  comm_forward = contact_segment ? 3 : 1;    // the weights, or the reference positions
  init_local_array();

  // per-atom state: X = the unwrapped position now, theta = 0 (every atom: one that joins
  // the group later is caught by build() through its role, not by a stale X)
  FixDEMFEM::grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) FixDEMFEM::set_arrays(i);
  restart_found_elsewhere = restart_record_present();
  check_dump_mesh();
} catch (LAMMPSException &) {
  flush_output(lmp);
  throw;
}

/* ---------------------------------------------------------------------- */

FixDEMFEM::~FixDEMFEM()
{
  // the variables of the reference formulas (variables outlive fixes: clear keeps them)
  std::vector<std::string> created(xyz_ids, xyz_ids + 3);
  created.push_back(wvar.eq_id);
  for (const RefFormula &rf : prestress_var) created.push_back(rf.eq_id);
  for (const MaterialSpec &spec : materials)
    for (const RefFormula &rf : spec.var) created.push_back(rf.eq_id);
  for (const std::string &name : created) {
    if (name.empty() || input->variable->find(name.c_str()) < 0) continue;
    std::string n = name, del = "delete";
    char *args[2] = {&n[0], &del[0]};
    input->variable->set(2, args);
  }
  // (at the end of LAMMPS, force is deleted before the fixes)
  auto *pair = force ? dynamic_cast<PairDEMFEMGranular *>(force->pair_match("demfem/granular", 1))
                     : nullptr;
  if (pair) pair->forget_segment_weights(this);
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(pa);
  memory->destroy(role);
  memory->destroy(slot);
  if (zcomm != MPI_COMM_NULL) MPI_Comm_free(&zcomm);
  demfem_locator_destroy(band_loc);
  demfem_mesh_destroy(band_mesh);
  demfem_held_destroy(held);
  demfem_coupling_destroy(cpl);
  demfem_wfe_destroy(lwfe);
  demfem_mesh_destroy(lmesh);
  demfem_partition_destroy(part);
  demfem_locator_destroy(loc);
  demfem_mesh_destroy(mesh);
}

/* ---------------------------------------------------------------------- */

int FixDEMFEM::setmask()
{
  int mask = 0;
  mask |= INITIAL_INTEGRATE;
  mask |= POST_FORCE;
  mask |= PRE_FORCE;
  mask |= FINAL_INTEGRATE;
  mask |= MIN_PRE_FORCE;
  mask |= MIN_POST_FORCE;
  mask |= MIN_ENERGY;
  mask |= END_OF_STEP;
  mask |= PRE_NEIGHBOR;
  mask |= MIN_PRE_NEIGHBOR;
  return mask;
}

/* ----------------------------------------------------------------------
   the hooks that raise input errors (constructor, init, setup, min_setup,
   end_of_step, modify_param, compute_vector) flush screen and log when one
   propagates.  error->all has written the message to both, buffered; main()
   of LAMMPS 29Sep2021 then calls MPI_Barrier, MPI_Finalize and exit(1), and
   under mpirun the exit of another rank can end the job before rank 0's
   exit() flushes its files.  Flushed here, before that barrier.
------------------------------------------------------------------------- */

void FixDEMFEM::flush_output(LAMMPS *lmp)
{
  if (lmp->screen) fflush(lmp->screen);
  if (lmp->logfile) fflush(lmp->logfile);
}

/* ----------------------------------------------------------------------
   a libdemfem failure on the replicated data: the same on every rank
------------------------------------------------------------------------- */

void FixDEMFEM::lib_error(const char *what, const char *msg)
{
  error->all(FLERR, "Fix demfem: {}: {}", what, msg);
}

/* ----------------------------------------------------------------------
   an error found on some ranks only, raised on all ranks with one message:
   that of the smallest key `tag` (an atom ID, or a node or element number;
   MAXTAGINT: no error here), so that it names the same atom, node or element
   whatever the rank count; rank 0's verdict on what only it holds (the
   whole mesh, a file) passes 0.  file, line: the caller's (FLERR)
------------------------------------------------------------------------- */

void FixDEMFEM::error_at_min_tag(const char *file, int line, tagint tag, const std::string &msg)
{
  tagint first;
  MPI_Allreduce(&tag, &first, 1, MPI_LMP_TAGINT, MPI_MIN, world);
  if (first == MAXTAGINT) return;
  int mine = (tag == first) ? comm->me : comm->nprocs, owner;
  MPI_Allreduce(&mine, &owner, 1, MPI_INT, MPI_MIN, world);
  std::string text = (comm->me == owner) ? msg : std::string();
  int len = (int) text.size();
  MPI_Bcast(&len, 1, MPI_INT, owner, world);
  text.resize(len);
  MPI_Bcast(&text[0], len, MPI_CHAR, owner, world);
  error->all(file, line, text);
}

/* ---------------------------------------------------------------------- */

void FixDEMFEM::init() try
{
  if (utils::strmatch(update->integrate_style, "^respa"))
    error->all(FLERR, "Fix demfem does not support run_style respa");

  // the pair style must provide weighted contacts
  auto pair = dynamic_cast<PairDEMFEMGranular *>(force->pair_match("demfem/granular", 1));
  if (!pair)
    error->all(FLERR, "Fix demfem requires pair_style demfem/granular (with its weight keyword); "
               "the pair style is {}", force->pair_style ? force->pair_style : "none");
  const std::string &wname = pair->weight_vector_name();
  if (wname.empty())
    error->all(FLERR, "Fix demfem requires the weight keyword of pair_style demfem/granular "
               "(e.g. 'fix w all property/atom d_wdem ghost yes' and 'pair_style "
               "demfem/granular weight wdem')");
  int flag, cols;
  weight_index = atom->find_custom(wname.c_str(), flag, cols);
  if (weight_index < 0 || flag != 1 || cols != 0)
    error->all(FLERR, "Fix demfem: pair weight {} is not a per-atom double vector (fix "
               "property/atom d_{} ghost yes)", wname, wname);
  pair->use_segment_weights(contact_segment ? this : nullptr);

  if (restart_found_elsewhere && !restart_nodal)
    error->all(FLERR, "Fix demfem {}: the restart file holds the state of a fix demfem with "
               "another ID, which this fix does not continue (its reference state would be "
               "reset to the current positions); define the fix with the ID it had when the "
               "restart file was written", id);

  check_integrators();
  init_body();
  if (update->whichflag == 2 && gravity_fix)
    error->all(FLERR, "Fix demfem {}: the gravity keyword is not supported under minimize (fix "
               "gravity {} does not act during a minimization); relax under gravity with damped "
               "dynamics (the damp keyword)", id, gravity_id);

  dtv = update->dt;
  dtf = 0.5 * update->dt * force->ftm2v;

  if (!built) build();    // (the materials' formulas are evaluated at the first run)
  check_roles();
  update_zone_comm();    // (atoms may have moved between runs)
  zone_changes = 0;
  zone_ranks_range[0] = zone_ranks_range[1] = zone_ranks;
  set_pair_weights();
  apply_bc_values();
  refit_positions();
  refit_velocities();
  if (update->whichflag == 2) init_minimize();
} catch (LAMMPSException &) {
  flush_output(lmp);
  throw;
}

/* ----------------------------------------------------------------------
   error if another time-integrating fix moves atoms of the group
------------------------------------------------------------------------- */

// the number of atoms of the group that fix `other` acts on too (all ranks)
int FixDEMFEM::atoms_shared_with(const Fix *other) const
{
  const int *mask = atom->mask;
  int nboth = 0, all;
  for (int i = 0; i < atom->nlocal; i++)
    if ((mask[i] & groupbit) && (mask[i] & other->groupbit)) nboth++;
  MPI_Allreduce(&nboth, &all, 1, MPI_INT, MPI_SUM, world);
  return all;
}

void FixDEMFEM::check_integrators()
{
  for (int f = 0; f < modify->nfix; f++) {
    Fix *other = modify->fix[f];
    if (other == this || !other->time_integrate) continue;
    const int all = atoms_shared_with(other);
    if (all)
      error->all(FLERR, "Fix demfem: fix {} ({}) also integrates {} atoms of group {}; fix demfem "
                 "is the integrator of its group (particles and nodes)", other->id, other->style,
                 all, group->names[igroup]);
  }
}

/* ---------------------------------------------------------------------- */

void FixDEMFEM::setup(int vflag) try
{
  check_ghost_weights();
  setup_reference();
  check_critical_dt();
  if (absorb_gamma > 0.0) absorb_check_dt();
  post_force(vflag);
  refresh_local_array();
  if (balance_pending) report_balance();
  balance_pending = 0;
  ke_prev = (damp > 0.0) ? total_ke() : 0.0;
} catch (LAMMPSException &) {
  flush_output(lmp);
  throw;
}

/* ----------------------------------------------------------------------
   velocity Verlet, first half: kick (with damping a v) and drift of free
   particles and free nodes, then slave the ghosts and prescribed nodes
------------------------------------------------------------------------- */

void FixDEMFEM::initial_integrate(int /*vflag*/)
{
  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **torque = atom->torque;
  double *rmass = atom->rmass;
  double *radius = atom->radius;
  const int nlocal = atom->nlocal;
  const double dfac = 1.0 - damp * dtf / force->ftm2v;    // 1 - a dt/2

  for (int i = 0; i < nlocal; i++) {
    if (role[i] != ROLE_FREE && role[i] != ROLE_FIT) continue;
    const double dtfm = dtf / rmass[i];
    const double dtirot = dtf / (inertia_factor * radius[i] * radius[i] * rmass[i]);
    for (int d = 0; d < 3; d++) {
      v[i][d] = dfac * v[i][d] + dtfm * f[i][d];
      omega[i][d] = dfac * omega[i][d] + dtirot * torque[i][d];
    }
    if (dim == 2) v[i][2] = omega[i][0] = omega[i][1] = 0.0;
    for (int d = 0; d < dim; d++) x[i][d] += dtv * v[i][d];
    for (int d = 0; d < 3; d++) pa[i][PA_THETA + d] += dtv * omega[i][d];
  }

  row_cache_node = -1;
  const size_t nint = zmember ? int_nodes.size() : nown_out;    // (Z's free nodes: its ranks)
  for (size_t j = 0; j < nint; j++) {    // (free nodes: int_nodes holds no other)
    const size_t o = (size_t) int_rows[j] * ndof;
    const int *hold = &row_hold[o];
    for (int d = 0; d < ndof; d++) {
      if (hold[d] == HOLD_NONE) V[o + d] = dfac * V[o + d] + dtf * A[o + d];
      if (hold[d] != HOLD_VALUE) U[o + d] += dtv * V[o + d];
    }
  }
  apply_bc_values();
  refit_positions();    // (then the halo exchange)
  refit_velocities();
  absorb_book();
}

/* ----------------------------------------------------------------------
   accelerations: r = B^T f_y, M_eff a = r (with the held DOFs' constraint);
   written into f and torque of the free particles as m a and I alpha, so
   that both Verlet halves use f/m
------------------------------------------------------------------------- */

void FixDEMFEM::post_force(int /*vflag*/)
{
  double **f = atom->f;
  double **torque = atom->torque;
  double *rmass = atom->rmass;
  double *radius = atom->radius;
  const int nlocal = atom->nlocal;

  weight_gravity();
  if (absorb_gamma > 0.0) absorb_forces();
  pull_back(absorb_gamma > 0.0 ? absorb_fz.data() : nullptr);
  std::string why;
  if (!zone_mass_solve(fit_fx.data(), Fx.data(), fit_a.data(), A.data(), &why))
    zone_step_error("effective mass solve", why.c_str());
  row_cache_node = -1;

  for (int i = 0; i < nlocal; i++) {
    if (role[i] == ROLE_GHOST) {
      for (int d = 0; d < 3; d++) f[i][d] = torque[i][d] = 0.0;
    } else if (role[i] == ROLE_FIT) {
      const double *a = &fit_a[(size_t) slot[i] * ndof];
      const double I = inertia_factor * radius[i] * radius[i] * rmass[i];
      for (int d = 0; d < 3; d++) f[i][d] = torque[i][d] = 0.0;
      for (int d = 0; d < dim; d++) f[i][d] = rmass[i] * a[d];
      if (dim == 2)
        torque[i][2] = I * a[2];
      else
        for (int d = 0; d < 3; d++) torque[i][d] = I * a[3 + d];
    } else if (role[i] == ROLE_FREE) {
      const double w = pa[i][PA_WEIGHT];
      if (w != 1.0)
        for (int d = 0; d < 3; d++) f[i][d] /= w, torque[i][d] /= w;
    }
  }
}

/* ---------------------------------------------------------------------- */

void FixDEMFEM::final_integrate()
{
  double **v = atom->v;
  double **f = atom->f;
  double **omega = atom->omega;
  double **torque = atom->torque;
  double *rmass = atom->rmass;
  double *radius = atom->radius;
  const int nlocal = atom->nlocal;
  const double dnorm = 1.0 / (1.0 + damp * dtf / force->ftm2v);

  for (int i = 0; i < nlocal; i++) {
    if (role[i] != ROLE_FREE && role[i] != ROLE_FIT) continue;
    const double dtfm = dtf / rmass[i];
    const double dtirot = dtf / (inertia_factor * radius[i] * radius[i] * rmass[i]);
    for (int d = 0; d < 3; d++) {
      v[i][d] = (v[i][d] + dtfm * f[i][d]) * dnorm;
      omega[i][d] = (omega[i][d] + dtirot * torque[i][d]) * dnorm;
    }
    if (dim == 2) v[i][2] = omega[i][0] = omega[i][1] = 0.0;
  }
  row_cache_node = -1;
  const size_t nint = zmember ? int_nodes.size() : nown_out;
  for (size_t j = 0; j < nint; j++) {
    const size_t o = (size_t) int_rows[j] * ndof;
    const int *hold = &row_hold[o];
    for (int d = 0; d < ndof; d++)
      if (hold[d] == HOLD_NONE) V[o + d] = (V[o + d] + dtf * A[o + d]) * dnorm;
  }
  apply_bc_values();
  refit_velocities();
  absorb_book();

  if (damp > 0.0) {
    // damping power a x'.M_eff.x' = 2 a T, trapezoidal in time
    double ke = total_ke();
    dissipated += damp * update->dt * (ke_prev + ke);
    ke_prev = ke;
  }
}

/* ---------------------------------------------------------------------- */

void FixDEMFEM::reset_dt()
{
  dtv = update->dt;
  dtf = 0.5 * update->dt * force->ftm2v;
}

/* ---------------------------------------------------------------------- */

// this rank's shares of the weighted particle and of the continuum kinetic energy (owned
// nodes), before the mvv2e conversion
double FixDEMFEM::particle_ke_local() const
{
  double **v = atom->v;
  double **omega = atom->omega;
  double *rmass = atom->rmass;
  double *radius = atom->radius;
  double ke = 0.0;
  for (int i = 0; i < atom->nlocal; i++) {
    if (role[i] < ROLE_FREE) continue;
    const double I = inertia_factor * radius[i] * radius[i] * rmass[i];
    double t = rmass[i] * (v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]) +
        I * (omega[i][0] * omega[i][0] + omega[i][1] * omega[i][1] + omega[i][2] * omega[i][2]);
    ke += 0.5 * pa[i][PA_WEIGHT] * t;
  }
  return ke;
}

double FixDEMFEM::fe_ke_local() const
{
  double ke = 0.0;
  for (int l = 0; l < nowned; l++)
    for (int d = 0; d < ndof; d++) {
      const double v = V[(size_t) l * ndof + d];
      ke += Mw[(size_t) l * ndof + d] * v * v;
    }
  return 0.5 * ke;
}

// summed over the ranks: the particles', the continuum's, or both in one reduction
double FixDEMFEM::particle_ke()
{
  double ke = particle_ke_local(), all;
  MPI_Allreduce(&ke, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all * force->mvv2e;
}

double FixDEMFEM::fe_ke()
{
  double ke = fe_ke_local(), all;
  MPI_Allreduce(&ke, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all * force->mvv2e;
}

double FixDEMFEM::total_ke()
{
  double ke[2] = {particle_ke_local(), fe_ke_local()}, all[2];
  MPI_Allreduce(ke, all, 2, MPI_DOUBLE, MPI_SUM, world);
  return (all[0] + all[1]) * force->mvv2e;
}

/* ----------------------------------------------------------------------
   the pair style's weighted elastic energy of this step.  LAMMPS tallies it
   only on steps where some output asks for the potential energy; a value
   from another step would silently be wrong, so it is an error.
------------------------------------------------------------------------- */

double FixDEMFEM::pair_energy()
{
  if (update->eflag_global != update->ntimestep)
    error->all(FLERR, "Fix demfem {}: f_{}[4] and f_{}[6] (pair and total energy) are valid only "
               "on steps where LAMMPS computes the potential energy, and step {} is not one; "
               "put pe in the thermo_style (or a compute pe) that prints them, or read them on "
               "thermo steps", id, id, id, update->ntimestep);
  double ep = force->pair ? force->pair->eng_vdwl : 0.0, all;
  MPI_Allreduce(&ep, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

/* ----------------------------------------------------------------------
   fix_modify energy yes: FE strain energy (weighted) + potential of the loads
------------------------------------------------------------------------- */

double FixDEMFEM::compute_scalar()
{
  continuum_energies();
  return e_strain + e_ext + gravity_share_energy();
}

double FixDEMFEM::compute_vector(int n) try
{
  if (n == 2 || n == 4 || n == 5) continuum_energies();
  switch (n) {
    case 0: return particle_ke();
    case 1: return fe_ke();
    case 2: return e_strain;
    case 3: return pair_energy();
    case 4: return e_ext + gravity_share_energy();
    case 5: return total_ke() + e_strain + pair_energy() + e_ext + gravity_share_energy();
    case 6: return dissipated;
    case 7: return nghost;
    case 8: return nfit;
    case 9: return nprescribed;
    case 10:    // (the fit is the zone's ranks', and rank 0 is one of them)
    case 11: MPI_Bcast(resid, 2, MPI_DOUBLE, 0, world); return resid[n - 10];
    case 12: return nfree;
    case 13: return absorbed_work();
    case 14: return absorb_fine_ke();
  }
  return 0.0;
} catch (LAMMPSException &) {
  flush_output(lmp);
  throw;
}

// nodal array: Y(3) u(3) phi(3) v(3) phidot(3) f(3) role moment(3); in 2d the z components
// are 0 and the one microrotation is the z one.  Of a node at reference position Y with role
// column `code` (0 free, 1 prescribed, 2 a bc holds a DOF), from its DOFs' displacements u,
// velocities v and generalized forces f (null: zero)
void FixDEMFEM::node_row(const double *Y, int code, const double *u, const double *v,
                         const double *f, double *row) const
{
  const int nrot = ndof - dim, r0 = 3 - nrot;
  for (int c = 0; c < NARRCOL; c++) row[c] = 0.0;
  for (int d = 0; d < dim; d++) {
    row[d] = Y[d];
    if (u) row[3 + d] = u[d];
    if (v) row[9 + d] = v[d];
    if (f) row[15 + d] = f[d];
  }
  for (int r = 0; r < nrot; r++) {
    if (u) row[6 + r0 + r] = u[dim + r];
    if (v) row[12 + r0 + r] = v[dim + r];
    if (f) row[19 + r0 + r] = f[dim + r];
  }
  row[18] = code;
}

// the row of stored row r
void FixDEMFEM::stored_node_row(int r, double *row) const
{
  const size_t o = (size_t) r * ndof;
  int code = (row_role[r] == DEMFEM_NODE_PRESCRIBED) ? 1 : 0;
  for (int d = 0; d < ndof && !code; d++)
    if (row_hold[o + d] != HOLD_NONE) code = 2;
  node_row(&row_X[(size_t) r * dim], code, &U[o], &V[o], &Fx[o], row);
}

// the row of node a on every rank: its owner's, summed over the ranks (one contributor, exact);
// before the first run rank 0's (the whole mesh's reference position, a restart's state; no
// roles nor bcs yet), broadcast.  Collective
void FixDEMFEM::fetch_row(int a, double *row)
{
  if (!part) {
    if (comm->me == 0) {
      const bool rs = !restart_state.empty();
      const size_t o = (size_t) a * ndof, nd = (size_t) nn * ndof;
      node_row(demfem_mesh_coords(mesh) + (size_t) a * dim, 0,
               rs ? &restart_state[o] : nullptr, rs ? &restart_state[nd + o] : nullptr, nullptr,
               row);
    }
    MPI_Bcast(row, NARRCOL, MPI_DOUBLE, 0, world);
    return;
  }
  double mine[NARRCOL] = {0.0};
  const int r = stored_row(a);
  if (r >= 0 && r < nowned) stored_node_row(r, mine);
  MPI_Allreduce(mine, row, NARRCOL, MPI_DOUBLE, MPI_SUM, world);
}

// rows and columns out of range read as 0 (29Sep2021's library passes them on unchecked); a
// row is fetched from its owner once per change of the nodal state (all ranks read global
// arrays together, as thermo output and variables do)
double FixDEMFEM::compute_array(int a, int c)
{
  if (a < 0 || a >= nn || c < 0 || c >= NARRCOL) return 0.0;
  if (a != row_cache_node) {
    row_cache.resize(NARRCOL);
    fetch_row(a, row_cache.data());
    row_cache_node = a;
  }
  return row_cache[c];
}

/* ---------------------------------------------------------------------- */

void *FixDEMFEM::extract(const char *name, int &dimout)
{
  dimout = 1;
  // the nodal state's stored rows (owned nodes first, in the order of owned_nodes), or null
  // before the first run
  if (strcmp(name, "displacement") == 0) return part ? U.data() : nullptr;
  if (strcmp(name, "velocity") == 0) return part ? V.data() : nullptr;
  if (strcmp(name, "acceleration") == 0) return part ? A.data() : nullptr;
  if (strcmp(name, "force") == 0) return part ? Fx.data() : nullptr;
  if (strcmp(name, "mass") == 0) return part ? Mw.data() : nullptr;    // the owned nodes' rows
  if (strcmp(name, "coords") == 0) return part ? row_X.data() : nullptr;    // [rows][dim]
  // the nodes this rank owns (global ids; their state is current during a run), or null
  // before the mesh is partitioned (first run)
  if (strcmp(name, "owned_nodes") == 0) return part ? lnode.data() : nullptr;
  dimout = 0;
  if (strcmp(name, "num_owned") == 0) return &nowned;
  if (strcmp(name, "num_nodes") == 0) return &nn;
  if (strcmp(name, "ndof") == 0) return &ndof;
  return nullptr;
}
