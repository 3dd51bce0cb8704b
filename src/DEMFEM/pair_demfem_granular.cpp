// clang-format off
/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: pair style demfem/granular.

   A thin adapter: argument parsing, neighbor list and history bookkeeping,
   energy/virial tallies and MPI reductions are done here; the contact laws
   are the C11 inline functions of core/demfem_contact.h.  The history and
   fix neigh/history handling follow LAMMPS pair granular (29Sep2021).
------------------------------------------------------------------------- */

#include "pair_demfem_granular.h"

#include "fix_demfem.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix.h"
#include "fix_dummy.h"
#include "fix_neigh_history.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neigh_request.h"
#include "neighbor.h"
#include "update.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

#define DEMFEM_HIST_ID "NEIGH_HISTORY_DEMFEM_GRANULAR"
#define DEMFEM_DUMMY_ID "NEIGH_HISTORY_DEMFEM_GRANULAR_DUMMY"
#define DEMFEM_STATE_ID "DEMFEM_GRANULAR_STATE"
#define DEMFEM_STATE_STYLE "DEMFEM/GRANULAR/STATE"

// weight of the contact i-j: fix demfem's segment weight, or the core's contact weight of the
// two atoms' weights, 1 without a weight vector
inline double PairDEMFEMGranular::contact_weight(const double *weight, int i, int j) const
{
  if (segment_fix) return segment_fix->segment_weight(i, j);
  return weight ? demfem_contact_weight(weight[i], weight[j]) : 1.0;
}

/* ----------------------------------------------------------------------
   internal fix that carries the pair's accumulated totals (dissipated work, bonds broken)
   through restart files as global fix state.  Pair::write_restart() runs on rank 0 only,
   before any hook on the other ranks, so it cannot sum the per-rank accumulators; a fix's
   write_restart() is called on every rank (Modify::write_restart), so the sum is taken
   there.  The style is registered into modify->fix_map by the pair's constructor (it is
   not a user command); the fix is created by init_style(), so that after read_restart the
   stored state is handed to it by Modify::add_fix() (as for fix neigh/history).
------------------------------------------------------------------------- */

namespace LAMMPS_NS {
class FixDEMFEMGranularState : public Fix {
 public:
  FixDEMFEMGranularState(LAMMPS *lmp, int narg, char **arg) : Fix(lmp, narg, arg)
  {
    restart_global = 1;
  }
  int setmask() override { return 0; }
  void write_restart(FILE *fp) override
  {
    double loc[2] = {0.0, 0.0}, tot[2] = {0.0, 0.0};
    if (pair) {
      loc[0] = pair->dissipated;
      loc[1] = pair->nbroken_local;
    }
    MPI_Allreduce(loc, tot, 2, MPI_DOUBLE, MPI_SUM, world);
    if (comm->me == 0) {
      int size = 2 * sizeof(double);
      fwrite(&size, sizeof(int), 1, fp);
      fwrite(tot, sizeof(double), 2, fp);
    }
  }
  void restart(char *buf) override
  {
    memcpy(values, buf, 2 * sizeof(double));
    restored = 1;
  }
  PairDEMFEMGranular *pair = nullptr;
  int restored = 0;
  double values[2] = {0.0, 0.0};
};
}    // namespace LAMMPS_NS

static Fix *demfem_state_creator(LAMMPS *lmp, int narg, char **arg)
{
  return new FixDEMFEMGranularState(lmp, narg, arg);
}

/* ---------------------------------------------------------------------- */

PairDEMFEMGranular::PairDEMFEMGranular(LAMMPS *lmp) : Pair(lmp)
{
  single_enable = 1;
  no_virial_fdotr_compute = 1;
  centroidstressflag = CENTROID_NOTAVAIL;
  finitecutflag = 1;
  restartinfo = 1;

  single_extra = 12;
  svector = new double[single_extra];

  nextra = 3;
  pvector = new double[nextra];
  for (int k = 0; k < nextra; k++) pvector[k] = 0.0;

  neighprev = 0;
  params = nullptr;
  np1 = 0;
  cutoff_type = nullptr;
  Emod = poiss = nullptr;
  ktnull = nullptr;
  onerad_dynamic = onerad_frozen = maxrad_dynamic = maxrad_frozen = nullptr;

  dt = update->dt;
  use_history = 0;
  size_history = 0;
  demfem_contact_layout_make(nullptr, 0, 0, &layout, nullptr);    // no history
  beyond_contact = 0;
  nondefault_history_transfer = 0;
  legacy_history = 0;
  gran_legacy = 0;
  dissipation_flag = 1;
  uniform = 0;

  weight_index = -1;
  segment_fix = nullptr;
  bond_enabled = 0;
  bond_tol = 0.0;
  bond_step = -1;
  bond_pending = 0;
  bond_maxgap = 0.0;

  dissipated = 0.0;
  nbonds_local = 0.0;
  nbroken_local = 0.0;
  cutoff_global = -1.0;

  fix_history = nullptr;
  fix_dummy = (FixDummy *) modify->add_fix(std::string(DEMFEM_DUMMY_ID) + " all DUMMY");
  // (re)register the internal state fix; overwritten every time, so that a plugin loaded
  // again never leaves a stale creator behind
  (*modify->fix_map)[DEMFEM_STATE_STYLE] = &demfem_state_creator;
  fix_state = nullptr;
}

/* ---------------------------------------------------------------------- */

PairDEMFEMGranular::~PairDEMFEMGranular()
{
  delete[] svector;
  delete[] pvector;

  if (!fix_history) modify->delete_fix(DEMFEM_DUMMY_ID);
  else modify->delete_fix(DEMFEM_HIST_ID);
  if (fix_state && modify->find_fix(DEMFEM_STATE_ID) >= 0) modify->delete_fix(DEMFEM_STATE_ID);

  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(cutoff_type);
    memory->destroy(Emod);
    memory->destroy(poiss);
    memory->destroy(ktnull);
    delete[] params;
    delete[] onerad_dynamic;
    delete[] onerad_frozen;
    delete[] maxrad_dynamic;
    delete[] maxrad_frozen;
  }
}

/* ----------------------------------------------------------------------
   compute: pick a specialised loop when all type pairs use the same models
------------------------------------------------------------------------- */

void PairDEMFEMGranular::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);

  if (bond_pending && (bond_step < 0 || update->ntimestep >= bond_step)) do_bonding();

  if (dissipation_flag) dispatch_normal<1>(eflag);
  else dispatch_normal<0>(eflag);
}

template <int D> void PairDEMFEMGranular::dispatch_normal(int eflag)
{
  if (!uniform || gran_legacy) {
    eval<-1, -1, -1, -1, D>(eflag);
    return;
  }
  switch (params[atom->ntypes + 2].normal) {    // type pair 1 1
    case DEMFEM_NORMAL_HOOKE: dispatch_tang<D, DEMFEM_NORMAL_HOOKE>(eflag); break;
    default: dispatch_tang<D, DEMFEM_NORMAL_HERTZ>(eflag); break;    // hertz and hertz/material
  }
}

template <int D, int NORMAL> void PairDEMFEMGranular::dispatch_tang(int eflag)
{
  switch (params[atom->ntypes + 2].tangential) {
    case DEMFEM_TANGENTIAL_LINEAR_NOHISTORY:
      dispatch_roll<D, NORMAL, DEMFEM_TANGENTIAL_LINEAR_NOHISTORY>(eflag); break;
    case DEMFEM_TANGENTIAL_LINEAR_HISTORY:
      dispatch_roll<D, NORMAL, DEMFEM_TANGENTIAL_LINEAR_HISTORY>(eflag); break;
    default: dispatch_roll<D, NORMAL, DEMFEM_TANGENTIAL_MINDLIN>(eflag); break;
  }
}

template <int D, int NORMAL, int TANG> void PairDEMFEMGranular::dispatch_roll(int eflag)
{
  if (params[atom->ntypes + 2].rolling == DEMFEM_ROLLING_NONE)
    dispatch_twist<D, NORMAL, TANG, DEMFEM_ROLLING_NONE>(eflag);
  else
    dispatch_twist<D, NORMAL, TANG, DEMFEM_ROLLING_SDS>(eflag);
}

