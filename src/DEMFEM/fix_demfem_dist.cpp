/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem -- the distributed continuum
   (doc/src/demfem_formulation.rst, section 13).

   Owner computes: a node belongs to the rank whose subdomain holds its
   reference position when the roles are set (the partition is kept after
   that, through balance and fix balance); a rank holds every element with a
   node it owns (demfem_partition), so the internal force, mass and loads of
   its owned nodes are complete without a reverse exchange.  Each step the
   owners send the displacements of their nodes to the ranks that hold them
   as halo: one point-to-point forward exchange.

   The coupling zone Z (prescribed nodes, the nodes under ghost and fit
   particles, the absorbing band's nodes) stays replicated on the zone's
   ranks (zcomm, update_zone_comm): its nodal forces are summed over them
   with the slot forces (|Z| ndof values more in that MPI_Allreduce), and the
   coupling algebra (fit, M_eff, held DOFs) runs on Z on each of them, as it
   did on the whole mesh.  Outside Z no ghost
   or fit particle touches a node, so its effective mass is its weighted
   lumped mass, with either mass option: a division.
------------------------------------------------------------------------- */

#include "fix_demfem.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "utils.h"

#include "demfem_coupling.h"
#include "demfem_held.h"
#include "demfem_locate.h"
#include "demfem_mesh.h"
#include "demfem_partition.h"
#include "demfem_weighted_fe.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <regex>

using namespace LAMMPS_NS;

namespace {
constexpr int HALO_TAG = 0xDEF;

// v with exactly n entries, the first kept (a vector's own growth would double its capacity)
template <typename T> void resize_exactly(std::vector<T> &v, size_t n)
{
  std::vector<T> w(n);
  std::copy_n(v.begin(), std::min(n, v.size()), w.begin());
  v.swap(w);
}
}    // namespace

/* ----------------------------------------------------------------------
   the partition: rank 0 gives each node an owner from LAMMPS's decomposition
   now (coord2proc answers for any point on any rank), cuts its whole mesh
   into one piece per rank (demfem_partition_split) and sends each rank its
   piece, then frees the mesh; each rank makes its partition, held elements
   and exchange lists from its piece alone.  Collective
------------------------------------------------------------------------- */

namespace {
// a piece as bytes: [rank, nodes, owned, elements, has a mesh, has a state] ints, the node
// ids, owners, coordinates, the element ids, a restart's U and V per node, then the piece's
// mesh (demfem_mesh_pack)
template <typename T> void put(std::vector<unsigned char> &b, const T *v, size_t n)
{
  const auto *c = reinterpret_cast<const unsigned char *>(v);
  b.insert(b.end(), c, c + n * sizeof(T));
}
template <typename T> const unsigned char *get(const unsigned char *b, std::vector<T> &v, size_t n)
{
  v.resize(n + 1);    // (one entry of padding: no empty vector's data())
  std::memcpy(v.data(), b, n * sizeof(T));
  return b + n * sizeof(T);
}

struct SplitSend {
  int dim, ndof;
  const std::vector<double> *state;    // a restart's U then V [nodes][ndof], or empty
  MPI_Comm world;
  std::vector<unsigned char> *own;    // rank 0's piece
  int next;                           // the next rank to send to
};

demfem_code send_piece(const demfem_mesh_piece *pc, void *ctx, demfem_error *err)
{
  auto *s = static_cast<SplitSend *>(ctx);
  std::vector<unsigned char> b;
  const size_t mesh_bytes = pc->mesh ? demfem_mesh_packed_size(pc->mesh) : 0;
  const int nd = s->ndof;
  const bool state = !s->state->empty();
  const int head[6] = {pc->rank, pc->n_nodes, pc->n_owned, pc->n_elems, pc->mesh ? 1 : 0, state};
  put(b, head, 6);
  put(b, pc->node_ids, pc->n_nodes);
  put(b, pc->node_owner, pc->n_nodes);
  put(b, pc->coords, (size_t) pc->n_nodes * s->dim);
  put(b, pc->elem_ids, pc->n_elems);
  const size_t half = s->state->size() / 2;    // (U, then V)
  for (int32_t l = 0; l < pc->n_nodes && state; l++) {
    put(b, &(*s->state)[(size_t) pc->node_ids[l] * nd], nd);
    put(b, &(*s->state)[half + (size_t) pc->node_ids[l] * nd], nd);
  }
  const size_t at = b.size();
  b.resize(at + mesh_bytes);
  if (pc->mesh && demfem_mesh_pack(pc->mesh, b.data() + at, mesh_bytes, err)) return err->code;
  if (b.size() > (size_t) MAXSMALLINT)
    return demfem_error_set(err, DEMFEM_ERR_ALLOC, "the piece of rank %d is %.3g GB, more than "
                            "one MPI message carries", pc->rank, b.size() / 1e9);
  if (pc->rank == 0)
    s->own->swap(b);
  else
    MPI_Send(b.data(), (int) b.size(), MPI_BYTE, pc->rank, 0, s->world);
  s->next = pc->rank + 1;
  return DEMFEM_OK;
}
}    // namespace

void FixDEMFEM::setup_partition()
{
  const int np = comm->nprocs, me = comm->me;
  std::vector<unsigned char> mine;
  std::string problem;
  if (me == 0) {
    const double *Y = demfem_mesh_coords(mesh);
    std::vector<int> owner(nn);
    for (int a = 0; a < nn; a++) {
      double x[3] = {Y[a * dim], Y[a * dim + 1], dim == 3 ? Y[a * dim + 2] : 0.0};
      int ix, iy, iz;
      owner[a] = comm->coord2proc(x, ix, iy, iz);    // outside the box: the nearest subdomain
    }
    demfem_error err;
    SplitSend s = {dim, ndof, &restart_state, world, &mine, 0};
    if (demfem_partition_split(mesh, np, owner.data(), send_piece, &s, &err))
      problem = fmt::format("Fix demfem: partition: {}", err.message);
    for (int p = std::max(s.next, 1); p < np; p++) MPI_Send(nullptr, 0, MPI_BYTE, p, 0, world);
    release_mesh();
    std::vector<double>().swap(restart_state);
  } else {
    MPI_Status status;
    int bytes;
    MPI_Probe(0, 0, world, &status);
    MPI_Get_count(&status, MPI_BYTE, &bytes);
    mine.resize(bytes);
    MPI_Recv(mine.data(), bytes, MPI_BYTE, 0, 0, world, MPI_STATUS_IGNORE);
  }
  // (the others then received an empty piece)
  error_at_min_tag(FLERR, problem.empty() ? MAXTAGINT : 0, problem);

  int head[6];
  const unsigned char *b = mine.data();
  std::memcpy(head, b, sizeof head);
  b += sizeof head;
  std::vector<int32_t> ids, elems;
  std::vector<int> owners;
  b = get(b, ids, head[1]);
  b = get(b, owners, head[1]);
  b = get(b, row_X, (size_t) head[1] * dim);
  b = get(b, elems, head[3]);
  if (head[5]) b = get(b, restart_rows, (size_t) head[1] * 2 * ndof);
  demfem_error err;
  if (head[4] && demfem_mesh_unpack(b, mine.data() + mine.size() - b, &lmesh, &err))
    error->one(FLERR, "Fix demfem: local mesh: {}", err.message);
  std::vector<unsigned char>().swap(mine);
  const demfem_mesh_piece piece = {head[0], head[1], head[2], head[3], ids.data(), owners.data(),
                                   row_X.data(), elems.data(), lmesh};
  if (demfem_partition_create(np, &piece, &part, &err))
    error->one(FLERR, "Fix demfem: partition: {}", err.message);
  lnode.assign(ids.begin(), ids.begin() + head[1]);
  nowned = head[2];
  alloc_local_array(nowned);
  const int nl = head[1];
  Floc.assign((size_t) nl * ndof + 1, 0.0);
  Fnode.assign((size_t) nowned * ndof + 1, 0.0);

  const int nb = demfem_partition_num_neighbors(part);
  halo_off.assign(2 * nb + 1, 0);
  const int32_t *list;
  for (int k = 0; k < nb; k++)
    halo_off[k + 1] = halo_off[k] + demfem_partition_send_list(part, k, &list);
  for (int k = 0; k < nb; k++)
    halo_off[nb + k + 1] = halo_off[nb + k] + demfem_partition_recv_list(part, k, &list);
  halo_buf.assign((size_t) halo_off[2 * nb] * ndof + 1, 0.0);
  halo_req.resize(2 * nb);
}

/* ----------------------------------------------------------------------
   Z: the prescribed nodes, the columns of the interpolation rows and the
   absorbing band's nodes, each from its owner with its row (role, weight,
   reference position, holds with their bc values, minimizer DOFs); the
   stored rows (the local nodes, then Z's other nodes); the nodes this rank
   integrates: its owned nodes outside Z, then every free node of Z
------------------------------------------------------------------------- */

void FixDEMFEM::setup_zone(const std::vector<int32_t> &fcol, const std::vector<int32_t> &gcol)
{
  const int nl = (int) lnode.size();
  std::vector<char> in(nowned + 1, 0);    // the owned nodes in Z
  for (int l = 0; l < nowned; l++) in[l] = (row_role[l] == DEMFEM_NODE_PRESCRIBED);
  auto mark = [&](int a) {
    const int l = demfem_partition_local_index(part, a);
    if (l >= 0 && l < nowned) in[l] = 1;
  };
  for (size_t k = 0; k < (size_t) nfit * npe; k++) mark(fcol[k]);
  for (size_t k = 0; k < (size_t) nghost * npe; k++) mark(gcol[k]);
  for (int a : absorb_nodes) mark(a);
  std::vector<double> value((size_t) nowned * ndof + 1, 0.0);    // the owned rows' bc values
  for (size_t h = 0; h < held_dofs.size(); h++)
    if (held_dofs[h] < (size_t) nowned * ndof) value[held_dofs[h]] = held_val[h];
  // a row travels as doubles: node, role, w, X[dim], then per DOF hold, bc value, extra DOF,
  // then a restart's U and V
  const int rs = restart_rows.empty() ? 0 : 2 * ndof, W = 3 + dim + 3 * ndof + rs;
  std::vector<double> mine;
  for (int l = 0; l < nowned; l++) {
    if (!in[l]) continue;
    mine.insert(mine.end(), {(double) lnode[l], (double) row_role[l], row_w[l]});
    mine.insert(mine.end(), &row_X[(size_t) l * dim], &row_X[(size_t) (l + 1) * dim]);
    for (int d = 0; d < ndof; d++) {
      const size_t k = (size_t) l * ndof + d;
      mine.insert(mine.end(), {(double) row_hold[k], value[k], (double) row_extra[k]});
    }
    if (rs)
      mine.insert(mine.end(), &restart_rows[(size_t) l * rs], &restart_rows[(size_t) (l + 1) * rs]);
  }
  const std::vector<double> all = allgather(mine);
  const int nz = (int) (all.size() / W);
  const std::vector<int> order = record_order(all, W);
  znode.resize(nz);
  zextra.clear();
  zrow.assign(nz, -1);
  for (int z = 0; z < nz; z++) {
    znode[z] = (int) all[(size_t) order[z] * W];
    zrow[z] = demfem_partition_local_index(part, znode[z]);
    if (zrow[z] < 0) zrow[z] = nl + (int) zextra.size(), zextra.push_back(znode[z]);
  }
  // the row arrays at their final sizes (one entry of padding per array of DOFs or positions)
  const size_t nrow = (size_t) nl + zextra.size();
  resize_exactly(row_role, nrow), resize_exactly(row_w, nrow);
  resize_exactly(row_X, nrow * dim + 1);
  resize_exactly(row_hold, nrow * ndof + 1), resize_exactly(row_extra, nrow * ndof + 1);
  if (rs) resize_exactly(restart_rows, nrow * rs + 1);
  for (int z = 0; z < nz; z++) {
    const size_t row = zrow[z];
    if (row < (size_t) nl) continue;
    const double *r = &all[(size_t) order[z] * W];
    row_role[row] = (int) r[1];
    row_w[row] = r[2];
    std::copy_n(r + 3, dim, &row_X[row * dim]);
    for (int d = 0; d < ndof; d++) {
      const double *h = r + 3 + dim + 3 * d;
      row_hold[row * ndof + d] = (int) h[0];
      row_extra[row * ndof + d] = (int) h[2];
      if ((int) h[0] == HOLD_NONE) continue;
      held_dofs.push_back(row * ndof + d);
      held_hold.push_back((int) h[0]);
      held_val.push_back(h[1]);
    }
    if (rs) std::copy_n(r + 3 + dim + 3 * ndof, rs, &restart_rows[row * rs]);
  }
  row_hold[nrow * ndof] = HOLD_NONE, row_extra[nrow * ndof] = -1;
  zslot.assign((size_t) nl + zextra.size(), -1);
  for (int z = 0; z < nz; z++) zslot[zrow[z]] = z;
  int_nodes.clear();
  int_rows.clear();
  for (int l = 0; l < nowned; l++)
    if (zslot[l] < 0) int_nodes.push_back(lnode[l]), int_rows.push_back(l);
  nown_out = (int) int_nodes.size();
  for (int z = 0; z < nz; z++)
    if (row_role[zrow[z]] == DEMFEM_NODE_FREE)
      int_nodes.push_back(znode[z]), int_rows.push_back(zrow[z]);
  zu.assign((size_t) nz * ndof + 1, 0.0);
  zr.assign(zu.size(), 0.0);
}

/* ----------------------------------------------------------------------
   the nodal state on the stored rows, zero or a restart's (the local rows'
   came with the piece, Z's other rows' from their owners; freed here)
------------------------------------------------------------------------- */

void FixDEMFEM::setup_storage()
{
  const size_t nrow = zslot.size();
  for (auto *X : {&U, &V, &A, &Fx}) X->assign(nrow * ndof + 1, 0.0);
  if (absorb_gamma > 0.0) absorb_fz.assign(znode.size() * ndof + 1, 0.0);
  for (auto &site : absorb_site) absorb_zone_nodes(site.second);    // (met before Z was set)
  if (restart_rows.empty()) return;
  for (size_t r = 0; r < nrow; r++) {
    std::copy_n(&restart_rows[r * 2 * ndof], ndof, &U[r * ndof]);
    std::copy_n(&restart_rows[r * 2 * ndof + ndof], ndof, &V[r * ndof]);
  }
  std::vector<double>().swap(restart_rows);
}

/* ----------------------------------------------------------------------
   the minimizer's extra DOFs: the free nodal DOFs without a bc, numbered in
   mesh order as LAMMPS's extra global DOFs are (the same whatever the rank
   count), on the local rows (row_extra; -1 for the others).  A prefix sum
   in node order: each owner sends its nodes' counts to the rank of the
   node's block of ids, which returns the node's first number
------------------------------------------------------------------------- */

void FixDEMFEM::number_min_dofs()
{
  const int np = comm->nprocs, nl = (int) lnode.size();
  auto is_extra = [&](int l, int d) {
    return row_role[l] != DEMFEM_NODE_PRESCRIBED && row_hold[(size_t) l * ndof + d] == HOLD_NONE;
  };
  auto block_of = [&](int l) { return (int) ((int64_t) lnode[l] * np / nn); };    // (its rank)
  std::vector<std::vector<double>> to(np);    // node, count
  for (int l = 0; l < nowned; l++) {
    int c = 0;
    for (int d = 0; d < ndof; d++) c += is_extra(l, d);
    const int block = block_of(l);
    to[block].insert(to[block].end(), {(double) lnode[l], (double) c});
  }
  std::vector<std::vector<double>> got = exchange_all(to);
  std::vector<std::pair<int, double *>> nodes;    // this block's nodes: id, its count's slot
  for (auto &buf : got)
    for (size_t k = 0; k < buf.size(); k += 2) nodes.emplace_back((int) buf[k], &buf[k + 1]);
  std::sort(nodes.begin(), nodes.end());
  int total = 0, base = 0;
  for (auto &n : nodes) {
    const int c = (int) *n.second;
    *n.second = total;    // the count's slot returns the node's offset in the block
    total += c;
  }
  MPI_Exscan(&total, &base, 1, MPI_INT, MPI_SUM, world);
  if (comm->me == 0) base = 0;    // (MPI_Exscan leaves rank 0's result undefined)
  MPI_Allreduce(&total, &nmin_dofs, 1, MPI_INT, MPI_SUM, world);
  for (auto &n : nodes) *n.second += base;
  const std::vector<std::vector<double>> first = exchange_all(got);

  // the owned rows' numbers (in the order the counts were sent), then the halo's from the owners
  std::vector<double> number((size_t) nl * ndof + 1, -1.0);
  std::vector<size_t> next(np, 0);
  for (int l = 0; l < nowned; l++) {
    const int block = block_of(l);
    int k = (int) first[block][next[block] + 1];
    next[block] += 2;
    for (int d = 0; d < ndof; d++)
      if (is_extra(l, d)) number[(size_t) l * ndof + d] = k++;
  }
  exchange_halo(number.data());
  row_extra.resize((size_t) nl * ndof);
  for (size_t k = 0; k < row_extra.size(); k++) row_extra[k] = (int) number[k];
}

// the stored row of mesh node a, or -1 (not stored on this rank); the node of a stored row
int FixDEMFEM::stored_row(int a) const
{
  const int l = demfem_partition_local_index(part, a);
  if (l >= 0) return l;
  const auto it = std::lower_bound(zextra.begin(), zextra.end(), a);
  return (it != zextra.end() && *it == a) ? (int) (lnode.size() + (it - zextra.begin())) : -1;
}

int FixDEMFEM::stored_node(int r) const
{
  return r < (int) lnode.size() ? lnode[r] : zextra[r - lnode.size()];
}

// the position of mesh node a in Z, or -1
int FixDEMFEM::zone_index(int a) const
{
  const auto it = std::lower_bound(znode.begin(), znode.end(), a);
  return (it != znode.end() && *it == a) ? (int) (it - znode.begin()) : -1;
}

/* ----------------------------------------------------------------------
   the weighted FE model of the held elements: the materials, the continuum
   share c = 1 - w at their quadrature points (with contact_weight segment
   the elements a band end crosses integrated exactly, demfem_formulation.
   rst, section 4.2), and the counts of the element classes (each element
   counted by the owner of its first node).  The only FE model of the
   continuum: no rank builds one of the whole mesh.  Collective.
------------------------------------------------------------------------- */

void FixDEMFEM::make_local_model()
{
  const int32_t ne = part ? demfem_partition_num_elems(part) : 0;
  const int32_t *elems = ne ? demfem_partition_elems(part) : nullptr;
  demfem_error err;
  const std::vector<demfem_material> table = held_materials();
  const demfem_material *first = table.empty() ? &materials[0].constants : &table[0];
  if (lmesh && demfem_wfe_create(lmesh, first, quad_order, &lwfe, &err))
    error->one(FLERR, "Fix demfem: local FE model: {}", err.message);
  if (lwfe && !table.empty()) {    // (one material: the model's own, no table)
    std::vector<int32_t> identity(ne);
    for (int32_t e = 0; e < ne; e++) identity[e] = e;
    if (demfem_wfe_set_materials(lwfe, ne, table.data(), identity.data(), &err))
      error->one(FLERR, "Fix demfem: local FE model: {}", err.message);
  }
  const int nq = lwfe ? demfem_wfe_num_qp(lwfe) : 0;
  const double *xq = lwfe ? demfem_wfe_qp_coords(lwfe) : nullptr;
  std::vector<double> c((size_t) ne * nq + 1);
  tagint bad = MAXTAGINT;    // the first bad point (element * nq + point), over the ranks
  std::string bad_msg;
  for (size_t k = 0; k < (size_t) ne * nq; k++) {
    double Xq[3] = {xq[k * dim], xq[k * dim + 1], dim == 3 ? xq[k * dim + 2] : 0.0};
    std::string why;
    const double w = weight_at(Xq, &why);
    const tagint key = (tagint) elems[k / nq] * nq + (tagint) (k % nq);
    if (!(w >= 0.0 && w <= 1.0) && key < bad) {
      bad = key;
      bad_msg = weight_range_message(w, Xq, fmt::format("quadrature point {} of element {}",
                                                        k % nq, elems[k / nq]), why);
    }
    c[k] = 1.0 - w;
  }
  error_at_min_tag(FLERR, bad, bad_msg);

  int ncut[3] = {0, 0, 0}, nclass[3] = {0, 0, 0};    // none, fitted, pointwise; full, blended, empty
  const unsigned char *counted = ne ? demfem_partition_elem_counted(part) : nullptr;
  for (int32_t e = 0; e < ne; e++) {
    if (contact_segment && wprofile != WEIGHT_VARIABLE) {
      int status;
      if (demfem_wfe_cut_weights(lmesh, e, quad_order, (demfem_weight_profile) wprofile, wdir, ws0,
                                 ws1, &c[(size_t) e * nq], &status, &err))
        error->one(FLERR, "Fix demfem: cut elements: {}", err.message);
      if (counted[e]) ncut[status]++;
    }
    if (!counted[e]) continue;
    int all1 = 1, all0 = 1;    // (the classes of demfem_wfe_counts)
    for (int q = 0; q < nq; q++) all1 &= (c[(size_t) e * nq + q] == 1.0), all0 &= (c[(size_t) e * nq + q] == 0.0);
    nclass[all1 ? 0 : all0 ? 2 : 1]++;
  }
  if (lwfe && demfem_wfe_set_weights(lwfe, c.data(), &err))
    error->one(FLERR, "Fix demfem: local FE model: {}", err.message);
  int counts[6] = {ncut[0], ncut[1], ncut[2], nclass[0], nclass[1], nclass[2]};
  MPI_Allreduce(counts, elem_counts, 6, MPI_INT, MPI_SUM, world);
  const int nfitted = elem_counts[DEMFEM_CUT_FITTED], npoint = elem_counts[DEMFEM_CUT_POINTWISE];
  if (comm->me == 0 && nfitted + npoint)
    utils::logmesg(lmp, "Fix demfem {}: {} elements crossed by a band end: {} integrated "
                   "exactly, {} point by point\n", id, nfitted + npoint, nfitted, npoint);
  if (comm->me == 0 && npoint && mesh_type != DEMFEM_T4)    // no T4 rule has the 10 points it needs
    error->warning(FLERR, "Fix demfem {}: {} elements crossed by a band end are integrated "
                   "point by point, not exactly: 'quad 3' integrates affine ones exactly", id,
                   npoint);
}

/* ----------------------------------------------------------------------
   outside Z the effective mass is the node's own: it must be positive (the
   coupling checks Z's nodes)
------------------------------------------------------------------------- */

void FixDEMFEM::check_continuum_mass()
{
  tagint first = MAXTAGINT;    // the lowest-numbered such node, over the ranks
  std::string msg;
  for (int j = 0; j < nown_out && first == MAXTAGINT; j++)
    for (int d : {0, ndof - 1}) {
      const double m = Mw[(size_t) int_rows[j] * ndof + d];
      if (m > 0.0) continue;
      first = int_nodes[j];
      msg = fmt::format("Fix demfem: effective mass: M_eff is singular: free node {} has zero "
                        "effective {} (its own weighted {} is {} and no slaved DOF with mass "
                        "depends on it)", int_nodes[j], d < dim ? "mass" : "rotational inertia",
                        d < dim ? "mass" : "rotational inertia", m);
      break;
    }
  error_at_min_tag(FLERR, first, msg);
}

/* ----------------------------------------------------------------------
   one forward exchange: X of the halo nodes from their owners; X [local
   nodes][ndof] (the stored rows begin with them)
------------------------------------------------------------------------- */

void FixDEMFEM::exchange_halo(double *X)
{
  auto at = [&](int32_t l) { return X + (size_t) l * ndof; };
  const int nb = demfem_partition_num_neighbors(part);
  if (nb == 0) return;
  MPI_Request *req = halo_req.data();
  const int32_t *list;
  for (int k = 0; k < nb; k++) {
    const int n = halo_off[nb + k + 1] - halo_off[nb + k];
    MPI_Irecv(&halo_buf[(size_t) halo_off[nb + k] * ndof], n * ndof, MPI_DOUBLE,
              demfem_partition_neighbor(part, k), HALO_TAG, world, &req[k]);
  }
  for (int k = 0; k < nb; k++) {
    const int n = demfem_partition_send_list(part, k, &list);
    double *b = &halo_buf[(size_t) halo_off[k] * ndof];
    for (int j = 0; j < n; j++)
      std::copy_n(at(list[j]), ndof, b + (size_t) j * ndof);
    MPI_Isend(b, n * ndof, MPI_DOUBLE, demfem_partition_neighbor(part, k), HALO_TAG, world,
              &req[nb + k]);
  }
  MPI_Waitall(2 * nb, req, MPI_STATUSES_IGNORE);
  for (int k = 0; k < nb; k++) {
    const int n = demfem_partition_recv_list(part, k, &list);
    const double *b = &halo_buf[(size_t) halo_off[nb + k] * ndof];
    for (int j = 0; j < n; j++)
      std::copy_n(b + (size_t) j * ndof, ndof, at(list[j]));
  }
}

/* ----------------------------------------------------------------------
   every rank's values, in rank order: on every rank (allgather; offsets, if
   given, [nprocs + 1]: where each rank's begin), or on rank 0 only
   (gather_to_root; elsewhere empty).  Collective.
------------------------------------------------------------------------- */

std::vector<double> FixDEMFEM::allgather(const std::vector<double> &mine, std::vector<int> *offsets)
{
  const int np = comm->nprocs, n = (int) mine.size();
  std::vector<int> counts(np), displ(np + 1, 0);
  MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, world);
  for (int p = 0; p < np; p++) displ[p + 1] = displ[p] + counts[p];
  std::vector<double> all(displ[np] + 1);
  MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), displ.data(), MPI_DOUBLE,
                 world);
  all.resize(displ[np]);
  if (offsets) *offsets = displ;
  return all;
}

