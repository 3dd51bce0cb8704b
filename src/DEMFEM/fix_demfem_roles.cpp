/* ----------------------------------------------------------------------
   DEMFEM package for LAMMPS: fix demfem -- roles and slots, set once:
   node roles (prescribed under the particles, else free), particle roles
   (ghost in the overlap, fit next to a prescribed node, else free), slots by
   sorted atom ID, the coupling operators, weighted masses, boundary
   conditions and loads; and the per-step slot communication: the fit of the
   prescribed nodes and the ghosts (y = B x), and the pull-back of the forces
   (B^T f_y).  doc/src/demfem_formulation.rst, sections 3, 6-8 and 13.
------------------------------------------------------------------------- */

#include "fix_demfem.h"

#include "atom.h"
#include "comm.h"
#include "domain.h"
#include "error.h"
#include "group.h"
#include "region.h"
#include "utils.h"

#include "demfem_coupling.h"
#include "demfem_held.h"
#include "demfem_locate.h"
#include "demfem_mesh.h"
#include "demfem_partition.h"
#include "demfem_weighted_fe.h"

#include <algorithm>
#include <cmath>
#include <map>

using namespace LAMMPS_NS;

/* ---------------------------------------------------------------------- */

void FixDEMFEM::build()
{
  if (wprofile == WEIGHT_VARIABLE) setup_ref_formula(wvar, "weight", "w");
  setup_partition();
  setup_local_nodes();
  const std::vector<Located> sites = assign_roles();
  if (absorb_gamma > 0.0) absorb_setup();    // (before the slots: Z holds the band's nodes)
  setup_bcs();
  number_min_dofs();
  assign_slots(sites);
  setup_storage();
  setup_loads();
  F0.clear();
  balance_pending = 1;    // the prestress and the balance report wait for the first setup

  std::vector<int> zhold(znode.size() * ndof + 1, HOLD_NONE);
  for (size_t z = 0; z < znode.size(); z++)
    std::copy_n(&row_hold[(size_t) zrow[z] * ndof], ndof, &zhold[z * ndof]);
  demfem_error err;
  if (demfem_held_create(cpl, (int32_t) znode.size(), ndof, zhold.data(), &held, &err))
    zone_error("bc", err.message);
  if (comm->me == 0 && demfem_held_num_coupled(held))
    utils::logmesg(lmp, "Fix demfem {}: {} held DOFs coupled through M_eff, constrained solve\n",
                   id, demfem_held_num_coupled(held));

  const size_t nF = (size_t) nfit * ndof + 1, nG = (size_t) nghost * ndof + 1;
  for (auto *v : {&fit_q, &fit_v, &fit_f, &fit_fx, &fit_a}) v->assign(nF, 0.0);
  for (auto *v : {&ghost_q, &ghost_v, &ghost_f}) v->assign(nG, 0.0);
  commbuf.assign((size_t) (nfit + nghost + znode.size()) * 2 * ndof + 1, 0.0);

  if (comm->me == 0) {
    const int nfull = elem_counts[3], nbl = elem_counts[4], nemp = elem_counts[5];
    utils::logmesg(lmp, "Fix demfem {}: {} mesh, {} nodes ({} prescribed, {} free), {} elements "
                   "({} continuum, {} blended, {} particle-only); particles: {} ghost, {} fit, {} "
                   "free; M_eff {} ({})\n",
                   id, demfem_elem_name((demfem_elem_type) mesh_type), nn, nprescribed,
                   nn - nprescribed, mesh_elems, nfull, nbl, nemp, nghost, nfit,
                   nfree,
                   demfem_coupling_mass_is_diagonal(cpl) == 1 ? "diagonal" : "non-diagonal",
                   mass_option == DEMFEM_MASS_CONSISTENT ? "consistent" : "lumped");
  }
  report_partition();
  built = 1;
}

/* ----------------------------------------------------------------------
   the local nodes' rows (owned, then halo; row_X is set by the partition):
   the weight w and the role, prescribed = outside the overlap and in the
   particle domain.  A halo node gets the values its owner computes.
------------------------------------------------------------------------- */