template <int D, int NORMAL, int TANG, int ROLL> void PairDEMFEMGranular::dispatch_twist(int eflag)
{
  switch (params[atom->ntypes + 2].twisting) {
    case DEMFEM_TWISTING_NONE: eval<NORMAL, TANG, ROLL, DEMFEM_TWISTING_NONE, D>(eflag); break;
    case DEMFEM_TWISTING_SDS: eval<NORMAL, TANG, ROLL, DEMFEM_TWISTING_SDS, D>(eflag); break;
    default: eval<NORMAL, TANG, ROLL, DEMFEM_TWISTING_MARSHALL, D>(eflag); break;
  }
}

/* ----------------------------------------------------------------------
   the force loop; template arguments < 0 mean "read the model from params"
------------------------------------------------------------------------- */

template <int NORMAL, int TANG, int ROLL, int TWIST, int DISS>
void PairDEMFEMGranular::eval(int eflag)
{
  double **x = atom->x;
  double **v = atom->v;
  double **f = atom->f;
  int *type = atom->type;
  double **omega = atom->omega;
  double **torque = atom->torque;
  double *radius = atom->radius;
  double *rmass = atom->rmass;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  const int ntp1 = atom->ntypes + 1;
  const double *weight = (weight_index >= 0) ? atom->dvector[weight_index] : nullptr;
  const int hsize = size_history;
  const int hist = use_history;
  const demfem_contact_layout L = layout;    // a local copy the compiler can keep in registers
  const int ibond = L.ioff_b;
  const double maxgap = bond_maxgap;

  const int inum = list->inum;
  const int *ilist = list->ilist;
  const int *numneigh = list->numneigh;
  int **firstneigh = list->firstneigh;
  int **firsttouch = nullptr;
  double **firsthistory = nullptr;
  if (hist) {
    firsttouch = fix_history->firstflag;
    firsthistory = fix_history->firstvalue;
  }

  double hdummy[DEMFEM_CONTACT_HIST_MAX] = {0.0};
  double diss_sum = 0.0, nbonds = 0.0, nbroken = 0.0;
  const int upd = (update->setupflag) ? 0 : 1;
  const double dtl = dt;

  for (int ii = 0; ii < inum; ii++) {
    const int i = ilist[ii];
    const int itype = type[i];
    const double xtmp = x[i][0];
    const double ytmp = x[i][1];
    const double ztmp = x[i][2];
    const double radi = radius[i];
    int *touch = hist ? firsttouch[i] : nullptr;
    double *allhistory = hist ? firsthistory[i] : nullptr;
    const int *jlist = firstneigh[i];
    const int jnum = numneigh[i];
    const demfem_contact_params *prow = params + itype * ntp1;

    for (int jj = 0; jj < jnum; jj++) {
      int j = jlist[jj];
      j &= NEIGHMASK;
      // a fresh contact record per pair, so that the compiler can keep it in registers
      demfem_contact c;
      c.dt = dtl;
      c.update = upd;
      c.maxgap = maxgap;
      c.track = DISS;

      const double delx = xtmp - x[j][0];
      const double dely = ytmp - x[j][1];
      const double delz = ztmp - x[j][2];
      const int jtype = type[j];
      const double rsq = delx * delx + dely * dely + delz * delz;
      const double radj = radius[j];
      const double radsum = radi + radj;
      double *h = hist ? &allhistory[hsize * jj] : hdummy;
      const bool bonded = (ibond >= 0) && (h[ibond] == 1.0);

      const demfem_contact_params *p = prow + jtype;
      if (!bonded && !(rsq < radsum * radsum)) {
        // a pair that did not touch at the previous step has a zero history already (fix
        // neigh/history zeroes new pairs; a contact that opens is zeroed here), so only a
        // contact that just opened needs work
        if (hist && touch[jj]) {
          if (DISS && c.update) {
            // a contact that just opened: the energy left in its springs is lost, and the
            // last boundary term of the damping work
            const double w0 = contact_weight(weight, i, j);
            const double r0 = sqrt(rsq);
            c.n[0] = delx / r0;
            c.n[1] = dely / r0;
            c.n[2] = delz / r0;
            c.vr[0] = v[i][0] - v[j][0];
            c.vr[1] = v[i][1] - v[j][1];
            c.vr[2] = v[i][2] - v[j][2];
            c.wi = omega[i];
            c.wj = omega[j];
            c.radi = radi;
            c.radj = radj;
            c.meff = rmass[i] * rmass[j] / (rmass[i] + rmass[j]);
            if (mask[i] & freeze_group_bit) c.meff = rmass[j];
            if (mask[j] & freeze_group_bit) c.meff = rmass[i];
            c.r = sqrt(rsq);
            diss_sum += ((newton_pair || j < nlocal) ? 1.0 : 0.5) * w0 *
                ((L.ioff_d >= 0) ? demfem_contact_open(&c, h + L.ioff_d, L.diss_rt)
                                 : demfem_contact_release(p, &c, h, L) +
                     demfem_contact_open_damping(p, &c));
          }
          touch[jj] = 0;
          for (int k = 0; k < hsize; k++) h[k] = 0.0;
        }
        continue;
      }

      const double r = sqrt(rsq);
      const double rinv = 1.0 / r;
      c.n[0] = delx * rinv;
      c.n[1] = dely * rinv;
      c.n[2] = delz * rinv;
      c.del[0] = delx;
      c.del[1] = dely;
      c.del[2] = delz;
      c.r = r;
      c.radi = radi;
      c.radj = radj;
      c.vr[0] = v[i][0] - v[j][0];
      c.vr[1] = v[i][1] - v[j][1];
      c.vr[2] = v[i][2] - v[j][2];
      c.wi = omega[i];
      c.wj = omega[j];
      {
        const double mi = rmass[i], mj = rmass[j];
        double meff = mi * mj / (mi + mj);
        if (mask[i] & freeze_group_bit) meff = mj;
        if (mask[j] & freeze_group_bit) meff = mi;
        c.meff = meff;
      }
      c.first = hist ? (touch[jj] == 0) : 0;
      if (hist) touch[jj] = 1;

      // In the specialised loops (uniform models, no gran/legacy) a tangential model with
      // history means ioff_d >= 0 whenever DISS: fix the bookkeeping at compile time
      if (NORMAL < 0 && gran_legacy)
        demfem_contact_eval_gran(p, &c, h, p->normal != DEMFEM_NORMAL_HOOKE);
      else
      {
        demfem_contact_models m;
        m.normal = NORMAL >= 0 ? NORMAL : p->normal;
        m.damping = p->damping;
        m.tangential = TANG >= 0 ? TANG : p->tangential;
        m.rolling = ROLL >= 0 ? ROLL : p->rolling;
        m.twisting = TWIST >= 0 ? TWIST : p->twisting;
        demfem_contact_eval_mode(p, &c, h, &L, m, (DISS && NORMAL >= 0 && TANG > 0) ? 1 : -1);
      }

      const double w = contact_weight(weight, i, j);
      const double fx = w * c.f[0];
      const double fy = w * c.f[1];
      const double fz = w * c.f[2];
      const double tor1 = w * c.tor[0];
      const double tor2 = w * c.tor[1];
      const double tor3 = w * c.tor[2];

      f[i][0] += fx;
      f[i][1] += fy;
      f[i][2] += fz;
      torque[i][0] -= c.dist_i * tor1;
      torque[i][1] -= c.dist_i * tor2;
      torque[i][2] -= c.dist_i * tor3;
      const int twist_on = (TWIST > 0) || (TWIST < 0 && p->twisting != DEMFEM_TWISTING_NONE) ||
          (ibond >= 0);
      const int roll_on = (ROLL > 0) || (ROLL < 0 && p->rolling != DEMFEM_ROLLING_NONE) ||
          (ibond >= 0);
      if (twist_on) {
        torque[i][0] += w * c.ttw[0];
        torque[i][1] += w * c.ttw[1];
        torque[i][2] += w * c.ttw[2];
      }
      if (roll_on) {
        torque[i][0] += w * c.troll[0];
        torque[i][1] += w * c.troll[1];
        torque[i][2] += w * c.troll[2];
      }

      const double share = (newton_pair || j < nlocal) ? 1.0 : 0.5;
      if (newton_pair || j < nlocal) {
        f[j][0] -= fx;
        f[j][1] -= fy;
        f[j][2] -= fz;
        torque[j][0] -= c.dist_j * tor1;
        torque[j][1] -= c.dist_j * tor2;
        torque[j][2] -= c.dist_j * tor3;
        if (twist_on) {
          torque[j][0] -= w * c.ttw[0];
          torque[j][1] -= w * c.ttw[1];
          torque[j][2] -= w * c.ttw[2];
        }
        if (roll_on) {
          torque[j][0] -= w * c.troll[0];
          torque[j][1] -= w * c.troll[1];
          torque[j][2] -= w * c.troll[2];
        }
      }

      if (DISS && c.update) diss_sum += share * w * c.dissipated;
      if (ibond >= 0) {
        if (h[ibond] == 1.0) nbonds += share;
        if (c.broke) nbroken += share;
      }

      if (evflag) ev_tally_xyz(i, j, nlocal, newton_pair, eflag ? w * c.energy : 0.0, 0.0,
                               fx, fy, fz, delx, dely, delz);
    }
  }

  dissipated += diss_sum;
  nbroken_local += nbroken;
  nbonds_local = nbonds;
  pvector[0] = dissipated;
  pvector[1] = nbonds_local;
  pvector[2] = nbroken_local;
}