std::vector<double> FixDEMFEM::gather_to_root(const double *mine, int n)
{
  const int np = comm->nprocs;
  std::vector<int> counts(np), displ(np + 1, 0);
  MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, world);
  for (int p = 0; p < np; p++) displ[p + 1] = displ[p] + counts[p];
  std::vector<double> all(comm->me == 0 ? displ[np] + 1 : 1);
  MPI_Gatherv(mine, n, MPI_DOUBLE, all.data(), counts.data(), displ.data(), MPI_DOUBLE, 0, world);
  if (comm->me != 0) return {};
  all.resize(displ[np]);
  return all;
}

/* ----------------------------------------------------------------------
   the owned rows of X [owned nodes][width] (in lnode order) of every rank,
   on rank 0 in mesh order [nn][width] (elsewhere: empty).  For the writers
   (dump_mesh, restart files): rank 0 holds the whole mesh's rows while it
   writes them.  Collective.
------------------------------------------------------------------------- */

std::vector<double> FixDEMFEM::gather_owned(const double *X, int width)
{
  const std::vector<double> owned(lnode.begin(), lnode.begin() + nowned);
  const std::vector<double> ids = gather_to_root(owned.data(), nowned);
  const std::vector<double> rows = gather_to_root(X, nowned * width);
  std::vector<double> out;
  if (comm->me != 0) return out;
  out.assign((size_t) nn * width, 0.0);
  for (size_t k = 0; k < ids.size(); k++)
    std::copy_n(&rows[k * width], width, &out[(size_t) ids[k] * width]);
  return out;
}

