/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem -- dump_mesh (VTU files), the
   local array (the nodal rows as one block), restart files (nodal state,
   and a checksum of the mesh it belongs to), and the per-atom state that
   migrates with the atoms.
------------------------------------------------------------------------- */

#include "fix_demfem.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "exceptions.h"
#include "memory.h"
#include "update.h"

#include "demfem_coupling.h"
#include "demfem_mesh.h"
#include "demfem_vtu.h"

#include <algorithm>
#include <cstring>
#include <unistd.h>

using namespace LAMMPS_NS;

namespace {
// first value of the global restart record, and of each atom's per-atom record: tells a
// DEMFEM restart record from another fix's (bumped when the layout changes)
constexpr int RESTART_MAGIC = 0x0DE3FE35;
// values before the nodal state: magic, nn, ndof, checksum (2), dissipated, measured prestress
// (set flag, mean, gradient and center: the packing it was measured on is gone after a restart),
// the box of the reference positions (h and boxlo: segment weights need the reference periods)
constexpr int RESTART_MEASURED = 7;
constexpr int RESTART_BOX = RESTART_MEASURED + FixDEMFEM::MEASURED_SIZE;
constexpr int RESTART_HEADER = RESTART_BOX + 9;
}    // namespace

/* ----------------------------------------------------------------------
   dump_mesh: the directory of the file must exist and be writable, checked
   when the fix is defined rather than at the first dump N steps later
------------------------------------------------------------------------- */

void FixDEMFEM::check_dump_mesh()
{
  if (!dump_every) return;
  int ok = 1;
  if (comm->me == 0) {
    const auto slash = dump_file.rfind('/');
    const std::string dir = (slash == std::string::npos) ? "." : dump_file.substr(0, slash + 1);
    ok = (access(dir.c_str(), W_OK | X_OK) == 0);
  }
  MPI_Bcast(&ok, 1, MPI_INT, 0, world);
  if (!ok)
    error->all(FLERR, "Fix demfem: dump_mesh {}: its directory does not exist or is not "
               "writable", dump_file);
}

/* ----------------------------------------------------------------------
   local array: the rows of the global array (node_row) copied into one
   block, each rank the nodes it owns (in increasing node number: on one
   rank row a is node a), so that dump local and compute reduce count each
   node once and no rank holds a block of the mesh's size.  No rows before
   the first run, which partitions the mesh (alloc_local_array).  LAMMPS's
   Python module returns a local array as a numpy view (lmp.numpy.
   extract_fix, LMP_STYLE_LOCAL), where it reads a global array one element
   per call.  Refreshed at the setup, after every run and minimization
   (post_run), by fix_modify node, affine and vaffine, and during a run
   every local_freq steps: by default never (a copy of every node on every
   step would cost 6.5% of the step of a 10008-node mesh, bench/python-
   nodal), fix_modify local_every N for dump local and other readers during
   a run.  An owner's rows are current during a run: no gather.  A rank
   with no rows keeps one row of storage, so the pointer it returns is
   readable.
------------------------------------------------------------------------- */

void FixDEMFEM::init_local_array()
{
  local_flag = 1;
  local_freq = MAXSMALLINT;    // no step of a run, until fix_modify local_every
  size_local_cols = size_array_cols;
  alloc_local_array(0);
}

void FixDEMFEM::alloc_local_array(int nrows)
{
  size_local_rows = nrows;
  const int nrow = std::max(nrows, 1);
  local_block.assign((size_t) nrow * size_local_cols, 0.0);
  local_rows.resize(nrow);
  for (int a = 0; a < nrow; a++) local_rows[a] = &local_block[(size_t) a * size_local_cols];
  array_local = local_rows.data();
}

void FixDEMFEM::refresh_local_array()
{
  for (int l = 0; l < size_local_rows; l++) stored_node_row(l, local_rows[l]);    // (owned rows)
}

void FixDEMFEM::post_run()
{
  refresh_local_array();
  if (comm->me == 0 && comm->nprocs > 1)
    utils::logmesg(lmp, "Fix demfem {}: the coupling zone's reductions ran on {} to {} of {} ranks "
                   "(their set changed {} times as particles migrated)\n", id,
                   zone_ranks_range[0], zone_ranks_range[1], comm->nprocs, zone_changes);
}