/* ----------------------------------------------------------------------
   before each run (after every fix's init, so after fix demfem has set the
   weights): a weight vector that is zero on every atom scales every contact
   away, which is almost certainly a missing setting, not an intent
------------------------------------------------------------------------- */

void PairDEMFEMGranular::setup()
{
  if (weight_index < 0) return;
  const double *w = atom->dvector[weight_index];
  double wmax = 0.0, wmax_all = 0.0;
  for (int i = 0; i < atom->nlocal; i++) wmax = std::max(wmax, std::fabs(w[i]));
  MPI_Allreduce(&wmax, &wmax_all, 1, MPI_DOUBLE, MPI_MAX, world);
  if (wmax_all == 0.0 && atom->natoms > 0 && comm->me == 0)
    error->warning(FLERR, "Pair demfem/granular: weight d_{} is zero on every atom, so every "
                   "contact force is zero; set it (fix demfem does) or drop the weight keyword",
                   weight_name);
}

/* ----------------------------------------------------------------------
   bond all pairs with p->bond and gap r - (R_i+R_j) <= bond_tol
------------------------------------------------------------------------- */

void PairDEMFEMGranular::do_bonding()
{
  bond_pending = 0;
  const int ioff_b = layout.ioff_b;
  if (!use_history || ioff_b < 0) return;

  double **x = atom->x;
  int *type = atom->type;
  double *radius = atom->radius;
  const double *weight = (weight_index >= 0) ? atom->dvector[weight_index] : nullptr;
  const int nlocal = atom->nlocal;
  const int newton_pair = force->newton_pair;
  double nb = 0.0;

  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    int *touch = fix_history->firstflag[i];
    double *allhistory = fix_history->firstvalue[i];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const demfem_contact_params &p = P(type[i], type[j]);
      if (!p.bond) continue;
      const double delx = x[i][0] - x[j][0];
      const double dely = x[i][1] - x[j][1];
      const double delz = x[i][2] - x[j][2];
      const double r = sqrt(delx * delx + dely * dely + delz * delz);
      const double radsum = radius[i] + radius[j];
      double *h = &allhistory[size_history * jj];
      if (r - radsum <= bond_tol && h[ioff_b] != 1.0) {
        if (r < radsum && !update->setupflag) {
          // bonding mid-run: the elastic energy of the ordinary contact disappears
          double hc[DEMFEM_CONTACT_HIST_MAX];
          for (int k = 0; k < size_history; k++) hc[k] = h[k];
          hc[ioff_b] = 0.0;
          demfem_contact c;
          c.n[0] = delx / r;
          c.n[1] = dely / r;
          c.n[2] = delz / r;
          c.del[0] = delx;
          c.del[1] = dely;
          c.del[2] = delz;
          c.r = r;
          c.radi = radius[i];
          c.radj = radius[j];
          c.vr[0] = atom->v[i][0] - atom->v[j][0];
          c.vr[1] = atom->v[i][1] - atom->v[j][1];
          c.vr[2] = atom->v[i][2] - atom->v[j][2];
          c.wi = atom->omega[i];
          c.wj = atom->omega[j];
          c.meff = atom->rmass[i] * atom->rmass[j] / (atom->rmass[i] + atom->rmass[j]);
          c.dt = dt;
          c.update = 0;
          c.first = 0;
          c.maxgap = 0.0;
          c.track = 0;
          demfem_contact_eval(&p, &c, hc, &layout);
          const double w = contact_weight(weight, i, j);
          dissipated += ((newton_pair || j < nlocal) ? 1.0 : 0.5) * w * c.energy;
        }
        for (int k = 0; k < size_history; k++) h[k] = 0.0;
        h[ioff_b] = 1.0;
        h[ioff_b + 1] = radsum - r;
        touch[jj] = 1;
        nb += (newton_pair || j < nlocal) ? 1.0 : 0.5;
      }
    }
  }
  double all = 0.0;
  MPI_Allreduce(&nb, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  if (comm->me == 0) {
    if (all < 0.5)
      error->warning(FLERR, "Pair demfem/granular: bond tolerance {} bonded no contacts", bond_tol);
    else
      utils::logmesg(lmp, "pair demfem/granular: bonded {} contacts (tolerance {})\n",
                     (bigint) (all + 0.5), bond_tol);
  }
}

/* ---------------------------------------------------------------------- */

void PairDEMFEMGranular::allocate()
{
  allocated = 1;
  int n = atom->ntypes;

  memory->create(setflag, n + 1, n + 1, "pair:setflag");
  for (int i = 1; i <= n; i++)
    for (int j = i; j <= n; j++) setflag[i][j] = 0;
  memory->create(cutsq, n + 1, n + 1, "pair:cutsq");
  memory->create(cutoff_type, n + 1, n + 1, "pair:cutoff_type");
  memory->create(Emod, n + 1, n + 1, "pair:Emod");
  memory->create(poiss, n + 1, n + 1, "pair:poiss");
  memory->create(ktnull, n + 1, n + 1, "pair:ktnull");
  np1 = n + 1;
  params = new demfem_contact_params[(n + 1) * (n + 1)];
  memset(params, 0, sizeof(demfem_contact_params) * (n + 1) * (n + 1));
  for (int i = 0; i <= n; i++)
    for (int j = 0; j <= n; j++) {
      cutoff_type[i][j] = -1.0;
      Emod[i][j] = poiss[i][j] = 0.0;
      ktnull[i][j] = 0;
    }

  onerad_dynamic = new double[n + 1];
  onerad_frozen = new double[n + 1];
  maxrad_dynamic = new double[n + 1];
  maxrad_frozen = new double[n + 1];
}

/* ----------------------------------------------------------------------
   pair_style demfem/granular [cutoff] [weight name] [bond/tol d] [bond/at N|setup]
                              [history/legacy yes|no]
------------------------------------------------------------------------- */