void FixDEMFEM::setup_local_nodes()
{
  const int nl = (int) lnode.size();
  row_w.assign(nl, 0.0);
  row_role.assign(nl, DEMFEM_NODE_FREE);
  // in increasing node number, up to the first weight outside [0, 1] (after a formula's
  // failure every later value is NaN: eval_ref_formula)
  std::vector<int> by_id(nl);
  for (int l = 0; l < nl; l++) by_id[l] = l;
  std::sort(by_id.begin(), by_id.end(), [&](int a, int b) { return lnode[a] < lnode[b]; });
  tagint bad = MAXTAGINT;
  std::string bad_msg;
  int mine = 0;
  for (int l : by_id) {
    double X[3] = {row_X[(size_t) l * dim], row_X[(size_t) l * dim + 1],
                   dim == 3 ? row_X[(size_t) l * dim + 2] : 0.0};
    std::string why;
    row_w[l] = weight_at(X, &why);
    if (!(row_w[l] >= 0.0 && row_w[l] <= 1.0)) {
      bad = lnode[l];
      bad_msg = weight_range_message(row_w[l], X, fmt::format("mesh node {}", lnode[l]), why);
      break;
    }
    const int inO = region_match(overlap_id, X);
    const int inP = particles_id.empty() ? (row_w[l] > 0.0) : region_match(particles_id, X);
    row_role[l] = (!inO && inP) ? DEMFEM_NODE_PRESCRIBED : DEMFEM_NODE_FREE;
    if (l < nowned) mine += (row_role[l] == DEMFEM_NODE_PRESCRIBED);
  }
  error_at_min_tag(FLERR, bad, bad_msg);
  MPI_Allreduce(&mine, &nprescribed, 1, MPI_INT, MPI_SUM, world);
}

/* ----------------------------------------------------------------------
   particles: ghost = in the overlap and inside the mesh, fit = free in an
   element with a prescribed node
------------------------------------------------------------------------- */

std::vector<FixDEMFEM::Located> FixDEMFEM::assign_roles()
{
  const int nlocal = atom->nlocal;
  const int *mask = atom->mask;
  const tagint *tag = atom->tag;

  // the reference positions of the atoms (X [nlocal][3]) and the elements of the group's (the
  // sites, by local atom; returned for the slots)
  std::vector<double> Xall((size_t) 3 * nlocal), Xgroup;
  for (int i = 0; i < nlocal; i++) {
    reference_in_box(i, &Xall[3 * (size_t) i]);
    const double *X = &Xall[3 * (size_t) i];
    if (mask[i] & groupbit) Xgroup.insert(Xgroup.end(), X, X + 3);
  }
  bigint mine[4] = {0, 0, 0, 0}, kinds[4];
  const std::vector<Located> found = locate_points(Xgroup, mine);
  MPI_Allreduce(mine, kinds, 4, MPI_LMP_BIGINT, MPI_SUM, world);
  if (comm->me == 0 && comm->nprocs > 1)
    utils::logmesg(lmp, "Fix demfem {}: point location of the particles' reference positions: {} "
                   "found by their own rank, {} by the owner of a node of their element's face, "
                   "{} sent to every rank (in no element of their rank), {} outside the mesh "
                   "(outside its bounding box, or farther inside their rank's subdomain than an "
                   "element is long)\n", id, kinds[0], kinds[1], kinds[2], kinds[3]);
  std::vector<Located> sites(nlocal);
  for (int i = 0, k = 0; i < nlocal; i++) {
    sites[i].elem = -1;
    if (mask[i] & groupbit) sites[i] = found[k++];
  }

  int counts[4] = {0, 0, 0, 0};    // in O, ghost, fit, free
  tagint bad = MAXTAGINT, massless = MAXTAGINT, uncovered = MAXTAGINT;
  std::string bad_msg, uncovered_msg;
  int nmassless = 0, nuncovered = 0;
  for (int i = 0; i < nlocal; i++) {
    role[i] = ROLE_NONE;
    slot[i] = -1;
    pa[i][PA_WEIGHT] = 1.0;
    if (!(mask[i] & groupbit)) continue;
    const double *X = &Xall[3 * (size_t) i];
    std::string why;
    const double w = weight_at(X, &why);
    pa[i][PA_WEIGHT] = w;
    if (!(w >= 0.0 && w <= 1.0) && bad == MAXTAGINT) {    // the first on this rank
      bad = tag[i];
      bad_msg = weight_range_message(w, X, fmt::format("particle atom ID {}", tag[i]), why);
    }
    const int inO = region_match(overlap_id, X);
    const int inside = (sites[i].elem >= 0);
    if (inO) counts[0]++;
    int r = ROLE_FREE;
    if (inO && inside)
      r = ROLE_GHOST;
    else if (inside && sites[i].prescribed)
      r = ROLE_FIT;
    role[i] = r;
    if (r == ROLE_GHOST) counts[1]++;
    if (r == ROLE_FIT) counts[2]++;
    if (r == ROLE_FREE) counts[3]++;
    if (r != ROLE_GHOST && !(w > 0.0)) {
      nmassless++;
      massless = std::min(massless, tag[i]);
    }
    // the continuum share 1 - w of a particle's contacts is carried by the elements under it
    if (!inside && w < 1.0) {
      nuncovered++;
      if (tag[i] < uncovered) {
        uncovered = tag[i];
        uncovered_msg = fmt::format("(the first is atom {} at reference point ({}, {}, {}), "
                                    "weight {})", tag[i], X[0], X[1], X[2], w);
      }
    }
  }
  for (int i = 0; i < nlocal; i++) pa[i][PA_ROLE] = role[i];
  error_at_min_tag(FLERR, bad, bad_msg);

  int all[4];
  MPI_Allreduce(counts, all, 4, MPI_INT, MPI_SUM, world);
  if (all[0] == 0)
    error->all(FLERR, "Fix demfem: overlap region {} contains no particles of group {}", overlap_id,
               group->names[igroup]);
  if (all[1] == 0)
    error->all(FLERR, "Fix demfem: overlap region {} lies outside the mesh: none of its {} "
               "particles is inside the mesh", overlap_id, all[0]);
  int nall;
  MPI_Allreduce(&nuncovered, &nall, 1, MPI_INT, MPI_SUM, world);
  if (nall)
    error_at_min_tag(FLERR, uncovered, fmt::format("Fix demfem: {} particles of group {} have weight "
                                            "w < 1 but lie outside the mesh {}: the continuum "
                                            "share 1 - w of their contacts would be carried by "
                                            "no element; extend the mesh over the whole weight "
                                            "ramp, or move the ramp inside the mesh (reference "
                                            "positions are taken inside the periodic box)",
                                            nall, group->names[igroup], uncovered_msg));
  tagint first_massless;
  MPI_Allreduce(&nmassless, &nall, 1, MPI_INT, MPI_SUM, world);
  MPI_Allreduce(&massless, &first_massless, 1, MPI_LMP_TAGINT, MPI_MIN, world);
  if (nall)
    error->all(FLERR, "Fix demfem: {} free particles (the first is atom {}) have weight 0: they "
               "lie outside the overlap region on the continuum side of the weight profile and "
               "would have no mass; move the weight ramp or the overlap region", nall,
               first_massless);
  if (nprescribed == 0 && comm->me == 0)
    error->warning(FLERR, "Fix demfem {}: no mesh node is prescribed (no node lies in the "
                   "particle domain outside the overlap region {}), so no particle is fitted: "
                   "the mesh does not reach under the particles", id, overlap_id);
  nghost = all[1];
  nfit = all[2];
  nfree = all[3];
  return sites;
}