void FixDEMFEM::end_of_step() try
{
  const bool local = (update->ntimestep % local_freq == 0);
  const bool dump = dump_every && update->ntimestep % dump_every == 0;
  if (local || dump) refresh_local_array();
  if (dump) write_mesh(update->ntimestep);
} catch (LAMMPSException &) {
  flush_output(lmp);
  throw;
}

// the owners' rows of the global array (the local array, refreshed), their weights and the
// elements gathered to rank 0, which makes the whole mesh of them for the file (and frees it);
// a failure is raised on all ranks (an error->one would lose its message)
void FixDEMFEM::write_mesh(bigint step)
{
  std::string problem;
  const std::vector<double> rows = gather_owned(local_block.data(), size_local_cols);
  const std::vector<double> w = gather_owned(row_w.data(), 1);
  const std::vector<int32_t> conn = gather_elements();
  if (comm->me == 0) {
    std::string file = dump_file;
    auto star = file.find('*');
    if (star != std::string::npos) file.replace(star, 1, std::to_string(step));
    const int nrot = ndof - dim, r0 = 3 - nrot;
    std::vector<double> disp((size_t) nn * 3, 0.0), vel((size_t) nn * 3, 0.0),
        frc((size_t) nn * 3, 0.0), rot((size_t) nn * nrot), nrole(nn), cw(nn),
        Y((size_t) nn * dim);
    for (int a = 0; a < nn; a++) {
      const double *row = &rows[(size_t) a * size_local_cols];
      for (int d = 0; d < dim; d++) {
        Y[(size_t) a * dim + d] = row[d];
        disp[a * 3 + d] = row[3 + d];
        vel[a * 3 + d] = row[9 + d];
        frc[a * 3 + d] = row[15 + d];
      }
      for (int d = 0; d < nrot; d++) rot[(size_t) a * nrot + d] = row[6 + r0 + d];
      nrole[a] = row[18];
      cw[a] = 1.0 - w[a];    // continuum share 1 - w
    }
    demfem_vtu_field pf[6] = {{"displacement", 3, disp.data()}, {"rotation", nrot, rot.data()},
                              {"velocity", 3, vel.data()},     {"force", 3, frc.data()},
                              {"role", 1, nrole.data()},       {"continuum_weight", 1, cw.data()}};
    demfem_error err;
    demfem_mesh *whole = nullptr;
    if (demfem_mesh_create((demfem_elem_type) mesh_type, nn, Y.data(), mesh_elems, conn.data(),
                           &whole, &err) ||
        demfem_vtu_write(file.c_str(), whole, 6, pf, 0, nullptr, &err))
      problem = fmt::format("Fix demfem: dump_mesh {}: {}", file, err.message);
    demfem_mesh_destroy(whole);
  }
  error_at_min_tag(FLERR, problem.empty() ? MAXTAGINT : 0, problem);
}

/* ----------------------------------------------------------------------
   restart: the nodal state (global) and, per atom, X, theta
------------------------------------------------------------------------- */

// FNV-1a over element type, coordinates and connectivity: a restart belongs to one mesh
uint64_t FixDEMFEM::mesh_checksum() const
{
  uint64_t h = 1469598103934665603ULL;
  auto add = [&h](const void *p, size_t n) {
    const unsigned char *b = static_cast<const unsigned char *>(p);
    for (size_t k = 0; k < n; k++) h = (h ^ b[k]) * 1099511628211ULL;
  };
  const int type = demfem_mesh_elem_type(mesh);
  add(&type, sizeof(type));
  add(demfem_mesh_coords(mesh), sizeof(double) * nn * dim);
  add(demfem_mesh_connectivity(mesh), sizeof(int32_t) * demfem_mesh_num_elems(mesh) * npe);
  return h;
}