void PairDEMFEMGranular::settings(int narg, char **arg)
{
  cutoff_global = -1.0;
  weight_name.clear();
  bond_tol = 0.0;
  bond_step = -1;
  legacy_history = 0;
  gran_legacy = 0;
  dissipation_flag = 1;

  int iarg = 0;
  // a leading number is the cutoff (signs included, so that "-1.0" is a bad cutoff and not
  // an unknown keyword)
  if (narg > 0 && utils::is_double(arg[0])) {
    cutoff_global = utils::numeric(FLERR, arg[0], false, lmp);
    if (cutoff_global <= 0.0)
      error->all(FLERR, "Pair demfem/granular: cutoff must be > 0, got {}", arg[0]);
    iarg = 1;
  }
  while (iarg < narg) {
    if (strcmp(arg[iarg], "weight") == 0) {
      if (iarg + 1 >= narg) error->all(FLERR, "Pair demfem/granular: weight needs a name");
      weight_name = arg[iarg + 1];
      if (utils::strmatch(weight_name, "^d_")) weight_name = weight_name.substr(2);
      iarg += 2;
    } else if (strcmp(arg[iarg], "bond/tol") == 0) {
      if (iarg + 1 >= narg) error->all(FLERR, "Pair demfem/granular: bond/tol needs a value");
      bond_tol = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      if (bond_tol < 0.0)
        error->all(FLERR, "Pair demfem/granular: bond/tol must be >= 0, got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "bond/at") == 0) {
      if (iarg + 1 >= narg)
        error->all(FLERR, "Pair demfem/granular: bond/at needs a timestep or 'setup'");
      if (strcmp(arg[iarg + 1], "setup") == 0) bond_step = -1;
      else {
        bond_step = utils::bnumeric(FLERR, arg[iarg + 1], false, lmp);
        if (bond_step < 0)
          error->all(FLERR, "Pair demfem/granular: bond/at step must be >= 0, got {}",
                     arg[iarg + 1]);
      }
      iarg += 2;
    } else if (strcmp(arg[iarg], "history/legacy") == 0) {
      if (iarg + 1 >= narg)
        error->all(FLERR, "Pair demfem/granular: history/legacy needs yes or no");
      if (strcmp(arg[iarg + 1], "yes") == 0) legacy_history = 1;
      else if (strcmp(arg[iarg + 1], "no") == 0) legacy_history = 0;
      else error->all(FLERR, "Pair demfem/granular: history/legacy needs yes or no");
      iarg += 2;
    } else if (strcmp(arg[iarg], "dissipation") == 0) {
      if (iarg + 1 >= narg) error->all(FLERR, "Pair demfem/granular: dissipation needs yes or no");
      if (strcmp(arg[iarg + 1], "yes") == 0) dissipation_flag = 1;
      else if (strcmp(arg[iarg + 1], "no") == 0) dissipation_flag = 0;
      else error->all(FLERR, "Pair demfem/granular: dissipation needs yes or no");
      iarg += 2;
    } else if (strcmp(arg[iarg], "gran/legacy") == 0) {
      if (iarg + 1 >= narg) error->all(FLERR, "Pair demfem/granular: gran/legacy needs yes or no");
      if (strcmp(arg[iarg + 1], "yes") == 0) gran_legacy = 1;
      else if (strcmp(arg[iarg + 1], "no") == 0) gran_legacy = 0;
      else error->all(FLERR, "Pair demfem/granular: gran/legacy needs yes or no");
      iarg += 2;
    } else
      error->all(FLERR, "Pair demfem/granular: unknown pair_style keyword '{}'", arg[iarg]);
  }
  bond_pending = 1;
}

/* ----------------------------------------------------------------------
   pair_coeff I J normal-model ... [damping m] tangential m ... [rolling m ...]
              [twisting m ...] [limit_damping] [cutoff c]
              [bond kbn kbt kbr kbtw gamma_b [break fn ft mr mt]]
------------------------------------------------------------------------- */

void PairDEMFEMGranular::coeff(int narg, char **arg)
{
  if (narg < 2) error->all(FLERR, "Incorrect args for pair coefficients");
  if (!allocated) allocate();

  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);

  demfem_contact_params one;
  memset(&one, 0, sizeof(one));
  one.normal = -1;
  one.tangential = -1;
  one.damping = DEMFEM_DAMPING_VISCOELASTIC;
  one.rolling = DEMFEM_ROLLING_NONE;
  one.twisting = DEMFEM_TWISTING_NONE;
  double E = 0.0, nu = 0.0, cutoff_one = -1.0;
  int kt_is_null = 0;

  auto need = [&](int iarg, int n, const char *what) {
    if (iarg + n >= narg)
      error->all(FLERR, "Pair demfem/granular: pair_coeff {} needs {} value(s)", what, n);
  };
  auto num = [&](int iarg, const char *what, bool nonneg) {
    double val = utils::numeric(FLERR, arg[iarg], false, lmp);
    if (nonneg && val < 0.0)
      error->all(FLERR, "Pair demfem/granular: {} must be >= 0, got {}", what, val);
    return val;
  };

  int iarg = 2;
  while (iarg < narg) {
    if (strcmp(arg[iarg], "hooke") == 0 || strcmp(arg[iarg], "hertz") == 0) {
      need(iarg, 2, arg[iarg]);
      one.normal = (strcmp(arg[iarg], "hooke") == 0) ? DEMFEM_NORMAL_HOOKE : DEMFEM_NORMAL_HERTZ;
      one.kn = num(iarg + 1, "normal stiffness kn", true);
      one.damp_n = num(iarg + 2, "normal damping", true);
      iarg += 3;
    } else if (strcmp(arg[iarg], "hertz/material") == 0) {
      need(iarg, 3, arg[iarg]);
      one.normal = DEMFEM_NORMAL_HERTZ_MATERIAL;
      E = num(iarg + 1, "Young's modulus E", true);
      one.damp_n = num(iarg + 2, "normal damping", true);
      nu = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      if (nu >= 0.5 || nu <= -1.0)
        error->all(FLERR, "Pair demfem/granular: Poisson ratio must be in (-1, 0.5), got {}", nu);
      if (E <= 0.0)
        error->all(FLERR, "Pair demfem/granular: Young's modulus must be > 0, got {}",
                   arg[iarg + 1]);
      iarg += 4;
    } else if (strcmp(arg[iarg], "damping") == 0) {
      need(iarg, 1, "damping");
      const char *m = arg[iarg + 1];
      if (strcmp(m, "velocity") == 0) one.damping = DEMFEM_DAMPING_VELOCITY;
      else if (strcmp(m, "mass_velocity") == 0) one.damping = DEMFEM_DAMPING_MASS_VELOCITY;
      else if (strcmp(m, "viscoelastic") == 0) one.damping = DEMFEM_DAMPING_VISCOELASTIC;
      else if (strcmp(m, "tsuji") == 0) one.damping = DEMFEM_DAMPING_TSUJI;
      else if (strcmp(m, "coeff_restitution") == 0) one.damping = DEMFEM_DAMPING_COEFF_RESTITUTION;
      else error->all(FLERR, "Pair demfem/granular: unknown damping model '{}'", m);
      iarg += 2;
    } else if (strcmp(arg[iarg], "tangential") == 0) {
      need(iarg, 1, "tangential");
      const char *m = arg[iarg + 1];
      if (strcmp(m, "linear_nohistory") == 0) {
        need(iarg, 3, "tangential linear_nohistory");
        one.tangential = DEMFEM_TANGENTIAL_LINEAR_NOHISTORY;
        one.kt = 0.0;
        one.damp_t = num(iarg + 2, "tangential damping", true);
        one.mu_t = num(iarg + 3, "friction coefficient", true);
        iarg += 4;
      } else if (strcmp(m, "linear_history") == 0 || strcmp(m, "mindlin") == 0) {
        need(iarg, 4, "tangential");
        one.tangential = (strcmp(m, "mindlin") == 0) ? DEMFEM_TANGENTIAL_MINDLIN
                                                     : DEMFEM_TANGENTIAL_LINEAR_HISTORY;
        if (one.tangential == DEMFEM_TANGENTIAL_MINDLIN && strcmp(arg[iarg + 2], "NULL") == 0) {
          kt_is_null = 1;
          one.kt = 0.0;
        } else
          one.kt = num(iarg + 2, "tangential stiffness kt", true);
        one.damp_t = num(iarg + 3, "tangential damping", true);
        one.mu_t = num(iarg + 4, "friction coefficient", true);
        iarg += 5;
      } else
        error->all(FLERR, "Pair demfem/granular: unknown tangential model '{}'", m);
    } else if (strcmp(arg[iarg], "rolling") == 0) {
      need(iarg, 1, "rolling");
      if (strcmp(arg[iarg + 1], "none") == 0) {
        one.rolling = DEMFEM_ROLLING_NONE;
        iarg += 2;
      } else if (strcmp(arg[iarg + 1], "sds") == 0) {
        need(iarg, 4, "rolling sds");
        one.rolling = DEMFEM_ROLLING_SDS;
        one.kr = num(iarg + 2, "rolling stiffness", true);
        one.damp_r = num(iarg + 3, "rolling damping", true);
        one.mu_r = num(iarg + 4, "rolling friction coefficient", true);
        iarg += 5;
      } else
        error->all(FLERR, "Pair demfem/granular: unknown rolling model '{}'", arg[iarg + 1]);
    } else if (strcmp(arg[iarg], "twisting") == 0) {
      need(iarg, 1, "twisting");
      if (strcmp(arg[iarg + 1], "none") == 0) {
        one.twisting = DEMFEM_TWISTING_NONE;
        iarg += 2;
      } else if (strcmp(arg[iarg + 1], "marshall") == 0) {
        one.twisting = DEMFEM_TWISTING_MARSHALL;
        iarg += 2;
      } else if (strcmp(arg[iarg + 1], "sds") == 0) {
        need(iarg, 4, "twisting sds");
        one.twisting = DEMFEM_TWISTING_SDS;
        one.ktw = num(iarg + 2, "twisting stiffness", true);
        one.damp_tw = num(iarg + 3, "twisting damping", true);
        one.mu_tw = num(iarg + 4, "twisting friction coefficient", true);
        iarg += 5;
      } else
        error->all(FLERR, "Pair demfem/granular: unknown twisting model '{}'", arg[iarg + 1]);
    } else if (strcmp(arg[iarg], "cutoff") == 0) {
      need(iarg, 1, "cutoff");
      cutoff_one = num(iarg + 1, "cutoff", false);
      if (cutoff_one <= 0.0)
        error->all(FLERR, "Pair demfem/granular: cutoff must be > 0, got {}", arg[iarg + 1]);
      iarg += 2;
    } else if (strcmp(arg[iarg], "limit_damping") == 0) {
      one.limit_damping = 1;
      iarg += 1;
    } else if (strcmp(arg[iarg], "bond") == 0) {
      need(iarg, 5, "bond");
      one.bond = 1;
      one.bkn = num(iarg + 1, "bond normal stiffness", true);
      one.bkt = num(iarg + 2, "bond tangential stiffness", true);
      one.bkr = num(iarg + 3, "bond rolling stiffness", true);
      one.bktw = num(iarg + 4, "bond twisting stiffness", true);
      one.bdamp = num(iarg + 5, "bond damping", true);
      iarg += 6;
      if (iarg < narg && strcmp(arg[iarg], "break") == 0) {
        need(iarg, 4, "bond ... break");
        one.bfn_max = num(iarg + 1, "bond normal strength", true);
        one.bft_max = num(iarg + 2, "bond shear strength", true);
        one.bmr_max = num(iarg + 3, "bond bending strength", true);
        one.bmt_max = num(iarg + 4, "bond twisting strength", true);
        iarg += 5;
      }
    } else
      error->all(FLERR, "Pair demfem/granular: unknown pair_coeff keyword '{}'", arg[iarg]);
  }

  if (one.normal < 0)
    error->all(FLERR, "Pair demfem/granular: pair_coeff needs a normal model (hooke, hertz, "
               "hertz/material)");
  if (one.tangential < 0)
    error->all(FLERR, "Pair demfem/granular: pair_coeff needs a tangential model");
  if (kt_is_null && one.normal != DEMFEM_NORMAL_HERTZ_MATERIAL)
    error->all(FLERR, "Pair demfem/granular: NULL Mindlin stiffness requires hertz/material");
  if (one.damping == DEMFEM_DAMPING_TSUJI || one.damping == DEMFEM_DAMPING_COEFF_RESTITUTION) {
    const double e = one.damp_n;
    if (!(e > 0.0 && e <= 1.0))
      error->all(FLERR, "Pair demfem/granular: coefficient of restitution must be in (0,1], "
                 "got {}", e);
    one.damp_n = (one.damping == DEMFEM_DAMPING_TSUJI) ? demfem_contact_tsuji_alpha(e)
                                                       : demfem_contact_restitution_eta(e);
  }
  if (one.tangential != DEMFEM_TANGENTIAL_LINEAR_NOHISTORY && !kt_is_null && one.kt <= 0.0)
    error->all(FLERR, "Pair demfem/granular: tangential stiffness must be > 0, got {}", one.kt);
  if (one.rolling == DEMFEM_ROLLING_SDS && one.kr <= 0.0)
    error->all(FLERR, "Pair demfem/granular: rolling stiffness must be > 0, got {}", one.kr);
  if (one.twisting == DEMFEM_TWISTING_SDS && one.ktw <= 0.0)
    error->all(FLERR, "Pair demfem/granular: twisting stiffness must be > 0, got {}", one.ktw);
  if (one.twisting == DEMFEM_TWISTING_MARSHALL &&
      one.tangential == DEMFEM_TANGENTIAL_LINEAR_NOHISTORY)
    error->all(FLERR, "Pair demfem/granular: twisting marshall needs a tangential history model");

  int count = 0;
  for (int i = ilo; i <= ihi; i++) {
    for (int j = std::max(jlo, i); j <= jhi; j++) {
      demfem_contact_params p = one;
      if (one.normal == DEMFEM_NORMAL_HERTZ_MATERIAL) {
        Emod[i][j] = Emod[j][i] = E;
        poiss[i][j] = poiss[j][i] = nu;
        p.kn = (4.0 / 3.0) * demfem_contact_mix_E(E, E, nu, nu);
      }
      ktnull[i][j] = ktnull[j][i] = kt_is_null;
      if (kt_is_null) p.kt = 8 * demfem_contact_mix_G(E, E, nu, nu);
      P(i, j) = p;
      P(j, i) = p;
      cutoff_type[i][j] = cutoff_type[j][i] = cutoff_one;
      setflag[i][j] = 1;
      count++;
    }
  }
  if (count == 0) error->all(FLERR, "Incorrect args for pair coefficients");
}