/* ----------------------------------------------------------------------
   point location on the distributed mesh: for each point X [n][3], the
   element that contains it, as the whole mesh's locator gives it (the
   lowest element id).  A rank holds every element around its owned nodes,
   and every element that contains a point has all the nodes of the
   smallest face that holds the point in the element found
   (demfem_locate_face_nodes).  So a rank's own answer is final when it owns
   one of those nodes; otherwise the point goes to the owner of the lowest
   of them, and a point in none of the rank's elements to every rank, where
   the owner of that lowest node answers (unless the rank can tell that the
   point is outside the mesh: below).
   Collective; the build's and the first setup's (setup only).
------------------------------------------------------------------------- */

std::vector<FixDEMFEM::Located> FixDEMFEM::locate_points(const std::vector<double> &X,
                                                        bigint *kinds)
{
  bigint located[4] = {0, 0, 0, 0};
  constexpr double FACE_TOL = 1e-6;    // natural coordinates; >> DEMFEM_LOCATE_TOL
  const int np = comm->nprocs, me = comm->me;
  const int n = (int) (X.size() / 3);
  const auto type = (demfem_elem_type) mesh_type;
  std::vector<Located> out(n);
  for (Located &r : out) r.elem = -1, r.counter = -1, r.prescribed = 0;
  // the owner of each local node
  std::vector<int> owner(lnode.size(), me);
  const int32_t *list;
  for (int k = 0; k < demfem_partition_num_neighbors(part); k++) {
    const int32_t m = demfem_partition_recv_list(part, k, &list);
    for (int32_t j = 0; j < m; j++) owner[list[j]] = demfem_partition_neighbor(part, k);
  }
  demfem_locator *L = lmesh ? locator() : nullptr;
  const int32_t *lconn = lmesh ? demfem_mesh_connectivity(lmesh) : nullptr;
  const int32_t *elems = lmesh ? demfem_partition_elems(part) : nullptr;
  // the answer from this rank's elements, and the rank whose answer is final: this one if it
  // owns a node of the face, else the owner of its lowest node (-1: in none of them)
  auto answer = [&](const double *x, Located &r) {
    int32_t e;
    double xi[3];
    if (!L || demfem_locate(L, x, &e, xi, nullptr) != DEMFEM_OK) return -1;
    r.elem = elems[e];
    r.counter = owner[lconn[(size_t) e * npe]];
    demfem_shape(type, xi, r.N, nullptr);
    const unsigned face = demfem_locate_face_nodes(type, xi, FACE_TOL);
    int lowest = -1, mine = 0;
    r.prescribed = 0;
    for (int a = 0; a < npe; a++) {
      const int32_t l = lconn[(size_t) e * npe + a];
      r.node[a] = lnode[l];
      r.prescribed |= (row_role[l] == DEMFEM_NODE_PRESCRIBED);
      if (!(face & (1u << a))) continue;
      mine |= (l < nowned);
      if (lowest < 0 || lnode[l] < lnode[lowest]) lowest = l;
    }
    return mine ? me : owner[lowest];
  };
  // an answer travels as doubles: the point's index, the element, its counting rank, whether
  // a node is prescribed, its nodes, the N
  const int W = 4 + 2 * npe;
  auto pack = [&](std::vector<double> &buf, int index, const Located &r) {
    buf.insert(buf.end(),
               {(double) index, (double) r.elem, (double) r.counter, (double) r.prescribed});
    for (int a = 0; a < npe; a++) buf.push_back(r.node[a]);
    for (int a = 0; a < npe; a++) buf.push_back(r.N[a]);
  };
  auto unpack = [&](const double *b) {
    Located &r = out[(int) b[0]];
    r.elem = (int32_t) b[1];
    r.counter = (int) b[2];
    r.prescribed = (int) b[3];
    for (int a = 0; a < npe; a++) r.node[a] = (int32_t) b[4 + a], r.N[a] = b[4 + npe + a];
  };

  std::vector<std::vector<double>> ask(np);
  std::vector<int> unplaced;
  for (int p = 0; p < n; p++) {
    const int final_rank = answer(&X[3 * (size_t) p], out[p]);
    if (final_rank == me) {
      located[0]++;
    } else if (final_rank >= 0) {
      out[p].elem = -1;
      ask[final_rank].insert(ask[final_rank].end(),
                             {(double) p, X[3 * p], X[3 * p + 1], X[3 * p + 2]});
      located[1]++;
    } else {
      unplaced.push_back(p);
    }
  }
  // (the owner of a node of the face holds every element that contains the point)
  std::vector<std::vector<double>> asked = exchange_all(ask), reply(np);
  for (int p = 0; p < np; p++)
    for (size_t k = 0; k < asked[p].size(); k += 4) {
      Located r;
      if (answer(&asked[p][k + 1], r) < 0)
        error->one(FLERR, "Fix demfem: point location: rank {} does not hold every element at "
                   "({}, {}, {})", me, asked[p][k + 1], asked[p][k + 2], asked[p][k + 3]);
      pack(reply[p], (int) asked[p][k], r);
    }
  std::vector<std::vector<double>> answers = exchange_all(reply);
  for (int p = 0; p < np; p++)
    for (size_t k = 0; k < answers[p].size(); k += W) unpack(&answers[p][k]);

  // the points in none of this rank's elements: outside the mesh if they lie outside its
  // bounding box, or farther inside this rank's subdomain than any element is long (every
  // element that could hold such a point has its nodes in the subdomain, so this rank holds
  // it: the particles in a hole of the mesh); the others go to every rank.  From the held
  // elements: the mesh's bounding box (lo, -hi) and the largest element extent, per axis
  double box[9] = {INFINITY, INFINITY, INFINITY, INFINITY, INFINITY, INFINITY, 0.0, 0.0, 0.0};
  double gbox[9];
  if (lmesh) {
    const double *Y = demfem_mesh_coords(lmesh);
    const int32_t ne = demfem_mesh_num_elems(lmesh);
    for (int32_t e = 0; e < ne; e++)
      for (int d = 0; d < dim; d++) {
        double lo = INFINITY, hi = -INFINITY;
        for (int a = 0; a < npe; a++) {
          const double y = Y[(size_t) lconn[(size_t) e * npe + a] * dim + d];
          lo = std::min(lo, y), hi = std::max(hi, y);
        }
        box[d] = std::min(box[d], lo);
        box[3 + d] = std::min(box[3 + d], -hi);
        box[6 + d] = std::min(box[6 + d], lo - hi);
      }
  }
  MPI_Allreduce(box, gbox, 9, MPI_DOUBLE, MPI_MIN, world);
  std::vector<double> mine;    // index, x, y, z
  for (int p : unplaced) {
    const double *x = &X[3 * (size_t) p];
    bool in = true, deep = true;
    for (int d = 0; d < dim; d++) {
      const double lo = gbox[d], hi = -gbox[3 + d], pad = 1e-6 * (hi - lo);
      const double reach = -gbox[6 + d] * (1.0 + 1e-6) + pad;
      in &= (x[d] >= lo - pad && x[d] <= hi + pad);
      deep &= (x[d] > domain->sublo[d] + reach && x[d] < domain->subhi[d] - reach);
    }
    if (in && !deep)
      mine.insert(mine.end(), {(double) p, x[0], x[1], x[2]});
    else
      located[3]++;
  }
  located[2] += (bigint) mine.size() / 4;
  if (kinds)
    for (int k = 0; k < 4; k++) kinds[k] += located[k];
  std::vector<int> from;
  const std::vector<double> all = allgather(mine, &from);
  if (all.empty()) return out;    // (the same on every rank)
  for (auto &v : reply) v.clear();
  for (int p = 0; p < np; p++)
    for (int k = from[p]; k < from[p + 1]; k += 4) {
      Located r;
      if (answer(&all[k + 1], r) == me) pack(reply[p], (int) all[k], r);
    }
  answers = exchange_all(reply);
  for (int p = 0; p < np; p++)
    for (size_t k = 0; k < answers[p].size(); k += W) unpack(&answers[p][k]);
  return out;
}