/* ----------------------------------------------------------------------
   slots by sorted atom ID: gather (tag, role, m, r, w, the element's nodes and
   the shape functions at X) of the ghosts and fit particles on every rank
   (their sites: assign_roles); interpolation rows N_fit, N_ghost; the
   coupling operators and the effective mass
------------------------------------------------------------------------- */

void FixDEMFEM::assign_slots(const std::vector<Located> &sites)
{
  const int nlocal = atom->nlocal;
  std::vector<double> mine;    // tag, role, m, r, w, nodes[npe], N[npe]
  for (int i = 0; i < nlocal; i++) {
    if (role[i] != ROLE_GHOST && role[i] != ROLE_FIT) continue;
    mine.push_back((double) atom->tag[i]);
    mine.push_back(role[i]);
    mine.push_back(atom->rmass[i]);
    mine.push_back(atom->radius[i]);
    mine.push_back(pa[i][PA_WEIGHT]);
    for (int a = 0; a < npe; a++) mine.push_back(sites[i].node[a]);
    for (int a = 0; a < npe; a++) mine.push_back(sites[i].N[a]);
  }
  const int REC = 5 + 2 * npe;
  const std::vector<double> allrec = allgather(mine);
  const std::vector<int> order = record_order(allrec, REC);

  // the interpolation rows of the fit particles and of the ghosts, in slot order (every
  // array padded by one entry, so that no pointer is NULL when a set is empty)
  std::vector<int32_t> fptr(1, 0), gptr(1, 0), fcol, gcol;
  std::vector<double> fval, gval, fw, gw;
  std::map<tagint, int> slot_of;
  fit_m.clear(), fit_I.clear(), ghost_m.clear(), ghost_I.clear();
  for (int k : order) {
    const double *r = &allrec[k * REC];
    const bool ghost = ((int) r[1] == ROLE_GHOST);
    const double m = r[2], rad = r[3];
    slot_of[(tagint) r[0]] = ghost ? (int) ghost_m.size() : (int) fit_m.size();
    for (int a = 0; a < npe; a++) {
      (ghost ? gcol : fcol).push_back((int32_t) r[5 + a]);
      (ghost ? gval : fval).push_back(r[5 + npe + a]);
    }
    (ghost ? gptr : fptr).push_back((int32_t) (ghost ? gcol : fcol).size());
    (ghost ? ghost_m : fit_m).push_back(m);
    (ghost ? ghost_I : fit_I).push_back(inertia_factor * m * rad * rad);
    (ghost ? gw : fw).push_back(r[4]);
  }
  for (int i = 0; i < nlocal; i++)
    if (role[i] == ROLE_GHOST || role[i] == ROLE_FIT) slot[i] = slot_of[atom->tag[i]];
  for (int i = 0; i < nlocal; i++) pa[i][PA_SLOT] = slot[i];
  release_locator();
  demfem_error err;
  fcol.push_back(0), gcol.push_back(0), fval.push_back(0.0), gval.push_back(0.0);
  fit_m.push_back(0.0), fit_I.push_back(0.0), ghost_m.push_back(0.0), ghost_I.push_back(0.0);
  fw.push_back(0.0), gw.push_back(0.0);
  // the coupling operators on the coupling zone Z, in its numbering
  setup_zone(fcol, gcol);
  const int32_t nz = (int32_t) znode.size();
  for (size_t k = 0; k < (size_t) nfit * npe; k++) fcol[k] = zone_index(fcol[k]);
  for (size_t k = 0; k < (size_t) nghost * npe; k++) gcol[k] = zone_index(gcol[k]);
  std::vector<int> zrole(nz + 1);
  for (int32_t z = 0; z < nz; z++) zrole[z] = row_role[zrow[z]];
  demfem_csr_view Nfit = {nfit, fptr.data(), fcol.data(), fval.data()};
  demfem_csr_view Ngh = {nghost, gptr.data(), gcol.data(), gval.data()};
  if (demfem_coupling_create(nz, ndof, dim, zrole.data(), &Nfit, &Ngh, &cpl, &err))
    zone_error("coupling", fmt::format("{} (mesh nodes are numbered from 0 in mesh order; {} "
               "prescribed nodes, {} fit particles)", err.message, nprescribed, nfit).c_str());

  // the held elements' model, and the weighted lumped mass and nodal volume of every node
  make_local_model();
  std::vector<double> ml(Floc.size(), 0.0), vl(Floc.size(), 0.0);
  const double one[3] = {1.0, 1.0, 1.0};
  if (lwfe) {
    demfem_wfe_lumped_mass(lwfe, ml.data());
    if (demfem_wfe_body_load(lwfe, one, one, vl.data(), &err))
      error->one(FLERR, "Fix demfem: nodal volumes: {}", err.message);
  }
  Mw.assign(ml.begin(), ml.begin() + (size_t) nowned * ndof);    // (the owned nodes' rows)
  Vw.assign(vl.begin(), vl.begin() + (size_t) nowned * ndof);
  // Z's masses and inertias on every rank, from their owners
  // (masses, then inertias: one reduction)
  std::vector<double> zm(2 * (size_t) nz + 1, 0.0), zsum(zm.size(), 0.0);
  for (int l = 0; l < nowned; l++) {
    const int z = zslot[l];
    if (z < 0) continue;
    zm[z] = Mw[(size_t) l * ndof];
    zm[nz + z] = Mw[(size_t) l * ndof + ndof - 1];
  }
  MPI_Allreduce(zm.data(), zsum.data(), 2 * nz, MPI_DOUBLE, MPI_SUM, world);
  if (demfem_coupling_set_mass(cpl, (demfem_mass_option) mass_option, fit_m.data(), fit_I.data(),
                               fw.data(), ghost_m.data(), ghost_I.data(), gw.data(), zsum.data(),
                               zsum.data() + nz, &err))
    zone_error("effective mass", fmt::format("{} (fit particles are numbered by increasing atom "
               "ID; nodes from 0 in mesh order)", err.message).c_str());
  check_continuum_mass();
}