/* ---------------------------------------------------------------------- */

void PairDEMFEMGranular::check_uniform()
{
  const int n = atom->ntypes;
  const demfem_contact_params &a = P(1, 1);
  uniform = 1;
  for (int i = 1; i <= n; i++)
    for (int j = 1; j <= n; j++) {
      const demfem_contact_params &b = P(i, j);
      if (b.normal != a.normal || b.tangential != a.tangential || b.rolling != a.rolling ||
          b.twisting != a.twisting)
        uniform = 0;
      // hooke vs hertz/hertz_material are one specialisation each
      if ((a.normal == DEMFEM_NORMAL_HOOKE) != (b.normal == DEMFEM_NORMAL_HOOKE)) uniform = 0;
    }
}

/* ---------------------------------------------------------------------- */

void PairDEMFEMGranular::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "Pair demfem/granular requires atom attributes radius, rmass, omega and "
               "torque (e.g. atom_style sphere)");
  if (comm->ghost_velocity == 0)
    error->all(FLERR, "Pair demfem/granular requires ghost atoms store velocity: use "
               "'comm_modify vel yes'");

  // weight (fix demfem's init, which follows, sets segment_fix again)
  weight_index = -1;
  segment_fix = nullptr;
  if (!weight_name.empty()) {
    int flag = -1, cols = -1;
    weight_index = atom->find_custom(weight_name.c_str(), flag, cols);
    if (weight_index < 0 || flag != 1 || cols != 0)
      error->all(FLERR, "Pair demfem/granular: weight '{}' is not a per-atom double vector; "
                 "create it with 'fix property/atom d_{} ghost yes'", weight_name, weight_name);
  }

  // history layout, one for all type pairs (type pairs not set yet are zero, no history, or
  // mixed later from set ones with the same models)
  const int n = atom->ntypes;
  demfem_error err;
  if (demfem_contact_layout_make(params, np1 * np1, dissipation_flag && !gran_legacy, &layout,
                                 &err) != DEMFEM_OK)
    error->all(FLERR, "Pair demfem/granular: {}", err.message);
  bond_enabled = (layout.ioff_b >= 0);
  size_history = layout.size;
  use_history = (size_history > 0);
  for (int m = 0; m < size_history; m++)
    hsign[m] = demfem_contact_layout_sign(&layout, m, legacy_history);
  nondefault_history_transfer = use_history ? 1 : 0;
  // fix neigh/history keeps the history of a listed pair across a neighbor-list rebuild only
  // if the pair touches at the rebuild or the pair style extends beyond contact.  Bonds act
  // beyond contact, and the dissipated-work tally needs the history of a contact that opened
  // at the rebuild step, to book its last half-step of work and its released spring energy
  // (without it, every contact that opens at a rebuild loses that work).
  beyond_contact = (bond_enabled || (use_history && dissipation_flag)) ? 1 : 0;

  if (bond_enabled) {
    bond_maxgap = 0.5 * neighbor->skin;
    if (bond_tol > bond_maxgap)
      error->all(FLERR, "Pair demfem/granular: bond/tol {} exceeds half the neighbor skin {}; "
                 "increase the skin", bond_tol, neighbor->skin);
  }

  check_uniform();
  if (gran_legacy)
    for (int i = 1; i <= n; i++)
      for (int j = i; j <= n; j++) {
        const demfem_contact_params &p = P(i, j);
        const bool hooke = p.normal == DEMFEM_NORMAL_HOOKE;
        if (p.normal == DEMFEM_NORMAL_HERTZ_MATERIAL || p.bond || p.rolling || p.twisting ||
            p.tangential != (hooke ? DEMFEM_TANGENTIAL_LINEAR_HISTORY : DEMFEM_TANGENTIAL_MINDLIN) ||
            p.damping != (hooke ? DEMFEM_DAMPING_MASS_VELOCITY : DEMFEM_DAMPING_VISCOELASTIC))
          error->all(FLERR, "Pair demfem/granular: gran/legacy yes needs 'hooke ... damping "
                     "mass_velocity tangential linear_history' or 'hertz ... damping viscoelastic "
                     "tangential mindlin' (no rolling, twisting or bonds) for every type pair");
      }

  // the neighbor request API changed in 2022; which one this LAMMPS has is read from its
  // neighbor.h at configure time (cmake/LAMMPSFeatures.cmake)