// the records of `width` doubles in `records` in increasing first value (a tag, node or
// element id, the same on every rank)
std::vector<int> FixDEMFEM::record_order(const std::vector<double> &records, int width)
{
  std::vector<int> order(records.size() / width);
  for (size_t k = 0; k < order.size(); k++) order[k] = (int) k;
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return records[(size_t) a * width] < records[(size_t) b * width];
  });
  return order;
}

std::vector<std::vector<double>> FixDEMFEM::exchange_all(const std::vector<std::vector<double>> &to)
{
  const int np = comm->nprocs;
  std::vector<int> sc(np), rc(np), sd(np + 1, 0), rd(np + 1, 0);
  for (int p = 0; p < np; p++) sc[p] = (int) to[p].size();
  MPI_Alltoall(sc.data(), 1, MPI_INT, rc.data(), 1, MPI_INT, world);
  for (int p = 0; p < np; p++) sd[p + 1] = sd[p] + sc[p], rd[p + 1] = rd[p] + rc[p];
  std::vector<double> sbuf(sd[np] + 1), rbuf(rd[np] + 1);
  for (int p = 0; p < np; p++) std::copy(to[p].begin(), to[p].end(), sbuf.begin() + sd[p]);
  MPI_Alltoallv(sbuf.data(), sc.data(), sd.data(), MPI_DOUBLE, rbuf.data(), rc.data(), rd.data(),
                MPI_DOUBLE, world);
  std::vector<std::vector<double>> from(np);
  for (int p = 0; p < np; p++) from[p].assign(rbuf.begin() + rd[p], rbuf.begin() + rd[p + 1]);
  return from;
}