/* ----------------------------------------------------------------------
   boundary conditions on free nodes: the holds of the local rows (a later
   bc wins) and the held DOFs among them with their values (Z's other rows
   get theirs from their owners: setup_zone)
------------------------------------------------------------------------- */

void FixDEMFEM::setup_bcs()
{
  const int nl = (int) lnode.size();
  row_hold.assign((size_t) nl * ndof, HOLD_NONE);
  std::vector<double> value((size_t) nl * ndof, 0.0);
  for (const BC &b : bcs) {
    std::vector<char> on(nl, 0);
    if (node_sets.count(b.target)) {
      int32_t ns = 0;
      const int32_t *ids = nullptr;
      if (lmesh) demfem_mesh_node_set(lmesh, b.target.c_str(), &ns, &ids, nullptr);
      for (int32_t k = 0; k < ns; k++) on[ids[k]] = 1;
    } else if (region_match(b.target, nullptr) >= 0) {
      for (int l = 0; l < nl; l++) {
        const double *Y = &row_X[(size_t) l * dim];
        double X[3] = {Y[0], Y[1], dim == 3 ? Y[2] : 0.0};
        on[l] = (region_match(b.target, X) == 1);
      }
    } else
      error->all(FLERR, "Fix demfem: bc target {} is neither a node set of the mesh nor a region",
                 b.target);
    int mine = 0, all;
    tagint slaved = MAXTAGINT;    // the lowest-numbered prescribed node it selects
    for (int l = 0; l < nl; l++) {
      if (!on[l]) continue;
      mine += (l < nowned);
      if (row_role[l] == DEMFEM_NODE_PRESCRIBED) slaved = std::min(slaved, (tagint) lnode[l]);
    }
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_SUM, world);
    if (all == 0) error->all(FLERR, "Fix demfem: bc target {} selects no node", b.target);
    error_at_min_tag(FLERR, slaved, fmt::format("Fix demfem: bc on {}: node {} is prescribed by the "
                                         "particle fit", b.target, slaved));
    for (int l = 0; l < nl; l++) {
      if (!on[l]) continue;
      for (int k = 0; k < b.ncomp; k++) {
        if (!b.set[k]) continue;
        const size_t dof = (size_t) l * ndof + b.first_dof + k;
        row_hold[dof] = b.hold;
        value[dof] = b.val[k];
      }
    }
  }
  held_dofs.clear();
  held_hold.clear();
  held_val.clear();
  for (size_t k = 0; k < value.size(); k++) {
    if (row_hold[k] == HOLD_NONE) continue;
    held_dofs.push_back(k);
    held_hold.push_back(row_hold[k]);
    held_val.push_back(value[k]);
  }
}