#ifdef DEMFEM_HAVE_NEIGHBOR_ADD_REQUEST
  if (use_history)
    neighbor->add_request(this, NeighConst::REQ_SIZE | NeighConst::REQ_HISTORY);
  else
    neighbor->add_request(this, NeighConst::REQ_SIZE);
#else
  int irequest = neighbor->request(this, instance_me);
  neighbor->requests[irequest]->size = 1;
  if (use_history) neighbor->requests[irequest]->history = 1;
#endif

  dt = update->dt;

  if (use_history && fix_history == nullptr) {
    fix_history = (FixNeighHistory *) modify->replace_fix(
        DEMFEM_DUMMY_ID, std::string(DEMFEM_HIST_ID) + " all NEIGH_HISTORY " +
        std::to_string(size_history), 1);
    fix_history->pair = this;
  }

  // accumulated totals in restart files (see FixDEMFEMGranularState); after read_restart
  // rank 0 takes the totals, the other ranks start from 0 (only the sum is reported)
  if (modify->find_fix(DEMFEM_STATE_ID) < 0)
    fix_state = (FixDEMFEMGranularState *) modify->add_fix(
        std::string(DEMFEM_STATE_ID) + " all " + DEMFEM_STATE_STYLE);
  else
    fix_state = (FixDEMFEMGranularState *) modify->fix[modify->find_fix(DEMFEM_STATE_ID)];
  fix_state->pair = this;
  if (fix_state->restored) {
    dissipated = (comm->me == 0) ? fix_state->values[0] : 0.0;
    nbroken_local = (comm->me == 0) ? fix_state->values[1] : 0.0;
    pvector[0] = dissipated;
    pvector[2] = nbroken_local;
    fix_state->restored = 0;
  }

  // fix freeze, fix pour/deposit radii (as pair granular)
  freeze_group_bit = 0;
  for (int ifix = 0; ifix < modify->nfix; ifix++)
    if (utils::strmatch(modify->fix[ifix]->style, "^freeze")) {
      freeze_group_bit = modify->fix[ifix]->groupbit;
      break;
    }
  for (int i = 1; i <= n; i++) {
    onerad_dynamic[i] = onerad_frozen[i] = 0.0;
    for (int ifix = 0; ifix < modify->nfix; ifix++)
      if (utils::strmatch(modify->fix[ifix]->style, "^pour") ||
          utils::strmatch(modify->fix[ifix]->style, "^deposit")) {
        int itype = i;
        double *radmax = (double *) modify->fix[ifix]->extract("radius", itype);
        if (radmax) onerad_dynamic[i] = std::max(onerad_dynamic[i], *radmax);
      }
  }
  double *radius = atom->radius;
  int *mask = atom->mask;
  int *type = atom->type;
  for (int i = 0; i < atom->nlocal; i++) {
    if (mask[i] & freeze_group_bit)
      onerad_frozen[type[i]] = std::max(onerad_frozen[type[i]], radius[i]);
    else
      onerad_dynamic[type[i]] = std::max(onerad_dynamic[type[i]], radius[i]);
  }
  MPI_Allreduce(&onerad_dynamic[1], &maxrad_dynamic[1], n, MPI_DOUBLE, MPI_MAX, world);
  MPI_Allreduce(&onerad_frozen[1], &maxrad_frozen[1], n, MPI_DOUBLE, MPI_MAX, world);
}

/* ----------------------------------------------------------------------
   mixing (documented in doc/src/pair_demfem_granular.rst):
     model identifiers must agree; hertz/material: E* from (E_i,nu_i),(E_j,nu_j);
     mindlin NULL: 8 G* from the same; everything else: geometric mean
------------------------------------------------------------------------- */

double PairDEMFEMGranular::init_one(int i, int j)
{
  if (setflag[i][j] == 0) {
    const demfem_contact_params &a = P(i, i), &b = P(j, j);
    if (!setflag[i][i] || !setflag[j][j])
      error->all(FLERR, "Pair demfem/granular: coefficients for types {} {} are not set and "
                 "cannot be mixed", i, j);
    if (a.normal != b.normal || a.damping != b.damping || a.tangential != b.tangential ||
        a.rolling != b.rolling || a.twisting != b.twisting || a.bond != b.bond ||
        a.limit_damping != b.limit_damping)
      error->all(FLERR, "Pair demfem/granular: models of types {} and {} differ, cannot mix; "
                 "set pair_coeff {} {} explicitly", i, j, i, j);
    demfem_contact_params m = a;
    auto g = [](double x, double y) { return sqrt(x * y); };
    if (a.normal == DEMFEM_NORMAL_HERTZ_MATERIAL)
      m.kn = (4.0 / 3.0) * demfem_contact_mix_E(Emod[i][i], Emod[j][j], poiss[i][i], poiss[j][j]);
    else
      m.kn = g(a.kn, b.kn);
    m.damp_n = g(a.damp_n, b.damp_n);
    if (ktnull[i][i] && ktnull[j][j])
      m.kt = 8 * demfem_contact_mix_G(Emod[i][i], Emod[j][j], poiss[i][i], poiss[j][j]);
    else
      m.kt = g(a.kt, b.kt);
    m.damp_t = g(a.damp_t, b.damp_t);
    m.mu_t = g(a.mu_t, b.mu_t);
    m.kr = g(a.kr, b.kr);
    m.damp_r = g(a.damp_r, b.damp_r);
    m.mu_r = g(a.mu_r, b.mu_r);
    m.ktw = g(a.ktw, b.ktw);
    m.damp_tw = g(a.damp_tw, b.damp_tw);
    m.mu_tw = g(a.mu_tw, b.mu_tw);
    m.bkn = g(a.bkn, b.bkn);
    m.bkt = g(a.bkt, b.bkt);
    m.bkr = g(a.bkr, b.bkr);
    m.bktw = g(a.bktw, b.bktw);
    m.bdamp = g(a.bdamp, b.bdamp);
    m.bfn_max = g(a.bfn_max, b.bfn_max);
    m.bft_max = g(a.bft_max, b.bft_max);
    m.bmr_max = g(a.bmr_max, b.bmr_max);
    m.bmt_max = g(a.bmt_max, b.bmt_max);
    P(i, j) = m;
    P(j, i) = m;
    cutoff_type[i][j] = cutoff_type[j][i] = std::max(cutoff_type[i][i], cutoff_type[j][j]);
  }
  P(j, i) = P(i, j);

  double cutoff = 0.0;
  if (cutoff_type[i][j] < 0 && cutoff_global < 0) {
    if (((maxrad_dynamic[i] > 0.0) && (maxrad_dynamic[j] > 0.0)) ||
        ((maxrad_dynamic[i] > 0.0) && (maxrad_frozen[j] > 0.0)) ||
        ((maxrad_frozen[i] > 0.0) && (maxrad_dynamic[j] > 0.0))) {
      cutoff = maxrad_dynamic[i] + maxrad_dynamic[j];
      cutoff = std::max(cutoff, maxrad_frozen[i] + maxrad_dynamic[j]);
      cutoff = std::max(cutoff, maxrad_dynamic[i] + maxrad_frozen[j]);
    } else {
      double cutmax = 0.0;
      for (int k = 1; k <= atom->ntypes; k++) {
        cutmax = std::max(cutmax, 2.0 * maxrad_dynamic[k]);
        cutmax = std::max(cutmax, 2.0 * maxrad_frozen[k]);
      }
      cutoff = cutmax;
    }
  } else if (cutoff_type[i][j] > 0) {
    cutoff = cutoff_type[i][j];
  } else if (cutoff_global > 0) {
    cutoff = cutoff_global;
  }
  return cutoff;
}