/* ----------------------------------------------------------------------
   the connectivity of every element [mesh_elems][npe] (mesh node ids), on
   rank 0 (elsewhere: empty), from the ranks that count them.  For dump_mesh,
   after the whole mesh is freed.  Collective.
------------------------------------------------------------------------- */

std::vector<int32_t> FixDEMFEM::gather_elements()
{
  const int32_t ne = demfem_partition_num_elems(part);
  const int32_t *elems = ne ? demfem_partition_elems(part) : nullptr;
  const unsigned char *counted = ne ? demfem_partition_elem_counted(part) : nullptr;
  const int32_t *lconn = lmesh ? demfem_mesh_connectivity(lmesh) : nullptr;
  std::vector<double> mine;    // per counted element: its id, then its nodes' ids
  for (int32_t e = 0; e < ne; e++) {
    if (!counted[e]) continue;
    mine.push_back(elems[e]);
    for (int a = 0; a < npe; a++) mine.push_back(lnode[lconn[(size_t) e * npe + a]]);
  }
  const std::vector<double> all = gather_to_root(mine.data(), (int) mine.size());
  std::vector<int32_t> conn;
  if (comm->me != 0) return conn;
  conn.assign((size_t) mesh_elems * npe, -1);
  for (size_t k = 0; k < all.size(); k += npe + 1)
    for (int a = 0; a < npe; a++) conn[(size_t) all[k] * npe + a] = (int32_t) all[k + 1 + a];
  return conn;
}