/* ----------------------------------------------------------------------
   loads: constant, on faces where the continuum owns all the energy (w = 0)
   and not on held DOFs (a reaction would absorb them); each owner sums the
   faces of its nodes, in the face set's order
------------------------------------------------------------------------- */

void FixDEMFEM::setup_loads()
{
  static const char *comp[2][6] = {{"ux", "uy", "phiz"}, {"ux", "uy", "uz", "phix", "phiy", "phiz"}};
  const int npf = demfem_elem_face_num_nodes((demfem_elem_type) mesh_type);
  demfem_error err;
  Fext.assign((size_t) nowned * ndof, 0.0);    // the owned nodes' rows
  std::vector<double> F1((size_t) nowned * ndof);
  for (const Load &l : loads) {
    const char *what = l.couple ? "couple" : "traction";
    int32_t nf = 0;    // (the set exists: check_sets)
    const int32_t *faces = nullptr;
    if (lmesh) demfem_mesh_face_set(lmesh, l.set.c_str(), &nf, &faces, nullptr);
    std::fill(F1.begin(), F1.end(), 0.0);
    tagint bad = MAXTAGINT;    // a degenerate face: its first node
    std::string bad_msg;
    for (int32_t f = 0; f < nf; f++) {
      const int32_t *fl = &faces[(size_t) f * npf];
      double xf[4 * 3], ff[4 * 6] = {0.0};
      for (int a = 0; a < npf; a++) std::copy_n(&row_X[(size_t) fl[a] * dim], dim, &xf[a * dim]);
      if (demfem_face_load((demfem_elem_type) mesh_type, xf, l.couple ? nullptr : l.val,
                           l.couple ? l.val : nullptr, 0.0, ff, &err)) {
        if (lnode[fl[0]] < bad) {
          bad = lnode[fl[0]];
          bad_msg = fmt::format("Fix demfem: {} on face set {}: the face of nodes", what, l.set);
          for (int a = 0; a < npf; a++) bad_msg += " " + std::to_string(lnode[fl[a]]);
          bad_msg += " is degenerate";
        }
        continue;
      }
      for (int a = 0; a < npf; a++)
        if (fl[a] < nowned)
          for (int d = 0; d < ndof; d++) F1[(size_t) fl[a] * ndof + d] += ff[a * ndof + d];
    }
    error_at_min_tag(FLERR, bad, bad_msg);
    tagint first = MAXTAGINT;    // the lowest-numbered node it must not load
    std::string msg;
    for (int j = 0; j < nowned && first == MAXTAGINT; j++)
      for (int d = 0; d < ndof; d++) {
        const size_t k = (size_t) j * ndof + d;
        if (F1[k] == 0.0) continue;
        if (row_w[j] > 0.0)
          msg = fmt::format("Fix demfem: {} on face set {}: node {} has particle weight {} > 0; "
                            "loads must act where the continuum owns the energy (w = 0)", what,
                            l.set, lnode[j], row_w[j]);
        else if (row_hold[k] != HOLD_NONE)
          msg = fmt::format("Fix demfem: {} on face set {} acts on {} of node {}, which a bc "
                            "holds: the reaction would absorb it", what, l.set, comp[dim - 2][d],
                            lnode[j]);
        else
          continue;
        first = lnode[j];
        break;
      }
    error_at_min_tag(FLERR, first, msg);
    for (size_t k = 0; k < F1.size(); k++) Fext[k] += F1[k];
  }
}

/* ----------------------------------------------------------------------
   at every init after the first: the atoms of the group still are the ones
   the roles were set for
------------------------------------------------------------------------- */