/* ---------------------------------------------------------------------- */

void PairDEMFEMGranular::write_restart(FILE *fp)
{
  write_restart_settings(fp);    // LAMMPS calls only write_restart()
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      fwrite(&setflag[i][j], sizeof(int), 1, fp);
      if (setflag[i][j]) {
        fwrite(&P(i, j), sizeof(demfem_contact_params), 1, fp);
        fwrite(&cutoff_type[i][j], sizeof(double), 1, fp);
        fwrite(&Emod[i][j], sizeof(double), 1, fp);
        fwrite(&poiss[i][j], sizeof(double), 1, fp);
        fwrite(&ktnull[i][j], sizeof(int), 1, fp);
      }
    }
}

void PairDEMFEMGranular::read_restart(FILE *fp)
{
  read_restart_settings(fp);    // LAMMPS calls only read_restart()
  allocate();
  const int me = comm->me;
  for (int i = 1; i <= atom->ntypes; i++)
    for (int j = i; j <= atom->ntypes; j++) {
      if (me == 0) utils::sfread(FLERR, &setflag[i][j], sizeof(int), 1, fp, nullptr, error);
      MPI_Bcast(&setflag[i][j], 1, MPI_INT, 0, world);
      if (setflag[i][j]) {
        if (me == 0) {
          utils::sfread(FLERR, &P(i, j), sizeof(demfem_contact_params), 1, fp, nullptr, error);
          utils::sfread(FLERR, &cutoff_type[i][j], sizeof(double), 1, fp, nullptr, error);
          utils::sfread(FLERR, &Emod[i][j], sizeof(double), 1, fp, nullptr, error);
          utils::sfread(FLERR, &poiss[i][j], sizeof(double), 1, fp, nullptr, error);
          utils::sfread(FLERR, &ktnull[i][j], sizeof(int), 1, fp, nullptr, error);
        }
        MPI_Bcast(&P(i, j), sizeof(demfem_contact_params), MPI_BYTE, 0, world);
        MPI_Bcast(&cutoff_type[i][j], 1, MPI_DOUBLE, 0, world);
        MPI_Bcast(&Emod[i][j], 1, MPI_DOUBLE, 0, world);
        MPI_Bcast(&poiss[i][j], 1, MPI_DOUBLE, 0, world);
        MPI_Bcast(&ktnull[i][j], 1, MPI_INT, 0, world);
        P(j, i) = P(i, j);
        cutoff_type[j][i] = cutoff_type[i][j];
        Emod[j][i] = Emod[i][j];
        poiss[j][i] = poiss[i][j];
        ktnull[j][i] = ktnull[i][j];
      }
    }
}

void PairDEMFEMGranular::write_restart_settings(FILE *fp)
{
  fwrite(&cutoff_global, sizeof(double), 1, fp);
  fwrite(&bond_tol, sizeof(double), 1, fp);
  fwrite(&bond_step, sizeof(bigint), 1, fp);
  fwrite(&bond_pending, sizeof(int), 1, fp);
  fwrite(&legacy_history, sizeof(int), 1, fp);
  fwrite(&gran_legacy, sizeof(int), 1, fp);
  fwrite(&dissipation_flag, sizeof(int), 1, fp);
  int len = weight_name.size();
  fwrite(&len, sizeof(int), 1, fp);
  if (len) fwrite(weight_name.c_str(), sizeof(char), len, fp);
}

void PairDEMFEMGranular::read_restart_settings(FILE *fp)
{
  int len = 0;
  const int me = comm->me;
  if (me == 0) {
    utils::sfread(FLERR, &cutoff_global, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &bond_tol, sizeof(double), 1, fp, nullptr, error);
    utils::sfread(FLERR, &bond_step, sizeof(bigint), 1, fp, nullptr, error);
    utils::sfread(FLERR, &bond_pending, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &legacy_history, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &gran_legacy, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &dissipation_flag, sizeof(int), 1, fp, nullptr, error);
    utils::sfread(FLERR, &len, sizeof(int), 1, fp, nullptr, error);
  }
  MPI_Bcast(&cutoff_global, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&bond_tol, 1, MPI_DOUBLE, 0, world);
  MPI_Bcast(&bond_step, 1, MPI_LMP_BIGINT, 0, world);
  MPI_Bcast(&bond_pending, 1, MPI_INT, 0, world);
  MPI_Bcast(&legacy_history, 1, MPI_INT, 0, world);
  MPI_Bcast(&gran_legacy, 1, MPI_INT, 0, world);
  MPI_Bcast(&dissipation_flag, 1, MPI_INT, 0, world);
  MPI_Bcast(&len, 1, MPI_INT, 0, world);
  std::string name(len, ' ');
  if (len) {
    if (me == 0) utils::sfread(FLERR, &name[0], sizeof(char), len, fp, nullptr, error);
    MPI_Bcast(&name[0], len, MPI_CHAR, 0, world);
  }
  weight_name = name;
}

/* ---------------------------------------------------------------------- */

void PairDEMFEMGranular::reset_dt()
{
  dt = update->dt;
}

/* ----------------------------------------------------------------------
   one contact (i, j) at the current state from a copy h of its history,
   which is not advanced: false if the pair does not touch (and is not bonded)
------------------------------------------------------------------------- */

bool PairDEMFEMGranular::evaluate_contact(int i, int j, int itype, int jtype, double rsq, double *h,
                                          demfem_contact &c, bool elastic)
{
  double *radius = atom->radius;
  const double radsum = radius[i] + radius[j];
  const bool bonded = (layout.ioff_b >= 0) && (h[layout.ioff_b] == 1.0);
  if (!bonded && !(rsq < radsum * radsum)) return false;

  double **x = atom->x;
  double **v = atom->v;
  const double delx = x[i][0] - x[j][0];
  const double dely = x[i][1] - x[j][1];
  const double delz = x[i][2] - x[j][2];
  const double r = sqrt(rsq);
  c.n[0] = delx / r;
  c.n[1] = dely / r;
  c.n[2] = delz / r;
  c.r = r;
  c.radi = radius[i];
  c.radj = radius[j];
  c.vr[0] = v[i][0] - v[j][0];
  c.vr[1] = v[i][1] - v[j][1];
  c.vr[2] = v[i][2] - v[j][2];
  c.wi = atom->omega[i];
  c.wj = atom->omega[j];
  const double mi = atom->rmass[i], mj = atom->rmass[j];
  c.meff = mi * mj / (mi + mj);
  if (atom->mask[i] & freeze_group_bit) c.meff = mj;
  if (atom->mask[j] & freeze_group_bit) c.meff = mi;
  c.dt = dt;
  c.update = elastic ? 1 : 0;
  c.first = 0;
  c.maxgap = bond_maxgap;
  c.track = 0;
  const demfem_contact_params *p = &P(itype, jtype);
  demfem_contact_params springs;
  if (elastic) {    // the springs alone: every dashpot off
    springs = *p;
    springs.damp_n = springs.damp_t = springs.damp_r = springs.damp_tw = springs.bdamp = 0.0;
    p = &springs;
  }
  c.del[0] = delx;
  c.del[1] = dely;
  c.del[2] = delz;
  if (gran_legacy)
    demfem_contact_eval_gran(p, &c, h, p->normal != DEMFEM_NORMAL_HOOKE);
  else
    demfem_contact_eval(p, &c, h, &layout);
  return true;
}