/* ---------------------------------------------------------------------- */

// between the stored rows and Z's numbering
void FixDEMFEM::to_zone(const double *X, double *Z) const
{
  for (size_t z = 0; z < znode.size(); z++)
    std::copy_n(X + (size_t) zrow[z] * ndof, ndof, Z + z * ndof);
}

void FixDEMFEM::from_zone(const double *Z, double *X) const
{
  for (size_t z = 0; z < znode.size(); z++)
    std::copy_n(Z + z * ndof, ndof, X + (size_t) zrow[z] * ndof);
}

// a = f / m of the owned nodal DOF o (row * ndof + component) outside Z, as the coupling's
// solve has it (consistent: times the inverse; lumped: divided by the row sum, which is m
// there); 0 when held
double FixDEMFEM::diagonal_acceleration(size_t o, double f) const
{
  if (row_hold[o] != HOLD_NONE) return 0.0;
  return mass_option == DEMFEM_MASS_LUMPED ? f / Mw[o] : f * (1.0 / Mw[o]);
}

/* ----------------------------------------------------------------------
   M_eff a = r with the held DOFs: Z through the coupling, this rank's
   owned nodes outside Z by division; node arrays [stored rows][ndof].  A failure of
   the solve: false, and its message in *why
------------------------------------------------------------------------- */