void FixDEMFEM::check_roles()
{
  const int *mask = atom->mask;
  int counts[3] = {0, 0, 0};    // ghost, fit, free
  int nnone = 0;
  tagint first = MAXTAGINT;
  for (int i = 0; i < atom->nlocal; i++) {
    if (role[i] >= ROLE_FREE) counts[role[i] == ROLE_GHOST ? 0 : role[i] == ROLE_FIT ? 1 : 2]++;
    if ((mask[i] & groupbit) && role[i] == ROLE_NONE) {
      nnone++;
      first = std::min(first, atom->tag[i]);
    }
  }
  int all[3], nall;
  tagint first_all;
  MPI_Allreduce(counts, all, 3, MPI_INT, MPI_SUM, world);
  MPI_Allreduce(&nnone, &nall, 1, MPI_INT, MPI_SUM, world);
  MPI_Allreduce(&first, &first_all, 1, MPI_LMP_TAGINT, MPI_MIN, world);
  if (nall)
    error->all(FLERR, "Fix demfem {}: {} atoms of group {} (the first is atom {}) have no role: "
               "they were created, or joined the group, after the fix set its roles at its "
               "first run; create all atoms before that run, or define the fix anew", id, nall,
               group->names[igroup], first_all);
  if (all[0] != nghost || all[1] != nfit || all[2] != nfree)
    error->all(FLERR, "Fix demfem {}: atoms of group {} were deleted or lost since the roles were "
               "set: {} ghosts, {} fit and {} free particles now, {}, {} and {} then", id,
               group->names[igroup], all[0], all[1], all[2], nghost, nfit, nfree);
}

/* ----------------------------------------------------------------------
   the reference position of atom i where the mesh, the weight and the
   regions see it: in a periodic dimension, inside the periodic box.  The
   displacement stays x - X with both unwrapped, so an atom that crossed a
   periodic boundary before the roles were set (nonzero image flags) is
   located where it is, not one period away.
------------------------------------------------------------------------- */

void FixDEMFEM::reference_in_box(int i, double *X) const
{
  for (int d = 0; d < 3; d++) X[d] = pa[i][PA_X + d];
  wrap_into_box(X);
}

// a point taken into the periodic box along its periodic directions
void FixDEMFEM::wrap_into_box(double *X) const
{
  wrap_periodic(domain->h, domain->boxlo, domain->periodicity, X);
}

// X into the box of edge vectors h (domain->h layout: a = (h0, 0, 0), b = (h5, h1, 0), c = (h4,
// h3, h2)) and corner lo, along its periodic directions: whole edge vectors are subtracted, so
// that in a triclinic box the y period also moves x by the tilt xy
void FixDEMFEM::wrap_periodic(const double *h, const double *lo, const int *periodic, double *X)
{
  // lamda coordinates: X = lo + lam[0] a + lam[1] b + lam[2] c
  double lam[3];
  lam[2] = (X[2] - lo[2]) / h[2];
  lam[1] = (X[1] - lo[1] - h[3] * lam[2]) / h[1];
  lam[0] = (X[0] - lo[0] - h[5] * lam[1] - h[4] * lam[2]) / h[0];
  const double edge[3][3] = {{h[0], 0.0, 0.0}, {h[5], h[1], 0.0}, {h[4], h[3], h[2]}};
  for (int d = 0; d < 3; d++) {
    if (!periodic[d]) continue;
    double n = std::floor(lam[d]);
    if (lam[d] - n >= 1.0) n += 1.0;    // round-off of the floor
    for (int k = 0; k < 3; k++) X[k] -= n * edge[d][k];
  }
}

/* ----------------------------------------------------------------------
   the point locator of the held elements (locate_points): built when the
   roles, the packing's stress or the absorbing band's setup need it, and
   freed after each use, so that it is not part of a run's memory
------------------------------------------------------------------------- */

demfem_locator *FixDEMFEM::locator()
{
  demfem_error err;    // (only an allocation can fail, on this rank)
  if (!loc && demfem_locator_create(lmesh, &loc, &err))
    error->one(FLERR, "Fix demfem: locator: {}", err.message);
  return loc;
}

void FixDEMFEM::release_locator()
{
  demfem_locator_destroy(loc);
  loc = nullptr;
}

/* ----------------------------------------------------------------------
   after the partition nothing reads the whole mesh: every rank has its held
   elements (lmesh) with the mesh's sets on them, and its local nodes'
   reference positions; rank 0 frees the whole mesh
------------------------------------------------------------------------- */

void FixDEMFEM::release_mesh()
{
  release_locator();
  demfem_mesh_destroy(mesh);
  mesh = nullptr;
}

/* ---------------------------------------------------------------------- */

// -1: no such region; else 0/1 = X outside/inside (X may be null: existence check)
int FixDEMFEM::region_match(const std::string &rid, const double *X) const
{
  // the region lookup API changed in 2022 (lammps/lammps PR #3219); which one this LAMMPS
  // has is read from its domain.h at configure time (cmake/LAMMPSFeatures.cmake)
#ifdef DEMFEM_HAVE_GET_REGION_BY_ID
  Region *r = domain->get_region_by_id(rid);
  if (!r) return -1;
#else
  int ir = domain->find_region(rid);
  if (ir < 0) return -1;
  Region *r = domain->regions[ir];
#endif
  if (!X) return 0;
  return r->match(X[0], X[1], dim == 3 ? X[2] : 0.0) ? 1 : 0;
}