void FixDEMFEM::write_restart(FILE *fp)
{
  // U and V [nn][ndof] on rank 0, from the owners' rows (the stored rows begin with them;
  // write_restart initializes LAMMPS first, which partitions the mesh at the fix's first init)
  const std::vector<double> u = gather_owned(U.data(), ndof), v = gather_owned(V.data(), ndof);
  const double absorbed_all = absorbed_work();
  if (comm->me != 0) return;
  const uint64_t h = mesh_hash;
  std::vector<double> buf = {(double) RESTART_MAGIC, (double) nn, (double) ndof,
                             (double) (h >> 32), (double) (h & 0xffffffffULL), dissipated,
                             (double) sigma_measured_set};
  buf.insert(buf.end(), sigma_measured, sigma_measured + MEASURED_SIZE);
  buf.insert(buf.end(), h_ref, h_ref + 6);
  buf.insert(buf.end(), boxlo_ref, boxlo_ref + 3);
  buf.insert(buf.end(), u.begin(), u.end());
  buf.insert(buf.end(), v.begin(), v.end());
  buf.push_back(absorbed_all);    // after the nodal state: the work of the absorbing band
  int size = (int) (buf.size() * sizeof(double));
  fwrite(&size, sizeof(int), 1, fp);
  fwrite(buf.data(), sizeof(double), buf.size(), fp);
}

void FixDEMFEM::restart(char *buf)
{
  auto d = (double *) buf;
  if ((int) d[0] != RESTART_MAGIC)
    error->all(FLERR, "Fix demfem {}: the restart file was written by another version of fix "
               "demfem and cannot be continued", id);
  const uint64_t h = ((uint64_t) d[3] << 32) | (uint64_t) d[4];
  if ((int) d[1] != nn || (int) d[2] != ndof || h != mesh_hash)
    error->all(FLERR, "Fix demfem {}: the restart file holds the state of another mesh ({} nodes x "
               "{} DOFs, checksum {:016x}; this fix has {} x {}, checksum {:016x}): define the "
               "fix with the mesh it had when the restart file was written", id, (int) d[1],
               (int) d[2], h, nn, ndof, mesh_hash);
  dissipated = d[5];
  sigma_measured_set = (int) d[6];
  std::copy(d + RESTART_MEASURED, d + RESTART_BOX, sigma_measured);
  std::copy(d + RESTART_BOX, d + RESTART_BOX + 6, h_ref);
  std::copy(d + RESTART_BOX + 6, d + RESTART_HEADER, boxlo_ref);
  // U, V: kept whole by rank 0 until the first run sends each rank its rows with its piece
  const size_t nd = (size_t) nn * ndof;
  if (comm->me == 0) restart_state.assign(d + RESTART_HEADER, d + RESTART_HEADER + 2 * nd);
  absorbed = (comm->me == 0) ? d[RESTART_HEADER + 2 * nd] : 0.0;    // summed over ranks
  restart_nodal = 1;
}

/* ----------------------------------------------------------------------
   per-atom state: pa (X, theta, weight, generalized force, and the output
   mirror of role and slot), role and slot
------------------------------------------------------------------------- */

void FixDEMFEM::grow_arrays(int nmax)
{
  memory->grow(pa, nmax, PA_NCOL, "fix_demfem:pa");
  memory->grow(role, nmax, "fix_demfem:role");
  memory->grow(slot, nmax, "fix_demfem:slot");
  array_atom = pa;
}

void FixDEMFEM::copy_arrays(int i, int j, int /*delflag*/)
{
  for (int k = 0; k < PA_NCOL; k++) pa[j][k] = pa[i][k];
  role[j] = role[i];
  slot[j] = slot[i];
}

// a new atom (create_atoms, ...): its reference position is where it is created; it has no
// role until the roles are set (check_roles() rejects one created after that)
void FixDEMFEM::set_arrays(int i)
{
  for (int k = 0; k < PA_NCOL; k++) pa[i][k] = 0.0;
  domain->unmap(atom->x[i], atom->image[i], &pa[i][PA_X]);
  pa[i][PA_WEIGHT] = 1.0;
  pa[i][PA_ROLE] = role[i] = ROLE_NONE;
  pa[i][PA_SLOT] = slot[i] = -1;
}