bool FixDEMFEM::zone_mass_solve(const double *fit_r, const double *node_r, double *fit_a,
                                double *node_a, std::string *why)
{
  demfem_error err;
  if (zmember) {
    to_zone(node_r, zr.data());
    if (demfem_held_mass_solve(held, fit_r, zr.data(), fit_a, zu.data(), &err)) {
      *why = zone_message(err.message);
      return false;
    }
    from_zone(zu.data(), node_a);
  }
  for (int j = 0; j < nown_out; j++)
    for (int d = 0; d < ndof; d++) {
      const size_t o = (size_t) int_rows[j] * ndof + d;    // (an owned row)
      node_a[o] = diagonal_acceleration(o, node_r[o]);
    }
  return true;
}

/* ----------------------------------------------------------------------
   a failure of the coupling or held-DOF object: its node numbers are Z's,
   translated to mesh nodes (and node DOFs)
------------------------------------------------------------------------- */

std::string FixDEMFEM::zone_message(const char *msg) const
{
  static const std::regex num("(node|DOF) ([0-9]+)");
  std::string in(msg), out;
  std::smatch m;
  while (std::regex_search(in, m, num)) {
    const long z = std::stol(m[2].str());
    long g = z;
    if (m[1] == "node" && z < (long) znode.size()) g = znode[z];
    if (m[1] == "DOF" && z / ndof < (long) znode.size()) g = (long) znode[z / ndof] * ndof + z % ndof;
    out += m.prefix().str() + m[1].str() + " " + std::to_string(g);
    in = m.suffix().str();
  }
  return out + in;
}