void FixDEMFEM::set_pair_weights()
{
  double *w = atom->dvector[weight_index];
  for (int i = 0; i < atom->nlocal; i++)
    w[i] = (atom->mask[i] & groupbit) ? pa[i][PA_WEIGHT] : 1.0;
}

// held values on U and V before a refit
void FixDEMFEM::apply_bc_values()
{
  for (size_t h = 0; h < held_dofs.size(); h++) {
    const size_t k = held_dofs[h];
    if (held_hold[h] == HOLD_VALUE) {
      U[k] = held_val[h];
      V[k] = 0.0;
    } else
      V[k] = held_val[h];
  }
}

/* ----------------------------------------------------------------------
   y = B x for positions: fit D^ from the fit particles, then ghost x, theta
------------------------------------------------------------------------- */

void FixDEMFEM::refit_positions()
{
  if (zmember) refit_zone_positions();
  exchange_halo(U.data());    // (the prescribed nodes' refit reaches their halo copies)
}

void FixDEMFEM::refit_zone_positions()
{
  double **x = atom->x;
  imageint *image = atom->image;
  const int nlocal = atom->nlocal;
  std::fill(commbuf.begin(), commbuf.begin() + (size_t) nfit * ndof, 0.0);
  for (int i = 0; i < nlocal; i++) {
    if (role[i] != ROLE_FIT) continue;
    double *q = &commbuf[(size_t) slot[i] * ndof];
    double xu[3];
    domain->unmap(x[i], image[i], xu);
    for (int d = 0; d < dim; d++) q[d] = xu[d] - pa[i][PA_X + d];
    if (dim == 2)
      q[2] = pa[i][PA_THETA + 2];
    else
      for (int d = 0; d < 3; d++) q[3 + d] = pa[i][PA_THETA + d];
  }
  MPI_Allreduce(commbuf.data(), fit_q.data(), nfit * ndof, MPI_DOUBLE, MPI_SUM, zcomm);

  demfem_error err;
  double r[6] = {0, 0, 0, 0, 0, 0};
  to_zone(U.data(), zu.data());
  if (demfem_coupling_fit(cpl, fit_q.data(), zu.data(), r, &err)) zone_step_error("fit", err.message);
  from_zone(zu.data(), U.data());
  resid[0] = resid[1] = 0.0;
  for (int d = 0; d < ndof; d++) {
    double &R = (d < dim) ? resid[0] : resid[1];
    R = std::max(R, r[d]);
  }
  if (demfem_coupling_ghosts(cpl, zu.data(), ghost_q.data(), &err))
    zone_step_error("ghosts", err.message);

  for (int i = 0; i < nlocal; i++) {
    if (role[i] != ROLE_GHOST) continue;
    const double *q = &ghost_q[(size_t) slot[i] * ndof];
    double xu[3];
    domain->unmap(x[i], image[i], xu);
    for (int d = 0; d < dim; d++) x[i][d] += (pa[i][PA_X + d] + q[d]) - xu[d];
    if (dim == 2)
      pa[i][PA_THETA + 2] = q[2];
    else
      for (int d = 0; d < 3; d++) pa[i][PA_THETA + d] = q[3 + d];
  }
}

/* ----------------------------------------------------------------------
   y' = B x' for velocities: prescribed node velocities, ghost v, omega
------------------------------------------------------------------------- */

void FixDEMFEM::refit_velocities()
{
  if (!zmember) return;
  double **v = atom->v;
  double **omega = atom->omega;
  const int nlocal = atom->nlocal;
  std::fill(commbuf.begin(), commbuf.begin() + (size_t) nfit * ndof, 0.0);
  for (int i = 0; i < nlocal; i++) {
    if (role[i] != ROLE_FIT) continue;
    double *q = &commbuf[(size_t) slot[i] * ndof];
    for (int d = 0; d < dim; d++) q[d] = v[i][d];
    if (dim == 2)
      q[2] = omega[i][2];
    else
      for (int d = 0; d < 3; d++) q[3 + d] = omega[i][d];
  }
  MPI_Allreduce(commbuf.data(), fit_v.data(), nfit * ndof, MPI_DOUBLE, MPI_SUM, zcomm);
  demfem_error err;
  to_zone(V.data(), zu.data());
  if (demfem_coupling_apply(cpl, fit_v.data(), zu.data(), ghost_v.data(), &err))
    zone_step_error("velocity fit", err.message);
  from_zone(zu.data(), V.data());
  for (int i = 0; i < nlocal; i++) {
    if (role[i] != ROLE_GHOST) continue;
    const double *q = &ghost_v[(size_t) slot[i] * ndof];
    for (int d = 0; d < dim; d++) v[i][d] = q[d];
    if (dim == 2) {
      omega[i][0] = omega[i][1] = 0.0;
      omega[i][2] = q[2];
    } else
      for (int d = 0; d < 3; d++) omega[i][d] = q[3 + d];
  }
}

