/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: compute demfem/spectrum (doc/src/compute_demfem_spectrum.rst).

   Each rank bins its own atoms (or the nodes fix demfem owns there)
   on the user's line of N bins; one MPI_Allreduce of the (1 + nvalues) N
   doubles of the line completes it on every rank, which then transforms it
   (the same FFTW plan everywhere), so the array is the same on all ranks and
   does not depend on how the atoms are distributed, except for the order of
   the sums (round-off).
------------------------------------------------------------------------- */

#include "compute_demfem_spectrum.h"

#include "arg_info.h"
#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "fix.h"
#include "input.h"
#include "memory.h"
#include "modify.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include "demfem_spectrum.h"

#include <cstring>

using namespace LAMMPS_NS;

ComputeDEMFEMSpectrum::ComputeDEMFEMSpectrum(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), nbins(0), lo(0.0), hi(0.0), sp(nullptr)
{
  if (narg < 8)
    error->all(FLERR, "Compute demfem/spectrum: needs coord lo hi N value [value ...] [nodes fix-ID]");
  int nlast = narg;
  for (int iarg = 7; iarg < narg; iarg++)
    if (strcmp(arg[iarg], "nodes") == 0) {
      if (iarg + 2 != narg) error->all(FLERR, "Compute demfem/spectrum: nodes needs one fix ID, as the last keyword");
      nodes_id = arg[iarg + 1];
      nlast = iarg;
    }
  coord = parse(arg[3], true);
  lo = utils::numeric(FLERR, arg[4], false, lmp);
  hi = utils::numeric(FLERR, arg[5], false, lmp);
  nbins = utils::inumeric(FLERR, arg[6], false, lmp);
  if (!(lo < hi)) error->all(FLERR, "Compute demfem/spectrum: lo = {} must be below hi = {}", lo, hi);
  if (nbins < 2) error->all(FLERR, "Compute demfem/spectrum: N = {} bins (need at least 2)", nbins);
  for (int iarg = 7; iarg < nlast; iarg++) values.push_back(parse(arg[iarg], false));
  if (values.empty()) error->all(FLERR, "Compute demfem/spectrum: no value to transform");
  if (nodes_id.empty()) {
    resolve(coord);
    for (auto &v : values) resolve(v);
  }

  const int nv = (int) values.size();
  demfem_error err;
  if (demfem_spectrum_create(nbins, lo, hi, nv, &sp, &err))
    error->all(FLERR, "Compute demfem/spectrum: {}", err.message);
  array_flag = 1;
  size_array_rows = demfem_spectrum_nk(sp);
  size_array_cols = 1 + nv;
  extarray = 0;
  memory->create(array, size_array_rows, size_array_cols, "demfem/spectrum:array");
  energy.assign((size_t) size_array_rows * nv, 0.0);
  point.assign(nv, 0.0);
}

ComputeDEMFEMSpectrum::~ComputeDEMFEMSpectrum()
{
  demfem_spectrum_destroy(sp);
  memory->destroy(array);
}

/* ----------------------------------------------------------------------
   atoms: coord x|y|z (current position) or a per-atom c_/f_/v_ quantity;
          values vx|vy|vz or c_/f_/v_.
   nodes: coord x|y|z (reference position); values ux|uy|uz|vx|vy|vz.
------------------------------------------------------------------------- */