/* ----------------------------------------------------------------------
   every contact of the neighbor list once, unweighted, at the current state
   and with the history not advanced: fn(i, j, F), F = the force on i from j.
   A pair with a ghost j is in the lists of two ranks when newton_pair is off,
   and is visited on the rank of the smaller atom ID only.
------------------------------------------------------------------------- */

void PairDEMFEMGranular::for_each_contact(const std::function<void(int, int, const double *)> &fn)
{
  const int nlocal = atom->nlocal;
  const tagint *tag = atom->tag;
  visit_contacts(false, [&](int i, int j, const demfem_contact &c) {
    if (j >= nlocal && !force->newton_pair && tag[j] < tag[i]) return;
    fn(i, j, c.f);
  });
}

/* ----------------------------------------------------------------------
   the weighted elastic forces and torques of every contact, added to f and
   t as compute() adds them (j's share on ghosts too with newton_pair), at
   the current positions, with the history springs advanced by v dt as a
   step advances them, but on copies, and with the dashpots off.  Two calls
   with the atoms displaced by +-e d and v = +-e d / dt give the contact
   stiffness applied to d (tangential, rolling and twisting springs
   included) by central differences.
------------------------------------------------------------------------- */

void PairDEMFEMGranular::elastic_step_forces(double **f, double **t)
{
  const int nlocal = atom->nlocal;
  const double *weight = (weight_index >= 0) ? atom->dvector[weight_index] : nullptr;
  visit_contacts(true, [&](int i, int j, const demfem_contact &c) {
    const double w = contact_weight(weight, i, j);
    for (int d = 0; d < 3; d++) {
      const double ti = c.ttw[d] + c.troll[d];    // 0 for the models that are off
      f[i][d] += w * c.f[d];
      t[i][d] += w * (ti - c.dist_i * c.tor[d]);
      if (force->newton_pair || j < nlocal) {
        f[j][d] -= w * c.f[d];
        t[j][d] -= w * (ti + c.dist_j * c.tor[d]);
      }
    }
  });
}

/* ----------------------------------------------------------------------
   every pair of the neighbor list in contact, evaluated at the current state
   on a copy of its history (see evaluate_contact for `elastic`): fn(i, j, c)
------------------------------------------------------------------------- */

void PairDEMFEMGranular::visit_contacts(
    bool elastic, const std::function<void(int, int, const demfem_contact &)> &fn)
{
  if (!list) return;
  double **x = atom->x;
  const int *type = atom->type;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const int *jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      double h[DEMFEM_CONTACT_HIST_MAX] = {0.0};
      if (use_history && fix_history && fix_history->firstvalue)
        for (int k = 0; k < size_history; k++)
          h[k] = fix_history->firstvalue[i][size_history * jj + k];
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      demfem_contact c;
      if (evaluate_contact(i, j, type[i], type[j], dx * dx + dy * dy + dz * dz, h, c, elastic))
        fn(i, j, c);
    }
  }
}

/* ----------------------------------------------------------------------
   single(): force and elastic energy of one contact, history not advanced
   fforce = normal force / r; svector as pair granular:
   fs1,fs2,fs3,|fs|, fr1,fr2,fr3,|fr| (rolling force), twisting torque, delx,dely,delz
------------------------------------------------------------------------- */

double PairDEMFEMGranular::single(int i, int j, int itype, int jtype, double rsq,
                                  double /*factor_coul*/, double /*factor_lj*/, double &fforce)
{
  for (int m = 0; m < single_extra; m++) svector[m] = 0.0;
  fforce = 0.0;
  const int nall = atom->nlocal + atom->nghost;
  if ((i >= nall) || (j >= nall))
    error->all(FLERR, "Not enough atoms for pair demfem/granular single function");

  double h[DEMFEM_CONTACT_HIST_MAX] = {0.0};

  if (use_history) {
    if ((fix_history == nullptr) || (fix_history->firstvalue == nullptr))
      error->one(FLERR, "Pair demfem/granular single computation needs history");
    const int jnum = list->numneigh[i];
    const int *jlist = list->firstneigh[i];
    int found = -1;
    for (int jj = 0; jj < jnum; jj++) {
      neighprev++;
      if (neighprev >= jnum) neighprev = 0;
      if ((jlist[neighprev] & NEIGHMASK) == j) { found = neighprev; break; }
    }
    if (found >= 0) {
      for (int k = 0; k < size_history; k++)
        h[k] = fix_history->firstvalue[i][size_history * found + k];
    }
  }
  demfem_contact c;
  if (!evaluate_contact(i, j, itype, jtype, rsq, h, c)) return 0.0;
  const double delx = c.del[0], dely = c.del[1], delz = c.del[2], r = c.r;
  const double w =
      contact_weight((weight_index >= 0) ? atom->dvector[weight_index] : nullptr, i, j);

  fforce = w * c.fn / r;
  svector[0] = w * c.fs[0];
  svector[1] = w * c.fs[1];
  svector[2] = w * c.fs[2];
  svector[3] = w * sqrt(c.fs[0] * c.fs[0] + c.fs[1] * c.fs[1] + c.fs[2] * c.fs[2]);
  {
    // rolling "force" fr with troll = Reff n x fr  ->  |fr| = |troll| / Reff
    const double Reff = c.radi * c.radj / (c.radi + c.radj);
    const double tr = sqrt(c.troll[0] * c.troll[0] + c.troll[1] * c.troll[1] +
                           c.troll[2] * c.troll[2]);
    svector[4] = w * c.troll[0] / Reff;
    svector[5] = w * c.troll[1] / Reff;
    svector[6] = w * c.troll[2] / Reff;
    svector[7] = w * tr / Reff;
  }
  svector[8] = w * (c.ttw[0] * c.n[0] + c.ttw[1] * c.n[1] + c.ttw[2] * c.n[2]);
  svector[9] = delx;
  svector[10] = dely;
  svector[11] = delz;
  return w * c.energy;
}

/* ---------------------------------------------------------------------- */

void *PairDEMFEMGranular::extract(const char *str, int &dim)
{
  dim = 0;
  if (strcmp(str, "dissipated") == 0) return (void *) &dissipated;
  if (strcmp(str, "nbonds") == 0) return (void *) &nbonds_local;
  if (strcmp(str, "nbroken") == 0) return (void *) &nbroken_local;
  return nullptr;
}

/* ---------------------------------------------------------------------- */

// the history of pair (i,j) seen from j: antisymmetric entries change sign
#ifdef DEMFEM_HAVE_TRANSFER_HISTORY_IJ
void PairDEMFEMGranular::transfer_history(double *source, double *target, int, int)
#else
void PairDEMFEMGranular::transfer_history(double *source, double *target)
#endif
{
  for (int k = 0; k < size_history; k++) target[k] = hsign[k] * source[k];
}

/* ---------------------------------------------------------------------- */

double PairDEMFEMGranular::memory_usage()
{
  return 0.0;
}

#ifdef DEMFEM_HAVE_PAIR_ATOM2CUT
double PairDEMFEMGranular::atom2cut(int i)
{
  return atom->radius[i] * 2;
}

double PairDEMFEMGranular::radii2cut(double r1, double r2)
{
  return r1 + r2;
}
#endif