int FixDEMFEM::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < PA_NCOL; k++) buf[k] = pa[i][k];
  buf[PA_NCOL] = role[i];
  buf[PA_NCOL + 1] = slot[i];
  return PA_NCOL + 2;
}

int FixDEMFEM::unpack_exchange(int nlocal, double *buf)
{
  for (int k = 0; k < PA_NCOL; k++) pa[nlocal][k] = buf[k];
  role[nlocal] = (int) buf[PA_NCOL];
  slot[nlocal] = (int) buf[PA_NCOL + 1];
  return PA_NCOL + 2;
}

int FixDEMFEM::pack_restart(int i, double *buf)
{
  buf[0] = PA_NCOL + 2;
  buf[1] = RESTART_MAGIC;
  for (int k = 0; k < PA_NCOL; k++) buf[k + 2] = pa[i][k];
  return PA_NCOL + 2;
}

void FixDEMFEM::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m += 2;
  for (int k = 0; k < PA_NCOL; k++) pa[nlocal][k] = extra[nlocal][m++];
  role[nlocal] = (int) pa[nlocal][PA_ROLE];
  slot[nlocal] = (int) pa[nlocal][PA_SLOT];
}

int FixDEMFEM::size_restart(int /*nlocal*/)
{
  return PA_NCOL + 2;
}

int FixDEMFEM::maxsize_restart()
{
  return PA_NCOL + 2;
}

/* ----------------------------------------------------------------------
   1 if the per-atom restart data read by read_restart hold a fix demfem
   record (under whatever ID): the constructor's check for a restart that
   this fix, under another ID, would silently not continue
------------------------------------------------------------------------- */

int FixDEMFEM::restart_record_present()
{
  int found = 0;
  if (atom->extra && atom->nextra_store > 0) {
    for (int i = 0; i < atom->nlocal && !found; i++) {
      int m = 0;
      while (m + 1 < atom->nextra_store) {
        const int size = static_cast<int>(atom->extra[i][m]);
        if (size <= 0) break;
        if (size == PA_NCOL + 2 && (int) atom->extra[i][m + 1] == RESTART_MAGIC) found = 1;
        m += size;
      }
    }
  }
  int any;
  MPI_Allreduce(&found, &any, 1, MPI_INT, MPI_MAX, world);
  return any;
}

namespace {
template <typename T> double bytes_of(const std::vector<T> &v)
{
  return (double) v.capacity() * sizeof(T);
}
}    // namespace

// what the fix's own arrays hold, and the whole mesh's coordinates and connectivity while it
// is alive (not the rest of libdemfem's objects, whose layouts are private: the mesh's sets and
// node-to-element map, the locator, the FE model, the partition and the coupling;
// bench/parallel/README.md has their sizes)
double FixDEMFEM::memory_usage()
{
  double bytes = (double) atom->nmax * (PA_NCOL * sizeof(double) + 2 * sizeof(int));
  if (mesh)
    bytes += (double) nn * dim * sizeof(double) + (double) mesh_elems * npe * sizeof(int32_t);
  for (const auto *v : {&U, &V, &A, &Fext, &Fnode, &Fx, &Mw, &Vw, &held_val, &F0, &Fbody,
                        &restart_state, &restart_rows, &Floc, &zu, &zr, &halo_buf, &absorb_fz, &local_block,
                        &row_w, &row_X, &ghost_w, &seg_X, &commbuf, &dt_work_u,
                        &dt_work_f, &min_U0, &min_force, &row_cache})
    bytes += bytes_of(*v);
  for (const auto *v : {&row_role, &row_hold, &row_extra, &lnode,
                        &int_nodes, &int_rows, &znode, &zextra, &zrow, &zslot, &halo_off,
                        &absorb_nodes, &held_hold, &min_extra})
    bytes += bytes_of(*v);
  bytes += bytes_of(held_dofs) + bytes_of(min_stored) + bytes_of(local_rows);
  for (const auto *v : {&fit_q, &fit_v, &fit_f, &fit_fx, &fit_a, &ghost_q, &ghost_v, &ghost_f})
    bytes += bytes_of(*v);
  bytes += (double) seg_cache.size() * 48.0;
  return bytes;
}