ComputeDEMFEMSpectrum::Source ComputeDEMFEMSpectrum::parse(const std::string &arg, bool is_coord)
{
  Source s{arg, POSITION, 0, "", -1};
  const bool nodes = !nodes_id.empty();
  const char *what = is_coord ? "coordinate" : "value";
  if (arg.size() == 2 && arg[1] >= 'x' && arg[1] <= 'z' && (arg[0] == 'v' || (nodes && arg[0] == 'u'))) {
    s.kind = (arg[0] == 'v') ? VELOCITY : DISPLACEMENT;
    s.index = arg[1] - 'x';
  } else if (arg.size() == 1 && arg[0] >= 'x' && arg[0] <= 'z') {
    s.kind = POSITION;
    s.index = arg[0] - 'x';
  } else if (!nodes) {
    ArgInfo info(arg, ArgInfo::COMPUTE | ArgInfo::FIX | ArgInfo::VARIABLE);
    if (info.get_type() == ArgInfo::NONE || info.get_type() == ArgInfo::UNKNOWN || info.get_dim() > 1)
      error->all(FLERR, "Compute demfem/spectrum: unknown {} {} (x, y, z, vx, vy, vz, c_ID, c_ID[i], f_ID, "
                 "f_ID[i] or v_name)", what, arg);
    s.kind = info.get_type() == ArgInfo::COMPUTE ? COMPUTE : info.get_type() == ArgInfo::FIX ? FIX : VARIABLE;
    s.index = info.get_index1();
    s.id = info.get_name();
    if (s.kind == VARIABLE && info.get_dim() != 0)
      error->all(FLERR, "Compute demfem/spectrum: {} {}: a variable takes no index", what, arg);
  } else {
    error->all(FLERR, "Compute demfem/spectrum: unknown {} {} with nodes (coordinate x, y or z; values ux, uy, "
               "uz, vx, vy, vz)", what, arg);
  }
  if (is_coord && (s.kind == VELOCITY || s.kind == DISPLACEMENT))
    error->all(FLERR, "Compute demfem/spectrum: {} is a value, not a coordinate", arg);
  if (!is_coord && s.kind == POSITION)
    error->all(FLERR, "Compute demfem/spectrum: {} is a coordinate, not a value", arg);
  if (s.kind <= DISPLACEMENT && s.index == 2 && domain->dimension == 2)
    error->all(FLERR, "Compute demfem/spectrum: {} in a 2d simulation", arg);
  return s;
}

// a compute or fix that a source names must give per-atom values, and a column exactly when
// it gives an array (Compute and Fix have the same flags)
template <typename Style>
static void check_peratom(Error *error, const Style *style, const char *kind, const std::string &id,
                          int index, const std::string &arg)
{
  if (!style->peratom_flag)
    error->all(FLERR, "Compute demfem/spectrum: {} {} has no per-atom values", kind, id);
  if (index == 0 && style->size_peratom_cols)
    error->all(FLERR, "Compute demfem/spectrum: {} {} has a per-atom array: give a column, {}[i]",
               kind, id, arg);
  if (index > 0 && index > style->size_peratom_cols)
    error->all(FLERR, "Compute demfem/spectrum: {}: {} {} has {} per-atom columns", arg, kind, id,
               style->size_peratom_cols);
}

// find the compute, fix or variable of a per-atom source and check it gives per-atom values
void ComputeDEMFEMSpectrum::resolve(Source &s)
{
  if (s.kind == COMPUTE) {
    s.where = modify->find_compute(s.id);
    if (s.where < 0) error->all(FLERR, "Compute demfem/spectrum: compute ID {} of {} does not exist", s.id, s.arg);
    check_peratom(error, modify->compute[s.where], "compute", s.id, s.index, s.arg);
  } else if (s.kind == FIX) {
    s.where = modify->find_fix(s.id);
    if (s.where < 0) error->all(FLERR, "Compute demfem/spectrum: fix ID {} of {} does not exist", s.id, s.arg);
    check_peratom(error, modify->fix[s.where], "fix", s.id, s.index, s.arg);
  } else if (s.kind == VARIABLE) {
    s.where = input->variable->find(s.id.c_str());
    if (s.where < 0) error->all(FLERR, "Compute demfem/spectrum: variable {} does not exist", s.id);
    if (!input->variable->atomstyle(s.where))
      error->all(FLERR, "Compute demfem/spectrum: variable {} is not atom-style", s.id);
  }
}

void ComputeDEMFEMSpectrum::init()
{
  if (nodes_id.empty()) {
    resolve(coord);
    for (auto &v : values) resolve(v);
    return;
  }
  const int ifix = modify->find_fix(nodes_id);
  if (ifix < 0) error->all(FLERR, "Compute demfem/spectrum: nodes fix ID {} does not exist", nodes_id);
  if (strcmp(modify->fix[ifix]->style, "demfem") != 0)
    error->all(FLERR, "Compute demfem/spectrum: nodes fix {} is fix {}, not fix demfem", nodes_id,
               modify->fix[ifix]->style);
}

/* ---------------------------------------------------------------------- */