/* ----------------------------------------------------------------------
   FE internal and external forces on the owned nodes, from the held
   elements: Fnode = Fext + Fbody - K_c U - F0, [owned][ndof]; this rank's shares
   of the strain energy 1/2 U.K_c U + F0.U and of the loads' potential
------------------------------------------------------------------------- */

void FixDEMFEM::compute_node_force()
{
  if (lwfe) demfem_wfe_force(lwfe, U.data(), Floc.data(), nullptr);    // (the local rows)
  update_body_loads();
  const bool body = !Fbody.empty(), pre = !F0.empty();
  double es = 0.0, ext = 0.0, e0 = 0.0;
  for (int l = 0; l < nowned; l++) {
    for (int d = 0; d < ndof; d++) {
      const size_t o = (size_t) l * ndof + d;
      const double fl = Fext[o] + (body ? Fbody[o] : 0.0), f0 = pre ? F0[o] : 0.0;
      const double fi = Floc[o];
      Fnode[o] = fl - fi - f0;
      es += U[o] * fi;
      ext -= fl * U[o];
      e0 += f0 * U[o];
    }
  }
  e_local[0] = 0.5 * es;
  e_local[1] = ext;
  e_local[2] = e0;
  e_reduced = 0;
}

/* ----------------------------------------------------------------------
   generalized forces r = B^T f_y (paper eqs. 58-65): the contact forces and
   torques of the fit and ghost particles (gathered into slots) and the FE
   nodal forces pulled back to the fit particles (fit_fx) and the free nodes
   (Fx); the per-atom generalized force PA_GF (fit: B^T f_y, other free: the
   weighted contact force and torque, ghosts: 0).  Used by post_force and
   min_post_force; zone_force [nz][ndof] (this rank's share of the absorbing
   band's forces, which act on Z's nodes only) is added to Z's nodal forces
   before they are summed over the ranks.
------------------------------------------------------------------------- */

void FixDEMFEM::pull_back(const double *zone_force)
{
  double **f = atom->f;
  double **torque = atom->torque;
  const int nlocal = atom->nlocal;
  const size_t nF = (size_t) nfit * ndof, nG = (size_t) nghost * ndof, nZ = znode.size() * ndof;

  std::fill(commbuf.begin(), commbuf.begin() + nF + nG + nZ, 0.0);
  for (int i = 0; i < nlocal; i++) {
    if (role[i] != ROLE_FIT && role[i] != ROLE_GHOST) continue;
    double *q = &commbuf[(role[i] == ROLE_FIT ? 0 : nF) + (size_t) slot[i] * ndof];
    for (int d = 0; d < dim; d++) q[d] = f[i][d];
    if (dim == 2)
      q[2] = torque[i][2];
    else
      for (int d = 0; d < 3; d++) q[3 + d] = torque[i][d];
  }
  // with Z's nodal forces, from their owners; commbuf holds 2 (nF + nG + nZ) + 1 values:
  // the second half receives the sum (over the zone's ranks: the others own no Z node)
  compute_node_force();
  for (int l = 0; l < nowned; l++) {    // (outside Z the pull-back is the identity)
    const int z = zslot[l];
    double *dst = (z >= 0) ? &commbuf[nF + nG + (size_t) z * ndof] : &Fx[(size_t) l * ndof];
    std::copy_n(&Fnode[(size_t) l * ndof], ndof, dst);
  }
  if (zmember) {
    if (zone_force)
      for (size_t k = 0; k < nZ; k++) commbuf[nF + nG + k] += zone_force[k];
    double *sum = commbuf.data() + nF + nG + nZ;
    MPI_Allreduce(commbuf.data(), sum, (int) (nF + nG + nZ), MPI_DOUBLE, MPI_SUM, zcomm);
    std::copy(sum, sum + nF, fit_f.begin());
    std::copy(sum + nF, sum + nF + nG, ghost_f.begin());
    demfem_error err;
    if (demfem_coupling_pullback(cpl, fit_f.data(), ghost_f.data(), sum + nF + nG,
                                 fit_fx.data(), zr.data(), &err))
      zone_step_error("pull-back", err.message);
    from_zone(zr.data(), Fx.data());
  }

  for (int i = 0; i < nlocal; i++) {
    double *gf = &pa[i][PA_GF];
    for (int d = 0; d < 6; d++) gf[d] = 0.0;
    if (role[i] == ROLE_FIT) {
      const double *g = &fit_fx[(size_t) slot[i] * ndof];
      for (int d = 0; d < dim; d++) gf[d] = g[d];
      if (dim == 2)
        gf[5] = g[2];
      else
        for (int d = 0; d < 3; d++) gf[3 + d] = g[3 + d];
    } else if (role[i] == ROLE_FREE) {
      for (int d = 0; d < 3; d++) gf[d] = f[i][d], gf[3 + d] = torque[i][d];
    }
  }
}