void FixDEMFEM::zone_error(const char *what, const char *msg)
{
  lib_error(what, zone_message(msg).c_str());
}

/* ----------------------------------------------------------------------
   a failure of the zone's algebra during a step, found alike on every rank
   of zcomm: raised on all ranks when they all are the zone's; else rank 0
   (always one of them) writes it to the screen and the log and aborts, as
   error->all would wait for ranks that never come
------------------------------------------------------------------------- */

void FixDEMFEM::zone_step_error(const char *what, const char *msg)
{
  int zsize;
  MPI_Comm_size(zcomm, &zsize);
  if (zsize == comm->nprocs) zone_error(what, msg);
  if (comm->me == 0) error->one(FLERR, "Fix demfem: {}: {}", what, zone_message(msg));
  MPI_Barrier(zcomm);    // (until rank 0's abort ends the run)
}

/* ----------------------------------------------------------------------
   the ranks of the coupling zone's per-step reductions (zcomm): those that
   own a node of Z, a fit or ghost particle, or (absorb) a band particle, and
   rank 0 (so that a failure of the zone reaches the log).  Ownership of atoms
   changes only when they migrate: checked at every reneighboring (one scalar
   reduction); a rank that joins receives Z's nodal state (U, V, A) from rank
   0, as the zone's algebra keeps no other state between steps.  Collective.
------------------------------------------------------------------------- */

int FixDEMFEM::zone_member() const
{
  if (comm->me == 0 || nown_out < nowned) return 1;    // (some owned node is Z's)
  for (int i = 0; i < atom->nlocal; i++) {
    if (role[i] == ROLE_FIT || role[i] == ROLE_GHOST) return 1;
    if (absorb_gamma > 0.0 && role[i] == ROLE_FREE) {
      double X[3];
      reference_in_box(i, X);
      if (absorb_gamma_at(X) > 0.0) return 1;
    }
  }
  return 0;
}

void FixDEMFEM::update_zone_comm()
{
  if (!built) return;
  const int mine = zone_member();
  // the ranks that change and the members, in one reduction
  int count[2] = {(zcomm == MPI_COMM_NULL && mine) || mine != zmember, mine}, all[2];
  MPI_Allreduce(count, all, 2, MPI_INT, MPI_SUM, world);
  if (!all[0]) return;
  MPI_Comm next;
  MPI_Comm_split(world, mine ? 0 : MPI_UNDEFINED, comm->me, &next);    // (rank 0 first)
  if (mine) {
    const size_t nz = znode.size() * ndof;
    std::vector<double> state(3 * nz + 1);
    std::vector<double> *X[3] = {&U, &V, &A};
    for (int k = 0; k < 3; k++) to_zone(X[k]->data(), &state[k * nz]);
    MPI_Bcast(state.data(), (int) (3 * nz), MPI_DOUBLE, 0, next);
    for (int k = 0; k < 3; k++) from_zone(&state[k * nz], X[k]->data());
  }
  if (zcomm != MPI_COMM_NULL) MPI_Comm_free(&zcomm);
  zcomm = next;
  zmember = mine;
  zone_ranks = all[1];
  zone_changes++;
  zone_ranks_range[0] = std::min(zone_ranks_range[0], zone_ranks);
  zone_ranks_range[1] = std::max(zone_ranks_range[1], zone_ranks);
}

void FixDEMFEM::setup_pre_neighbor()
{
  update_zone_comm();
}

void FixDEMFEM::pre_neighbor()
{
  update_zone_comm();
}

void FixDEMFEM::min_pre_neighbor()
{
  update_zone_comm();
}

/* ----------------------------------------------------------------------
   the strain energy and the loads' potential: the owned DOFs' sums of
   compute_node_force over the ranks (collective), reduced once per force
   evaluation however many outputs read them
------------------------------------------------------------------------- */

void FixDEMFEM::continuum_energies()
{
  if (e_reduced) return;
  double all[3];
  MPI_Allreduce(e_local, all, 3, MPI_DOUBLE, MPI_SUM, world);
  e_strain = all[0] + all[2];
  e_ext = all[1];
  e_reduced = 1;
}

/* ----------------------------------------------------------------------
   the log line of the partition: held elements, owned and halo nodes per
   rank, and Z
------------------------------------------------------------------------- */

void FixDEMFEM::report_partition()
{
  const int np = comm->nprocs;
  int mine[3] = {demfem_partition_num_elems(part), nowned, (int) lnode.size() - nowned};
  std::vector<int> all(3 * np);
  MPI_Gather(mine, 3, MPI_INT, all.data(), 3, MPI_INT, 0, world);
  if (comm->me != 0) return;
  std::string text[3];
  const char *name[3] = {"held elements", "owned nodes", "halo nodes"};
  for (int c = 0; c < 3; c++) {
    text[c] = name[c];
    if (np <= 16) {
      for (int p = 0; p < np; p++) text[c] += " " + std::to_string(all[3 * p + c]);
    } else {
      int lo = all[c], hi = all[c];
      for (int p = 0; p < np; p++) lo = std::min(lo, all[3 * p + c]), hi = std::max(hi, all[3 * p + c]);
      text[c] += fmt::format(" {} to {}", lo, hi);
    }
  }
  utils::logmesg(lmp, "Fix demfem {}: the continuum on {} ranks (owner computes), per rank: {} (of "
                 "{}); {}; {}; coupling zone {} nodes (replicated)\n", id, np, text[0],
                 mesh_elems, text[1], text[2], znode.size());
}