void ComputeDEMFEMSpectrum::compute_array()
{
  invoked_array = update->ntimestep;
  demfem_spectrum_clear(sp);
  if (nodes_id.empty())
    bin_atoms();
  else
    bin_nodes();
  MPI_Allreduce(MPI_IN_PLACE, demfem_spectrum_line(sp), demfem_spectrum_line_size(sp), MPI_DOUBLE, MPI_SUM, world);
  demfem_error err;
  if (demfem_spectrum_energy(sp, energy.data(), &err))
    error->all(FLERR, "Compute demfem/spectrum {}: {}", id, err.message);
  const int nv = (int) values.size();
  for (int j = 0; j < size_array_rows; j++) {
    array[j][0] = demfem_spectrum_wavenumber(sp, j);
    for (int v = 0; v < nv; v++) array[j][1 + v] = energy[(size_t) j * nv + v];
  }
}

void ComputeDEMFEMSpectrum::fill(const Source &s, int k, int nlocal)
{
  double *out = buffer.data() + (size_t) k * nlocal;
  const int col = s.index - 1;
  if (s.kind == POSITION || s.kind == VELOCITY) {
    double **xv = (s.kind == POSITION) ? atom->x : atom->v;
    for (int i = 0; i < nlocal; i++) out[i] = xv[i][s.index];
  } else if (s.kind == COMPUTE) {
    Compute *c = modify->compute[s.where];
    if (!(c->invoked_flag & Compute::INVOKED_PERATOM)) {
      c->compute_peratom();
      c->invoked_flag |= Compute::INVOKED_PERATOM;
    }
    for (int i = 0; i < nlocal; i++) out[i] = col < 0 ? c->vector_atom[i] : c->array_atom[i][col];
  } else if (s.kind == FIX) {
    Fix *f = modify->fix[s.where];
    if (update->ntimestep % f->peratom_freq)
      error->all(FLERR, "Compute demfem/spectrum: fix {} of {} is not computed at this step", s.id, s.arg);
    for (int i = 0; i < nlocal; i++) out[i] = col < 0 ? f->vector_atom[i] : f->array_atom[i][col];
  } else {
    input->variable->compute_atom(s.where, igroup, out, 1, 0);
  }
}

void ComputeDEMFEMSpectrum::bin_atoms()
{
  const int nlocal = atom->nlocal, nv = (int) values.size();
  buffer.resize((size_t) (1 + nv) * nlocal);
  fill(coord, 0, nlocal);
  for (int v = 0; v < nv; v++) fill(values[v], 1 + v, nlocal);
  const int *mask = atom->mask;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double m = atom->rmass ? atom->rmass[i] : atom->mass[atom->type[i]];
    for (int v = 0; v < nv; v++) point[v] = buffer[(size_t) (1 + v) * nlocal + i];
    demfem_spectrum_add(sp, buffer[i], m, point.data());
  }
}

// each rank bins the nodes fix demfem owns there (during a run only the owners' nodal state is
// current); before the fix has partitioned its mesh it has no nodal state (and no masses)
void ComputeDEMFEMSpectrum::bin_nodes()
{
  Fix *f = modify->fix[modify->find_fix(nodes_id)];
  int dimout = 0;
  const int *owned = (const int *) f->extract("owned_nodes", dimout);
  if (!owned) return;
  const int ndof = *(int *) f->extract("ndof", dimout);
  const int nowned = *(int *) f->extract("num_owned", dimout);
  // the stored rows of the reference positions, the nodal state and the masses begin with the
  // owned nodes
  const double *X = (const double *) f->extract("coords", dimout);
  const double *U = (const double *) f->extract("displacement", dimout);
  const double *V = (const double *) f->extract("velocity", dimout);
  const double *M = (const double *) f->extract("mass", dimout);
  const int dim = domain->dimension, nv = (int) values.size();
  for (int l = 0; l < nowned; l++) {
    for (int v = 0; v < nv; v++)
      point[v] = (values[v].kind == VELOCITY ? V : U)[(size_t) l * ndof + values[v].index];
    demfem_spectrum_add(sp, X[(size_t) l * dim + coord.index], M[(size_t) l * ndof],
                        point.data());
  }
}

double ComputeDEMFEMSpectrum::memory_usage()
{
  return sizeof(double) * ((double) size_array_rows * size_array_cols + energy.size() + buffer.size() +
                           (double) demfem_spectrum_line_size(sp));
}
